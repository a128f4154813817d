//! `ambit ambient`: fit ambient models to environments and probe them over the sphere.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use anyhow::{anyhow, bail, Result};
use clap::{Subcommand, ValueEnum};

use ambit::lighting::auto::{self, CostTable};
use ambit::lighting::fit::{fit, CubemapMethod, FitOptions, FitReport, FitResult};
use ambit::lighting::sh::Window;
use ambit::lighting::window_spec::WindowSpec;
use ambit::lighting::AmbientKind;
use ambit::lighting::Environment;
use ambit::render::filter_bench;
use ambit::render::irradiance::FilterMode;
#[cfg(feature = "study")]
use ambit::render::probe::AmbientProbe;
use ambit::render::probe_env::{self, ProbeSubject};
use ambit::scene::AmbientDesc;
use ambit::vk::{Gpu, GpuOptions};

use crate::args::{EnvArgs, FitModel, ProbeModel, ResolutionArgs};
use crate::{check_output, progress};

#[derive(Subcommand)]
pub enum AmbientCommand {
    /// Fit a model to an environment; print its parameters (scene-file keys) and fit error.
    Fit {
        #[command(flatten)]
        env: EnvArgs,
        /// The model to fit.
        #[arg(long, value_enum)]
        model: FitModel,
        /// Budget of `--model auto`: largest relative RMSE against the exact E/π (> 0, as the
        /// scene file's `max_error`).
        #[arg(long, allow_negative_numbers = true)]
        max_error: Option<f64>,
        /// `--model auto`: rank candidates by the frame times measured in this study.json
        /// (else by static cost).
        #[arg(long)]
        costs: Option<PathBuf>,
        #[command(flatten)]
        resolution: ResolutionArgs,
        /// SH windowing (off by default): `hanning:W`, `sinc4:W`, `cmgen` (sinc⁴ with the
        /// cutoff Filament's cmgen picks automatically for this environment) or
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
    /// Labelled strips of l_A(n) over the sphere (equirect, zenith on top): the exact E/π,
    /// then the cubemap, SH9, SH4, six-direction and hemispheric fits, each under a bar
    /// naming it and its relative RMSE.
    #[cfg(feature = "study")]
    Strips {
        #[command(flatten)]
        env: EnvArgs,
        /// Output PNG.
        #[arg(long)]
        out: PathBuf,
        /// Strip width; each strip is half as high.
        #[arg(long, default_value_t = 256, allow_negative_numbers = true, value_parser = crate::args::whole_u32)]
        width: u32,
        #[command(flatten)]
        resolution: ResolutionArgs,
    },
    /// Measure the GPU irradiance filter: wall time per cube size and mode (the first run,
    /// with the driver's shader compilation, apart) and the largest error against the
    /// brute-force quadrature, relative to the mean radiance.
    Filter {
        #[command(flatten)]
        env: EnvArgs,
        /// Face sizes, comma-separated (each 1 to 256).
        #[arg(long, value_delimiter = ',', default_value = "16,32,64,128")]
        resolutions: Vec<u32>,
        /// Modes, comma-separated: walk (the default filter, through the pyramid), brute
        /// (every sample at every texel: slow), cut (every node of the cut at every texel).
        #[arg(long, value_delimiter = ',', default_value = "walk")]
        mode: Vec<FilterModeArg>,
        /// Measured runs per case after the first (0 to 100).
        #[arg(long, default_value_t = 3, value_parser = crate::args::whole_u32)]
        runs: u32,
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
        #[arg(long, value_enum, requires = "env")]
        model: Option<ProbeModel>,
        /// Output image (.exr float, or .png display).
        #[arg(long)]
        out: PathBuf,
        /// Image width; the height is half of it.
        #[arg(long, default_value_t = 256, allow_negative_numbers = true, value_parser = crate::args::whole_u32)]
        width: u32,
        #[command(flatten)]
        resolution: ResolutionArgs,
        /// Render the exact E/π (brute-force quadrature) instead of the model.
        #[arg(long, conflicts_with = "error")]
        exact: bool,
        /// Render the model minus the exact E/π.
        #[arg(long)]
        error: bool,
        /// With --scene: the point X,Y,Z at which a probe volume is probed (its eight
        /// nearest probes interpolated there); default the volume's box centre.
        #[arg(long, requires = "scene", value_parser = parse_point, allow_hyphen_values = true)]
        at: Option<glam::Vec3>,
    },
}

/// `ambient filter --mode`.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum FilterModeArg {
    /// Through the pyramid (the renderer's filter).
    Walk,
    /// Every sample at every texel.
    Brute,
    /// Every node of the pyramid cut at every texel.
    Cut,
}

