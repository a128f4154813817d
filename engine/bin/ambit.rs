//! The `ambit` command line: render scenes on the GPU or with the CPU reference, compare
//! images, fit and probe ambient models, and describe the device.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};

use ambit::frame::Frame;
use ambit::render::Renderer;
use ambit::scene::Scene;
use ambit::vk::{Gpu, GpuOptions, ValidationMode};

#[derive(Parser)]
#[command(name = "ambit", version, about = "Render and measure approximate ambient lighting on Vulkan")]
struct Cli {
    /// Validation layer: auto (on when installed), require, off. Overrides AMBIT_VALIDATION.
    #[arg(long, global = true, value_parser = ["auto", "require", "off"])]
    validation: Option<String>,
    /// Use the Vulkan device whose name contains this text. Overrides AMBIT_DEVICE.
    #[arg(long, global = true)]
    device: Option<String>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file (or the built-in default scene) to PNG and optionally EXR.
    Render {
        /// Scene file (TOML). Without it, the built-in default scene is rendered.
        scene: Option<PathBuf>,
        /// Output PNG (8-bit sRGB, clamped).
        #[arg(long, default_value = "frame.png")]
        out: PathBuf,
        /// Also write a 32-bit float OpenEXR (linear, unclamped).
        #[arg(long)]
        exr: Option<PathBuf>,
        /// Override the output width in pixels.
        #[arg(long)]
        width: Option<u32>,
        /// Override the output height in pixels.
        #[arg(long)]
        height: Option<u32>,
        /// Render with the CPU reference renderer instead of the GPU.
        #[arg(long)]
        reference: bool,
    },
    /// Compare two images (PNG or EXR): prints metrics, exits non-zero over tolerance.
    Compare {
        actual: PathBuf,
        expected: PathBuf,
        /// Write a difference heat-map PNG.
        #[arg(long)]
        diff: Option<PathBuf>,
        /// Largest allowed per-channel error in 8-bit sRGB steps (default 2).
        #[arg(long, default_value_t = 2.0)]
        tolerance: f32,
        /// Allowed fraction of pixels over the tolerance (default 0).
        #[arg(long, default_value_t = 0.0)]
        max_fraction: f32,
        /// Smallest allowed PSNR in dB (default 45).
        #[arg(long, default_value_t = 45.0)]
        min_psnr: f32,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Describe the selected Vulkan device, driver, limits and validation.
    Info,
}

fn gpu_options(cli: &Cli) -> GpuOptions {
    let mut options = GpuOptions::from_env();
    if let Some(v) = &cli.validation {
        options.validation = match v.as_str() {
            "require" => ValidationMode::Require,
            "off" => ValidationMode::Disable,
            _ => ValidationMode::Auto,
        };
    }
    if let Some(d) = &cli.device {
        options.device_name = Some(d.clone());
    }
    options
}

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = Cli::parse();
    match run(&cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", one_line(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes on one line.
fn one_line(e: &anyhow::Error) -> String {
    e.chain().map(|c| c.to_string()).collect::<Vec<_>>().join(": ")
}

fn run(cli: &Cli) -> Result<ExitCode> {
    match &cli.command {
        Command::Info => info(cli),
        Command::Render {
            scene,
            out,
            exr,
            width,
            height,
            reference,
        } => render(cli, scene.as_deref(), out, exr.as_deref(), *width, *height, *reference),
        Command::Compare {
            actual,
            expected,
            diff,
            tolerance,
            max_fraction,
            min_psnr,
            json,
        } => compare(actual, expected, diff.as_deref(), *tolerance, *max_fraction, *min_psnr, *json),
    }
}

fn info(cli: &Cli) -> Result<ExitCode> {
    let gpu = Gpu::new(&gpu_options(cli))?;
    let i = gpu.info();
    println!("device:              {} ({})", i.name, i.device_type);
    println!("driver:              {}", i.driver);
    println!("vulkan:              {}", i.api_version);
    println!("validation:          {}", if i.validation { "on" } else { "off" });
    println!("max image 2D:        {}", i.max_image_dimension_2d);
    println!("max image cube:      {}", i.max_image_dimension_cube);
    println!("max push constants:  {} bytes", i.max_push_constants_size);
    println!("max uniform range:   {} bytes", i.max_uniform_buffer_range);
    println!("max compute group:   {} invocations", i.max_compute_work_group_invocations);
    println!("sub-pixel precision: {} bits", i.sub_pixel_precision_bits);
    match i.timestamp_period_ns {
        Some(p) => println!("timestamps:          {p} ns per tick"),
        None => println!("timestamps:          unsupported"),
    }
    Ok(ExitCode::SUCCESS)
}

fn check_output(path: &Path, ext: &str, flag: &str) -> Result<()> {
    let got = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if got.as_deref() != Some(ext) {
        bail!("{flag} {}: expected a .{ext} file name", path.display());
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        bail!(
            "{flag} {}: folder {} does not exist (create it first)",
            path.display(),
            dir.display()
        );
    }
    Ok(())
}

fn load_scene(path: Option<&Path>) -> Result<Scene> {
    Ok(match path {
        Some(p) => ambit::scene::file::load_scene(p)?,
        None => ambit::scene::default_scene(),
    })
}

#[allow(clippy::too_many_arguments)]
fn render(
    cli: &Cli,
    scene_path: Option<&Path>,
    out: &Path,
    exr: Option<&Path>,
    width: Option<u32>,
    height: Option<u32>,
    reference: bool,
) -> Result<ExitCode> {
    check_output(out, "png", "--out")?;
    if let Some(e) = exr {
        check_output(e, "exr", "--exr")?;
    }
    let mut scene = load_scene(scene_path)?;
    for (flag, v) in [("--width", width), ("--height", height)] {
        if v == Some(0) {
            bail!("{flag} must be at least 1");
        }
    }
    scene.width = width.unwrap_or(scene.width);
    scene.height = height.unwrap_or(scene.height);
    let name = scene_path.map_or("the built-in default scene".to_string(), |p| p.display().to_string());

    let start = Instant::now();
    let frame: Frame = if reference {
        let r = ambit::reference::render(&scene, &ambit::reference::ReferenceOptions::default())?;
        r.frame
    } else {
        let gpu = Gpu::new(&gpu_options(cli))?;
        let limit = gpu.info().max_image_dimension_2d;
        if scene.width > limit || scene.height > limit {
            bail!(
                "{}x{} exceeds the device's largest image ({limit}x{limit}); use --width/--height",
                scene.width,
                scene.height
            );
        }
        let mut renderer = Renderer::new(&gpu)?;
        let frame = renderer.render(&scene)?;
        for (pass, ms) in &renderer.last_pass_times().passes {
            log::info!("gpu pass {pass}: {ms:.3} ms");
        }
        frame
    };
    let elapsed = start.elapsed();
    frame.save_png(out).context("writing the PNG")?;
    if let Some(e) = exr {
        frame.save_exr(e).context("writing the EXR")?;
    }
    println!(
        "rendered {name} at {}x{} with the {} in {:.1} ms",
        scene.width,
        scene.height,
        if reference { "CPU reference" } else { "GPU" },
        elapsed.as_secs_f64() * 1e3
    );
    println!("wrote {}", out.display());
    if let Some(e) = exr {
        println!("wrote {}", e.display());
    }
    Ok(ExitCode::SUCCESS)
}

fn compare(
    actual: &Path,
    expected: &Path,
    diff: Option<&Path>,
    tolerance: f32,
    max_fraction: f32,
    min_psnr: f32,
    json: bool,
) -> Result<ExitCode> {
    if let Some(d) = diff {
        check_output(d, "png", "--diff")?;
    }
    let a = Frame::load(actual)?;
    let b = Frame::load(expected)?;
    let policy = ambit::compare::Tolerance {
        max_channel_error: tolerance / 255.0,
        max_fraction_over: max_fraction,
        min_psnr_db: min_psnr,
        ..Default::default()
    };
    let report = ambit::compare::compare(&a, &b, &policy, None)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{report}");
    }
    if let Some(d) = diff {
        ambit::compare::write_diff_png(d, &a, &b)?;
        if !json {
            println!("wrote {}", d.display());
        }
    }
    Ok(if report.passed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
