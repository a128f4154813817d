//! `ambit render`: one scene to PNG (and EXR) on the GPU or with the CPU reference, with
//! `--explain` to show what the frame simulates and what it skips.

use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{bail, Context, Result};

use ambit::frame::{DisplayImage, PngCompression};
use ambit::render::{
    FrameOptions, FramePlan, OutputNeeds, Renderer, ShaderSelection, TargetFormat,
};
use ambit::timings::phase;
use ambit::vk::{Gpu, GpuOptions};

/// The parsed `render` arguments.
pub struct RenderArgs<'a> {
    pub scene: Option<&'a Path>,
    pub out: &'a Path,
    pub exr: Option<&'a Path>,
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub reference: bool,
    pub explain: bool,
    pub png_compression: &'a str,
    pub format: &'a str,
    pub variant: &'a str,
}

fn frame_options(args: &RenderArgs<'_>) -> Result<FrameOptions> {
    let needs = OutputNeeds {
        display: true,
        float: args.exr.is_some(),
    };
    let mut options = FrameOptions::for_outputs(needs);
    if args.format != "auto" {
        options.format = TargetFormat::parse(args.format).with_context(|| {
            format!(
                "--format {}: expected auto, rgba8, rgba16f or rgba32f",
                args.format
            )
        })?;
        if args.exr.is_some() && options.format != TargetFormat::Rgba32F {
            bail!(
                "--format {} cannot produce --exr (the EXR holds 32-bit floats: use rgba32f or auto)",
                args.format
            );
        }
    }
    options.selection = match args.variant {
        "specialized" => ShaderSelection::Specialized,
        "uber" => ShaderSelection::Uber,
        other => bail!("--variant {other}: expected specialized or uber"),
    };
    Ok(options)
}

/// Prints the feature set, the variant and why, the target, and what is skipped.
fn explain(plan: &FramePlan) {
    println!("feature set:");
    for line in plan.features.to_string().lines() {
        println!("  {line}");
    }
    println!(
        "fragment variant: {} ({})",
        plan.variant.module.variant,
        plan.variant.selection.name()
    );
    for r in &plan.variant.reasons {
        println!("  - {r}");
    }
    println!("colour target: {}", target_reason(plan));
    if plan.depth {
        println!("depth: D32_SFLOAT, cleared, tested and never stored");
    } else {
        println!(
            "depth: none (every object is one-sided and convex, and their screen rectangles \
             are disjoint: no pixel is covered twice)"
        );
    }
    println!(
        "back faces culled on {} of {} objects",
        plan.features.one_sided_objects,
        plan.features.one_sided_objects + plan.features.two_sided_objects
    );
    if plan.variant.skipped.is_empty() {
        println!("skipped: nothing");
    } else {
        println!("skipped:");
        for s in &plan.variant.skipped {
            println!("  - {s}");
        }
    }
}

fn target_reason(plan: &FramePlan) -> String {
    match plan.format {
        TargetFormat::Rgba8Srgb => "rgba8 (R8G8B8A8_SRGB), as requested".into(),
        TargetFormat::Rgba16F => "rgba16f (R16G16B16A16_SFLOAT): PNG only, half floats \
                                  encoded to sRGB through a table on readback (faster on \
                                  lavapipe than sRGB on write)"
            .into(),
        TargetFormat::Rgba32F if plan.features.outputs.float => {
            "rgba32f (R32G32B32A32_SFLOAT): the EXR keeps linear, unclamped f32 values".into()
        }
        TargetFormat::Rgba32F => "rgba32f (R32G32B32A32_SFLOAT), as requested".into(),
    }
}

