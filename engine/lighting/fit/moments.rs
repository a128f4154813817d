//! The moments of a cube capture: the sufficient statistics of every grid model's fit, so a
//! capture can be reduced somewhere else (the GPU bake's compute pass) to [`MOMENT_ROWS`]
//! sums and the fit finished from them ([`fit_moments`]) with the same result as fitting the
//! capture as an environment ([`super::fit_model`], default options) up to rounding.
//!
//! Every row is a weighted sum `Σ_t w_r(t) L_t` over the capture's texels `t` (exact solid
//! angle `Ω_t`, centre direction `ω_t`), per channel:
//! - row 0: `Ω_t` — the total `Σ L Ω`; the constant model is it over 4π (the mean radiance);
//! - rows 1-9: `Ω_t Y_k(ω_t)` — the radiance SH projection ([`crate::lighting::sh::project`]),
//!   from which SH4, SH9 and the hemispheric least squares are built;
//! - rows 10-15: `Ω_t K_k(ω_t)` with `K_k(ω) = (1/π) Σ_n Ω_n b_k(n) max(0, n·ω)` over the
//!   six-direction quadrature (normals `n` at the texel centres of a cube of face size
//!   [`super::FitOptions::six_direction_resolution`], `b_k` [`super::six_direction_basis`]):
//!   the right-hand side `h_k = Σ_n Ω_n b_k(n) E(n)/π` of the six-direction NNLS's normal
//!   equations, because the exact `E(n)/π = (1/π) Σ_t L_t Ω_t max(0, n·ω_t)` is linear in the
//!   capture. The normal matrix `G = Σ_n Ω_n b(n) b(n)ᵀ` does not depend on the capture
//!   ([`six_direction_normal_matrix`]).
//!
//! [`moment_weights`] lists the 16 weights of each texel (computed in f64), [`moments_of`]
//! is the CPU reduction of a capture (f64), [`fit_moments`] the small solves.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use glam::DVec3;

use super::models::{hemispheric, six_direction_basis, FitError, FitOptions};
use super::nnls::nnls_normal;
use crate::lighting::image::cubemap::{self, Cubemap};
use crate::lighting::sh;
use crate::lighting::util::parallel_map;
use crate::lighting::{AmbientKind, AmbientModel};

/// Rows of [`CaptureMoments`]: the total, nine SH coefficients, six six-direction sums.
pub const MOMENT_ROWS: usize = 16;

/// The first SH row.
pub const SH_ROW: usize = 1;
/// The first six-direction row.
pub const SIX_ROW: usize = 10;

/// The moments of one capture (module docs), per channel.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CaptureMoments {
    /// Row `r` is `Σ_t w_r(t) L_t`.
    pub rows: [DVec3; MOMENT_ROWS],
}

impl CaptureMoments {
    /// The radiance SH coefficients (rows 1-9).
    pub fn sh(&self) -> sh::ShCoeffs {
        std::array::from_fn(|k| self.rows[SH_ROW + k])
    }

    /// The largest magnitude of any row and channel (the scale of a relative comparison).
    pub fn max_abs(&self) -> f64 {
        self.rows
            .iter()
            .fold(0.0, |m, r| m.max(r.abs().max_element()))
    }
}

/// The six-direction quadrature: normals at the texel centres of a cube of face size
/// `resolution` (at least 2) with their solid angles, as [`super::six_direction_of`] uses.
fn six_direction_quadrature(resolution: u32) -> Vec<(DVec3, f64)> {
    let res = resolution.max(2);
    let mut q = Vec::with_capacity(6 * (res * res) as usize);
    for face in 0..6 {
        for j in 0..res {
            for i in 0..res {
                q.push((
                    cubemap::texel_dir(res, face, i, j),
                    cubemap::texel_solid_angle(res, i, j),
                ));
            }
        }
    }
    q
}

/// `G = Σ_n Ω_n b(n) b(n)ᵀ` over the default six-direction quadrature.
pub fn six_direction_normal_matrix() -> Vec<Vec<f64>> {
    let mut g = vec![vec![0.0; 6]; 6];
    for (n, w) in six_direction_quadrature(FitOptions::default().six_direction_resolution) {
        let b = six_direction_basis(n);
        for p in 0..6 {
            for q in 0..6 {
                g[p][q] += w * b[p] * b[q];
            }
        }
    }
    g
}

/// The [`MOMENT_ROWS`] weights of every texel of a capture of face size `resolution`, in the
/// cube's texel order (face, row `j`, column `i`; [`Cubemap::texels`]), in f64.
pub fn moment_weights(resolution: u32) -> Vec<[f64; MOMENT_ROWS]> {
    let _t = crate::timings::phase("moment weights");
    let quadrature: Vec<(DVec3, [f64; 6])> =
        six_direction_quadrature(FitOptions::default().six_direction_resolution)
            .into_iter()
            .map(|(n, w)| (n, six_direction_basis(n).map(|b| b * w)))
            .collect();
    let texels: Vec<(DVec3, f64)> = Cubemap::filled(resolution, glam::Vec3::ZERO)
        .texels()
        .map(|t| (t.dir, t.solid_angle))
        .collect();
    parallel_map(&texels, |&(dir, omega)| {
        let mut w = [0.0; MOMENT_ROWS];
        w[0] = omega;
        for (k, y) in sh::basis(dir).iter().enumerate() {
            w[SH_ROW + k] = omega * y;
        }
        let mut kernel = [0.0; 6];
        for (n, wb) in &quadrature {
            let c = n.dot(dir);
            if c > 0.0 {
                for (k, b) in kernel.iter_mut().zip(wb) {
                    *k += b * c;
                }
            }
        }
        for (k, v) in kernel.iter().enumerate() {
            w[SIX_ROW + k] = omega * v / std::f64::consts::PI;
        }
        w
    })
}

