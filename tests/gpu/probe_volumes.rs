//! Probe volumes on the GPU: the bake by the engine's own forward pass against closed forms
//! (the white furnace for every model, one emissive wall against the fit of the environment
//! computed by ray–box intersection), the volume variants' interpolation against the CPU
//! reference (every grid model, specialized and uber, the midpoint of two probes their
//! average), a one-probe volume as the global model fitted to its capture, the GPU's
//! reduction of the captures to their moments against the CPU's of the same captures, and
//! baked scenes' frames against `--reference` (which bakes with its own raster) under the
//! comparison policy.

use std::path::Path;
use std::sync::Arc;

use ambit::compare::{compare, Tolerance};
use ambit::lighting::fit::moments::{moment_weights, moments_of};
use ambit::lighting::volume::linear_slots;
use ambit::lighting::{AmbientKind, AmbientModel, ProbeGrid, ProbeVolume};
use ambit::probes::bake::reduce;
use ambit::reference::ReferenceOptions;
use ambit::render::{Renderer, ShaderSelection};
use ambit::scene::{parse_scene, Ambient, Scene};
use glam::Vec3;

use crate::common;

fn parse(text: &str) -> Scene {
    parse_scene(text, Path::new("probes.toml"), Path::new("."))
        .and_then(|d| d.resolve())
        .unwrap_or_else(|e| panic!("{e}"))
}

const CAMERA: &str = "[camera]\nprojection = \"perspective\"\nposition = [0.0, 0.0, 1.5]\ntarget = [0.0, 0.0, 0.0]\nfov_y_degrees = 70.0\n[output]\nwidth = 48\nheight = 32\n";

fn furnace(model: &str, counts: [u32; 3], bounces: u32, e: f32, rho: f32) -> Scene {
    parse(&format!(
        "{CAMERA}[[objects]]\nmesh = \"cube\"\nscale = 2.0\ntwo_sided = true\n\
         [objects.material]\ndiffuse = [{rho}, {rho}, {rho}]\nemission = [{e}, {e}, {e}]\n\
         [ambient]\nmodel = \"{model}\"\n[ambient.probes]\nmin = [-1.5, -1.5, -1.5]\n\
         max = [1.5, 1.5, 1.5]\ncounts = {counts:?}\nresolution = 6\nbounces = {bounces}\n"
    ))
}

/// The white furnace baked on the GPU: every probe's `l_A = E·Σ_{k<n} ρ^k` for every model;
/// the frame shows `E·Σ_{k≤n} ρ^k` on every wall.
#[test]
fn the_white_furnace_holds_for_every_model_on_the_gpu() {
    let (e, rho) = (0.8f32, 0.5f32);
    common::with_gpu(|gpu| {
        let mut renderer = Renderer::new(gpu).unwrap();
        let mut measured = Vec::new();
        for (model, counts) in [
            ("constant", [2, 1, 1]),
            ("hemispheric", [1, 2, 1]),
            ("sh4", [1, 1, 2]),
            ("sh9", [2, 1, 1]),
            ("six_direction", [2, 2, 1]),
            ("cubemap", [1, 1, 1]),
        ] {
            // As on the reference: the cubemap model's cosine quadrature over 6² texels.
            let tolerance = if model == "cubemap" { 1e-2 } else { 1e-4 };
            let mut worst = 0.0f64;
            for bounces in [1u32, 2, 4] {
                let scene = furnace(model, counts, bounces, e, rho);
                let out = renderer.bake(&scene).unwrap().unwrap();
                let sum = |n: u32| -> f64 {
                    (0..n)
                        .map(|k| f64::from(e) * f64::from(rho).powi(k as i32))
                        .sum()
                };
                let expected = sum(bounces);
                for probe in &out.baked.volume.probes {
                    for n in [Vec3::X, -Vec3::Y, Vec3::new(0.6, -0.48, 0.64)] {
                        for c in probe.eval(n).to_array() {
                            let rel = (f64::from(c) - expected).abs() / expected;
                            worst = worst.max(rel);
                            assert!(rel < tolerance, "{model} x{bounces}: {c} vs {expected}");
                        }
                    }
                }
                // The frame: every wall pixel is E + ρ·l_A.
                let frame = renderer.render(&scene).unwrap();
                let wall = sum(bounces + 1);
                for p in &frame.pixels {
                    for c in p.truncate().to_array() {
                        assert!(
                            (f64::from(c) - wall).abs() < tolerance * wall,
                            "{model} x{bounces} frame: {c} vs {wall}"
                        );
                    }
                }
            }
            measured.push(format!("{model} {worst:.1e}"));
        }
        eprintln!(
            "white furnace on the GPU, max relative error of l_A: {}",
            measured.join(", ")
        );
    });
}

