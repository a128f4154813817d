//! `model = "auto"` with `[ambient.probes]`: the cheapest probe volume (a grid model × probe
//! counts) whose error at **held-out points** is within the budget.
//!
//! - **Candidates**: every grid model (constant, hemispheric, SH4, SH9, six-direction) at each
//!   counts of [`counts_ladder`] (1, 2, 4, … per axis, each axis capped by the table's
//!   `counts`, which is the densest grid allowed, and that grid itself), all over the
//!   table's box.
//! - **Error**: the probes themselves cannot grade a volume (at its own probe positions a
//!   volume is only its fit), so the bake also captures the scene at [`held_out_points`]: a
//!   quarter cell from each probe centre of the densest grid toward the box's middle, which
//!   is no candidate's probe position (at most [`MAX_HELD_PER_AXIS`] per axis; an axis of one
//!   probe contributes its centre). Each held-out capture gives the exact `E/π` on the report normals
//!   ([`crate::lighting::fit::Reference`], as `ambient fit`); a candidate's error is the
//!   relative RMSE of its interpolated `l_A(x, n)` against those values, pooled over every
//!   held-out point and normal (luminance-weighted channels, as
//!   [`crate::lighting::fit::FitReport::relative_rmse`]): interpolation and fit error together.
//!   It grades the light field inside the box, not the surfaces a frame shades (the probe
//!   study, `ambit study --probes`, grades those against the path-traced truth).
//! - **Cost**: static, [`volume_static_cost`]: a volume of one probe is shaded as its global
//!   model ([`MODEL_STATIC_COST`]), a larger one by the volume variant of the fragment
//!   shader ([`VOLUME_STATIC_COST`]: the eight-probe blend's filtered fetches and the model's
//!   arithmetic, weighted SPIR-V instructions). The count of probes does not change the
//!   shader, only the bytes ([`volume_bytes`]).
//! - **Choice**: the lowest cost within budget; candidates of equal cost are ranked by bytes,
//!   then error, then candidate order (deterministic). Nothing within budget is an error
//!   naming the candidate with the lowest error.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use glam::Vec3;
use serde::Serialize;

use super::choose::AutoError;
use super::setting::{Setting, MODEL_STATIC_COST, VOLUME_STATIC_COST};
use crate::lighting::fit::{Reference, LUMINANCE};
use crate::lighting::volume::{slot_count, ProbeGrid, ProbeVolume};
use crate::lighting::AmbientKind;

/// The grid models `auto` tries in a volume, in candidate order.
pub const VOLUME_MODELS: [AmbientKind; 5] = [
    AmbientKind::Constant,
    AmbientKind::Hemispheric,
    AmbientKind::Sh4,
    AmbientKind::Sh9,
    AmbientKind::SixDirection,
];

/// The most held-out points per axis (module docs).
pub const MAX_HELD_PER_AXIS: u32 = 4;

/// The candidate probe counts below `densest`: per axis `min(2^k, densest)` for k = 0, 1, …,
/// without repeats, ending with `densest` itself.
pub fn counts_ladder(densest: [u32; 3]) -> Vec<[u32; 3]> {
    let mut out: Vec<[u32; 3]> = Vec::new();
    let mut k = 1u32;
    loop {
        let c = densest.map(|n| n.min(k));
        if out.last() != Some(&c) {
            out.push(c);
        }
        if c == densest {
            return out;
        }
        k = k.saturating_mul(2);
    }
}

