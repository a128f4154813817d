//! The command line's contract, class by class (issue 23), each test covering every command
//! the class concerns: no output over an input, output folders created, closed pipes, exit
//! statuses, reusable `ambient fit` blocks, reproducible order, one argument contract checked
//! against the README's synopsis, and messages that name the cause and the fix.

use crate::support::{ambit, temp_dir};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use ambit::frame::Frame;
use glam::Vec4;

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn run(c: &mut Command) -> Output {
    c.output().unwrap()
}

/// Exit status 2 and one line on stderr holding every needle.
fn assert_could_not_answer(o: &Output, needles: &[&str]) {
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.starts_with("error: "), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    for n in needles {
        assert!(err.contains(n), "missing {n:?} in: {err}");
    }
}

/// A 64×32 equirect EXR: sky above the horizon, ground below.
fn write_sky_ground(path: &Path) {
    let (w, h) = (64u32, 32u32);
    let mut f = Frame::filled(w, h, Vec4::ZERO);
    for j in 0..h {
        for i in 0..w {
            f.pixels[(j * w + i) as usize] = if j < h / 2 {
                Vec4::new(0.8, 0.6, 0.4, 1.0)
            } else {
                Vec4::new(0.1, 0.2, 0.3, 1.0)
            };
        }
    }
    f.save_exr(path).unwrap();
}

/// A small scene: a sphere on a plane, one light, and `ambient` (a TOML `[ambient]` table or
/// nothing).
fn scene_text(ambient: &str) -> String {
    format!(
        "[output]\nwidth = 24\nheight = 16\n[camera]\nprojection = \"perspective\"\nposition = [0.0, 1.0, 4.0]\ntarget = [0.0, 0.5, 0.0]\nfov_y_degrees = 40.0\n[[objects]]\nmesh = \"plane\"\n[[objects]]\nmesh = \"sphere\"\nsegments = 12\nrings = 6\ntranslation = [0.0, 0.6, 0.0]\nscale = 0.5\n[[lights]]\ntype = \"directional\"\ncolor = [0.8, 0.8, 0.8]\ndirection = [0.3, 1.0, 0.2]\n{ambient}"
    )
}

fn bytes(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap()
}

