//! `ambit ambient`: fit ambient models to environments and probe them over the sphere.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use anyhow::{bail, Result};
use clap::Subcommand;

use ambit::frame::Frame;
use ambit::lighting::auto::{self, CostTable};
use ambit::lighting::fit::{fit, CubemapMethod, FitOptions, FitReport, FitResult};
use ambit::lighting::image::equirect::Equirect;
use ambit::lighting::sh::Window;
use ambit::lighting::AmbientKind;
use ambit::lighting::Environment;
use ambit::render::irradiance::IrradianceFilter;
use ambit::render::probe::AmbientProbe;
use ambit::scene::Ambient;
use ambit::vk::{Gpu, GpuOptions};

use crate::{check_output, progress};

#[derive(Subcommand)]
pub enum AmbientCommand {
    /// Fit a model to an environment; print its parameters (scene-file keys) and fit error.
    Fit {
        /// Environment: equirect .hdr/.exr or a .ktx/.ktx2 cubemap.
        #[arg(long)]
        env: PathBuf,
        /// constant, hemispheric, sh4, sh9, cubemap, six_direction, or auto (the cheapest
        /// setting whose relative RMSE is within --max-error).
        #[arg(long)]
        model: String,
        /// Budget of `--model auto`: largest relative RMSE against the exact E/π.
        #[arg(long)]
        max_error: Option<f64>,
        /// `--model auto`: rank candidates by the frame times measured in this study.json
        /// (else by static cost).
        #[arg(long)]
        costs: Option<PathBuf>,
        /// Face size of the cubemap model.
        #[arg(long, default_value_t = 16)]
        resolution: u32,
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
    Strips {
        /// Environment: equirect .hdr/.exr or a .ktx/.ktx2 cubemap.
        #[arg(long)]
        env: PathBuf,
        /// Output PNG.
        #[arg(long)]
        out: PathBuf,
        /// Strip width; each strip is half as high.
        #[arg(long, default_value_t = 256)]
        width: u32,
        /// Face size of the cubemap model.
        #[arg(long, default_value_t = 16)]
        resolution: u32,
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

/// Runs one `ambit ambient` subcommand.
pub fn run(command: &AmbientCommand, gpu: &GpuOptions) -> Result<ExitCode> {
    match command {
        AmbientCommand::Fit {
            env,
            model,
            max_error,
            costs,
            json,
            ..
        } if model == "auto" => ambient_fit_auto(env, *max_error, costs.as_deref(), *json),
        AmbientCommand::Fit {
            env,
            model,
            max_error,
            costs,
            ..
        } if max_error.is_some() || costs.is_some() => {
            bail!("--model {model}: --max-error and --costs only apply to --model auto")
        }
        AmbientCommand::Fit {
            env,
            model,
            resolution,
            window,
            from_sh9,
            json,
            ..
        } => ambient_fit(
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
        AmbientCommand::Strips {
            env,
            out,
            width,
            resolution,
        } => ambient_strips(gpu, env, out, *width, *resolution),
        AmbientCommand::Probe {
            scene,
            env,
            model,
            out,
            width,
            resolution,
            exact,
            error,
        } => ambient_probe(
            gpu,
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
    }
}

fn parse_model(name: &str) -> Result<AmbientKind> {
    match name.parse::<AmbientKind>().ok() {
        Some(AmbientKind::None) | None => bail!(
            "--model {name}: expected constant, hemispheric, sh4, sh9, cubemap or six_direction"
        ),
        Some(k) => Ok(k),
    }
}

fn load_environment(path: &Path) -> Result<Environment> {
    Ok(ambit::lighting::io::load(path)?.into_environment())
}

fn check_resolution(resolution: u32) -> Result<()> {
    if !(1..=256).contains(&resolution) {
        bail!("--resolution {resolution}: must be in 1..=256");
    }
    Ok(())
}

/// Parses `--window`: `hanning:W`, `sinc4:W` or `bands:B0,B1,B2`.
fn parse_window(text: &str) -> Result<Window> {
    let bad =
        || anyhow::anyhow!("--window {text}: expected hanning:W, sinc4:W, cmgen or bands:B0,B1,B2");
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
    let cmgen = window == Some("cmgen");
    let window = match window {
        Some("cmgen") | None => Window::None,
        Some(w) => parse_window(w)?,
    };
    let bar = progress();
    bar.set_message(format!("loading {}", env.display()));
    let t = ambit::timings::phase("load environment");
    let environment = load_environment(env)?;
    t.end();
    let window = if cmgen {
        ambit::lighting::sh::cmgen_window(&ambit::lighting::sh::project(&environment))
    } else {
        window
    };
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
    if json {
        let mut value = serde_json::to_value(&choice)?;
        value["parameters"] = match choice.setting {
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
    println!(
        "chosen = \"{}\"  # setting {}",
        choice.chosen, choice.setting
    );
    Ok(ExitCode::SUCCESS)
}

/// `ambient strips`: each model's probe under a label with its fit error.
fn ambient_strips(
    gpu_options: &GpuOptions,
    env: &Path,
    out: &Path,
    width: u32,
    resolution: u32,
) -> Result<ExitCode> {
    check_output(out, "png", "--out")?;
    if !(2..=4096).contains(&width) {
        bail!("--width {width}: must be in 2..=4096");
    }
    check_resolution(resolution)?;
    let bar = progress();
    bar.set_message(format!("loading {}", env.display()));
    let environment = load_environment(env)?;
    let gpu = Gpu::new(gpu_options)?;
    let probe = AmbientProbe::new(&gpu)?;
    let options = FitOptions {
        cubemap_resolution: resolution,
        ..FitOptions::default()
    };
    let exact =
        ambit::lighting::irradiance::exact_irradiance_many(&environment, &equirect_dirs(width));
    let height = (width / 2).max(1);
    let exact_frame = Frame {
        width,
        height,
        pixels: exact.iter().map(|e| e.as_vec3().extend(1.0)).collect(),
    };
    let mut strips = vec![(
        "exact E/π".to_string(),
        ambit::frame::DisplayImage::from_frame(&exact_frame),
    )];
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
            ambit::frame::DisplayImage::from_frame(&frame),
        ));
    }
    let image = ambit::study::strips::compose(&strips).map_err(anyhow::Error::msg)?;
    bar.finish_and_clear();
    let tmp = out.with_extension("tmp.png");
    image.save_png(&tmp, ambit::frame::PngCompression::Best)?;
    std::fs::rename(&tmp, out)?;
    println!("wrote {}", out.display());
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
                let scene = ambit::scene::read_scene(path)?.resolve()?;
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
        let gpu = Gpu::new(gpu_options)?;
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
