//! Ambient from the scene itself: probe captures and the bake (conventions.md, "Ambient from
//! the scene"). Pure CPU code over a capture function, so the GPU renderer
//! (`render::Renderer` bakes with its own forward pass) and the CPU reference (its own raster)
//! bake the same way:
//! - [`capture`]: the six face cameras of a probe, the face frames → cube capture, and the
//!   CPU back-face count.
//! - [`mod@bake`]: the bounce loop and the reduction of each capture to the volume's model.
//! - [`search`]: [`bake()`], the entry point: a named model's bake, or for `model = "auto"`
//!   the candidates baked and graded at held-out points, the cheapest within budget kept.
//!
//! The volume itself and its interpolation live in [`crate::lighting::volume`], its files in
//! [`crate::lighting::volume_file`].
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod bake;
pub mod capture;
pub mod search;

pub use bake::{BakeError, BakeOutput};
pub use search::bake;
