//! The `ambit` command line: render scenes on the GPU or with the CPU reference, compare
//! images, fit and probe ambient models, and describe the device.

// Every print of the binary goes through `ambit::cli::say`, which stops quietly when the
// reader of stdout or stderr has gone away (`ambit info | head -1`) instead of panicking; the
// command carries on, writes its files and exits with its own status. These shadow the
// standard macros in every module below (textual scope), so no `println!` can slip past.
macro_rules! println {
    () => { ambit::cli::say::out(format_args!("\n")) };
    ($($t:tt)*) => { ambit::cli::say::out(format_args!("{}\n", format_args!($($t)*))) };
}
macro_rules! print {
    ($($t:tt)*) => { ambit::cli::say::out(format_args!($($t)*)) };
}
macro_rules! eprintln {
    () => { ambit::cli::say::err(format_args!("\n")) };
    ($($t:tt)*) => { ambit::cli::say::err(format_args!("{}\n", format_args!($($t)*))) };
}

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

use ambit::cli::Exit;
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
    /// Write a Chrome trace of the run (open it in Perfetto or chrome://tracing): the CPU
    /// span of every phase and the GPU time of every pass on the device's own track.
    #[arg(long, global = true, value_name = "FILE")]
    trace: Option<PathBuf>,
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
    /// Compare two images (PNG or EXR): prints metrics; exit 1 over tolerance, 2 when they
    /// cannot be compared.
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
    /// Largest allowed per-channel error in 8-bit sRGB steps, 0 to 255 as in suite.toml
    /// (default 2).
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
    tolerance: f64,
    /// Allowed fraction of pixels over the tolerance, 0 to 1 (default 0).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    max_fraction: f64,
    /// Smallest allowed PSNR in dB, 0 to 1000 (default 45).
    #[arg(long, default_value_t = 45.0, allow_negative_numbers = true)]
    min_psnr: f64,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
}

/// Parses the command line; a rejected value of a closed set is one line and exit status 2
/// ("could not answer"), like every other error of the arguments.
fn parse() -> Result<Cli, ExitCode> {
    Cli::try_parse().map_err(|e| match args::rejected_value(&e) {
        Some(line) => {
            eprintln!("error: {line}");
            Exit::CouldNotAnswer.into()
        }
        None => e.exit(),
    })
}

/// Commands that render frame after frame on one device: the ones the allocator's retention
/// pays for.
fn renders_many_frames(command: &Command) -> bool {
    match command {
        Command::Bench(_) | Command::Regress(_) | Command::Bake(_) => true,
        #[cfg(feature = "study")]
        Command::Study(_) => true,
        Command::Render(_) | Command::Compare(_) | Command::Ambient(_) | Command::Info => false,
    }
}

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = match parse() {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    if renders_many_frames(&cli.command) {
        // Before the first frame: llvmpipe's per-frame memory stays mapped for the next
        // frame instead of being faulted back in (vk/host_allocator.rs). A single frame would
        // gain nothing and keep a higher peak (0.6-1.3 MiB on the sphere grid).
        ambit::vk::retain_freed_host_memory();
    }
    if !matches!(cli.command, Command::Regress(_)) {
        // SIGINT: stop at once with 130, leaving no temporary file behind (every output is
        // written to a temporary and renamed, so no destination is ever half written).
        // `regress` installs its own handler: it stops between files.
        let _ = ctrlc::set_handler(|| {
            ambit::atomic::remove_temporaries();
            std::process::exit(i32::from(Exit::Interrupted.code()));
        });
    }
    let trace = match cli.trace.as_deref().map(|p| start_trace(p, &cli.command)) {
        Some(Err(e)) => {
            eprintln!("error: {}", one_line(&e));
            return Exit::CouldNotAnswer.into();
        }
        Some(Ok(recorder)) => Some(recorder),
        None => None,
    };
    let outcome = {
        let _t = ambit::timings::phase("whole process");
        run(&cli)
    };
    match outcome {
        Ok(code) => match (trace, &cli.trace) {
            // Written only when the command answered: a failed one writes nothing.
            (Some(recorder), Some(path)) => match recorder.write(path) {
                Ok(()) => code,
                Err(e) => {
                    eprintln!("error: {e}");
                    Exit::CouldNotAnswer.into()
                }
            },
            _ => code,
        },
        Err(e) => {
            eprintln!("error: {}", one_line(&e));
            Exit::CouldNotAnswer.into()
        }
    }
}

/// `--trace FILE`: checks that the file can be written (before any work), makes it an
/// output every command's guard checks, and records the whole process from here on.
fn start_trace(path: &Path, command: &Command) -> Result<ambit::trace::TraceRecorder> {
    ambit::atomic::check_destination(path).map_err(|e| anyhow::anyhow!("--trace {e}"))?;
    ambit::cli::guard::add_process_output("--trace", path);
    let name = match command {
        Command::Render(_) => "render",
        Command::Bake(_) => "bake",
        Command::Bench(_) => "bench",
        Command::Compare(_) => "compare",
        Command::Ambient(_) => "ambient",
        Command::Info => "info",
        Command::Regress(_) => "regress",
        #[cfg(feature = "study")]
        Command::Study(_) => "study",
    };
    let recorder = ambit::trace::TraceRecorder::new(&format!("ambit {name}"));
    if !recorder.install_global() {
        bail!(
            "--trace {}: another tracing subscriber is installed",
            path.display()
        );
    }
    Ok(recorder)
}

/// The error and its causes on one line.
fn one_line(e: &anyhow::Error) -> String {
    e.chain()
        .map(|c| c.to_string())
        .collect::<Vec<_>>()
        .join(": ")
}

fn run(cli: &Cli) -> Result<ExitCode> {
    let gpu = cli.gpu.options()?;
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
    println!(
        "calibrated clock:    {}",
        if gpu.has_calibrated_timestamps() {
            "yes (VK_EXT_calibrated_timestamps: --trace places GPU passes exactly)"
        } else {
            "no (--trace places GPU passes at the fence)"
        }
    );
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
fn load_scene(desc: Option<ambit::scene::SceneDesc>) -> Result<Scene> {
    Ok(match desc {
        Some(d) => d.resolve()?,
        None => ambit::scene::default_scene(),
    })
}

fn compare(args: &CompareArgs) -> Result<ExitCode> {
    let diff = args.diff.as_deref();
    if let Some(d) = diff {
        check_output(d, "png", "--diff")?;
    }
    ambit::cli::Guard::new()
        .input("A", &args.actual)
        .input("B", &args.expected)
        .output_opt("--diff", diff)
        .check()?;
    // The same rules as the keys of suite.toml.
    let check = |flag: &str, key: &str, v: f64| {
        ambit::regress::suite::Policy::check_value(key, v)
            .map_err(|reason| anyhow::anyhow!("{flag} {v}: {reason}, as suite.toml's {key}"))
    };
    let policy = ambit::regress::suite::Policy {
        tolerance: check("--tolerance", "tolerance", args.tolerance)?,
        max_fraction: check("--max-fraction", "max_fraction", args.max_fraction)?,
        min_psnr: check("--min-psnr", "min_psnr", args.min_psnr)?,
    }
    .tolerance();
    let a = Frame::load(&args.actual)?;
    let b = Frame::load(&args.expected)?;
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
    Ok(Exit::answer(report.passed).into())
}
