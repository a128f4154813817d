//! The truth (`ambit::truth`) against closed forms: the white furnace at every pixel and
//! bounce count (exact), a floor under one emissive rectangle against Lambert's polygon
//! formula, an unoccluded sphere under a distant environment against the exact `E/π` of
//! that environment per normal, the standard error shrinking as `1/√N`, and the frame
//! differing from the reference's in the ambient term only.

use std::path::Path;
use std::sync::Arc;

use ambit::lighting::image::cubemap::Cubemap;
use ambit::lighting::irradiance::exact_irradiance;
use ambit::lighting::Environment;
use ambit::reference::{surfaces, ReferenceOptions};
use ambit::scene::{parse_scene, Ambient, Scene};
use ambit::truth::{render, Sky, TruthFrame, TruthOptions};
use glam::{DVec3, Vec3};

fn parse(text: &str) -> Scene {
    parse_scene(text, Path::new("scenes/t.toml"), &std::env::temp_dir())
        .and_then(|d| d.resolve())
        .unwrap()
}

fn truth(scene: &Scene, samples: u32) -> TruthFrame {
    render(scene, &TruthOptions::for_scene(scene, samples)).unwrap()
}

/// A closed two-sided box of emission `e` and diffuse `rho` seen from inside, no lights,
/// probes of `bounces` bounces.
fn furnace(bounces: u32, e: f32, rho: f32) -> Scene {
    parse(&format!(
        "[output]\nwidth = 16\nheight = 12\n[camera]\nprojection = \"perspective\"\n\
         position = [0.2, -0.1, 0.5]\ntarget = [0.0, 0.0, 0.0]\nfov_y_degrees = 100.0\n\
         [[objects]]\nmesh = \"cube\"\nscale = 2.0\ntwo_sided = true\n\
         [objects.material]\ndiffuse = [{rho}, {rho}, {rho}]\nspecular = [0.0, 0.0, 0.0]\n\
         emission = [{e}, {e}, {e}]\n[ambient]\nmodel = \"sh9\"\n[ambient.probes]\n\
         min = [-1.0, -1.0, -1.0]\nmax = [1.0, 1.0, 1.0]\ncounts = [1, 1, 1]\nresolution = 4\n\
         bounces = {bounces}\n"
    ))
}

/// The white furnace: at every pixel `l_A = E·Σ_{k<n} ρ^k` and the wall shows
/// `E·Σ_{k≤n} ρ^k`, exactly (every path returns the same value), with a zero standard error.
#[test]
fn the_white_furnace_holds_at_every_pixel() {
    let (e, rho) = (0.8f64, 0.5f64);
    for bounces in [1u32, 2, 4] {
        let scene = furnace(bounces, e as f32, rho as f32);
        let t = truth(&scene, 4);
        assert_eq!(t.bounces, bounces);
        let l_a: f64 = (0..bounces).map(|k| e * rho.powi(k as i32)).sum();
        let wall: f64 = (0..=bounces).map(|k| e * rho.powi(k as i32)).sum();
        assert!(t.covered.iter().all(|&c| c), "the box fills the frame");
        for (p, (a, px)) in t.ambient.iter().zip(&t.frame.pixels).enumerate() {
            for c in 0..3 {
                assert!(
                    (f64::from(a[c]) - l_a).abs() < 1e-6 * l_a,
                    "bounces {bounces} pixel {p}: l_A {a} vs {l_a}"
                );
                assert!(
                    (f64::from(px[c]) - wall).abs() < 1e-6 * wall,
                    "bounces {bounces} pixel {p}: {px} vs {wall}"
                );
            }
        }
        assert!(
            t.mean_std_error.max_element() < 1e-9,
            "{}",
            t.mean_std_error
        );
    }
}

/// A floor (`y = 0`, diffuse) under one emissive rectangle of radiance `L` facing down,
/// nothing else, black background, seen obliquely from below the rectangle.
fn floor_under_rectangle() -> (Scene, [DVec3; 4], f64) {
    let l = 3.0;
    let scene = parse(&format!(
        "[output]\nwidth = 24\nheight = 16\n[camera]\nprojection = \"perspective\"\n\
         position = [0.0, 0.6, 2.5]\ntarget = [0.0, 0.0, 0.0]\nfov_y_degrees = 50.0\n\
         [[objects]]\nname = \"floor\"\nmesh = \"plane\"\nscale = 3.0\n\
         [objects.material]\ndiffuse = [0.5, 0.5, 0.5]\nspecular = [0.0, 0.0, 0.0]\n\
         [[objects]]\nname = \"lamp\"\nmesh = \"plane\"\ntranslation = [0.3, 1.0, -0.2]\n\
         scale = [0.6, 1.0, 0.4]\nrotation_degrees = [180.0, 0.0, 0.0]\n\
         [objects.material]\ndiffuse = [0.0, 0.0, 0.0]\nspecular = [0.0, 0.0, 0.0]\n\
         emission = [{l}, {l}, {l}]\n"
    ));
    let corners = [(-0.6, -0.4), (0.6, -0.4), (0.6, 0.4), (-0.6, 0.4)]
        .map(|(dx, dz)| DVec3::new(0.3 + dx, 1.0, -0.2 + dz));
    (scene, corners, l)
}