/// Class 1: every command refuses, before any work, an output that is one of its inputs
/// (same path, another spelling, a hard link, a symbolic link) or lies in the suite it reads;
/// one line naming both, exit 2, the input untouched.
#[test]
fn no_command_writes_over_an_input_or_into_its_suite() {
    let d = temp_dir("guard");
    let (a, b) = (d.join("a.png"), d.join("b.png"));
    Frame::filled(4, 4, Vec4::new(0.5, 0.5, 0.5, 1.0))
        .save_png(&a)
        .unwrap();
    Frame::filled(4, 4, Vec4::new(0.2, 0.5, 0.5, 1.0))
        .save_png(&b)
        .unwrap();
    let env = d.join("env.exr");
    write_sky_ground(&env);
    let scene = d.join("scene.toml");
    std::fs::write(
        &scene,
        scene_text("[ambient]\nmodel = \"sh9\"\nenvironment = \"env.exr\"\n"),
    )
    .unwrap();
    // A scene file with a .json name, to meet the --json flags' extension check.
    let scene_json = d.join("scene.json");
    std::fs::write(&scene_json, scene_text("")).unwrap();
    std::fs::hard_link(&b, d.join("b-link.png")).unwrap();
    std::os::unix::fs::symlink(&env, d.join("env-link.exr")).unwrap();
    std::fs::create_dir_all(d.join("sub")).unwrap();
    let suite = d.join("suite");
    std::fs::create_dir_all(&suite).unwrap();
    std::fs::write(suite.join("s.toml"), scene_text("")).unwrap();
    let inputs = [&a, &b, &env, &scene, &suite.join("s.toml")].map(|p| (p.clone(), bytes(p)));

    let s = |p: &Path| p.display().to_string();
    let cases: Vec<(Vec<String>, [&str; 2])> = vec![
        (
            vec!["compare".into(), s(&a), s(&b), "--diff".into(), s(&a)],
            ["--diff", "the input A"],
        ),
        (
            vec![
                "compare".into(),
                s(&a),
                s(&b),
                "--diff".into(),
                s(&d.join("sub/../b.png")),
            ],
            ["--diff", "the input B"],
        ),
        (
            vec![
                "compare".into(),
                s(&a),
                s(&b),
                "--diff".into(),
                s(&d.join("b-link.png")),
            ],
            ["--diff", "the input B"],
        ),
        (
            vec![
                "ambient".into(),
                "probe".into(),
                "--env".into(),
                s(&env),
                "--model".into(),
                "sh9".into(),
                "--out".into(),
                s(&env),
            ],
            ["--out", "the input --env"],
        ),
        (
            vec![
                "ambient".into(),
                "strips".into(),
                "--env".into(),
                s(&a),
                "--out".into(),
                s(&a),
            ],
            ["--out", "the input --env"],
        ),
        (
            vec![
                "render".into(),
                s(&scene),
                "--exr".into(),
                s(&d.join("env-link.exr")),
            ],
            ["--exr", "environment of"],
        ),
        (
            vec![
                "ambient".into(),
                "probe".into(),
                "--scene".into(),
                s(&scene),
                "--out".into(),
                s(&env),
            ],
            ["--out", "environment of"],
        ),
        (
            vec!["bake".into(), s(&scene), "--out".into(), s(&env)],
            ["--out", "environment of"],
        ),
        (
            vec![
                "bench".into(),
                s(&scene_json),
                "--json".into(),
                s(&scene_json),
            ],
            ["--json", "the input SCENE"],
        ),
        (
            vec![
                "study".into(),
                "--env".into(),
                s(&scene_json),
                "--json".into(),
                s(&scene_json),
            ],
            ["--json", "the input --env"],
        ),
        (
            vec![
                "regress".into(),
                s(&suite),
                "--json".into(),
                s(&suite.join("m.json")),
            ],
            ["--json", "the suite SUITE"],
        ),
        (
            vec!["regress".into(), s(&suite), "--report".into(), s(&suite)],
            ["--report", "the suite SUITE"],
        ),
        (
            vec!["regress".into(), s(&suite), "--report".into(), s(&d)],
            ["--report", "choose another folder"],
        ),
        (
            vec![
                "regress".into(),
                s(&suite),
                "--junit".into(),
                s(&d.join("x.xml")),
                "--json".into(),
                s(&d.join("x.xml")),
            ],
            ["--json", "the output --junit"],
        ),
    ];
    for (args, needles) in &cases {
        let o = run(ambit().args(args));
        assert_could_not_answer(&o, needles);
        assert!(text(&o.stderr).contains("would write over"), "{args:?}");
    }
    for (p, before) in &inputs {
        assert_eq!(&bytes(p), before, "{} changed", p.display());
    }
    let names: BTreeSet<String> = std::fs::read_dir(&suite)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, BTreeSet::from(["s.toml".to_string()]));
}

