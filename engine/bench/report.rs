//! What a bench run reports ([`Report`]): one [`Row`] per case, the per-round [`Ratio`]s
//! between shader variants, the text table `ambit bench` prints ([`Report`]'s `Display`) and
//! the `--json` document ([`Report::to_json`]).
//!
//! The JSON keys are a public contract (README, "Command line"): the document holds
//! `device`, `driver`, `validation`, `frames`, `warmup`, `startup_ms`, `results` (the rows)
//! and `ratios` (`ratio`, `median`, `ci95`).
#![forbid(unsafe_code)]

use std::collections::BTreeMap;
use std::fmt;

use serde::ser::SerializeStruct;
use serde::{Serialize, Serializer};

use super::{paired_ratios, BenchConfig, CaseResult};
use crate::render::{ShaderSelection, TargetFormat};
use crate::stats::Summary;
use crate::vk::DeviceInfo;

/// The variant pairs compared per scene and format: specialized over floor, uber over
/// specialized, uber over floor.
pub const RATIO_PAIRS: [(ShaderSelection, ShaderSelection); 3] = [
    (ShaderSelection::Specialized, ShaderSelection::Floor),
    (ShaderSelection::Uber, ShaderSelection::Specialized),
    (ShaderSelection::Uber, ShaderSelection::Floor),
];

/// The per-round ratio of two cases' CPU frame times (same scene and format).
#[derive(Clone, Debug, PartialEq)]
pub struct Ratio {
    /// The scene's name.
    pub scene: String,
    /// The colour target of both cases.
    pub format: TargetFormat,
    /// The variant on top.
    pub numerator: ShaderSelection,
    /// The variant below.
    pub denominator: ShaderSelection,
    /// Summary of the per-round ratios.
    pub summary: Summary,
}

impl Ratio {
    /// `SCENE FORMAT: A / B`, e.g. `default.toml rgba8: specialized / floor`.
    pub fn label(&self) -> String {
        format!(
            "{} {}: {} / {}",
            self.scene,
            self.format.name(),
            self.numerator.name(),
            self.denominator.name()
        )
    }
}

impl Serialize for Ratio {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_struct("Ratio", 3)?;
        m.serialize_field("ratio", &self.label())?;
        m.serialize_field("median", &self.summary.median)?;
        m.serialize_field("ci95", &[self.summary.ci95.0, self.summary.ci95.1])?;
        m.end()
    }
}

/// For every scene and format (in the order of `results`), the [`RATIO_PAIRS`] of which both
/// cases were measured.
pub fn ratios(results: &[CaseResult]) -> Vec<Ratio> {
    let find = |scene: &str, format: TargetFormat, sel: ShaderSelection| {
        results.iter().find(|r| {
            r.scene_name == scene && r.options.format == format && r.options.selection == sel
        })
    };
    let mut out = Vec::new();
    let mut seen: Vec<(&str, TargetFormat)> = Vec::new();
    for r in results {
        let key = (r.scene_name.as_str(), r.options.format);
        if seen.contains(&key) {
            continue;
        }
        seen.push(key);
        for (a, b) in RATIO_PAIRS {
            if let (Some(x), Some(y)) = (find(key.0, key.1, a), find(key.0, key.1, b)) {
                out.push(Ratio {
                    scene: r.scene_name.clone(),
                    format: key.1,
                    numerator: a,
                    denominator: b,
                    summary: Summary::of(&paired_ratios(x, y)),
                });
            }
        }
    }
    out
}

/// One case of the report (a row of `results` in the JSON).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// The scene's name.
    pub scene: String,
    /// The shader selection asked for ([`ShaderSelection::name`]).
    pub variant: &'static str,
    /// The fragment shader variant that ran.
    pub fragment_variant: &'static str,
    /// The colour target ([`TargetFormat::name`]).
    pub format: &'static str,
    /// Frame width, pixels.
    pub width: u32,
    /// Frame height, pixels.
    pub height: u32,
    /// Median CPU frame time, ms.
    pub frame_ms_median: f64,
    /// 10th percentile of the CPU frame times, ms.
    pub frame_ms_p10: f64,
    /// 90th percentile of the CPU frame times, ms.
    pub frame_ms_p90: f64,
    /// 95% bootstrap interval of the median, ms.
    pub frame_ms_ci95: [f64; 2],
    /// Every measured CPU frame time, in round order, ms.
    pub frame_ms: Vec<f64>,
    /// Median GPU time of each pass, ms.
    pub passes: BTreeMap<&'static str, f64>,
    /// 95% interval of each pass's median, ms.
    pub passes_ci95: BTreeMap<&'static str, [f64; 2]>,
    /// The case's first frame, ms.
    pub first_frame_ms: f64,
    /// Median readback time, ms.
    pub readback_ms: f64,
    /// Median PNG encoding time, ms.
    pub encode_ms: f64,
    /// The device's name.
    pub device: String,
    /// The driver's name and version.
    pub driver: String,
}

