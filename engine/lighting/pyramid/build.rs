//! Building the pyramid (module docs of [`super`]): every sample into its finest cell, the
//! cells' moments and bounding cones, coarser levels from their children.
#![forbid(unsafe_code)]

use std::sync::atomic::{AtomicU32, Ordering};

use glam::DVec3;

use crate::lighting::environment::{Environment, Sample};
use crate::lighting::image::cubemap;
use crate::lighting::util::parallel_map;

/// Largest finest face size: 6·256² = 393 k cells.
pub const MAX_FINEST: u32 = 256;

/// The merged moments of a cell.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Moments {
    /// `Σ L_c ΔΩ ω` per channel.
    pub first: [DVec3; 3],
    /// `Σ max(0, L ΔΩ)` per channel.
    pub positive: DVec3,
    /// `Σ max(0, −L ΔΩ)` per channel.
    pub negative: DVec3,
}

impl Moments {
    /// Merges the moments of another cell (the union of their samples).
    pub(super) fn add(&mut self, o: &Moments) {
        for c in 0..3 {
            self.first[c] += o.first[c];
        }
        self.positive += o.positive;
        self.negative += o.negative;
    }

    /// Adds one sample: direction `dir`, `L ΔΩ` per channel `weight`.
    pub(super) fn add_leaf(&mut self, dir: DVec3, weight: DVec3) {
        for c in 0..3 {
            self.first[c] += dir * weight[c];
        }
        self.positive += weight.max(DVec3::ZERO);
        self.negative += (-weight).max(DVec3::ZERO);
    }

    /// The cell's term of `E(n)` as one node (not divided by π): `s·max(0, s·n·M)` per
    /// channel, `s` the channel's [`Moments::signs`]; exact when the cell lies on one side of
    /// the horizon of `n`.
    pub fn term(&self, n: DVec3) -> DVec3 {
        let s = self.signs();
        DVec3::from_array(std::array::from_fn(|c| {
            s[c] * (s[c] * n.dot(self.first[c])).max(0.0)
        }))
    }

    /// Whether no sample carries radiance.
    pub fn is_empty(&self) -> bool {
        self.positive == DVec3::ZERO && self.negative == DVec3::ZERO
    }

    /// Per channel: `+1` when no radiance is negative, `−1` when none is positive, `0` mixed.
    pub fn signs(&self) -> [f64; 3] {
        std::array::from_fn(|c| match (self.positive[c] > 0.0, self.negative[c] > 0.0) {
            (_, false) => 1.0,
            (false, true) => -1.0,
            (true, true) => 0.0,
        })
    }

    /// `e_g` per channel (module docs) for a cell of cone half-angle sine `sin_r`.
    pub(super) fn error_weight(&self, sin_r: f64) -> DVec3 {
        DVec3::from_array(std::array::from_fn(|c| {
            let p = self.positive[c] + self.negative[c];
            if p == 0.0 {
                return 0.0;
            }
            let mu = self.first[c].length() / p;
            let spread = (1.0 - mu * mu).max(0.0).sqrt();
            0.5 * p * spread.min(sin_r)
        }))
    }
}

/// A cell of one level: its moments and bounding cone.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Cell {
    pub(super) moments: Moments,
    pub(super) axis: DVec3,
    pub(super) sin_r: f64,
}

/// One level: the cells of a cube of face size `size`, index `face·size² + j·size + i`.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Level {
    pub(super) size: u32,
    pub(super) cells: Vec<Cell>,
}

/// The pyramid of an environment (module docs). It refers to the environment's samples by
/// index (4 bytes each) rather than copying them.
#[derive(Clone, Debug, PartialEq)]
pub struct Pyramid<'e> {
    pub(super) env: &'e Environment,
    /// Coarsest first: `levels[k].size = 2^k`.
    pub(super) levels: Vec<Level>,
    /// The sample indices, grouped by finest cell.
    pub(super) leaves: Vec<u32>,
    /// `leaves[start[c]..start[c + 1]]` are the samples of finest cell `c`.
    pub(super) start: Vec<u32>,
    /// `Σ |L_c| ΔΩ` over the whole environment.
    pub(super) total: DVec3,
}

/// The face size of the finest level for `samples` samples: the largest power of two with at
/// least 4 samples per cell on average, at most [`MAX_FINEST`].
pub fn finest_size(samples: usize) -> u32 {
    let mut r = 1u32;
    while r < MAX_FINEST && 6 * (2 * r as usize).pow(2) * 4 <= samples {
        r *= 2;
    }
    r
}

