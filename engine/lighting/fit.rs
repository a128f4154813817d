//! Fitting each ambient model to an environment, and measuring the fit.
//!
//! The target is the exact `E(n)/π` ([`exact_irradiance`]); a fit minimises the squared error
//! of `l_A(n)` against it over the sphere of normals, solid-angle weighted (conventions.md):
//! - constant: the mean of `E/π` over the sphere, which is the mean radiance (`c00` alone).
//! - SH4 / SH9: projection ([`sh::project`]), which is that least-squares fit, then the
//!   optional [`Window`] of [`FitOptions::window`].
//! - hemispheric: `l_A = a + b (n·d)` with `a = (sky+ground)/2`, `b = (sky−ground)/2`, which
//!   lies in SH bands 0 and 1, so the error splits by band: `a = c00` exactly, and with `g_c`
//!   the band-1 vector `(c11, c1-1, c10)` of channel `c`, the band-1 error is
//!   `(4π/3) Σ_c |g_c − b_c d|²`: a rank-one fit of the 3×3 matrix `G` (rows `g_c`, channels
//!   equally weighted), so `d` is the dominant eigenvector of `GᵀG` and `b_c = g_c·d`; the sign
//!   of `d` makes `Σ b_c ≥ 0` (sky is the brighter side); where the band-1 part vanishes
//!   (`GᵀG`'s top eigenvalue ≤ 1e-30·(1 + |a*|²)) `d` is +Y. Non-negativity: with `d` fixed, each
//!   channel minimises `3(a − a*)² + (b − b*)²` subject to `|b| ≤ a` (sky, ground ≥ 0), solved
//!   exactly (interior, either edge `b = ±a`, or 0); `d` is not re-optimised under the
//!   constraint.
//! - six-direction: non-negative least squares ([`nnls`]) per channel over a quadrature of
//!   normals: the texel centres of a cube of face size
//!   [`FitOptions::six_direction_resolution`], each weighted by its exact solid angle.
//! - cubemap: the exact irradiance cubemap ([`irradiance::irradiance_cubemap`]) or, with
//!   [`CubemapMethod::FromSh9`], the (windowed) SH9 irradiance at each texel centre.
//!
//! Reports ([`FitReport`]) compare the model as the engine evaluates it
//! ([`AmbientModel::eval`], clamped at 0) with the exact value on a fixed Fibonacci sphere of
//! [`FitOptions::report_normals`] normals (2000 by default).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::sync::Arc;

use glam::{DVec3, Vec3};
use serde::ser::SerializeMap;
use serde::{Deserialize, Serialize};

use crate::lighting::ambient::{AmbientKind, AmbientModel, SIX_DIRECTION_KEYS};
use crate::lighting::cubemap::{self, Cubemap};
use crate::lighting::environment::Environment;
use crate::lighting::irradiance;
use crate::lighting::nnls::{nnls, NnlsError};
use crate::lighting::pyramid::Pyramid;
use crate::lighting::sh::{self, Window};

pub use crate::lighting::irradiance::exact_irradiance;

/// Rec. 709 luminance weights used by [`FitReport::relative_rmse`].
pub const LUMINANCE: [f64; 3] = [0.2126, 0.7152, 0.0722];

/// How the cubemap model is built.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CubemapMethod {
    /// Exact convolution of the environment ([`irradiance::irradiance_cubemap`]).
    #[default]
    Exact,
    /// SH9 irradiance (windowed by [`FitOptions::window`]) at each texel centre.
    FromSh9,
}

/// Options of [`fit`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitOptions {
    /// Window applied to SH4, SH9 and cubemap-from-SH9 (not to the hemispheric fit).
    pub window: Window,
    /// Face size of the cubemap model, texels.
    pub cubemap_resolution: u32,
    /// How the cubemap model's irradiance is computed.
    pub cubemap_method: CubemapMethod,
    /// Face size of the cube of normals the six-direction NNLS is solved over.
    pub six_direction_resolution: u32,
    /// Number of Fibonacci-sphere normals of the report.
    pub report_normals: usize,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            window: Window::None,
            cubemap_resolution: 16,
            cubemap_method: CubemapMethod::Exact,
            six_direction_resolution: 16,
            report_normals: 2000,
        }
    }
}