fn one_wall_room(model: &str, counts: [u32; 3], resolution: u32, e: f32) -> String {
    let wall = |t: [f32; 3], r: [f32; 3], emission: f32| {
        format!(
            "[[objects]]\nmesh = \"plane\"\ntranslation = {t:?}\nrotation_degrees = {r:?}\n\
             scale = 2.0\n[objects.material]\ndiffuse = [0.0, 0.0, 0.0]\nambient = [1.0, 1.0, 1.0]\n\
             emission = [{emission}, {emission}, {emission}]\n"
        )
    };
    format!(
        "{CAMERA}{}{}{}{}{}{}[ambient]\nmodel = \"{model}\"\n[ambient.probes]\n\
         min = [-1.7, -1.1, -0.9]\nmax = [1.3, 1.3, 1.7]\ncounts = {counts:?}\nresolution = {resolution}\n",
        wall([2.0, 0.0, 0.0], [0.0, 0.0, 90.0], e),
        wall([-2.0, 0.0, 0.0], [0.0, 0.0, -90.0], 0.0),
        wall([0.0, 2.0, 0.0], [180.0, 0.0, 0.0], 0.0),
        wall([0.0, -2.0, 0.0], [0.0, 0.0, 0.0], 0.0),
        wall([0.0, 0.0, 2.0], [-90.0, 0.0, 0.0], 0.0),
        wall([0.0, 0.0, -2.0], [90.0, 0.0, 0.0], 0.0),
    )
}

/// Each GPU-baked probe's parameters equal the fit of the environment it sees by ray–box
/// intersection, for every grid model.
#[test]
fn one_emissive_wall_gives_the_fit_of_the_environment_each_probe_sees() {
    let (e, resolution) = (2.0f32, 12);
    common::with_gpu(|gpu| {
        let mut renderer = Renderer::new(gpu).unwrap();
        let mut measured = Vec::new();
        for model in ["constant", "hemispheric", "sh4", "sh9", "six_direction"] {
            let mut worst = 0.0f32;
            let scene = parse(&one_wall_room(model, [2, 2, 1], resolution, e));
            let out = renderer.bake(&scene).unwrap().unwrap();
            let kind: AmbientKind = model.parse().unwrap();
            let volume = &out.baked.volume;
            for (p, pos) in volume.grid.positions().iter().enumerate() {
                let expected =
                    reduce(&common::one_wall_environment(*pos, e, resolution), kind).unwrap();
                let (a, b) = (linear_slots(&volume.probes[p]), linear_slots(&expected));
                let err = a
                    .iter()
                    .zip(&b)
                    .map(|(x, y)| (*x - *y).abs().max_element())
                    .fold(0.0, f32::max);
                worst = worst.max(err / e);
                assert!(err < 1e-4 * e, "{model} probe {p}: {a:?} vs {b:?}");
            }
            measured.push(format!("{model} {worst:.1e}"));
        }
        eprintln!(
            "one emissive wall on the GPU, max parameter error / E: {}",
            measured.join(", ")
        );

        // One probe: the frame equals the frame of the global model fitted to its capture.
        // The GPU reduces in f32: the probe is the CPU fit of its capture to 1e-6 of E, and
        // the frame is bit for bit that of the probe's model as the scene's global model.
        renderer.keep_bake_captures(true);
        let scene = parse(&one_wall_room("sh9", [1, 1, 1], 8, e));
        let out = renderer.bake(&scene).unwrap().unwrap();
        let global = reduce(&out.captures[0], AmbientKind::Sh9).unwrap();
        let probe = &out.baked.volume.probes[0];
        for (x, y) in linear_slots(probe).iter().zip(linear_slots(&global)) {
            assert!(
                (*x - y).abs().max_element() < 1e-6 * e,
                "{probe:?} vs {global:?}"
            );
        }
        let a = renderer.render(&scene).unwrap();
        let mut as_global = scene.clone();
        as_global.ambient = Ambient::Model(probe.clone());
        let b = renderer.render(&as_global).unwrap();
        assert_eq!(a, b);
        let plan = Renderer::plan(&scene, &Default::default());
        assert_eq!(
            plan.features.volume_probes, 0,
            "one probe is a global model"
        );
    });
}

