//! `--trace FILE` from the command line (validation on): every command that takes it writes
//! a Chrome trace that parses, names its process, threads and GPU track, nests its spans
//! per thread, names its GPU passes as `ambit bench` does and places each GPU pass inside
//! the CPU span of the submission that ran it; a bad path fails in one line and writes
//! nothing. [`check_trace`] is shared with the study's test (tests/cli/study.rs), which
//! runs `study --quick` once for all its checks.

use crate::support::{ambit, temp_dir};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Output;

use serde_json::Value;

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

/// A complete event of the trace, times in nanoseconds.
#[derive(Clone, Debug)]
pub struct Span {
    pub name: String,
    pub tid: u64,
    pub start: i64,
    pub end: i64,
    pub args: Value,
}

impl Span {
    /// How far either way a GPU pass may lie from where it is placed (`args.uncertainty_ns`;
    /// 0 for CPU spans), plus the nanosecond the trace's microsecond times may round off.
    pub fn slack(&self) -> i64 {
        self.args["uncertainty_ns"].as_i64().unwrap_or(0) + 1
    }
}

/// What [`check_trace`] found.
#[derive(Debug)]
pub struct Trace {
    /// CPU spans (every thread).
    pub cpu: Vec<Span>,
    /// GPU passes.
    pub gpu: Vec<Span>,
    /// The GPU track's name.
    pub gpu_track: Option<String>,
}

impl Trace {
    /// Whether some CPU span's name contains `word`.
    pub fn has_phase(&self, word: &str) -> bool {
        self.cpu.iter().any(|s| s.name.contains(word))
    }
}

fn ns(v: &Value) -> i64 {
    (v.as_f64().expect("a number of microseconds") * 1e3).round() as i64
}

/// Parses a trace file and checks what every trace must hold: metadata naming the process
/// `process`, every thread with events and the GPU track; complete events properly nested
/// on each thread; GPU pass names those of `ambit bench`; every GPU pass inside the CPU
/// span of its submission (the span whose `submission` argument is the pass's).
pub fn check_trace(path: &Path, process: &str) -> Trace {
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap())
        .unwrap_or_else(|e| panic!("{}: not JSON: {e}", path.display()));
    let events = doc["traceEvents"].as_array().expect("traceEvents");
    let mut names: BTreeMap<u64, String> = BTreeMap::new();
    let mut process_name = None;
    let mut spans = Vec::new();
    let mut cats: BTreeMap<u64, String> = BTreeMap::new();
    for e in events {
        let tid = e["tid"].as_u64().expect("tid");
        assert_eq!(e["pid"].as_u64(), events[0]["pid"].as_u64(), "one process");
        match e["ph"].as_str().unwrap() {
            "M" => match e["name"].as_str().unwrap() {
                "process_name" => process_name = e["args"]["name"].as_str().map(String::from),
                "thread_name" => {
                    names.insert(tid, e["args"]["name"].as_str().unwrap().to_string());
                }
                "thread_sort_index" => {}
                other => panic!("unexpected metadata {other}"),
            },
            "X" => {
                let start = ns(&e["ts"]);
                let dur = ns(&e["dur"]);
                assert!(dur >= 0, "{e}");
                cats.insert(tid, e["cat"].as_str().unwrap().to_string());
                spans.push(Span {
                    name: e["name"].as_str().unwrap().to_string(),
                    tid,
                    start,
                    end: start + dur,
                    args: e["args"].clone(),
                });
            }
            other => panic!("unexpected phase {other} in {e}"),
        }
    }
    assert_eq!(process_name.as_deref(), Some(process));
    for s in &spans {
        assert!(names.contains_key(&s.tid), "track {} has no name", s.tid);
    }
    // Nesting: on each track, sorted by start (longest first), each event lies inside the
    // innermost open one or after it.
    let mut by_tid: BTreeMap<u64, Vec<&Span>> = BTreeMap::new();
    for s in &spans {
        by_tid.entry(s.tid).or_default().push(s);
    }
    for list in by_tid.values_mut() {
        list.sort_by_key(|s| (s.start, -s.end));
        let mut open: Vec<&Span> = Vec::new();
        for s in list.iter() {
            while open.last().is_some_and(|o| o.end <= s.start) {
                open.pop();
            }
            if let Some(o) = open.last() {
                assert!(
                    s.end <= o.end,
                    "{} ({}..{}) overlaps {} ({}..{}) on track {}",
                    s.name,
                    s.start,
                    s.end,
                    o.name,
                    o.start,
                    o.end,
                    s.tid
                );
            }
            open.push(s);
        }
    }
    let (gpu, cpu): (Vec<Span>, Vec<Span>) = spans
        .into_iter()
        .partition(|s| cats.get(&s.tid).map(String::as_str) == Some("gpu"));
    let gpu_tids: BTreeSet<u64> = gpu.iter().map(|s| s.tid).collect();
    assert!(gpu_tids.len() <= 1, "one device, one GPU track");
    let gpu_track = gpu_tids.iter().next().map(|t| names[t].clone());
    if let Some(t) = &gpu_track {
        assert!(t.starts_with("GPU: ") && t.len() > 5, "{t}");
    }
    for g in &gpu {
        assert!(
            [
                "forward",
                "readback",
                "irradiance filter",
                "ambient probe",
                "probe reduction"
            ]
            .contains(&g.name.as_str()),
            "{}",
            g.name
        );
        let n = g.args["submission"]
            .as_u64()
            .expect("a GPU pass names its submission");
        let sub = cpu
            .iter()
            .find(|c| c.args["submission"].as_u64() == Some(n))
            .unwrap_or_else(|| panic!("no CPU span of submission {n}"));
        // Placed to within its stated uncertainty (the calibration's; 0 at the fence).
        let slack = g.args["uncertainty_ns"]
            .as_i64()
            .expect("a GPU pass states its uncertainty");
        assert!(
            slack <= 20_000,
            "GPU {} placed to within {slack} ns only",
            g.name
        );
        assert!(
            sub.start <= g.start + slack && g.end <= sub.end + slack,
            "GPU {} ({}..{} ± {slack} ns) outside its submission {} ({}..{})",
            g.name,
            g.start,
            g.end,
            sub.name,
            sub.start,
            sub.end
        );
        assert!(
            ["calibrated", "fence"].contains(&g.args["clock"].as_str().unwrap()),
            "{}",
            g.args
        );
    }
    Trace {
        cpu,
        gpu,
        gpu_track,
    }
}

