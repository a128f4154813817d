//! `ambit regress`: the repository's suite against its goldens, goldens missing and stale,
//! `--update`, broken suites (exit 2), shards and filters, determinism of frames, SIGINT in
//! the middle of `--update`, and the HTML report in a real headless browser.
//!
//! Every run requires the validation layer (`AMBIT_VALIDATION=require`) and fails on any
//! message it logs (the binary logs validation errors and warnings as `vulkan: ...`).

use crate::support::{ambit, temp_dir, Scratch};
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Runs and checks that the validation layer stayed silent and nothing panicked.
fn run(c: &mut Command) -> Output {
    let o = c.output().expect("run ambit");
    let err = text(&o.stderr);
    assert!(!err.contains("vulkan:"), "validation reported:\n{err}");
    assert!(!err.contains("panicked"), "{err}");
    o
}

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A small scene: a sphere of a colour chosen by `k` on a plane, hemispheric ambient.
fn scene_toml(k: usize, width: u32, height: u32) -> String {
    let c = [
        (k * 37 % 10) as f32 / 10.0,
        (k * 53 % 10) as f32 / 10.0,
        0.3,
    ];
    format!(
        r#"[output]
width = {width}
height = {height}
[camera]
projection = "perspective"
position = [0.0, 1.2, 4.0]
target = [0.0, 0.5, 0.0]
fov_y_degrees = 40.0
[[objects]]
mesh = "plane"
scale = 3.0
[[objects]]
mesh = "sphere"
segments = 24
rings = 12
translation = [{x}, 0.6, 0.0]
scale = 0.6
[objects.material]
diffuse = [{r}, {g}, {b}]
specular = [0.3, 0.3, 0.3]
shininess = 20.0
[[lights]]
type = "directional"
color = [0.9, 0.9, 0.9]
direction = [-0.4, 1.0, 0.5]
[ambient]
model = "hemispheric"
sky = [0.2, 0.25, 0.3]
ground = [0.1, 0.08, 0.05]
"#,
        x = (k % 5) as f32 * 0.2 - 0.4,
        r = c[0],
        g = c[1],
        b = c[2]
    )
}

/// A folder suite of `n` scenes `s00`, `s01`, … without goldens.
fn synthetic_suite(name: &str, n: usize, width: u32, height: u32) -> Scratch {
    let dir = temp_dir(name);
    for k in 0..n {
        std::fs::write(
            dir.join(format!("s{k:02}.toml")),
            scene_toml(k, width, height),
        )
        .unwrap();
    }
    dir
}

/// File name → bytes of every file in `dir` (not recursive).
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect()
}