/// The moments the GPU reduced (f32) against the CPU's f64 reduction of the same captures
/// (read back, the environment put behind them on the CPU): every row and channel within
/// 2·10⁻⁶ of the capture's largest moment. Returns that relative difference.
fn assert_gpu_moments_match_the_cpu(out: &ambit::probes::BakeOutput, resolution: u32) -> f64 {
    let weights = moment_weights(resolution);
    assert_eq!(out.moments.len(), out.captures.len());
    assert!(!out.moments.is_empty());
    let mut worst = 0.0f64;
    for (p, (gpu, capture)) in out.moments.iter().zip(&out.captures).enumerate() {
        let cpu = moments_of(capture, &weights);
        let scale = cpu.max_abs();
        assert!(scale > 0.0, "probe {p} saw nothing");
        for (r, (a, b)) in gpu.rows.iter().zip(&cpu.rows).enumerate() {
            let rel = (*a - *b).abs().max_element() / scale;
            worst = worst.max(rel);
            assert!(
                rel < 2e-6,
                "probe {p} row {r}: GPU {a} vs CPU {b} (scale {scale})"
            );
        }
    }
    worst
}

/// A floor under a two-probe-wide volume (and a cube), seen from above.
fn floor_scene(volume: ProbeVolume) -> Scene {
    let mut scene = parse(
        "[camera]\nprojection = \"orthographic\"\nposition = [0.0, 5.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\n\
         up = [0.0, 0.0, -1.0]\nhalf_height = 1.2\n[output]\nwidth = 65\nheight = 41\n\
         [[objects]]\nmesh = \"plane\"\nscale = [2.5, 1.0, 1.5]\n[objects.material]\n\
         diffuse = [0.0, 0.0, 0.0]\nambient = [1.0, 0.9, 0.8]\n\
         [[objects]]\nmesh = \"sphere\"\ntranslation = [0.6, 0.3, 0.2]\nscale = 0.3\n\
         [objects.material]\ndiffuse = [0.0, 0.0, 0.0]\nambient = [0.7, 0.7, 0.7]\n",
    );
    scene.ambient = Ambient::Volume(Arc::new(volume));
    scene
}

fn model_of(kind: AmbientKind, seed: f32) -> AmbientModel {
    let c = |k: usize| Vec3::new(0.3 + 0.1 * seed, 0.2 + 0.02 * k as f32, 0.5 - 0.2 * seed).abs();
    match kind {
        AmbientKind::Constant => AmbientModel::Constant { color: c(0) },
        AmbientKind::Hemispheric => AmbientModel::Hemispheric {
            sky: c(0) * 2.0,
            ground: c(1) * 0.5,
            direction: Vec3::new(seed - 0.5, 1.0, 0.2).normalize(),
        },
        AmbientKind::Sh4 => AmbientModel::Sh4(std::array::from_fn(|k| {
            c(k) * if k == 0 { 1.0 } else { 0.1 }
        })),
        AmbientKind::Sh9 => AmbientModel::Sh9(std::array::from_fn(|k| {
            c(k) * if k == 0 { 1.0 } else { 0.05 }
        })),
        _ => AmbientModel::SixDirection(std::array::from_fn(|k| c(k) * (1.0 + k as f32 * 0.1))),
    }
}