/// Lambert's formula: the irradiance at `x` (normal `n`) from a Lambertian polygon of
/// radiance `l`, `E = (l/2)·Σ_i γ_i · n·(v_i × v_{i+1})/|v_i × v_{i+1}|` with `v_i` the unit
/// vectors to the corners and `γ_i` the angle between `v_i` and `v_{i+1}`; returned as `E/π`.
fn lambert(x: DVec3, n: DVec3, corners: &[DVec3], l: f64) -> f64 {
    let v: Vec<DVec3> = corners.iter().map(|c| (*c - x).normalize()).collect();
    let sum: f64 = (0..v.len())
        .map(|i| {
            let (a, b) = (v[i], v[(i + 1) % v.len()]);
            let g = a.dot(b).clamp(-1.0, 1.0).acos();
            g * n.dot(a.cross(b).normalize())
        })
        .sum();
    (l / 2.0 * sum).abs() / std::f64::consts::PI
}

/// The floor pixels' truth against Lambert's formula, as `(estimate, exact, std error)`.
fn floor_errors(scene: &Scene, corners: &[DVec3; 4], l: f64, samples: u32) -> Vec<[f64; 3]> {
    let t = truth(scene, samples);
    let points = surfaces(scene, &ReferenceOptions::default()).unwrap();
    points
        .iter()
        .enumerate()
        .filter_map(|(p, s)| {
            let s = s.as_ref().filter(|s| s.object == 0)?;
            let exact = lambert(s.position, s.normal, corners, l);
            // term = l_A·m_A with m_A = 0.5: its error is half l_A's.
            Some([
                f64::from(t.ambient[p].x),
                exact,
                f64::from(t.term_std_error[p].x) / 0.5,
            ])
        })
        .collect()
}

/// Every floor pixel's truth within a few standard errors of Lambert's formula. A sample
/// brings back `L` (it meets the lamp, probability `p = (E/π)/L`) or 0, so the exact
/// standard error of `N` independent samples is `L·√(p(1−p)/N)` (stratification only lowers
/// it); where the lamp is met often enough (`N·p ≥ 20`) the estimated standard error is
/// checked against it too.
#[test]
fn a_floor_under_an_emissive_rectangle_matches_lamberts_formula() {
    let (scene, corners, l) = floor_under_rectangle();
    let n = 256u32;
    let rows = floor_errors(&scene, &corners, l, n);
    assert!(rows.len() > 150, "{} floor pixels", rows.len());
    let (mut worst_z, mut worst_rel, mut sum_z, mut checked) = (0.0f64, 0.0f64, 0.0f64, 0);
    let mut se_ratio = (f64::INFINITY, 0.0f64);
    for [got, exact, se] in &rows {
        assert!(*exact > 1e-3, "every floor point sees the lamp: {exact}");
        let p = exact / l;
        let se_exact = l * (p * (1.0 - p) / f64::from(n)).sqrt();
        let z = (got - exact) / se_exact;
        worst_z = worst_z.max(z.abs());
        sum_z += z;
        if p * f64::from(n) >= 20.0 {
            worst_rel = worst_rel.max((got - exact).abs() / exact);
            se_ratio = (se_ratio.0.min(se / se_exact), se_ratio.1.max(se / se_exact));
            checked += 1;
        }
    }
    // Independent pixels: the mean z of unbiased estimates has a standard deviation of at
    // most 1/√count.
    let mean_z = sum_z / rows.len() as f64;
    eprintln!(
        "Lambert floor, {n} samples, {} pixels: worst |error|/SE {worst_z:.2}, mean z \
         {mean_z:.3}; where N·p ≥ 20 ({checked} pixels): worst relative error {worst_rel:.4}, \
         estimated/exact SE {:.2}..{:.2}",
        rows.len(),
        se_ratio.0,
        se_ratio.1
    );
    assert!(worst_z < 5.0, "{worst_z}");
    assert!(
        mean_z.abs() < 4.0 / (rows.len() as f64).sqrt(),
        "bias: {mean_z}"
    );
    assert!(checked > 20, "{checked}");
    assert!(se_ratio.0 > 0.5 && se_ratio.1 < 1.5, "{se_ratio:?}");
}