/// Renders one scene.
pub fn render(options: &GpuOptions, args: &RenderArgs<'_>) -> Result<ExitCode> {
    crate::check_output(args.out, "png", "--out")?;
    if let Some(e) = args.exr {
        crate::check_output(e, "exr", "--exr")?;
    }
    let png = PngCompression::parse(args.png_compression).with_context(|| {
        format!(
            "--png-compression {}: expected fast, default or best",
            args.png_compression
        )
    })?;
    let frame_options = frame_options(args)?;
    let bar = crate::progress();
    bar.set_message("loading the scene");
    let t = phase("load scene");
    let mut scene = crate::load_scene(args.scene)?;
    t.end();
    for (flag, v) in [("--width", args.width), ("--height", args.height)] {
        if v == Some(0) {
            bail!("{flag} must be at least 1");
        }
    }
    scene.width = args.width.unwrap_or(scene.width);
    scene.height = args.height.unwrap_or(scene.height);
    let name = args
        .scene
        .map_or("the built-in default scene".to_string(), |p| {
            p.display().to_string()
        });
    if args.explain {
        if let Some(choice) = &scene.ambient_auto {
            println!("ambient: {}", choice.explain());
            for c in &choice.candidates {
                println!(
                    "  - {:<20} relative RMSE {:.5}, cost {:.4}, {} bytes{}",
                    c.setting.name(),
                    c.rel_rmse,
                    c.cost,
                    c.bytes,
                    if c.within_budget {
                        ""
                    } else {
                        " (over budget)"
                    }
                );
            }
        }
        if args.reference {
            println!("CPU reference: f64 shading of every term, no variants");
        } else {
            let mut plan = Renderer::plan(&scene, &frame_options);
            plan.features.outputs = OutputNeeds {
                display: true,
                float: args.exr.is_some(),
            };
            explain(&plan);
        }
    }

    let start = Instant::now();
    let (display, float) = if args.reference {
        bar.set_message("rendering with the CPU reference");
        let _t = phase("reference render");
        let r = ambit::reference::render(&scene, &ambit::reference::ReferenceOptions::default())?;
        (DisplayImage::from_frame(&r.frame), Some(r.frame))
    } else {
        let t = Instant::now();
        let p = phase("open device");
        let gpu = Gpu::new(options)?;
        p.end();
        log::info!("device opened in {:.1} ms", t.elapsed().as_secs_f64() * 1e3);
        let limit = gpu.info().max_image_dimension_2d;
        if scene.width > limit || scene.height > limit {
            bail!(
                "{}x{} exceeds the device's largest image ({limit}x{limit}); use --width/--height",
                scene.width,
                scene.height
            );
        }
        let t = Instant::now();
        bar.set_message("rendering on the GPU");
        let p = phase("render on GPU");
        let mut renderer = Renderer::new(&gpu)?;
        renderer.render_with(&scene, &frame_options)?;
        p.end();
        log::info!(
            "first frame (pipeline, uploads, shader JIT, readback) in {:.1} ms",
            t.elapsed().as_secs_f64() * 1e3
        );
        for (pass, ms) in &renderer.last_pass_times().passes {
            log::info!("gpu pass {pass}: {ms:.3} ms");
        }
        let _t = phase("read back");
        if args.exr.is_some() {
            let frame = renderer.frame()?;
            (DisplayImage::from_frame(&frame), Some(frame))
        } else {
            (renderer.display_image()?, None)
        }
    };
    let elapsed = start.elapsed();
    let t = Instant::now();
    bar.set_message("writing");
    let p = phase("write PNG");
    display.save_png(args.out, png).context("writing the PNG")?;
    log::info!(
        "PNG encoded and written in {:.1} ms",
        t.elapsed().as_secs_f64() * 1e3
    );
    p.end();
    if let Some(e) = args.exr {
        let _t = phase("write EXR");
        float
            .as_ref()
            .expect("EXR output renders to a float target")
            .save_exr(e)
            .context("writing the EXR")?;
    }
    bar.finish_and_clear();
    println!(
        "rendered {name} at {}x{} with the {} in {:.1} ms",
        scene.width,
        scene.height,
        if args.reference {
            "CPU reference"
        } else {
            "GPU"
        },
        elapsed.as_secs_f64() * 1e3
    );
    println!("wrote {}", args.out.display());
    if let Some(e) = args.exr {
        println!("wrote {}", e.display());
    }
    Ok(ExitCode::SUCCESS)
}