/// Fitting failed.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    /// The model `none` has nothing to fit.
    #[error("cannot fit ambient model `none` to an environment")]
    NoneModel,
    /// The environment is empty.
    #[error("environment has no samples")]
    EmptyEnvironment,
    /// The six-direction NNLS failed.
    #[error("six-direction fit: {0}")]
    Nnls(#[from] NnlsError),
}

/// How well a model matches the exact `E/π` on the report normals.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// `sqrt(Σ_n Σ_c w_c (l_A,c − E_c/π)² / Σ_n Σ_c w_c (E_c/π)²)`, `w` = [`LUMINANCE`]
    /// (luminance-weighted per-channel errors, so channel errors cannot cancel).
    pub relative_rmse: f64,
    /// Largest absolute error of any channel at any normal, l_A units (radiance).
    pub max_error: f64,
    /// Smallest value of any channel of the *unclamped* model (negative: SH ringing).
    pub min_value: f64,
}

/// A fitted model and its report. Serializes with the scene file's keys, plus `"error"`.
#[derive(Clone, Debug, PartialEq)]
pub struct FitResult {
    /// The fitted model.
    pub model: AmbientModel,
    /// How well it fits.
    pub report: FitReport,
}

/// The exact `E/π` at a fixed set of normals, computed once and shared between fits.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    /// Unit normals (Fibonacci sphere).
    pub normals: Vec<DVec3>,
    /// Exact `E/π` at each normal.
    pub values: Vec<DVec3>,
}

impl Reference {
    /// The exact irradiance of `env` on a Fibonacci sphere of `count` normals.
    pub fn new(env: &Environment, count: usize) -> Reference {
        let normals = fibonacci_sphere(count);
        let values = irradiance::exact_irradiance_many(env, &normals);
        Reference { normals, values }
    }

    /// [`Reference::new`] from the environment's already built pyramid (the same values up to
    /// [`crate::lighting::pyramid::EXACT_WALK_LIMIT`] samples; the bounded walk above).
    pub fn from_pyramid(pyramid: &Pyramid, count: usize) -> Reference {
        let normals = fibonacci_sphere(count);
        let values = pyramid.irradiance_fit_many(&normals);
        Reference { normals, values }
    }

    /// The report of `model` against these values.
    pub fn report(&self, model: &AmbientModel) -> FitReport {
        let (mut num, mut den) = (0.0, 0.0);
        let (mut max_error, mut min_value) = (0.0f64, f64::INFINITY);
        for (n, exact) in self.normals.iter().zip(&self.values) {
            let nf = n.as_vec3();
            let got = model.eval(nf).as_dvec3();
            let raw = model.eval_unclamped(nf).as_dvec3();
            for c in 0..3 {
                let e = got[c] - exact[c];
                num += LUMINANCE[c] * e * e;
                den += LUMINANCE[c] * exact[c] * exact[c];
                max_error = max_error.max(e.abs());
                min_value = min_value.min(raw[c]);
            }
        }
        FitReport {
            relative_rmse: if den > 0.0 {
                (num / den).sqrt()
            } else {
                num.sqrt()
            },
            max_error,
            min_value,
        }
    }
}

/// `count` unit vectors of a Fibonacci (golden-angle) spiral: point `k` at
/// `z = 1 − (2k + 1)/count`, azimuth `k·π(3 − √5)`; each stands for `4π/count` steradians.
pub fn fibonacci_sphere(count: usize) -> Vec<DVec3> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..count)
        .map(|k| {
            let z = 1.0 - (2.0 * k as f64 + 1.0) / count as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let (s, c) = (golden * k as f64).sin_cos();
            DVec3::new(r * c, r * s, z)
        })
        .collect()
}

