//! Image-based ambient on the CPU against closed forms: constant, sky/ground and sun
//! environments, texel solid angles, seamless cube sampling, the equirect mapping, NNLS and
//! the irradiance cubemap filter. Every expectation is derived independently of the code.

use std::f64::consts::PI;

use ambit::lighting::fit::nnls::nnls;
use ambit::lighting::fit::{self, CubemapMethod, FitOptions, Reference};
use ambit::lighting::image::cubemap::{self, Cubemap};
use ambit::lighting::image::equirect::{self, Equirect};
use ambit::lighting::image::resample;
use ambit::lighting::io::{self, EnvironmentError};
use ambit::lighting::irradiance::{self, exact_irradiance};
use ambit::lighting::sh;
use ambit::lighting::util::fibonacci_sphere;
use ambit::lighting::{AmbientKind, AmbientModel};
use ambit::lighting::{Environment, Procedural};
use glam::{DVec3, Vec3};

const MODELS: [AmbientKind; 6] = [
    AmbientKind::Constant,
    AmbientKind::Hemispheric,
    AmbientKind::Sh4,
    AmbientKind::Sh9,
    AmbientKind::SixDirection,
    AmbientKind::Cubemap,
];

fn rel(a: DVec3, b: DVec3) -> f64 {
    (a - b).abs().max_element() / b.abs().max_element().max(1e-30)
}

/// Small options so each fit stays cheap in a debug build.
fn options() -> FitOptions {
    FitOptions {
        cubemap_resolution: 8,
        six_direction_resolution: 8,
        report_normals: 500,
        ..FitOptions::default()
    }
}

fn test_normals() -> Vec<DVec3> {
    let mut n = fibonacci_sphere(300);
    // Face centres, edges and corners of the cube too.
    for v in [
        DVec3::X,
        -DVec3::Y,
        DVec3::Z,
        DVec3::new(1.0, 1.0, 0.0),
        DVec3::new(-1.0, 1.0, -1.0),
        DVec3::new(1.0, -1.0, 1.0),
    ] {
        n.push(v.normalize());
    }
    n
}

#[test]
fn constant_environment_gives_the_constant_for_every_model() {
    let radiance = Vec3::new(0.3, 0.5, 0.7);
    // 64² faces: the midpoint quadrature of the clamped cosine (exact reference, irradiance
    // cube) is then within 1.3e-5 relative (it is O(h²): 3e-5 at 32², 8e-4 at 8²).
    let env = Procedural::Constant { radiance }.environment(64);
    let expect = radiance.as_dvec3();
    for kind in MODELS {
        for method in [CubemapMethod::Exact, CubemapMethod::FromSh9] {
            let opts = FitOptions {
                cubemap_method: method,
                ..options()
            };
            let r = fit::fit(&env, kind, &opts).unwrap();
            for n in test_normals() {
                let got = r.model.eval(n.as_vec3()).as_dvec3();
                assert!(rel(got, expect) < 2e-5, "{kind:?} at {n}: {got}");
            }
            assert!(r.report.relative_rmse < 2e-5, "{kind:?}: {:?}", r.report);
        }
    }
    // Exact irradiance itself.
    let e = exact_irradiance(&env, DVec3::new(0.2, 0.9, -0.4).normalize());
    assert!(rel(e, expect) < 1e-5, "{e}");
}

/// `E/π` of sky above the horizon of `up`, ground below: `((1+c)/2) sky + ((1−c)/2) ground`.
fn sky_ground_closed_form(sky: Vec3, ground: Vec3, up: DVec3, n: DVec3) -> DVec3 {
    let c = n.dot(up.normalize());
    sky.as_dvec3() * ((1.0 + c) / 2.0) + ground.as_dvec3() * ((1.0 - c) / 2.0)
}

