//! The pyramid flattened for a walk without a stack (the GPU filter's walk,
//! `shaders/irradiance_walk.comp`): the cells of [`Pyramid::cut`]`(resolution)` as leaves,
//! their ancestors as inner nodes, in pre-order, each node naming the index just past its
//! subtree.
//!
//! The walk at a unit normal `n` starts at node 0 and at node `i` (cone axis `a`, sine
//! `sin r`, first moments `M`):
//!
//! - `n·a ≥ sin r` (wholly above the horizon): adds `n·M`, goes to `skip`;
//! - `n·a ≤ −sin r` (wholly below): adds nothing, goes to `skip`;
//! - otherwise, a leaf (`skip = i + 1`) adds its node term `s·max(0, s·n·M)`
//!   ([`super::Moments::term`]), an inner node goes on to its first child `i + 1`.
//!
//! Leaves are exactly the nodes of the cut (kept-whole cells at or below the cut's start
//! level, single samples of the finest cells the cut splits), inner nodes are the cells above
//! them, and a cell on one side of the horizon adds what the cut's nodes inside it add
//! (exactly, both ways). So the walk's value is the cut's ([`super::Cut::irradiance`]) up to
//! rounding, with the cut's bound ([`super::Cut::bound_at`], ≤ [`super::CUT_TOLERANCE`] of the
//! mean radiance), at a cost of the cells along one great circle per level plus the samples of
//! the cut finest cells the horizon crosses, instead of every node of the cut. It is also the
//! CPU's bounded walk (`walk.rs`) with the start level and threshold of this resolution's cut.
#![forbid(unsafe_code)]

use glam::DVec3;

use super::build::{children, Moments, Pyramid};
use super::cut::{cut_level, kept_whole};

/// One node of a [`WalkTree`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WalkNode {
    /// The merged moments of the node's samples.
    pub moments: Moments,
    /// The cone's centre direction (a single sample's own direction).
    pub axis: DVec3,
    /// Sine of the cone half-angle (0 for a single sample).
    pub sin_r: f64,
    /// Index of the first node after this node's subtree (`i + 1` for a leaf).
    pub skip: u32,
    /// A leaf's `e_g` per channel (module docs of [`super`]); zero for inner nodes and samples.
    pub error: DVec3,
}

impl WalkNode {
    /// Whether the node is a leaf of the walk (a node of the cut), given its index.
    pub fn is_leaf(&self, index: usize) -> bool {
        self.skip as usize == index + 1
    }
}

/// The flattened walk of one output face size (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct WalkTree {
    /// The nodes in pre-order: the six root cells' subtrees one after the other.
    pub nodes: Vec<WalkNode>,
    /// Face size of the level the cut started from.
    pub level: u32,
    /// Number of leaves (the cut's node count).
    pub leaves: usize,
}

impl WalkTree {
    /// `(E(n)/π, bound/π)` at unit normal `n`, walked exactly as the GPU walks (in f64): the
    /// value of [`Pyramid::cut`] up to rounding and its [`super::Cut::bound_at`].
    pub fn irradiance(&self, n: DVec3) -> (DVec3, DVec3) {
        let (mut acc, mut bound) = (DVec3::ZERO, DVec3::ZERO);
        let mut i = 0usize;
        while i < self.nodes.len() {
            let node = &self.nodes[i];
            let d = n.dot(node.axis);
            let f = &node.moments.first;
            if d >= node.sin_r {
                acc += DVec3::new(n.dot(f[0]), n.dot(f[1]), n.dot(f[2]));
                i = node.skip as usize;
            } else if d <= -node.sin_r {
                i = node.skip as usize;
            } else if node.is_leaf(i) {
                acc += node.moments.term(n);
                bound += node.error;
                i = node.skip as usize;
            } else {
                i += 1;
            }
        }
        (acc / std::f64::consts::PI, bound / std::f64::consts::PI)
    }

    /// Iterations of [`WalkTree::irradiance`] at `n` (nodes visited): what one GPU invocation
    /// loops.
    pub fn visits(&self, n: DVec3) -> usize {
        let (mut i, mut count) = (0usize, 0usize);
        while i < self.nodes.len() {
            count += 1;
            let node = &self.nodes[i];
            let d = n.dot(node.axis);
            i = if d.abs() >= node.sin_r || node.is_leaf(i) {
                node.skip as usize
            } else {
                i + 1
            };
        }
        count
    }
}

impl Pyramid<'_> {
    /// The walk tree of [`Pyramid::cut`]`(resolution)` (module docs): the same start level,
    /// threshold and rule, so the same leaves (in pre-order from the six root cells rather
    /// than in the cut's order of start-level cells).
    pub fn walk_tree(&self, resolution: u32) -> WalkTree {
        let _t = crate::timings::phase("pyramid walk tree");
        let start_size = cut_level(resolution).min(self.finest());
        let mut builder = Builder {
            pyramid: self,
            start_level: start_size.trailing_zeros() as usize,
            tau: self.cut_threshold(start_size),
            nodes: Vec::new(),
            leaves: 0,
        };
        for root in 0..self.levels[0].cells.len() {
            builder.cell(0, root);
        }
        WalkTree {
            level: start_size,
            leaves: builder.leaves,
            nodes: builder.nodes,
        }
    }
}