/// Finest cell of direction `d` for face size `size`.
fn cell_of(d: DVec3, size: u32) -> usize {
    let (face, sc, tc) = cubemap::face_coords(d);
    let n = size as f64;
    let idx = |c: f64| (((c + 1.0) * 0.5 * n).floor() as i64).clamp(0, size as i64 - 1) as usize;
    let s = size as usize;
    face * s * s + idx(tc) * s + idx(sc)
}

/// The four cells of the next finer level inside cell `idx` of a level of face size `size`
/// (index `face·size² + j·size + i`), in the order (0, 0), (1, 0), (0, 1), (1, 1).
pub(super) fn children(size: u32, idx: usize) -> [usize; 4] {
    let s = size as usize;
    let (face, j, i) = (idx / (s * s), idx / s % s, idx % s);
    let cs = 2 * s;
    [(0, 0), (1, 0), (0, 1), (1, 1)].map(|(a, b)| face * cs * cs + (2 * j + b) * cs + 2 * i + a)
}

/// Cone of cell `(i, j)` of a face of size `size` on `face`: centre direction and the sine of
/// the largest angle to a corner (slightly enlarged for rounding).
fn cone(size: u32, face: usize, i: u32, j: u32) -> (DVec3, f64) {
    let axis = cubemap::texel_dir(size, face, i, j);
    let n = size as f64;
    let mut min_cos = 1.0f64;
    for (a, b) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
        let sc = 2.0 * (i + a) as f64 / n - 1.0;
        let tc = 2.0 * (j + b) as f64 / n - 1.0;
        min_cos = min_cos.min(axis.dot(cubemap::face_dir(face, sc, tc).normalize()));
    }
    let sin_r = if min_cos <= 0.0 {
        1.0
    } else {
        (1.0 - min_cos * min_cos).max(0.0).sqrt()
    };
    (axis, (sin_r + 1e-12).min(1.0))
}

