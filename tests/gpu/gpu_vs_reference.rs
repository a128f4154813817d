//! Every term of the lecture's equation rendered on the GPU (validation on) and by the CPU
//! reference, compared under the documented policy (engine/compare.rs): interior pixels
//! within 2/255 per channel and PSNR ≥ 45 dB; silhouette pixels (the reference's edge mask)
//! may differ by coverage but at most a small fraction of them. Failures write
//! actual/expected/diff images to `target/test-failures/`.

use crate::common;

use std::path::{Path, PathBuf};

use ambit::compare::{compare, write_failure_images, Report, Tolerance};
use ambit::reference::ReferenceOptions;
use ambit::render::{Renderer, ShaderSelection};
use ambit::scene::parse_scene;
use ambit::scene::Scene;

const W: u32 = 160;
const H: u32 = 120;

/// A sphere on a floor and a tilted cube, seen in perspective; `extra` adds lights, ambient
/// or overrides.
fn base(material: &str, extra: &str) -> String {
    format!(
        r#"
[output]
width = {W}
height = {H}
background = [0.05, 0.05, 0.08]

[camera]
projection = "perspective"
position = [0.0, 2.0, 5.0]
target = [0.0, 0.6, 0.0]
fov_y_degrees = 45.0

[[objects]]
mesh = "plane"
scale = 3.0
[objects.material]
diffuse = [0.6, 0.6, 0.6]
specular = [0.2, 0.2, 0.2]
shininess = 16.0

[[objects]]
mesh = "sphere"
segments = 48
rings = 24
translation = [-0.7, 0.8, 0.0]
scale = 0.8
[objects.material]
{material}

[[objects]]
mesh = "cube"
translation = [1.1, 0.5, 0.3]
rotation_degrees = [15.0, 35.0, 5.0]
scale = [0.4, 0.5, 0.4]
[objects.material]
{material}
{extra}
"#
    )
}

const LAMBERT_PHONG: &str =
    "diffuse = [0.8, 0.3, 0.2]\nspecular = [0.5, 0.5, 0.5]\nshininess = 32.0";
const DIFFUSE_ONLY: &str = "diffuse = [0.2, 0.7, 0.4]\nspecular = [0.0, 0.0, 0.0]";
const SPECULAR_ONLY: &str =
    "diffuse = [0.0, 0.0, 0.0]\nspecular = [0.9, 0.8, 0.7]\nshininess = 12.0";
const EMISSIVE: &str = "diffuse = [0.0, 0.0, 0.0]\nemission = [0.9, 0.4, 0.1]";

const SUN: &str =
    "[[lights]]\ntype = \"directional\"\ncolor = [1.0, 0.95, 0.9]\ndirection = [-0.4, 1.0, 0.6]";
const POINT: &str = "[[lights]]\ntype = \"point\"\ncolor = [1.2, 1.0, 0.8]\nposition = [0.5, 2.0, 1.5]\ndistance = 1.5\ndecay = 2.0";
const SPOT: &str = "[[lights]]\ntype = \"spot\"\ncolor = [1.5, 1.5, 1.3]\nposition = [0.0, 3.0, 0.5]\ndirection = [0.0, -1.0, -0.1]\ndistance = 3.0\ndecay = 1.0\ncone_inner = 18.0\ncone_outer = 32.0";
const GRAZING: &str =
    "[[lights]]\ntype = \"directional\"\ncolor = [1.0, 1.0, 1.0]\ndirection = [1.0, 0.02, 0.1]";
const BEHIND: &str =
    "[[lights]]\ntype = \"directional\"\ncolor = [1.0, 1.0, 1.0]\ndirection = [0.2, -1.0, -0.3]";
const CONSTANT: &str = "[ambient]\nmodel = \"constant\"\ncolor = [0.2, 0.25, 0.3]";
/// `m_A` far from `m_D` (the forward pass's `l_A · m_A`, not `l_A · m_D`).
const OWN_AMBIENT: &str =
    "diffuse = [0.2, 0.7, 0.4]\nspecular = [0.0, 0.0, 0.0]\nambient = [0.9, 0.15, 0.6]";
/// A sun bright enough that most lit pixels are above 1 (HDR values the PNG clamps).
const HDR_SUN: &str =
    "[[lights]]\ntype = \"directional\"\ncolor = [3.0, 2.5, 2.0]\ndirection = [-0.4, 1.0, 0.6]";