/// The volume variants shade `l_A(x, n)` as the reference does (every grid model, the
/// specialized and the uber variant), and halfway between two probes the floor shows their
/// average.
#[test]
fn volume_frames_match_the_reference_and_interpolate_between_probes() {
    common::with_gpu(|gpu| {
        let mut specialized = Renderer::new(gpu).unwrap();
        let mut uber = Renderer::with_selection(gpu, ShaderSelection::Uber).unwrap();
        for kind in [
            AmbientKind::Constant,
            AmbientKind::Hemispheric,
            AmbientKind::Sh4,
            AmbientKind::Sh9,
            AmbientKind::SixDirection,
        ] {
            let grid = ProbeGrid {
                min: Vec3::new(-2.0, -0.5, -1.0),
                max: Vec3::new(2.0, 1.5, 1.0),
                counts: [2, 2, 1],
            };
            let probes = (0..4).map(|p| model_of(kind, p as f32)).collect();
            let scene = floor_scene(ProbeVolume { grid, probes });
            let plan = Renderer::plan(&scene, &Default::default());
            assert_eq!(plan.features.volume_probes, 4);
            assert_eq!(plan.variant.module.define("AMBIENT_VOLUME"), Some("1"));
            let a = specialized.render(&scene).unwrap();
            let b = uber.render(&scene).unwrap();
            let reference = ambit::reference::render(&scene, &ReferenceOptions::default()).unwrap();
            let name = format!("volume {kind}");
            let report = compare(
                &a,
                &reference.frame,
                &Tolerance::default(),
                Some(&reference.edge_mask),
            )
            .unwrap();
            assert!(report.passed, "{name}: {report}");
            common::assert_linear_match(&name, &a, &reference);
            let r = compare(&a, &b, &Tolerance::default(), None).unwrap();
            assert!(
                r.linear_max_abs_error.iter().all(|e| *e < 1e-5),
                "{name} uber: {r}"
            );
            // Column 32 of 65 is x = 0, halfway between the probe columns at x = ±1; the
            // probes' y is -0.5 + 0.5 = 0 and 1 for the two layers: the floor (y = 0) is on
            // the lower layer.
            let Ambient::Volume(v) = &scene.ambient else {
                unreachable!()
            };
            let lower = |i: usize| v.probes[i].eval(Vec3::Y);
            let want = (lower(0) + lower(1)) * 0.5 * Vec3::new(1.0, 0.9, 0.8);
            let row = 4; // z = -1.2 + (4.5 / 41) * 2.4 ≈ -0.94, away from the sphere
            let got = a.pixels[row * 65 + 32].truncate();
            assert!(
                (got - want).abs().max_element() < 1e-4,
                "{name}: midpoint {got} vs {want}"
            );
        }
    });
}

