//! `ambit render`: one scene to PNG (and EXR) on the GPU, with the CPU reference, or with the
//! truth in place of the ambient term (`--truth`, [`ambit::truth`]), with
//! `--explain` to show what the frame simulates and what it skips.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Args;

use ambit::frame::{DisplayImage, PngCompression};
use ambit::render::{FrameOptions, OutputNeeds, Renderer, TargetFormat};
use ambit::timings::phase;
use ambit::vk::{Gpu, GpuOptions};

use crate::args::{Format, PngArgs, RenderVariant, SizeArgs};

/// Arguments of `ambit render`.
#[derive(Args)]
pub struct RenderArgs {
    /// Scene file (TOML). Without it, the built-in default scene is rendered.
    scene: Option<PathBuf>,
    /// Output PNG (8-bit sRGB, clamped).
    #[arg(long, default_value = "frame.png")]
    out: PathBuf,
    /// Also write a 32-bit float OpenEXR (linear, unclamped).
    #[arg(long)]
    exr: Option<PathBuf>,
    #[command(flatten)]
    size: SizeArgs,
    /// Render with the CPU reference renderer instead of the GPU.
    #[arg(long)]
    reference: bool,
    /// Render with the truth in place of the ambient term: `E_ind/π` traced on the CPU (the
    /// scene's probe bounce count, its background for escaping rays); prints the standard
    /// error of the frame's mean.
    #[arg(long, conflicts_with = "reference")]
    truth: bool,
    /// Samples per pixel of `--truth` (a square number gives a jittered grid).
    #[arg(long, requires = "truth", default_value_t = ambit::truth::DEFAULT_SAMPLES,
          value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    samples: u32,
    /// Print the scene's feature set, the shader variant chosen and why, the target format
    /// and what the frame skips, then render.
    #[arg(long)]
    explain: bool,
    #[command(flatten)]
    png: PngArgs,
    /// Colour target.
    #[arg(long, value_enum, default_value_t = Format::Auto)]
    format: Format,
    /// Fragment shader.
    #[arg(long, value_enum, default_value_t = RenderVariant::Specialized)]
    variant: RenderVariant,
}

fn frame_options(args: &RenderArgs) -> Result<FrameOptions> {
    let needs = OutputNeeds {
        display: true,
        float: args.exr.is_some(),
    };
    let mut options = FrameOptions::for_outputs(needs);
    if let Some(format) = args.format.target() {
        options.format = format;
        if args.exr.is_some() && format != TargetFormat::Rgba32F {
            bail!(
                "--format {} cannot produce --exr (the EXR holds 32-bit floats: use rgba32f or auto)",
                format.name()
            );
        }
    }
    options.selection = args.variant.into();
    Ok(options)
}

