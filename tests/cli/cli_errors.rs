//! The command line's failure modes: one line naming the cause and the fix, a non-zero exit,
//! no panic, and nothing written.

use crate::support::{ambit, temp_dir};
use std::process::Output;

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn assert_clean_failure(o: &Output, needle: &str) {
    let err = stderr(o);
    assert!(!o.status.success(), "expected failure, got success: {err}");
    assert_eq!(o.status.code(), Some(2), "{err}");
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
    std::fs::write(dir.join("file"), b"").unwrap();
    let out = dir.join("file/sub/f.png");
    let o = ambit()
        .args(["render", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_clean_failure(&o, "is a file, not a folder");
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

#[test]
fn bad_scene_names_file_and_field_and_writes_nothing() {
    let dir = temp_dir("badscene");
    let scene = dir.join("bad.toml");
    std::fs::write(
        &scene,
        "[output]\nwidth = -5\n[camera]\nprojection = \"perspective\"\nposition = [0.0, 0.0, 5.0]\ntarget = [0.0, 0.0, 0.0]\nfov_y_degrees = 40.0\n",
    )
    .unwrap();
    let out = dir.join("f.png");
    let o = ambit()
        .arg("render")
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_clean_failure(&o, "bad.toml: output.width: must be between 1 and 16384");
    assert!(!out.exists());
}

#[test]
fn gpu_and_reference_renders_compare_clean_and_a_changed_image_fails() {
    let dir = temp_dir("compare");
    let (gpu, reference) = (dir.join("gpu.png"), dir.join("ref.png"));
    for (out, extra) in [(&gpu, None), (&reference, Some("--reference"))] {
        let mut c = ambit();
        c.args(["render", "--width", "96", "--height", "54", "--out"])
            .arg(out);
        if let Some(e) = extra {
            c.arg(e);
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
    }
    // The default scene's silhouettes are identical on lavapipe and the reference, so the
    // whole frame (no edge mask on the command line) is within the interior tolerance.
    let o = ambit()
        .arg("compare")
        .arg(&gpu)
        .arg(&reference)
        .arg("--json")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["passed"], true);
    assert_eq!(report["width"], 96);
    assert!(report["max_abs_error"][0].as_f64().unwrap() <= 2.0 / 255.0 + 1e-9);

    // Brighten one pixel by 10 codes: exit status 1, one pixel over, the diff image written.
    let mut f = ambit::frame::Frame::load(&gpu).unwrap();
    let p = &mut f.pixels[96 * 27 + 48];
    let code = ambit::color::quantize_u8(ambit::color::linear_to_srgb(p.x)).min(240);
    p.x = ambit::color::srgb_to_linear((code as f32 + 10.0) / 255.0);
    let changed = dir.join("changed.png");
    f.save_png(&changed).unwrap();
    let diff = dir.join("diff.png");
    let o = ambit()
        .arg("compare")
        .arg(&changed)
        .arg(&gpu)
        .arg("--json")
        .arg("--diff")
        .arg(&diff)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["pixels_over"], 1);
    assert_eq!(report["worst"]["x"], 48);
    assert_eq!(report["worst"]["y"], 27);
    let heat = image::open(&diff).unwrap().to_rgb8();
    assert_eq!(
        heat.get_pixel(48, 27).0,
        [255, 0, 0],
        "10 codes is past the red stop"
    );
    assert_eq!(heat.get_pixel(0, 0).0, [0, 0, 0]);
}

#[test]
fn missing_loader_names_the_package() {
    let dir = temp_dir("noloader");
    let o = ambit()
        .env("AMBIT_VULKAN_LIBRARY", dir.join("libvulkan.so.1"))
        .arg("info")
        .output()
        .unwrap();
    assert_clean_failure(&o, "apt-get install libvulkan1");
}