const HEMI: &str = "[ambient]\nmodel = \"hemispheric\"\nsky = [0.3, 0.4, 0.6]\nground = [0.25, 0.18, 0.1]\ndirection = [0.2, 1.0, 0.0]";

fn cases() -> Vec<(&'static str, String)> {
    let mixed = format!("{SUN}\n{POINT}\n{SPOT}\n{HEMI}");
    let many = (0..12)
        .map(|i| {
            let a = i as f32 * std::f32::consts::FRAC_PI_6;
            format!(
                "[[lights]]\ntype = \"point\"\ncolor = [0.2, 0.15, 0.1]\nposition = [{:.3}, 1.5, {:.3}]\ndistance = 1.0\ndecay = 1.5",
                2.0 * a.cos(),
                2.0 * a.sin()
            )
        })
        .collect::<Vec<_>>()
        .join("\n");
    let ortho = base(LAMBERT_PHONG, SUN).replace(
        "projection = \"perspective\"\nposition = [0.0, 2.0, 5.0]\ntarget = [0.0, 0.6, 0.0]\nfov_y_degrees = 45.0",
        "projection = \"orthographic\"\nposition = [3.0, 3.0, 4.0]\ntarget = [0.0, 0.5, 0.0]\nhalf_height = 2.0",
    );
    assert!(ortho.contains("orthographic"));
    vec![
        ("directional", base(LAMBERT_PHONG, SUN)),
        ("point", base(LAMBERT_PHONG, POINT)),
        ("spot", base(LAMBERT_PHONG, SPOT)),
        ("mixed_lights_hemispheric", base(LAMBERT_PHONG, &mixed)),
        ("twelve_point_lights", base(LAMBERT_PHONG, &many)),
        ("diffuse_only", base(DIFFUSE_ONLY, SUN)),
        (
            "specular_only",
            base(SPECULAR_ONLY, &format!("{SUN}\n{POINT}")),
        ),
        ("emission_only", base(EMISSIVE, "")),
        ("constant_ambient", base(DIFFUSE_ONLY, CONSTANT)),
        ("hemispheric_ambient", base(DIFFUSE_ONLY, HEMI)),
        ("ambient_material", base(OWN_AMBIENT, HEMI)),
        (
            "hdr_sun",
            base(LAMBERT_PHONG, &format!("{HDR_SUN}\n{CONSTANT}")),
        ),
        ("grazing_light", base(LAMBERT_PHONG, GRAZING)),
        ("light_behind_surface", base(LAMBERT_PHONG, BEHIND)),
        ("orthographic", ortho),
    ]
}

fn failure_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/test-failures")
}

/// Renders `scene` both ways and compares; returns the report (with `passed` per policy).
fn judge(renderer: &mut Renderer, name: &str, scene: &Scene) -> Report {
    let gpu = renderer
        .render(scene)
        .unwrap_or_else(|e| panic!("{name}: GPU: {e}"));
    let reference = ambit::reference::render(scene, &ReferenceOptions::default())
        .unwrap_or_else(|e| panic!("{name}: reference: {e}"));
    let policy = Tolerance::default();
    let report = compare(&gpu, &reference.frame, &policy, Some(&reference.edge_mask)).unwrap();
    // Coverage may differ only on silhouettes, and only on a few of them.
    let edge_fraction = report.ignored_over as f64 / report.ignored_pixels.max(1) as f64;
    let ok = report.passed && edge_fraction <= 0.05;
    eprintln!(
        "{name:28} max {:>5.2}/255  rmse {:.5}  psnr {:>6} dB  over {}  edge over {}/{}  {}",
        report.max_abs_error.iter().cloned().fold(0.0, f64::max) * 255.0,
        report.rmse.iter().sum::<f64>() / 3.0,
        if report.psnr_db.is_finite() {
            format!("{:.1}", report.psnr_db)
        } else {
            "inf".into()
        },
        report.pixels_over,
        report.ignored_over,
        report.ignored_pixels,
        if ok { "ok" } else { "FAIL" }
    );
    if !ok {
        let _ = write_failure_images(&failure_dir(), name, &gpu, &reference.frame);
    }
    assert!(
        ok,
        "{name}: over the policy (images in {}):\n{report}",
        failure_dir().display()
    );
    // The float-domain half of the policy: linear, unclamped values (HDR above 1 included).
    common::assert_linear_match(name, &gpu, &reference);
    report
}

