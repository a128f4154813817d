//! Sample 5, a scene built in code (the typed scene API, checked like a scene file), rendered,
//! saved as PNG (8-bit sRGB, clamped) and EXR (32-bit float, linear, unclamped). The files
//! are read back: the EXR must hold the frame's exact values, the PNG its display encoding,
//! and the frame must match ambit's CPU reference renderer.
//!
//! `AMBIT_VALIDATION=require cargo run --example scene_in_code -- [OUT_DIR]`

use std::path::{Path, PathBuf};

use ambit::compare::{compare, Tolerance};
use ambit::frame::{DisplayImage, Frame, PngCompression};
use ambit::reference::{render as reference_render, ReferenceOptions};
use ambit::render::Renderer;
use ambit::scene::builder::{CameraDesc, LightDesc, MaterialDesc, ObjectDesc, SceneBuilder};
use ambit::scene::{AmbientDesc, Scene};
use ambit::vk::{Gpu, GpuOptions};
use anyhow::ensure;

/// Three spheres of growing shininess over a floor, a point light, SH4 ambient.
pub fn scene() -> Result<Scene, ambit::scene::SceneError> {
    let mut b = SceneBuilder::new()
        .named("scene_in_code sample")
        .size(128, 96)
        .background([0.02, 0.02, 0.03])
        .camera(CameraDesc::perspective(
            [0.0, 1.6, 6.0],
            [0.0, 0.7, 0.0],
            40.0,
        ))
        .object(ObjectDesc::plane().scale(5.0))
        .light(
            LightDesc::point([6.0, 5.5, 5.0], [1.5, 3.0, 2.0])
                .distance(1.0)
                .decay(2.0),
        )
        .ambient(AmbientDesc::Sh4(
            [
                [0.20, 0.22, 0.25],
                [0.02, 0.01, 0.00],
                [0.08, 0.09, 0.12],
                [0.01, 0.01, 0.01],
            ]
            .map(glam::Vec3::from_array),
        ));
    for (i, gamma) in [4.0f32, 32.0, 256.0].into_iter().enumerate() {
        b = b.object(
            ObjectDesc::sphere()
                .name(format!("ball {i}"))
                .translation([(i as f32 - 1.0) * 1.6, 0.7, 0.0])
                .scale(0.7)
                .material(
                    MaterialDesc::new()
                        .diffuse([0.7, 0.3 + 0.2 * i as f32, 0.2])
                        .specular([0.5; 3])
                        .shininess(gamma)
                        .emission(if i == 2 { [0.3, 0.0, 0.0] } else { [0.0; 3] }),
                ),
        );
    }
    b.build()
}

/// Renders, writes `scene.png` and `scene.exr` into `out`, checks both files and the frame.
pub fn run(out: &Path) -> anyhow::Result<(PathBuf, PathBuf)> {
    let scene = scene()?;
    let gpu = Gpu::new(&GpuOptions::from_env())?;
    let log = gpu.validation_log();
    let frame = Renderer::new(&gpu)?.render(&scene)?;
    drop(gpu);
    ensure!(
        log.errors() + log.warnings() == 0,
        "validation reported:\n{}",
        log.messages().join("\n")
    );

    std::fs::create_dir_all(out)?;
    let (png, exr) = (out.join("scene.png"), out.join("scene.exr"));
    let display = DisplayImage::from_frame(&frame);
    display.save_png(&png, PngCompression::Default)?;
    frame.save_exr(&exr)?;

    let exr_back = Frame::load(&exr)?;
    ensure!(
        exr_back.pixels == frame.pixels,
        "{} does not hold the frame's exact values",
        exr.display()
    );
    let png_back = image::open(&png)?.to_rgb8();
    ensure!(
        png_back.as_raw() == &display.rgb,
        "{} does not hold the frame's display encoding",
        png.display()
    );
    let reference = reference_render(&scene, &ReferenceOptions::default())?;
    let report = compare(
        &frame,
        &reference.frame,
        &Tolerance::default(),
        Some(&reference.edge_mask),
    )?;
    print!("{report}");
    ensure!(report.passed, "the frame differs from the CPU reference");
    Ok((png, exr))
}

#[allow(dead_code)]
fn main() -> anyhow::Result<()> {
    env_logger::init();
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("ambit-scene-in-code"));
    let (png, exr) = run(&out)?;
    println!("wrote {} and {}", png.display(), exr.display());
    Ok(())
}