/// Renders one scene.
pub fn render(options: &GpuOptions, args: &RenderArgs) -> Result<ExitCode> {
    let (out, exr) = (args.out.as_path(), args.exr.as_deref());
    crate::check_output(out, "png", "--out")?;
    if let Some(e) = exr {
        crate::check_output(e, "exr", "--exr")?;
    }
    let desc = args
        .scene
        .as_deref()
        .map(ambit::scene::read_scene)
        .transpose()?;
    ambit::cli::Guard::new()
        .scene_opt(desc.as_ref())
        .output("--out", out)
        .output_opt("--exr", exr)
        .check()?;
    let png = PngCompression::from(args.png.png_compression);
    let frame_options = frame_options(args)?;
    let bar = crate::progress();
    bar.set_message(match &desc {
        Some(d)
            if matches!(
                d.ambient,
                ambit::scene::AmbientDesc::Fitted { .. } | ambit::scene::AmbientDesc::Auto { .. }
            ) =>
        {
            "loading the scene and fitting its ambient model"
        }
        _ => "loading the scene",
    });
    let t = phase("load scene");
    let mut scene = crate::load_scene(desc)?;
    t.end();
    args.size.check()?;
    args.size.apply(&mut scene);
    let name = args
        .scene
        .as_deref()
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
        if args.truth {
            println!(
                "truth: CPU path tracing of the ambient term, {} samples per pixel, {} bounce(s)",
                args.samples,
                ambit::truth::bounces_of(&scene)
            );
        } else if args.reference {
            println!("CPU reference: f64 shading of every term, no variants");
        } else if searches_probes(&scene) {
            println!(
                "ambient: model = \"auto\" with [ambient.probes]: the volume is chosen by the bake \
                 (below, with the frame's plan)"
            );
        } else {
            let mut plan = Renderer::plan(&scene, &frame_options);
            plan.features.outputs = OutputNeeds {
                display: true,
                float: exr.is_some(),
            };
            print!("{}", plan.explain());
        }
    }

    let start = Instant::now();
    let mut truth_line = None;
    let (display, float) = if args.truth {
        bar.set_message("tracing the truth on the CPU");
        let _t = phase("truth render");
        let options = ambit::truth::TruthOptions::for_scene(&scene, args.samples);
        let t = ambit::truth::render(&scene, &options)?;
        truth_line = Some(format!(
            "truth: {} samples per pixel, {} bounce(s); frame mean {:.6} {:.6} {:.6}, standard error {:.3} % of the mean ({:.3} % of the ambient term's mean)",
            t.samples,
            t.bounces,
            t.mean.x,
            t.mean.y,
            t.mean.z,
            100.0 * t.relative_std_error(),
            100.0 * t.term_relative_std_error()
        ));
        (
            DisplayImage::from_frame(&t.frame).encode_png_in_background(png),
            Some(t.frame),
        )
    } else if args.reference {
        bar.set_message("rendering with the CPU reference");
        let _t = phase("reference render");
        let r = ambit::reference::render(&scene, &ambit::reference::ReferenceOptions::default())?;
        (
            DisplayImage::from_frame(&r.frame).encode_png_in_background(png),
            Some(r.frame),
        )
    } else {
        let t = Instant::now();
        let p = phase("open device");
        let gpu = Gpu::new(options)?;
        p.end();
        log::info!("device opened in {:.1} ms", t.elapsed().as_secs_f64() * 1e3);
        if let Some(why) = gpu.info().frame_too_large(scene.width, scene.height) {
            bail!("{why}; use --width/--height");
        }
        let t = Instant::now();
        let p = phase("render on GPU");
        let mut renderer = Renderer::new(&gpu)?;
        bar.set_message(match scene.ambient {
            ambit::scene::Ambient::FilteredCubemap { .. } => {
                "preparing the scene: uploads, pipelines, filtering the irradiance cube"
            }
            _ => "preparing the scene: uploads, pipelines",
        });
        renderer.prepare(&scene)?;
        if args.explain && searches_probes(&scene) {
            if let Some(out) = renderer.bake(&scene)? {
                if let Some(choice) = &out.choice {
                    print_volume_choice(choice);
                }
                let baked = ambit::scene::Scene {
                    ambient: ambit::probes::bake::ambient_of(&out.baked.volume),
                    ..scene.clone()
                };
                let mut plan = Renderer::plan(&baked, &frame_options);
                plan.features.outputs = OutputNeeds {
                    display: true,
                    float: exr.is_some(),
                };
                print!("{}", plan.explain());
            }
        }
        bar.set_message("rendering on the GPU");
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
        // The PNG encodes on its own thread while the renderer and the device are torn
        // down at the end of this block.
        if exr.is_some() {
            let frame = renderer.frame()?;
            (
                DisplayImage::from_frame(&frame).encode_png_in_background(png),
                Some(frame),
            )
        } else {
            (
                renderer.display_image()?.encode_png_in_background(png),
                None,
            )
        }
    };
    let elapsed = start.elapsed();
    let t = Instant::now();
    bar.set_message("writing");
    let p = phase("write PNG");
    display.save(out).context("writing the PNG")?;
    log::info!(
        "PNG encoded and written in {:.1} ms",
        t.elapsed().as_secs_f64() * 1e3
    );
    p.end();
    if let Some(e) = exr {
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
        if args.truth {
            "truth (CPU)"
        } else if args.reference {
            "CPU reference"
        } else {
            "GPU"
        },
        elapsed.as_secs_f64() * 1e3
    );
    if let Some(line) = truth_line {
        println!("{line}");
    }
    println!("wrote {}", out.display());
    if let Some(e) = exr {
        println!("wrote {}", e.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// Whether `scene`'s ambient is a probe volume that `model = "auto"` chooses when baked.
fn searches_probes(scene: &ambit::scene::Scene) -> bool {
    matches!(&scene.ambient, ambit::scene::Ambient::Bake(b) if b.search.is_some())
}

/// `--explain` of `model = "auto"` with probes: the choice and every candidate.
pub fn print_volume_choice(choice: &ambit::lighting::auto::VolumeChoice) {
    println!("ambient: {}", choice.explain());
    if choice.held_out_inside_geometry > 0 {
        println!(
            "  ({} held-out points inside geometry left out)",
            choice.held_out_inside_geometry
        );
    }
    for c in &choice.candidates {
        println!(
            "  - {:<22} relative RMSE {:.5}, max error {:.4}, cost {}, {} bytes{}",
            c.name(),
            c.rel_rmse,
            c.max_error,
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