/// The held-out points of a search over `densest` (module docs), x fastest: per axis of `N`
/// cells, a quarter cell from each probe centre of the densest grid toward the box's middle,
/// `(i + ½ ± ¼)/N` of the box (the middle centre of an odd `N` moves up), at most
/// [`MAX_HELD_PER_AXIS`] of them, evenly picked; an axis of one cell gives its centre. With
/// counts that are powers of two no held-out point lies on a probe plane of any candidate
/// (their centres are at odd multiples of `1/(2k)`, the points at odd multiples of
/// `1/(4N)`).
pub fn held_out_points(densest: &ProbeGrid) -> Vec<Vec3> {
    let axis = |a: usize| -> Vec<f32> {
        let n = densest.counts[a];
        let (lo, hi) = (densest.min[a], densest.max[a]);
        if n == 1 {
            return vec![0.5 * (lo + hi)];
        }
        let picks: Vec<u32> = if n <= MAX_HELD_PER_AXIS {
            (0..n).collect()
        } else {
            (0..MAX_HELD_PER_AXIS)
                .map(|j| ((2 * j + 1) * n) / (2 * MAX_HELD_PER_AXIS))
                .collect()
        };
        picks
            .into_iter()
            .map(|i| {
                // Twice the centre's fraction of the box, in quarters of a cell: 4i + 2.
                let quarters = 4 * i + 2;
                let toward_middle = if 2 * quarters < 4 * n { 1 } else { -1 };
                let q = (quarters as i64 + toward_middle) as f32;
                lo + (hi - lo) * q / (4 * n) as f32
            })
            .collect()
    };
    let (xs, ys, zs) = (axis(0), axis(1), axis(2));
    let mut out = Vec::with_capacity(xs.len() * ys.len() * zs.len());
    for &z in &zs {
        for &y in &ys {
            for &x in &xs {
                out.push(Vec3::new(x, y, z));
            }
        }
    }
    out
}

/// The static cost of a volume of `kind` with `counts` probes (module docs).
pub fn volume_static_cost(kind: AmbientKind, counts: [u32; 3]) -> u32 {
    if counts == [1, 1, 1] {
        MODEL_STATIC_COST[kind as usize]
    } else {
        VOLUME_STATIC_COST[kind as usize]
    }
}

/// Bytes of a volume's parameters on the GPU: one probe is its global model's uniform block
/// ([`Setting::bytes`]); more probes are RGBA32F texels of the 3D texture, the model's
/// [`slot_count`] RGB slots packed into `⌈3·slots/4⌉` texels per probe.
pub fn volume_bytes(kind: AmbientKind, counts: [u32; 3]) -> u64 {
    let probes: u64 = counts.iter().map(|&c| u64::from(c)).product();
    if probes == 1 {
        let setting = match kind {
            AmbientKind::Constant => Setting::Constant,
            AmbientKind::Hemispheric => Setting::Hemispheric,
            AmbientKind::Sh4 => Setting::Sh4,
            AmbientKind::Sh9 => Setting::Sh9,
            AmbientKind::SixDirection => Setting::SixDirection,
            AmbientKind::None | AmbientKind::Cubemap => Setting::None,
        };
        return setting.bytes();
    }
    let texels = (3 * slot_count(kind) as u64).div_ceil(4);
    probes * texels * 16
}

/// A held-out point: where it is and the exact `E/π` of the scene captured there.
#[derive(Clone, Debug)]
pub struct HeldOut {
    /// The point (world).
    pub position: Vec3,
    /// The exact `E/π` of its capture on the report normals.
    pub reference: Reference,
}

/// The error of `volume` at the held-out points: `(relative RMSE pooled over every point,
/// normal and channel (luminance-weighted), largest absolute error)`; the volume is
/// interpolated at each point and evaluated as the engine does (clamped at 0).
pub fn held_out_error(volume: &ProbeVolume, held: &[HeldOut]) -> (f64, f64) {
    let (mut num, mut den, mut max) = (0.0f64, 0.0f64, 0.0f64);
    for h in held {
        let model = volume.at(h.position);
        for (n, exact) in h.reference.normals.iter().zip(&h.reference.values) {
            let got = model.eval(n.as_vec3()).as_dvec3();
            for c in 0..3 {
                let e = got[c] - exact[c];
                num += LUMINANCE[c] * e * e;
                den += LUMINANCE[c] * exact[c] * exact[c];
                max = max.max(e.abs());
            }
        }
    }
    let rel = if den > 0.0 {
        (num / den).sqrt()
    } else {
        num.sqrt()
    };
    (rel, max)
}

