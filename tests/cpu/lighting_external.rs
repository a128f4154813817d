//! Image-based ambient against independent implementations: Probulator's SH L1/L2 and
//! Monte-Carlo irradiance renders of its five probes, and Filament cmgen's SH of
//! lightroom_14b. Skipped (with a message) when the shared test data is absent.

use std::path::{Path, PathBuf};

use ambit::lighting::fit::{self, CubemapMethod, FitOptions, Reference};
use ambit::lighting::image::equirect::Equirect;
use ambit::lighting::io;
use ambit::lighting::irradiance;
use ambit::lighting::sh::{self, Window};
use ambit::lighting::AmbientKind;
use ambit::lighting::Environment;
use glam::DVec3;

const PROBES: [(&str, &str); 5] = [
    ("grace", "Grace"),
    ("ennis", "Ennis"),
    ("pisa", "Pisa"),
    ("uffizi", "Uffizi"),
    ("wells", "Wells"),
];

fn probulator() -> Option<PathBuf> {
    ambit::testdata::dir().map(|d| d.join("probulator"))
}

fn load_probe(root: &Path, file: &str) -> (Equirect, Environment) {
    let img = io::load_equirect(&root.join(format!("probes/{file}.hdr"))).unwrap();
    assert_eq!((img.width, img.height), (256, 128));
    let env = Environment::from_equirect(&img);
    (img, env)
}

/// Probulator's 8-bit render: `u8(saturate(E/π)·255)`, truncated, linear, RGB.
fn load_report(root: &Path, probe: &str, name: &str) -> image::RgbImage {
    let path = root.join(format!("Reports/{probe}/{name}"));
    let img = image::open(&path).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (256, 128), "{}", path.display());
    img
}

/// Distance in 1/255 units of `v` from the truncation interval `[p, p+1)/255` of pixel value
/// `p`, after saturating `v` (0 inside).
fn outside_truncation(v: f64, p: u8) -> f64 {
    let x = v.clamp(0.0, 1.0) * 255.0;
    let p = p as f64;
    if p == 255.0 {
        (p - x).max(0.0)
    } else {
        (p - x).max(x - (p + 1.0)).max(0.0)
    }
}

/// Our SH L1 and L2 reconstructions against Probulator's, pixel by pixel, at each pixel's
/// centre direction: within the 8-bit truncation interval plus 1/255.
#[test]
fn probulator_sh_l1_and_l2_match_within_one_code() {
    let Some(root) = probulator() else { return };
    for (file, probe) in PROBES {
        let (img, env) = load_probe(&root, file);
        let l = sh::project(&env);
        let l1: sh::ShCoeffs = std::array::from_fn(|k| if k < 4 { l[k] } else { DVec3::ZERO });
        for (coeffs, name) in [(&l1, "irradianceSHL1.png"), (&l, "irradianceSHL2.png")] {
            let theirs = load_report(&root, probe, name);
            let (mut worst, mut over) = (0.0f64, 0);
            for j in 0..img.height {
                for i in 0..img.width {
                    let v = sh::irradiance_over_pi(coeffs, img.pixel_dir(i, j));
                    let p = theirs.get_pixel(i, j).0;
                    for c in 0..3 {
                        let d = outside_truncation(v[c], p[c]);
                        worst = worst.max(d);
                        if d > 1.0 {
                            over += 1;
                        }
                    }
                }
            }
            eprintln!("{probe} {name}: worst {worst:.3}/255 outside the truncation interval, {over} channel values over 1/255");
            assert_eq!(over, 0, "{probe} {name}: worst {worst:.3}/255");
            // Measured: at most 0.008/255 outside the interval (f32 vs f64 arithmetic).
            assert!(worst < 0.05, "{probe} {name}: worst {worst:.3}/255");
        }
    }
}

/// Our exact quadrature against Probulator's Monte-Carlo importance-sampled irradiance, on
/// every 4th pixel in each direction (2048 normals per probe). The MC noise dominates.
#[test]
fn probulator_monte_carlo_irradiance_matches_within_its_noise() {
    let Some(root) = probulator() else { return };
    for (file, probe) in PROBES {
        let (img, env) = load_probe(&root, file);
        let theirs = load_report(&root, probe, "irradianceMCIS.png");
        let mut pix = Vec::new();
        let mut normals = Vec::new();
        for j in (0..img.height).step_by(4) {
            for i in (0..img.width).step_by(4) {
                pix.push(theirs.get_pixel(i, j).0);
                normals.push(img.pixel_dir(i, j));
            }
        }
        let ours = irradiance::exact_irradiance_many(&env, &normals);
        let mut diffs: Vec<f64> = Vec::new();
        for (v, p) in ours.iter().zip(&pix) {
            for c in 0..3 {
                diffs.push(outside_truncation(v[c], p[c]));
            }
        }
        let rmse = (diffs.iter().map(|d| d * d).sum::<f64>() / diffs.len() as f64).sqrt();
        diffs.sort_by(f64::total_cmp);
        let p99 = diffs[diffs.len() * 99 / 100];
        let max = diffs[diffs.len() - 1];
        eprintln!("{probe} irradianceMCIS: RMSE {rmse:.3}/255, p99 {p99:.3}/255, max {max:.3}/255 outside truncation");
        // Pinned from the measured values (see the report): RMSE ≤ 1.5/255, p99 ≤ 5/255.
        assert!(
            rmse <= 1.5 && p99 <= 5.0,
            "{probe}: RMSE {rmse}, p99 {p99}, max {max}"
        );
    }
}