impl<'e> Pyramid<'e> {
    /// The environment's samples in finest-level cell `idx`.
    pub(super) fn samples_of(&self, idx: usize) -> impl Iterator<Item = Sample> + '_ {
        let range = self.start[idx] as usize..self.start[idx + 1] as usize;
        self.leaves[range]
            .iter()
            .map(|&k| self.env.sample(k as usize))
    }

    /// Builds the pyramid of `env` (cost linear in its samples).
    pub fn new(env: &'e Environment) -> Pyramid<'e> {
        let _t = crate::timings::phase("pyramid build");
        assert!(
            env.len() < u32::MAX as usize,
            "environments are limited to MAX_SAMPLES"
        );
        let finest = finest_size(env.len());
        let cells_of = |size: u32| 6 * size as usize * size as usize;
        let n_cells = cells_of(finest);
        // One pass over the samples in contiguous ranges, one per thread: each sample's finest
        // cell, and per thread each cell's sample count and moments.
        let t = crate::timings::phase("  pyramid: cells and moments");
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(env.len().div_ceil(Environment::PART))
            .max(1);
        let per = env.len().div_ceil(threads).max(1);
        let mut owner = vec![0u32; env.len()];
        let partial: Vec<(Vec<u32>, Vec<Moments>)> = std::thread::scope(|scope| {
            let handles: Vec<_> = owner
                .chunks_mut(per)
                .enumerate()
                .map(|(t, out)| {
                    scope.spawn(move || {
                        let mut count = vec![0u32; n_cells];
                        let mut moments = vec![Moments::default(); n_cells];
                        let samples = env.range(t * per..t * per + out.len());
                        for (o, s) in out.iter_mut().zip(samples) {
                            let c = cell_of(s.dir, finest);
                            *o = c as u32;
                            count[c] += 1;
                            moments[c].add_leaf(s.dir, s.radiance * s.solid_angle);
                        }
                        (count, moments)
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
                .collect()
        });
        t.end();
        // Counting sort of the sample indices by finest cell: each thread scatters its range
        // from its own offsets, so each cell lists its samples in index order.
        let t = crate::timings::phase("  pyramid: counting sort");
        let mut start = vec![0u32; n_cells + 1];
        let mut offsets: Vec<Vec<u32>> = vec![Vec::with_capacity(n_cells); partial.len()];
        for c in 0..n_cells {
            let mut at = start[c];
            for (o, (count, _)) in offsets.iter_mut().zip(&partial) {
                o.push(at);
                at += count[c];
            }
            start[c + 1] = at;
        }
        let slots: Vec<AtomicU32> = (0..env.len()).map(|_| AtomicU32::new(0)).collect();
        std::thread::scope(|scope| {
            for (t, (part, mut next)) in owner.chunks(per).zip(offsets).enumerate() {
                let slots = &slots;
                scope.spawn(move || {
                    for (k, &c) in part.iter().enumerate() {
                        let slot = &mut next[c as usize];
                        slots[*slot as usize].store((t * per + k) as u32, Ordering::Relaxed);
                        *slot += 1;
                    }
                });
            }
        });
        drop(owner);
        let leaves: Vec<u32> = slots.into_iter().map(AtomicU32::into_inner).collect();
        let mut finest_moments = vec![Moments::default(); n_cells];
        for (_, m) in &partial {
            for (total, part) in finest_moments.iter_mut().zip(m) {
                total.add(part);
            }
        }
        drop(partial);
        t.end();
        let t = crate::timings::phase("  pyramid: finest cells");
        // Finest level from the samples, coarser levels from their children.
        let geometry = |size: u32| -> Vec<Cell> {
            let rows: Vec<(usize, u32)> = (0..6)
                .flat_map(|face| (0..size).map(move |j| (face, j)))
                .collect();
            parallel_map(&rows, |&(face, j)| {
                (0..size)
                    .map(|i| {
                        let (axis, sin_r) = cone(size, face, i, j);
                        Cell {
                            moments: Moments::default(),
                            axis,
                            sin_r,
                        }
                    })
                    .collect::<Vec<Cell>>()
            })
            .concat()
        };
        let mut fine = geometry(finest);
        for (cell, m) in fine.iter_mut().zip(finest_moments) {
            cell.moments = m;
        }
        t.end();
        let _t = crate::timings::phase("  pyramid: coarser levels");
        let mut levels = vec![Level {
            size: finest,
            cells: fine,
        }];
        while levels[0].size > 1 {
            let child = &levels[0];
            let size = child.size / 2;
            let mut cells = geometry(size);
            for (idx, cell) in cells.iter_mut().enumerate() {
                for k in children(size, idx) {
                    cell.moments.add(&child.cells[k].moments);
                }
            }
            levels.insert(0, Level { size, cells });
        }
        let total = levels[0]
            .cells
            .iter()
            .map(|c| c.moments.positive + c.moments.negative)
            .sum();
        Pyramid {
            env,
            levels,
            leaves,
            start,
            total,
        }
    }

    /// Face size of the finest level.
    pub fn finest(&self) -> u32 {
        self.levels.last().map_or(1, |l| l.size)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.leaves.len()
    }

    /// Whether the environment had no samples.
    pub fn is_empty(&self) -> bool {
        self.leaves.is_empty()
    }

    /// `Σ |L| ΔΩ / 4π` per channel: the mean of `|radiance|` over the sphere.
    pub fn mean_abs_radiance(&self) -> DVec3 {
        self.total / (4.0 * std::f64::consts::PI)
    }

    /// The moments of the whole environment.
    pub fn total_moments(&self) -> Moments {
        let mut m = Moments::default();
        for c in &self.levels[0].cells {
            m.add(&c.moments);
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fixed set of samples with radiance of both signs (as a procedural disc's `sun − sky`).
    fn signed_samples() -> Environment {
        let mut state = 0x2545_f491_u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let samples = (0..500)
            .map(|_| {
                let dir = DVec3::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize();
                Sample {
                    dir,
                    solid_angle: 0.01 + 0.04 * next(),
                    radiance: DVec3::new(next() - 0.3, 2.0 * next() - 1.0, next() - 0.1),
                }
            })
            .collect();
        Environment::from_samples(samples)
    }

    #[test]
    fn signs_and_error_weights_follow_their_definitions() {
        let m = Moments {
            first: [
                DVec3::new(1.5, 0.0, 0.0),
                DVec3::ZERO,
                DVec3::new(0.0, 0.0, 0.2),
            ],
            positive: DVec3::new(2.0, 0.0, 0.0),
            negative: DVec3::new(1.0, 3.0, 0.0),
        };
        assert_eq!(m.signs(), [0.0, -1.0, 1.0]);
        // e = ½ p min(√(1 − μ²), sin r), p = P⁺ + P⁻, μ = |M| / p: channel 0 has p = 3,
        // μ = 0.5; channel 1 p = 3, μ = 0; channel 2 p = 0.
        let spread0 = 0.75f64.sqrt();
        for sin_r in [0.25, 0.5, 1.0] {
            let e = m.error_weight(sin_r);
            let want = DVec3::new(1.5 * spread0.min(sin_r), 1.5 * sin_r, 0.0);
            assert!(
                (e - want).abs().max_element() < 1e-15,
                "sin r {sin_r}: {e} vs {want}"
            );
        }
    }

    #[test]
    fn cell_cones_are_the_tight_bounds_of_their_cells() {
        // sin of the largest angle from the axis over a 21 × 21 grid of the cell's points
        // (boundary included): the cone must contain them all, and a corner attains it.
        for (size, face) in [(1u32, 0usize), (2, 3), (4, 4), (8, 1)] {
            for j in 0..size {
                for i in 0..size {
                    let (axis, sin_r) = cone(size, face, i, j);
                    let mut worst = 1.0f64;
                    for b in 0..=20 {
                        for a in 0..=20 {
                            let sc = 2.0 * (i as f64 + a as f64 / 20.0) / size as f64 - 1.0;
                            let tc = 2.0 * (j as f64 + b as f64 / 20.0) / size as f64 - 1.0;
                            worst =
                                worst.min(axis.dot(cubemap::face_dir(face, sc, tc).normalize()));
                        }
                    }
                    let want = (1.0 - worst * worst).sqrt();
                    assert!(
                        sin_r >= want && sin_r <= want + 1e-9,
                        "size {size} face {face} ({i}, {j}): {sin_r} vs {want}"
                    );
                }
            }
        }
        // A whole face: the corner is at acos(1/√3) from the face centre.
        assert!((cone(1, 2, 0, 0).1 - (2.0f64 / 3.0).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn finest_sizes_follow_their_rule() {
        // The finest face size: the largest power of two r with 6 r² cells of ≥ 4 samples.
        for (samples, r) in [(1, 1), (95, 1), (96, 2), (383, 2), (384, 4), (1536, 8)] {
            assert_eq!(finest_size(samples), r, "{samples} samples");
        }
        assert_eq!(finest_size(usize::MAX / 64), MAX_FINEST);
    }

    #[test]
    fn cells_of_edge_and_corner_directions_lie_on_their_face_next_to_them() {
        for s in [1u32, 2, 4, 8] {
            for x in -1..=1 {
                for y in -1..=1 {
                    for z in -1..=1 {
                        let d = DVec3::new(x as f64, y as f64, z as f64);
                        if d == DVec3::ZERO {
                            continue;
                        }
                        let (face, sc, tc) = cubemap::face_coords(d);
                        let c = cell_of(d, s);
                        let n = (s * s) as usize;
                        let (i, j) = ((c % n) % s as usize, (c % n) / s as usize);
                        assert_eq!(c / n, face, "{d} at size {s}");
                        let centre = |k: usize| (k as f64 + 0.5) / s as f64 * 2.0 - 1.0;
                        let h = 1.0 / s as f64 + 1e-12;
                        assert!(
                            (centre(i) - sc).abs() <= h && (centre(j) - tc).abs() <= h,
                            "{d} at size {s}: cell ({i}, {j})"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn total_moments_equal_the_sums_over_the_samples() {
        let env = signed_samples();
        let got = Pyramid::new(&env).total_moments();
        let mut first = [DVec3::ZERO; 3];
        let (mut positive, mut negative) = (DVec3::ZERO, DVec3::ZERO);
        for s in env.iter() {
            let w = s.radiance * s.solid_angle;
            for (c, f) in first.iter_mut().enumerate() {
                *f += s.dir * w[c];
            }
            positive += w.max(DVec3::ZERO);
            negative += (-w).max(DVec3::ZERO);
        }
        let close = |a: DVec3, b: DVec3| (a - b).abs().max_element() <= 1e-12 * (1.0 + b.length());
        for (c, (g, f)) in got.first.iter().zip(&first).enumerate() {
            assert!(close(*g, *f), "first[{c}] {g} vs {f}");
        }
        assert!(
            close(got.positive, positive),
            "{} vs {positive}",
            got.positive
        );
        assert!(
            close(got.negative, negative),
            "{} vs {negative}",
            got.negative
        );
        assert!(negative.min_element() > 0.0 && positive.min_element() > 0.0);
        let mean_abs = (positive + negative) / (4.0 * std::f64::consts::PI);
        assert!(close(Pyramid::new(&env).mean_abs_radiance(), mean_abs));
    }
}