impl Row {
    /// The row of one measured case on `device`.
    pub fn new(r: &CaseResult, device: &DeviceInfo) -> Row {
        let frame = r.frame();
        let passes: Vec<(&'static str, Summary)> = r
            .pass_ms
            .iter()
            .map(|(name, ms)| (*name, Summary::of(ms)))
            .collect();
        Row {
            scene: r.scene_name.clone(),
            variant: r.options.selection.name(),
            fragment_variant: r.fragment_variant,
            format: r.options.format.name(),
            width: r.width,
            height: r.height,
            frame_ms_median: frame.median,
            frame_ms_p10: frame.p10,
            frame_ms_p90: frame.p90,
            frame_ms_ci95: [frame.ci95.0, frame.ci95.1],
            frame_ms: r.frame_ms.clone(),
            passes: passes.iter().map(|(n, s)| (*n, s.median)).collect(),
            passes_ci95: passes
                .iter()
                .map(|(n, s)| (*n, [s.ci95.0, s.ci95.1]))
                .collect(),
            first_frame_ms: r.first_frame_ms,
            readback_ms: r.readback_ms,
            encode_ms: r.encode_ms,
            device: device.name.clone(),
            driver: device.driver.clone(),
        }
    }
}

/// A whole bench run: what the command prints and what `--json` writes.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    /// The device's name.
    pub device: String,
    /// The device's type (printed, not in the JSON).
    #[serde(skip)]
    pub device_type: String,
    /// The driver's name and version.
    pub driver: String,
    /// Whether the validation layer was on.
    pub validation: bool,
    /// Measured frames per case.
    pub frames: usize,
    /// Warm-up frames per case.
    pub warmup: usize,
    /// Time to open the device, ms.
    pub startup_ms: f64,
    /// One row per case, in the order measured.
    pub results: Vec<Row>,
    /// The per-round ratios ([`ratios`]).
    pub ratios: Vec<Ratio>,
}

impl Report {
    /// The report of `results`, measured with `config` on `device` opened in `startup_ms`.
    pub fn new(
        device: &DeviceInfo,
        config: &BenchConfig,
        startup_ms: f64,
        results: &[CaseResult],
    ) -> Report {
        Report {
            device: device.name.clone(),
            device_type: device.device_type.name().into(),
            driver: device.driver.clone(),
            validation: device.validation,
            frames: config.frames,
            warmup: config.warmup,
            startup_ms,
            results: results.iter().map(|r| Row::new(r, device)).collect(),
            ratios: ratios(results),
        }
    }

    /// The `--json` document, pretty-printed.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("the bench report serializes")
    }
}

/// `median [lo, hi]` with two decimals.
fn with_ci(median: f64, ci: [f64; 2]) -> String {
    format!("{median:.2} [{:.2}, {:.2}]", ci[0], ci[1])
}

