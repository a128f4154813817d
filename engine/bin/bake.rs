//! `ambit bake`: bakes a scene's probe volume on the GPU and writes it (ambit's own format, or
//! Bevy's irradiance-volume KTX 2 for a six-direction volume named `.ktx2`).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{bail, Context, Result};

use ambit::lighting::fit::{FitReport, FitResult};
use ambit::lighting::volume_file::{self, VolumeFormat};
use ambit::lighting::{AmbientKind, AmbientModel};
use ambit::probes::bake::BACK_FACE_WARNING;
use ambit::render::Renderer;
use ambit::scene::AmbientDesc;
use ambit::vk::{Gpu, GpuOptions};

use crate::progress;

/// `ambit bake SCENE --out FILE [--json]`.
#[derive(clap::Args)]
pub struct BakeArgs {
    /// A scene file with `[ambient.probes]` (its `file`, if any, is ignored: baked anew).
    scene: PathBuf,
    /// The volume file: `.ktx2` (six_direction only) in Bevy's IrradianceVolume layout, any
    /// other name in ambit's own format.
    #[arg(long)]
    out: PathBuf,
    /// Print the volume as JSON (model, counts, min, max, resolution, bounces, bake_ms,
    /// probes with position, parameters and back_face_fraction).
    #[arg(long)]
    json: bool,
}

/// A model's parameters with the scene file's keys (what `ambient fit --json` prints, without
/// `model` and `error`).
fn parameters(model: &AmbientModel) -> Result<serde_json::Value> {
    let mut value = serde_json::to_value(FitResult {
        model: model.clone(),
        report: FitReport {
            relative_rmse: 0.0,
            max_error: 0.0,
            min_value: 0.0,
        },
    })?;
    if let serde_json::Value::Object(map) = &mut value {
        map.remove("model");
        map.remove("error");
    }
    Ok(value)
}

/// Bakes the scene's volume and writes it.
pub fn bake(gpu_options: &GpuOptions, args: &BakeArgs) -> Result<ExitCode> {
    ambit::atomic::check_destination(&args.out).map_err(|e| anyhow::anyhow!("--out {e}"))?;
    let mut desc = ambit::scene::read_scene(&args.scene)?;
    ambit::cli::Guard::new()
        .scene(&desc)
        .output("--out", &args.out)
        .check()?;
    let format = VolumeFormat::for_path(&args.out);
    match &mut desc.ambient {
        AmbientDesc::Probes { kind, probes } => {
            if format == VolumeFormat::BevyKtx2 && *kind != AmbientKind::SixDirection {
                bail!(
                    "--out {}: a .ktx2 volume is Bevy's irradiance-volume layout, six_direction only \
                     (the scene's model is {}); use another file name for ambit's own format",
                    args.out.display(),
                    kind.name()
                );
            }
            probes.file = None;
        }
        // The model is known after the search; a .ktx2 is checked then.
        AmbientDesc::AutoProbes { .. } => {}
        _ => bail!(
            "{}: ambient: no [ambient.probes] table to bake (add one: min, max, counts, resolution, bounces)",
            args.scene.display()
        ),
    }
    let bar = progress();
    bar.set_message("loading");
    let scene = desc.resolve()?;
    let gpu = Gpu::new(gpu_options)?;
    let mut renderer = Renderer::new(&gpu)?;
    bar.set_message("baking");
    let start = Instant::now();
    let out = renderer
        .bake(&scene)?
        .context("the scene has no probe volume to bake")?;
    let bake_ms = start.elapsed().as_secs_f64() * 1e3;
    if format == VolumeFormat::BevyKtx2 && out.baked.volume.kind() != AmbientKind::SixDirection {
        bail!(
            "--out {}: a .ktx2 volume is Bevy's irradiance-volume layout, six_direction only \
             (auto chose {}); use another file name for ambit's own format",
            args.out.display(),
            out.baked.volume.kind().name()
        );
    }
    let bytes = volume_file::encode(&out.baked, format)?;
    ambit::atomic::write(&args.out, &bytes)?;
    bar.finish_and_clear();
    let volume = &out.baked.volume;
    let positions = volume.grid.positions();
    for p in out.inside_geometry() {
        eprintln!(
            "warning: probe {p} at {:?} sees back faces in {:.0}% of its directions: it is \
             probably inside geometry (move it or the volume's box)",
            positions[p].to_array(),
            100.0 * out.back_faces[p]
        );
    }
    if args.json {
        let probes = positions
            .iter()
            .zip(&volume.probes)
            .zip(&out.back_faces)
            .map(|((p, m), b)| {
                Ok(serde_json::json!({
                    "position": p.to_array(),
                    "parameters": parameters(m)?,
                    "back_face_fraction": b,
                }))
            })
            .collect::<Result<Vec<_>>>()?;
        let g = volume.grid;
        let mut value = serde_json::json!({
            "model": volume.kind().name(),
            "counts": g.counts,
            "min": g.min.to_array(),
            "max": g.max.to_array(),
            "resolution": out.baked.resolution,
            "bounces": out.baked.bounces,
            "bake_ms": bake_ms,
            "probes": probes,
        });
        if let (Some(choice), serde_json::Value::Object(map)) = (&out.choice, &mut value) {
            map.insert("chosen".into(), choice.chosen.into());
            map.insert("auto".into(), serde_json::to_value(choice.as_ref())?);
        }
        println!("{}", serde_json::to_string_pretty(&value)?);
    } else {
        if let Some(choice) = &out.choice {
            crate::render::print_volume_choice(choice);
        }
        println!(
            "baked {} {} probes ({}x{}x{}, resolution {}, {} bounce{}) in {:.0} ms \
             (captures {:.0} ms on the GPU, fits {:.0} ms on the CPU)",
            volume.probes.len(),
            volume.kind().name(),
            volume.grid.counts[0],
            volume.grid.counts[1],
            volume.grid.counts[2],
            out.baked.resolution,
            out.baked.bounces,
            if out.baked.bounces == 1 { "" } else { "s" },
            bake_ms,
            out.capture_ms,
            out.fit_ms
        );
        println!(
            "probes inside geometry (back faces > {:.0}%): {}",
            100.0 * BACK_FACE_WARNING,
            out.inside_geometry().len()
        );
        println!("wrote {}", args.out.display());
    }
    Ok(ExitCode::SUCCESS)
}
