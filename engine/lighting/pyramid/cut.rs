//! The cut of the pyramid (module docs of [`super`]): the nodes the GPU filter sums, and the
//! rule, shared with the bounded walk, that keeps a cell whole as one node.
#![forbid(unsafe_code)]

use glam::DVec3;

use super::build::{children, Moments, Pyramid};

/// Target of the cut's error bound, relative to the mean radiance of each channel.
pub const CUT_TOLERANCE: f64 = 1e-3;

/// The level the cut starts from for an output cube of face size `resolution`: face size
/// `4·resolution` rounded up to a power of two, at least 32, at most the finest level.
pub fn cut_level(resolution: u32) -> u32 {
    (4 * resolution.max(1)).next_power_of_two().max(32)
}

/// The cut's rule for a cell of moments `m` and cone half-angle sine `sin_r`: kept whole as
/// one node when its error weight `e_g` is within the per-channel threshold `tau` and its
/// radiance has one sign per channel; then `Some(e_g)`, else `None` (split it).
pub(super) fn kept_whole(m: &Moments, sin_r: f64, tau: DVec3) -> Option<DVec3> {
    let e = m.error_weight(sin_r);
    let fits = (0..3).all(|c| e[c] <= tau[c]) && m.signs().iter().all(|&s| s != 0.0);
    fits.then_some(e)
}

impl Pyramid<'_> {
    /// The cut's split threshold per channel for a cut starting at face size `start_size`.
    pub(super) fn cut_threshold(&self, start_size: u32) -> DVec3 {
        // A great circle meets at most about 8·R cells of a face-size-R cube (measured ≤ 6.2 R
        // for R = 32..256); splitting adds at most the children of the split cells, so a
        // threshold of ε·π·mean / (16·R) keeps the bound within ε·mean.
        self.mean_abs_radiance()
            * (CUT_TOLERANCE * std::f64::consts::PI / (16.0 * start_size as f64))
    }

    /// The cut for an output cube of face size `resolution` (module docs): starts at
    /// [`cut_level`] (capped at the finest level) and splits nodes whose error weight exceeds
    /// the per-channel threshold, or whose radiance has both signs.
    pub fn cut(&self, resolution: u32) -> Cut {
        let _t = crate::timings::phase("pyramid cut");
        let start_size = cut_level(resolution).min(self.finest());
        let start_level = start_size.trailing_zeros() as usize;
        let tau = self.cut_threshold(start_size);
        let mut nodes = Vec::new();
        let last = self.levels.len() - 1;
        let n0 = self.levels[start_level].cells.len();
        let mut stack: Vec<(usize, usize)> = (0..n0).rev().map(|c| (start_level, c)).collect();
        while let Some((level, idx)) = stack.pop() {
            let l = &self.levels[level];
            let cell = &l.cells[idx];
            let m = &cell.moments;
            if m.is_empty() {
                continue;
            }
            if let Some(e) = kept_whole(m, cell.sin_r, tau) {
                nodes.push(Node {
                    moments: *m,
                    axis: cell.axis,
                    sin_r: cell.sin_r,
                    error: e,
                });
            } else if level == last {
                for s in self.samples_of(idx) {
                    let mut lm = Moments::default();
                    lm.add_leaf(s.dir, s.radiance * s.solid_angle);
                    nodes.push(Node {
                        moments: lm,
                        axis: s.dir,
                        sin_r: 0.0,
                        error: DVec3::ZERO,
                    });
                }
            } else {
                for child in children(l.size, idx).into_iter().rev() {
                    stack.push((level + 1, child));
                }
            }
        }
        Cut {
            nodes,
            level: start_size,
            mean: self.mean_abs_radiance(),
        }
    }
}

/// One node of a [`Cut`]: a cell's (or a single sample's) moments and cone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node {
    /// The merged moments of the node's samples.
    pub moments: Moments,
    /// The cone's centre direction (a single sample's own direction).
    pub axis: DVec3,
    /// Sine of the cone half-angle (0 for a single sample).
    pub sin_r: f64,
    /// `e_g` per channel (module docs).
    pub error: DVec3,
}

impl Node {
    /// This node's term of `E(n)` (not divided by π): `s·max(0, s·n·M)` per channel
    /// ([`Moments::term`]).
    pub fn term(&self, n: DVec3) -> DVec3 {
        self.moments.term(n)
    }
}

/// A cut of the pyramid: nodes that partition the samples (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Cut {
    /// The nodes, in cell order.
    pub nodes: Vec<Node>,
    /// Face size of the level the cut started from.
    pub level: u32,
    /// Mean `|radiance|` per channel of the environment.
    pub mean: DVec3,
}

impl Cut {
    /// `E(n)/π` as the cut gives it (the GPU filter's sum, in f64).
    pub fn irradiance(&self, n: DVec3) -> DVec3 {
        self.nodes.iter().map(|g| g.term(n)).sum::<DVec3>() / std::f64::consts::PI
    }

    /// The rigorous bound on `|cut − exact|` of `E/π` at unit normal `n`, per channel:
    /// `(1/π) Σ e_g` over the nodes whose cone the horizon of `n` cuts.
    pub fn bound_at(&self, n: DVec3) -> DVec3 {
        self.nodes
            .iter()
            .filter(|g| n.dot(g.axis).abs() < g.sin_r)
            .map(|g| g.error)
            .sum::<DVec3>()
            / std::f64::consts::PI
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cut_levels_follow_their_rule() {
        // The cut's level: 4·resolution rounded up to a power of two, at least 32.
        for (res, level) in [(1, 32), (8, 32), (9, 64), (16, 64), (20, 128), (64, 256)] {
            assert_eq!(cut_level(res), level, "resolution {res}");
        }
    }

    #[test]
    fn a_cell_is_kept_whole_only_within_the_threshold_and_of_one_sign() {
        // One channel of each sign and a black one: e = ½ p min(√(1 − μ²), sin r) with
        // p = 2, μ = 0.5 for channel 0 (so e = sin r for sin r ≤ √0.75), p = 1, μ = 1 for
        // channel 1 (e = 0), p = 0 for channel 2.
        let m = Moments {
            first: [
                DVec3::new(1.0, 0.0, 0.0),
                DVec3::new(0.0, -1.0, 0.0),
                DVec3::ZERO,
            ],
            positive: DVec3::new(2.0, 0.0, 0.0),
            negative: DVec3::new(0.0, 1.0, 0.0),
        };
        let tau = DVec3::splat(0.5);
        assert_eq!(kept_whole(&m, 0.25, tau), Some(DVec3::new(0.25, 0.0, 0.0)));
        assert_eq!(kept_whole(&m, 0.5, tau), Some(DVec3::new(0.5, 0.0, 0.0)));
        assert_eq!(kept_whole(&m, 0.6, tau), None);
        // Radiance of both signs in one channel: split whatever the threshold.
        let mixed = Moments {
            negative: DVec3::new(0.5, 1.0, 0.0),
            ..m
        };
        assert_eq!(kept_whole(&mixed, 0.0, DVec3::splat(1e9)), None);
    }
}