impl FilterModeArg {
    fn mode(self) -> FilterMode {
        match self {
            FilterModeArg::Walk => FilterMode::Walk,
            FilterModeArg::Brute => FilterMode::Exact,
            FilterModeArg::Cut => FilterMode::Pyramid,
        }
    }
}

/// `X,Y,Z`: three finite numbers.
fn parse_point(text: &str) -> Result<glam::Vec3, String> {
    let parts: Vec<&str> = text.split(',').collect();
    let [x, y, z] = parts[..] else {
        return Err(format!("\"{text}\": expected X,Y,Z (three numbers)"));
    };
    let num = |s: &str| {
        s.trim()
            .parse::<f32>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("\"{text}\": \"{s}\" is not a finite number"))
    };
    Ok(glam::Vec3::new(num(x)?, num(y)?, num(z)?))
}

/// Runs one `ambit ambient` subcommand.
pub fn run(command: &AmbientCommand, gpu: &GpuOptions) -> Result<ExitCode> {
    match command {
        AmbientCommand::Fit {
            env,
            model,
            max_error,
            costs,
            resolution,
            window,
            from_sh9,
            json,
        } => match model.kind() {
            None => ambient_fit_auto(&env.env, *max_error, costs.as_deref(), *json),
            Some(_) if max_error.is_some() || costs.is_some() => {
                let name = model.to_possible_value().expect("not skipped");
                bail!(
                    "--model {}: --max-error and --costs only apply to --model auto",
                    name.get_name()
                )
            }
            Some(kind) => ambient_fit(
                &env.env,
                kind,
                &FitOptions {
                    cubemap_resolution: resolution.resolution,
                    cubemap_method: if *from_sh9 {
                        CubemapMethod::FromSh9
                    } else {
                        CubemapMethod::Exact
                    },
                    ..Default::default()
                },
                *resolution,
                window.as_deref(),
                *json,
            ),
        },
        #[cfg(feature = "study")]
        AmbientCommand::Strips {
            env,
            out,
            width,
            resolution,
        } => ambient_strips(gpu, &env.env, out, *width, *resolution),
        AmbientCommand::Filter {
            env,
            resolutions,
            mode,
            runs,
            json,
        } => ambient_filter(gpu, &env.env, resolutions, mode, *runs, *json),
        AmbientCommand::Probe {
            scene,
            env,
            model,
            out,
            width,
            resolution,
            exact,
            error,
            at,
        } => ambient_probe(
            gpu,
            &ProbeRequest {
                scene: scene.as_deref(),
                fit: env.as_deref().zip(model.map(AmbientKind::from)),
                out,
                width: *width,
                resolution: *resolution,
                exact: *exact,
                at: *at,
                error: *error,
            },
        ),
    }
}

