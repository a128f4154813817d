//! When the world misbehaves: a full disk and a read-only file system under every kind of
//! output (PNG, EXR, goldens, reports, bake files), and `regress --update` killed with
//! SIGKILL at random points. Each must end in one line naming the file and the cause, exit 2,
//! and leave every earlier file as it was (a golden is the old file or the new one, never a
//! part of either).
//!
//! The small disks are tmpfs mounts made in a private mount namespace (`unshare --mount
//! --map-root-user`): nothing on the machine is touched, and the mount ends with the shell
//! that made it. Every `ambit` run requires the validation layer.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::support::{temp_dir, Scratch};

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_ambit")
}

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every file under `dir`, by its path relative to `dir`.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// What the disk is like when `ambit` runs on it.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Fault {
    /// Every byte taken (a filler file written until the disk refused more).
    Full,
    /// Mounted read-only.
    ReadOnly,
}

/// What a run on a faulty disk did.
struct Faulted {
    status: Option<i32>,
    stderr: String,
    /// The disk's files after the run (the filler excluded), by relative path.
    after: BTreeMap<String, Vec<u8>>,
}

/// Runs `ambit ARGS` with a 2 MiB tmpfs mounted at `disk`, which first receives a copy of
/// `before` (the earlier files) and is then made faulty. `ARGS` name paths under `disk`.
fn on_faulty_disk(scratch: &Scratch, before: &Path, fault: Fault, args: &[&str]) -> Faulted {
    let disk = scratch.join("disk");
    let after = scratch.join("after");
    std::fs::create_dir_all(&disk).unwrap();
    let _ = std::fs::remove_dir_all(&after);
    std::fs::create_dir_all(&after).unwrap();
    let script = r#"
        mount -t tmpfs -o size=2m tmpfs "$DISK" || exit 90
        cp -a "$BEFORE/." "$DISK/" || exit 91
        case "$FAULT" in
            full) cat /dev/zero > "$DISK/.filler" 2>/dev/null; [ -s "$DISK/.filler" ] || exit 92 ;;
            ro) mount -o remount,ro "$DISK" || exit 93 ;;
        esac
        "$AMBIT" "$@"
        code=$?
        rm -f "$DISK/.filler"
        cp -a "$DISK/." "$AFTER/" || exit 94
        exit $code
    "#;
    let fault = match fault {
        Fault::Full => "full",
        Fault::ReadOnly => "ro",
    };
    let o = in_mount_namespace(script, args, &disk, before, &after, ("FAULT", fault));
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(
        !matches!(o.status.code(), Some(90..=94)),
        "the faulty disk could not be set up (exit {:?}): {stderr}",
        o.status.code()
    );
    Faulted {
        status: o.status.code(),
        stderr,
        after: files(&after),
    }
}

/// Runs the shell `script` (arguments `args`) as root of a private mount namespace, with
/// `$DISK`, `$BEFORE`, `$AFTER`, `$AMBIT` (the binary, validation required) and one more
/// variable (`name`, `value`) set; stdout dropped.
fn in_mount_namespace(
    script: &str,
    args: &[&str],
    disk: &Path,
    before: &Path,
    after: &Path,
    (name, value): (&str, &str),
) -> Output {
    Command::new("unshare")
        .args(["--mount", "--map-root-user", "sh", "-c", script, "sh"])
        .args(args)
        .env("DISK", disk)
        .env("BEFORE", before)
        .env("AFTER", after)
        .env(name, value)
        .env("AMBIT", bin())
        .env_remove("AMBIT_DEVICE")
        .env("AMBIT_VALIDATION", "require")
        .stdout(Stdio::null())
        .output()
        .expect("run unshare (util-linux)")
}

/// The run failed as the contract says: exit 2, one line, no panic, no validation message,
/// naming `path` and the cause of `fault`; and the disk holds exactly `before`'s files.
fn assert_nothing_lost(f: &Faulted, fault: Fault, path: &Path, before: &Path) {
    let err = &f.stderr;
    assert_eq!(f.status, Some(2), "{err}");
    assert!(
        !err.contains("panicked") && !err.contains("vulkan:"),
        "{err}"
    );
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(err.starts_with("error: "), "{err}");
    assert!(
        err.contains(&path.display().to_string()),
        "{err} does not name {}",
        path.display()
    );
    let cause = match fault {
        Fault::Full => "the disk is full",
        Fault::ReadOnly => "the file system is read-only",
    };
    assert!(err.contains(cause), "{err} does not say {cause:?}");
    let old = files(before);
    assert_eq!(
        f.after.keys().collect::<Vec<_>>(),
        old.keys().collect::<Vec<_>>(),
        "files on the disk changed (a temporary or partial file left?)"
    );
    for (name, bytes) in &old {
        assert!(f.after[name] == *bytes, "{name} changed");
    }
}

