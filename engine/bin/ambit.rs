//! The `ambit` command line: render scenes on the GPU or with the CPU reference, compare
//! images, fit and probe ambient models, and describe the device.

mod ambient;
mod bench;
mod regress;
mod render;
mod study;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Result};
use clap::{Parser, Subcommand};

use ambit::frame::Frame;
use ambit::scene::Scene;
use ambit::vk::{Gpu, GpuOptions, ValidationMode};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A spinner on stderr naming the current step of a long command. It appears only once the
/// command has run for a second, and only when stderr is a terminal (indicatif hides it
/// otherwise), so quick commands, pipes and tests see nothing.
pub(crate) fn progress() -> ProgressBar {
    let bar = ProgressBar::hidden();
    if let Ok(style) = ProgressStyle::with_template("{spinner} {msg} ({elapsed})") {
        bar.set_style(style);
    }
    let shown = bar.clone();
    std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_secs(1));
        if !shown.is_finished() {
            shown.set_draw_target(ProgressDrawTarget::stderr());
            shown.enable_steady_tick(std::time::Duration::from_millis(100));
        }
    });
    bar
}

#[derive(Parser)]
#[command(
    name = "ambit",
    version,
    about = "Render and measure approximate ambient lighting on Vulkan"
)]
struct Cli {
    /// Validation layer: off (the default), auto (on when installed), require. Overrides
    /// AMBIT_VALIDATION.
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
        /// Print the scene's feature set, the shader variant chosen and why, the target format
        /// and what the frame skips, then render.
        #[arg(long)]
        explain: bool,
        /// PNG compression effort: fast, default or best.
        #[arg(long, default_value = "fast")]
        png_compression: String,
        /// Colour target: auto (rgba8 for a PNG, rgba32f with --exr), rgba8, rgba16f, rgba32f.
        #[arg(long, default_value = "auto")]
        format: String,
        /// Fragment shader: specialized (for the scene's features) or uber.
        #[arg(long, default_value = "specialized")]
        variant: String,
    },
    /// Measure frame times of scenes x shader variants x target formats, interleaved round by
    /// round on one device.
    Bench {
        /// Scene files (TOML).
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
        /// Measured frames per case.
        #[arg(long, default_value_t = 30)]
        frames: usize,
        /// Warm-up frames per case (after the first, which is always discarded).
        #[arg(long, default_value_t = 5)]
        warmup: usize,
        /// Variants to measure (repeat or comma-separate): specialized, uber, floor.
        #[arg(long, default_values_t = ["specialized".to_string(), "uber".to_string(), "floor".to_string()])]
        variant: Vec<String>,
        /// Colour targets to measure (repeat or comma-separate): auto, rgba8, rgba16f, rgba32f.
        #[arg(long, default_values_t = ["auto".to_string()])]
        format: Vec<String>,
        /// Override the scenes' width in pixels.
        #[arg(long)]
        width: Option<u32>,
        /// Override the scenes' height in pixels.
        #[arg(long)]
        height: Option<u32>,
        /// PNG compression effort for the encode timing: fast, default or best.
        #[arg(long, default_value = "fast")]
        png_compression: String,
        /// Write the results as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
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
    /// Fit ambient models to environments and look at them over the sphere.
    #[command(subcommand)]
    Ambient(ambient::AmbientCommand),
    /// Describe the selected Vulkan device, driver, limits and validation.
    Info,
    /// Render a suite of scenes and compare each with its golden image (exit 0 all pass,
    /// 1 any fails, 2 the suite is broken).
    Regress(regress::RegressArgs),
    /// Accuracy against exact irradiance and GPU cost of every ambient setting on every
    /// environment, in one run: study.json, study.md and pareto.png.
    Study(study::StudyArgs),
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
    let _t = ambit::timings::phase("whole process");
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
    e.chain()
        .map(|c| c.to_string())
        .collect::<Vec<_>>()
        .join(": ")
}

fn run(cli: &Cli) -> Result<ExitCode> {
    match &cli.command {
        Command::Info => info(cli),
        Command::Regress(args) => Ok(regress::run(args, &gpu_options(cli))),
        Command::Study(args) => study::run(&gpu_options(cli), args),
        Command::Ambient(cmd) => ambient::run(cmd, &gpu_options(cli)),
        Command::Render {
            scene,
            out,
            exr,
            width,
            height,
            reference,
            explain,
            png_compression,
            format,
            variant,
        } => render::render(
            &gpu_options(cli),
            &render::RenderArgs {
                scene: scene.as_deref(),
                out,
                exr: exr.as_deref(),
                width: *width,
                height: *height,
                reference: *reference,
                explain: *explain,
                png_compression,
                format,
                variant,
            },
        ),
        Command::Bench {
            scenes,
            frames,
            warmup,
            variant,
            format,
            width,
            height,
            png_compression,
            json,
        } => bench::bench(
            &gpu_options(cli),
            &bench::BenchArgs {
                scenes,
                frames: *frames,
                warmup: *warmup,
                variants: variant,
                formats: format,
                width: *width,
                height: *height,
                png_compression,
                json: json.as_deref(),
            },
        ),
        Command::Compare {
            actual,
            expected,
            diff,
            tolerance,
            max_fraction,
            min_psnr,
            json,
        } => compare(
            actual,
            expected,
            diff.as_deref(),
            *tolerance,
            *max_fraction,
            *min_psnr,
            *json,
        ),
    }
}

fn info(cli: &Cli) -> Result<ExitCode> {
    let gpu = Gpu::new(&gpu_options(cli))?;
    let i = gpu.info();
    println!("device:              {} ({})", i.name, i.device_type);
    println!("driver:              {}", i.driver);
    println!("vulkan:              {}", i.api_version);
    println!(
        "validation:          {}",
        if i.validation { "on" } else { "off" }
    );
    println!("max image 2D:        {}", i.max_image_dimension_2d);
    println!("max image cube:      {}", i.max_image_dimension_cube);
    println!("max push constants:  {} bytes", i.max_push_constants_size);
    println!("max uniform range:   {} bytes", i.max_uniform_buffer_range);
    println!(
        "max compute group:   {} invocations",
        i.max_compute_work_group_invocations
    );
    println!("sub-pixel precision: {} bits", i.sub_pixel_precision_bits);
    match i.timestamp_period_ns {
        Some(p) => println!("timestamps:          {p} ns per tick"),
        None => println!("timestamps:          unsupported"),
    }
    Ok(ExitCode::SUCCESS)
}

/// Checks an output path's extension and that its folder exists.
pub(crate) fn check_output(path: &Path, ext: &str, flag: &str) -> Result<()> {
    let got = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if got.as_deref() != Some(ext) {
        bail!("{flag} {}: expected a .{ext} file name", path.display());
    }
    regress::check_parent(path, flag)
}

/// A scene file, or the built-in default scene.
fn load_scene(path: Option<&Path>) -> Result<Scene> {
    Ok(match path {
        Some(p) => ambit::scene::read_scene(p)?.resolve()?,
        None => ambit::scene::default_scene(),
    })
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
