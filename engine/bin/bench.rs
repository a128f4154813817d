//! `ambit bench`: frame times of scenes × shader variants × target formats, measured
//! interleaved round by round on one device ([`ambit::bench::run`]), reported with medians,
//! percentiles, bootstrap intervals and per-round ratios ([`ambit::bench::report`]).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{bail, Result};
use clap::Args;

use ambit::bench::report::Report;
use ambit::bench::{run, BenchCase, BenchConfig};
use ambit::render::{FrameOptions, OutputNeeds, Renderer, TargetFormat};
use ambit::vk::{Gpu, GpuOptions};

use crate::args::{BenchVariant, Format, PngArgs, SizeArgs};

/// Arguments of `ambit bench`.
#[derive(Args)]
pub struct BenchArgs {
    /// Scene files (TOML).
    #[arg(required = true)]
    scenes: Vec<PathBuf>,
    /// Measured frames per case.
    #[arg(long, default_value_t = 30, allow_negative_numbers = true, value_parser = crate::args::whole_usize)]
    frames: usize,
    /// Warm-up frames per case (after the first, which is always discarded).
    #[arg(long, default_value_t = 5, allow_negative_numbers = true, value_parser = crate::args::whole_usize)]
    warmup: usize,
    /// Variants to measure (repeat or comma-separate).
    #[arg(long, value_enum, value_delimiter = ',',
          default_values_t = [BenchVariant::Specialized, BenchVariant::Uber, BenchVariant::Floor])]
    variant: Vec<BenchVariant>,
    /// Colour targets to measure (repeat or comma-separate; auto: rgba16f, what `render` picks
    /// for a PNG).
    #[arg(long, value_enum, value_delimiter = ',', default_values_t = [Format::Auto])]
    format: Vec<Format>,
    #[command(flatten)]
    size: SizeArgs,
    #[command(flatten)]
    png: PngArgs,
    /// Write the results as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
}

/// Runs the benchmark and prints (and optionally writes) its report.
pub fn bench(options: &GpuOptions, args: &BenchArgs) -> Result<ExitCode> {
    if args.frames == 0 {
        bail!("--frames must be at least 1");
    }
    args.size.check()?;
    if let Some(j) = &args.json {
        crate::check_output(j, "json", "--json")?;
    }
    let mut descs = Vec::new();
    let mut guard = ambit::cli::Guard::new();
    for path in &args.scenes {
        let desc = ambit::scene::read_scene(path)?;
        guard = guard.scene(&desc);
        descs.push((path, desc));
    }
    guard.output_opt("--json", args.json.as_deref()).check()?;
    let mut cases = Vec::new();
    for (path, desc) in descs {
        let mut scene = desc.resolve()?;
        args.size.apply(&mut scene);
        let name = path.file_name().map_or(path.display().to_string(), |n| {
            n.to_string_lossy().into_owned()
        });
        for format in &args.format {
            for &variant in &args.variant {
                // `auto`: what `render` picks for a PNG.
                let format = format
                    .target()
                    .unwrap_or(TargetFormat::for_outputs(OutputNeeds::DISPLAY));
                cases.push(BenchCase {
                    scene_name: name.clone(),
                    scene: scene.clone(),
                    options: FrameOptions {
                        selection: variant.into(),
                        format,
                    },
                });
            }
        }
    }

    let t = Instant::now();
    let gpu = Gpu::new(options)?;
    let startup_ms = t.elapsed().as_secs_f64() * 1e3;
    let mut renderer = Renderer::new(&gpu)?;
    let config = BenchConfig {
        frames: args.frames,
        warmup: args.warmup,
        io_repeats: 3,
        png: args.png.png_compression.into(),
    };
    let bar = indicatif::ProgressBar::new(1).with_style(
        indicatif::ProgressStyle::with_template(
            "{msg} [{bar:30}] {pos}/{len} frames, {elapsed} (eta {eta})",
        )
        .expect("static template")
        .progress_chars("=> "),
    );
    bar.set_message(format!("bench: {} cases", cases.len()));
    let results = run(&mut renderer, &cases, &config, &mut |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })?;
    bar.finish_and_clear();
    drop(renderer);

    let report = Report::new(gpu.info(), &config, startup_ms, &results);
    print!("{report}");
    if let Some(path) = &args.json {
        ambit::atomic::write(path, report.to_json().as_bytes())?;
        println!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}
