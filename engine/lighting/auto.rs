//! The study's **settings** (a model with its options: `sh9_cmgen`, `cubemap_16`, ...), their
//! costs, and `model = "auto"`: the cheapest setting whose relative RMSE against the exact
//! `E/π` is within a budget.
//!
//! Cost is either **measured** (a `study.json` written by `ambit study` on this device: the
//! median GPU time of the forward pass at 1920×1080) or **static**: the weighted SPIR-V
//! instruction count of the model's term in the specialized fragment shader
//! ([`MODEL_STATIC_COST`], baked by `build.rs` with `vk::spirv_cost`). Candidates whose cost
//! cannot be told apart from the cheapest's (measured: 95% intervals overlap; static: equal,
//! as every cubemap face size has the same shader) are ranked by bytes, then error.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::lighting::environment::Environment;
use crate::lighting::fit::{self, CubemapMethod, FitError, FitOptions, FitReport, Reference};
use crate::lighting::pyramid::Pyramid;
use crate::lighting::sh;
use crate::lighting::{AmbientKind, AmbientModel};

mod baked {
    include!(concat!(env!("OUT_DIR"), "/ambient_costs.rs"));
}
pub use baked::MODEL_STATIC_COST;

/// One way to approximate `l_A`: a model and the options it is fitted with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Setting {
    /// No ambient term.
    None,
    /// The mean radiance.
    Constant,
    /// The hemispheric least-squares fit.
    Hemispheric,
    /// SH l ≤ 1, unwindowed.
    Sh4,
    /// SH l ≤ 2, unwindowed.
    Sh9,
    /// SH9 windowed as Filament's cmgen does by default ([`sh::cmgen_window`]).
    Sh9Cmgen,
    /// The six-direction NNLS fit.
    SixDirection,
    /// The exact irradiance cubemap of this face size.
    Cubemap(u32),
    /// A cubemap of this face size filled with the (unwindowed) SH9 irradiance.
    CubemapFromSh9(u32),
}

/// Bytes per texel of the irradiance cube on the GPU (`R32G32B32A32_SFLOAT`).
pub const CUBE_TEXEL_BYTES: u64 = 16;

impl Setting {
    /// The settings `ambit study` compares, cheapest-looking first.
    pub fn study() -> Vec<Setting> {
        let mut all = vec![
            Setting::None,
            Setting::Constant,
            Setting::Hemispheric,
            Setting::Sh4,
            Setting::Sh9,
            Setting::Sh9Cmgen,
            Setting::SixDirection,
        ];
        all.extend([4, 8, 16, 32, 64].map(Setting::Cubemap));
        all.push(Setting::CubemapFromSh9(16));
        all
    }

    /// The candidates of `model = "auto"`: every study setting but `none`.
    pub fn candidates() -> Vec<Setting> {
        Self::study()
            .into_iter()
            .filter(|s| *s != Setting::None)
            .collect()
    }

    /// The name in reports and JSON (`sh9_cmgen`, `cubemap_16`, `cubemap_16_from_sh9`), also
    /// its [`Display`](std::fmt::Display); parsed back by [`FromStr`](std::str::FromStr).
    pub fn name(&self) -> String {
        match self {
            Setting::Sh9Cmgen => "sh9_cmgen".into(),
            Setting::Cubemap(r) => format!("cubemap_{r}"),
            Setting::CubemapFromSh9(r) => format!("cubemap_{r}_from_sh9"),
            other => other.kind().name().into(),
        }
    }

    /// The scene-file model name.
    pub fn kind(&self) -> AmbientKind {
        match self {
            Setting::None => AmbientKind::None,
            Setting::Constant => AmbientKind::Constant,
            Setting::Hemispheric => AmbientKind::Hemispheric,
            Setting::Sh4 => AmbientKind::Sh4,
            Setting::Sh9 | Setting::Sh9Cmgen => AmbientKind::Sh9,
            Setting::SixDirection => AmbientKind::SixDirection,
            Setting::Cubemap(_) | Setting::CubemapFromSh9(_) => AmbientKind::Cubemap,
        }
    }