/// A small scene file: the default scene's sphere and plane at `width × height`.
fn small_scene(width: u32, height: u32, colour: f32) -> String {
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
segments = 16
rings = 8
translation = [0.0, 0.6, 0.0]
scale = 0.6
[objects.material]
diffuse = [{colour}, 0.5, 0.3]
[[lights]]
type = "directional"
color = [0.9, 0.9, 0.9]
direction = [-0.4, 1.0, 0.5]
[ambient]
model = "constant"
color = [0.1, 0.1, 0.1]
"#
    )
}

/// A folder with the earlier files: `(relative path, bytes)`.
fn earlier(scratch: &Scratch, entries: &[(&str, &[u8])]) -> PathBuf {
    let dir = scratch.join("before");
    std::fs::create_dir_all(&dir).unwrap();
    for (name, bytes) in entries {
        let p = dir.join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, bytes).unwrap();
    }
    dir
}

fn disk_path(scratch: &Scratch, rel: &str) -> PathBuf {
    scratch.join("disk").join(rel)
}

#[test]
fn frames_on_a_full_or_read_only_disk_keep_the_previous_files() {
    for fault in [Fault::Full, Fault::ReadOnly] {
        for (flag, name) in [("--out", "frame.png"), ("--exr", "frame.exr")] {
            let s = temp_dir(&format!("frame-{fault:?}-{name}"));
            let before = earlier(&s, &[(name, b"the previous frame")]);
            let out = disk_path(&s, name);
            // The PNG goes to a working disk when the EXR is the one under test.
            let png = s.join("elsewhere.png");
            let mut args = vec!["render", "--width", "32", "--height", "24"];
            if flag == "--exr" {
                args.extend(["--out", png.to_str().unwrap()]);
            }
            args.extend([flag, out.to_str().unwrap()]);
            let f = on_faulty_disk(&s, &before, fault, &args);
            assert_nothing_lost(&f, fault, &out, &before);
        }
    }
}

#[test]
fn goldens_and_reports_on_a_full_disk_keep_the_previous_files() {
    // The suite lives on the full disk: `--update` cannot replace its stale golden.
    let s = temp_dir("goldens");
    let scene = small_scene(16, 12, 0.8);
    let stale = s.join("stale.png");
    ambit::frame::Frame::filled(16, 12, glam::Vec4::ONE)
        .save_png(&stale)
        .unwrap();
    let before = earlier(
        &s,
        &[
            ("suite/a.toml", scene.as_bytes()),
            ("suite/a.png", &std::fs::read(&stale).unwrap()),
        ],
    );
    let suite = disk_path(&s, "suite");
    let f = on_faulty_disk(
        &s,
        &before,
        Fault::Full,
        &["regress", suite.to_str().unwrap(), "--update"],
    );
    assert_nothing_lost(&f, Fault::Full, &suite.join("a.png"), &before);

    // The suite is elsewhere and passes; the report, JUnit and JSON files go to the full disk.
    let suite = s.join("good-suite");
    std::fs::create_dir_all(&suite).unwrap();
    std::fs::write(suite.join("a.toml"), &scene).unwrap();
    let made = Command::new(bin())
        .arg("regress")
        .arg(&suite)
        .arg("--update")
        .env("AMBIT_VALIDATION", "require")
        .output()
        .unwrap();
    assert!(
        made.status.success(),
        "{}",
        String::from_utf8_lossy(&made.stderr)
    );
    for (flag, rel) in [
        ("--report", "report/index.html"),
        ("--junit", "junit.xml"),
        ("--json", "metrics.json"),
    ] {
        let s2 = temp_dir(&format!("report{flag}"));
        let before = earlier(&s2, &[(rel, b"the previous report")]);
        let target = if flag == "--report" {
            disk_path(&s2, "report")
        } else {
            disk_path(&s2, rel)
        };
        let f = on_faulty_disk(
            &s2,
            &before,
            Fault::Full,
            &[
                "regress",
                suite.to_str().unwrap(),
                flag,
                target.to_str().unwrap(),
            ],
        );
        assert_nothing_lost(&f, Fault::Full, &target, &before);
    }
}

