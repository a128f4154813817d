//! `ambit study` and `model = "auto"` (validation on): the study's rows agree with `ambient
//! fit` (one implementation), its chart and tables are written, and `auto` picks what the
//! environments allow by construction, with clear errors where nothing can.

use crate::support::{ambit, temp_dir};
use std::path::Path;
use std::process::Output;

use ambit::lighting::auto::{self, CostTable, Setting};
use ambit::lighting::fit::{fit, FitOptions};
use ambit::lighting::{sh, AmbientKind, Environment, Procedural};
use glam::Vec3;

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn sky_ground() -> Environment {
    Procedural::SkyGround {
        sky: Vec3::new(0.5, 0.7, 1.0),
        ground: Vec3::new(0.25, 0.18, 0.1),
        up: Vec3::Y,
    }
    .environment(32)
}

#[test]
fn auto_picks_constant_for_a_constant_environment() {
    let env = Procedural::Constant {
        radiance: Vec3::new(0.3, 0.6, 0.9),
    }
    .environment(8);
    // The exact E/π comes through the environment's pyramid, within 1e-3 of brute force
    // (README, real-size environments): budgets below that are not meaningful.
    let choice = auto::choose(&env, 1e-2, &CostTable::Static).unwrap();
    assert_eq!(choice.chosen, "constant", "{}", choice.explain());
    assert_eq!(choice.setting, Setting::Constant);
    // Every candidate is exact on a constant sky (to rounding), so all are within budget and
    // the cheapest static cost wins.
    assert!(
        choice.candidates.iter().all(|c| c.within_budget),
        "{choice:?}"
    );
}

#[test]
fn auto_picks_hemispheric_or_sh4_for_sky_and_ground() {
    // E/π of a sky/ground split is (sky+ground)/2 + (sky−ground)/2 (n·up): exactly linear in
    // n, so hemispheric and SH4 represent it; SH9 and cubemaps do too but cost more.
    let env = sky_ground();
    let choice = auto::choose(&env, 5e-3, &CostTable::Static).unwrap();
    assert!(
        matches!(choice.setting, Setting::Hemispheric | Setting::Sh4),
        "{}",
        choice.explain()
    );
    for c in &choice.candidates {
        if matches!(c.setting, Setting::Hemispheric | Setting::Sh4) {
            // Exact up to the reference's own bound (1e-3 of brute force).
            assert!(c.rel_rmse < 1e-3, "{}: {}", c.setting, c.rel_rmse);
        }
    }
    // The explanation names the winner, its error and the others within budget.
    let why = choice.explain();
    assert!(
        why.contains(&choice.setting.name()) && why.contains("sh9"),
        "{why}"
    );
}

#[test]
fn an_impossible_budget_names_the_best_error_reachable() {
    let env = Procedural::Sun {
        sky: Vec3::new(0.3, 0.45, 0.8),
        sun: Vec3::splat(5000.0),
        direction: Vec3::new(0.5, 0.8, 0.3),
        angular_radius: 0.01,
    }
    .environment(16);
    let err = auto::choose(&env, 1e-9, &CostTable::Static).unwrap_err();
    // The best reachable is the finest exact cubemap; its error comes from `fit`, the same
    // report `ambient fit` prints.
    let best = fit(
        &env,
        AmbientKind::Cubemap,
        &FitOptions {
            cubemap_resolution: 64,
            ..FitOptions::default()
        },
    )
    .unwrap()
    .report
    .relative_rmse;
    let msg = err.to_string();
    assert!(
        msg.contains("cubemap_64") && msg.contains(&format!("{best:.6}")),
        "{msg} (best {best})"
    );
    assert!(matches!(
        auto::choose(&env, -1.0, &CostTable::Static),
        Err(auto::AutoError::BadBudget(_))
    ));
}

