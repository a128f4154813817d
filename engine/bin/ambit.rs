//! The `ambit` command line: render scenes on the GPU or with the CPU reference, compare
//! images, fit and probe ambient models, and describe the device.

mod bench;
mod regress;
mod render;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Result};
use clap::{Parser, Subcommand};

use std::sync::Arc;

use ambit::frame::Frame;
use ambit::lighting::environment::Environment;
use ambit::lighting::equirect::Equirect;
use ambit::lighting::fit::{fit, CubemapMethod, FitOptions};
use ambit::lighting::sh::Window;
use ambit::lighting::AmbientKind;
use ambit::render::irradiance::IrradianceFilter;
use ambit::render::probe::AmbientProbe;
use ambit::scene::Ambient;
use ambit::scene::Scene;
use ambit::vk::{Gpu, GpuOptions, ValidationMode};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A spinner on stderr naming the current step of a long command. It appears only once the
/// command has run for a second, and only when stderr is a terminal (indicatif hides it
/// otherwise), so quick commands, pipes and tests see nothing.
fn progress() -> ProgressBar {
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
    Ambient(AmbientCommand),
    /// Describe the selected Vulkan device, driver, limits and validation.
    Info,
    /// Render a suite of scenes and compare each with its golden image (exit 0 all pass,
    /// 1 any fails, 2 the suite is broken).
    Regress(regress::RegressArgs),
}