#[test]
fn bake_outputs_on_a_full_disk_keep_the_previous_files() {
    let scene = repo().join("samples/scenes/cornell_box.toml");
    // (A `.ktx2` name is Bevy's layout, which the Cornell box's SH9 model cannot take.)
    for name in ["room.probes", "sub/room.probes"] {
        let s = temp_dir(&format!("bake-{name}"));
        let before = earlier(&s, &[(name, b"the previous bake")]);
        let out = disk_path(&s, name);
        let f = on_faulty_disk(
            &s,
            &before,
            Fault::Full,
            &[
                "bake",
                scene.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
        );
        assert_nothing_lost(&f, Fault::Full, &out, &before);
    }
}

/// A tiny deterministic generator (SplitMix64) for the kill times.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}

#[test]
fn update_killed_at_random_points_leaves_every_golden_old_or_new() {
    const RUNS: usize = 50;
    const SCENES: usize = 12;
    let s = temp_dir("sigkill");
    let suite = s.join("suite");
    std::fs::create_dir_all(&suite).unwrap();
    for k in 0..SCENES {
        let scene = small_scene(24 + k as u32, 16, k as f32 / SCENES as f32);
        std::fs::write(suite.join(format!("s{k:02}.toml")), scene).unwrap();
    }
    let update = |suite: &Path| {
        let mut c = Command::new(bin());
        c.arg("regress")
            .arg(suite)
            .args(["--update", "--jobs", "1"])
            .env("AMBIT_VALIDATION", "require")
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        c
    };
    // The new goldens, from a run left alone; the old ones differ from them in every byte
    // count (a valid PNG each, from scenes of another size).
    let t = Instant::now();
    let o = update(&suite).output().unwrap();
    let full_run = t.elapsed();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let new: BTreeMap<String, Vec<u8>> = files(&suite)
        .into_iter()
        .filter(|(n, _)| n.ends_with(".png"))
        .collect();
    assert_eq!(new.len(), SCENES);
    let old_suite = s.join("old");
    std::fs::create_dir_all(&old_suite).unwrap();
    for k in 0..SCENES {
        let scene = small_scene(8, 8 + k as u32, 0.5);
        std::fs::write(old_suite.join(format!("s{k:02}.toml")), scene).unwrap();
    }
    assert!(update(&old_suite).status().unwrap().success());
    let old: BTreeMap<String, Vec<u8>> = files(&old_suite)
        .into_iter()
        .filter(|(n, _)| n.ends_with(".png"))
        .collect();
    for (name, bytes) in &old {
        assert_ne!(bytes, &new[name]);
    }

    // Kill times spread over the whole run, start-up included.
    let mut rng = SplitMix(0x5EED);
    let (mut saw_old, mut saw_new, mut saw_mixed) = (0, 0, 0);
    for run in 0..RUNS {
        for (name, bytes) in &old {
            std::fs::write(suite.join(name), bytes).unwrap();
        }
        let at = Duration::from_micros(rng.next() % (full_run.as_micros() as u64 * 11 / 10));
        let mut child = update(&suite).spawn().unwrap();
        std::thread::sleep(at);
        let _ = child.kill(); // SIGKILL; the run may have ended already
        child.wait().unwrap();
        let (mut n_old, mut n_new) = (0, 0);
        for (name, bytes) in files(&suite) {
            if name.ends_with(".toml") {
                continue;
            }
            if name.starts_with(".ambit-") {
                // A temporary of the killed process: hidden, never the golden's name.
                std::fs::remove_file(suite.join(&name)).unwrap();
                continue;
            }
            if bytes == old[&name] {
                n_old += 1;
            } else {
                assert!(
                    bytes == new[&name],
                    "run {run} (killed after {at:?}): {name} is neither the old golden nor the new one"
                );
                n_new += 1;
            }
        }
        assert_eq!(n_old + n_new, SCENES, "run {run}: a golden is missing");
        match (n_old, n_new) {
            (_, 0) => saw_old += 1,
            (0, _) => saw_new += 1,
            _ => saw_mixed += 1,
        }
    }
    eprintln!(
        "{RUNS} runs killed at random points of a {full_run:?} run: {saw_old} left every golden \
         old, {saw_new} every golden new, {saw_mixed} some of each"
    );
    // The kills did land while goldens were being replaced.
    assert!(
        saw_mixed + saw_new > 0,
        "no kill landed after the first golden"
    );
}

/// What happens to the goldens' folder while `regress --update` writes into it.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Midway {
    /// Remounted read-only once the first golden is written.
    ReadOnly,
    /// Removed (suite.toml and the goldens written so far) once the first golden is written.
    Removed,
}