#[test]
fn sky_ground_is_recovered_by_hemispheric_sh4_sh9_and_the_filter() {
    let (sky, ground) = (Vec3::new(0.8, 0.9, 1.2), Vec3::new(0.2, 0.15, 0.1));
    let up = Vec3::Y;
    // Even face size: the horizon falls on texel edges, so the environment is exact.
    let env = Procedural::SkyGround { sky, ground, up }.environment(32);
    let reference = Reference::new(&env, 500);
    // The brute-force quadrature itself (texel-centre midpoint rule on a 32² cube).
    for (n, v) in reference.normals.iter().zip(&reference.values) {
        let want = sky_ground_closed_form(sky, ground, up.as_dvec3(), *n);
        assert!(rel(*v, want) < 2e-3, "exact E/π at {n}: {v} vs {want}");
    }
    let opts = options();
    for kind in [AmbientKind::Hemispheric, AmbientKind::Sh4, AmbientKind::Sh9] {
        let r = fit::fit_with_reference(&env, kind, &opts, &reference).unwrap();
        for n in test_normals() {
            let want = sky_ground_closed_form(sky, ground, up.as_dvec3(), n);
            let got = r.model.eval(n.as_vec3()).as_dvec3();
            assert!(rel(got, want) < 1e-3, "{kind:?} at {n}: {got} vs {want}");
        }
    }
    match fit::fit_model(&env, AmbientKind::Hemispheric, &opts).unwrap() {
        AmbientModel::Hemispheric {
            sky: s,
            ground: g,
            direction: d,
        } => {
            assert!(rel(s.as_dvec3(), sky.as_dvec3()) < 1e-3, "sky {s}");
            assert!(rel(g.as_dvec3(), ground.as_dvec3()) < 3e-3, "ground {g}");
            assert!(d.angle_between(up) < 1e-4, "direction {d}");
        }
        other => panic!("{other:?}"),
    }
    // SH9's band-2 terms vanish (E/π is linear in n·up).
    let c = sh::lecture_coefficients(&sh::project(&env));
    for (k, ck) in c.iter().enumerate().skip(4) {
        assert!(
            ck.abs().max_element() < 1e-4,
            "band-2 coefficient {k}: {ck}"
        );
    }
    // CPU irradiance filter: closed form within the discretisation error of the 32² source
    // (midpoint rule on the clamped cosine; measured 6.9e-4 relative, tolerance 2e-3).
    let irr = irradiance::irradiance_cubemap(&env, 8);
    let mut worst = 0.0f64;
    for t in irr.texels() {
        let want = sky_ground_closed_form(sky, ground, up.as_dvec3(), t.dir);
        worst = worst.max(rel(t.value.as_dvec3(), want));
    }
    eprintln!("sky/ground irradiance filter (32² → 8²): worst relative error {worst:.2e}");
    assert!(worst < 2e-3, "worst {worst:.2e}");
}

#[test]
fn tilted_sky_ground_hemispheric_recovers_the_up_direction() {
    let (sky, ground) = (Vec3::new(1.0, 0.7, 0.4), Vec3::new(0.1, 0.2, 0.3));
    let up = Vec3::new(0.3, 1.0, -0.5).normalize();
    // The horizon now cuts texels: box-filtered 32² faces (8 × 8 sub-texels each).
    let env = Environment::from_cubemap(&Procedural::SkyGround { sky, ground, up }.cubemap(32, 8));
    match fit::fit_model(&env, AmbientKind::Hemispheric, &options()).unwrap() {
        AmbientModel::Hemispheric {
            sky: s,
            ground: g,
            direction: d,
        } => {
            assert!(d.angle_between(up) < 2e-3, "direction {d} vs {up}");
            assert!(rel(s.as_dvec3(), sky.as_dvec3()) < 5e-3, "sky {s}");
            assert!(rel(g.as_dvec3(), ground.as_dvec3()) < 2e-2, "ground {g}");
        }
        other => panic!("{other:?}"),
    }
}

