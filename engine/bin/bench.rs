//! `ambit bench`: frame times of scenes × shader variants × target formats, measured
//! interleaved round by round on one device, with medians, percentiles, bootstrap intervals
//! and per-round ratios to the floor and uber variants.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use serde_json::{json, Value};

use ambit::bench::{paired_ratios, run, BenchCase, BenchConfig, CaseResult};
use ambit::frame::PngCompression;
use ambit::render::{FrameOptions, OutputNeeds, Renderer, ShaderSelection, TargetFormat};
use ambit::stats::Summary;
use ambit::vk::{Gpu, GpuOptions};

/// The parsed `bench` arguments.
pub struct BenchArgs<'a> {
    pub scenes: &'a [PathBuf],
    pub frames: usize,
    pub warmup: usize,
    pub variants: &'a [String],
    pub formats: &'a [String],
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub png_compression: &'a str,
    pub json: Option<&'a Path>,
}

fn split_list(items: &[String]) -> Vec<String> {
    items
        .iter()
        .flat_map(|s| s.split(','))
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(str::to_string)
        .collect()
}

fn fmt_ci(s: &Summary) -> String {
    format!("{:.2} [{:.2}, {:.2}]", s.median, s.ci95.0, s.ci95.1)
}

/// Runs the benchmark and prints (and optionally writes) its report.
pub fn bench(options: &GpuOptions, args: &BenchArgs<'_>) -> Result<ExitCode> {
    if args.frames == 0 {
        bail!("--frames must be at least 1");
    }
    let variants = split_list(args.variants)
        .iter()
        .map(|v| {
            ShaderSelection::parse(v)
                .with_context(|| format!("--variant {v}: expected specialized, uber or floor"))
        })
        .collect::<Result<Vec<_>>>()?;
    let formats = split_list(args.formats)
        .iter()
        .map(|f| {
            if f == "auto" {
                Ok(None)
            } else {
                TargetFormat::parse(f).map(Some).with_context(|| {
                    format!("--format {f}: expected auto, rgba8, rgba16f or rgba32f")
                })
            }
        })
        .collect::<Result<Vec<_>>>()?;
    let png = PngCompression::parse(args.png_compression).with_context(|| {
        format!(
            "--png-compression {}: expected fast, default or best",
            args.png_compression
        )
    })?;
    if let Some(j) = args.json {
        crate::check_output(j, "json", "--json")?;
    }
    let mut cases = Vec::new();
    for path in args.scenes {
        let mut scene = ambit::scene::read_scene(path)?.resolve()?;
        scene.width = args.width.unwrap_or(scene.width);
        scene.height = args.height.unwrap_or(scene.height);
        let name = path.file_name().map_or(path.display().to_string(), |n| {
            n.to_string_lossy().into_owned()
        });
        for format in &formats {
            for &selection in &variants {
                // `auto`: what `render` picks for a PNG.
                let format = format.unwrap_or(TargetFormat::for_outputs(OutputNeeds::DISPLAY));
                cases.push(BenchCase {
                    scene_name: name.clone(),
                    scene: scene.clone(),
                    options: FrameOptions { selection, format },
                });
            }
        }
    }

    let t = Instant::now();
    let gpu = Gpu::new(options)?;
    let startup_ms = t.elapsed().as_secs_f64() * 1e3;
    let info = gpu.info().clone();
    let mut renderer = Renderer::new(&gpu)?;
    let config = BenchConfig {
        frames: args.frames,
        warmup: args.warmup,
        io_repeats: 3,
        png,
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

    println!(
        "device: {} ({}), driver {}, validation {}",
        info.name,
        info.device_type,
        info.driver,
        if info.validation { "on" } else { "off" }
    );
    println!(
        "{} frames per case after {} warm-up, interleaved; startup {:.1} ms",
        args.frames, args.warmup, startup_ms
    );
    println!(
        "{:<22} {:<11} {:<7} {:>9}  {:>24} {:>8} {:>8}  {:>24} {:>9} {:>8} {:>8}",
        "scene",
        "variant",
        "format",
        "size",
        "frame ms median [95% CI]",
        "p10",
        "p90",
        "GPU forward ms [95% CI]",
        "first ms",
        "read ms",
        "png ms"
    );
    let mut rows = Vec::new();
    for r in &results {
        let frame = r.frame();
        let forward = r.pass("forward");
        println!(
            "{:<22} {:<11} {:<7} {:>9}  {:>24} {:>8.2} {:>8.2}  {:>24} {:>9.1} {:>8.2} {:>8.2}",
            r.scene_name,
            r.options.selection.name(),
            r.options.format.name(),
            format!("{}x{}", r.width, r.height),
            fmt_ci(&frame),
            frame.p10,
            frame.p90,
            forward.as_ref().map_or("-".into(), fmt_ci),
            r.first_frame_ms,
            r.readback_ms,
            r.encode_ms
        );
        rows.push(row_json(r, &info.name, &info.driver));
    }
    let ratios = ratio_report(&results);
    if !ratios.is_empty() {
        println!(
            "per-round ratios of CPU frame times (median [95% CI]; 1 inside = not told apart):"
        );
        for (label, s) in &ratios {
            println!("  {label:<60} {}", fmt_ci(s));
        }
    }
    if let Some(path) = args.json {
        let doc = json!({
            "device": info.name,
            "driver": info.driver,
            "validation": info.validation,
            "frames": args.frames,
            "warmup": args.warmup,
            "startup_ms": startup_ms,
            "results": rows,
            "ratios": ratios.iter().map(|(label, s)| json!({
                "ratio": label,
                "median": s.median,
                "ci95": [s.ci95.0, s.ci95.1],
            })).collect::<Vec<_>>(),
        });
        let text = serde_json::to_string_pretty(&doc)?;
        ambit::frame::write_atomically(path, |tmp| {
            std::fs::write(tmp, &text).map_err(|e| e.to_string())
        })?;
        println!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}

fn row_json(r: &CaseResult, device: &str, driver: &str) -> Value {
    let frame = r.frame();
    let passes: serde_json::Map<String, Value> = r
        .pass_ms
        .iter()
        .map(|(name, _)| {
            let s = r.pass(name).expect("listed pass");
            (name.to_string(), json!(s.median))
        })
        .collect();
    let passes_ci: serde_json::Map<String, Value> = r
        .pass_ms
        .iter()
        .map(|(name, _)| {
            let s = r.pass(name).expect("listed pass");
            (name.to_string(), json!([s.ci95.0, s.ci95.1]))
        })
        .collect();
    json!({
        "scene": r.scene_name,
        "variant": r.options.selection.name(),
        "fragment_variant": r.fragment_variant,
        "format": r.options.format.name(),
        "width": r.width,
        "height": r.height,
        "frame_ms_median": frame.median,
        "frame_ms_p10": frame.p10,
        "frame_ms_p90": frame.p90,
        "frame_ms_ci95": [frame.ci95.0, frame.ci95.1],
        "frame_ms": r.frame_ms,
        "passes": passes,
        "passes_ci95": passes_ci,
        "first_frame_ms": r.first_frame_ms,
        "readback_ms": r.readback_ms,
        "encode_ms": r.encode_ms,
        "device": device,
        "driver": driver,
    })
}

/// For every scene and format: specialised over floor and over uber, and uber over floor,
/// from the per-round pairs.
fn ratio_report(results: &[CaseResult]) -> Vec<(String, Summary)> {
    let find = |scene: &str, format: TargetFormat, sel: ShaderSelection| {
        results.iter().find(|r| {
            r.scene_name == scene && r.options.format == format && r.options.selection == sel
        })
    };
    let mut out = Vec::new();
    let mut seen = Vec::new();
    for r in results {
        let key = (r.scene_name.clone(), r.options.format);
        if seen.contains(&key) {
            continue;
        }
        seen.push(key);
        let f = r.options.format;
        for (a, b) in [
            (ShaderSelection::Specialized, ShaderSelection::Floor),
            (ShaderSelection::Uber, ShaderSelection::Specialized),
            (ShaderSelection::Uber, ShaderSelection::Floor),
        ] {
            if let (Some(x), Some(y)) = (find(&r.scene_name, f, a), find(&r.scene_name, f, b)) {
                out.push((
                    format!("{} {}: {} / {}", r.scene_name, f.name(), a.name(), b.name()),
                    Summary::of(&paired_ratios(x, y)),
                ));
            }
        }
    }
    out
}