#[test]
fn every_term_matches_the_reference() {
    common::with_gpu(|gpu| {
        let mut renderer = Renderer::new(gpu).unwrap();
        for (name, text) in cases() {
            let scene = parse_scene(&text, Path::new(name), Path::new("."))
                .and_then(|d| d.resolve())
                .unwrap();
            judge(&mut renderer, name, &scene);
        }
    });
}

#[test]
fn generic_and_specialized_shaders_agree_to_rounding_and_the_power() {
    common::with_gpu(|gpu| {
        let mut specialized = Renderer::with_selection(gpu, ShaderSelection::Specialized).unwrap();
        let mut generic = Renderer::with_selection(gpu, ShaderSelection::Uber).unwrap();
        let text = base(LAMBERT_PHONG, &format!("{SUN}\n{HEMI}"));
        let scene = parse_scene(&text, Path::new("t"), Path::new("."))
            .and_then(|d| d.resolve())
            .unwrap();
        let a = specialized.render(&scene).unwrap();
        let b = generic.render(&scene).unwrap();
        let r = compare(&a, &b, &Tolerance::default(), None).unwrap();
        // The same formula in both but for Phong's power: the specialized variant compiles the
        // whole γ = 32 in and raises to it by squaring (relative error ≤ 31·2^-24), the uber
        // variant takes the driver's pow, held to γ·2^-19 relative (fast_frames.rs,
        // `whole_shininess_is_raised_by_squaring_to_within_its_rounding`), on a lobe of at
        // most m_S·l = 0.5; the rest is f32 rounding (1e-6).
        let bound = 1e-6 + 0.5 * 32.0 * 2f64.powi(-19);
        assert!(r.linear_max_abs_error.iter().all(|e| *e < bound), "{r}");
    });
}

#[test]
fn sample_scenes_match_the_reference() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("samples/scenes");
    let have_data = ambit::testdata::dir().is_some();
    common::with_gpu(|gpu| {
        let mut renderer = Renderer::new(gpu).unwrap();
        let mut entries: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        entries.sort();
        assert!(entries.len() >= 4);
        for path in entries {
            let text = std::fs::read_to_string(&path).unwrap();
            if text.contains("shared/data") && !have_data {
                continue;
            }
            let mut scene = ambit::scene::load_scene(&path).unwrap();
            // Small frames keep the CPU reference quick; the shading is size-independent.
            let aspect = scene.width as f32 / scene.height as f32;
            scene.width = 192;
            scene.height = (192.0 / aspect).round() as u32;
            judge(
                &mut renderer,
                path.file_stem().unwrap().to_str().unwrap(),
                &scene,
            );
        }
    });
}

/// Every real glTF model of the assimp test set that loads is framed by a camera and rendered
/// both ways (the ones that fail to load are covered by tests/gltf_import.rs).
#[test]
fn real_gltf_models_match_the_reference() {
    let Some(data) = ambit::testdata::dir() else {
        return;
    };
    let mut files = Vec::new();
    let mut stack = vec![data.join("assimp-gltf2-tests")];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "gltf" || x == "glb") {
                files.push(p);
            }
        }
    }
    files.sort();
    let mut rendered = 0;
    common::with_gpu(|gpu| {
        let mut renderer = Renderer::new(gpu).unwrap();
        for path in &files {
            let Ok(g) = ambit::scene::gltf_import::load_gltf(path) else {
                continue;
            };
            if g.objects.is_empty() {
                continue;
            }
            let mut lo = glam::Vec3::splat(f32::INFINITY);
            let mut hi = -lo;
            for o in &g.objects {
                for p in &o.mesh.positions {
                    let w = o.transform.transform_point3(*p);
                    lo = lo.min(w);
                    hi = hi.max(w);
                }
            }
            let centre = (lo + hi) * 0.5;
            let radius = ((hi - lo).length() * 0.5).max(1e-3);
            let scene = Scene {
                width: 96,
                height: 72,
                camera: ambit::scene::Camera {
                    position: centre + glam::Vec3::new(0.6, 0.5, 1.0).normalize() * radius * 3.0,
                    target: centre,
                    up: glam::Vec3::Y,
                    projection: ambit::scene::Projection::Perspective { fov_y: 0.7 },
                    near: radius * 0.5,
                    far: radius * 6.0,
                },
                objects: g.objects,
                lights: vec![ambit::scene::Light::Directional {
                    color: glam::Vec3::splat(0.9),
                    direction: glam::Vec3::new(0.3, 1.0, 0.6).normalize(),
                }],
                ambient: ambit::scene::Ambient::Model(ambit::lighting::AmbientModel::Constant {
                    color: glam::Vec3::splat(0.15),
                }),
                background: glam::Vec3::ZERO,
                ambient_auto: None,
            };
            let name = path.strip_prefix(&data).unwrap().display().to_string();
            judge(&mut renderer, &name, &scene);
            rendered += 1;
        }
    });
    assert!(rendered >= 20, "only {rendered} models rendered");
}