fn ambient_filter(
    gpu_options: &GpuOptions,
    env: &Path,
    resolutions: &[u32],
    modes: &[FilterModeArg],
    runs: u32,
    json: bool,
) -> Result<ExitCode> {
    ambit::cli::Guard::new().input("--env", env).check()?;
    if let Some(r) = resolutions.iter().find(|r| !(1..=256).contains(*r)) {
        bail!("--resolutions: {r} must be in 1..=256");
    }
    if runs > 100 {
        bail!("--runs {runs}: must be in 0..=100");
    }
    let bar = progress();
    bar.set_message(format!("loading {}", env.display()));
    let environment = load_environment(env)?;
    let gpu = Gpu::new(gpu_options)?;
    let modes: Vec<FilterMode> = modes.iter().map(|m| m.mode()).collect();
    let rows = filter_bench::measure(
        &gpu,
        &environment,
        resolutions,
        &modes,
        runs as usize,
        |r, m| bar.set_message(format!("{r}² {}", filter_bench::mode_name(m))),
    )?;
    bar.finish_and_clear();
    if json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "{} samples, {}, runs after the first: {runs}",
        environment.len(),
        gpu.info().name
    );
    println!("face  mode   first ms  median ms  median CPU ms  checked texels  max error / mean");
    for r in &rows {
        let cpu = r
            .median_cpu_ms
            .map_or("-".to_string(), |c| format!("{c:.0}"));
        println!(
            "{:>4}  {:<5} {:>9.1} {:>10.1} {:>14} {:>15} {:>17.2e}",
            r.resolution,
            r.mode,
            r.first_ms,
            r.median_ms,
            cpu,
            r.checked_texels,
            r.max_error_over_mean
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn load_environment(path: &Path) -> Result<Environment> {
    Ok(ambit::lighting::io::load(path)?.into_environment())
}

fn ambient_fit(
    env: &Path,
    kind: AmbientKind,
    options: &FitOptions,
    resolution: ResolutionArgs,
    window: Option<&str>,
    json: bool,
) -> Result<ExitCode> {
    resolution.check()?;
    let window = window
        .map(str::parse::<WindowSpec>)
        .transpose()
        .map_err(|e| anyhow!("--window {e}"))?;
    let bar = progress();
    bar.set_message(format!("loading {}", env.display()));
    let t = ambit::timings::phase("load environment");
    let environment = load_environment(env)?;
    t.end();
    let window = window.map_or(Window::None, |w| w.resolve(&environment));
    let options = FitOptions { window, ..*options };
    bar.set_message(format!(
        "fitting {} to {} samples",
        kind.name(),
        environment.len()
    ));
    let t = ambit::timings::phase("fit (all)");
    let result = fit(&environment, kind, &options)?;
    t.end();
    let t = ambit::timings::phase("drop environment");
    drop(environment);
    t.end();
    bar.finish_and_clear();
    let value = serde_json::to_value(&result)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&value)?);
        return Ok(ExitCode::SUCCESS);
    }
    let environment = (kind == AmbientKind::Cubemap).then_some(env);
    print!(
        "{}",
        ambit::cli::ambient_block(kind.name(), &value, environment)
    );
    let r = &result.report;
    println!(
        "# fit error vs exact E/pi on {} normals: relative RMSE {:.4}, max error {:.4}, min value {:.4}",
        options.report_normals, r.relative_rmse, r.max_error, r.min_value
    );
    Ok(ExitCode::SUCCESS)
}

