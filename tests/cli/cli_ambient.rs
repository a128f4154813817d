//! `ambit ambient fit` and `ambit ambient probe` end to end: the fit prints the scene file's
//! keys, the probe renders the model, the exact E/π and their difference consistently, and
//! bad environments fail cleanly.

use crate::support::{ambit, temp_dir};
use std::path::Path;
use std::process::Command;

use ambit::frame::Frame;
use glam::Vec4;

/// A 64×32 equirect EXR: sky `(0.8, 0.6, 0.4)` above the horizon, ground `(0.1, 0.2, 0.3)`.
fn write_sky_ground(path: &Path) {
    let (w, h) = (64u32, 32u32);
    let mut f = Frame::filled(w, h, Vec4::ZERO);
    for j in 0..h {
        for i in 0..w {
            let c = if j < h / 2 {
                Vec4::new(0.8, 0.6, 0.4, 1.0)
            } else {
                Vec4::new(0.1, 0.2, 0.3, 1.0)
            };
            f.pixels[(j * w + i) as usize] = c;
        }
    }
    f.save_exr(path).unwrap();
}

fn run_ok(c: &mut Command) -> String {
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn fit_prints_scene_file_keys_that_load_back_as_the_same_model() {
    let dir = temp_dir("fit");
    let env = dir.join("sky.exr");
    write_sky_ground(&env);
    for model in ["constant", "hemispheric", "sh4", "sh9", "six_direction"] {
        let json = run_ok(
            ambit()
                .args(["ambient", "fit", "--model", model, "--json", "--env"])
                .arg(&env),
        );
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(v["model"], model);
        let err = &v["error"];
        // The text form is a valid [ambient] table; loading it gives the model the fit printed.
        let text = run_ok(
            ambit()
                .args(["ambient", "fit", "--model", model, "--env"])
                .arg(&env),
        );
        let scene_text = format!(
            "[camera]\nprojection = \"orthographic\"\nposition = [0.0, 0.0, 5.0]\ntarget = [0.0, 0.0, 0.0]\nhalf_height = 1.0\n{}",
            text.lines().filter(|l| !l.starts_with('#')).collect::<Vec<_>>().join("\n")
        );
        let scene = ambit::scene::parse_scene(&scene_text, "fit.toml".as_ref(), ".".as_ref())
            .and_then(|d| d.resolve())
            .unwrap_or_else(|e| panic!("{model}: {e}\n{scene_text}"));
        let ambit::scene::Ambient::Model(m) = scene.ambient else {
            panic!("{model}")
        };
        let direct = ambit::scene::parse_scene(
            &format!(
                "[camera]\nprojection = \"orthographic\"\nposition = [0.0, 0.0, 5.0]\ntarget = [0.0, 0.0, 0.0]\nhalf_height = 1.0\n[ambient]\nmodel = \"{model}\"\nenvironment = \"{}\"",
                env.display()
            ),
            "fit.toml".as_ref(),
            ".".as_ref(),
        ).and_then(|d| d.resolve())
        .unwrap();
        let ambit::scene::Ambient::Model(fitted) = direct.ambient else {
            panic!("{model}")
        };
        for n in [
            glam::Vec3::X,
            glam::Vec3::Y,
            glam::Vec3::NEG_Y,
            glam::Vec3::new(0.6, 0.0, 0.8),
        ] {
            assert!(
                (m.eval(n) - fitted.eval(n)).abs().max_element() < 1e-6,
                "{model} at {n}"
            );
        }
        // Sky over ground gives exactly E/π = a + b·n_y (a = (sky + ground)/2,
        // b = (sky − ground)/2), mean square a² + b²/3 over the sphere. The constant fit `a`
        // leaves b·n_y (mean square b²/3); the six-direction fit leaves b(y − 5y|y|/4) (mean
        // square b²/48, tests/independent_checks.rs); the others reproduce it (< 1e-2 below).
        let residual = match model {
            "constant" => Some(1.0 / 3.0),
            "six_direction" => Some(1.0 / 48.0),
            _ => None,
        };
        if let Some(r) = residual {
            let (sky, ground) = ([0.8, 0.6, 0.4], [0.1, 0.2, 0.3]);
            let (mut num, mut den) = (0.0, 0.0);
            for c in 0..3 {
                let (a, b) = ((sky[c] + ground[c]) / 2.0, (sky[c] - ground[c]) / 2.0);
                num += ambit::lighting::fit::LUMINANCE[c] * b * b * r;
                den += ambit::lighting::fit::LUMINANCE[c] * (a * a + b * b / 3.0);
            }
            // And the printed model itself: `a` everywhere (constant), or `a` on ±x, ±z and
            // `a ± 5b/4` on ±y (six-direction).
            for (n, s) in [
                (glam::Vec3::X, 0.0),
                (glam::Vec3::Y, 1.0),
                (glam::Vec3::NEG_Y, -1.0),
            ] {
                let got = m.eval(n);
                for c in 0..3 {
                    let (a, b) = ((sky[c] + ground[c]) / 2.0, (sky[c] - ground[c]) / 2.0);
                    let want = if model == "constant" {
                        a
                    } else {
                        a + s * 1.25 * b
                    };
                    assert!(
                        (f64::from(got[c]) - want).abs() < 1e-2,
                        "{model} at {n}: {got} vs closed form {want}"
                    );
                }
            }
            let want = (num / den).sqrt();
            let got = err["relative_rmse"].as_f64().unwrap();
            assert!(
                (got - want).abs() < 0.03 * want,
                "{model}: relative RMSE {got} vs closed form {want}"
            );
        }
        // Sky/ground: hemispheric, SH4 and SH9 reproduce the exact E/π closely.
        if ["hemispheric", "sh4", "sh9"].contains(&model) {
            assert!(
                err["relative_rmse"].as_f64().unwrap() < 1e-2,
                "{model}: {err}"
            );
        }
    }
}

#[test]
fn probe_model_exact_and_error_agree() {
    let dir = temp_dir("probe");
    let env = dir.join("sky.exr");
    write_sky_ground(&env);
    let (model, exact, error) = (dir.join("m.exr"), dir.join("x.exr"), dir.join("e.exr"));
    for (flag, out) in [
        (None, &model),
        (Some("--exact"), &exact),
        (Some("--error"), &error),
    ] {
        let mut c = ambit();
        c.args([
            "ambient", "probe", "--model", "sh9", "--width", "32", "--env",
        ])
        .arg(&env)
        .arg("--out")
        .arg(out);
        if let Some(f) = flag {
            c.arg(f);
        }
        run_ok(&mut c);
    }
    let [m, x, e] = [&model, &exact, &error].map(|p| Frame::load(p).unwrap());
    assert_eq!((m.width, m.height), (32, 16));
    for ((a, b), d) in m.pixels.iter().zip(&x.pixels).zip(&e.pixels) {
        assert!(((*a - *b).truncate() - d.truncate()).abs().max_element() < 1e-5);
        // SH9 of a sky/ground split is within 2% of the exact irradiance everywhere.
        assert!(
            ((*a - *b).truncate().abs() / b.truncate()).max_element() < 0.02,
            "{a} vs {b}"
        );
    }
    // The zenith row sees mostly sky: E/π there is close to the sky colour.
    let top = x.at(0, 0);
    assert!(top.x > 0.7 && top.x < 0.8, "{top}");
}

#[test]
fn non_finite_environment_fails_naming_the_file_and_writes_nothing() {
    let dir = temp_dir("nan");
    let env = dir.join("bad.exr");
    let mut f = Frame::filled(8, 4, Vec4::ONE);
    f.pixels[5] = Vec4::new(f32::NAN, 0.0, 0.0, 1.0);
    f.save_exr(&env).unwrap();
    let out = dir.join("p.exr");
    let o = ambit()
        .args(["ambient", "probe", "--model", "sh9", "--env"])
        .arg(&env)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("bad.exr") && !err.contains("panicked"),
        "{err}"
    );
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(!out.exists());
}

