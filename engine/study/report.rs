//! A study's outputs: `study.json` (one row per environment × setting × target × size) and
//! `study.md` (tables).
#![forbid(unsafe_code)]

use std::fmt::Write as _;

use serde::Serialize;

use super::{EnvironmentResult, SettingResult, StudyResult, Timing};

/// One row of `study.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub environment: String,
    /// The scene-file model name.
    pub model: &'static str,
    pub setting: String,
    pub format: &'static str,
    pub width: u32,
    pub height: u32,
    pub rel_rmse: f64,
    pub max_error: f64,
    pub min_value: f64,
    pub image_max_code_error: u8,
    pub image_mean_code_error: f64,
    pub image_psnr_db: Option<f64>,
    /// Forward-pass GPU time, median and 95% interval of the median, ms.
    pub frame_ms_median: f64,
    pub frame_ms_ci95: (f64, f64),
    pub ratio_to_floor: f64,
    pub ratio_to_constant: f64,
    /// Weighted SPIR-V instructions of the model's term, and of the whole fragment shader.
    pub static_cost: u32,
    pub shader_static_cost: u32,
    /// Preparation the renderer pays: the GPU filter for exact cubemaps, else the CPU fit.
    pub prepare_ms: f64,
    pub prepare_cpu_ms: f64,
    pub prepare_gpu_ms: Option<f64>,
    pub bytes: u64,
    pub variant: &'static str,
    pub indistinguishable_from: Vec<String>,
}

/// The rows of a study.
pub fn rows(study: &StudyResult) -> Vec<Row> {
    let mut rows = Vec::new();
    for env in &study.environments {
        for s in &env.settings {
            for t in study.timings.iter().filter(|t| t.setting == s.setting) {
                rows.push(row(env, s, t));
            }
        }
    }
    rows
}

fn row(env: &EnvironmentResult, s: &SettingResult, t: &Timing) -> Row {
    let image = s.image.iter().find(|i| i.format == t.format);
    Row {
        environment: env.name.clone(),
        model: s.setting.kind().name(),
        setting: s.setting.name(),
        format: t.format.name(),
        width: t.width,
        height: t.height,
        rel_rmse: s.report.relative_rmse,
        max_error: s.report.max_error,
        min_value: s.report.min_value,
        image_max_code_error: image.map_or(0, |i| i.max_code_error),
        image_mean_code_error: image.map_or(f64::NAN, |i| i.mean_code_error),
        image_psnr_db: image.and_then(|i| i.psnr_db),
        frame_ms_median: t.forward.median,
        frame_ms_ci95: t.forward.ci95,
        ratio_to_floor: t.ratio_to_floor,
        ratio_to_constant: t.ratio_to_constant,
        static_cost: t.static_cost,
        shader_static_cost: t.shader_static_cost,
        prepare_ms: s.prepare_gpu_ms.unwrap_or(s.prepare_cpu_ms),
        prepare_cpu_ms: s.prepare_cpu_ms,
        prepare_gpu_ms: s.prepare_gpu_ms,
        bytes: s.setting.bytes(),
        variant: t.variant,
        indistinguishable_from: t.indistinguishable_from.clone(),
    }
}

/// `study.json`: the run's header, each environment's reference, the floor timings, the rows.
pub fn json(study: &StudyResult) -> serde_json::Value {
    let envs: Vec<_> = study
        .environments
        .iter()
        .map(|e| {
            serde_json::json!({
                "name": e.name,
                "source": e.source,
                "samples": e.samples,
                "reference_ms": e.reference_ms,
                "reference_error": e.reference_error,
            })
        })
        .collect();
    serde_json::json!({
        "device": study.device,
        "driver": study.driver,
        "date": study.date,
        "quick": study.quick,
        "rounds": study.rounds,
        "image_size": study.image_size,
        "reference_resolution": study.reference_resolution,
        "environments": envs,
        "floor": study.floor.iter().map(|(f, w, h, s)| serde_json::json!({
            "format": f, "width": w, "height": h, "frame_ms_median": s.median, "frame_ms_ci95": s.ci95,
        })).collect::<Vec<_>>(),
        "rows": rows(study),
    })
}

fn psnr(v: Option<f64>) -> String {
    v.map_or("∞".into(), |p| format!("{p:.1}"))
}