/// Fits model `kind` to `env` and reports its error (module docs).
pub fn fit(
    env: &Environment,
    kind: AmbientKind,
    options: &FitOptions,
) -> Result<FitResult, FitError> {
    if env.is_empty() {
        return Err(FitError::EmptyEnvironment);
    }
    // One pyramid serves the report and the fits that need exact irradiance.
    let pyramid = Pyramid::new(env);
    let reference = Reference::from_pyramid(&pyramid, options.report_normals);
    let t = crate::timings::phase("fit model");
    let model = fit_model_using(env, Some(&pyramid), kind, options)?;
    t.end();
    let _t = crate::timings::phase("fit report");
    let report = reference.report(&model);
    Ok(FitResult { model, report })
}

/// [`fit`] with a precomputed [`Reference`] (to fit many models to one environment).
pub fn fit_with_reference(
    env: &Environment,
    kind: AmbientKind,
    options: &FitOptions,
    reference: &Reference,
) -> Result<FitResult, FitError> {
    let model = fit_model(env, kind, options)?;
    let report = reference.report(&model);
    Ok(FitResult { model, report })
}

/// Fits model `kind` to `env` without a report.
///
/// ```
/// use ambit::lighting::environment::Procedural;
/// use ambit::lighting::fit::{fit_model, FitOptions};
/// use ambit::lighting::AmbientKind;
/// use ambit::render::gpu_layout::pack_ambient;
/// use glam::Vec3;
///
/// // A sky of constant radiance 0.5: l_A is 0.5 for every normal.
/// let env = Procedural::Constant { radiance: Vec3::splat(0.5) }.environment(16);
/// let sh9 = fit_model(&env, AmbientKind::Sh9, &FitOptions::default())?;
/// for n in [Vec3::X, Vec3::Y, -Vec3::Z] {
///     assert!((sh9.eval(n) - Vec3::splat(0.5)).abs().max_element() < 1e-3);
/// }
/// // What a shader using ambient.glsl reads: the model id and nine vec4 slots.
/// let (kind, p) = pack_ambient(&sh9);
/// assert_eq!(kind, AmbientKind::Sh9);
/// assert!((p[0][0] - 0.5).abs() < 1e-3); // c00: the constant term
/// # Ok::<(), ambit::lighting::fit::FitError>(())
/// ```
pub fn fit_model(
    env: &Environment,
    kind: AmbientKind,
    options: &FitOptions,
) -> Result<AmbientModel, FitError> {
    fit_model_using(env, None, kind, options)
}

/// [`fit_model`] with the environment's pyramid when the caller has built it already (else it
/// is built here when the model needs it).
pub fn fit_model_using(
    env: &Environment,
    pyramid: Option<&Pyramid>,
    kind: AmbientKind,
    options: &FitOptions,
) -> Result<AmbientModel, FitError> {
    let built;
    let pyramid = match (pyramid, kind) {
        (Some(p), _) => Some(p),
        (None, AmbientKind::SixDirection | AmbientKind::Cubemap) => {
            built = Pyramid::new(env);
            Some(&built)
        }
        (None, _) => None,
    };
    if env.is_empty() {
        return Err(FitError::EmptyEnvironment);
    }
    // The SH projection only for the models built from it.
    let needs_sh = match kind {
        AmbientKind::Sh4 | AmbientKind::Sh9 | AmbientKind::Hemispheric => true,
        AmbientKind::Cubemap => options.cubemap_method == CubemapMethod::FromSh9,
        AmbientKind::None | AmbientKind::Constant | AmbientKind::SixDirection => false,
    };
    let radiance_sh = if needs_sh {
        sh::project(env)
    } else {
        [DVec3::ZERO; 9]
    };
    let windowed = options.window.apply(&radiance_sh);
    Ok(match kind {
        AmbientKind::None => return Err(FitError::NoneModel),
        AmbientKind::Constant => AmbientModel::Constant {
            color: env.mean_radiance().as_vec3(),
        },
        AmbientKind::Sh4 => sh::sh4_model(&windowed),
        AmbientKind::Sh9 => sh::sh9_model(&windowed),
        AmbientKind::Hemispheric => hemispheric(&radiance_sh),
        AmbientKind::SixDirection => six_direction_of(
            pyramid.expect("built above"),
            options.six_direction_resolution,
        )?,
        AmbientKind::Cubemap => AmbientModel::Cubemap(Arc::new(match options.cubemap_method {
            CubemapMethod::Exact => irradiance::irradiance_cubemap_of(
                pyramid.expect("built above"),
                options.cubemap_resolution,
            ),
            CubemapMethod::FromSh9 => {
                irradiance::irradiance_cubemap_from_sh9(&windowed, options.cubemap_resolution)
            }
        })),
    })
}