/// The moments of `capture` on the CPU, in f64 (the reference for a reduction done
/// elsewhere): `weights` from [`moment_weights`] of the capture's face size.
///
/// # Panics
/// When `weights` is not of the capture's texel count.
pub fn moments_of(capture: &Cubemap, weights: &[[f64; MOMENT_ROWS]]) -> CaptureMoments {
    assert_eq!(
        weights.len(),
        6 * (capture.size * capture.size) as usize,
        "weights of the capture's face size"
    );
    let mut m = CaptureMoments::default();
    for (t, w) in capture.texels().zip(weights) {
        let l = t.value.as_dvec3();
        for (row, weight) in m.rows.iter_mut().zip(w) {
            *row += l * *weight;
        }
    }
    m
}

/// The fit of model `kind` from a capture's moments (module docs): the same solves as
/// [`super::fit_model`] with default options. The cubemap model is not a function of the
/// moments, `none` has nothing to fit.
pub fn fit_moments(kind: AmbientKind, m: &CaptureMoments) -> Result<AmbientModel, FitError> {
    let radiance_sh = m.sh();
    Ok(match kind {
        AmbientKind::None => return Err(FitError::NoneModel),
        AmbientKind::Cubemap => return Err(FitError::NotFromMoments),
        AmbientKind::Constant => AmbientModel::Constant {
            color: (m.rows[0] / (4.0 * std::f64::consts::PI)).as_vec3(),
        },
        AmbientKind::Sh4 => AmbientModel::sh4_from_radiance(&radiance_sh),
        AmbientKind::Sh9 => AmbientModel::sh9_from_radiance(&radiance_sh),
        AmbientKind::Hemispheric => hemispheric(&radiance_sh),
        AmbientKind::SixDirection => {
            let g = six_direction_normal_matrix();
            let mut colours = [glam::Vec3::ZERO; 6];
            for ch in 0..3 {
                let h: Vec<f64> = (0..6).map(|k| m.rows[SIX_ROW + k][ch]).collect();
                let x = nnls_normal(&g, &h)?;
                for (k, colour) in colours.iter_mut().enumerate() {
                    colour[ch] = x[k] as f32;
                }
            }
            AmbientModel::SixDirection(colours)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lighting::fit::fit_model;
    use crate::lighting::volume::linear_slots;
    use crate::lighting::Environment;
    use glam::Vec3;

    /// A capture with structure in every band and both signs of every axis.
    fn capture(size: u32) -> Cubemap {
        let mut cube = Cubemap::filled(size, Vec3::ZERO);
        for face in 0..6 {
            for j in 0..size {
                for i in 0..size {
                    let d = cubemap::texel_dir(size, face, i, j).as_vec3();
                    let v = Vec3::new(
                        1.0 + d.x + 0.5 * d.y * d.z,
                        (2.0 * d.y).max(0.0) + 0.1,
                        0.3 + (d.z - 0.2 * d.x).abs(),
                    );
                    cube.faces[face][(j * size + i) as usize] = v;
                }
            }
        }
        cube
    }

    /// Every grid model from the moments equals the fit of the capture as an environment,
    /// to f64 rounding (the six-direction h summed in another order).
    #[test]
    fn fits_from_moments_equal_the_environment_fits() {
        let cube = capture(8);
        let m = moments_of(&cube, &moment_weights(8));
        let env = Environment::from_cubemap(&cube);
        for kind in [
            AmbientKind::Constant,
            AmbientKind::Hemispheric,
            AmbientKind::Sh4,
            AmbientKind::Sh9,
            AmbientKind::SixDirection,
        ] {
            let a = fit_moments(kind, &m).unwrap();
            let b = fit_model(&env, kind, &FitOptions::default()).unwrap();
            for (x, y) in linear_slots(&a).iter().zip(linear_slots(&b)) {
                assert!(
                    (*x - y).abs().max_element() <= 1e-6 * y.abs().max_element().max(1.0),
                    "{kind}: {a:?} vs {b:?}"
                );
            }
        }
        assert!(matches!(
            fit_moments(AmbientKind::Cubemap, &m),
            Err(FitError::NotFromMoments)
        ));
    }

    /// The weights: row 0 sums to 4π, SH row 0 is `Y_00 · 4π`, and a constant radiance `L`
    /// gives `h = L · G·1` (the NNLS then returns `L` for every direction).
    #[test]
    fn the_weights_integrate_what_they_should() {
        let w = moment_weights(6);
        let total: f64 = w.iter().map(|t| t[0]).sum();
        assert!((total - 4.0 * std::f64::consts::PI).abs() < 1e-12);
        let y00: f64 = w.iter().map(|t| t[SH_ROW]).sum();
        assert!((y00 - 4.0 * std::f64::consts::PI * sh::basis_constants()[0]).abs() < 1e-12);
        let m = moments_of(&Cubemap::filled(6, Vec3::splat(0.5)), &w);
        match fit_moments(AmbientKind::SixDirection, &m).unwrap() {
            AmbientModel::SixDirection(c) => {
                for v in c {
                    // E/π of a uniform 6² cube through the clamped cosine's quadrature.
                    assert!((v - Vec3::splat(0.5)).abs().max_element() < 2e-2, "{v}");
                }
            }
            other => panic!("{other:?}"),
        }
    }
}
