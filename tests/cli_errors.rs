//! The command line's failure modes: one line naming the cause and the fix, a non-zero exit,
//! no panic, and nothing written.

use std::path::PathBuf;
use std::process::{Command, Output};

fn ambit() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_ambit"));
    c.env_remove("AMBIT_DEVICE")
        .env("AMBIT_VALIDATION", "require");
    c
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ambit-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn assert_clean_failure(o: &Output, needle: &str) {
    let err = stderr(o);
    assert!(!o.status.success(), "expected failure, got success: {err}");
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.starts_with("error: "), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(err.contains(needle), "missing {needle:?} in: {err}");
}

#[test]
fn no_driver_names_the_package() {
    let dir = temp_dir("nodriver");
    let out = dir.join("f.png");
    let o = ambit()
        .env("VK_DRIVER_FILES", dir.join("none.json"))
        .env("VK_ICD_FILENAMES", dir.join("none.json"))
        .args(["render", "--width", "8", "--height", "8", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_clean_failure(&o, "mesa-vulkan-drivers");
    assert!(!out.exists());
}

#[test]
fn missing_validation_layer_names_the_package() {
    let dir = temp_dir("nolayer");
    let o = ambit()
        .env("VK_LAYER_PATH", &dir)
        .env("XDG_DATA_DIRS", &dir)
        .env("XDG_DATA_HOME", &dir)
        .env("XDG_CONFIG_DIRS", &dir)
        .env("HOME", &dir)
        .arg("info")
        .output()
        .unwrap();
    // The loader may still find system layers through paths it always searches; the test
    // checks the message only when it did report the layer missing.
    if !o.status.success() {
        assert_clean_failure(&o, "vulkan-validationlayers");
    } else {
        eprintln!("note: the loader found the validation layer despite VK_LAYER_PATH");
    }
}

#[test]
fn unknown_device_lists_the_available_ones() {
    let o = ambit()
        .args(["--device", "no-such-gpu-xyz", "info"])
        .output()
        .unwrap();
    assert_clean_failure(&o, "no Vulkan device matches \"no-such-gpu-xyz\"");
}

#[test]
fn unwritable_output_is_refused_before_rendering() {
    let dir = temp_dir("unwritable");
    let out = dir.join("missing/sub/f.png");
    let o = ambit()
        .args(["render", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_clean_failure(&o, "does not exist");
    assert!(!out.exists());
}

#[test]
fn zero_and_oversized_resolutions_are_refused() {
    let dir = temp_dir("size");
    let out = dir.join("f.png");
    let o = ambit()
        .args(["render", "--width", "0", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_clean_failure(&o, "--width must be at least 1");
    let o = ambit()
        .args(["render", "--width", "100000", "--height", "4", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_clean_failure(&o, "exceeds the device's largest image");
    assert!(
        std::fs::read_dir(&dir).unwrap().next().is_none(),
        "something was written"
    );
}

#[test]
fn default_scene_renders_and_says_where_it_wrote() {
    let dir = temp_dir("default");
    let out = dir.join("frame.png");
    let exr = dir.join("frame.exr");
    let o = ambit()
        .args(["render", "--width", "64", "--height", "36", "--out"])
        .arg(&out)
        .arg("--exr")
        .arg(&exr)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains(&format!("wrote {}", out.display())), "{text}");
    let png = ambit::frame::Frame::load(&out).unwrap();
    let hdr = ambit::frame::Frame::load(&exr).unwrap();
    assert_eq!(
        (png.width, png.height, hdr.width, hdr.height),
        (64, 36, 64, 36)
    );
    // The PNG is the clamped sRGB encoding of the EXR, pixel for pixel.
    let encoded = hdr.to_srgb8();
    let png8: Vec<[u8; 3]> = png.to_srgb8();
    assert_eq!(encoded, png8);
    // Something was lit: objects cover a good part of the frame.
    let covered = hdr.pixels.iter().filter(|p| p.w == 1.0).count();
    assert!(covered > 64 * 36 / 4, "only {covered} covered pixels");
    assert!(
        !stderr(&o).contains("vulkan:"),
        "validation output: {}",
        stderr(&o)
    );
}