/// The hemispheric least-squares fit from radiance SH (module docs).
pub fn hemispheric(radiance_sh: &sh::ShCoeffs) -> AmbientModel {
    let c = sh::lecture_coefficients(radiance_sh);
    let a_star = c[0];
    // g[ch] = band-1 vector (x, y, z) of channel ch.
    let g: [DVec3; 3] = std::array::from_fn(|ch| DVec3::new(c[1][ch], c[2][ch], c[3][ch]));
    let mut m = [[0.0; 3]; 3];
    for gc in &g {
        for p in 0..3 {
            for q in 0..3 {
                m[p][q] += gc[p] * gc[q];
            }
        }
    }
    let (values, vectors) = symmetric_eigen3(m);
    let top = (0..3)
        .max_by(|&p, &q| values[p].total_cmp(&values[q]))
        .unwrap_or(0);
    let mut d = if values[top] > 1e-30 * (1.0 + a_star.length_squared()) {
        vectors[top].normalize()
    } else {
        DVec3::Y
    };
    let mut b_star = DVec3::new(g[0].dot(d), g[1].dot(d), g[2].dot(d));
    if b_star.x + b_star.y + b_star.z < 0.0 {
        d = -d;
        b_star = -b_star;
    }
    let (mut sky, mut ground) = (Vec3::ZERO, Vec3::ZERO);
    for ch in 0..3 {
        let (a, b) = constrained_ab(a_star[ch], b_star[ch]);
        sky[ch] = (a + b) as f32;
        ground[ch] = (a - b) as f32;
    }
    AmbientModel::Hemispheric {
        sky,
        ground,
        direction: d.as_vec3(),
    }
}

/// Minimises `3(a − a*)² + (b − b*)²` subject to `|b| ≤ a`.
fn constrained_ab(a_star: f64, b_star: f64) -> (f64, f64) {
    if b_star.abs() <= a_star {
        return (a_star, b_star);
    }
    let cost = |a: f64, b: f64| 3.0 * (a - a_star).powi(2) + (b - b_star).powi(2);
    let mut best = (0.0, 0.0);
    for sign in [1.0, -1.0] {
        let a = (3.0 * a_star + sign * b_star) / 4.0;
        if a >= 0.0 && cost(a, sign * a) < cost(best.0, best.1) {
            best = (a, sign * a);
        }
    }
    best
}

