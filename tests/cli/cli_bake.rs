//! `ambit bake` end to end: the JSON keys and probe order, the volume file in both formats
//! read back bit-exact through `file =`, the back-face warning, `render --explain` naming the
//! volume variant, `ambient probe --at` interpolating the volume, and bad input failing in one
//! line with nothing written.

use crate::support::{ambit, temp_dir};
use std::path::Path;
use std::process::Output;

use ambit::lighting::volume_file;
use ambit::scene::Ambient;

fn ok(o: Output) -> String {
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A small room: floor, a red emissive wall, a closed cube; `extra` goes into [ambient.probes].
fn room(model: &str, extra: &str) -> String {
    format!(
        "[output]\nwidth = 64\nheight = 48\n[camera]\nprojection = \"perspective\"\nposition = [0.0, 1.0, 3.0]\ntarget = [0.0, 0.5, 0.0]\n\
         fov_y_degrees = 60.0\n[[objects]]\nmesh = \"plane\"\nscale = 2.0\n\
         [[objects]]\nmesh = \"plane\"\ntranslation = [-2.0, 1.0, 0.0]\nrotation_degrees = [0.0, 0.0, -90.0]\n\
         [objects.material]\ndiffuse = [0.0, 0.0, 0.0]\nemission = [1.0, 0.2, 0.1]\n\
         [[objects]]\nmesh = \"cube\"\ntranslation = [0.75, 0.5, 0.0]\nscale = 0.4\n\
         [[lights]]\ntype = \"point\"\ncolor = [1.0, 1.0, 1.0]\nposition = [0.0, 1.8, 0.5]\n\
         [ambient]\nmodel = \"{model}\"\n[ambient.probes]\nmin = [-1.5, 0.0, -1.0]\nmax = [1.5, 2.0, 1.0]\n\
         counts = [3, 2, 1]\nresolution = 8\n{extra}"
    )
}

#[test]
fn bake_writes_json_and_files_that_load_back_bit_exact() {
    let dir = temp_dir("json");
    for (model, file) in [("six_direction", "room.ktx2"), ("sh9", "room.probes")] {
        let scene = dir.join(format!("{model}.toml"));
        std::fs::write(&scene, room(model, "")).unwrap();
        let out = dir.join(file);
        let o = ambit()
            .arg("bake")
            .arg(&scene)
            .arg("--out")
            .arg(&out)
            .arg("--json")
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
        let v: serde_json::Value = serde_json::from_str(&ok(o)).unwrap();
        let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
        let mut want = [
            "model",
            "counts",
            "min",
            "max",
            "resolution",
            "bounces",
            "bake_ms",
            "probes",
        ];
        want.sort_unstable();
        let mut keys_sorted = keys.clone();
        keys_sorted.sort_unstable();
        assert_eq!(keys_sorted, want);
        assert_eq!(v["model"], model);
        assert_eq!(v["counts"], serde_json::json!([3, 2, 1]));
        assert_eq!(
            (v["resolution"].as_u64(), v["bounces"].as_u64()),
            (Some(8), Some(1))
        );
        assert!(v["bake_ms"].as_f64().unwrap() > 0.0);
        let probes = v["probes"].as_array().unwrap();
        assert_eq!(probes.len(), 6);
        // x fastest: (-1, 0.5, 0), (0, 0.5, 0), (1, 0.5, 0), then y = 1.5.
        let position = |k: usize| -> Vec<f64> {
            probes[k]["position"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        };
        assert_eq!(position(0), [-1.0, 0.5, 0.0]);
        assert_eq!(position(1), [0.0, 0.5, 0.0]);
        assert_eq!(position(3), [-1.0, 1.5, 0.0]);
        // The probe at (1, 0.5, 0) is inside the closed cube: it sees back faces only.
        let back = |k: usize| probes[k]["back_face_fraction"].as_f64().unwrap();
        assert_eq!(back(2), 1.0);
        assert_eq!(back(0), 0.0);
        assert!(
            stderr.contains("warning: probe 2 at [1.0, 0.5, 0.0]"),
            "{stderr}"
        );
        let params = &probes[0]["parameters"];
        if model == "sh9" {
            assert_eq!(params["coefficients"].as_array().unwrap().len(), 9);
        } else {
            assert!(params["negative_x"].is_array(), "{params}");
        }
        // The file loads back bit-exact, through the scene's `file =` too.
        let baked = volume_file::read(&out).unwrap();
        let c00 = |p: &serde_json::Value| -> f64 {
            if model == "sh9" {
                p["coefficients"][0][0].as_f64().unwrap()
            } else {
                p["negative_x"][0].as_f64().unwrap()
            }
        };
        let first = ambit::lighting::volume::linear_slots(&baked.volume.probes[0]);
        let slot = if model == "sh9" { 0 } else { 1 };
        assert_eq!(first[slot].x, c00(params) as f32);
        let with_file = dir.join(format!("{model}_file.toml"));
        std::fs::write(&with_file, room(model, &format!("file = \"{file}\"\n"))).unwrap();
        let loaded = ambit::scene::load_scene(&with_file).unwrap();
        let Ambient::Volume(v) = &loaded.ambient else {
            panic!("{:?}", loaded.ambient)
        };
        assert_eq!(**v, baked.volume);
        // Rendering it bakes nothing and says which variant it takes.
        let png = dir.join(format!("{model}.png"));
        let text = ok(ambit()
            .arg("render")
            .arg(&with_file)
            .arg("--out")
            .arg(&png)
            .arg("--explain")
            .output()
            .unwrap());
        assert!(text.contains("ambient probe volume: 6 probes"), "{text}");
        assert!(text.contains("AMBIENT_VOLUME=1"), "{text}");
        // `ambient probe --at` renders the interpolated model.
        let exr = dir.join(format!("{model}_probe.exr"));
        ok(ambit()
            .args([
                "ambient",
                "probe",
                "--width",
                "16",
                "--at",
                "-0.5,0.5,0.0",
                "--scene",
            ])
            .arg(&with_file)
            .arg("--out")
            .arg(&exr)
            .output()
            .unwrap());
        let frame = ambit::frame::Frame::load(&exr).unwrap();
        let at = v.at(glam::Vec3::new(-0.5, 0.5, 0.0));
        // Pixel (4, 4) of 16×8 looks along the equirect direction of its centre.
        let d = ambit::lighting::image::equirect::Equirect::pixel_dir_of(16, 8, 4, 4).as_vec3();
        let want = at.eval(d);
        let got = frame.pixels[4 * 16 + 4].truncate();
        assert!((got - want).abs().max_element() < 1e-4, "{got} vs {want}");
    }
}

#[test]
fn bad_bakes_fail_in_one_line_and_write_nothing() {
    let dir = temp_dir("bad");
    let scene = dir.join("sh9.toml");
    std::fs::write(&scene, room("sh9", "")).unwrap();
    let no_probes = dir.join("none.toml");
    std::fs::write(
        &no_probes,
        "[camera]\nprojection = \"perspective\"\nposition = [0.0, 0.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\nfov_y_degrees = 45.0\n[[objects]]\nmesh = \"cube\"\n",
    )
    .unwrap();
    let cases: [(&Path, &str, &str); 3] = [
        (&scene, "v.ktx2", "six_direction only"),
        (&no_probes, "v.probes", "no [ambient.probes] table"),
        // A file where the output's folder should be (missing folders are created).
        (&scene, "in-the-way/v.probes", "is a file, not a folder"),
    ];
    std::fs::write(dir.join("in-the-way"), b"").unwrap();
    for (scene, out, reason) in cases {
        let path = dir.join(out);
        let o = ambit()
            .arg("bake")
            .arg(scene)
            .arg("--out")
            .arg(&path)
            .output()
            .unwrap();
        // Could not answer: 2, as for every command.
        assert_eq!(o.status.code(), Some(2));
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains(reason), "{reason}: {err}");
        assert!(!path.exists());
    }
    let o = ambit()
        .args(["ambient", "probe", "--at", "1,2", "--out"])
        .arg(dir.join("p.exr"))
        .arg("--scene")
        .arg(&scene)
        .output()
        .unwrap();
    assert_ne!(o.status.code(), Some(0));
}

/// `model = "auto"` with probes: `bake --json` keeps every key and adds `chosen` and `auto`
/// (the winner is the cheapest candidate within budget, then the fewest bytes), `render
/// --explain` prints the choice, and an impossible budget fails in one line naming the field
/// and the best candidate.
#[test]
fn auto_bakes_name_what_they_chose_and_why() {
    let dir = temp_dir("auto");
    let auto = |budget: f64| {
        // 4² captures keep the search (11 grid probes, 6 held-out points, three runs) short.
        room("auto", "")
            .replace(
                "model = \"auto\"\n",
                &format!("model = \"auto\"\nmax_error = {budget}\n"),
            )
            .replace("resolution = 8\n", "resolution = 4\n")
    };
    let scene = dir.join("auto.toml");
    std::fs::write(&scene, auto(0.5)).unwrap();
    let out = dir.join("auto.probes");
    let o = ambit()
        .arg("bake")
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .arg("--json")
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_str(&ok(o)).unwrap();
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort_unstable();
    let mut want = [
        "model",
        "counts",
        "min",
        "max",
        "resolution",
        "bounces",
        "bake_ms",
        "probes",
        "chosen",
        "auto",
    ];
    want.sort_unstable();
    assert_eq!(keys, want);
    assert_eq!(v["chosen"], v["model"]);
    assert_eq!(v["auto"]["counts"], v["counts"]);
    // Counts ladder 1, 2x2x1, 3x2x1 times five models; 3 x 2 x 1 held-out points.
    let candidates = v["auto"]["candidates"].as_array().unwrap();
    assert_eq!(candidates.len(), 15);
    assert_eq!(
        v["auto"]["held_out"].as_u64().unwrap()
            + v["auto"]["held_out_inside_geometry"].as_u64().unwrap(),
        6
    );
    let f = |c: &serde_json::Value, k: &str| c[k].as_f64().unwrap();
    let best = candidates
        .iter()
        .filter(|c| c["within_budget"].as_bool().unwrap())
        .min_by(|a, b| {
            f(a, "cost")
                .total_cmp(&f(b, "cost"))
                .then(f(a, "bytes").total_cmp(&f(b, "bytes")))
                .then(f(a, "rel_rmse").total_cmp(&f(b, "rel_rmse")))
        })
        .expect("something within a budget of 0.5");
    assert_eq!(
        (&best["model"], &best["counts"]),
        (&v["model"], &v["counts"])
    );
    assert_eq!(
        v["probes"].as_array().unwrap().len() as u64,
        v["counts"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_u64().unwrap())
            .product::<u64>()
    );

    let o = ambit()
        .arg("render")
        .arg(&scene)
        .arg("--out")
        .arg(dir.join("auto.png"))
        .arg("--explain")
        .output()
        .unwrap();
    let text = ok(o);
    assert!(
        text.contains(&format!(
            "ambient: auto chose {} ",
            v["model"].as_str().unwrap()
        )),
        "{text}"
    );

    std::fs::write(&scene, auto(1e-9)).unwrap();
    let bad = dir.join("bad.probes");
    let o = ambit()
        .arg("bake")
        .arg(&scene)
        .arg("--out")
        .arg(&bad)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("auto.toml: ambient.max_error: no model reaches relative RMSE 0.000000001: the best is "),
        "{stderr}"
    );
    assert!(!bad.exists());
}
