//! Checks against expectations derived on paper, not from the code under test: the
//! six-direction least-squares fit of a linear environment (closed form), its evaluation and
//! its report; six face files of six distinct colours seen at their axes (Vulkan's face order
//! and the solid angles of a cube's faces, closed form), on the CPU and through the GPU
//! filter and probe (validation required).

use crate::common;

use std::f64::consts::PI;
use std::path::Path;

use ambit::lighting::fit::{fit, FitOptions, LUMINANCE};
use ambit::lighting::io;
use ambit::lighting::irradiance::exact_irradiance;
use ambit::lighting::util::fibonacci_sphere;
use ambit::lighting::{AmbientKind, AmbientModel};
use ambit::lighting::{Environment, Sample};
use glam::{DVec3, Vec3};

/// Radiance `a + b·(ω_x, ω_y, ω_z)`: red varies along x, green along y, blue along z.
const A: DVec3 = DVec3::new(1.0, 0.8, 0.6);
const B: DVec3 = DVec3::new(0.6, -0.5, 0.4);

/// The linear environment on a dense Fibonacci sphere (each sample `4π/n` sr).
fn linear_env(n: usize) -> Environment {
    let samples = fibonacci_sphere(n)
        .into_iter()
        .map(|dir| Sample {
            dir,
            solid_angle: 4.0 * PI / n as f64,
            radiance: A + B * dir,
        })
        .collect();
    Environment::from_samples(samples)
}

/// The six-direction least-squares fit of `E/π = a + k·n_y` (`k = 2b/3`, the band-1 factor
/// `2π/3` over π), worked by hand. Over the sphere `n_y` is uniform on [−1, 1] with measure
/// `2π dy`, and `n_x² + n_z² = 1 − n_y²`, so by symmetry `c±x = c±z = h` and the normal
/// equations in `(h, c+y, c−y)` are
/// `16h/15 + 2(c+y + c−y)/15 = 4a/3`, `2h/15 + c±y/5 = a/3 ± k/4`,
/// solved by `h = a`, `c±y = a ± 5k/4 = a ± 5b/6` (non-negative here, so NNLS = least squares).
/// The residual `k(y − 5y|y|/4)` has mean square `k²/48` over the sphere, against the
/// target's `a² + k²/3`.
fn closed_form_colours() -> [DVec3; 6] {
    let d = B * 5.0 / 6.0;
    [
        DVec3::new(A.x + d.x, A.y, A.z),
        DVec3::new(A.x - d.x, A.y, A.z),
        DVec3::new(A.x, A.y + d.y, A.z),
        DVec3::new(A.x, A.y - d.y, A.z),
        DVec3::new(A.x, A.y, A.z + d.z),
        DVec3::new(A.x, A.y, A.z - d.z),
    ]
}

#[test]
fn six_direction_fit_of_a_linear_environment_matches_its_closed_form() {
    let env = linear_env(40_000);
    let options = FitOptions {
        six_direction_resolution: 16,
        report_normals: 4000,
        ..FitOptions::default()
    };
    let result = fit(&env, AmbientKind::SixDirection, &options).unwrap();
    let AmbientModel::SixDirection(colours) = &result.model else {
        panic!("not six-direction: {:?}", result.model);
    };
    let expected = closed_form_colours();
    for (k, (got, want)) in colours.iter().zip(&expected).enumerate() {
        let err = (got.as_dvec3() - *want).abs().max_element();
        assert!(err < 5e-3, "colour {k}: {got} vs closed form {want}");
    }
    // Evaluation: l_A(n) = a + (5k/4)·n_c|n_c| per channel c (its own axis).
    let k = B * 2.0 / 3.0;
    for n in fibonacci_sphere(200) {
        let got = result.model.eval(n.as_vec3()).as_dvec3();
        let want = A + k * 1.25 * n * n.abs();
        assert!(
            (got - want).abs().max_element() < 5e-3,
            "at {n}: {got} vs {want}"
        );
    }
    // The report: relative RMSE sqrt(Σ w k²/48 / Σ w (a² + k²/3)).
    let (mut num, mut den) = (0.0, 0.0);
    for c in 0..3 {
        num += LUMINANCE[c] * k[c] * k[c] / 48.0;
        den += LUMINANCE[c] * (A[c] * A[c] + k[c] * k[c] / 3.0);
    }
    let want = (num / den).sqrt();
    let got = result.report.relative_rmse;
    assert!(
        (got - want).abs() < 0.02 * want,
        "relative RMSE {got} vs {want}"
    );
    // Largest error: |k(y − 5y|y|/4)| is largest at the poles, |k|/4 (k/5 at y = 2/5).
    let max_error = k.abs().max_element() / 4.0;
    let got = result.report.max_error;
    assert!(
        (got - max_error).abs() < 0.05 * max_error,
        "max error {got} vs {max_error}"
    );
    assert!(result.report.min_value > 0.0);
}