#[test]
fn fit_window_scales_sh_bands_as_asked() {
    let dir = temp_dir("window");
    let env = dir.join("sky.exr");
    write_sky_ground(&env);
    let coefficients = |extra: &[&str]| -> Vec<[f64; 3]> {
        let json = run_ok(
            ambit()
                .args(["ambient", "fit", "--model", "sh9", "--json", "--env"])
                .arg(&env)
                .args(extra),
        );
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        serde_json::from_value(v["coefficients"].clone()).unwrap()
    };
    let plain = coefficients(&[]);
    let windowed = coefficients(&["--window", "bands:1,0.5,0.25"]);
    // Lecture order c00, c11, c1-1, c10 (band 1), then band 2.
    for (k, factor) in [(0, 1.0), (1, 0.5), (2, 0.5), (3, 0.5), (4, 0.25), (8, 0.25)] {
        for c in 0..3 {
            assert!(
                (windowed[k][c] - plain[k][c] * factor).abs() < 1e-6,
                "coefficient {k}"
            );
        }
    }
    let o = ambit()
        .args([
            "ambient", "fit", "--model", "sh9", "--window", "cosine:2", "--env",
        ])
        .arg(&env)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--window cosine:2"));
}

#[test]
fn a_folder_of_six_faces_is_an_environment() {
    let dir = temp_dir("faces");
    let faces = dir.join("cube");
    std::fs::create_dir_all(&faces).unwrap();
    // +Y (py) bright, every other face dim: the constant fit is the solid-angle mean.
    for stem in ambit::lighting::io::FACE_STEMS {
        let v = if stem == "py" { 0.9 } else { 0.3 };
        Frame::filled(8, 8, Vec4::new(v, v, v, 1.0))
            .save_exr(&faces.join(format!("{stem}.exr")))
            .unwrap();
    }
    let json = run_ok(
        ambit()
            .args(["ambient", "fit", "--model", "constant", "--json", "--env"])
            .arg(&faces),
    );
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let mean = v["color"][0].as_f64().unwrap();
    assert!((mean - (0.9 + 5.0 * 0.3) / 6.0).abs() < 1e-6, "{mean}");
    // A missing face is named.
    std::fs::remove_file(faces.join("nz.exr")).unwrap();
    let o = ambit()
        .args(["ambient", "fit", "--model", "constant", "--env"])
        .arg(&faces)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no nz.hdr, nz.exr or nz.png"));
}