/// The standard error shrinks as `1/√N`: the estimated standard error of the frame's mean
/// halves from `N` to `4N`, and so does (at least) the measured error against Lambert.
#[test]
fn the_standard_error_shrinks_as_one_over_root_n() {
    let (scene, corners, l) = floor_under_rectangle();
    let rms = |rows: &[[f64; 3]]| {
        (rows.iter().map(|r| (r[0] - r[1]).powi(2)).sum::<f64>() / rows.len() as f64).sqrt()
    };
    let se = |samples| truth(&scene, samples).mean_std_error.x;
    let (se16, se64) = (se(16), se(64));
    let (rms16, rms64) = (
        rms(&floor_errors(&scene, &corners, l, 16)),
        rms(&floor_errors(&scene, &corners, l, 64)),
    );
    eprintln!(
        "standard error of the mean: N=16 {se16:.3e}, N=64 {se64:.3e} (ratio {:.3}); \
         RMS error against Lambert: {rms16:.3e}, {rms64:.3e} (ratio {:.3})",
        se16 / se64,
        rms16 / rms64
    );
    assert!((1.8..2.2).contains(&(se16 / se64)), "{}", se16 / se64);
    assert!(rms16 / rms64 > 1.7, "{}", rms16 / rms64);
}

/// A smooth distant environment as a 32² cube.
fn environment() -> Cubemap {
    Cubemap::from_fn(32, |d| {
        let d = d.as_vec3();
        Vec3::new(
            0.6 + 0.4 * d.y + 0.3 * d.x * d.x,
            0.5 + 0.2 * d.x - 0.2 * d.z,
            0.4 + 0.3 * d.z.max(0.0),
        )
    })
}

/// An unoccluded sphere under a distant environment: the truth at each pixel's normal is
/// the exact `E/π` of the environment (the brute-force quadrature over its texels).
#[test]
fn a_distant_environment_gives_the_exact_irradiance_per_normal() {
    let scene = parse(
        "[output]\nwidth = 20\nheight = 20\n[camera]\nprojection = \"perspective\"\n\
         position = [0.0, 0.3, 3.0]\ntarget = [0.0, 0.0, 0.0]\nfov_y_degrees = 45.0\n\
         [[objects]]\nmesh = \"sphere\"\nsegments = 32\nrings = 16\n\
         [objects.material]\ndiffuse = [1.0, 1.0, 1.0]\nspecular = [0.0, 0.0, 0.0]\n",
    );
    let cube = environment();
    let env = Environment::from_cubemap(&cube);
    let mut options = TruthOptions::for_scene(&scene, 256);
    options.sky = Sky::Cubemap(Arc::new(cube));
    let t = render(&scene, &options).unwrap();
    let points = surfaces(&scene, &ReferenceOptions::default()).unwrap();
    let (mut worst_z, mut worst_rel, mut count) = (0.0f64, 0.0f64, 0);
    for (p, s) in points.iter().enumerate() {
        let Some(s) = s else { continue };
        let exact = exact_irradiance(&env, s.normal);
        for c in 0..3 {
            let got = f64::from(t.ambient[p][c]);
            let se = f64::from(t.term_std_error[p][c]);
            // The quadrature takes each texel at its centre: ~1e-3 of the value.
            let err = (got - exact[c]).abs();
            assert!(
                err < 4.0 * se + 2e-3 * exact[c],
                "pixel {p} channel {c}: {got} vs {} (se {se})",
                exact[c]
            );
            worst_z = worst_z.max(err / se.max(1e-12));
            worst_rel = worst_rel.max(err / exact[c]);
        }
        count += 1;
    }
    assert!(count > 100, "{count} sphere pixels");
    eprintln!(
        "distant environment, 256 samples, {count} pixels: worst |error|/SE {worst_z:.2}, \
         worst relative error {worst_rel:.4}"
    );
}

/// `--truth` and `--reference` differ in the ambient term only: the truth frame minus its
/// term is the reference frame of the scene with no ambient; the same seed and `N` give the
/// same frame.
#[test]
fn the_truth_frame_differs_from_the_reference_in_the_ambient_term_only() {
    let (mut scene, _, _) = floor_under_rectangle();
    scene.lights = vec![ambit::scene::Light::Point {
        color: Vec3::new(0.9, 0.7, 0.5),
        position: Vec3::new(-0.5, 0.8, 0.5),
        distance: 1.0,
        decay: 2.0,
    }];
    scene.objects[0].material.specular = Vec3::splat(0.3);
    let t = truth(&scene, 9);
    assert_eq!(truth(&scene, 9).frame, t.frame, "deterministic");
    let mut none = scene.clone();
    none.ambient = Ambient::Model(ambit::lighting::AmbientModel::None);
    let r = ambit::reference::render(&none, &ReferenceOptions::default()).unwrap();
    let mut worst = 0.0f32;
    for ((got, want), term) in t.frame.pixels.iter().zip(&r.frame.pixels).zip(&t.term) {
        assert_eq!(got.w, want.w);
        let diff = (got.truncate() - *term - want.truncate())
            .abs()
            .max_element();
        worst = worst.max(diff / want.truncate().max_element().max(1e-3));
    }
    assert!(worst < 1e-5, "{worst}");
}