fn no_temp_files(dir: &Path) {
    for name in snapshot(dir).keys() {
        assert!(
            !name.starts_with('.') && !name.ends_with(".tmp"),
            "temporary file left behind: {name}"
        );
    }
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn summary(v: &serde_json::Value) -> (u64, u64, u64, u64) {
    let s = &v["summary"];
    let n = |k: &str| s[k].as_u64().unwrap();
    (n("total"), n("passed"), n("failed"), n("errors"))
}

#[test]
fn repository_suite_matches_its_goldens() {
    // Three of its scenes read the shared data (environments, a glTF model).
    if ambit::testdata::dir().is_none() {
        return;
    }
    let out = temp_dir("repo");
    let o = run(ambit()
        .arg("regress")
        .arg(repo().join("tests/regress"))
        .arg("--json")
        .arg(out.join("r.json"))
        .arg("--junit")
        .arg(out.join("j.xml")));
    let stdout = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{stdout}{}", text(&o.stderr));
    let v = json(&out.join("r.json"));
    let (total, passed, _, _) = summary(&v);
    assert_eq!((total, passed), (9, 9), "{stdout}");
    // Every scene was compared with a golden of its own size; emission also with its EXR.
    for s in v["scenes"].as_array().unwrap() {
        let g = &s["golden"];
        assert_eq!(g["width"], s["width"]);
        assert!(g["passed"].as_bool().unwrap());
        if s["name"] == "emission" {
            assert!(s["exr"]["passed"].as_bool().unwrap());
            assert_eq!(
                (s["width"].as_u64(), s["height"].as_u64()),
                (Some(64), Some(36))
            );
        }
    }
    let junit = std::fs::read_to_string(out.join("j.xml")).unwrap();
    assert_eq!(junit.matches("<testcase ").count(), 9);
    assert!(
        junit.contains("tests=\"9\" failures=\"0\" errors=\"0\""),
        "{junit}"
    );
}

#[test]
fn missing_goldens_fail_and_update_writes_only_what_changed() {
    let suite = synthetic_suite("update", 4, 48, 32);
    let before = snapshot(&suite);
    // No goldens: every scene fails, with the fix in the message; nothing is written.
    let o = run(ambit().arg("regress").arg(&suite).args(["--jobs", "2"]));
    let stdout = text(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{stdout}");
    assert_eq!(stdout.matches("no golden PNG").count(), 4, "{stdout}");
    assert!(stdout.contains("--update"), "{stdout}");
    assert_eq!(
        snapshot(&suite),
        before,
        "a run without --update wrote to the suite"
    );

    let o = run(ambit().arg("regress").arg(&suite).arg("--update"));
    let stdout = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{stdout}");
    assert!(stdout.contains("4 added, 0 updated"), "{stdout}");
    no_temp_files(&suite);
    let updated = snapshot(&suite);
    assert_eq!(updated.len(), 8);

    // Now everything passes bit for bit (the frames are deterministic).
    let out = temp_dir("update-out");
    let o = run(ambit()
        .arg("regress")
        .arg(&suite)
        .arg("--json")
        .arg(out.join("r.json")));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stdout));
    for s in json(&out.join("r.json"))["scenes"].as_array().unwrap() {
        assert!(s["golden"]["psnr_db"].is_null(), "not identical: {s}");
    }

    // Spoil one golden: that scene fails, sorted first; --update rewrites it alone.
    let spoiled = suite.join("s02.png");
    ambit::frame::Frame::filled(48, 32, glam::Vec4::new(1.0, 0.0, 1.0, 1.0))
        .save_png(&spoiled)
        .unwrap();
    let o = run(ambit()
        .arg("regress")
        .arg(&suite)
        .arg("--json")
        .arg(out.join("r.json")));
    assert_eq!(o.status.code(), Some(1));
    let v = json(&out.join("r.json"));
    assert_eq!(summary(&v), (4, 3, 1, 0));
    // Sorted by name: s00, s01, s02, s03.
    assert_eq!(v["scenes"][2]["name"], "s02");
    assert_eq!(v["scenes"][2]["status"], "fail");
    let o = run(ambit().arg("regress").arg(&suite).arg("--update"));
    let stdout = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{stdout}");
    assert!(stdout.contains("0 added, 1 updated: s02"), "{stdout}");
    assert_eq!(snapshot(&suite), updated);

    // A golden of the wrong size is a failure naming both sizes, not a crash.
    ambit::frame::Frame::filled(7, 5, glam::Vec4::ONE)
        .save_png(&spoiled)
        .unwrap();
    let o = run(ambit().arg("regress").arg(&suite));
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stdout).contains("image sizes differ"),
        "{}",
        text(&o.stdout)
    );
}