#[test]
fn the_goldens_folder_made_read_only_or_removed_during_a_run() {
    const SCENES: usize = 30;
    let s = temp_dir("midway");
    // The scenes stay on the working disk; suite.toml and the goldens beside it go on the
    // faulty one.
    let scenes = s.join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    let mut suite_toml = String::new();
    for k in 0..SCENES {
        let path = scenes.join(format!("s{k:02}.toml"));
        std::fs::write(&path, small_scene(160, 120, k as f32 / SCENES as f32)).unwrap();
        suite_toml += &format!("[[scenes]]\nfile = {:?}\n", path.display().to_string());
    }
    // The goldens a run left alone writes.
    let clean = s.join("clean");
    std::fs::create_dir_all(&clean).unwrap();
    std::fs::write(clean.join("suite.toml"), &suite_toml).unwrap();
    let o = Command::new(bin())
        .arg("regress")
        .arg(clean.join("suite.toml"))
        .args(["--update", "--jobs", "1"])
        .env("AMBIT_VALIDATION", "require")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let goldens = files(&clean);
    assert_eq!(goldens.len(), SCENES + 1);

    let before = earlier(&s, &[("suite.toml", suite_toml.as_bytes())]);
    for midway in [Midway::ReadOnly, Midway::Removed] {
        let disk = s.join("disk");
        let after = s.join("after");
        std::fs::create_dir_all(&disk).unwrap();
        let _ = std::fs::remove_dir_all(&after);
        std::fs::create_dir_all(&after).unwrap();
        // The fault waits (at most 20 s) for the first golden. The folder is made read-only
        // as a read-only bind mount of itself: remounting the whole disk is refused while the
        // writer holds a file open, which it nearly always does; a fresh bind mount has no
        // writers yet (the rare refusal is retried, at most 10 s).
        let script = r#"
            mount -t tmpfs -o size=8m tmpfs "$DISK" || exit 90
            mkdir "$DISK/suite" && cp -a "$BEFORE/." "$DISK/suite/" || exit 91
            "$AMBIT" regress "$DISK/suite/suite.toml" --update --jobs 1 &
            pid=$!
            i=0
            until [ -e "$DISK/suite/s00.png" ] || [ $i -ge 4000 ]; do sleep 0.005; i=$((i+1)); done
            [ -e "$DISK/suite/s00.png" ] || { wait $pid; exit 95; }
            case "$MIDWAY" in
                ro) mount --bind "$DISK/suite" "$DISK/suite" || exit 93
                    i=0
                    until mount -o remount,bind,ro "$DISK/suite" 2>/dev/null; do
                        i=$((i+1)); [ $i -ge 5000 ] && exit 93; sleep 0.002
                    done ;;
                removed) rm -rf "$DISK/suite" || exit 93 ;;
            esac
            wait $pid
            code=$?
            if [ -d "$DISK/suite" ]; then cp -a "$DISK/suite/." "$AFTER/" || exit 94; fi
            exit $code
        "#;
        let name = match midway {
            Midway::ReadOnly => "ro",
            Midway::Removed => "removed",
        };
        let o = in_mount_namespace(script, &[], &disk, &before, &after, ("MIDWAY", name));
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(
            !matches!(o.status.code(), Some(90..=95)),
            "{midway:?}: the fault could not be set up (exit {:?}): {err}",
            o.status.code()
        );
        // One line naming a golden and the cause, exit 2.
        assert_eq!(o.status.code(), Some(2), "{midway:?}: {err}");
        assert!(
            !err.contains("panicked") && !err.contains("vulkan:"),
            "{err}"
        );
        assert_eq!(err.trim_end().lines().count(), 1, "{midway:?}: {err}");
        let cause = match midway {
            Midway::ReadOnly => "the file system is read-only",
            Midway::Removed => "the folder was removed while writing",
        };
        assert!(
            err.starts_with("error: ")
                && err.contains(&disk.join("suite").display().to_string())
                && err.contains(".png")
                && err.contains(cause),
            "{midway:?}: {err}"
        );
        // Whatever is left is whole: suite.toml as it was, goldens equal to the clean run's,
        // at least the first and not all of them, no temporaries.
        let left = files(&after);
        match midway {
            Midway::ReadOnly => {
                assert_eq!(left["suite.toml"], suite_toml.as_bytes());
                let written = left.keys().filter(|n| n.ends_with(".png")).count();
                assert!(
                    (1..SCENES).contains(&written),
                    "{written} of {SCENES} goldens written"
                );
            }
            Midway::Removed => assert!(left.is_empty(), "{:?}", left.keys()),
        }
        for (name, bytes) in &left {
            if midway == Midway::ReadOnly && name.starts_with(".ambit-") {
                // The temporary whose rename the read-only folder refused: hidden, never a
                // golden's name, and nothing can remove it from a read-only folder.
                continue;
            }
            assert!(
                goldens.get(name) == Some(bytes),
                "{midway:?}: {name} is not whole"
            );
        }
    }
}