#[test]
fn probe_of_a_scene_equals_probe_of_its_environment() {
    let dir = temp_dir("probescene");
    let env = dir.join("sky.exr");
    write_sky_ground(&env);
    let scene = dir.join("s.toml");
    std::fs::write(
        &scene,
        "[camera]\nprojection = \"perspective\"\nposition = [0.0, 0.0, 5.0]\ntarget = [0.0, 0.0, 0.0]\nfov_y_degrees = 40.0\n[ambient]\nmodel = \"cubemap\"\nenvironment = \"sky.exr\"\nresolution = 8\n",
    )
    .unwrap();
    let (a, b) = (dir.join("a.exr"), dir.join("b.exr"));
    run_ok(
        ambit()
            .args(["ambient", "probe", "--width", "32", "--scene"])
            .arg(&scene)
            .arg("--out")
            .arg(&a),
    );
    run_ok(
        ambit()
            .args([
                "ambient",
                "probe",
                "--width",
                "32",
                "--model",
                "cubemap",
                "--resolution",
                "8",
                "--env",
            ])
            .arg(&env)
            .arg("--out")
            .arg(&b),
    );
    let (fa, fb) = (Frame::load(&a).unwrap(), Frame::load(&b).unwrap());
    assert_eq!(fa, fb);
    // A 8² irradiance cube of a sky/ground split: the zenith sees (nearly) the sky colour.
    assert!((fa.at(0, 0).x - 0.8).abs() < 0.06, "{}", fa.at(0, 0));
}

#[test]
fn cubemap_from_sh9_is_as_accurate_as_sh9_and_the_exact_filter_better() {
    let dir = temp_dir("fromsh9");
    let env = dir.join("sky.exr");
    write_sky_ground(&env);
    let rmse = |args: &[&str]| -> f64 {
        let json = run_ok(
            ambit()
                .args(["ambient", "fit", "--json", "--env"])
                .arg(&env)
                .args(args),
        );
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        v["error"]["relative_rmse"].as_f64().unwrap()
    };
    let sh9 = rmse(&["--model", "sh9"]);
    let from_sh9 = rmse(&["--model", "cubemap", "--from-sh9", "--resolution", "32"]);
    let exact = rmse(&["--model", "cubemap", "--resolution", "32"]);
    // Sampling the SH9 irradiance into a cube adds only bilinear error on top of SH9's own.
    assert!(
        (from_sh9 - sh9).abs() < 0.25 * sh9 + 1e-3,
        "sh9 {sh9}, from sh9 {from_sh9}"
    );
    assert!(exact < from_sh9, "exact {exact}, from sh9 {from_sh9}");
}