/// Every broken suite exits 2 with one line naming the file, the field and the reason.
#[test]
fn broken_suites_exit_2_naming_file_field_and_reason() {
    let dir = temp_dir("broken");
    std::fs::write(dir.join("a.toml"), scene_toml(0, 16, 16)).unwrap();
    let cases: &[(&str, &str, &str)] = &[
        (
            "unknown.toml",
            "[[scenes]]\nfile = \"a.toml\"\ncolour = 1\n",
            "scenes[0]",
        ),
        (
            "tol.toml",
            "[[scenes]]\nfile = \"a.toml\"\ntolerance = -1\n",
            "scenes[0].tolerance: must be in 0..=255",
        ),
        (
            "nan.toml",
            "[defaults]\nmin_psnr = nan\n[[scenes]]\nfile = \"a.toml\"\n",
            "defaults.min_psnr: must be finite",
        ),
        (
            "size.toml",
            "[[scenes]]\nfile = \"a.toml\"\nwidth = 0\n",
            "scenes[0].width",
        ),
        (
            "out.toml",
            "[[scenes]]\nfile = \"a.toml\"\noutputs = [\"tiff\"]\n",
            "scenes[0].outputs[0]: unknown output",
        ),
        (
            "dup.toml",
            "[[scenes]]\nfile = \"a.toml\"\n[[scenes]]\nfile = \"a.toml\"\n",
            "scenes[1].name: \"a\" is also the name of scenes[0]",
        ),
        (
            "missing.toml",
            "[[scenes]]\nfile = \"nope.toml\"\n",
            "scenes[0].file: scene file",
        ),
        (
            "badname.toml",
            "[[scenes]]\nfile = \"a.toml\"\nname = \"../x\"\n",
            "scenes[0].name",
        ),
        ("empty.toml", "", "scenes: the suite lists no scenes"),
        ("syntax.toml", "[[scenes]\nfile = 3", "TOML syntax"),
        ("type.toml", "[[scenes]]\nfile = 3\n", "scenes[0].file"),
    ];
    for (name, body, needle) in cases {
        let path = dir.join(name);
        std::fs::write(&path, body).unwrap();
        let o = run(ambit().arg("regress").arg(&path));
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert_eq!(
            err.trim_end().lines().count(),
            1,
            "{name}: not one line: {err}"
        );
        assert!(err.starts_with("error: "), "{name}: {err}");
        assert!(err.contains(&path.display().to_string()), "{name}: {err}");
        assert!(err.contains(needle), "{name}: missing {needle:?} in {err}");
    }
    let before = snapshot(&dir);
    for args in [
        vec!["--shard", "0/2"],
        vec!["--shard", "3/2"],
        vec!["--filter", "zzz"],
        vec!["--jobs", "0"],
    ] {
        let o = run(ambit()
            .arg("regress")
            .arg(dir.join("a.toml").parent().unwrap())
            .args(&args));
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o.stderr));
        assert_eq!(text(&o.stderr).trim_end().lines().count(), 1);
    }
    let o = run(ambit().arg("regress").arg(dir.join("no-such-folder")));
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("no such suite"));

    // A scene that does not load is an error row (exit 2) naming the scene file and field;
    // the other scenes still run and the report is still written.
    let suite = temp_dir("broken-scene");
    std::fs::write(suite.join("good.toml"), scene_toml(1, 16, 16)).unwrap();
    std::fs::write(suite.join("bad.toml"), "[output]\nwidth = -3\n").unwrap();
    let o = run(ambit()
        .arg("regress")
        .arg(&suite)
        .arg("--json")
        .arg(dir.join("r.json")));
    let stdout = text(&o.stdout);
    assert_eq!(o.status.code(), Some(2), "{stdout}");
    assert!(stdout.contains("ERROR bad"), "{stdout}");
    assert!(stdout.contains("bad.toml: output.width"), "{stdout}");
    let v = json(&dir.join("r.json"));
    assert_eq!(summary(&v), (2, 0, 1, 1));
    assert_eq!(v["scenes"][0]["status"], "error");
    assert_eq!(snapshot(&dir).len(), before.len() + 1);
}

