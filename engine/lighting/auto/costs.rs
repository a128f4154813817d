//! Where the costs that rank `auto`'s candidates come from: measured by `ambit study`
//! (a `study.json`) or static ([`super::MODEL_STATIC_COST`]).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::setting::Setting;

/// A measured cost: the median and its 95% interval, ms.
pub type Measured = (f64, (f64, f64));

/// Where the costs that rank candidates come from.
#[derive(Clone, Debug, PartialEq)]
pub enum CostTable {
    /// [`Setting::static_cost`].
    Static,
    /// Measured by `ambit study`: per setting name, the median and its 95% interval, ms.
    Measured {
        /// The `study.json` read.
        file: PathBuf,
        /// The device it was measured on.
        device: String,
        /// Per setting name, the median and its 95% interval, ms.
        ms: BTreeMap<String, Measured>,
    },
}

/// A costs file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum CostsError {
    /// The file cannot be read or is not a `study.json`.
    #[error("{path}: {reason}")]
    Unreadable {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// An auto candidate has no measurement in it.
    #[error("{path}: no measured frame time for setting `{setting}` (run `ambit study` without --quick, or drop the costs file to rank by static cost)")]
    Missing {
        /// The file.
        path: PathBuf,
        /// The setting's name.
        setting: String,
    },
}

/// The JSON row fields that [`CostTable::load`] reads from a `study.json`.
#[derive(serde::Deserialize)]
struct StudyRow {
    setting: String,
    format: String,
    width: u32,
    height: u32,
    frame_ms_median: Option<f64>,
    frame_ms_ci95: Option<(f64, f64)>,
}

#[derive(serde::Deserialize)]
struct StudyFile {
    device: String,
    rows: Vec<StudyRow>,
}

impl CostTable {
    /// Reads the measured costs of a `study.json`: for each setting, the median over the
    /// environments' rows of `frame_ms_median` at 1920×1080 in the `rgba16f` target (the
    /// PNG default). Every auto candidate must have one.
    pub fn load(path: &Path) -> Result<CostTable, CostsError> {
        let unreadable = |reason: String| CostsError::Unreadable {
            path: path.to_path_buf(),
            reason,
        };
        let text = std::fs::read_to_string(path).map_err(|e| unreadable(e.to_string()))?;
        let file: StudyFile = serde_json::from_str(&text).map_err(|e| unreadable(e.to_string()))?;
        let mut per: BTreeMap<String, Vec<Measured>> = BTreeMap::new();
        for row in file.rows {
            if row.format == "rgba16f" && (row.width, row.height) == (1920, 1080) {
                if let Some(ms) = row.frame_ms_median.filter(|v| v.is_finite()) {
                    let ci = row.frame_ms_ci95.unwrap_or((ms, ms));
                    per.entry(row.setting).or_default().push((ms, ci));
                }
            }
        }
        // The rows of one setting share one measurement (shading cost does not depend on the
        // environment); take the median of each bound should they differ.
        let ms: BTreeMap<String, Measured> = per
            .into_iter()
            .map(|(k, v)| {
                let m = |f: fn(&Measured) -> f64| {
                    crate::stats::median(&v.iter().map(f).collect::<Vec<_>>())
                };
                (k, (m(|x| x.0), (m(|x| x.1 .0), m(|x| x.1 .1))))
            })
            .collect();
        for s in Setting::candidates() {
            if !ms.contains_key(&s.name()) {
                return Err(CostsError::Missing {
                    path: path.to_path_buf(),
                    setting: s.name(),
                });
            }
        }
        Ok(CostTable::Measured {
            file: path.to_path_buf(),
            device: file.device,
            ms,
        })
    }

    /// The cost of `setting` (milliseconds, or weighted instructions).
    pub fn cost(&self, setting: Setting) -> f64 {
        self.interval(setting).0
    }

    /// The cost and its interval: a measurement's 95% interval, or the static cost itself.
    pub fn interval(&self, setting: Setting) -> Measured {
        match self {
            CostTable::Static => {
                let c = f64::from(setting.static_cost());
                (c, (c, c))
            }
            CostTable::Measured { ms, .. } => ms
                .get(&setting.name())
                .copied()
                .unwrap_or((f64::NAN, (f64::NAN, f64::NAN))),
        }
    }

    /// `"static (SPIR-V instructions)"` or `"measured (FILE, DEVICE)"`.
    pub fn describe(&self) -> String {
        match self {
            CostTable::Static => "static (weighted SPIR-V instructions of the model's term)".into(),
            CostTable::Measured { file, device, .. } => format!(
                "measured (forward pass at 1920x1080, {} on {device})",
                file.display()
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cost_sources_describe_themselves() {
        assert_eq!(
            CostTable::Static.describe(),
            "static (weighted SPIR-V instructions of the model's term)"
        );
        let measured = CostTable::Measured {
            file: PathBuf::from("out/study.json"),
            device: "llvmpipe".into(),
            ms: BTreeMap::new(),
        };
        assert_eq!(
            measured.describe(),
            "measured (forward pass at 1920x1080, out/study.json on llvmpipe)"
        );
    }
}