/// Fraction of the cosine-weighted irradiance at a face's axis that comes from that face,
/// `(1/π)∫ cos θ dω` over the face: four times the form factor of a unit square at unit
/// distance seen from its corner, `(1/2π)·2·(1/√2)·atan(1/√2)`. Each of the four adjacent
/// faces gives `(1 − own)/4`, the opposite face nothing.
fn own_face_weight() -> f64 {
    4.0 / (2.0 * PI) * 2.0 * 0.5f64.sqrt() * 0.5f64.sqrt().atan()
}

/// Face colours by file name, all distinct in every pair.
const FACES: [(&str, [f32; 3]); 6] = [
    ("px", [1.0, 0.1, 0.1]),
    ("nx", [0.1, 1.0, 0.1]),
    ("py", [0.1, 0.1, 1.0]),
    ("ny", [1.0, 1.0, 0.1]),
    ("pz", [0.1, 1.0, 1.0]),
    ("nz", [1.0, 0.1, 1.0]),
];

/// `E/π` at the axis of face `f` (order +x, −x, +y, −y, +z, −z) of a cube whose faces are
/// uniformly `FACES[..].1`.
pub fn axis_irradiance(f: usize) -> DVec3 {
    let own = own_face_weight();
    let side = (1.0 - own) / 4.0;
    let opposite = f ^ 1;
    let mut e = DVec3::ZERO;
    for (g, (_, c)) in FACES.iter().enumerate() {
        let w = if g == f {
            own
        } else if g == opposite {
            0.0
        } else {
            side
        };
        e += Vec3::from(*c).as_dvec3() * w;
    }
    e
}

/// Writes the six face files into a folder of the calling test's own (`test`): the tests run
/// in parallel threads of one process, and each folder goes when its test is done with it.
fn face_dir(test: &str) -> ambit::testdata::Scratch {
    let dir = ambit::testdata::Scratch::new(&format!("six-faces-{test}"));
    for (name, c) in FACES {
        let data: Vec<f32> = (0..32 * 32).flat_map(|_| c).collect();
        image::DynamicImage::ImageRgb32F(image::Rgb32FImage::from_raw(32, 32, data).unwrap())
            .save(dir.join(format!("{name}.exr")))
            .unwrap();
    }
    dir
}

#[test]
fn six_face_files_are_seen_at_their_axes() {
    assert!((own_face_weight() - 0.554_126).abs() < 1e-6);
    let dir = face_dir("cpu");
    let cube = io::load_face_folder(Path::new(&dir)).unwrap();
    let env = Environment::from_cubemap(&cube);
    let axes = [
        DVec3::X,
        -DVec3::X,
        DVec3::Y,
        -DVec3::Y,
        DVec3::Z,
        -DVec3::Z,
    ];
    for (f, axis) in axes.iter().enumerate() {
        // The face's own texels, and the exact irradiance at its axis.
        let (name, c) = FACES[f];
        assert_eq!(cube.texel(f, 7, 20), Vec3::from(c), "{name}");
        let got = exact_irradiance(&env, *axis);
        let want = axis_irradiance(f);
        assert!(
            (got - want).abs().max_element() < 1e-3,
            "{name} at {axis}: {got} vs closed form {want}"
        );
    }
}

/// The same face files through the GPU: the compute filter's irradiance cube (odd face size,
/// so each face's centre texel looks exactly down its axis) and the probe pass sampling it at
/// the equirect pixels whose centres are exactly ±X.
#[test]
fn six_face_files_are_seen_at_their_axes_on_the_gpu() {
    use ambit::render::irradiance::{read_cube, IrradianceFilter};
    use ambit::render::probe::AmbientProbe;
    let dir = face_dir("gpu");
    let env = Environment::from_cubemap(&io::load_face_folder(&dir).unwrap());
    drop(dir);
    let (width, height) = (130u32, 65u32);
    let (cube, probe) = common::with_gpu(|gpu| {
        let filter = IrradianceFilter::new(gpu).unwrap();
        let image = filter.run(gpu, &env, 9).unwrap();
        let cube = read_cube(gpu, &image).unwrap();
        let probe = AmbientProbe::new(gpu)
            .unwrap()
            .render_cube(gpu, &image, width)
            .unwrap();
        (cube, probe)
    });
    assert_eq!((probe.width, probe.height), (width, height));
    for (f, (name, _)) in FACES.iter().enumerate() {
        let got = cube.texel(f, 4, 4).as_dvec3();
        let want = axis_irradiance(f);
        assert!(
            (got - want).abs().max_element() < 1e-3,
            "GPU cube face {name} centre: {got} vs closed form {want}"
        );
    }
    // u = 0.75 is +X, u = 0.25 is −X (conventions.md), v = 0.5 the horizon.
    for (f, i) in [(0usize, 97u32), (1, 32)] {
        let dir = ambit::lighting::image::equirect::Equirect::pixel_dir_of(width, height, i, 32);
        let axis = if f == 0 { DVec3::X } else { -DVec3::X };
        assert!((dir - axis).length() < 1e-12, "{dir}");
        let got = probe.at(i, 32).truncate().as_dvec3();
        let want = axis_irradiance(f);
        assert!(
            (got - want).abs().max_element() < 1e-3,
            "probe at {axis}: {got} vs closed form {want}"
        );
    }
}
