//! The estimator of the truth at one surface point: cosine-weighted directions (stratified
//! at the first vertex), each traced to its closest hit, whose radiance toward the point is
//! the shading equation there with the truth of one bounce fewer as its ambient.
//!
//! With directions drawn with density `(n·ω)/π`, `(1/π)∫ L (n·ω) dω` is the mean of `L`, so
//! a sample's value is the radiance it brings back. For `bounces = b`, a path continues from
//! each hit with one new direction until `b` vertices are shaded, which estimates the nested
//! integral of conventions.md ("the truth of bounce `n − 1` in place of `l_A`") without bias.
//!
//! Random numbers come from a PCG32 stream per pixel, seeded from the frame's seed and the
//! pixel index only, so the frame does not depend on how pixels are split over threads.
#![forbid(unsafe_code)]

use std::f64::consts::PI;

use glam::DVec3;

use super::bvh::SceneBvh;
use crate::lighting::image::cubemap::{face_coords, Cubemap};
use crate::reference::radiance;
use crate::scene::Scene;

/// What a ray that escapes the scene sees.
#[derive(Clone, Debug, PartialEq)]
pub enum Sky {
    /// One radiance in every direction (the scene's background, as the probes see it).
    Color(DVec3),
    /// A distant environment, looked up at the nearest texel (the texel's radiance over its
    /// whole solid angle: the environment [`crate::lighting::Environment::from_cubemap`]
    /// makes of it).
    Cubemap(std::sync::Arc<Cubemap>),
}

impl Sky {
    /// Radiance arriving from unit direction `dir`.
    pub fn radiance(&self, dir: DVec3) -> DVec3 {
        match self {
            Sky::Color(c) => *c,
            Sky::Cubemap(cube) => {
                let (face, s, t) = face_coords(dir);
                let size = cube.size;
                let texel =
                    |c: f64| (((c + 1.0) * 0.5 * size as f64).max(0.0) as u32).min(size - 1);
                cube.texel(face, texel(s), texel(t)).as_dvec3()
            }
        }
    }
}

/// A PCG32 generator (O'Neill's `pcg32`, XSH-RR output).
#[derive(Clone, Debug)]
pub struct Pcg32 {
    state: u64,
    inc: u64,
}

impl Pcg32 {
    /// The stream of `(seed, stream)`: each pixel has its own stream.
    pub fn new(seed: u64, stream: u64) -> Pcg32 {
        let mut rng = Pcg32 {
            state: 0,
            inc: (splitmix(stream) << 1) | 1,
        };
        rng.next_u32();
        rng.state = rng.state.wrapping_add(splitmix(seed));
        rng.next_u32();
        rng
    }

    /// The next 32 random bits.
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(6364136223846793005).wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        xorshifted.rotate_right((old >> 59) as u32)
    }

    /// Uniform in `[0, 1)`.
    pub fn next_f64(&mut self) -> f64 {
        self.next_u32() as f64 * (1.0 / 4294967296.0)
    }

    /// Uniform in `0..n` (`n ≥ 1`), by rejection.
    pub fn below(&mut self, n: u32) -> u32 {
        let threshold = n.wrapping_neg() % n;
        loop {
            let r = self.next_u32();
            if r >= threshold {
                return r % n;
            }
        }
    }
}

/// SplitMix64's finaliser: spreads a seed over all 64 bits.
fn splitmix(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E3779B97F4A7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
    z ^ (z >> 31)
}

/// `n` stratified points of the unit square: a jittered `m × m` grid when `n = m²`, else
/// Latin-hypercube (N-rooks) points, one per row and per column of an `n × n` grid.
pub fn stratified(n: u32, rng: &mut Pcg32) -> Vec<(f64, f64)> {
    let m = (n as f64).sqrt().round() as u32;
    if m * m == n {
        let cell = 1.0 / m as f64;
        return (0..n)
            .map(|k| {
                let (i, j) = (k % m, k / m);
                (
                    (i as f64 + rng.next_f64()) * cell,
                    (j as f64 + rng.next_f64()) * cell,
                )
            })
            .collect();
    }
    let mut cols: Vec<u32> = (0..n).collect();
    for i in (1..n as usize).rev() {
        cols.swap(i, rng.below(i as u32 + 1) as usize);
    }
    let cell = 1.0 / n as f64;
    (0..n)
        .map(|k| {
            (
                (k as f64 + rng.next_f64()) * cell,
                (cols[k as usize] as f64 + rng.next_f64()) * cell,
            )
        })
        .collect()
}

