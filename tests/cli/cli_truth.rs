//! `ambit render --truth` end to end: the frame written as PNG and EXR with the standard
//! error printed, the same frame twice for the same `--samples`, the frame differing from
//! `--reference` only where the ambient term is, and bad flags refused in one line with
//! nothing written.

use crate::support::{ambit, temp_dir};
use std::process::Output;

use ambit::frame::Frame;

fn ok(o: Output) -> String {
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A floor, a red emissive wall and a cube, one point light, a probe volume of 2 bounces.
const ROOM: &str = "[output]\nwidth = 32\nheight = 24\n[camera]\nprojection = \"perspective\"\n\
    position = [0.0, 1.0, 3.0]\ntarget = [0.0, 0.5, 0.0]\nfov_y_degrees = 60.0\n\
    [[objects]]\nmesh = \"plane\"\nscale = 2.0\n\
    [[objects]]\nmesh = \"plane\"\ntranslation = [-2.0, 1.0, 0.0]\nrotation_degrees = [0.0, 0.0, -90.0]\n\
    [objects.material]\ndiffuse = [0.0, 0.0, 0.0]\nemission = [1.0, 0.2, 0.1]\n\
    [[objects]]\nmesh = \"cube\"\ntranslation = [0.75, 0.5, 0.0]\nscale = 0.4\n\
    [[lights]]\ntype = \"point\"\ncolor = [1.0, 1.0, 1.0]\nposition = [0.0, 1.8, 0.5]\n\
    [ambient]\nmodel = \"sh9\"\n[ambient.probes]\nmin = [-1.5, 0.0, -1.0]\nmax = [1.5, 2.0, 1.0]\n\
    counts = [2, 1, 1]\nresolution = 4\nbounces = 2\n";

#[test]
fn render_truth_writes_the_frame_and_prints_its_standard_error() {
    let dir = temp_dir("ok");
    let scene = dir.join("room.toml");
    std::fs::write(&scene, ROOM).unwrap();
    let run = |name: &str, extra: &[&str]| {
        let (png, exr) = (
            dir.join(format!("{name}.png")),
            dir.join(format!("{name}.exr")),
        );
        let out = ok(ambit()
            .arg("render")
            .arg(&scene)
            .args(extra)
            .arg("--out")
            .arg(&png)
            .arg("--exr")
            .arg(&exr)
            .output()
            .unwrap());
        assert!(png.is_file());
        (out, Frame::load(&exr).unwrap())
    };
    let (out, a) = run("a", &["--truth", "--samples", "4"]);
    assert!(
        out.contains("truth: 4 samples per pixel, 2 bounce(s)"),
        "{out}"
    );
    assert!(out.contains("standard error"), "{out}");
    assert_eq!((a.width, a.height), (32, 24));
    let (_, b) = run("b", &["--truth", "--samples", "4"]);
    assert_eq!(a.pixels, b.pixels, "the same samples give the same frame");
    // The reference with the probes: it differs from the truth, but only where the ambient
    // term is (the emissive wall has m_A = m_D = 0: identical there).
    let (_, r) = run("r", &["--reference"]);
    let (mut same, mut differ) = (0, 0);
    for (t, r) in a.pixels.iter().zip(&r.pixels) {
        assert_eq!(t.w, r.w, "the same coverage");
        if (t.truncate() - r.truncate()).abs().max_element() < 1e-6 {
            same += 1;
        } else {
            differ += 1;
        }
    }
    assert!(same > 0 && differ > 0, "same {same}, differ {differ}");
}

#[test]
fn bad_truth_flags_are_refused_with_nothing_written() {
    let dir = temp_dir("bad");
    let scene = dir.join("room.toml");
    std::fs::write(&scene, ROOM).unwrap();
    for (args, needle) in [
        (&["--truth", "--samples", "0"][..], "--samples"),
        (&["--samples", "4"][..], "--truth"),
        (&["--truth", "--reference"][..], "--reference"),
    ] {
        let png = dir.join("x.png");
        let o = ambit()
            .arg("render")
            .arg(&scene)
            .args(args)
            .arg("--out")
            .arg(&png)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!png.exists(), "{args:?}");
    }
}

#[test]
fn study_probes_needs_a_scene_with_probes() {
    let dir = temp_dir("study");
    let plain = dir.join("plain.toml");
    std::fs::write(&plain, ROOM.split("[ambient]").next().unwrap()).unwrap();
    let out = dir.join("out");
    for (args, needle) in [
        (vec!["study", "--probes"], "--scene"),
        (
            vec!["study", "--probes", "--scene", plain.to_str().unwrap()],
            "[ambient.probes]",
        ),
    ] {
        let o = ambit().args(&args).arg("--out").arg(&out).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!out.join("study.json").exists(), "{args:?}");
    }
}