/// For a delta light of power Φ in direction s, the SH9 irradiance over π is
/// `Φ Σ_l (A_l/π)(2l+1)/(4π) P_l(cos γ) = Φ (15c² + 16c + 3)/(32π)` with `c = cos γ`
/// (A_0 = π, A_1 = 2π/3, A_2 = π/4), against the exact `Φ max(0, c)/π`:
/// - peak (c = 1): `Φ·34/(32π)` = 17/16 of the exact `Φ/π`;
/// - minimum at `c = −8/15` (γ = 122.2°): `−19/(480π) Φ`, i.e. −19/480 = −3.96 % of the peak;
/// - negative for `c ∈ (−0.824, −0.243)`, γ ∈ (104.0°, 145.5°).
#[test]
fn small_sun_sh9_overshoots_by_17_16_and_rings_negative_near_122_degrees() {
    let dir = Vec3::new(0.4, 0.8, -0.3).normalize();
    let radius = 0.5f64.to_radians();
    let sun = Vec3::new(5000.0, 4000.0, 3000.0);
    let env = Procedural::Sun {
        sky: Vec3::ZERO,
        sun,
        direction: dir,
        angular_radius: radius,
    }
    .environment(4);
    let power = sun.as_dvec3() * (2.0 * PI * (1.0 - radius.cos()));
    let s = dir.as_dvec3();
    let exact_peak = exact_irradiance(&env, s);
    assert!(
        rel(exact_peak, power / PI) < 1e-4,
        "{exact_peak} vs {}",
        power / PI
    );
    let model = fit::fit_model(&env, AmbientKind::Sh9, &options()).unwrap();
    let peak = model.eval_unclamped(dir).as_dvec3();
    for c in 0..3 {
        assert!(
            (peak[c] / exact_peak[c] - 17.0 / 16.0).abs() < 1e-3,
            "peak ratio {}",
            peak[c] / exact_peak[c]
        );
    }
    // A normal 122.2° away from the sun (c = −8/15).
    let (t1, _) = s.any_orthonormal_pair();
    let c = -8.0 / 15.0f64;
    let n = s * c + t1 * (1.0 - c * c).sqrt();
    let dip = model.eval_unclamped(n.as_vec3()).as_dvec3();
    for ch in 0..3 {
        let want = -19.0 / 480.0 * exact_peak[ch];
        assert!(
            (dip[ch] / want - 1.0).abs() < 2e-3,
            "dip {} vs {want}",
            dip[ch]
        );
    }
    assert_eq!(
        model.eval(n.as_vec3()),
        Vec3::ZERO,
        "the engine clamps at 0"
    );
    // The ringing is the minimum: search γ on a fine grid.
    let mut best = (0.0, f64::INFINITY);
    for k in 0..=1800 {
        let g = (k as f64 / 10.0).to_radians();
        let n = s * g.cos() + t1 * g.sin();
        let v = model.eval_unclamped(n.as_vec3()).x as f64;
        if v < best.1 {
            best = (k as f64 / 10.0, v);
        }
    }
    assert!((best.0 - 122.2).abs() < 0.3, "minimum at {}°", best.0);
    // Windowing can remove the ringing: Hanning w = 2 scales bands by 1, 1/2, 0, which turns
    // the delta's reconstruction into Φ(1 + c)/(4π) ≥ 0.
    let win = FitOptions {
        window: sh::Window::Hanning { w: 2.0 },
        ..options()
    };
    let r = fit::fit(&env, AmbientKind::Sh9, &win).unwrap();
    assert!(
        r.report.min_value > -1e-4 * exact_peak.max_element(),
        "{:?}",
        r.report
    );
}