    /// Bytes of the model's parameters on the GPU: one std140 `vec4` per colour or direction
    /// of the ambient block, or the irradiance cube's texels.
    pub fn bytes(&self) -> u64 {
        match self {
            Setting::None => 0,
            Setting::Constant => 16,
            Setting::Hemispheric => 3 * 16,
            Setting::Sh4 => 4 * 16,
            Setting::Sh9 | Setting::Sh9Cmgen => 9 * 16,
            Setting::SixDirection => 6 * 16,
            Setting::Cubemap(r) | Setting::CubemapFromSh9(r) => {
                6 * u64::from(*r) * u64::from(*r) * CUBE_TEXEL_BYTES
            }
        }
    }

    /// The static cost of the model's term ([`MODEL_STATIC_COST`]).
    pub fn static_cost(&self) -> u32 {
        MODEL_STATIC_COST[self.kind() as usize]
    }

    /// Fits this setting to `env`, reusing its `pyramid` and radiance SH.
    pub fn fit(
        &self,
        env: &Environment,
        pyramid: &Pyramid,
        radiance_sh: &sh::ShCoeffs,
    ) -> Result<AmbientModel, FitError> {
        let mut options = FitOptions::default();
        match *self {
            Setting::None => return Ok(AmbientModel::None),
            Setting::Sh9Cmgen => options.window = sh::cmgen_window(radiance_sh),
            Setting::Cubemap(r) => options.cubemap_resolution = r,
            Setting::CubemapFromSh9(r) => {
                options.cubemap_resolution = r;
                options.cubemap_method = CubemapMethod::FromSh9;
            }
            _ => {}
        }
        fit::fit_model_using(env, Some(pyramid), self.kind(), &options)
    }
}

impl std::fmt::Display for Setting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

/// A setting name that is none of [`Setting::study`]'s, nor a cubemap of face size 1..=256.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown setting `{0}` (e.g. sh9, sh9_cmgen, cubemap_16, cubemap_16_from_sh9)")]
pub struct UnknownSetting(pub String);

impl std::str::FromStr for Setting {
    type Err = UnknownSetting;

    /// Parses [`Setting::name`].
    fn from_str(name: &str) -> Result<Setting, UnknownSetting> {
        Self::study()
            .into_iter()
            .chain((1..=256).flat_map(|r| [Setting::Cubemap(r), Setting::CubemapFromSh9(r)]))
            .find(|s| s.name() == name)
            .ok_or_else(|| UnknownSetting(name.to_owned()))
    }
}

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

/// One candidate of an auto choice.
#[derive(Clone, Debug, Serialize)]
pub struct Candidate {
    /// The setting.
    #[serde(serialize_with = "as_name")]
    pub setting: Setting,
    /// The scene-file model name.
    pub model: &'static str,
    /// Its [`FitReport::relative_rmse`].
    pub rel_rmse: f64,
    /// Its [`FitReport::max_error`].
    pub max_error: f64,
    /// Its [`FitReport::min_value`].
    pub min_value: f64,
    /// Its cost ([`CostTable::cost`]).
    pub cost: f64,
    /// Its GPU bytes ([`Setting::bytes`]).
    pub bytes: u64,
    /// Whether `rel_rmse` is within the budget.
    pub within_budget: bool,
    /// The fitted model.
    #[serde(skip)]
    pub fitted: AmbientModel,
}

fn as_name<S: serde::Serializer>(s: &Setting, ser: S) -> Result<S::Ok, S::Error> {
    ser.serialize_str(&s.name())
}

/// What `model = "auto"` chose and why.
#[derive(Clone, Debug, Serialize)]
pub struct AutoChoice {
    /// The winning model's scene-file name.
    pub chosen: &'static str,
    /// The winning setting's name.
    #[serde(serialize_with = "as_name")]
    pub setting: Setting,
    /// The budget of relative RMSE.
    pub max_error_budget: f64,
    /// Where the costs came from ([`CostTable::describe`]).
    pub cost_source: String,
    /// The cheapest candidate within budget, and those whose cost cannot be told apart from
    /// it (the winner is the one of these with the fewest bytes).
    #[serde(serialize_with = "as_names")]
    pub cheapest: Vec<Setting>,
    /// Every candidate, fitted and reported, in [`Setting::candidates`] order.
    pub candidates: Vec<Candidate>,
}

fn as_names<S: serde::Serializer>(s: &[Setting], ser: S) -> Result<S::Ok, S::Error> {
    ser.collect_seq(s.iter().map(Setting::name))
}

