//! `ambit study`: accuracy and cost of every ambient setting on every environment, in one run
//! on one device; writes `study.json`, `study.md` and `pareto.png`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use clap::Args;

use ambit::atomic;
use ambit::render::Renderer;
use ambit::study::{self, chart, environments, report, StudyConfig, StudyEnvironment};
use ambit::vk::{Gpu, GpuOptions};

/// The `study` arguments.
#[derive(Args)]
pub struct StudyArgs {
    /// Environments (equirect .hdr/.exr, KTX cubes); repeatable. Default: the five
    /// Probulator probes (when the shared data is present) and four procedural ones.
    #[arg(long)]
    env: Vec<PathBuf>,
    /// Scene file to render (its ambient is replaced by each setting). Default: the standard
    /// scene, samples/scenes/study.toml.
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Output folder for study.json, study.md and pareto.png.
    #[arg(long, default_value = "study")]
    out: PathBuf,
    /// Small frames, few rounds, two environments (under a minute).
    #[arg(long)]
    quick: bool,
    /// Also write the JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Study probe volumes of the scene's `[ambient.probes]` box against the truth: every
    /// grid model × probe counts × capture resolution, and the global models fitted at the
    /// camera (needs --scene; no --env).
    #[arg(long, requires = "scene", conflicts_with = "env")]
    probes: bool,
}

/// The files `study` writes into `--out`.
const OUTPUTS: [&str; 3] = ["study.json", "study.md", "pareto.png"];

/// Whether `--json` names `--out`'s own study.json (written once, not twice).
fn same_file(a: &std::path::Path, b: &std::path::Path) -> bool {
    ambit::cli::guard::resolve(a) == ambit::cli::guard::resolve(b)
}

/// Today's date, UTC, `YYYY-MM-DD` (days since the epoch to the civil calendar).
fn today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let z = (secs / 86_400) as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

/// The environments to study (module docs of `ambit::study::environments`).
fn environments(args: &StudyArgs) -> Result<Vec<StudyEnvironment>> {
    let mut envs = Vec::new();
    for path in &args.env {
        envs.push(
            environments::from_file(path).with_context(|| format!("--env {}", path.display()))?,
        );
    }
    if envs.is_empty() {
        let (data, how) = environments::data_dir();
        envs = environments::probes(&data)?;
        if envs.is_empty() {
            eprintln!(
                "note: no Probulator probes in {} ({how}): studying the procedural environments only",
                data.join("probulator/probes").display()
            );
        } else {
            eprintln!(
                "note: {} from {} ({how})",
                ambit::cli::plural(envs.len(), "probe"),
                data.join("probulator/probes").display()
            );
        }
        let procedural = environments::procedural();
        if args.quick {
            // One real probe (else the soft sky) and the sun: the hardest case.
            envs.truncate(1);
            if envs.is_empty() {
                envs.push(procedural[0].clone());
            }
            envs.push(procedural[1].clone());
        } else {
            envs.extend(procedural);
        }
    } else if args.quick {
        envs.truncate(2);
    }
    Ok(envs)
}