/// A sun on a black sky: the unconstrained hemispheric fit has `a* = Φ/4π`, `b* = Φ/2π`,
/// so ground = a* − b* < 0; on the edge `b = a` the optimum of `3(a − a*)² + (b − b*)²` is
/// `a = (3a* + b*)/4 = 5Φ/(16π)`: sky = 5Φ/(8π), ground = 0.
#[test]
fn hemispheric_fit_keeps_colours_non_negative() {
    let dir = Vec3::new(-0.2, 1.0, 0.1).normalize();
    let radius = 0.25f64.to_radians();
    let sun = Vec3::splat(1.0e4);
    let env = Procedural::Sun {
        sky: Vec3::ZERO,
        sun,
        direction: dir,
        angular_radius: radius,
    }
    .environment(2);
    let power = 1.0e4 * 2.0 * PI * (1.0 - radius.cos());
    match fit::fit_model(&env, AmbientKind::Hemispheric, &options()).unwrap() {
        AmbientModel::Hemispheric {
            sky,
            ground,
            direction,
        } => {
            let want = 5.0 * power / (8.0 * PI);
            assert!(
                (sky.x as f64 / want - 1.0).abs() < 1e-4,
                "sky {sky} vs {want}"
            );
            assert_eq!(ground, Vec3::ZERO);
            assert!(direction.angle_between(dir) < 1e-4);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn texel_solid_angles_sum_to_four_pi() {
    for size in [1, 2, 7, 64] {
        let c = Cubemap::filled(size, Vec3::ONE);
        let sum: f64 = c.texels().map(|t| t.solid_angle).sum();
        assert!((sum - 4.0 * PI).abs() < 1e-12, "size {size}: {sum}");
    }
    // One texel of a 1² face is a sixth of the sphere.
    assert!((cubemap::texel_solid_angle(1, 0, 0) - 4.0 * PI / 6.0).abs() < 1e-15);
    for (w, h) in [(256, 128), (7, 3), (1, 1)] {
        let img = Equirect::from_fn(w, h, |_| Vec3::ONE);
        let sum = Environment::from_equirect(&img).total_solid_angle();
        assert!((sum - 4.0 * PI).abs() < 1e-12, "{w}x{h}: {sum}");
    }
}

/// A cube with unrelated values in every texel (a fixed LCG).
fn noisy_cube(size: u32) -> Cubemap {
    let mut state = 12345u64;
    let mut c = Cubemap::filled(size, Vec3::ZERO);
    for f in &mut c.faces {
        for v in f.iter_mut() {
            let mut next = || {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (state >> 40) as f32 / (1u64 << 24) as f32
            };
            *v = Vec3::new(next(), next(), next());
        }
    }
    c
}

#[test]
fn seamless_sampling_is_continuous_across_edges_and_corners() {
    let c = noisy_cube(5);
    let eps = 1e-9;
    // Every edge: two axes at ±1, the third varies; approach from either face.
    for a in 0..3 {
        for sa in [-1.0, 1.0] {
            for sb in [-1.0, 1.0] {
                for t in [-0.93, -0.4, 0.0, 0.37, 0.81] {
                    let (b, k) = ((a + 1) % 3, (a + 2) % 3);
                    let mut p = DVec3::ZERO;
                    p[a] = sa;
                    p[b] = sb;
                    p[k] = t;
                    let (mut from_a, mut from_b) = (p, p);
                    from_a[b] *= 1.0 - eps; // on face a
                    from_b[a] *= 1.0 - eps; // on face b
                    let (va, vb) = (c.sample_f64(from_a), c.sample_f64(from_b));
                    assert_ne!(
                        cubemap::face_coords(from_a).0,
                        cubemap::face_coords(from_b).0
                    );
                    assert!(
                        (va - vb).abs().max_element() < 1e-6,
                        "edge at {p}: {va} vs {vb}"
                    );
                    let on = c.sample_f64(p);
                    assert!((on - va).abs().max_element() < 1e-6, "on the edge {p}");
                }
            }
        }
    }
    // Every corner, from its three faces.
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                let p = DVec3::new(sx, sy, sz);
                let vals: Vec<DVec3> = (0..3)
                    .map(|a| {
                        let mut q = p * (1.0 - eps);
                        q[a] = p[a];
                        c.sample_f64(q)
                    })
                    .collect();
                for v in &vals[1..] {
                    assert!(
                        (*v - vals[0]).abs().max_element() < 1e-6,
                        "corner {p}: {vals:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn constant_cube_samples_the_constant_everywhere_and_texel_centres_exactly() {
    let k = Vec3::new(0.25, 1.5, 3.0);
    for size in [1, 2, 5] {
        let c = Cubemap::filled(size, k);
        for n in test_normals().into_iter().chain([
            DVec3::ONE,
            DVec3::new(1.0, -1.0, 0.3),
            DVec3::new(0.0, 1.0, 1.0),
        ]) {
            assert!(
                (c.sample(n.as_vec3()) - k).abs().max_element() < 1e-6,
                "{size} {n}"
            );
        }
    }
    let c = noisy_cube(4);
    for t in c.texels() {
        assert!(
            (c.sample_f64(t.dir).as_vec3() - t.value)
                .abs()
                .max_element()
                < 1e-6
        );
    }
}

#[test]
fn cube_face_selection_follows_the_vulkan_table() {
    // Major axis → face; texel (0, 0) is at sc = tc = −1 (s = t = 0).
    let cases = [
        (0, DVec3::new(1.0, 1.0, 1.0)),   // +X: sc = −rz, tc = −ry
        (1, DVec3::new(-1.0, 1.0, -1.0)), // −X: sc = +rz, tc = −ry
        (2, DVec3::new(-1.0, 1.0, -1.0)), // +Y: sc = +rx, tc = +rz
        (3, DVec3::new(-1.0, -1.0, 1.0)), // −Y: sc = +rx, tc = −rz
        (4, DVec3::new(-1.0, 1.0, 1.0)),  // +Z: sc = +rx, tc = −ry
        (5, DVec3::new(1.0, 1.0, -1.0)),  // −Z: sc = −rx, tc = −ry
    ];
    for (face, corner) in cases {
        let d = cubemap::texel_dir(64, face, 0, 0);
        assert!(
            d.angle_between(corner.normalize()) < 0.03,
            "face {face}: {d}"
        );
        assert_eq!(cubemap::face_coords(d).0, face);
    }
}

#[test]
fn equirect_mapping_follows_the_conventions() {
    assert!(equirect::uv_to_dir(0.5, 0.5).distance(-DVec3::Z) < 1e-15);
    assert!(equirect::uv_to_dir(0.75, 0.5).distance(DVec3::X) < 1e-15);
    assert!(equirect::uv_to_dir(0.25, 0.5).distance(-DVec3::X) < 1e-15);
    assert!(equirect::uv_to_dir(0.3, 0.0).distance(DVec3::Y) < 1e-15);
    let img = Equirect::from_fn(16, 8, |d| d.as_vec3());
    assert!(
        img.pixel(0, 0).y > 0.98 && img.pixel(5, 7).y < -0.98,
        "row 0 is the zenith"
    );
    for (u, v) in [(0.1, 0.2), (0.6, 0.9), (0.99, 0.5)] {
        let (u2, v2) = equirect::dir_to_uv(equirect::uv_to_dir(u, v));
        assert!((u - u2).abs() < 1e-12 && (v - v2).abs() < 1e-12);
    }
    // Cube ↔ equirect resampling of a smooth function.
    let cube = Cubemap::from_fn(32, |d| Vec3::new(d.x as f32, d.y as f32, 1.0));
    let eq = resample::cubemap_to_equirect(&cube, 64);
    assert_eq!((eq.width, eq.height), (64, 32));
    for j in 0..32 {
        for i in 0..64 {
            let d = eq.pixel_dir(i, j);
            assert!((eq.pixel(i, j).x as f64 - d.x).abs() < 0.01);
        }
    }
    let back = resample::equirect_to_cubemap(&eq, 8, 4);
    for t in back.texels() {
        assert!((t.value.y as f64 - t.dir.y).abs() < 0.02, "{t:?}");
    }
}

#[test]
fn nnls_solves_a_known_problem_exactly() {
    // x* = (1, 2, 0) with residual r = (−1, −1, −3, 1): Aᵀr = (0, 0, −2), so the KKT
    // conditions hold with x3 at its bound (unconstrained LS would make x3 negative).
    let a = vec![
        vec![1.0, 0.0, 0.0],
        vec![0.0, 1.0, 0.0],
        vec![0.0, 0.0, 1.0],
        vec![1.0, 1.0, 1.0],
    ];
    let b = [0.0, 1.0, -3.0, 4.0];
    let x = nnls(&a, &b).unwrap();
    for (got, want) in x.iter().zip([1.0, 2.0, 0.0]) {
        assert!((got - want).abs() < 1e-12, "{x:?}");
    }
    // Identity with a negative target: clamps that variable.
    let id = vec![vec![1.0, 0.0], vec![0.0, 1.0]];
    assert_eq!(nnls(&id, &[3.0, -2.0]).unwrap(), vec![3.0, 0.0]);
    assert!(nnls(&id, &[1.0]).is_err());
}

#[test]
fn irradiance_filter_of_a_constant_is_the_constant() {
    let k = Vec3::new(0.4, 0.6, 2.0);
    // Midpoint quadrature of the clamped cosine: relative error ≈ 3e-5 at 32², 1.3e-5 at 64².
    let env = Environment::from_cubemap(&Cubemap::filled(64, k));
    let irr = irradiance::irradiance_cubemap(&env, 8);
    for t in irr.texels() {
        assert!(rel(t.value.as_dvec3(), k.as_dvec3()) < 2e-5, "{t:?}");
    }
    let l = sh::project(&env);
    let from_sh = irradiance::irradiance_cubemap_from_sh9(&l, 4);
    for t in from_sh.texels() {
        assert!(rel(t.value.as_dvec3(), k.as_dvec3()) < 1e-5, "{t:?}");
    }
}

#[test]
fn fit_result_serializes_with_the_scene_file_keys() {
    let env = Procedural::SkyGround {
        sky: Vec3::ONE,
        ground: Vec3::splat(0.5),
        up: Vec3::Y,
    }
    .environment(8);
    let opts = options();
    let keys = |kind| {
        let r = fit::fit(&env, kind, &opts).unwrap();
        let v = serde_json::to_value(&r).unwrap();
        assert_eq!(v["model"], kind.name());
        for k in ["relative_rmse", "max_error", "min_value"] {
            assert!(v["error"][k].is_number(), "{v}");
        }
        v
    };
    assert_eq!(
        keys(AmbientKind::Sh9)["coefficients"]
            .as_array()
            .unwrap()
            .len(),
        9
    );
    assert_eq!(
        keys(AmbientKind::Sh4)["coefficients"]
            .as_array()
            .unwrap()
            .len(),
        4
    );
    assert_eq!(
        keys(AmbientKind::Constant)["color"]
            .as_array()
            .unwrap()
            .len(),
        3
    );
    let h = keys(AmbientKind::Hemispheric);
    for k in ["sky", "ground", "direction"] {
        assert_eq!(h[k].as_array().unwrap().len(), 3);
    }
    let s = keys(AmbientKind::SixDirection);
    for k in ambit::lighting::SIX_DIRECTION_KEYS {
        assert_eq!(s[k].as_array().unwrap().len(), 3, "{k}");
    }
    assert!(fit::fit(&env, AmbientKind::None, &opts).is_err());
}

#[test]
fn bad_environment_files_fail_with_one_line_errors_naming_the_file() {
    let dir = ambit::testdata::Scratch::new("lighting");
    // A 4x2 EXR with a NaN at pixel (3, 1).
    let mut data = vec![0.5f32; 4 * 2 * 3];
    data[(4 + 3) * 3 + 1] = f32::NAN;
    let path = dir.join("nan.exr");
    image::DynamicImage::ImageRgb32F(image::Rgb32FImage::from_raw(4, 2, data).unwrap())
        .save(&path)
        .unwrap();
    let err = io::load(&path).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, EnvironmentError::NonFinite { .. }), "{msg}");
    assert!(
        msg.contains("nan.exr") && msg.contains("pixel (3, 1)") && !msg.contains('\n'),
        "{msg}"
    );
    // Garbage KTX, missing file, unknown extension.
    let ktx = dir.join("bad.ktx2");
    std::fs::write(&ktx, b"not a ktx").unwrap();
    let msg = io::load(&ktx).unwrap_err().to_string();
    assert!(
        msg.contains("bad.ktx2") && msg.contains("identifier"),
        "{msg}"
    );
    let msg = io::load(&dir.join("missing.hdr")).unwrap_err().to_string();
    assert!(msg.contains("missing.hdr"), "{msg}");
    assert!(matches!(
        io::load(&dir.join("x.png")),
        Err(EnvironmentError::Extension { .. })
    ));
}

#[test]
fn six_face_images_load_in_vulkan_order() {
    let dir = ambit::testdata::Scratch::new("faces");
    let cube = Cubemap::from_fn(3, |d| Vec3::new(d.x as f32, d.y as f32, d.z as f32 + 2.0));
    let mut paths = Vec::new();
    for (face, name) in cubemap::FACE_NAMES.iter().enumerate() {
        let data: Vec<f32> = cube.faces[face].iter().flat_map(|v| v.to_array()).collect();
        let path = dir.join(format!("face{name}.exr"));
        image::DynamicImage::ImageRgb32F(image::Rgb32FImage::from_raw(3, 3, data).unwrap())
            .save(&path)
            .unwrap();
        paths.push(path);
    }
    let refs: [&std::path::Path; 6] = std::array::from_fn(|k| paths[k].as_path());
    let loaded = io::load_faces(refs).unwrap();
    assert_eq!(loaded, cube);
    // A face of another size is an error naming that file.
    let small = dir.join("small.exr");
    image::DynamicImage::ImageRgb32F(image::Rgb32FImage::new(2, 2))
        .save(&small)
        .unwrap();
    let mut bad = refs;
    bad[4] = &small;
    let msg = io::load_faces(bad).unwrap_err().to_string();
    assert!(msg.contains("small.exr") && msg.contains("2x2"), "{msg}");
}

/// A procedural sun (a disc of radius α on a constant sky) has the closed-form irradiance of
/// a uniform disc wholly above the horizon: `E/π = sky + (sun − sky) sin²α cos θ_c`, θ_c the
/// angle between the normal and the disc's centre. The ring quadrature is exact in `cos θ`;
/// the sky is black so that the sky cube's own quadrature error (~1e-5 at face size 8) stays out.
#[test]
fn procedural_sun_irradiance_matches_the_disc_closed_form() {
    let (sky, sun, alpha) = (Vec3::ZERO, Vec3::new(5000.0, 4000.0, 3000.0), 0.05f64);
    let direction = Vec3::new(0.3, 1.0, -0.2);
    let env = Procedural::Sun {
        sky,
        sun,
        direction,
        angular_radius: alpha,
    }
    .environment(8);
    let axis = direction.as_dvec3().normalize();
    let (t1, _) = axis.any_orthonormal_pair();
    for theta_c in [0.0f64, 0.5, 1.2] {
        let n = axis * theta_c.cos() + t1 * theta_c.sin();
        let got = exact_irradiance(&env, n);
        let want = sky.as_dvec3() + (sun - sky).as_dvec3() * alpha.sin().powi(2) * theta_c.cos();
        let err = ((got - want).abs() / want).max_element();
        assert!(err < 1e-9, "θ_c = {theta_c}: {got} vs {want} ({err:e})");
    }
}