struct Builder<'p, 'e> {
    pyramid: &'p Pyramid<'e>,
    start_level: usize,
    tau: DVec3,
    nodes: Vec<WalkNode>,
    leaves: usize,
}

impl Builder<'_, '_> {
    /// Appends the subtree of cell `idx` of `level` (nothing for an empty cell).
    fn cell(&mut self, level: usize, idx: usize) {
        let p = self.pyramid;
        let l = &p.levels[level];
        let cell = &l.cells[idx];
        let m = cell.moments;
        if m.is_empty() {
            return;
        }
        let at = self.nodes.len();
        let whole = if level >= self.start_level {
            kept_whole(&m, cell.sin_r, self.tau)
        } else {
            None
        };
        self.nodes.push(WalkNode {
            moments: m,
            axis: cell.axis,
            sin_r: cell.sin_r,
            skip: 0,
            error: whole.unwrap_or(DVec3::ZERO),
        });
        if whole.is_some() {
            self.leaves += 1;
        } else if level == p.levels.len() - 1 {
            for s in p.samples_of(idx) {
                let mut lm = Moments::default();
                lm.add_leaf(s.dir, s.radiance * s.solid_angle);
                let skip = self.nodes.len() as u32 + 1;
                self.nodes.push(WalkNode {
                    moments: lm,
                    axis: s.dir,
                    sin_r: 0.0,
                    skip,
                    error: DVec3::ZERO,
                });
                self.leaves += 1;
            }
        } else {
            for child in children(l.size, idx) {
                self.cell(level + 1, child);
            }
        }
        self.nodes[at].skip = self.nodes.len() as u32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lighting::util::fibonacci_sphere;
    use crate::lighting::Procedural;

    #[test]
    fn the_walk_tree_gives_its_cut_value_and_bound_and_visits_few_nodes() {
        // A small bright sun on a sky (the cut splits the sun's cells down to samples) and a
        // signed environment (sun − sky: radiance of both signs in a channel).
        let sun = Procedural::Sun {
            sky: glam::Vec3::new(0.2, 0.3, 0.5),
            sun: glam::Vec3::splat(500.0),
            direction: glam::Vec3::new(0.3, 1.0, 0.2),
            angular_radius: 0.05,
        }
        .environment(48);
        let signed = Procedural::SkyGround {
            sky: glam::Vec3::new(1.0, -2.0, 3.0),
            ground: glam::Vec3::new(-0.5, 0.25, 0.0),
            up: glam::Vec3::new(0.2, 1.0, -0.3),
        }
        .environment(24);
        for env in [&sun, &signed] {
            let pyramid = Pyramid::new(env);
            let scale = pyramid.mean_abs_radiance().max_element();
            for resolution in [1, 4, 16, 64] {
                let tree = pyramid.walk_tree(resolution);
                let cut = pyramid.cut(resolution);
                assert_eq!(tree.leaves, cut.nodes.len(), "resolution {resolution}");
                assert_eq!(tree.level, cut.level);
                // The leaves are the cut's nodes (in another order).
                let key = |a: DVec3, m: &Moments| {
                    [
                        a.x,
                        a.y,
                        a.z,
                        m.first[0].x,
                        m.first[1].y,
                        m.first[2].z,
                        m.positive.x,
                    ]
                };
                let order = |a: &[f64; 7], b: &[f64; 7]| a.partial_cmp(b).expect("finite");
                let mut leaves: Vec<[f64; 7]> = (0..tree.nodes.len())
                    .filter(|&i| tree.nodes[i].is_leaf(i))
                    .map(|i| key(tree.nodes[i].axis, &tree.nodes[i].moments))
                    .collect();
                let mut of_cut: Vec<[f64; 7]> =
                    cut.nodes.iter().map(|g| key(g.axis, &g.moments)).collect();
                leaves.sort_by(order);
                of_cut.sort_by(order);
                assert!(leaves == of_cut, "resolution {resolution}: other leaves");
                let mut most = 0;
                for n in fibonacci_sphere(50) {
                    let (value, bound) = tree.irradiance(n);
                    let want = cut.irradiance(n);
                    assert!(
                        (value - want).abs().max_element() <= 1e-12 * scale,
                        "{n}: {value} vs the cut's {want}"
                    );
                    let want_bound = cut.bound_at(n);
                    assert!(
                        (bound - want_bound).abs().max_element() <= 1e-12 * scale,
                        "{n}: bound {bound} vs {want_bound}"
                    );
                    most = most.max(tree.visits(n));
                }
                assert!(
                    most < tree.nodes.len(),
                    "resolution {resolution}: {most} of {} nodes visited",
                    tree.nodes.len()
                );
            }
        }
    }
}