/// `study.md`: per environment, accuracy with the cost at the chart's size and the PNG
/// default target (`rgba16f`); then the timings of every target and size.
pub fn markdown(study: &StudyResult) -> String {
    let mut md = String::new();
    let Some(first) = study.timings.first() else {
        return md;
    };
    let (cw, ch) = (first.width, first.height);
    let _ = writeln!(md, "# ambit study\n");
    let _ = writeln!(
        md,
        "{} · {} · {}{} · {} interleaved rounds · image error at {}×{} against an exact \
         irradiance cube of face {}\n",
        study.date,
        study.device,
        study.driver,
        if study.quick { " · **quick**" } else { "" },
        study.rounds,
        study.image_size.0,
        study.image_size.1,
        study.reference_resolution
    );
    let _ = writeln!(
        md,
        "Relative RMSE, max error and min value (before the clamp) of `l_A` against the exact \
         `E/π` on 2000 normals; image error in 8-bit codes (rgba16f target); GPU time of the \
         forward pass at {cw}×{ch} into rgba16f (median [95% interval]), its per-round ratio \
         to the floor variant and to constant ambient; static cost in weighted SPIR-V \
         instructions of the model's term. Settings whose intervals overlap cannot be told \
         apart on this device: the last column names them.\n"
    );
    for env in &study.environments {
        let _ = writeln!(
            md,
            "## {} ({} samples; reference cube error {:.1e})\n",
            env.name, env.samples, env.reference_error.relative_rmse
        );
        let _ = writeln!(
            md,
            "| setting | rel. RMSE | max error | min value | max code | PSNR dB | GPU ms | ×floor | ×constant | static | prepare ms | bytes | same time as |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
        for s in &env.settings {
            let t = study.timings.iter().find(|t| {
                t.setting == s.setting
                    && (t.width, t.height) == (cw, ch)
                    && t.format == crate::render::TargetFormat::Rgba16F
            });
            let img = s
                .image
                .iter()
                .find(|i| i.format == crate::render::TargetFormat::Rgba16F);
            let _ = writeln!(
                md,
                "| {} | {:.4} | {:.4} | {:.4} | {} | {} | {} | {} | {} | {} | {:.1} | {} | {} |",
                s.setting,
                s.report.relative_rmse,
                s.report.max_error,
                s.report.min_value,
                img.map_or("-".into(), |i| i.max_code_error.to_string()),
                img.map_or("-".into(), |i| psnr(i.psnr_db)),
                t.map_or("-".into(), |t| format!(
                    "{:.2} [{:.2}, {:.2}]",
                    t.forward.median, t.forward.ci95.0, t.forward.ci95.1
                )),
                t.map_or("-".into(), |t| format!("{:.2}", t.ratio_to_floor)),
                t.map_or("-".into(), |t| format!("{:.2}", t.ratio_to_constant)),
                s.setting.static_cost(),
                s.prepare_gpu_ms.unwrap_or(s.prepare_cpu_ms),
                s.setting.bytes(),
                t.map_or(String::new(), |t| t.indistinguishable_from.join(", ")),
            );
        }
        let _ = writeln!(md);
    }
    let _ = writeln!(
        md,
        "## Forward-pass GPU time per target and size (ms, median)\n"
    );
    let mut columns: Vec<(crate::render::TargetFormat, u32, u32)> = Vec::new();
    for t in &study.timings {
        let key = (t.format, t.width, t.height);
        if !columns.contains(&key) {
            columns.push(key);
        }
    }
    let _ = write!(md, "| setting |");
    for (f, w, h) in &columns {
        let _ = write!(md, " {} {w}×{h} |", f.name());
    }
    let _ = writeln!(md);
    let _ = writeln!(md, "|---|{}", "---|".repeat(columns.len()));
    let mut settings: Vec<_> = study.timings.iter().map(|t| t.setting).collect();
    settings.dedup();
    let settings: Vec<_> = settings
        .iter()
        .enumerate()
        .filter(|(i, s)| !settings[..*i].contains(s))
        .map(|(_, s)| *s)
        .collect();
    for s in settings {
        let _ = write!(md, "| {s} |");
        for &(f, w, h) in &columns {
            let t = study
                .timings
                .iter()
                .find(|t| t.setting == s && (t.format, t.width, t.height) == (f, w, h));
            let _ = write!(
                md,
                " {} |",
                t.map_or("-".into(), |t| format!("{:.2}", t.forward.median))
            );
        }
        let _ = writeln!(md);
    }
    let _ = write!(md, "| *floor variant* |");
    for &(f, w, h) in &columns {
        let t = study
            .floor
            .iter()
            .find(|(n, fw, fh, _)| n == f.name() && (*fw, *fh) == (w, h));
        let _ = write!(
            md,
            " {} |",
            t.map_or("-".into(), |t| format!("{:.2}", t.3.median))
        );
    }
    let _ = writeln!(md);
    md
}
