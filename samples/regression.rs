//! Sample 3, a regression test in a test harness: render a scene built in code and compare
//! it with a golden image from a `#[test]`. `cargo test --example regression` runs those
//! tests on their own; `tests/samples.rs` includes this file, so `cargo test` runs them in CI.
//! `main` runs the same check and exits non-zero on a mismatch.
//!
//! The golden (`samples/golden/regression.png`, 8-bit sRGB) was rendered by this code on
//! lavapipe and checked against ambit's CPU reference when written. To re-bless it after an
//! intended change: `AMBIT_UPDATE_GOLDEN=1 cargo run --example regression` (it is written only
//! if the new frame still matches the CPU reference).
//!
//! `AMBIT_VALIDATION=require cargo test --example regression`

use std::path::{Path, PathBuf};

use ambit::color::srgb8_to_linear;
use ambit::compare::{compare, Report, Tolerance};
use ambit::frame::{DisplayImage, Frame, PngCompression};
use ambit::reference::{render as reference_render, ReferenceOptions};
use ambit::render::Renderer;
use ambit::scene::builder::{CameraDesc, LightDesc, MaterialDesc, ObjectDesc, SceneBuilder};
use ambit::scene::{AmbientDesc, Scene};
use ambit::vk::{Gpu, GpuOptions};
use anyhow::{bail, ensure};

/// The golden's path.
pub fn golden_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("samples/golden/regression.png")
}

/// The scene under test: a sphere and a cube on a plane, a spot and a directional light,
/// six-direction ambient with the lecture's colours.
pub fn scene() -> Scene {
    SceneBuilder::new()
        .named("regression sample")
        .size(96, 72)
        .camera(CameraDesc::perspective(
            [2.0, 2.5, 5.0],
            [0.0, 0.5, 0.0],
            45.0,
        ))
        .object(
            ObjectDesc::plane()
                .scale(4.0)
                .material(MaterialDesc::new().diffuse([0.5; 3])),
        )
        .object(
            ObjectDesc::sphere()
                .segments(32)
                .rings(16)
                .translation([-0.8, 1.0, 0.0])
                .material(
                    MaterialDesc::new()
                        .diffuse([0.2, 0.4, 0.8])
                        .specular([0.6; 3])
                        .shininess(40.0),
                ),
        )
        .object(
            ObjectDesc::cube()
                .scale(0.5)
                .rotation_degrees([0.0, 30.0, 0.0])
                .translation([1.0, 0.5, 0.3])
                .material(MaterialDesc::new().diffuse([0.8, 0.5, 0.2])),
        )
        .light(
            LightDesc::spot(
                [3.0, 3.0, 2.5],
                [0.0, 4.0, 1.0],
                [0.0, -1.0, -0.2],
                15.0,
                35.0,
            )
            .decay(1.0),
        )
        .light(LightDesc::directional([0.3, 0.3, 0.35], [-0.4, 1.0, 0.5]))
        .ambient(AmbientDesc::lecture_six_direction())
        .build()
        .expect("the sample scene is valid")
}

/// Renders the scene on a validated GPU (from `AMBIT_VALIDATION`), failing on any message.
pub fn render(scene: &Scene) -> anyhow::Result<Frame> {
    let gpu = Gpu::new(&GpuOptions::from_env())?;
    let log = gpu.validation_log();
    let frame = Renderer::new(&gpu)?.render(scene)?;
    drop(gpu);
    ensure!(
        log.errors() + log.warnings() == 0,
        "validation reported:\n{}",
        log.messages().join("\n")
    );
    Ok(frame)
}

/// Compares a frame's display image with the golden PNG (2 codes, no pixel over).
pub fn check_against_golden(frame: &Frame, golden: &Path) -> anyhow::Result<Report> {
    let expected = Frame::load(golden)?;
    // Like for like: the frame as the golden stores it (8-bit sRGB, clamped, opaque).
    let display = DisplayImage::from_frame(frame);
    let actual = Frame {
        width: frame.width,
        height: frame.height,
        pixels: display
            .rgb
            .chunks_exact(3)
            .map(|c| {
                glam::Vec4::new(
                    srgb8_to_linear(c[0]),
                    srgb8_to_linear(c[1]),
                    srgb8_to_linear(c[2]),
                    1.0,
                )
            })
            .collect(),
    };
    Ok(compare(&actual, &expected, &Tolerance::default(), None)?)
}

/// The whole check: render, compare with the golden (or bless it when asked).
pub fn run() -> anyhow::Result<Report> {
    let scene = scene();
    let frame = render(&scene)?;
    let golden = golden_path();
    if std::env::var("AMBIT_UPDATE_GOLDEN").is_ok_and(|v| v == "1") {
        let reference = reference_render(&scene, &ReferenceOptions::default())?;
        let r = compare(
            &frame,
            &reference.frame,
            &Tolerance::default(),
            Some(&reference.edge_mask),
        )?;
        ensure!(
            r.passed,
            "not blessing: the frame differs from the CPU reference\n{r}"
        );
        DisplayImage::from_frame(&frame).save_png(&golden, PngCompression::Best)?;
        println!("wrote {}", golden.display());
    }
    if !golden.is_file() {
        bail!(
            "{} is missing; bless it with AMBIT_UPDATE_GOLDEN=1",
            golden.display()
        );
    }
    let report = check_against_golden(&frame, &golden)?;
    print!("{report}");
    ensure!(
        report.passed,
        "the frame differs from the golden {}",
        golden.display()
    );
    Ok(report)
}

#[allow(dead_code)]
fn main() -> anyhow::Result<()> {
    env_logger::init();
    run()?;
    println!("regression: frame matches {}", golden_path().display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_matches_the_golden() {
        let report = run().unwrap();
        assert!(report.passed);
        assert_eq!(report.pixels_over, 0);
    }

    /// The check can fail: a changed light changes pixels beyond the tolerance.
    #[test]
    fn a_changed_scene_fails_the_golden() {
        let mut scene = scene();
        scene.lights.pop();
        let frame = render(&scene).unwrap();
        let report = check_against_golden(&frame, &golden_path()).unwrap();
        assert!(!report.passed, "{report}");
    }
}