#[derive(Subcommand)]
enum AmbientCommand {
    /// Fit a model to an environment; print its parameters (scene-file keys) and fit error.
    Fit {
        /// Environment: equirect .hdr/.exr or a .ktx/.ktx2 cubemap.
        #[arg(long)]
        env: PathBuf,
        /// constant, hemispheric, sh4, sh9, cubemap or six_direction.
        #[arg(long)]
        model: String,
        /// Face size of the cubemap model.
        #[arg(long, default_value_t = 16)]
        resolution: u32,
        /// SH windowing (off by default): `hanning:W`, `sinc4:W` (as Filament's cmgen) or
        /// `bands:B0,B1,B2` (explicit per-band factors).
        #[arg(long)]
        window: Option<String>,
        /// Cubemap model: build it the cheap way, from the SH9 projection, instead of the
        /// exact convolution.
        #[arg(long)]
        from_sh9: bool,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Render l_A(n) on the GPU over a W x W/2 equirect image of directions.
    Probe {
        /// Take the ambient model of this scene file.
        #[arg(long, conflicts_with_all = ["env", "model"])]
        scene: Option<PathBuf>,
        /// Fit `--model` to this environment.
        #[arg(long, requires = "model")]
        env: Option<PathBuf>,
        #[arg(long, requires = "env")]
        model: Option<String>,
        /// Output image (.exr float, or .png display).
        #[arg(long)]
        out: PathBuf,
        /// Image width; the height is half of it.
        #[arg(long, default_value_t = 256)]
        width: u32,
        /// Face size of the irradiance cubemap (cubemap model).
        #[arg(long, default_value_t = 16)]
        resolution: u32,
        /// Render the exact E/π (brute-force quadrature) instead of the model.
        #[arg(long, conflicts_with = "error")]
        exact: bool,
        /// Render the model minus the exact E/π.
        #[arg(long)]
        error: bool,
    },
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
    e.chain()
        .map(|c| c.to_string())
        .collect::<Vec<_>>()
        .join(": ")
}

fn run(cli: &Cli) -> Result<ExitCode> {
    match &cli.command {
        Command::Info => info(cli),
        Command::Regress(args) => Ok(regress::run(args, &gpu_options(cli))),
        Command::Ambient(AmbientCommand::Fit {
            env,
            model,
            resolution,
            window,
            from_sh9,
            json,
        }) => ambient_fit(
            env,
            model,
            &FitOptions {
                cubemap_resolution: *resolution,
                cubemap_method: if *from_sh9 {
                    CubemapMethod::FromSh9
                } else {
                    CubemapMethod::Exact
                },
                ..Default::default()
            },
            window.as_deref(),
            *json,
        ),
        Command::Ambient(AmbientCommand::Probe {
            scene,
            env,
            model,
            out,
            width,
            resolution,
            exact,
            error,
        }) => ambient_probe(
            cli,
            &ProbeRequest {
                scene: scene.as_deref(),
                env: env.as_deref(),
                model: model.as_deref(),
                out,
                width: *width,
                resolution: *resolution,
                exact: *exact,
                error: *error,
            },
        ),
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
fn check_output(path: &Path, ext: &str, flag: &str) -> Result<()> {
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
        Some(p) => ambit::scene::file::load_scene(p)?,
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

fn parse_model(name: &str) -> Result<AmbientKind> {
    match AmbientKind::from_name(name) {
        Some(AmbientKind::None) | None => bail!(
            "--model {name}: expected constant, hemispheric, sh4, sh9, cubemap or six_direction"
        ),
        Some(k) => Ok(k),
    }
}

fn load_environment(path: &Path) -> Result<Environment> {
    Ok(ambit::lighting::environment::load(path)?.environment())
}

fn check_resolution(resolution: u32) -> Result<()> {
    if !(1..=256).contains(&resolution) {
        bail!("--resolution {resolution}: must be in 1..=256");
    }
    Ok(())
}

/// Parses `--window`: `hanning:W`, `sinc4:W` or `bands:B0,B1,B2`.
fn parse_window(text: &str) -> Result<Window> {
    let bad = || anyhow::anyhow!("--window {text}: expected hanning:W, sinc4:W or bands:B0,B1,B2");
    let (name, value) = text.split_once(':').ok_or_else(bad)?;
    let numbers: Vec<f64> = value
        .split(',')
        .map(|v| v.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad())?;
    if numbers.iter().any(|v| !v.is_finite() || *v < 0.0) {
        return Err(bad());
    }
    Ok(match (name, &numbers[..]) {
        ("hanning", &[w]) if w > 0.0 => Window::Hanning { w },
        ("sinc4", &[w]) if w > 0.0 => Window::Sinc4 { w },
        ("bands", &[b0, b1, b2]) => Window::BandScale([b0, b1, b2]),
        _ => return Err(bad()),
    })
}

fn ambient_fit(
    env: &Path,
    model: &str,
    options: &FitOptions,
    window: Option<&str>,
    json: bool,
) -> Result<ExitCode> {
    let kind = parse_model(model)?;
    check_resolution(options.cubemap_resolution)?;
    let window = window.map(parse_window).transpose()?.unwrap_or_default();
    let bar = progress();
    bar.set_message(format!("loading {}", env.display()));
    let environment = load_environment(env)?;
    let options = FitOptions { window, ..*options };
    bar.set_message(format!(
        "fitting {} to {} samples",
        kind.name(),
        environment.samples.len()
    ));
    let result = fit(&environment, kind, &options)?;
    drop(environment);
    bar.finish_and_clear();
    let value = serde_json::to_value(&result)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&value)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!("[ambient]");
    println!("model = \"{}\"", kind.name());
    if kind == AmbientKind::Cubemap {
        println!("environment = {:?}", env.display().to_string());
    }
    if let serde_json::Value::Object(map) = &value {
        for (key, v) in map {
            if key != "error" && key != "model" {
                println!("{key} = {v}");
            }
        }
    }
    let r = &result.report;
    println!(
        "# fit error vs exact E/pi on {} normals: relative RMSE {:.4}, max error {:.4}, min value {:.4}",
        options.report_normals, r.relative_rmse, r.max_error, r.min_value
    );
    Ok(ExitCode::SUCCESS)
}

struct ProbeRequest<'a> {
    scene: Option<&'a Path>,
    env: Option<&'a Path>,
    model: Option<&'a str>,
    out: &'a Path,
    width: u32,
    resolution: u32,
    exact: bool,
    error: bool,
}

/// Unit directions of a `width × width/2` equirect image, row by row (conventions.md).
fn equirect_dirs(width: u32) -> Vec<glam::DVec3> {
    let height = (width / 2).max(1);
    (0..height)
        .flat_map(|j| (0..width).map(move |i| Equirect::pixel_dir_of(width, height, i, j)))
        .collect()
}

fn ambient_probe(cli: &Cli, req: &ProbeRequest<'_>) -> Result<ExitCode> {
    let ext = req
        .out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("png") => check_output(req.out, "png", "--out")?,
        _ => check_output(req.out, "exr", "--out")?,
    }
    if req.width < 2 || req.width > 16384 {
        bail!("--width {}: must be in 2..=16384", req.width);
    }
    check_resolution(req.resolution)?;
    let bar = progress();
    bar.set_message("loading");
    // The ambient term to probe, and the environment it came from when there is one.
    let (ambient, environment): (Ambient, Option<Arc<Environment>>) =
        match (req.scene, req.env, req.model) {
            (Some(path), _, _) => {
                let scene = ambit::scene::file::load_scene(path)?;
                let env = match &scene.ambient {
                    Ambient::FilteredCubemap { environment, .. } => Some(environment.clone()),
                    Ambient::Model(_) => None,
                };
                (scene.ambient, env)
            }
            (None, Some(env_path), Some(model)) => {
                let kind = parse_model(model)?;
                let env = Arc::new(load_environment(env_path)?);
                let ambient = if kind == AmbientKind::Cubemap {
                    Ambient::FilteredCubemap {
                        environment: env.clone(),
                        resolution: req.resolution,
                    }
                } else {
                    Ambient::Model(ambit::lighting::fit::fit_model(
                        &env,
                        kind,
                        &FitOptions::default(),
                    )?)
                };
                (ambient, Some(env))
            }
            _ => bail!("ambient probe: give --scene SCENE, or --env FILE with --model MODEL"),
        };
    bar.set_message("probing");
    let exact = if req.exact || req.error {
        let Some(env) = &environment else {
            bail!("--exact/--error need an environment (--env, or a scene whose ambient has one)");
        };
        let dirs = equirect_dirs(req.width);
        Some(ambit::lighting::irradiance::exact_irradiance_many(
            env, &dirs,
        ))
    } else {
        None
    };
    let mut frame = if req.exact {
        let height = (req.width / 2).max(1);
        Frame::filled(req.width, height, glam::Vec4::ONE)
    } else {
        let gpu = Gpu::new(&gpu_options(cli))?;
        let probe = AmbientProbe::new(&gpu)?;
        match &ambient {
            Ambient::Model(m) => probe.render(&gpu, m, req.width)?,
            Ambient::FilteredCubemap {
                environment,
                resolution,
            } => {
                let filter = IrradianceFilter::new(&gpu)?;
                let cube = filter.run(&gpu, environment, *resolution)?;
                probe.render_cube(&gpu, &cube, req.width)?
            }
        }
    };
    if let Some(values) = exact {
        for (p, e) in frame.pixels.iter_mut().zip(values) {
            let e = e.as_vec3();
            let v = if req.exact {
                e
            } else {
                glam::Vec3::new(p.x, p.y, p.z) - e
            };
            *p = v.extend(1.0);
        }
    }
    frame.save(req.out)?;
    bar.finish_and_clear();
    println!("wrote {}", req.out.display());
    Ok(ExitCode::SUCCESS)
}
