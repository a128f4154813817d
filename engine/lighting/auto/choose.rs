//! `model = "auto"`: every candidate setting fitted and reported against the exact `E/π`,
//! and the cheapest within the budget chosen (ties in cost: the fewest bytes, then the lowest
//! error).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use serde::Serialize;

use super::costs::CostTable;
use super::setting::Setting;
use crate::lighting::environment::Environment;
use crate::lighting::fit::{FitError, FitOptions, FitReport, Reference};
use crate::lighting::pyramid::Pyramid;
use crate::lighting::sh;
use crate::lighting::AmbientModel;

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
    /// A probe search has no held-out point outside geometry to grade its candidates at.
    #[error("every held-out point of the probe search is inside geometry ({0} left out): move the volume's box")]
    NoHeldOut(usize),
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
    use std::collections::BTreeMap;
    use std::path::PathBuf;

    use super::*;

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
}
