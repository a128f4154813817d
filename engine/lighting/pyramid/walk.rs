//! Irradiance from the pyramid (module docs of [`super`]): one tree walk serves the exact
//! value ([`Pyramid::irradiance`]) and the bounded one ([`Pyramid::irradiance_bounded`]), which
//! differ only in what they do with a cell the horizon cuts.
#![forbid(unsafe_code)]

use glam::DVec3;

use super::build::{children, Pyramid};
use super::cut::{cut_level, kept_whole};
use crate::lighting::util::parallel_map;

/// Above this many samples, [`Pyramid::irradiance_fit_many`] (fit reports, the six-direction
/// and cubemap fits, the reference renderer's filter) takes the bounded walk instead of the
/// exact one: 4 M, so a 2048×1024 equirect stays exact and a 4096×2048 one is fast.
pub const EXACT_WALK_LIMIT: usize = 1 << 22;

/// Output face size whose cut the bounded walk follows ([`Pyramid::irradiance_bounded`]).
pub const WALK_RESOLUTION: u32 = 16;

/// What the bounded walk takes as a node: cells the horizon cuts at or below `start_level`
/// that the cut keeps whole under threshold `tau`.
struct Bounded {
    start_level: usize,
    tau: DVec3,
}

impl Pyramid<'_> {
    /// The walk behind both irradiance routines: `(E(n)/π, bound/π)` at unit normal `n`. A
    /// cell wholly above the horizon of `n` adds `n·M`, one wholly below adds nothing, one
    /// the horizon cuts is refined down to the samples of the finest cells; except that with
    /// `bounded`, a cut cell at or below its start level that the cut keeps whole adds its
    /// node term and its error weight instead (without, the bound is 0).
    fn walk(&self, n: DVec3, bounded: Option<&Bounded>) -> (DVec3, DVec3) {
        let (mut acc, mut bound) = (DVec3::ZERO, DVec3::ZERO);
        let mut stack: Vec<(usize, usize)> = (0..6).map(|c| (0, c)).collect();
        let last = self.levels.len() - 1;
        while let Some((level, idx)) = stack.pop() {
            let l = &self.levels[level];
            let cell = &l.cells[idx];
            let m = &cell.moments;
            if m.is_empty() {
                continue;
            }
            let d = n.dot(cell.axis);
            if d <= -cell.sin_r {
                // Wholly below the horizon: adds nothing.
                continue;
            }
            if d >= cell.sin_r {
                let f = &m.first;
                acc += DVec3::new(n.dot(f[0]), n.dot(f[1]), n.dot(f[2]));
                continue;
            }
            if let Some(b) = bounded.filter(|b| level >= b.start_level) {
                if let Some(e) = kept_whole(m, cell.sin_r, b.tau) {
                    acc += m.term(n);
                    bound += e;
                    continue;
                }
            }
            if level == last {
                for s in self.samples_of(idx) {
                    let c = n.dot(s.dir);
                    if c > 0.0 {
                        acc += s.radiance * s.solid_angle * c;
                    }
                }
            } else {
                for child in children(l.size, idx) {
                    stack.push((level + 1, child));
                }
            }
        }
        (acc / std::f64::consts::PI, bound / std::f64::consts::PI)
    }

    /// Exact `E(n)/π` at unit normal `n` (module docs): equal to the brute-force sum over the
    /// samples up to rounding.
    pub fn irradiance(&self, n: DVec3) -> DVec3 {
        self.walk(n, None).0
    }

    /// [`Pyramid::irradiance`] at many normals, in parallel.
    pub fn irradiance_many(&self, normals: &[DVec3]) -> Vec<DVec3> {
        let _t = crate::timings::phase("pyramid irradiance");
        parallel_map(normals, |&n| self.irradiance(n))
    }

    /// `E(n)/π` as [`Pyramid::cut`]`(WALK_RESOLUTION)` gives it, and that cut's bound
    /// ([`super::Cut::bound_at`]), without building the cut: the exact walk, except that a cell
    /// the horizon cuts is taken as its node term (`max(0, n·M)`, error ≤ `e_g/π`) once it is
    /// at or below the cut's start level and the cut would keep it whole. Cells on one side of
    /// the horizon add what the cut's nodes inside them add (exactly, both ways), so the value
    /// is the cut's up to rounding: the same bound, ≤ [`super::CUT_TOLERANCE`] of the mean
    /// radiance. Returns `(value, bound)`.
    pub fn irradiance_bounded(&self, n: DVec3) -> (DVec3, DVec3) {
        let start_size = cut_level(WALK_RESOLUTION).min(self.finest());
        let bounded = Bounded {
            start_level: start_size.trailing_zeros() as usize,
            tau: self.cut_threshold(start_size),
        };
        self.walk(n, Some(&bounded))
    }

    /// `E/π` at many normals for fitting and reports: [`Pyramid::irradiance_many`] (exact) up
    /// to [`EXACT_WALK_LIMIT`] samples, the bounded walk above.
    pub fn irradiance_fit_many(&self, normals: &[DVec3]) -> Vec<DVec3> {
        if self.len() <= EXACT_WALK_LIMIT {
            return self.irradiance_many(normals);
        }
        let _t = crate::timings::phase("pyramid bounded walk");
        parallel_map(normals, |&n| self.irradiance_bounded(n).0)
    }
}