impl fmt::Display for Report {
    /// The device, the table of cases and the ratios, one line each.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "device: {} ({}), driver {}, validation {}",
            self.device,
            self.device_type,
            self.driver,
            if self.validation { "on" } else { "off" }
        )?;
        writeln!(
            f,
            "{} frames per case after {} warm-up, interleaved; startup {:.1} ms",
            self.frames, self.warmup, self.startup_ms
        )?;
        writeln!(
            f,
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
        )?;
        for r in &self.results {
            let forward = match (r.passes.get("forward"), r.passes_ci95.get("forward")) {
                (Some(&m), Some(&ci)) => with_ci(m, ci),
                _ => "-".into(),
            };
            writeln!(
                f,
                "{:<22} {:<11} {:<7} {:>9}  {:>24} {:>8.2} {:>8.2}  {:>24} {:>9.1} {:>8.2} {:>8.2}",
                r.scene,
                r.variant,
                r.format,
                format!("{}x{}", r.width, r.height),
                with_ci(r.frame_ms_median, r.frame_ms_ci95),
                r.frame_ms_p10,
                r.frame_ms_p90,
                forward,
                r.first_frame_ms,
                r.readback_ms,
                r.encode_ms
            )?;
        }
        if !self.ratios.is_empty() {
            writeln!(
                f,
                "per-round ratios of CPU frame times (median [95% CI]; 1 inside = not told apart):"
            )?;
            for r in &self.ratios {
                let s = &r.summary;
                writeln!(
                    f,
                    "  {:<60} {}",
                    r.label(),
                    with_ci(s.median, [s.ci95.0, s.ci95.1])
                )?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::FrameOptions;

    fn case(scene: &str, selection: ShaderSelection, frame_ms: Vec<f64>) -> CaseResult {
        CaseResult {
            scene_name: scene.into(),
            options: FrameOptions {
                selection,
                format: TargetFormat::Rgba8Srgb,
            },
            width: 4,
            height: 2,
            fragment_variant: "v",
            frame_ms,
            pass_ms: vec![("forward", vec![0.5, 0.25, 1.0])],
            first_frame_ms: 9.0,
            readback_ms: 0.5,
            encode_ms: 0.25,
        }
    }

    fn device() -> DeviceInfo {
        DeviceInfo {
            name: "dev".into(),
            device_type: crate::vk::DeviceType::Cpu,
            driver: "drv 1".into(),
            api_version: "1.3".into(),
            max_image_dimension_2d: 1,
            max_image_dimension_cube: 1,
            max_image_dimension_3d: 1,
            linear_filter_rgba32f: true,
            max_push_constants_size: 1,
            max_uniform_buffer_range: 1,
            min_uniform_buffer_offset_alignment: 16,
            max_compute_work_group_invocations: 1,
            sub_pixel_precision_bits: 1,
            timestamp_period_ns: None,
            validation: true,
            in_place_targets: Vec::new(),
        }
    }

    #[test]
    fn ratios_pair_rounds_of_the_same_scene_and_format_only() {
        let results = [
            case("a", ShaderSelection::Specialized, vec![2.0, 4.0, 6.0]),
            case("a", ShaderSelection::Floor, vec![1.0, 1.0, 2.0]),
            case("b", ShaderSelection::Uber, vec![5.0, 5.0, 5.0]),
        ];
        let r = ratios(&results);
        // Only scene a has a pair; b's uber has neither specialized nor floor beside it.
        assert_eq!(r.len(), 1);
        assert_eq!(r[0].label(), "a rgba8: specialized / floor");
        // Per round: 2/1, 4/1, 6/2 = 2, 4, 3; the median is 3.
        assert_eq!(r[0].summary.median, 3.0);
        assert_eq!(r[0].summary.n, 3);
    }

    #[test]
    fn the_json_has_the_documented_keys_and_values() {
        let results = [
            case("a", ShaderSelection::Uber, vec![3.0, 1.0, 2.0]),
            case("a", ShaderSelection::Floor, vec![1.0, 1.0, 1.0]),
        ];
        let config = BenchConfig {
            frames: 3,
            warmup: 1,
            ..BenchConfig::default()
        };
        let report = Report::new(&device(), &config, 12.5, &results);
        let v: serde_json::Value = serde_json::from_str(&report.to_json()).unwrap();
        let keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
        assert_eq!(
            keys,
            [
                "device",
                "driver",
                "frames",
                "ratios",
                "results",
                "startup_ms",
                "validation",
                "warmup"
            ]
        );
        assert_eq!(v["startup_ms"], 12.5);
        let row = &v["results"][0];
        assert_eq!(row["variant"], "uber");
        assert_eq!(row["format"], "rgba8");
        assert_eq!(row["frame_ms_median"], 2.0);
        assert_eq!(row["frame_ms"], serde_json::json!([3.0, 1.0, 2.0]));
        assert_eq!(row["passes"]["forward"], 0.5);
        assert_eq!(row["driver"], "drv 1");
        assert_eq!(v["ratios"][0]["ratio"], "a rgba8: uber / floor");
        assert_eq!(v["ratios"][0]["median"], 2.0);
        assert_eq!(v["ratios"].as_array().unwrap().len(), 1);
    }

    #[test]
    fn the_text_has_one_line_per_case_and_per_ratio() {
        let results = [
            case("a", ShaderSelection::Uber, vec![3.0, 1.0, 2.0]),
            case("a", ShaderSelection::Floor, vec![1.0, 1.0, 1.0]),
        ];
        let report = Report::new(&device(), &BenchConfig::default(), 1.0, &results);
        let text = report.to_string();
        let lines: Vec<&str> = text.lines().collect();
        // Device, frames, header, two cases, the ratio heading, one ratio.
        assert_eq!(lines.len(), 7, "{text}");
        assert_eq!(lines[0], "device: dev (CPU), driver drv 1, validation on");
        assert!(lines[3].starts_with("a "), "{text}");
        assert!(lines[3].contains("2.00 ["), "{text}");
        assert!(lines[6].contains("a rgba8: uber / floor"), "{text}");
    }
}