/// cmgen's 9 coefficients: `E/π` with the basis constants folded in, order
/// `L00, L1-1, L10, L11, L2-2, L2-1, L20, L21, L22`.
fn read_cmgen_sh(path: &Path) -> Vec<DVec3> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .filter_map(|line| {
            let inner = line.split_once('(')?.1.split_once(')')?.0;
            let v: Vec<f64> = inner
                .split(',')
                .map(|s| s.trim().parse().unwrap())
                .collect();
            Some(DVec3::new(v[0], v[1], v[2]))
        })
        .collect()
}

#[test]
fn filament_cmgen_sh_of_lightroom_14b_matches_after_its_window() {
    let Some(data) = ambit::testdata::dir() else {
        return;
    };
    let dir = data.join("filament-cmgen-ibl/lightroom_14b");
    let cube = io::load_ktx(&dir.join("lightroom_14b_ibl.ktx")).unwrap();
    assert_eq!(cube.size, 256);
    let theirs = read_cmgen_sh(&dir.join("sh.txt"));
    assert_eq!(theirs.len(), 9);
    let l = Window::BandScale([1.0, 0.9604, 0.8498])
        .apply(&sh::project(&Environment::from_cubemap(&cube)));
    let ours = sh::lecture_coefficients(&l);
    // Lecture order c00, c11 (x), c1-1 (y), c10 (z), c2-2 (xy), c2-1 (yz), c21 (zx),
    // c22 (x²−y²), c20 (3z²−1) ← cmgen's k0, k3, k1, k2, k4, k5, k7, k8, k6.
    let map = [0, 3, 1, 2, 4, 5, 7, 8, 6];
    let scale = theirs[0].max_element();
    let mut worst = 0.0f64;
    for (k, &m) in map.iter().enumerate() {
        let d = (ours[k] - theirs[m]).abs().max_element() / scale;
        eprintln!(
            "{}: ours {:.6} cmgen {:.6} (Δ {:.2e} of L00)",
            ambit::lighting::SH_KEYS[k],
            ours[k],
            theirs[m],
            d
        );
        worst = worst.max(d);
    }
    assert!(worst < 5e-4, "worst {worst:.2e} of L00");
}

/// Relative RMSE (luminance-weighted, `FitReport::relative_rmse`) of each model against the
/// exact irradiance on 2000 Fibonacci normals, per probe. Printed and written to
/// `$CARGO_TARGET_TMPDIR/lighting_probe_table.md`.
#[test]
fn probulator_model_accuracy_table() {
    let Some(root) = probulator() else { return };
    let opts = FitOptions {
        cubemap_resolution: 16,
        six_direction_resolution: 12,
        ..FitOptions::default()
    };
    let sh_cube = FitOptions {
        cubemap_method: CubemapMethod::FromSh9,
        ..opts
    };
    let columns: [(&str, AmbientKind, &FitOptions); 7] = [
        ("constant", AmbientKind::Constant, &opts),
        ("hemispheric", AmbientKind::Hemispheric, &opts),
        ("sh4", AmbientKind::Sh4, &opts),
        ("sh9", AmbientKind::Sh9, &opts),
        ("six_direction", AmbientKind::SixDirection, &opts),
        ("cubemap 16² exact", AmbientKind::Cubemap, &opts),
        ("cubemap 16² from SH9", AmbientKind::Cubemap, &sh_cube),
    ];
    let mut table = String::from("| probe |");
    for (name, _, _) in &columns {
        table += &format!(" {name} |");
    }
    table += "\n|---|";
    table += &"---|".repeat(columns.len());
    table += "\n";
    for (file, probe) in PROBES {
        let (_, env) = load_probe(&root, file);
        let reference = Reference::new(&env, 2000);
        table += &format!("| {probe} |");
        let mut rmse = Vec::new();
        for (_, kind, o) in &columns {
            let r = fit::fit_with_reference(&env, *kind, o, &reference).unwrap();
            table += &format!(" {:.4} |", r.report.relative_rmse);
            rmse.push(r.report.relative_rmse);
        }
        table += "\n";
        // Sanity: more terms fit better; the exact cube is near-perfect.
        assert!(
            rmse[3] <= rmse[2] && rmse[2] <= rmse[0],
            "{probe}: {rmse:?}"
        );
        assert!(rmse[1] <= rmse[0] + 1e-12, "{probe}: {rmse:?}");
        assert!(rmse[5] < 0.02, "{probe}: {rmse:?}");
    }
    eprintln!("relative RMSE vs exact E/π (luminance-weighted, 2000 Fibonacci normals)\n{table}");
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("lighting_probe_table.md");
    std::fs::write(&out, &table).unwrap();
    eprintln!("written to {}", out.display());
}