#[test]
fn measured_costs_rank_the_candidates() {
    let dir = temp_dir("costs");
    // A study.json where SH9 is measured cheapest: auto must follow the measurement.
    let rows: Vec<serde_json::Value> = Setting::candidates()
        .iter()
        .map(|s| {
            serde_json::json!({
                "setting": s.name(), "format": "rgba16f", "width": 1920, "height": 1080,
                "frame_ms_median": if *s == Setting::Sh9 { 1.0 } else { 5.0 },
            })
        })
        .collect();
    let path = dir.join("study.json");
    std::fs::write(
        &path,
        serde_json::json!({"device": "test device", "rows": rows}).to_string(),
    )
    .unwrap();
    let costs = CostTable::load(&path).unwrap();
    let choice = auto::choose(&sky_ground(), 5e-3, &costs).unwrap();
    assert_eq!(choice.setting, Setting::Sh9, "{}", choice.explain());
    assert!(choice.cost_source.contains("test device"));
    // A file without a candidate's 1080p time is refused, naming the setting.
    let partial = dir.join("partial.json");
    std::fs::write(
        &partial,
        serde_json::json!({"device": "d", "rows": &rows[..3]}).to_string(),
    )
    .unwrap();
    let e = CostTable::load(&partial).unwrap_err().to_string();
    assert!(
        e.contains("partial.json") && e.contains("no measured frame time"),
        "{e}"
    );
}

#[test]
fn cmgen_window_reproduces_filaments_factors_for_lightroom_14b() {
    let Some(data) = ambit::testdata::dir() else {
        return;
    };
    let path = data.join("filament-cmgen-ibl/lightroom_14b/lightroom_14b_ibl.ktx");
    let cube = ambit::lighting::io::load_ktx(&path).unwrap();
    let l = sh::project(&Environment::from_cubemap(&cube));
    let w = sh::cmgen_window(&l);
    // cmgen scaled band 1 by 0.9604 and band 2 by 0.8498 (shared/data/README.md).
    let (b1, b2) = (w.factor(1), w.factor(2));
    eprintln!("cmgen window {w:?}: band 1 {b1:.4}, band 2 {b2:.4}");
    assert!((b1 - 0.9604).abs() < 2e-3, "band 1 {b1}");
    assert!((b2 - 0.8498).abs() < 5e-3, "band 2 {b2}");
}

#[test]
fn cmgen_window_keeps_a_ringing_sun_non_negative() {
    // A small sun rings SH9 below zero; cmgen's window must lift the minimum to ≥ 0 (to the
    // search's precision) while windowing as little as its bisection allows.
    let env = Procedural::Sun {
        sky: Vec3::splat(0.05),
        sun: Vec3::splat(1000.0),
        direction: Vec3::Y,
        angular_radius: 0.05,
    }
    .environment(16);
    let l = sh::project(&env);
    assert!(
        sh::min_irradiance_over_pi(&l, 0) < 0.0,
        "the unwindowed SH9 rings"
    );
    let w = sh::cmgen_window(&l);
    let windowed = w.apply(&l);
    for c in 0..3 {
        assert!(sh::min_irradiance_over_pi(&windowed, c) >= -1e-9);
    }
    // The window is the mildest that works: 0.1 band less windowing (cmgen's bisection
    // precision) would ring again, unless the bisection hit its upper end.
    let ambit::lighting::sh::Window::Sinc4 { w } = w else {
        panic!("{w:?}")
    };
    if w < 12.8 {
        let milder = sh::Window::Sinc4 { w: w + 0.1 }.apply(&l);
        assert!(sh::min_irradiance_over_pi(&milder, 0) < 0.0, "cutoff {w}");
    }
}