/// `ambient fit --model auto`: every candidate's error and cost, and the winner.
fn ambient_fit_auto(
    env: &Path,
    max_error: Option<f64>,
    costs: Option<&Path>,
    json: bool,
) -> Result<ExitCode> {
    let Some(max_error) = max_error else {
        bail!("--model auto needs --max-error E (largest relative RMSE, e.g. 0.05)");
    };
    if !(max_error.is_finite() && max_error > 0.0) {
        bail!("--max-error {max_error}: must be a positive number, as the scene file's max_error");
    }
    let costs = match costs {
        Some(path) => CostTable::load(path)?,
        None => CostTable::Static,
    };
    let bar = progress();
    bar.set_message(format!("loading {}", env.display()));
    let environment = load_environment(env)?;
    bar.set_message("fitting every candidate");
    let choice = auto::choose(&environment, max_error, &costs)
        .map_err(|e| anyhow::anyhow!("--env {}: {e}", env.display()))?;
    bar.finish_and_clear();
    let parameters = match choice.setting {
        auto::Setting::Cubemap(r) => serde_json::json!({
            "model": "cubemap",
            "environment": env.display().to_string(),
            "resolution": r,
        }),
        _ => {
            let w = choice.winner();
            serde_json::to_value(FitResult {
                model: w.fitted.clone(),
                report: FitReport {
                    relative_rmse: w.rel_rmse,
                    max_error: w.max_error,
                    min_value: w.min_value,
                },
            })?
        }
    };
    if json {
        let mut value = serde_json::to_value(&choice)?;
        value["parameters"] = parameters;
        println!("{}", serde_json::to_string_pretty(&value)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "# {:<20} {:>10} {:>10} {:>10} {:>12} {:>8}  within {}",
        "setting", "rel RMSE", "max err", "min value", "cost", "bytes", max_error
    );
    for c in &choice.candidates {
        println!(
            "# {:<20} {:>10.5} {:>10.5} {:>10.5} {:>12.4} {:>8}  {}",
            c.setting.name(),
            c.rel_rmse,
            c.max_error,
            c.min_value,
            c.cost,
            c.bytes,
            if c.setting == choice.setting {
                "chosen"
            } else if c.within_budget {
                "yes"
            } else {
                "no"
            }
        );
    }
    println!("# {}", choice.explain());
    println!("# chosen: setting {}", choice.setting);
    let cubemap = matches!(choice.setting, auto::Setting::Cubemap(_));
    print!(
        "{}",
        ambit::cli::ambient_block(choice.chosen, &parameters, cubemap.then_some(env))
    );
    Ok(ExitCode::SUCCESS)
}

/// `ambient strips`: each model's probe under a label with its fit error.
#[cfg(feature = "study")]
fn ambient_strips(
    gpu_options: &GpuOptions,
    env: &Path,
    out: &Path,
    width: u32,
    resolution: ResolutionArgs,
) -> Result<ExitCode> {
    use ambit::frame::DisplayImage;

    check_output(out, "png", "--out")?;
    ambit::cli::Guard::new()
        .input("--env", env)
        .output("--out", out)
        .check()?;
    if !(2..=4096).contains(&width) {
        bail!("--width {width}: must be in 2..=4096");
    }
    resolution.check()?;
    let resolution = resolution.resolution;
    let bar = progress();
    bar.set_message(format!("loading {}", env.display()));
    let environment = load_environment(env)?;
    let gpu = Gpu::new(gpu_options)?;
    let probe = AmbientProbe::new(&gpu)?;
    let options = FitOptions {
        cubemap_resolution: resolution,
        ..FitOptions::default()
    };
    let exact = probe_env::exact_frame(&environment, width);
    let mut strips = vec![("exact E/π".to_string(), DisplayImage::from_frame(&exact))];
    for kind in [
        AmbientKind::Cubemap,
        AmbientKind::Sh9,
        AmbientKind::Sh4,
        AmbientKind::SixDirection,
        AmbientKind::Hemispheric,
    ] {
        bar.set_message(format!("fitting and probing {}", kind.name()));
        let result = fit(&environment, kind, &options)?;
        let frame = probe.render(&gpu, &result.model, width)?;
        let name = match kind {
            AmbientKind::Cubemap => format!("cubemap {resolution}²"),
            k => k.name().to_string(),
        };
        strips.push((
            format!("{name}: relative RMSE {:.4}", result.report.relative_rmse),
            DisplayImage::from_frame(&frame),
        ));
    }
    let image = ambit::study::strips::compose(&strips).map_err(anyhow::Error::msg)?;
    bar.finish_and_clear();
    image.save_png(out, ambit::frame::PngCompression::Best)?;
    println!("wrote {}", out.display());
    Ok(ExitCode::SUCCESS)
}

struct ProbeRequest<'a> {
    scene: Option<&'a Path>,
    /// `--env` with `--model`.
    fit: Option<(&'a Path, AmbientKind)>,
    out: &'a Path,
    width: u32,
    resolution: ResolutionArgs,
    exact: bool,
    error: bool,
    /// `--at`: where a probe volume is probed.
    at: Option<glam::Vec3>,
}

fn ambient_probe(gpu_options: &GpuOptions, req: &ProbeRequest<'_>) -> Result<ExitCode> {
    let ext = req
        .out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("png") => check_output(req.out, "png", "--out")?,
        _ => check_output(req.out, "exr", "--out")?,
    }
    let desc = req.scene.map(ambit::scene::read_scene).transpose()?;
    let mut guard = ambit::cli::Guard::new().scene_opt(desc.as_ref());
    if let Some((env, _)) = req.fit {
        guard = guard.input("--env", env);
    }
    guard.output("--out", req.out).check()?;
    if req.width < 2 || req.width > 16384 {
        bail!("--width {}: must be in 2..=16384", req.width);
    }
    req.resolution.check()?;
    let bar = progress();
    bar.set_message("loading and fitting");
    let mut gpu = None;
    let subject = match (desc, req.fit) {
        (Some(desc), _) => {
            // A model fitted to an environment (sh9, auto, ...): --exact and --error compare
            // with that environment, as for a cubemap scene.
            let fitted_to = match &desc.ambient {
                AmbientDesc::Fitted { environment, .. } | AmbientDesc::Auto { environment, .. } => {
                    Some(desc.base_dir.join(environment))
                }
                _ => None,
            };
            let path = desc.file.clone();
            let scene = desc.resolve()?;
            let ambient = match &scene.ambient {
                ambit::scene::Ambient::Bake(_) => {
                    bar.set_message("baking the probe volume");
                    let g = Gpu::new(gpu_options)?;
                    let out = ambit::render::Renderer::new(&g)?
                        .bake(&scene)?
                        .expect("the scene has a volume to bake");
                    gpu = Some(g);
                    ambit::probes::bake::ambient_of(&out.baked.volume)
                }
                other => other.clone(),
            };
            if req.at.is_some() && !matches!(ambient, ambit::scene::Ambient::Volume(_)) {
                bail!(
                    "--at: {} has no probe volume of more than one probe (l_A does not vary in space)",
                    path.display()
                );
            }
            let mut subject = ProbeSubject::of_ambient(ambient);
            if let (None, Some(path), true) =
                (&subject.environment, fitted_to, req.exact || req.error)
            {
                subject.environment = Some(Arc::new(load_environment(&path)?));
            }
            match req.at {
                Some(x) => subject.probed_at(x),
                None => subject,
            }
        }
        (None, Some((env_path, kind))) => ProbeSubject::fitted(
            Arc::new(load_environment(env_path)?),
            kind,
            req.resolution.resolution,
        )?,
        _ => bail!("ambient probe: give --scene SCENE, or --env FILE with --model MODEL"),
    };
    bar.set_message(if req.exact || req.error {
        "probing: the exact E/π over every sample"
    } else {
        "probing: rendering l_A on the GPU"
    });
    let exact = if req.exact || req.error {
        let Some(env) = &subject.environment else {
            bail!("--exact/--error need an environment (--env, or a scene whose ambient has one)");
        };
        Some(probe_env::exact_frame(env, req.width))
    } else {
        None
    };
    let frame = match exact {
        Some(exact) if req.exact => exact,
        exact => {
            let gpu = match gpu {
                Some(g) => g,
                None => Gpu::new(gpu_options)?,
            };
            let frame = subject.render(&gpu, req.width)?;
            match exact {
                Some(exact) => probe_env::minus(&frame, &exact),
                None => frame,
            }
        }
    };
    frame.save(req.out)?;
    bar.finish_and_clear();
    println!("wrote {}", req.out.display());
    Ok(ExitCode::SUCCESS)
}