/// Eigen-decomposition of a symmetric 3×3 matrix by cyclic Jacobi rotations:
/// `(eigenvalues, eigenvectors)`.
fn symmetric_eigen3(mut a: [[f64; 3]; 3]) -> ([f64; 3], [DVec3; 3]) {
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _sweep in 0..50 {
        let off = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
        if off <= 1e-30 * (a[0][0].powi(2) + a[1][1].powi(2) + a[2][2].powi(2)) {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            for row in a.iter_mut() {
                let (akp, akq) = (row[p], row[q]);
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (rp, rq) = (a[p], a[q]);
            a[p] = std::array::from_fn(|k| c * rp[k] - s * rq[k]);
            a[q] = std::array::from_fn(|k| s * rp[k] + c * rq[k]);
            for row in &mut v {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    let vec = |k: usize| DVec3::new(v[0][k], v[1][k], v[2][k]);
    ([a[0][0], a[1][1], a[2][2]], [vec(0), vec(1), vec(2)])
}

/// The six-direction basis at unit `n`: `max(±n_a, 0)²` in the order `+x, −x, +y, −y, +z, −z`.
pub fn six_direction_basis(n: DVec3) -> [f64; 6] {
    let p = |v: f64| v.max(0.0).powi(2);
    [p(n.x), p(-n.x), p(n.y), p(-n.y), p(n.z), p(-n.z)]
}

/// The six-direction NNLS fit over a cube of normals of face size `resolution`.
pub fn six_direction(env: &Environment, resolution: u32) -> Result<AmbientModel, FitError> {
    six_direction_of(&Pyramid::new(env), resolution)
}

/// [`six_direction`] from the environment's pyramid.
pub fn six_direction_of(pyramid: &Pyramid, resolution: u32) -> Result<AmbientModel, FitError> {
    let res = resolution.max(2);
    let mut normals = Vec::new();
    let mut weights = Vec::new();
    for face in 0..6 {
        for j in 0..res {
            for i in 0..res {
                normals.push(cubemap::texel_dir(res, face, i, j));
                weights.push(cubemap::texel_solid_angle(res, i, j).sqrt());
            }
        }
    }
    let exact = pyramid.irradiance_fit_many(&normals);
    let rows: Vec<Vec<f64>> = normals
        .iter()
        .zip(&weights)
        .map(|(n, w)| six_direction_basis(*n).iter().map(|b| b * w).collect())
        .collect();
    let mut colours = [Vec3::ZERO; 6];
    for ch in 0..3 {
        let target: Vec<f64> = exact.iter().zip(&weights).map(|(e, w)| e[ch] * w).collect();
        let x = nnls(&rows, &target)?;
        for (k, colour) in colours.iter_mut().enumerate() {
            colour[ch] = x[k] as f32;
        }
    }
    Ok(AmbientModel::SixDirection(colours))
}

fn rgb(v: Vec3) -> [f32; 3] {
    v.to_array()
}

impl Serialize for FitResult {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(None)?;
        map.serialize_entry("model", self.model.kind().name())?;
        match &self.model {
            AmbientModel::None => {}
            AmbientModel::Constant { color } => map.serialize_entry("color", &rgb(*color))?,
            AmbientModel::Hemispheric {
                sky,
                ground,
                direction,
            } => {
                map.serialize_entry("sky", &rgb(*sky))?;
                map.serialize_entry("ground", &rgb(*ground))?;
                map.serialize_entry("direction", &rgb(*direction))?;
            }
            AmbientModel::Sh4(c) => {
                map.serialize_entry("coefficients", &c.map(rgb))?;
            }
            AmbientModel::Sh9(c) => {
                map.serialize_entry("coefficients", &c.map(rgb))?;
            }
            AmbientModel::Cubemap(cube) => map.serialize_entry("resolution", &cube.size)?,
            AmbientModel::SixDirection(c) => {
                for (key, v) in SIX_DIRECTION_KEYS.iter().zip(c) {
                    map.serialize_entry(key, &rgb(*v))?;
                }
            }
        }
        map.serialize_entry("error", &self.report)?;
        map.end()
    }
}

/// The irradiance cubemap (`E/π` per texel) of a cubemap fit, if it is one. Its texels are
/// not serialized: [`FitResult`] writes only `"resolution"` for the cubemap model.
pub fn cubemap_of(result: &FitResult) -> Option<&Cubemap> {
    match &result.model {
        AmbientModel::Cubemap(c) => Some(c),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fibonacci_points_are_unit_evenly_spaced_in_z_and_uniform_on_the_sphere() {
        let n = 500;
        let p = fibonacci_sphere(n);
        assert_eq!(p.len(), n);
        for (k, d) in p.iter().enumerate() {
            assert!((d.length() - 1.0).abs() < 1e-12);
            // Equal-area bands: z_k = 1 − (2k + 1)/n.
            let z = 1.0 - (2 * k + 1) as f64 / n as f64;
            assert!((d.z - z).abs() < 1e-12, "point {k}: z {} vs {z}", d.z);
            // Successive azimuths step by the golden angle, 137.50776405003785° (published).
            let step = (137.507_764_050_037_85f64).to_radians() * k as f64;
            let turn = (d.y.atan2(d.x) - step).rem_euclid(std::f64::consts::TAU);
            assert!(
                turn.min(std::f64::consts::TAU - turn) < 1e-9,
                "point {k}: azimuth off by {turn}"
            );
        }
        // Uniform on the sphere: mean direction ≈ 0, mean z² = 1/3 (here 1/3 − 1/(3n²)).
        let mean = p.iter().sum::<DVec3>() / n as f64;
        assert!(mean.length() < 5.0 / n as f64, "{mean}");
        let z2 = p.iter().map(|d| d.z * d.z).sum::<f64>() / n as f64;
        assert!(
            (z2 - (1.0 / 3.0 - 1.0 / (3.0 * (n * n) as f64))).abs() < 1e-12,
            "{z2}"
        );
    }

    #[test]
    fn a_hemispheric_fit_without_a_gradient_points_up() {
        // Band-1 coefficients of rounding-noise size (1e-17) carry no direction, also when the
        // environment is black (a* = 0): the floor of the test is absolute, not only relative.
        for l0 in [0.0, 1.0] {
            let mut l: sh::ShCoeffs = [DVec3::ZERO; 9];
            l[0] = DVec3::splat(l0);
            l[1] = DVec3::new(1e-17, 0.0, 0.0);
            l[2] = DVec3::new(0.0, 1e-17, 0.0);
            l[3] = DVec3::new(0.0, 0.0, 1e-17);
            match hemispheric(&l) {
                AmbientModel::Hemispheric { direction, .. } => {
                    assert_eq!(direction, glam::Vec3::Y, "l0 = {l0}")
                }
                other => panic!("{other:?}"),
            }
        }
    }

    #[test]
    fn jacobi_finds_eigenvectors() {
        let m = [[2.0, 1.0, 0.0], [1.0, 2.0, 0.0], [0.0, 0.0, 1.0]];
        let (vals, vecs) = symmetric_eigen3(m);
        let top = (0..3).max_by(|&p, &q| vals[p].total_cmp(&vals[q])).unwrap();
        assert!((vals[top] - 3.0).abs() < 1e-12);
        let d = vecs[top];
        assert!((d.x.abs() - 0.5f64.sqrt()).abs() < 1e-12 && (d.x - d.y).abs() < 1e-12);
        // Coupling only through a[0][2] (a[0][1] = a[1][2] = 0): eigenvalues 3, 1, 1, the top
        // vector (1, 0, 1)/√2; and a full matrix: A v = λ v for every pair, v orthonormal.
        for m in [
            [[2.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 2.0]],
            [[4.0, 1.0, -2.0], [1.0, 3.0, 0.5], [-2.0, 0.5, 1.0]],
        ] {
            // As exact at any scale (the stopping test is relative to the matrix's size).
            for scale in [1e-20, 1.0, 1e20] {
                let m = m.map(|row| row.map(|x| x * scale));
                let (vals, vecs) = symmetric_eigen3(m);
                let a = glam::DMat3::from_cols_array_2d(&m);
                for k in 0..3 {
                    let residual = a * vecs[k] - vals[k] * vecs[k];
                    assert!(
                        residual.length() < 1e-10 * scale,
                        "{m:?}: pair {k}: {residual}"
                    );
                    assert!((vecs[k].length() - 1.0).abs() < 1e-12);
                    assert!(vecs[k].dot(vecs[(k + 1) % 3]).abs() < 1e-12);
                }
                let trace = m[0][0] + m[1][1] + m[2][2];
                assert!((vals.iter().sum::<f64>() - trace).abs() < 1e-12 * scale);
            }
        }
        let (vals, vecs) = symmetric_eigen3([[2.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 2.0]]);
        let top = (0..3).max_by(|&p, &q| vals[p].total_cmp(&vals[q])).unwrap();
        assert!((vals[top] - 3.0).abs() < 1e-12);
        assert!((vecs[top].x.abs() - 0.5f64.sqrt()).abs() < 1e-12 && vecs[top].y.abs() < 1e-12);
    }

    #[test]
    fn constrained_ab_cases() {
        assert_eq!(constrained_ab(1.0, 0.5), (1.0, 0.5));
        let (a, b) = constrained_ab(1.0, 2.0);
        assert!((a - 1.25).abs() < 1e-15 && (b - 1.25).abs() < 1e-15);
        assert_eq!(constrained_ab(-1.0, 0.1), (0.0, 0.0));
    }
}