fn names(v: &serde_json::Value) -> Vec<String> {
    let mut n: Vec<String> = v["scenes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap().to_string())
        .collect();
    n.sort();
    n
}

#[test]
fn shards_partition_the_suite_and_filters_select_by_glob() {
    let suite = synthetic_suite("shard", 7, 16, 12);
    let out = temp_dir("shard-out");
    let whole = out.join("whole.json");
    run(ambit().arg("regress").arg(&suite).arg("--json").arg(&whole));
    let whole = names(&json(&whole));
    assert_eq!(whole.len(), 7);
    let mut union = Vec::new();
    for i in 1..=3 {
        let path = out.join(format!("shard{i}.json"));
        let o = run(ambit()
            .arg("regress")
            .arg(&suite)
            .args(["--shard", &format!("{i}/3")])
            .arg("--json")
            .arg(&path));
        assert_eq!(o.status.code(), Some(1), "no goldens: every scene fails");
        let v = json(&path);
        assert_eq!(v["shard"], format!("{i}/3"));
        let n = names(&v);
        assert!(n.len() >= 2, "{n:?}");
        union.extend(n);
    }
    union.sort();
    assert_eq!(union, whole, "the shards are disjoint and cover the suite");
    // The same shard twice is the same slice.
    let again = out.join("again.json");
    run(ambit()
        .arg("regress")
        .arg(&suite)
        .args(["--shard", "2/3", "--json"])
        .arg(&again));
    assert_eq!(names(&json(&again)), names(&json(&out.join("shard2.json"))));
    // A shard may be empty (more shards than scenes) and still succeeds.
    let o = run(ambit().arg("regress").arg(&suite).args(["--shard", "9/9"]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));

    let f = out.join("filter.json");
    run(ambit()
        .arg("regress")
        .arg(&suite)
        .args(["--filter", "s0?", "--json"])
        .arg(&f));
    assert_eq!(names(&json(&f)).len(), 7);
    run(ambit()
        .arg("regress")
        .arg(&suite)
        .args(["--filter", "*3", "--json"])
        .arg(&f));
    assert_eq!(names(&json(&f)), vec!["s03"]);
    run(ambit()
        .arg("regress")
        .arg(&suite)
        .args(["--filter", "05", "--json"])
        .arg(&f));
    assert_eq!(names(&json(&f)), vec!["s05"]);
}

/// The same scene renders to the same PNG and EXR bytes, run after run and whatever the
/// number of lavapipe threads.
#[test]
fn frames_are_bit_identical_across_runs_and_thread_counts() {
    let out = temp_dir("determinism");
    let mut scenes = vec![
        "default.toml",
        "spot_and_point.toml",
        "six_direction_lecture.toml",
        "orthographic_cubes.toml",
        "emission.toml",
    ];
    if ambit::testdata::dir().is_some() {
        scenes.extend([
            "environment_cubemap.toml",
            "environment_sh9.toml",
            "gltf_box.toml",
        ]);
    }
    for scene in scenes {
        let path = repo().join("samples/scenes").join(scene);
        let mut outputs = Vec::new();
        for (k, threads) in ["2", "1", "2"].iter().enumerate() {
            let png = out.join(format!("{scene}.{k}.png"));
            let exr = out.join(format!("{scene}.{k}.exr"));
            let o = run(ambit()
                .env("LP_NUM_THREADS", threads)
                .arg("render")
                .arg(&path)
                .args(["--width", "160", "--height", "120", "--out"])
                .arg(&png)
                .arg("--exr")
                .arg(&exr));
            assert!(o.status.success(), "{}", text(&o.stderr));
            outputs.push((std::fs::read(&png).unwrap(), std::fs::read(&exr).unwrap()));
        }
        for (k, o) in outputs.iter().enumerate().skip(1) {
            assert!(o.0 == outputs[0].0, "{scene}: PNG of run {k} differs");
            assert!(o.1 == outputs[0].1, "{scene}: EXR of run {k} differs");
        }
    }
}

/// `--jobs 1` and `--jobs 4` judge a suite alike: the JSON and JUnit reports are equal but for
/// the times they measure, and so are the report's images, byte for byte. The suite mixes
/// passing scenes, failing ones (stale goldens) and one without a golden.
#[test]
fn one_job_and_four_give_identical_reports() {
    let suite = synthetic_suite("jobs", 10, 32, 24);
    let o = run(ambit().arg("regress").arg(&suite).arg("--update"));
    assert!(o.status.success(), "{}", text(&o.stderr));
    // Two goldens go stale (another scene's frame), one goes missing.
    std::fs::copy(suite.join("s00.png"), suite.join("s03.png")).unwrap();
    std::fs::copy(suite.join("s01.png"), suite.join("s07.png")).unwrap();
    std::fs::remove_file(suite.join("s05.png")).unwrap();
    let out = temp_dir("jobs-out");
    let reports: Vec<(serde_json::Value, String, BTreeMap<String, Vec<u8>>)> = ["1", "4"]
        .iter()
        .map(|jobs| {
            let (json_path, junit, report) = (
                out.join(format!("{jobs}.json")),
                out.join(format!("{jobs}.xml")),
                out.join(format!("report-{jobs}")),
            );
            let o = run(ambit()
                .arg("regress")
                .arg(&suite)
                .args(["--jobs", jobs, "--json"])
                .arg(&json_path)
                .arg("--junit")
                .arg(&junit)
                .arg("--report")
                .arg(&report));
            assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
            let mut v = json(&json_path);
            strip_times(&mut v);
            let xml = std::fs::read_to_string(&junit).unwrap();
            let xml = xml
                .split(" time=\"")
                .enumerate()
                .map(|(k, part)| {
                    if k == 0 {
                        part
                    } else {
                        part.split_once('"').unwrap().1
                    }
                })
                .collect::<String>();
            (v, xml, snapshot(&report.join("images")))
        })
        .collect();
    assert_eq!(summary(&reports[0].0), (10, 7, 3, 0));
    assert!(reports[0].0 == reports[1].0, "the JSON reports differ");
    assert_eq!(reports[0].1, reports[1].1, "the JUnit reports differ");
    assert!(!reports[0].2.is_empty());
    assert!(reports[0].2 == reports[1].2, "the report images differ");
}

/// Removes every measured time (`seconds`, `*_ms`) from a JSON report.
fn strip_times(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(m) => {
            m.retain(|k, _| k != "seconds" && !k.ends_with("_ms"));
            m.values_mut().for_each(strip_times);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(strip_times),
        _ => {}
    }
}

/// SIGINT in the middle of `--update`: the process stops (exit 130), and every file of the
/// suite is either exactly as it was or exactly as a complete update writes it; no temporary
/// file is left and the suite holds no other file.
#[test]
fn sigint_during_update_leaves_every_file_whole() {
    let n = 40;
    let suite = synthetic_suite("sigint", n, 320, 240);
    // Stale goldens (wrong colour) for every scene, so every one would be rewritten.
    for k in 0..n {
        ambit::frame::Frame::filled(320, 240, glam::Vec4::new(0.0, 1.0, 0.0, 1.0))
            .save_png(&suite.join(format!("s{k:02}.png")))
            .unwrap();
    }
    let before = snapshot(&suite);
    // The fully updated state, from a copy.
    let full = temp_dir("sigint-full");
    for (name, bytes) in &before {
        std::fs::write(full.join(name), bytes).unwrap();
    }
    let o = run(ambit().arg("regress").arg(&full).arg("--update"));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let after = snapshot(&full);

    // A report folder from an earlier run: an interrupted run leaves it as it was.
    let report = temp_dir("sigint-report");
    std::fs::write(report.join("index.html"), b"earlier").unwrap();
    let mut child = ambit()
        .arg("regress")
        .arg(&suite)
        .args(["--update", "--jobs", "2", "--report"])
        .arg(&report)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let lines = BufReader::new(child.stdout.take().unwrap()).lines();
    // Wait for the first golden written (the scene lines come at the end, sorted by name),
    // then interrupt.
    let start = std::time::Instant::now();
    let changed = || {
        before
            .iter()
            .any(|(name, bytes)| std::fs::read(suite.join(name)).is_ok_and(|b| b != *bytes))
    };
    while !changed() {
        assert!(start.elapsed().as_secs() < 120, "no golden written");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let rest: Vec<String> = lines.map(|l| l.unwrap()).collect();
    let status = child.wait().unwrap();
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    assert!(
        !err.contains("vulkan:") && !err.contains("panicked"),
        "{err}"
    );
    assert_eq!(
        status.code(),
        Some(130),
        "not interrupted mid-run: {err}\n{rest:?}"
    );
    assert!(err.contains("interrupted after"), "{err}");
    // Only scenes done in full are reported: none cut short reads as a failure.
    assert!(!rest.is_empty(), "{rest:?}");
    for line in &rest {
        assert!(line.contains("golden updated"), "{line}");
    }
    let mut sorted = rest.clone();
    sorted.sort();
    assert_eq!(rest, sorted, "scene lines sorted by name");
    // No images/ half state: the report folder is exactly as it was.
    let report_files: Vec<String> = std::fs::read_dir(&report)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(report_files, ["index.html"]);
    assert_eq!(
        std::fs::read(report.join("index.html")).unwrap(),
        b"earlier"
    );

    no_temp_files(&suite);
    let now = snapshot(&suite);
    assert_eq!(
        now.keys().collect::<Vec<_>>(),
        before.keys().collect::<Vec<_>>(),
        "files appeared or vanished"
    );
    let (mut kept, mut updated) = (0, 0);
    for (name, bytes) in &now {
        if *bytes == before[name] {
            kept += 1;
        } else {
            assert!(
                *bytes == after[name],
                "{name} is neither the old nor the new golden"
            );
            updated += 1;
        }
    }
    eprintln!("interrupted --update: {updated} goldens updated, {kept} files as they were");
    assert!(updated >= 1 && updated < n, "{updated} of {n} updated");
}

/// Where Debian's chromium is, or `None` (skip) outside CI.
fn chromium() -> Option<PathBuf> {
    for c in ["chromium", "chromium-browser", "google-chrome"] {
        if let Ok(o) = Command::new("sh")
            .args(["-c", &format!("command -v {c}")])
            .output()
        {
            let p = text(&o.stdout).trim().to_string();
            if o.status.success() && !p.is_empty() {
                return Some(PathBuf::from(p));
            }
        }
    }
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!("chromium not found (scripts/install-deps.sh installs it); required when CI=true");
    }
    eprintln!("skipped: chromium not found (apt-get install chromium)");
    None
}

fn headless(browser: &Path, profile: &Path) -> Command {
    let mut c = Command::new(browser);
    c.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--disable-dev-shm-usage",
        "--hide-scrollbars",
        "--virtual-time-budget=10000",
    ])
    .arg(format!("--user-data-dir={}", profile.display()));
    c
}

