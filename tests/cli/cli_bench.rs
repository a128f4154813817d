//! `ambit bench` and `ambit render --explain` from the command line (validation on): the
//! report's numbers are consistent with each other and with the cases asked for, the
//! explanation names what the scene calls for, and bad arguments fail cleanly.

use crate::support::{ambit, temp_dir};
use std::path::{Path, PathBuf};
use std::process::Output;

fn sample(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("samples/scenes")
        .join(name)
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn bench_reports_every_case_with_consistent_statistics() {
    let dir = temp_dir("json");
    let json = dir.join("bench.json");
    let o = ambit()
        .arg("bench")
        .arg(sample("default.toml"))
        .arg(sample("emission.toml"))
        .args([
            "--frames", "5", "--warmup", "1", "--width", "64", "--height", "48",
        ])
        .args(["--variant", "specialized,floor", "--variant", "uber"])
        .args(["--format", "rgba8", "--format", "rgba32f", "--json"])
        .arg(&json)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(!doc["device"].as_str().unwrap().is_empty());
    let rows = doc["results"].as_array().unwrap();
    // 2 scenes × 2 formats × 3 variants.
    assert_eq!(rows.len(), 12);
    for r in rows {
        for key in [
            "scene",
            "variant",
            "frame_ms_median",
            "frame_ms_p10",
            "frame_ms_p90",
            "passes",
            "device",
            "driver",
        ] {
            assert!(!r[key].is_null(), "missing {key} in {r}");
        }
        let frames: Vec<f64> = r["frame_ms"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(frames.len(), 5);
        let (p10, med, p90) = (
            r["frame_ms_p10"].as_f64().unwrap(),
            r["frame_ms_median"].as_f64().unwrap(),
            r["frame_ms_p90"].as_f64().unwrap(),
        );
        let mut sorted = frames.clone();
        sorted.sort_by(f64::total_cmp);
        assert_eq!(med, sorted[2], "the median of 5 is the third");
        assert!(sorted[0] <= p10 && p10 <= med && med <= p90 && p90 <= sorted[4]);
        let ci = r["frame_ms_ci95"].as_array().unwrap();
        assert!(ci[0].as_f64().unwrap() <= med && med <= ci[1].as_f64().unwrap());
        // The GPU pass cannot take longer than the CPU frame around it.
        let forward = r["passes"]["forward"].as_f64().unwrap();
        assert!(
            forward > 0.0 && forward <= med * 1.05 + 0.5,
            "{forward} vs {med}"
        );
        assert_eq!(
            (r["width"].as_u64(), r["height"].as_u64()),
            (Some(64), Some(48))
        );
        let variant = r["variant"].as_str().unwrap();
        let fragment = r["fragment_variant"].as_str().unwrap();
        match variant {
            "uber" => assert_eq!(fragment, "default"),
            "floor" => assert_eq!(fragment, "floor"),
            _ => assert!(fragment.contains("AMBIENT_MODEL="), "{fragment}"),
        }
    }
    // Ratios to the floor and uber variants for each scene and format.
    let ratios = doc["ratios"].as_array().unwrap();
    assert_eq!(ratios.len(), 2 * 2 * 3);
    assert!(text(&o).contains("specialized / floor"));
}

#[test]
fn explain_names_the_variant_the_target_and_what_is_skipped() {
    let dir = temp_dir("explain");
    let out = dir.join("e.png");
    let o = ambit()
        .arg("render")
        .arg(sample("sphere_grid.toml"))
        .args(["--width", "640", "--height", "360", "--explain", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    for needle in [
        "lights: 1 directional, 0 point, 0 spot",
        "ambient model: sh9",
        "objects: 35 one-sided (back faces culled), 0 two-sided",
        "AMBIENT_MODEL=4,LIGHT_SET=100,SPECULAR=1,EMISSION=0,ORTHOGRAPHIC=0",
        "rgba16f (R16G16B16A16_SFLOAT): PNG only",
        "emission (every material has m_E = 0)",
        "outputs: display (PNG) only",
        "depth: none",
    ] {
        assert!(t.contains(needle), "missing {needle:?} in:\n{t}");
    }
    assert!(out.exists());
    // With an EXR, the target is float.
    let o = ambit()
        .arg("render")
        .arg(sample("emission.toml"))
        .args(["--width", "32", "--height", "24", "--explain", "--out"])
        .arg(dir.join("f.png"))
        .arg("--exr")
        .arg(dir.join("f.exr"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("rgba32f (R32G32B32A32_SFLOAT): the EXR"),
        "{}",
        text(&o)
    );
}

#[test]
fn bad_bench_and_render_arguments_fail_cleanly_and_write_nothing() {
    let dir = temp_dir("bad");
    let json = dir.join("b.json");
    for args in [
        vec!["--variant", "fastest"],
        vec!["--format", "rgb9"],
        vec!["--frames", "0"],
        vec!["--png-compression", "max"],
    ] {
        let o = ambit()
            .arg("bench")
            .arg(sample("default.toml"))
            .args(&args)
            .arg("--json")
            .arg(&json)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.starts_with("error: ") && err.trim_end().lines().count() == 1,
            "{err}"
        );
        assert!(err.contains(args[0]), "{args:?}: {err}");
        assert!(!json.exists());
    }
    let png = dir.join("r.png");
    let o = ambit()
        .arg("render")
        .args(["--format", "rgba8", "--exr"])
        .arg(dir.join("r.exr"))
        .arg("--out")
        .arg(&png)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--format rgba8 cannot produce --exr"), "{err}");
    assert!(!png.exists());
}
