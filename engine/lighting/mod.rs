//! Ambient lighting: the models, environments, SH projection, cubemap filtering and fitting.
//! Pure CPU code: no `ash`, no `unsafe`.
#![forbid(unsafe_code)]

pub mod ambient;
pub mod cubemap;

pub use ambient::{AmbientKind, AmbientModel};