/// Reads attribute `name` of the first tag holding `marker` in `html`.
fn attribute(html: &str, marker: &str, name: &str) -> Option<String> {
    let at = html.find(marker)?;
    let start = html[..at].rfind('<')?;
    let end = at + html[at..].find('>')?;
    let tag = &html[start..end];
    let key = format!("{name}=\"");
    let v = tag.find(&key)? + key.len();
    Some(tag[v..v + tag[v..].find('"')?].to_string())
}

/// The report opens from the file system in headless chromium: the page loads, every image
/// in it decodes (its own check, run on `load`, sets `#selfcheck`), and the summary it shows
/// matches the JSON of the same run.
#[test]
fn html_report_loads_in_headless_chromium() {
    let Some(browser) = chromium() else {
        return;
    };
    // A suite with passes, a failure and a missing golden.
    let suite = synthetic_suite("html", 5, 64, 48);
    let o = run(ambit().arg("regress").arg(&suite).arg("--update"));
    assert!(o.status.success(), "{}", text(&o.stderr));
    std::fs::remove_file(suite.join("s04.png")).unwrap();
    ambit::frame::Frame::filled(64, 48, glam::Vec4::new(0.5, 0.0, 0.0, 1.0))
        .save_png(&suite.join("s01.png"))
        .unwrap();
    let out = temp_dir("html-out");
    let report = out.join("report");
    let o = run(ambit()
        .arg("regress")
        .arg(&suite)
        .arg("--report")
        .arg(&report)
        .arg("--json")
        .arg(out.join("r.json")));
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stdout));
    let v = json(&out.join("r.json"));
    let (total, passed, failed, errors) = summary(&v);
    assert_eq!((total, passed, failed, errors), (5, 3, 2, 0));
    no_temp_files(&report);
    no_temp_files(&report.join("images"));
    // Images the page shows: golden, new, diff for scenes with a golden; new alone without.
    let expected_images = 4 * 3 + 1;

    let index = report.join("index.html");
    let profile = temp_dir("chromium-profile");
    let o = headless(&browser, &profile)
        .arg("--dump-dom")
        .arg(format!("file://{}", index.display()))
        .output()
        .unwrap();
    let dom = text(&o.stdout);
    assert!(o.status.success(), "chromium failed: {}", text(&o.stderr));
    let attr = |m: &str, a: &str| {
        attribute(&dom, m, a).unwrap_or_else(|| panic!("no {a} on {m} in:\n{dom}"))
    };
    assert_eq!(
        attr("id=\"selfcheck\"", "data-done"),
        "1",
        "the page's script did not run"
    );
    assert_eq!(
        attr("id=\"selfcheck\"", "data-broken"),
        "0",
        "images failed to decode"
    );
    assert_eq!(
        attr("id=\"selfcheck\"", "data-images"),
        expected_images.to_string()
    );
    for (key, want) in [
        ("total", total),
        ("passed", passed),
        ("failed", failed),
        ("errors", errors),
    ] {
        assert_eq!(
            attr("id=\"summary\"", &format!("data-{key}")),
            want.to_string(),
            "{key}"
        );
    }
    // The shown text agrees with the attributes, and failures come first.
    assert!(dom.contains(&format!("{passed} passed")) && dom.contains(&format!("{failed} failed")));
    let first_pass = dom.find("class=\"pass\"").unwrap();
    for id in ["scene-s01", "scene-s04"] {
        assert!(
            dom.find(id).unwrap() < first_pass,
            "{id} is not listed before the passes"
        );
    }
    // And a screenshot renders (kept beside the report).
    let shot = out.join("report.png");
    let o = headless(&browser, &profile)
        .arg("--window-size=1400,1000")
        .arg(format!("--screenshot={}", shot.display()))
        .arg(format!("file://{}", index.display()))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let img = image::open(&shot).expect("screenshot decodes");
    assert_eq!((img.width(), img.height()), (1400, 1000));
}