/// Runs the study and writes its outputs.
pub fn run(options: &GpuOptions, args: &StudyArgs) -> Result<ExitCode> {
    if args.out.exists() && !args.out.is_dir() {
        bail!("--out {}: exists and is not a folder", args.out.display());
    }
    if let Some(j) = &args.json {
        crate::check_output(j, "json", "--json")?;
    }
    let desc = args
        .scene
        .as_deref()
        .map(ambit::scene::read_scene)
        .transpose()?;
    let mut guard = ambit::cli::Guard::new().scene_opt(desc.as_ref());
    for e in &args.env {
        guard = guard.input("--env", e);
    }
    for name in OUTPUTS {
        guard = guard.output("--out", &args.out.join(name));
    }
    let json_apart = args
        .json
        .as_deref()
        .filter(|j| !same_file(j, &args.out.join(OUTPUTS[0])));
    guard.output_opt("--json", json_apart).check()?;
    chart::font().map_err(anyhow::Error::msg)?;
    let scene = match desc {
        Some(d) => d.resolve()?,
        None => study::standard_scene(),
    };
    if args.probes {
        return run_probes(options, args, &scene, json_apart);
    }
    let envs = environments(args)?;
    let config = if args.quick {
        StudyConfig::quick()
    } else {
        StudyConfig::full()
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("--out {}: cannot create the folder", args.out.display()))?;
    let gpu = Gpu::new(options)?;
    let mut renderer = Renderer::new(&gpu)?;
    let bar = indicatif::ProgressBar::new(1).with_style(
        indicatif::ProgressStyle::with_template(
            "{msg:40} [{bar:30}] {pos}/{len}, {elapsed} (eta {eta})",
        )
        .expect("static template")
        .progress_chars("=> "),
    );
    let result = study::run(
        &mut renderer,
        &scene,
        &envs,
        &config,
        &today(),
        &mut |done, total, msg| {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
            bar.set_message(msg.to_string());
        },
    )?;
    bar.finish_and_clear();
    drop(renderer);
    let json = serde_json::to_string_pretty(&report::json(&result))?;
    atomic::write(&args.out.join("study.json"), json.as_bytes())?;
    atomic::write(
        &args.out.join("study.md"),
        report::markdown(&result).as_bytes(),
    )?;
    atomic::write_with(&args.out.join("pareto.png"), |tmp| {
        chart::draw(&result, tmp)
    })?;
    if let Some(j) = json_apart {
        atomic::write(j, json.as_bytes())?;
    }
    println!(
        "studied {} settings on {} environments ({} rows) on {}",
        config.settings.len(),
        result.environments.len(),
        report::rows(&result).len(),
        result.device
    );
    for name in OUTPUTS {
        println!("wrote {}", args.out.join(name).display());
    }
    Ok(ExitCode::SUCCESS)
}

/// `study --probes`: the probe study of the scene ([`ambit::study::probes`]).
fn run_probes(
    options: &GpuOptions,
    args: &StudyArgs,
    scene: &ambit::scene::Scene,
    json_apart: Option<&std::path::Path>,
) -> Result<ExitCode> {
    use ambit::study::probes::{self, ProbeStudyConfig};
    if !matches!(scene.ambient, ambit::scene::Ambient::Bake(_)) {
        bail!(
            "--probes: {} has no [ambient.probes] to bake (the study needs its box and bounces)",
            args.scene
                .as_deref()
                .map_or("the scene".into(), |p| p.display().to_string())
        );
    }
    let config = if args.quick {
        ProbeStudyConfig::quick()
    } else {
        ProbeStudyConfig::full()
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("--out {}: cannot create the folder", args.out.display()))?;
    let gpu = Gpu::new(options)?;
    let mut renderer = Renderer::new(&gpu)?;
    let bar = crate::progress();
    let result = probes::run(
        &mut renderer,
        scene,
        &config,
        &today(),
        &mut |done, total, msg| {
            bar.set_message(format!("{msg} ({done}/{total})"));
        },
    )?;
    bar.finish_and_clear();
    drop(renderer);
    let json = serde_json::to_string_pretty(&probes::json(&result))?;
    atomic::write(&args.out.join("study.json"), json.as_bytes())?;
    atomic::write(
        &args.out.join("study.md"),
        probes::markdown(&result).as_bytes(),
    )?;
    atomic::write_with(&args.out.join("pareto.png"), |tmp| {
        probes::draw(&result, tmp)
    })?;
    if let Some(j) = json_apart {
        atomic::write(j, json.as_bytes())?;
    }
    println!(
        "studied {} rows against the truth ({} samples, standard error {:.3} % of the ambient mean) on {}",
        result.rows.len(),
        result.samples,
        100.0 * result.truth_relative_std_error,
        result.device
    );
    for name in OUTPUTS {
        println!("wrote {}", args.out.join(name).display());
    }
    Ok(ExitCode::SUCCESS)
}