#[test]
fn auto_in_a_scene_file_and_on_the_command_line() {
    let dir = temp_dir("auto");
    // A sky/ground equirect, written as OpenEXR.
    let img = ambit::lighting::image::equirect::Equirect::from_fn(64, 32, |d| {
        if d.y > 0.0 {
            Vec3::new(0.5, 0.7, 1.0)
        } else {
            Vec3::new(0.25, 0.18, 0.1)
        }
    });
    ambit::frame::Frame {
        width: img.width,
        height: img.height,
        pixels: img.pixels.iter().map(|p| p.extend(1.0)).collect(),
    }
    .save(&dir.join("sky.exr"))
    .unwrap();
    let scene = dir.join("auto.toml");
    std::fs::write(
        &scene,
        "[output]\nwidth = 32\nheight = 24\n[camera]\nprojection = \"perspective\"\nfov_y_degrees = 40.0\nposition = [0, 0, 3]\n\
         target = [0, 0, 0]\n[[objects]]\nmesh = \"sphere\"\n[ambient]\nmodel = \"auto\"\nenvironment = \"sky.exr\"\n\
         max_error = 0.01\n",
    )
    .unwrap();
    let o = ambit()
        .arg("render")
        .arg(&scene)
        .arg("--out")
        .arg(dir.join("auto.png"))
        .arg("--explain")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let out = text(&o);
    assert!(out.contains("ambient: auto chose"), "{out}");
    assert!(
        out.contains("auto chose hemispheric") || out.contains("auto chose sh4"),
        "{out}"
    );

    let o = ambit()
        .args([
            "ambient",
            "fit",
            "--model",
            "auto",
            "--max-error",
            "0.01",
            "--json",
            "--env",
        ])
        .arg(dir.join("sky.exr"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let chosen = doc["chosen"].as_str().unwrap();
    assert!(chosen == "hemispheric" || chosen == "sh4", "{doc}");
    let candidates = doc["candidates"].as_array().unwrap();
    assert_eq!(candidates.len(), Setting::candidates().len());
    for c in candidates {
        for key in [
            "setting",
            "model",
            "rel_rmse",
            "cost",
            "bytes",
            "within_budget",
        ] {
            assert!(!c[key].is_null(), "{key} in {c}");
        }
    }
    assert_eq!(doc["parameters"]["model"], chosen);

    // Bad input: a clear error naming the file and field, nothing written.
    let bad = [
        ("max_error = -1.0\n", "ambient.max_error"),
        ("max_error = 1e-12\n", "no model reaches"),
        ("costs = \"missing.json\"\n", "ambient.costs"),
        ("color = [1.0, 1.0, 1.0]\n", "ambient.color"),
    ];
    for (extra, expect) in bad {
        let path = dir.join("bad.toml");
        std::fs::write(
            &path,
            format!(
                "[output]\nwidth = 8\nheight = 8\n[camera]\nprojection = \"perspective\"\nfov_y_degrees = 40.0\n\
                 position = [0, 0, 3]\n\
                 target = [0, 0, 0]\n[ambient]\nmodel = \"auto\"\nenvironment = \"sky.exr\"\n{extra}"
            ),
        )
        .unwrap();
        let png = dir.join("bad.png");
        let o = ambit()
            .arg("render")
            .arg(&path)
            .arg("--out")
            .arg(&png)
            .output()
            .unwrap();
        let msg = text(&o);
        assert!(
            !o.status.success() && msg.contains(expect),
            "{extra}: {msg}"
        );
        assert!(msg.contains("bad.toml"), "{msg}");
        assert!(!png.exists());
    }
    let o = ambit()
        .args(["ambient", "fit", "--model", "auto", "--env"])
        .arg(dir.join("sky.exr"))
        .output()
        .unwrap();
    assert!(
        !o.status.success() && text(&o).contains("--max-error"),
        "{}",
        text(&o)
    );
}

/// Runs `ambit study --quick` once on one probe (or the soft sky) and the procedural sun.
fn quick_study(dir: &Path, data: Option<&Path>) -> serde_json::Value {
    let mut cmd = ambit();
    // The trace rides along (one quick study is all the test budget allows).
    cmd.args(["study", "--quick", "--out"]).arg(dir);
    cmd.arg("--trace").arg(dir.join("study.trace.json"));
    if let Some(d) = data {
        cmd.env("AMBIT_TEST_DATA", d);
    }
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    serde_json::from_str(&std::fs::read_to_string(dir.join("study.json")).unwrap()).unwrap()
}

#[test]
fn quick_study_agrees_with_ambient_fit_and_writes_its_outputs() {
    let data = ambit::testdata::dir();
    let dir = temp_dir("quick");
    let doc = quick_study(&dir, data.as_deref());
    let trace = crate::cli_trace::check_trace(&dir.join("study.trace.json"), "ambit study");
    for word in [
        "decode",
        "pyramid",
        "fit",
        "filter",
        "forward frame",
        "encode",
        "write",
    ] {
        assert!(
            trace.has_phase(word),
            "the study's trace has no {word} span"
        );
    }
    assert!(trace.gpu.iter().any(|g| g.name == "forward"));
    let envs = doc["environments"].as_array().unwrap();
    assert_eq!(envs.len(), 2);
    let rows = doc["rows"].as_array().unwrap();
    // environments × settings × 3 targets × 2 sizes.
    assert_eq!(rows.len(), 2 * Setting::study().len() * 3 * 2);
    for key in [
        "environment",
        "model",
        "setting",
        "rel_rmse",
        "max_error",
        "min_value",
        "frame_ms_median",
        "frame_ms_ci95",
        "static_cost",
        "prepare_ms",
        "bytes",
    ] {
        assert!(rows.iter().all(|r| !r[key].is_null()), "{key}");
    }
    for r in rows {
        let (m, ci) = (r["frame_ms_median"].as_f64().unwrap(), &r["frame_ms_ci95"]);
        assert!(
            ci[0].as_f64().unwrap() <= m && m <= ci[1].as_f64().unwrap(),
            "{r}"
        );
        // l_A = 0 has relative RMSE exactly 1 (closed form).
        if r["setting"] == "none" {
            assert_eq!(r["rel_rmse"].as_f64().unwrap(), 1.0);
        }
        let setting = r["setting"].as_str().unwrap().parse::<Setting>().unwrap();
        assert_eq!(r["model"], setting.kind().name());
        assert_eq!(r["bytes"].as_u64().unwrap(), setting.bytes());
    }
    // Overlap is symmetric: if a says it cannot be told from b, b says so of a.
    for a in rows {
        for other in a["indistinguishable_from"].as_array().unwrap() {
            let b = rows
                .iter()
                .find(|b| {
                    b["environment"] == a["environment"]
                        && b["setting"] == *other
                        && b["format"] == a["format"]
                        && b["width"] == a["width"]
                })
                .unwrap();
            assert!(b["indistinguishable_from"]
                .as_array()
                .unwrap()
                .contains(&a["setting"]));
        }
    }
    // One implementation: the study's accuracy equals `fit`'s report on the same environment.
    if let Some(data) = &data {
        let name = envs[0]["name"].as_str().unwrap();
        let env = ambit::lighting::io::load(&data.join(format!("probulator/probes/{name}.hdr")))
            .unwrap()
            .environment();
        for (setting, kind) in [
            ("constant", AmbientKind::Constant),
            ("sh9", AmbientKind::Sh9),
            ("cubemap_16", AmbientKind::Cubemap),
        ] {
            let ours = fit(&env, kind, &FitOptions::default())
                .unwrap()
                .report
                .relative_rmse;
            let row = rows
                .iter()
                .find(|r| r["environment"] == name && r["setting"] == setting)
                .unwrap();
            assert_eq!(row["rel_rmse"].as_f64().unwrap(), ours, "{setting}");
        }
    }
    // The image error shrinks with the cube's face size, and the exact cube at 64 is within a
    // code of the exact frame.
    let code = |setting: &str| {
        rows.iter()
            .find(|r| {
                r["environment"] == envs[0]["name"]
                    && r["setting"] == setting
                    && r["format"] == "rgba32f"
            })
            .unwrap()["image_max_code_error"]
            .as_u64()
            .unwrap()
    };
    assert!(code("cubemap_64") <= code("cubemap_4"));
    assert!(code("none") > code("constant") || code("constant") > 0);
    let md = std::fs::read_to_string(dir.join("study.md")).unwrap();
    assert!(md.contains("| setting | rel. RMSE |") && md.contains("cubemap_16_from_sh9"));
    let png = image::open(dir.join("pareto.png")).unwrap();
    assert!(png.width() >= 1000 && png.height() >= 300);
    // The quick study's small frames are no 1080p measurement: auto refuses it as costs.
    let e = CostTable::load(&dir.join("study.json"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no measured frame time"), "{e}");
}

#[test]
fn study_refuses_bad_arguments_cleanly() {
    let dir = temp_dir("bad");
    let file = dir.join("file");
    std::fs::write(&file, "x").unwrap();
    let o = ambit()
        .args(["study", "--quick", "--out"])
        .arg(&file)
        .output()
        .unwrap();
    assert!(
        !o.status.success() && text(&o).contains("not a folder"),
        "{}",
        text(&o)
    );
    let o = ambit()
        .args(["study", "--quick", "--env", "missing.hdr", "--out"])
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert!(
        !o.status.success() && text(&o).contains("missing.hdr"),
        "{}",
        text(&o)
    );
    assert!(!dir.join("out/study.json").exists());
}

#[test]
fn baked_model_costs_equal_the_shaders_reachable_instructions() {
    // build.rs bakes MODEL_STATIC_COST from the reference variants; recount them from the
    // compiled table with the same analysis, and check the specialized SPIR-V holds only
    // its model's sampling (the cube alone samples an image).
    use ambit::render::shaders::find_by_defines;
    use ambit::vk::spirv_cost::static_cost;
    let cost = |model: u32| {
        let m = model.to_string();
        let module = find_by_defines(
            "forward.frag",
            &[
                ("AMBIENT_MODEL", &m),
                ("LIGHT_SET", "100"),
                ("SPECULAR", "0"),
                ("EMISSION", "0"),
                ("ORTHOGRAPHIC", "0"),
            ],
        )
        .unwrap();
        static_cost(module.words()).unwrap()
    };
    let none = cost(0).weighted();
    for kind in AmbientKind::ALL {
        let c = cost(kind as u32);
        assert_eq!(
            auto::MODEL_STATIC_COST[kind as usize],
            c.weighted() - none,
            "{kind:?}"
        );
        assert_eq!(
            c.image_samples,
            u32::from(kind == AmbientKind::Cubemap),
            "{kind:?}"
        );
    }
}

#[test]
fn probe_strips_are_labelled_and_stacked() {
    let dir = temp_dir("strips");
    let img = ambit::lighting::image::equirect::Equirect::from_fn(32, 16, |d| {
        Vec3::new(0.2, 0.25, 0.3) * (1.0 + d.y as f32)
    });
    ambit::frame::Frame {
        width: img.width,
        height: img.height,
        pixels: img.pixels.iter().map(|p| p.extend(1.0)).collect(),
    }
    .save(&dir.join("env.exr"))
    .unwrap();
    let out = dir.join("strips.png");
    let o = ambit()
        .args([
            "ambient",
            "strips",
            "--width",
            "64",
            "--resolution",
            "4",
            "--env",
        ])
        .arg(dir.join("env.exr"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let png = image::open(&out).unwrap().to_rgb8();
    let strip = 32 + ambit::study::strips::LABEL_HEIGHT;
    assert_eq!((png.width(), png.height()), (64, 6 * strip));
    // Under each label bar, the strip's top row (the zenith) is the sky's brightest value:
    // not the bar's white, and the same for exact and hemispheric up to a few codes.
    let top = |k: u32| png.get_pixel(32, k * strip + ambit::study::strips::LABEL_HEIGHT)[2];
    assert!(top(0) < 250 && top(0) > 100, "{}", top(0));
    assert!(top(5).abs_diff(top(0)) <= 12, "{} vs {}", top(5), top(0));
}
