//! The `ambit` command line: render scenes on the GPU or with the CPU reference, compare
//! images, fit and probe ambient models, and describe the device.

mod ambient;
mod args;
mod bake;
mod bench;
mod regress;
mod render;
#[cfg(feature = "study")]
mod study;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Result};
use clap::{Parser, Subcommand};

use ambit::frame::Frame;
use ambit::scene::Scene;
use ambit::vk::{Gpu, GpuOptions};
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
    #[command(flatten)]
    gpu: args::GpuArgs,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file (or the built-in default scene) to PNG and optionally EXR.
    Render(render::RenderArgs),
    /// Bake a scene's probe volume ([ambient.probes]) on the GPU and write it to a file.
    Bake(bake::BakeArgs),
    /// Measure frame times of scenes x shader variants x target formats, interleaved round by
    /// round on one device.
    Bench(bench::BenchArgs),
    /// Compare two images (PNG or EXR): prints metrics, exits non-zero over tolerance.
    Compare(CompareArgs),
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
    #[cfg(feature = "study")]
    Study(study::StudyArgs),
}

/// Arguments of `ambit compare`.
#[derive(clap::Args)]
struct CompareArgs {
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
}

/// Parses the command line; a rejected value of a closed set is one line and exit status 1,
/// like every other error.
fn parse() -> Result<Cli, ExitCode> {
    Cli::try_parse().map_err(|e| match args::rejected_value(&e) {
        Some(line) => {
            eprintln!("error: {line}");
            ExitCode::FAILURE
        }
        None => e.exit(),
    })
}

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = match parse() {
        Ok(cli) => cli,
        Err(code) => return code,
    };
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
    let gpu = cli.gpu.options();
    match &cli.command {
        Command::Info => info(&gpu),
        Command::Regress(args) => Ok(regress::run(args, &gpu)),
        #[cfg(feature = "study")]
        Command::Study(args) => study::run(&gpu, args),
        Command::Ambient(cmd) => ambient::run(cmd, &gpu),
        Command::Render(args) => render::render(&gpu, args),
        Command::Bake(args) => bake::bake(&gpu, args),
        Command::Bench(args) => bench::bench(&gpu, args),
        Command::Compare(args) => compare(args),
    }
}

fn info(options: &GpuOptions) -> Result<ExitCode> {
    let gpu = Gpu::new(options)?;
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
    ambit::atomic::check_destination(path).map_err(|e| anyhow::anyhow!("{flag} {e}"))
}

/// A scene file, or the built-in default scene.
fn load_scene(path: Option<&Path>) -> Result<Scene> {
    Ok(match path {
        Some(p) => ambit::scene::read_scene(p)?.resolve()?,
        None => ambit::scene::default_scene(),
    })
}

fn compare(args: &CompareArgs) -> Result<ExitCode> {
    let diff = args.diff.as_deref();
    if let Some(d) = diff {
        check_output(d, "png", "--diff")?;
    }
    let a = Frame::load(&args.actual)?;
    let b = Frame::load(&args.expected)?;
    let policy = ambit::compare::Tolerance {
        max_channel_error: args.tolerance / 255.0,
        max_fraction_over: args.max_fraction,
        min_psnr_db: args.min_psnr,
        ..Default::default()
    };
    let report = ambit::compare::compare(&a, &b, &policy, None)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{report}");
    }
    if let Some(d) = diff {
        ambit::compare::write_diff_png(d, &a, &b)?;
        if !args.json {
            println!("wrote {}", d.display());
        }
    }
    Ok(if report.passed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