#[test]
fn render_traces_every_phase_and_both_passes() {
    let dir = temp_dir("render");
    let trace = dir.join("render.json");
    let o = ambit()
        .arg("render")
        .arg(sample("environment_sh9.toml"))
        .args(["--width", "48", "--height", "32", "--out"])
        .arg(dir.join("f.png"))
        .arg("--exr")
        .arg(dir.join("f.exr"))
        .arg("--trace")
        .arg(&trace)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let t = check_trace(&trace, "ambit render");
    for word in [
        "load", "decode", "fit", "upload", "record", "submit", "wait", "readback", "encode",
        "write",
    ] {
        assert!(t.has_phase(word), "no {word} span");
    }
    let passes: BTreeSet<&str> = t.gpu.iter().map(|g| g.name.as_str()).collect();
    assert_eq!(passes, BTreeSet::from(["forward", "readback"]));
    // One frame: one forward and one readback, in that order, in one submission.
    assert_eq!(t.gpu.len(), 2);
    assert!(t.gpu[0].end <= t.gpu[1].start + 1);
    assert_eq!(t.gpu[0].args["submission"], t.gpu[1].args["submission"]);
}

#[test]
fn bench_gpu_passes_are_the_bench_passes() {
    let dir = temp_dir("bench");
    let (trace, json) = (dir.join("bench.json"), dir.join("results.json"));
    let o = ambit()
        .arg("bench")
        .arg(sample("default.toml"))
        .args([
            "--frames", "3", "--warmup", "1", "--width", "32", "--height", "24",
        ])
        .arg("--json")
        .arg(&json)
        .arg("--trace")
        .arg(&trace)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let t = check_trace(&trace, "ambit bench");
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let bench: BTreeSet<String> = doc["results"][0]["passes"]
        .as_object()
        .unwrap()
        .keys()
        .cloned()
        .collect();
    let traced: BTreeSet<String> = t.gpu.iter().map(|g| g.name.clone()).collect();
    assert!(!bench.is_empty());
    assert_eq!(traced, bench);
    // First frame, warm-up and measured frames: at least 1 + 1 + 3 forward passes.
    assert!(t.gpu.iter().filter(|g| g.name == "forward").count() >= 5);
    let device = doc["results"][0]["device"].as_str().unwrap();
    assert_eq!(t.gpu_track.as_deref(), Some(&*format!("GPU: {device}")));
}