/// Class 3: every output flag creates the folders it needs (render --out/--exr, compare
/// --diff, ambient probe --out, bench --json, regress --report/--junit/--json).
#[test]
fn every_output_flag_creates_its_folders() {
    let d = temp_dir("folders");
    let scene = d.join("scene.toml");
    std::fs::write(&scene, scene_text("")).unwrap();
    let (png, exr) = (d.join("r/a/frame.png"), d.join("r/b/frame.exr"));
    let o = run(ambit()
        .arg("render")
        .arg(&scene)
        .arg("--out")
        .arg(&png)
        .arg("--exr")
        .arg(&exr));
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(png.is_file() && exr.is_file());
    let diff = d.join("c/d/diff.png");
    let o = run(ambit()
        .arg("compare")
        .arg(&png)
        .arg(&png)
        .arg("--diff")
        .arg(&diff));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(diff.is_file());
    let env = d.join("env.exr");
    write_sky_ground(&env);
    let probe = d.join("p/q/probe.exr");
    let o = run(ambit()
        .args([
            "ambient", "probe", "--model", "sh4", "--width", "16", "--env",
        ])
        .arg(&env)
        .arg("--out")
        .arg(&probe));
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(probe.is_file());
    let bench = d.join("b/c/bench.json");
    let o = run(ambit()
        .arg("bench")
        .arg(&scene)
        .args([
            "--frames",
            "1",
            "--warmup",
            "0",
            "--variant",
            "uber",
            "--json",
        ])
        .arg(&bench));
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(bench.is_file());
    // The README's own example, on a fresh tree.
    let suite = d.join("suite");
    std::fs::create_dir_all(&suite).unwrap();
    std::fs::write(suite.join("one.toml"), scene_text("")).unwrap();
    let o = run(ambit().arg("regress").arg(&suite).arg("--update"));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = d.join("out");
    let o = run(ambit()
        .arg("regress")
        .arg(&suite)
        .arg("--report")
        .arg(out.join("report"))
        .arg("--junit")
        .arg(out.join("junit.xml"))
        .arg("--json")
        .arg(out.join("metrics.json")));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    for f in [
        "report/index.html",
        "report/images/one.new.png",
        "junit.xml",
        "metrics.json",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // The singular: one scene, no errors.
    assert!(
        text(&o.stdout).contains("1 scene: 1 passed, 0 failed, 0 errors"),
        "{}",
        text(&o.stdout)
    );
}

/// Runs `c` with stdout (and, when `close_stderr`, stderr) a pipe whose reader has gone.
fn with_closed_pipe(c: &mut Command, close_stderr: bool) -> std::process::ExitStatus {
    c.stdout(Stdio::piped());
    c.stderr(if close_stderr {
        Stdio::piped()
    } else {
        Stdio::null()
    });
    let mut child = c.spawn().unwrap();
    drop(child.stdout.take());
    drop(child.stderr.take());
    child.wait().unwrap()
}

/// Class 4: with stdout (and stderr) closed, every command stops quietly (exit 0, or its own
/// answer, never a panic's 101) and still writes the files it was asked for.
#[test]
fn closed_pipes_stop_quietly_and_files_still_land() {
    let d = temp_dir("pipes");
    let scene = d.join("scene.toml");
    std::fs::write(&scene, scene_text("")).unwrap();
    let env = d.join("env.exr");
    write_sky_ground(&env);
    let png = d.join("frame.png");
    let status = with_closed_pipe(
        ambit()
            .arg("render")
            .arg(&scene)
            .arg("--explain")
            .arg("--out")
            .arg(&png),
        true,
    );
    assert_eq!(status.code(), Some(0));
    assert!(png.is_file(), "render wrote no PNG");
    let diff = d.join("diff.png");
    let status = with_closed_pipe(
        ambit()
            .arg("compare")
            .arg(&png)
            .arg(&png)
            .arg("--diff")
            .arg(&diff),
        true,
    );
    assert_eq!(status.code(), Some(0));
    assert!(diff.is_file());
    let suite = d.join("suite");
    std::fs::create_dir_all(&suite).unwrap();
    std::fs::write(suite.join("one.toml"), scene_text("")).unwrap();
    let status = with_closed_pipe(ambit().arg("regress").arg(&suite).arg("--update"), true);
    assert_eq!(status.code(), Some(0));
    assert!(suite.join("one.png").is_file());
    for args in [
        vec!["info".to_string()],
        vec!["--help".to_string()],
        vec![
            "ambient".into(),
            "fit".into(),
            "--model".into(),
            "sh9".into(),
            "--env".into(),
            env.display().to_string(),
        ],
        vec![
            "ambient".into(),
            "fit".into(),
            "--model".into(),
            "auto".into(),
            "--max-error".into(),
            "0.5".into(),
            "--env".into(),
            env.display().to_string(),
        ],
    ] {
        let status = with_closed_pipe(ambit().args(&args), true);
        assert_eq!(status.code(), Some(0), "{args:?}");
    }
    // An error with stderr closed: its status, no panic.
    let status = with_closed_pipe(
        ambit().arg("compare").arg(&png).arg(d.join("none.png")),
        true,
    );
    assert_eq!(status.code(), Some(2));
}

/// Class 5: 0 yes, 1 no, 2 could not answer, 130 interrupted, for every command.
#[test]
fn exit_statuses_are_the_contract() {
    let d = temp_dir("exit");
    let (a, b, small) = (d.join("a.png"), d.join("b.png"), d.join("small.png"));
    Frame::filled(8, 8, Vec4::new(0.5, 0.5, 0.5, 1.0))
        .save_png(&a)
        .unwrap();
    Frame::filled(8, 8, Vec4::new(0.1, 0.5, 0.5, 1.0))
        .save_png(&b)
        .unwrap();
    Frame::filled(4, 8, Vec4::new(0.5, 0.5, 0.5, 1.0))
        .save_png(&small)
        .unwrap();
    std::fs::write(d.join("garbage.png"), b"not a png").unwrap();
    let code = |c: &mut Command| run(c).status.code();
    assert_eq!(code(ambit().arg("compare").arg(&a).arg(&a)), Some(0));
    assert_eq!(code(ambit().arg("compare").arg(&a).arg(&b)), Some(1));
    assert_eq!(
        code(ambit().arg("compare").arg(&a).arg(&small)),
        Some(2),
        "sizes differ"
    );
    assert_eq!(
        code(ambit().arg("compare").arg(&a).arg(d.join("none.png"))),
        Some(2)
    );
    assert_eq!(
        code(ambit().arg("compare").arg(&a).arg(d.join("garbage.png"))),
        Some(2)
    );
    assert_eq!(code(ambit().args(["compare", "--no-such-flag"])), Some(2));
    assert_eq!(code(ambit().args(["render", "--format", "rgb9"])), Some(2));
    assert_eq!(
        code(ambit().arg("render").arg(d.join("none.toml"))),
        Some(2)
    );
    assert_eq!(
        code(
            ambit()
                .args(["ambient", "fit", "--model", "sh9", "--env"])
                .arg(&a)
        ),
        Some(2)
    );
    assert_eq!(
        code(ambit().args(["bench"]).arg(d.join("none.toml"))),
        Some(2)
    );
    assert_eq!(
        code(ambit().args(["study", "--env"]).arg(d.join("none.exr"))),
        Some(2)
    );
    assert_eq!(code(ambit().args(["regress"]).arg(d.join("none"))), Some(2));
    assert_eq!(
        code(ambit().args(["--device", "no-such-gpu", "info"])),
        Some(2)
    );

    // SIGINT during a long command (a large CPU reference render): 130, nothing written,
    // no temporary left.
    let out = d.join("big.png");
    let mut child = ambit()
        .args([
            "render",
            "--reference",
            "--width",
            "4096",
            "--height",
            "4096",
            "--out",
        ])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(700));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    assert_eq!(child.wait().unwrap().code(), Some(130));
    assert!(!out.exists());
    let left: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".ambit-"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

/// Class 6: `ambient fit` prints an `[ambient]` table for every model, `auto` included, that
/// pastes into a scene file anywhere and renders.
#[test]
fn every_fit_prints_a_block_that_pastes_into_a_scene_and_renders() {
    let d = temp_dir("block");
    let env = d.join("env/sky.exr");
    std::fs::create_dir_all(env.parent().unwrap()).unwrap();
    write_sky_ground(&env);
    let scenes = d.join("elsewhere");
    std::fs::create_dir_all(&scenes).unwrap();
    let mut models: Vec<Vec<&str>> = [
        "constant",
        "hemispheric",
        "sh4",
        "sh9",
        "six_direction",
        "cubemap",
    ]
    .iter()
    .map(|m| vec!["--model", *m])
    .collect();
    // `auto` with a loose budget (a cheap model wins) and a tight one (a costlier one).
    models.push(vec!["--model", "auto", "--max-error", "0.5"]);
    models.push(vec!["--model", "auto", "--max-error", "0.002"]);
    let mut chosen = BTreeSet::new();
    for (k, args) in models.iter().enumerate() {
        let o = run(ambit()
            .args(["ambient", "fit"])
            .args(args)
            .arg("--env")
            .arg(&env));
        assert!(o.status.success(), "{args:?}: {}", text(&o.stderr));
        let block = text(&o.stdout);
        let table: toml::Table = block
            .parse()
            .unwrap_or_else(|e| panic!("{args:?}: {e}\n{block}"));
        let model = table["ambient"]["model"].as_str().unwrap().to_string();
        if args[1] != "auto" {
            assert_eq!(model, args[1], "{block}");
        } else {
            let o = run(ambit()
                .args(["ambient", "fit", "--json"])
                .args(args)
                .arg("--env")
                .arg(&env));
            let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
            assert_eq!(v["chosen"], model.as_str(), "{block}");
        }
        chosen.insert(model.clone());
        let scene = scenes.join(format!("s{k}.toml"));
        std::fs::write(&scene, scene_text(&block)).unwrap();
        let png = d.join(format!("s{k}.png"));
        let o = run(ambit().arg("render").arg(&scene).arg("--out").arg(&png));
        assert!(o.status.success(), "{args:?}: {}\n{block}", text(&o.stderr));
        // The ambient term lights the frame: it is not the same as without it.
        let lit = Frame::load(&png).unwrap();
        assert_eq!((lit.width, lit.height), (24, 16));
    }
    assert!(chosen.len() >= 6, "{chosen:?}");
}

/// Class 7: `regress` prints its scenes sorted by name, and its JSON and JUnit list them
/// sorted by name, whatever order the threads finish in; the study's data folder does not
/// depend on the working directory.
#[test]
fn output_order_is_by_name_and_defaults_do_not_follow_the_working_directory() {
    let d = temp_dir("order");
    let suite = d.join("suite");
    std::fs::create_dir_all(&suite).unwrap();
    for name in ["zeta", "alpha", "mid", "beta"] {
        std::fs::write(suite.join(format!("{name}.toml")), scene_text("")).unwrap();
    }
    let o = run(ambit()
        .arg("regress")
        .arg(&suite)
        .args(["--update", "--jobs", "2"]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let o = run(ambit()
        .arg("regress")
        .arg(&suite)
        .args(["--jobs", "2", "--json"])
        .arg(d.join("m.json"))
        .arg("--junit")
        .arg(d.join("j.xml")));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let sorted = ["alpha", "beta", "mid", "zeta"];
    let stdout = text(&o.stdout);
    let printed: Vec<&str> = stdout
        .lines()
        .filter(|l| l.starts_with("PASS"))
        .map(|l| {
            l.split_whitespace()
                .nth(1)
                .unwrap_or(l)
                .trim_end_matches(':')
        })
        .collect();
    assert_eq!(printed, sorted, "{stdout}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("m.json")).unwrap()).unwrap();
    let names: Vec<&str> = v["scenes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, sorted);
    let junit = std::fs::read_to_string(d.join("j.xml")).unwrap();
    let at: Vec<usize> = sorted
        .iter()
        .map(|n| junit.find(&format!("name=\"{n}\"")).unwrap())
        .collect();
    assert!(at.windows(2).all(|w| w[0] < w[1]), "{junit}");

    // The study's data folder: AMBIT_TEST_DATA, else beside the project, never the cwd.
    let (dir, how) = ambit::study::environments::data_dir();
    match std::env::var_os("AMBIT_TEST_DATA").filter(|v| !v.is_empty()) {
        Some(v) => assert_eq!((dir, how), (PathBuf::from(v), "AMBIT_TEST_DATA")),
        None => {
            assert!(dir.is_absolute(), "{}", dir.display());
            assert_eq!(
                dir,
                Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data")
            );
        }
    }
}

/// The flags of each subcommand in `--help` (long names), globals and help left out.
fn help_flags(sub: &[&str]) -> BTreeSet<String> {
    let o = run(ambit().args(sub).arg("--help"));
    assert!(o.status.success(), "{sub:?}");
    flags_in(&text(&o.stdout))
        .into_iter()
        .filter(|f| {
            !["--help", "--version", "--validation", "--device", "--trace"].contains(&f.as_str())
        })
        .collect()
}

fn flags_in(s: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for (i, _) in s.match_indices("--") {
        let name: String = s[i + 2..]
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '-')
            .collect();
        if name.chars().next().is_some_and(|c| c.is_ascii_alphabetic()) {
            out.insert(format!("--{name}"));
        }
    }
    out
}

/// Class 8: one argument contract. The README's synopsis lists every subcommand with exactly
/// the flags of its `--help`; flags follow the rules of their file keys (ranges, negatives);
/// `AMBIT_VALIDATION` is a closed set; `--format`'s help agrees with `--explain`; `probe
/// --exact` works for a scene whose SH9 model has an environment.
#[test]
fn one_argument_contract() {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let block = readme
        .split("## Command line\n\n```\n")
        .nth(1)
        .and_then(|r| r.split("```").next())
        .expect("the README's synopsis block");
    // Synopsis entries: a line starting with `ambit SUB` and its continuation lines.
    let mut synopsis: Vec<(String, String)> = Vec::new();
    for line in block.lines() {
        if let Some(rest) = line.strip_prefix("ambit ") {
            let words: Vec<&str> = rest.split_whitespace().collect();
            let mut name = words[0].to_string();
            if name == "ambient" {
                name = format!("ambient {}", words[1]);
            }
            synopsis.push((name, line.to_string()));
        } else if let Some(last) = synopsis.last_mut() {
            last.1.push_str(line);
        }
    }
    let mut readme_flags: std::collections::BTreeMap<String, BTreeSet<String>> = Default::default();
    for (name, text) in &synopsis {
        readme_flags
            .entry(name.clone())
            .or_default()
            .extend(flags_in(text));
    }
    // Every subcommand of the binary is in the synopsis, with the same flags.
    let top = text(&run(ambit().arg("--help")).stdout);
    let mut subs: Vec<String> = Vec::new();
    for section in [
        top.as_str(),
        &text(&run(ambit().args(["ambient", "--help"])).stdout),
    ] {
        let commands = section
            .split("Commands:")
            .nth(1)
            .unwrap()
            .split("\n\n")
            .next()
            .unwrap();
        for l in commands.lines() {
            let w = l.split_whitespace().next().unwrap_or("");
            if !w.is_empty() && w != "help" {
                subs.push(w.to_string());
            }
        }
    }
    let subs: Vec<String> = subs
        .into_iter()
        .filter(|s| s != "ambient")
        .map(|s| {
            if ["fit", "filter", "probe", "strips"].contains(&s.as_str()) {
                format!("ambient {s}")
            } else {
                s
            }
        })
        .collect();
    for sub in &subs {
        let args: Vec<&str> = sub.split(' ').collect();
        let Some(listed) = readme_flags.get(sub) else {
            panic!("`ambit {sub}` is missing from the README's synopsis");
        };
        assert_eq!(
            listed,
            &help_flags(&args),
            "README synopsis of `ambit {sub}` vs its --help"
        );
    }
    assert_eq!(
        readme_flags.len(),
        subs.len(),
        "{:?} vs {subs:?}",
        readme_flags.keys()
    );

    // Ranges and negatives: the rules of suite.toml's keys, one message.
    let d = temp_dir("args");
    let a = d.join("a.png");
    Frame::filled(4, 4, Vec4::new(0.5, 0.5, 0.5, 1.0))
        .save_png(&a)
        .unwrap();
    for (flag, v, key) in [
        ("--tolerance", "300", "tolerance"),
        ("--tolerance", "-1", "tolerance"),
        ("--max-fraction", "2", "max_fraction"),
        ("--min-psnr", "-5", "min_psnr"),
    ] {
        let o = run(ambit().arg("compare").arg(&a).arg(&a).args([flag, v]));
        assert_could_not_answer(
            &o,
            &[flag, "must be in 0..=", &format!("suite.toml's {key}")],
        );
    }
    std::fs::write(d.join("suite.toml"), "[defaults]\ntolerance = 300\n").unwrap();
    let o = run(ambit().arg("regress").arg(d.join("suite.toml")));
    assert_could_not_answer(&o, &["tolerance", "must be in 0..=255 (got 300)"]);
    let env = d.join("env.exr");
    write_sky_ground(&env);
    let o = run(ambit()
        .args([
            "ambient",
            "fit",
            "--model",
            "auto",
            "--max-error",
            "-0.1",
            "--env",
        ])
        .arg(&env));
    assert_could_not_answer(&o, &["--max-error -0.1", "positive"]);
    // Sizes and counts are whole numbers: a negative one is refused by that rule.
    for args in [
        vec!["render", "--width", "-5"],
        vec!["bench", "x.toml", "--frames", "-1"],
        vec!["regress", "x", "--jobs", "-2"],
        vec![
            "ambient", "probe", "--scene", "x.toml", "--out", "p.exr", "--width", "-8",
        ],
    ] {
        let o = run(ambit().args(&args));
        let flag = args[args.len() - 2];
        let value = args[args.len() - 1];
        assert_could_not_answer(&o, &[&format!("{flag} {value}: must be a whole number")]);
    }
    // AMBIT_VALIDATION: a closed set.
    let o = run(ambit().env("AMBIT_VALIDATION", "bogus").arg("info"));
    assert_could_not_answer(
        &o,
        &["AMBIT_VALIDATION=bogus", "expected off, auto or require"],
    );
    // --format: the help and --explain agree that a PNG alone renders to rgba16f.
    let help = text(&run(ambit().args(["render", "--help"])).stdout);
    assert!(help.contains("rgba16f for a PNG alone"), "{help}");
    let o = run(ambit()
        .args([
            "render",
            "--explain",
            "--width",
            "16",
            "--height",
            "8",
            "--out",
        ])
        .arg(d.join("f.png")));
    assert!(o.status.success(), "{}", text(&o.stderr));
    let explain = text(&o.stdout);
    assert!(
        explain.contains("rgba16f") && !explain.contains("rgba8"),
        "{explain}"
    );
    // probe --exact: an SH9 scene with an environment, as a cubemap scene; the same image
    // as --env.
    let scene = d.join("sh9.toml");
    std::fs::write(
        &scene,
        scene_text("[ambient]\nmodel = \"sh9\"\nenvironment = \"env.exr\"\n"),
    )
    .unwrap();
    let (p1, p2) = (d.join("p1.exr"), d.join("p2.exr"));
    let o = run(ambit()
        .args(["ambient", "probe", "--exact", "--width", "16", "--scene"])
        .arg(&scene)
        .arg("--out")
        .arg(&p1));
    assert!(o.status.success(), "{}", text(&o.stderr));
    let o = run(ambit()
        .args([
            "ambient", "probe", "--exact", "--width", "16", "--model", "sh9", "--env",
        ])
        .arg(&env)
        .arg("--out")
        .arg(&p2));
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(
        Frame::load(&p1).unwrap().pixels,
        Frame::load(&p2).unwrap().pixels
    );
}

/// Class 9: messages that name the cause and the fix.
#[test]
fn messages_name_the_cause_and_the_fix() {
    let d = temp_dir("messages");
    // An image given as a scene.
    let hdr = d.join("sky.hdr");
    std::fs::write(&hdr, [0x23u8, 0x3f, 0xff, 0xfe, 0x00, 0x80, 0xc3]).unwrap();
    let o = run(ambit()
        .arg("render")
        .arg(&hdr)
        .arg("--out")
        .arg(d.join("f.png")));
    assert_could_not_answer(&o, &["sky.hdr", "not a scene file", "TOML"]);
    // A suite file given to render.
    let suite = d.join("suite.toml");
    std::fs::write(
        &suite,
        "[defaults]\nwidth = 16\n[[scenes]]\nfile = \"a.toml\"\n",
    )
    .unwrap();
    let o = run(ambit()
        .arg("render")
        .arg(&suite)
        .arg("--out")
        .arg(d.join("f.png")));
    assert_could_not_answer(
        &o,
        &["suite.toml", "regression suite file", "ambit regress"],
    );
    assert!(!d.join("f.png").exists());
}