impl AutoChoice {
    /// The winning candidate.
    pub fn winner(&self) -> &Candidate {
        self.candidates
            .iter()
            .find(|c| c.setting == self.setting)
            .expect("the chosen setting is a candidate")
    }

    /// One line: what won, its error and cost, and what else was within budget.
    pub fn explain(&self) -> String {
        let w = self.winner();
        let others: Vec<String> = self
            .candidates
            .iter()
            .filter(|c| c.within_budget && c.setting != self.setting)
            .map(|c| format!("{} ({:.4}, cost {:.4})", c.setting, c.rel_rmse, c.cost))
            .collect();
        let ties = if self.cheapest.len() > 1 {
            let names: Vec<String> = self.cheapest.iter().map(Setting::name).collect();
            format!(
                "; {} cannot be told apart in cost, and it needs the fewest bytes",
                names.join(", ")
            )
        } else {
            String::new()
        };
        format!(
            "auto chose {} (relative RMSE {:.4} <= {} at cost {:.4}, of {} within budget{ties}; costs: {}){}",
            self.setting,
            w.rel_rmse,
            self.max_error_budget,
            w.cost,
            others.len() + 1,
            self.cost_source,
            if others.is_empty() {
                String::new()
            } else {
                format!("; also within budget: {}", others.join(", "))
            }
        )
    }
}

/// `model = "auto"` failed.
#[derive(Debug, thiserror::Error)]
pub enum AutoError {
    /// The budget is not a positive finite number.
    #[error("max_error must be a positive finite number (got {0})")]
    BadBudget(f64),
    /// No candidate is within the budget.
    #[error("no model reaches relative RMSE {budget}: the best is {best} with {error:.6}")]
    Unreachable {
        /// The budget.
        budget: f64,
        /// The setting with the lowest error.
        best: String,
        /// Its relative RMSE.
        error: f64,
    },
    /// A candidate's fit failed.
    #[error(transparent)]
    Fit(#[from] FitError),
}

/// The cheapest candidate within budget and every other candidate within budget whose cost
/// cannot be told apart from its (intervals overlap; for static costs: equal), in candidate
/// order; empty when none is within budget.
fn cheapest_within_budget<'c>(
    candidates: &'c [Candidate],
    costs: &CostTable,
) -> Vec<&'c Candidate> {
    let cheapest = candidates
        .iter()
        .filter(|c| c.within_budget)
        .min_by(|a, b| a.cost.total_cmp(&b.cost));
    let Some(cheapest) = cheapest else {
        return Vec::new();
    };
    let (_, (lo, hi)) = costs.interval(cheapest.setting);
    candidates
        .iter()
        .filter(|c| {
            let (_, (clo, chi)) = costs.interval(c.setting);
            c.within_budget && clo <= hi && lo <= chi
        })
        .collect()
}

/// Of candidates that tie in cost: the fewest bytes, then the lowest error, then the lowest cost.
fn fewest_bytes<'c>(tied: &[&'c Candidate]) -> Option<&'c Candidate> {
    tied.iter().copied().min_by(|a, b| {
        a.bytes
            .cmp(&b.bytes)
            .then(a.rel_rmse.total_cmp(&b.rel_rmse))
            .then(a.cost.total_cmp(&b.cost))
    })
}