/// One candidate volume of the search.
#[derive(Clone, Debug, Serialize)]
pub struct VolumeCandidate {
    /// The model's scene-file name.
    pub model: &'static str,
    /// Probes per axis.
    pub counts: [u32; 3],
    /// Relative RMSE at the held-out points ([`held_out_error`]).
    pub rel_rmse: f64,
    /// Largest absolute error at the held-out points.
    pub max_error: f64,
    /// Static cost ([`volume_static_cost`]).
    pub cost: f64,
    /// GPU bytes ([`volume_bytes`]).
    pub bytes: u64,
    /// Whether `rel_rmse` is within the budget.
    pub within_budget: bool,
    /// The baked volume.
    #[serde(skip)]
    pub volume: ProbeVolume,
}

impl VolumeCandidate {
    /// `sh9 2x2x2`.
    pub fn name(&self) -> String {
        let [x, y, z] = self.counts;
        format!("{} {x}x{y}x{z}", self.model)
    }
}

/// What `model = "auto"` with probes chose and why.
#[derive(Clone, Debug, Serialize)]
pub struct VolumeChoice {
    /// The winning model's scene-file name.
    pub chosen: &'static str,
    /// The winning probe counts.
    pub counts: [u32; 3],
    /// The budget of relative RMSE at the held-out points.
    pub max_error_budget: f64,
    /// Where the costs came from.
    pub cost_source: String,
    /// Held-out points graded.
    pub held_out: usize,
    /// Held-out points left out because they are inside geometry (their captures see back
    /// faces in more than a quarter of their directions: no visible surface is lit from there).
    pub held_out_inside_geometry: usize,
    /// Every candidate, in candidate order (counts ladder, then [`VOLUME_MODELS`]).
    pub candidates: Vec<VolumeCandidate>,
}

impl VolumeChoice {
    /// The winning candidate.
    pub fn winner(&self) -> &VolumeCandidate {
        self.candidates
            .iter()
            .find(|c| c.model == self.chosen && c.counts == self.counts)
            .expect("the chosen volume is a candidate")
    }

    /// One line: what won, its error, cost and bytes, and how many were within budget.
    pub fn explain(&self) -> String {
        let w = self.winner();
        let within = self.candidates.iter().filter(|c| c.within_budget).count();
        format!(
            "auto chose {} probes (relative RMSE {:.4} <= {} at {} held-out points, cost {}, {} bytes; \
             {within} of {} candidates within budget, the cheapest wins, then the fewest bytes; costs: {})",
            w.name(),
            w.rel_rmse,
            self.max_error_budget,
            self.held_out,
            w.cost,
            w.bytes,
            self.candidates.len(),
            self.cost_source
        )
    }
}

