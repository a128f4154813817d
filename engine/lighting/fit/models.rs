//! The fit of each ambient model to an environment (the methods in the docs of [`super`]),
//! with its options and errors.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::sync::Arc;

use glam::{DVec3, Vec3};

use super::nnls::{nnls, NnlsError};
use crate::lighting::environment::Environment;
use crate::lighting::image::cubemap;
use crate::lighting::irradiance;
use crate::lighting::pyramid::Pyramid;
use crate::lighting::sh::{self, Window};
use crate::lighting::{AmbientKind, AmbientModel};

/// How the cubemap model is built.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CubemapMethod {
    /// Exact convolution of the environment ([`irradiance::irradiance_cubemap`]).
    #[default]
    Exact,
    /// SH9 irradiance (windowed by [`FitOptions::window`]) at each texel centre.
    FromSh9,
}

/// Options of [`super::fit`] and [`fit_model`].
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
    /// The cubemap model needs the whole capture, not its moments
    /// ([`super::moments::fit_moments`]).
    #[error("the cubemap model cannot be fitted from a capture's moments")]
    NotFromMoments,
}

/// Fits model `kind` to `env` without a report.
///
/// ```
/// use ambit::lighting::fit::{fit_model, FitOptions};
/// use ambit::lighting::{AmbientKind, Procedural};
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
    let _t = crate::timings::phase("fit");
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
        AmbientKind::Sh4 => AmbientModel::sh4_from_radiance(&windowed),
        AmbientKind::Sh9 => AmbientModel::sh9_from_radiance(&windowed),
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

/// Minimizes `3(a − a*)² + (b − b*)²` subject to `|b| ≤ a`.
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

#[cfg(test)]
mod tests {
    use super::*;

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