#[test]
fn regress_and_bake_write_traces() {
    let dir = temp_dir("regress");
    let suite = dir.join("suite");
    std::fs::create_dir_all(&suite).unwrap();
    let scene = std::fs::read_to_string(sample("default.toml"))
        .unwrap()
        .replace("width = 1280", "width = 32")
        .replace("height = 720", "height = 24");
    std::fs::write(suite.join("tiny.toml"), scene).unwrap();
    let trace = dir.join("regress.json");
    // No golden yet: the answer is no (exit 1), and the trace is written all the same.
    let o = ambit()
        .arg("regress")
        .arg(&suite)
        .arg("--trace")
        .arg(&trace)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let t = check_trace(&trace, "ambit regress");
    assert!(t.gpu.iter().any(|g| g.name == "forward"));

    let room = "[output]\nwidth = 16\nheight = 16\n[camera]\nprojection = \"perspective\"\n\
        position = [0.0, 1.0, 3.0]\ntarget = [0.0, 0.5, 0.0]\nfov_y_degrees = 60.0\n\
        [[objects]]\nmesh = \"plane\"\nscale = 2.0\n[[lights]]\ntype = \"point\"\n\
        color = [1.0, 1.0, 1.0]\nposition = [0.0, 1.8, 0.5]\n[ambient]\nmodel = \"sh9\"\n\
        [ambient.probes]\nmin = [-1.0, 0.0, -1.0]\nmax = [1.0, 2.0, 1.0]\ncounts = [2, 1, 1]\n\
        resolution = 4\n";
    let scene = dir.join("room.toml");
    std::fs::write(&scene, room).unwrap();
    let trace = dir.join("bake.json");
    let o = ambit()
        .arg("bake")
        .arg(&scene)
        .arg("--out")
        .arg(dir.join("room.probes"))
        .arg("--trace")
        .arg(&trace)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let t = check_trace(&trace, "ambit bake");
    assert!(t.has_phase("bake probes"));
    // Two probes of six faces, each one frame, then the captures reduced on the GPU.
    assert!(t.gpu.iter().filter(|g| g.name == "forward").count() >= 12);
    let reductions: Vec<&Span> = t
        .gpu
        .iter()
        .filter(|g| g.name == "probe reduction")
        .collect();
    assert!(!reductions.is_empty());
    let last_capture = t
        .gpu
        .iter()
        .filter(|g| g.name == "forward")
        .max_by_key(|g| g.end);
    // Placed by different calibrations: in order to within both placements' uncertainty.
    let last_capture = last_capture.unwrap();
    assert!(reductions
        .iter()
        .any(|r| r.start + r.slack() + last_capture.slack() >= last_capture.end));
}

#[test]
fn the_irradiance_filter_runs_on_the_gpu_track_before_the_frame() {
    let dir = temp_dir("filter");
    let trace = dir.join("filter.json");
    let o = ambit()
        .arg("render")
        .arg(sample("environment_cubemap.toml"))
        .args(["--width", "32", "--height", "24", "--out"])
        .arg(dir.join("f.png"))
        .arg("--trace")
        .arg(&trace)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let t = check_trace(&trace, "ambit render");
    assert!(t.has_phase("filter"));
    let filters: Vec<&Span> = t
        .gpu
        .iter()
        .filter(|g| g.name == "irradiance filter")
        .collect();
    let forward: Vec<&Span> = t.gpu.iter().filter(|g| g.name == "forward").collect();
    assert!(!filters.is_empty() && forward.len() == 1, "{:?}", t.gpu);
    // The cube is filtered (each dispatch round a submission of its own, in order) before
    // the frame samples it; every pass lies in its submission (check_trace).
    // Placed by different calibrations: in order to within both placements' uncertainty.
    let before = |a: &Span, b: &Span| a.end <= b.start + a.slack() + b.slack();
    for pair in filters.windows(2) {
        assert!(before(pair[0], pair[1]), "{pair:?}");
    }
    assert!(filters.iter().all(|f| before(f, forward[0])));
    // The filter's GPU time is a real part of its CPU span: each pass lasts longer than 0.
    assert!(filters.iter().all(|f| f.end > f.start));
}

#[test]
fn a_bad_trace_path_fails_in_one_line_and_writes_nothing() {
    let dir = temp_dir("bad");
    let file = dir.join("a-file");
    std::fs::write(&file, "keep").unwrap();
    let scene = dir.join("scene.toml");
    std::fs::write(
        &scene,
        std::fs::read_to_string(sample("default.toml")).unwrap(),
    )
    .unwrap();
    let before = std::fs::read(&scene).unwrap();
    for (bad, names) in [
        (dir.clone(), dir.clone()),          // a folder
        (file.join("t.json"), file.clone()), // a file where a folder must be
        (scene.clone(), scene.clone()),      // the scene it reads
    ] {
        let out = dir.join("f.png");
        let o = ambit()
            .arg("render")
            .arg(&scene)
            .args(["--width", "16", "--height", "16", "--out"])
            .arg(&out)
            .arg("--trace")
            .arg(&bad)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.contains("--trace") && err.contains(&*names.display().to_string()),
            "{err}"
        );
        assert!(!out.exists(), "nothing is rendered");
    }
    assert_eq!(std::fs::read(&scene).unwrap(), before);
    assert_eq!(std::fs::read(&file).unwrap(), b"keep");
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 2, "{left:?}");
}
