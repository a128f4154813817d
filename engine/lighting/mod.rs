//! Ambient lighting: the models, environments, SH projection, cubemap filtering and fitting.
//! Pure CPU code: no `ash`, no `unsafe`.
//!
//! - [`ambient`]: the lecture's models `l_A(n)` and their evaluation.
//! - [`cubemap`], [`equirect`]: environment images, their mappings and sampling.
//! - [`ktx`]: KTX 1/2 cubemap readers; [`rgbe`]: a fast Radiance `.hdr` decoder;
//!   [`environment`]: loading, procedural environments and the sample-set form every
//!   projection works on.
//! - [`sh`]: real SH l ≤ 2, projection, windows, the lecture's coefficients.
//! - [`irradiance`]: exact `E/π` and the irradiance cubemap filter (CPU reference);
//!   [`pyramid`]: the environment's energy-preserving downsampling pyramid behind both, and
//!   the bounded-error cut the GPU filter sums.
//! - [`nnls`], [`mod@fit`]: fitting each model to an environment, and fit reports.
//! - [`auto`]: the study's settings, their costs, and `model = "auto"`.
#![forbid(unsafe_code)]

pub mod ambient;
pub mod auto;
pub mod cubemap;
pub mod environment;
pub mod equirect;
pub mod fit;
pub mod irradiance;
pub mod ktx;
pub mod nnls;
pub mod pyramid;
pub mod rgbe;
pub mod sh;
pub mod window_spec;

pub use ambient::{AmbientKind, AmbientModel};
pub use environment::{Environment, EnvironmentError, Procedural};
pub use fit::{fit, FitError, FitOptions, FitReport, FitResult};