/// Grades every candidate volume against `held` and picks the cheapest within `max_error`
/// (module docs). `volumes` in candidate order; `inside_geometry` is reported.
pub fn choose_volume(
    volumes: Vec<ProbeVolume>,
    held: &[HeldOut],
    inside_geometry: usize,
    max_error: f64,
) -> Result<VolumeChoice, AutoError> {
    if !(max_error.is_finite() && max_error > 0.0) {
        return Err(AutoError::BadBudget(max_error));
    }
    if held.is_empty() {
        return Err(AutoError::NoHeldOut(inside_geometry));
    }
    let candidates: Vec<VolumeCandidate> = volumes
        .into_iter()
        .map(|volume| {
            let (kind, counts) = (volume.kind(), volume.grid.counts);
            let (rel_rmse, max_abs) = held_out_error(&volume, held);
            VolumeCandidate {
                model: kind.name(),
                counts,
                rel_rmse,
                max_error: max_abs,
                cost: f64::from(volume_static_cost(kind, counts)),
                bytes: volume_bytes(kind, counts),
                within_budget: rel_rmse <= max_error,
                volume,
            }
        })
        .collect();
    let best = candidates
        .iter()
        .filter(|c| c.within_budget)
        .min_by(|a, b| {
            a.cost
                .total_cmp(&b.cost)
                .then(a.bytes.cmp(&b.bytes))
                .then(a.rel_rmse.total_cmp(&b.rel_rmse))
        });
    let Some(best) = best else {
        let closest = candidates
            .iter()
            .min_by(|a, b| a.rel_rmse.total_cmp(&b.rel_rmse))
            .ok_or(AutoError::NoHeldOut(inside_geometry))?;
        return Err(AutoError::Unreachable {
            budget: max_error,
            best: format!("{} probes", closest.name()),
            error: closest.rel_rmse,
        });
    };
    Ok(VolumeChoice {
        chosen: best.model,
        counts: best.counts,
        max_error_budget: max_error,
        cost_source: "static (weighted SPIR-V instructions of the model's term: the global \
                      model's for one probe, the volume variant's for more)"
            .into(),
        held_out: held.len(),
        held_out_inside_geometry: inside_geometry,
        candidates,
    })
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;
    use crate::lighting::AmbientModel;

    #[test]
    fn the_ladder_doubles_up_to_the_densest_grid_per_axis() {
        assert_eq!(counts_ladder([1, 1, 1]), vec![[1, 1, 1]]);
        assert_eq!(
            counts_ladder([4, 4, 4]),
            vec![[1, 1, 1], [2, 2, 2], [4, 4, 4]]
        );
        assert_eq!(
            counts_ladder([6, 2, 3]),
            vec![[1, 1, 1], [2, 2, 2], [4, 2, 3], [6, 2, 3]]
        );
    }

    #[test]
    fn held_out_points_are_no_candidate_s_probe_positions() {
        let grid = ProbeGrid {
            min: Vec3::new(-1.0, 0.0, -1.0),
            max: Vec3::new(1.0, 2.0, 1.0),
            counts: [4, 1, 2],
        };
        let points = held_out_points(&grid);
        // x: centres ±0.75, ±0.25 moved a quarter cell (0.125) inward; y: the centre 1;
        // z: centres ±0.5 moved 0.25 inward.
        let mut want = Vec::new();
        for z in [-0.25, 0.25] {
            for x in [-0.625, -0.125, 0.125, 0.625] {
                want.push(Vec3::new(x, 1.0, z));
            }
        }
        assert_eq!(points, want);
        for counts in counts_ladder(grid.counts) {
            let g = ProbeGrid { counts, ..grid };
            for p in g.positions() {
                for h in &points {
                    assert!(p.x != h.x && p.z != h.z, "{counts:?}: {p} {h}");
                }
            }
        }
        // Many cells: at most MAX_HELD_PER_AXIS per axis, strictly inside, off the ladder's
        // probe planes.
        let dense = ProbeGrid {
            counts: [16, 16, 16],
            ..grid
        };
        let points = held_out_points(&dense);
        assert_eq!(points.len(), 64);
        for counts in counts_ladder(dense.counts) {
            let g = ProbeGrid { counts, ..dense };
            for p in g.positions() {
                assert!(points.iter().all(|h| p.x != h.x && p.y != h.y));
            }
        }
        assert!(points
            .iter()
            .all(|p| p.x > -1.0 && p.x < 1.0 && p.y > 0.0 && p.y < 2.0));
    }

    #[test]
    fn one_probe_costs_its_global_model_and_more_cost_the_volume_variant() {
        for kind in VOLUME_MODELS {
            assert_eq!(
                volume_static_cost(kind, [1, 1, 1]),
                MODEL_STATIC_COST[kind as usize]
            );
            // The blend's fetches cost more than the global model's parameters.
            assert!(
                volume_static_cost(kind, [2, 1, 1]) > volume_static_cost(kind, [1, 1, 1]),
                "{kind:?}"
            );
        }
        assert_eq!(volume_bytes(AmbientKind::Sh9, [1, 1, 1]), 144);
        // SH9: 27 floats in 7 texels; six-direction 18 in 5; SH4 and hemispheric 12 in 3;
        // constant 3 in 1.
        assert_eq!(volume_bytes(AmbientKind::Sh9, [2, 2, 2]), 8 * 7 * 16);
        assert_eq!(
            volume_bytes(AmbientKind::SixDirection, [4, 2, 4]),
            32 * 5 * 16
        );
        assert_eq!(
            volume_bytes(AmbientKind::Hemispheric, [2, 1, 1]),
            2 * 3 * 16
        );
        assert_eq!(volume_bytes(AmbientKind::Constant, [2, 1, 1]), 2 * 16);
    }

    /// A held-out point whose exact `E/π` is `f(n)` on a few normals.
    fn held(position: Vec3, f: impl Fn(DVec3) -> DVec3) -> HeldOut {
        let normals = crate::lighting::util::fibonacci_sphere(64);
        let values = normals.iter().map(|n| f(*n)).collect();
        HeldOut {
            position,
            reference: Reference { normals, values },
        }
    }

    fn constant_volume(counts: [u32; 3], values: impl Fn(Vec3) -> f32) -> ProbeVolume {
        let grid = ProbeGrid {
            min: Vec3::ZERO,
            max: Vec3::new(4.0, 1.0, 1.0),
            counts,
        };
        ProbeVolume {
            grid,
            probes: grid
                .positions()
                .into_iter()
                .map(|p| AmbientModel::Constant {
                    color: Vec3::splat(values(p)),
                })
                .collect(),
        }
    }

    /// `l_A = x` along the box: a linear field that two probes interpolate exactly at the
    /// held-out point between them, and one probe misses by the field's spread.
    #[test]
    fn a_gradient_needs_more_than_one_probe_and_ties_go_to_the_fewest_bytes() {
        let field = |p: Vec3| p.x;
        let held_out: Vec<HeldOut> = [1.5f32, 2.5]
            .iter()
            .map(|&x| held(Vec3::new(x, 0.5, 0.5), move |_| DVec3::splat(f64::from(x))))
            .collect();
        let volumes = vec![
            constant_volume([1, 1, 1], field),
            constant_volume([2, 1, 1], field),
            constant_volume([4, 1, 1], field),
        ];
        // One probe (l_A = 2 at the centre) is off by 0.5 at both points: relative RMSE
        // 0.5 / sqrt((1.5² + 2.5²)/2) = 0.2425.
        let choice = choose_volume(volumes.clone(), &held_out, 0, 0.2).unwrap();
        let one = &choice.candidates[0];
        assert!(
            (one.rel_rmse - 0.5 / ((1.5f64.powi(2) + 2.5f64.powi(2)) / 2.0).sqrt()).abs() < 1e-6
        );
        assert!(!one.within_budget);
        // Two probes at x = 1, 3 and four at 0.5 … 3.5 are exact there; equal static cost, so
        // the fewest bytes win: two probes.
        assert!(choice.candidates[1].rel_rmse < 1e-6 && choice.candidates[2].rel_rmse < 1e-6);
        assert_eq!((choice.chosen, choice.counts), ("constant", [2, 1, 1]));
        assert!(choice
            .explain()
            .starts_with("auto chose constant 2x1x1 probes"));
        // A looser budget lets the single probe (cheaper: no volume variant) win.
        let choice = choose_volume(volumes.clone(), &held_out, 0, 0.25).unwrap();
        assert_eq!(choice.counts, [1, 1, 1]);
        // A field no candidate follows: the error names the best.
        let bumpy: Vec<HeldOut> = vec![held(Vec3::new(1.5, 0.5, 0.5), |n| {
            DVec3::splat(1.0 + n.y.max(0.0) * 10.0)
        })];
        let err = choose_volume(volumes, &bumpy, 0, 0.01).unwrap_err();
        assert!(
            matches!(&err, AutoError::Unreachable { budget, best, .. } if *budget == 0.01 && best.starts_with("constant ")),
            "{err}"
        );
        assert!(matches!(
            choose_volume(Vec::new(), &[], 3, 0.1),
            Err(AutoError::NoHeldOut(3))
        ));
    }
}