#[cfg(test)]
mod tests {
    use super::super::cut::CUT_TOLERANCE;
    use super::*;
    use crate::lighting::util::fibonacci_sphere;
    use crate::lighting::{Environment, Procedural};

    #[test]
    fn the_bounded_walk_stays_within_its_bound_of_the_exact_value() {
        let env = Procedural::Sun {
            sky: glam::Vec3::new(0.2, 0.3, 0.5),
            sun: glam::Vec3::splat(500.0),
            direction: glam::Vec3::new(0.3, 1.0, 0.2),
            angular_radius: 0.05,
        }
        .environment(64);
        let pyramid = Pyramid::new(&env);
        let mean = pyramid.mean_abs_radiance();
        // |value − exact| ≤ bound ≤ CUT_TOLERANCE · mean, up to rounding.
        let within_bound = |n: DVec3, value: DVec3, bound: DVec3| {
            let exact = pyramid.irradiance(n);
            assert!(exact.min_element() > 0.0);
            assert!(
                ((value - exact).abs() - bound).max_element() <= 1e-12 * mean.max_element(),
                "{n}: {value} vs {exact} ± {bound}"
            );
            assert!(
                (bound - CUT_TOLERANCE * mean).max_element() <= 1e-12,
                "{bound} vs {mean}"
            );
        };
        let walk_cut = pyramid.cut(WALK_RESOLUTION);
        let mut largest = 0.0f64;
        for n in fibonacci_sphere(60) {
            let (value, bound) = pyramid.irradiance_bounded(n);
            within_bound(n, value, bound);
            largest = largest.max(bound.max_element());
            // The value of the cut it follows, without building it.
            let of_cut = walk_cut.irradiance(n);
            assert!(
                (value - of_cut).abs().max_element() <= 1e-12 * mean.max_element(),
                "{n}: {value} vs the cut's {of_cut}"
            );
        }
        // The horizon cuts some cells the walk kept whole: the bounded walk is not the exact
        // one here.
        assert!(largest > 0.0);
        // The cut the GPU filter sums: within its own bound of the exact value at every
        // normal, the bound within the tolerance and positive somewhere (the horizon cuts
        // some nodes), with fewer nodes than samples.
        for resolution in [4, 16] {
            let cut = pyramid.cut(resolution);
            assert!(cut.nodes.len() < env.len(), "{} nodes", cut.nodes.len());
            let mut largest = 0.0f64;
            for n in fibonacci_sphere(60) {
                let bound = cut.bound_at(n);
                within_bound(n, cut.irradiance(n), bound);
                largest = largest.max(bound.max_element());
            }
            assert!(largest > 0.0);
        }
    }

    #[test]
    fn without_a_bound_the_walk_is_the_brute_force_sum() {
        let env: Environment = Procedural::SkyGround {
            sky: glam::Vec3::new(1.0, 2.0, 3.0),
            ground: glam::Vec3::new(0.5, 0.25, 0.0),
            up: glam::Vec3::new(0.2, 1.0, -0.3),
        }
        .environment(24);
        let pyramid = Pyramid::new(&env);
        for n in fibonacci_sphere(40) {
            let mut brute = DVec3::ZERO;
            for s in env.iter() {
                brute += s.radiance * s.solid_angle * n.dot(s.dir).max(0.0);
            }
            brute /= std::f64::consts::PI;
            let (value, bound) = pyramid.walk(n, None);
            assert_eq!(bound, DVec3::ZERO);
            assert!(
                (value - brute).abs().max_element() < 1e-12,
                "{n}: {value} vs {brute}"
            );
        }
    }
}
