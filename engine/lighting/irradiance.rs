//! Exact irradiance by brute-force quadrature, and the irradiance cubemap filter (CPU
//! reference of the GPU compute shader).
//!
//! The formula, shared with the GPU filter: for an output texel with centre direction `n`
//! (unit, [`crate::lighting::image::cubemap::texel_dir`]),
//!
//! ```text
//! l_A(n) = E(n)/π = (1/π) · Σ_samples L(ω) · max(0, n·ω) · dΩ(ω)
//! ```
//!
//! summed over every environment sample (for a cubemap environment: every texel, with `ω` its
//! centre direction and `dΩ` its exact solid angle), accumulated in f64.
//!
//! [`exact_irradiance`] is the literal brute-force sum (one multiply-add per sample), kept as
//! the oracle. [`exact_irradiance_many`] and [`irradiance_cubemap`] compute the same sum through
//! the environment's [`Pyramid`] (exact: cells wholly on one side of the horizon add their
//! first moment, only cells the horizon cuts are refined), so their cost grows with the number
//! of samples along one great circle rather than with all of them (a 4096×2048 equirect into a
//! 16² cube: ~50 M operations instead of 13 G). Work is split over the normals across
//! `std::thread::available_parallelism` threads.
#![forbid(unsafe_code)]

use std::f64::consts::PI;

use glam::{DVec3, Vec3};

use crate::lighting::environment::Environment;
use crate::lighting::image::cubemap::{self, Cubemap};
use crate::lighting::pyramid::Pyramid;
use crate::lighting::sh;
use crate::lighting::util::parallel_map;

/// `E(n)/π` at unit normal `n`: the exact quadrature over the environment's samples (f64).
pub fn exact_irradiance(env: &Environment, n: DVec3) -> DVec3 {
    let mut acc = DVec3::ZERO;
    for s in env.iter() {
        let c = n.dot(s.dir);
        if c > 0.0 {
            acc += s.radiance * (c * s.solid_angle);
        }
    }
    acc / PI
}

/// [`exact_irradiance`] at many normals, in parallel, through the environment's pyramid (the
/// same sum up to rounding; module docs).
pub fn exact_irradiance_many(env: &Environment, normals: &[DVec3]) -> Vec<DVec3> {
    if env.len() <= 4096 || normals.len() <= 4 {
        return brute_force_many(env, normals);
    }
    Pyramid::new(env).irradiance_many(normals)
}

/// [`exact_irradiance`] at many normals, literally (every sample at every normal), in parallel.
pub fn brute_force_many(env: &Environment, normals: &[DVec3]) -> Vec<DVec3> {
    // Premultiply radiance by solid angle once.
    let weighted: Vec<(DVec3, DVec3)> = env
        .iter()
        .map(|s| (s.dir, s.radiance * s.solid_angle))
        .collect();
    parallel_map(normals, |&n| {
        let mut acc = DVec3::ZERO;
        for &(d, w) in &weighted {
            let c = n.dot(d);
            if c > 0.0 {
                acc += w * c;
            }
        }
        acc / PI
    })
}

/// Unit centre directions of every texel of a cube of face size `resolution`, faces in order,
/// row-major.
pub fn cube_texel_dirs(resolution: u32) -> Vec<DVec3> {
    (0..6)
        .flat_map(|f| {
            (0..resolution).flat_map(move |j| {
                (0..resolution).map(move |i| cubemap::texel_dir(resolution, f, i, j))
            })
        })
        .collect()
}

/// The exact irradiance cubemap (`E/π` per texel, module formula) of face size `resolution`.
/// Above [`crate::lighting::pyramid::EXACT_WALK_LIMIT`] samples, the bounded walk
/// ([`Pyramid::irradiance_fit_many`]: ≤ 1e-3 of the mean radiance from the exact value).
pub fn irradiance_cubemap(env: &Environment, resolution: u32) -> Cubemap {
    let dirs = cube_texel_dirs(resolution);
    if env.len() <= 4096 || dirs.len() <= 4 {
        return from_values(resolution, brute_force_many(env, &dirs));
    }
    irradiance_cubemap_of(&Pyramid::new(env), resolution)
}

/// [`irradiance_cubemap`] from an already built pyramid.
pub fn irradiance_cubemap_of(pyramid: &Pyramid, resolution: u32) -> Cubemap {
    from_values(
        resolution,
        pyramid.irradiance_fit_many(&cube_texel_dirs(resolution)),
    )
}

/// The cheap route: the irradiance cubemap of radiance SH coefficients `l` (l ≤ 2),
/// `E/π` evaluated at each texel centre, unclamped (the engine's sampling clamps at 0 only
/// through [`crate::lighting::AmbientModel::eval`]).
pub fn irradiance_cubemap_from_sh9(l: &sh::ShCoeffs, resolution: u32) -> Cubemap {
    Cubemap::from_fn(resolution, |n| sh::irradiance_over_pi(l, n).as_vec3())
}

fn from_values(resolution: u32, values: Vec<DVec3>) -> Cubemap {
    let per_face = resolution as usize * resolution as usize;
    let mut cube = Cubemap::filled(resolution, Vec3::ZERO);
    for (k, v) in values.into_iter().enumerate() {
        cube.faces[k / per_face][k % per_face] = v.as_vec3();
    }
    cube
}