/// What an embedder's observer saw of a run.
#[derive(Default)]
struct Seen {
    started: std::sync::Mutex<Vec<usize>>,
    rendered: std::sync::Mutex<Vec<String>>,
    finished: std::sync::Mutex<Vec<(String, ambit::regress::Status)>>,
    stop: bool,
}

impl ambit::regress::Observer for Seen {
    fn started(&self, scenes: usize) {
        self.started.lock().unwrap().push(scenes);
    }
    fn rendering(&self, name: &str) {
        self.rendered.lock().unwrap().push(name.to_string());
    }
    fn finished(&self, result: &ambit::regress::SceneResult) {
        let mut f = self.finished.lock().unwrap();
        f.push((result.name.clone(), result.status));
    }
    fn stop_requested(&self) -> bool {
        self.stop
    }
}

#[test]
fn run_suite_is_callable_by_an_embedder() {
    use ambit::regress::{run_suite, Outcome, RunError, RunOptions, Status};
    let gpu = ambit::vk::GpuOptions {
        validation: ambit::vk::ValidationMode::Require,
        device_name: None,
    };
    let suite = synthetic_suite("embedder", 3, 32, 24);
    // Outside the suite: nothing but --update writes into it.
    let out = temp_dir("embedder-out");
    let json_path = out.join("run.json");
    let options = RunOptions {
        suite: suite.clone(),
        update: true,
        jobs: Some(2),
        json: Some(json_path.clone()),
        ..RunOptions::default()
    };
    // No goldens: --update writes all three, and every scene then passes.
    let seen = Seen::default();
    let Outcome::Finished(run) = run_suite(&options, &gpu, &seen).unwrap() else {
        panic!("not interrupted");
    };
    assert_eq!(
        (run.summary.total, run.summary.added, run.summary.passed),
        (3, 3, 3)
    );
    assert_eq!(*seen.started.lock().unwrap(), [3]);
    let mut rendered = seen.rendered.lock().unwrap().clone();
    rendered.sort();
    assert_eq!(rendered, ["s00", "s01", "s02"]);
    let mut finished = seen.finished.lock().unwrap().clone();
    finished.sort_by(|a, b| a.0.cmp(&b.0));
    assert_eq!(
        finished,
        ["s00", "s01", "s02"].map(|n| (n.to_string(), Status::Pass))
    );
    for k in 0..3 {
        assert!(suite.join(format!("s{k:02}.png")).is_file());
    }
    // The JSON written is the run returned.
    assert_eq!(summary(&json(&json_path)), (3, 3, 0, 0));
    no_temp_files(&suite);

    // A stop asked for before the first scene: nothing rendered, nothing written.
    let before = snapshot(&suite);
    let stopped = Seen {
        stop: true,
        ..Seen::default()
    };
    let outcome = run_suite(
        &RunOptions {
            json: Some(json_path.with_file_name("again.json")),
            ..options.clone()
        },
        &gpu,
        &stopped,
    )
    .unwrap();
    assert_eq!(
        outcome,
        Outcome::Interrupted {
            done: 0,
            total: 3,
            goldens_written: 0
        }
    );
    assert!(stopped.rendered.lock().unwrap().is_empty());
    assert_eq!(snapshot(&suite), before);

    // Bad options fail before any device opens, naming the option.
    let e = run_suite(
        &RunOptions {
            json: Some(suite.join("m.json")),
            ..options.clone()
        },
        &gpu,
        &(),
    )
    .unwrap_err();
    assert!(matches!(e, RunError::Clash(_)), "{e}");
    let e = run_suite(
        &RunOptions {
            jobs: Some(0),
            ..options.clone()
        },
        &gpu,
        &(),
    )
    .unwrap_err();
    assert!(matches!(e, RunError::NoJobs), "{e}");
    let e = run_suite(
        &RunOptions {
            filter: Some("zzz".into()),
            ..options
        },
        &gpu,
        &(),
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        format!("{}: no scene matches --filter zzz", suite.display())
    );
}