/// The cosine-weighted direction of the unit-square point `(u1, u2)` about unit normal `n`
/// (Malley's method: the unit disc lifted to the hemisphere; density `(n·ω)/π`).
pub fn cosine_direction(n: DVec3, (u1, u2): (f64, f64)) -> DVec3 {
    let r = u1.sqrt();
    let (s, c) = (2.0 * PI * u2).sin_cos();
    let (t, b) = basis(n);
    let z = (1.0 - u1).max(0.0).sqrt();
    (t * (r * c) + b * (r * s) + n * z).normalize()
}

/// An orthonormal basis `(t, b)` completing unit `n` (Duff et al. 2017).
fn basis(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        DVec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

/// Traces paths in one scene.
pub struct Tracer<'s> {
    /// The scene (objects, lights).
    pub scene: &'s Scene,
    /// Its triangles.
    pub bvh: &'s SceneBvh,
    /// What escaping rays see.
    pub sky: &'s Sky,
    /// Bounces (≥ 1).
    pub bounces: u32,
}

impl Tracer<'_> {
    /// The radiance arriving at `origin` from unit direction `dir` (leaving triangle `skip`),
    /// with `bounces` shaded vertices along the path: the hit's shading equation (`ω_r`
    /// toward `origin`, unclamped) whose ambient is the estimate of `bounces − 1` more.
    pub fn incoming(
        &self,
        origin: DVec3,
        dir: DVec3,
        skip: u32,
        bounces: u32,
        rng: &mut Pcg32,
    ) -> DVec3 {
        let Some(hit) = self.bvh.closest_hit(origin, dir, skip) else {
            return self.sky.radiance(dir);
        };
        let l_a = if bounces > 1 {
            let next = cosine_direction(hit.normal, (rng.next_f64(), rng.next_f64()));
            self.incoming(hit.position, next, hit.triangle, bounces - 1, rng)
        } else {
            DVec3::ZERO
        };
        let material = &self.scene.objects[hit.object as usize].material;
        radiance(
            &self.scene.lights,
            material,
            hit.position,
            hit.normal,
            -dir,
            l_a,
        )
    }

    /// `samples` one-sample estimates of the truth `E_ind(x, n)/π` at `x` with unit normal
    /// `n` (on triangle `skip`): the first directions stratified over the hemisphere.
    pub fn estimates(
        &self,
        x: DVec3,
        n: DVec3,
        skip: u32,
        samples: u32,
        rng: &mut Pcg32,
    ) -> Vec<DVec3> {
        stratified(samples, rng)
            .into_iter()
            .map(|u| {
                let dir = cosine_direction(n, u);
                self.incoming(x, dir, skip, self.bounces, rng)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stratified_points_fill_every_stratum_once() {
        let mut rng = Pcg32::new(7, 3);
        let grid = stratified(16, &mut rng);
        let mut seen = [false; 16];
        for (u, v) in grid {
            seen[(u * 4.0) as usize + 4 * (v * 4.0) as usize] = true;
        }
        assert!(seen.iter().all(|&s| s));
        let rooks = stratified(7, &mut rng);
        let (mut rows, mut cols) = ([false; 7], [false; 7]);
        for (u, v) in rooks {
            rows[(u * 7.0) as usize] = true;
            cols[(v * 7.0) as usize] = true;
        }
        assert!(rows.iter().chain(&cols).all(|&s| s));
    }

    /// The cosine-weighted directions lie in the hemisphere, and their mean of `n·ω` is
    /// `E[cos] = 2/3` under the density `cos/π`.
    #[test]
    fn cosine_directions_have_the_cosine_density() {
        let n = DVec3::new(0.3, -0.5, 0.8).normalize();
        let mut rng = Pcg32::new(1, 2);
        let pts = stratified(4096, &mut rng);
        let mean: f64 = pts
            .iter()
            .map(|&u| {
                let d = cosine_direction(n, u);
                assert!((d.length() - 1.0).abs() < 1e-12 && d.dot(n) >= 0.0);
                d.dot(n)
            })
            .sum::<f64>()
            / pts.len() as f64;
        assert!((mean - 2.0 / 3.0).abs() < 1e-3, "{mean}");
    }

    #[test]
    fn streams_differ_and_repeat() {
        let a: Vec<u32> = (0..4).map(|_| Pcg32::new(1, 5).next_u32()).collect();
        assert!(a.windows(2).all(|w| w[0] == w[1]));
        assert_ne!(Pcg32::new(1, 5).next_u32(), Pcg32::new(1, 6).next_u32());
        assert_ne!(Pcg32::new(1, 5).next_u32(), Pcg32::new(2, 5).next_u32());
    }
}