/// Baked scenes: the GPU frame (GPU bake) matches `--reference` (the reference's own bake
/// with its raster) under the comparison policy, both halves; the sample scenes' volumes are
/// exercised by sample_scenes_match_the_reference.
#[test]
fn baked_volume_frames_match_the_reference() {
    let text = format!(
        "{CAMERA}[[objects]]\nmesh = \"plane\"\nscale = 2.0\n[objects.material]\ndiffuse = [0.7, 0.7, 0.7]\n\
         [[objects]]\nmesh = \"plane\"\ntranslation = [-2.0, 1.0, 0.0]\nrotation_degrees = [0.0, 0.0, -90.0]\n\
         [objects.material]\ndiffuse = [0.8, 0.1, 0.1]\nemission = [0.5, 0.0, 0.0]\n\
         [[objects]]\nmesh = \"sphere\"\ntranslation = [0.3, 0.5, 0.0]\nscale = 0.4\n\
         [[lights]]\ntype = \"point\"\ncolor = [2.0, 2.0, 2.0]\nposition = [0.0, 1.8, 0.5]\n\
         [ambient]\nmodel = \"sh9\"\n[ambient.probes]\nmin = [-1.5, 0.0, -1.5]\nmax = [1.5, 2.0, 1.5]\n\
         counts = [3, 2, 2]\nresolution = 16\nbounces = 2\n"
    );
    let mut scene = parse(&text);
    scene.camera.position = Vec3::new(0.0, 1.2, 2.5);
    scene.camera.target = Vec3::new(0.0, 0.5, 0.0);
    common::with_gpu(|gpu| {
        let mut renderer = Renderer::new(gpu).unwrap();
        renderer.keep_bake_captures(true);
        let gpu_bake = renderer.bake(&scene).unwrap().unwrap();
        let rel = assert_gpu_moments_match_the_cpu(&gpu_bake, 16);
        eprintln!(
            "GPU vs CPU reduction of the same captures (12 probes, 16², bounce 2): {rel:.1e}"
        );
        let cpu_bake = ambit::reference::bake(&scene, &ReferenceOptions::default())
            .unwrap()
            .unwrap();
        let mut worst = 0.0f32;
        for (a, b) in gpu_bake
            .baked
            .volume
            .probes
            .iter()
            .zip(&cpu_bake.baked.volume.probes)
        {
            for (x, y) in linear_slots(a).iter().zip(linear_slots(b)) {
                worst = worst.max((*x - y).abs().max_element());
            }
        }
        eprintln!("GPU bake vs reference bake: max parameter difference {worst:.2e}");
        let frame = renderer.render(&scene).unwrap();
        let reference = ambit::reference::render(&scene, &ReferenceOptions::default()).unwrap();
        let report = compare(
            &frame,
            &reference.frame,
            &Tolerance::default(),
            Some(&reference.edge_mask),
        )
        .unwrap();
        assert!(report.passed, "{report}");
        common::assert_linear_match("baked volume", &frame, &reference);
    });
}

/// The sampler's trilinear filtering of the RGBA32F volume texture against the CPU trilinear
/// blend ([`ProbeVolume::eval`]) at each pixel's world point, computed from the orthographic
/// camera by hand: a floor below the lowest probe layer (so the coordinate is clamped to the
/// lower edge of each slot's block, where a filter that leaked into the next block would
/// show), reaching past the outermost probes in x and z (the clamp), under a six-direction
/// volume of high-contrast probes stacked along y; the floor shows the `+Y` slot, the third
/// of six blocks. The error is stated as a fraction of the largest difference between probes
/// (what a quantized filter weight multiplies).
#[test]
fn hardware_filtering_matches_the_cpu_trilinear_blend() {
    let (w, h, half_height) = (65usize, 41usize, 1.2f32);
    let mut scene = parse(&format!(
        "[camera]\nprojection = \"orthographic\"\nposition = [0.0, 5.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\n\
         up = [0.0, 0.0, -1.0]\nhalf_height = {half_height}\n[output]\nwidth = {w}\nheight = {h}\n\
         [[objects]]\nmesh = \"plane\"\ntranslation = [0.0, -0.9, 0.0]\nscale = [2.5, 1.0, 1.5]\n\
         [objects.material]\ndiffuse = [0.0, 0.0, 0.0]\nambient = [1.0, 1.0, 1.0]\n"
    ));
    let grid = ProbeGrid {
        min: Vec3::new(-2.0, -1.0, -1.5),
        max: Vec3::new(2.0, 1.0, 1.5),
        counts: [4, 2, 3],
    };
    // Colours between 0.02 and ~2, differing wildly between neighbours and between slots.
    let colour = |p: usize, k: usize| {
        let v = |s: usize| 0.02 + ((p * 7 + k * 3 + s * 5) % 11) as f32 * 0.2;
        Vec3::new(v(0), v(1), v(2))
    };
    let probes: Vec<AmbientModel> = (0..grid.len())
        .map(|p| AmbientModel::SixDirection(std::array::from_fn(|k| colour(p, k))))
        .collect();
    let volume = ProbeVolume { grid, probes };
    assert_eq!(ambit::render::gpu_layout::pack_volume(&volume).axis, 1);
    let spread = (0..grid.len())
        .flat_map(|a| (0..grid.len()).map(move |b| (colour(a, 2) - colour(b, 2)).abs()))
        .fold(0.0f32, |m, d| m.max(d.max_element()));
    scene.ambient = Ambient::Volume(Arc::new(volume.clone()));
    common::with_gpu(|gpu| {
        let frame = Renderer::new(gpu).unwrap().render(&scene).unwrap();
        let half_width = half_height * w as f32 / h as f32;
        let mut worst = 0.0f32;
        for py in 0..h {
            for px in 0..w {
                let x = Vec3::new(
                    -half_width + (px as f32 + 0.5) / w as f32 * 2.0 * half_width,
                    -0.9,
                    -half_height + (py as f32 + 0.5) / h as f32 * 2.0 * half_height,
                );
                let want = volume.eval(x, Vec3::Y);
                let got = frame.pixels[py * w + px];
                assert_eq!(got.w, 1.0, "pixel ({px}, {py}) not covered");
                worst = worst.max((got.truncate() - want).abs().max_element());
            }
        }
        eprintln!(
            "trilinear filter vs CPU blend: max |difference| {worst:.2e}, {:.2e} of the probes' spread {spread}",
            worst / spread
        );
        // A filter weight quantized to 8 bits would be off by up to 2·10⁻³ of the spread.
        assert!(
            worst / spread < 1e-5,
            "{worst} against a spread of {spread}"
        );
    });
}