/// Constant ambient, no lights: every covered pixel is exactly `l_A · m_A` of its object
/// (`m_A ≠ m_D` on the sphere and cube, `m_A = m_D` on the floor), a closed form that does not
/// go through the reference's shading.
#[test]
fn ambient_term_is_l_a_times_m_a() {
    let l_a = glam::Vec3::new(0.2, 0.25, 0.3);
    let own = glam::Vec3::new(0.9, 0.15, 0.6);
    let floor = glam::Vec3::splat(0.6);
    let text = base(OWN_AMBIENT, CONSTANT);
    let scene = parse_scene(&text, Path::new("t"), Path::new("."))
        .and_then(|d| d.resolve())
        .unwrap();
    let gpu = common::with_gpu(|gpu| Renderer::new(gpu).unwrap().render(&scene).unwrap());
    let reference = ambit::reference::render(&scene, &ReferenceOptions::default()).unwrap();
    let mut seen = [0usize; 3];
    for (i, p) in gpu.pixels.iter().enumerate() {
        let id = reference.object_id[i];
        if reference.edge_mask[i] || id == ambit::reference::BACKGROUND {
            continue;
        }
        let m_a = if id == 0 { floor } else { own };
        let expected = l_a * m_a;
        assert!(
            (p.truncate() - expected).abs().max_element() <= 1e-6 * expected.max_element(),
            "pixel {i} of object {id}: {p} vs l_A·m_A = {expected}"
        );
        seen[id as usize] += 1;
    }
    assert!(seen.iter().all(|&n| n > 100), "{seen:?}");
}

/// Two one-sided spheres that overlap on screen, the near one listed (so drawn) first and the
/// far one after it: only the depth test keeps the near one in front, so the plan must keep
/// depth, and the frame must match the reference. The far one moved aside, nothing overlaps:
/// depth is dropped and the frame still matches. (Scale 1.25: a bound that divided the radius
/// by the scale would see the overlapping pair ~10 pixels apart.)
#[test]
fn overlapping_one_sided_objects_drawn_far_after_near_match_the_reference() {
    use ambit::render::FrameOptions;
    let text = |far_x: f32| {
        format!(
            r#"
[output]
width = {W}
height = {H}
background = [0.05, 0.05, 0.08]

[camera]
projection = "perspective"
position = [0.0, 0.0, 6.0]
target = [0.0, 0.0, 0.0]
fov_y_degrees = 45.0

[[objects]]
mesh = "sphere"
segments = 32
rings = 16
translation = [-1.2, 0.0, 0.0]
scale = 1.25
[objects.material]
diffuse = [0.8, 0.2, 0.1]

[[objects]]
mesh = "sphere"
segments = 32
rings = 16
translation = [{far_x}, 0.0, -3.0]
scale = 1.25
[objects.material]
diffuse = [0.1, 0.3, 0.9]

{SUN}
"#
        )
    };
    common::with_gpu(|gpu| {
        let mut renderer = Renderer::new(gpu).unwrap();
        for (name, far_x, depth) in [
            ("far_after_near_overlapping", 0.8, true),
            ("far_after_near_apart", 3.0, false),
        ] {
            let scene = parse_scene(&text(far_x), Path::new(name), Path::new("."))
                .and_then(|d| d.resolve())
                .unwrap();
            let plan = Renderer::plan(&scene, &FrameOptions::default());
            assert_eq!(plan.depth, depth, "{name}: depth in the plan");
            judge(&mut renderer, name, &scene);
        }
    });
}
