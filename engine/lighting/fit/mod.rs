//! Fitting each ambient model to an environment, and measuring the fit.
//!
//! The target is the exact `E(n)/π` ([`crate::lighting::irradiance::exact_irradiance`]); a fit minimizes the squared error
//! of `l_A(n)` against it over the sphere of normals, solid-angle weighted (conventions.md):
//! - constant: the mean of `E/π` over the sphere, which is the mean radiance (`c00` alone).
//! - SH4 / SH9: projection ([`crate::lighting::sh::project`]), which is that least-squares fit, then the
//!   optional [`crate::lighting::sh::Window`] of [`FitOptions::window`].
//! - hemispheric: `l_A = a + b (n·d)` with `a = (sky+ground)/2`, `b = (sky−ground)/2`, which
//!   lies in SH bands 0 and 1, so the error splits by band: `a = c00` exactly, and with `g_c`
//!   the band-1 vector `(c11, c1-1, c10)` of channel `c`, the band-1 error is
//!   `(4π/3) Σ_c |g_c − b_c d|²`: a rank-one fit of the 3×3 matrix `G` (rows `g_c`, channels
//!   equally weighted), so `d` is the dominant eigenvector of `GᵀG` and `b_c = g_c·d`; the sign
//!   of `d` makes `Σ b_c ≥ 0` (sky is the brighter side); where the band-1 part vanishes
//!   (`GᵀG`'s top eigenvalue ≤ 1e-30·(1 + |a*|²)) `d` is +Y. Non-negativity: with `d` fixed, each
//!   channel minimizes `3(a − a*)² + (b − b*)²` subject to `|b| ≤ a` (sky, ground ≥ 0), solved
//!   exactly (interior, either edge `b = ±a`, or 0); `d` is not re-optimized under the
//!   constraint.
//! - six-direction: non-negative least squares ([`nnls`]) per channel over a quadrature of
//!   normals: the texel centres of a cube of face size
//!   [`FitOptions::six_direction_resolution`], each weighted by its exact solid angle.
//! - cubemap: the exact irradiance cubemap ([`crate::lighting::irradiance::irradiance_cubemap`]) or, with
//!   [`CubemapMethod::FromSh9`], the (windowed) SH9 irradiance at each texel centre.
//!
//! Reports ([`FitReport`]) compare the model as the engine evaluates it
//! ([`crate::lighting::AmbientModel::eval`], clamped at 0) with the exact value on a fixed Fibonacci sphere of
//! [`FitOptions::report_normals`] normals (2000 by default).
//!
//! Files, lowest first: [`nnls`] (the solver), `models` (the fit of each model, its options and
//! errors), `report` (the exact reference, the reports and [`fit`], which joins both),
//! [`moments`] (a capture's sufficient statistics for the grid models, and the fits from them:
//! what the GPU bake reads back).
#![forbid(unsafe_code)]

mod models;
pub mod moments;
pub mod nnls;
mod report;

pub use models::{
    fit_model, fit_model_using, hemispheric, six_direction, six_direction_basis, six_direction_of,
    CubemapMethod, FitError, FitOptions,
};
pub use report::{cubemap_of, fit, fit_with_reference, FitReport, FitResult, Reference, LUMINANCE};