/// The GPU bake puts the scene's environment behind the surfaces as the reference's does: an
/// open scene's probe (nothing to hit) and a probe in a half-open room (a floor and one wall)
/// under one of the shared HDR probes (skipped without the shared data), against the
/// reference's bake of the same scene.
#[test]
fn gpu_captures_see_the_environment_where_nothing_is_hit() {
    let Some(data) = ambit::testdata::dir() else {
        return;
    };
    let path = data.join("probulator/probes/grace.hdr");
    let objects = "[[objects]]\nmesh = \"plane\"\ntranslation = [0.0, -0.5, 0.0]\n\
                   [[objects]]\nmesh = \"plane\"\ntranslation = [-0.5, 0.0, 0.0]\n\
                   rotation_degrees = [0.0, 0.0, -90.0]\n[objects.material]\n\
                   diffuse = [0.8, 0.1, 0.1]\n";
    common::with_gpu(|gpu| {
        let mut renderer = Renderer::new(gpu).unwrap();
        for body in ["", objects] {
            let scene = parse(&format!(
                "{CAMERA}{body}[[lights]]\ntype = \"directional\"\ncolor = [1.0, 1.0, 1.0]\n\
                 direction = [0.3, 1.0, 0.2]\n[ambient]\nmodel = \"sh9\"\nenvironment = \"{}\"\n\
                 [ambient.probes]\nmin = [-0.3, -0.3, -0.3]\nmax = [0.3, 0.3, 0.3]\n\
                 counts = [2, 1, 1]\nresolution = 16\n",
                path.display()
            ));
            renderer.keep_bake_captures(true);
            let a = renderer.bake(&scene).unwrap().unwrap();
            let rel = assert_gpu_moments_match_the_cpu(&a, 16);
            eprintln!("GPU vs CPU reduction with the environment behind: {rel:.1e}");
            let b = ambit::reference::bake(&scene, &ReferenceOptions::default())
                .unwrap()
                .unwrap();
            let mut worst = 0.0f32;
            for (x, y) in a.baked.volume.probes.iter().zip(&b.baked.volume.probes) {
                for (s, t) in linear_slots(x).iter().zip(linear_slots(y)) {
                    worst =
                        worst.max((*s - t).abs().max_element() / t.abs().max_element().max(0.1));
                }
            }
            eprintln!("environment behind the captures, GPU vs reference bake: {worst:.1e}");
            assert!(worst < 1e-3, "{worst}");
        }
    });
}