/// Fits every candidate to `env`, reports each against the exact `E/π` (the same
/// [`Reference`] as `ambient fit`), and picks the cheapest within `max_error` (module docs).
pub fn choose(
    env: &Environment,
    max_error: f64,
    costs: &CostTable,
) -> Result<AutoChoice, AutoError> {
    if !(max_error.is_finite() && max_error > 0.0) {
        return Err(AutoError::BadBudget(max_error));
    }
    if env.is_empty() {
        return Err(FitError::EmptyEnvironment.into());
    }
    let pyramid = Pyramid::new(env);
    let reference = Reference::from_pyramid(&pyramid, FitOptions::default().report_normals);
    let radiance_sh = sh::project(env);
    let mut candidates = Vec::new();
    for setting in Setting::candidates() {
        let fitted = setting.fit(env, &pyramid, &radiance_sh)?;
        let FitReport {
            relative_rmse,
            max_error: max_abs,
            min_value,
        } = reference.report(&fitted);
        candidates.push(Candidate {
            setting,
            model: setting.kind().name(),
            rel_rmse: relative_rmse,
            max_error: max_abs,
            min_value,
            cost: costs.cost(setting),
            bytes: setting.bytes(),
            within_budget: relative_rmse <= max_error,
            fitted,
        });
    }
    let tied = cheapest_within_budget(&candidates, costs);
    let Some(best) = fewest_bytes(&tied) else {
        let closest = candidates
            .iter()
            .min_by(|a, b| a.rel_rmse.total_cmp(&b.rel_rmse))
            .expect("there are candidates");
        return Err(AutoError::Unreachable {
            budget: max_error,
            best: closest.setting.name(),
            error: closest.rel_rmse,
        });
    };
    Ok(AutoChoice {
        chosen: best.model,
        setting: best.setting,
        max_error_budget: max_error,
        cost_source: costs.describe(),
        cheapest: tied.iter().map(|c| c.setting).collect(),
        candidates: candidates.clone(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn setting_names_round_trip_and_bytes_follow_the_gpu_layout() {
        for s in Setting::study() {
            assert_eq!(s.name().parse::<Setting>(), Ok(s));
        }
        assert_eq!(
            "cubemap_256_from_sh9".parse::<Setting>(),
            Ok(Setting::CubemapFromSh9(256))
        );
        assert_eq!(
            "cubemap_0".parse::<Setting>(),
            Err(UnknownSetting("cubemap_0".into()))
        );
        assert_eq!(Setting::Cubemap(16).bytes(), 6 * 256 * 16);
        assert_eq!(Setting::Sh9Cmgen.bytes(), 144);
        // One std140 vec4 per colour or direction (hemispheric: sky, ground, direction).
        let bytes: Vec<(String, u64)> = Setting::study()
            .into_iter()
            .map(|s| (s.to_string(), s.bytes()))
            .collect();
        let want = [
            ("none", 0),
            ("constant", 16),
            ("hemispheric", 48),
            ("sh4", 64),
            ("sh9", 144),
            ("sh9_cmgen", 144),
            ("six_direction", 96),
            ("cubemap_4", 6 * 16 * 16),
            ("cubemap_8", 6 * 64 * 16),
            ("cubemap_16", 6 * 256 * 16),
            ("cubemap_32", 6 * 1024 * 16),
            ("cubemap_64", 6 * 4096 * 16),
            ("cubemap_16_from_sh9", 6 * 256 * 16),
        ];
        assert_eq!(bytes, want.map(|(n, b)| (n.to_string(), b)).to_vec());
    }

    #[test]
    fn auto_candidates_are_the_study_settings_but_none() {
        let study = Setting::study();
        assert_eq!(study[0], Setting::None);
        assert_eq!(Setting::candidates(), study[1..].to_vec());
    }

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

    fn candidate(setting: Setting, rel_rmse: f64, cost: f64, within_budget: bool) -> Candidate {
        Candidate {
            setting,
            model: setting.kind().name(),
            rel_rmse,
            max_error: rel_rmse,
            min_value: 0.0,
            cost,
            bytes: setting.bytes(),
            within_budget,
            fitted: AmbientModel::None,
        }
    }

    fn names(list: &[&Candidate]) -> Vec<String> {
        list.iter().map(|c| c.setting.name()).collect()
    }

    #[test]
    fn ties_are_the_candidates_within_budget_whose_cost_intervals_overlap_the_cheapest() {
        let candidates = vec![
            candidate(Setting::Constant, 0.6, 26.0, false), // cheaper, but over budget
            candidate(Setting::Cubemap(4), 0.04, 78.0, true),
            candidate(Setting::Sh9, 0.06, 134.0, false), // over budget: never a tie
            candidate(Setting::SixDirection, 0.02, 124.0, true),
            candidate(Setting::Cubemap(8), 0.01, 78.0, true),
        ];
        // Static costs: equal costs tie; of those the fewest bytes win.
        let tied = cheapest_within_budget(&candidates, &CostTable::Static);
        assert_eq!(names(&tied), ["cubemap_4", "cubemap_8"]);
        assert_eq!(fewest_bytes(&tied).unwrap().setting, Setting::Cubemap(4));
        // Measured: sh9's interval overlaps the cheapest's but it is over budget; six_direction's
        // overlaps and wins on bytes (96 < 1536).
        let ms = |m: f64, lo: f64, hi: f64| (m, (lo, hi));
        let costs = CostTable::Measured {
            file: PathBuf::from("study.json"),
            device: "test".into(),
            ms: BTreeMap::from([
                ("constant".to_string(), ms(20.0, 19.0, 21.0)),
                ("cubemap_4".to_string(), ms(78.0, 70.0, 90.0)),
                ("sh9".to_string(), ms(85.0, 80.0, 95.0)),
                ("six_direction".to_string(), ms(88.0, 85.0, 95.0)),
                ("cubemap_8".to_string(), ms(100.0, 95.0, 105.0)),
            ]),
        };
        let candidates: Vec<Candidate> = candidates
            .into_iter()
            .map(|c| Candidate {
                cost: costs.cost(c.setting),
                ..c
            })
            .collect();
        let tied = cheapest_within_budget(&candidates, &costs);
        assert_eq!(names(&tied), ["cubemap_4", "six_direction"]);
        assert_eq!(fewest_bytes(&tied).unwrap().setting, Setting::SixDirection);
        // Nothing within budget: no ties, no winner.
        let over: Vec<Candidate> = candidates
            .into_iter()
            .map(|c| Candidate {
                within_budget: false,
                ..c
            })
            .collect();
        assert!(cheapest_within_budget(&over, &costs).is_empty());
        assert!(fewest_bytes(&[]).is_none());
    }

    #[test]
    fn ties_of_equal_bytes_go_to_the_lower_error_then_the_lower_cost() {
        let a = candidate(Setting::Sh9, 0.05, 130.0, true);
        let b = candidate(Setting::Sh9Cmgen, 0.04, 140.0, true);
        let c = candidate(Setting::Sh9Cmgen, 0.04, 135.0, true);
        assert_eq!(fewest_bytes(&[&a, &b]).unwrap().setting, Setting::Sh9Cmgen);
        assert_eq!(fewest_bytes(&[&b, &c]).unwrap().cost, 135.0);
    }

    #[test]
    fn explain_names_the_winner_the_others_within_budget_and_ties() {
        let mut choice = AutoChoice {
            chosen: "sh4",
            setting: Setting::Sh4,
            max_error_budget: 0.3,
            cost_source: "static".into(),
            cheapest: vec![Setting::Sh4],
            candidates: vec![
                candidate(Setting::Constant, 0.6, 26.0, false),
                candidate(Setting::Sh4, 0.28, 59.0, true),
                candidate(Setting::Sh9, 0.05, 134.0, true),
            ],
        };
        assert_eq!(
            choice.explain(),
            "auto chose sh4 (relative RMSE 0.2800 <= 0.3 at cost 59.0000, of 2 within budget; \
             costs: static); also within budget: sh9 (0.0500, cost 134.0000)"
        );
        choice.cheapest = vec![Setting::Sh4, Setting::Sh9];
        assert!(
            choice.explain().contains(
                "of 2 within budget; sh4, sh9 cannot be told apart in cost, and it needs the fewest bytes; costs: static)"
            ),
            "{}",
            choice.explain()
        );
        // Alone within budget: no "also" list.
        choice.cheapest = vec![Setting::Sh4];
        choice.candidates.pop();
        assert_eq!(
            choice.explain(),
            "auto chose sh4 (relative RMSE 0.2800 <= 0.3 at cost 59.0000, of 1 within budget; costs: static)"
        );
    }

    #[test]
    fn static_costs_order_the_models_by_their_arithmetic() {
        let c = |k: AmbientKind| MODEL_STATIC_COST[k as usize];
        assert_eq!(c(AmbientKind::None), 0);
        assert!(c(AmbientKind::Constant) < c(AmbientKind::Hemispheric));
        assert!(c(AmbientKind::Hemispheric) < c(AmbientKind::Sh4));
        assert!(c(AmbientKind::Sh4) < c(AmbientKind::Sh9));
        // The cube's single sample instruction weighs SAMPLE_WEIGHT.
        assert!(c(AmbientKind::Cubemap) > c(AmbientKind::Constant) + 30);
    }
}
