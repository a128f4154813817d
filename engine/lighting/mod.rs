//! Ambient lighting: the models, environments, SH projection, cubemap filtering and fitting.
//! Pure CPU code: no `ash`, no `unsafe`.
//!
//! # Map
//! At this root, the types most callers touch: [`AmbientModel`] and [`AmbientKind`] (with the
//! scene file's names and keys, [`SIX_DIRECTION_KEYS`], [`SH_KEYS`]), [`Environment`] (with its
//! [`Sample`]s) and [`Procedural`] environments. Function families stay in their modules:
//! - [`util`]: the parallel map and the Fibonacci sphere everything above shares.
//! - [`image`]: cubemaps and equirects, their mappings and sampling; conversions between them
//!   in [`image::resample`].
//! - [`io`]: loading environment images from files ([`io::load`]), the KTX and RGBE decoders.
//! - [`sh`]: real SH l ≤ 2, projection, windows, the lecture's coefficients.
//! - [`window_spec`]: a window choice as users write it (fixed, or cmgen's for the environment).
//! - [`pyramid`]: the environment's energy-preserving downsampling pyramid, its exact and
//!   bounded walks, and the bounded-error cut the GPU filter sums.
//! - [`irradiance`]: exact `E/π` and the irradiance cubemap filter (CPU reference).
//! - [`mod@fit`]: fitting each model to an environment ([`fit::nnls`] for six-direction), and
//!   fit reports.
//! - [`volume`]: probe grids and volumes, `l_A(x, n)` interpolated trilinearly;
//!   [`volume_file`]: their files (ambit's own, and Bevy's KTX 2 layout).
//! - [`auto`]: the study's settings, their costs, and `model = "auto"`.
//!
//! # Layers
//! Dependencies run one way: a file imports only files of a lower layer (never one of its
//! own layer or above), so there is no import circle. The list below is the rule itself:
//! the `layers` unit test reads it and checks every `crate::lighting::…` and `super::…` path
//! of every file against it (a `mod.rs` of a folder only declares and re-exports its files and
//! counts as the highest of them). Lowest first:
//!
//! - layer 0: `util`
//! - layer 1: `image/cubemap`, `image/equirect`, `io/rgbe`
//! - layer 2: `image/resample`, `io/ktx`
//! - layer 3: `environment`, `io/error`
//! - layer 4: `io/load`, `procedural`, `sh`, `pyramid/build`
//! - layer 5: `pyramid/cut`, `window_spec`
//! - layer 6: `pyramid/walk`, `pyramid/flat`
//! - layer 7: `irradiance`
//! - layer 8: `model`, `fit/nnls`
//! - layer 9: `fit/models`, `volume`
//! - layer 10: `fit/report`, `fit/moments`, `volume_file`
//! - layer 11: `auto/setting`
//! - layer 12: `auto/costs`
//! - layer 13: `auto/choose`
//! - layer 14: `auto/volume`
//!
//! Outside `lighting`, files here use only [`crate::color`], [`crate::timings`] and
//! [`crate::stats`].
#![forbid(unsafe_code)]

pub mod auto;
mod environment;
pub mod fit;
pub mod image;
pub mod io;
pub mod irradiance;
mod model;
mod procedural;
pub mod pyramid;
pub mod sh;
pub mod util;
pub mod volume;
pub mod volume_file;
pub mod window_spec;

pub use environment::{Environment, Sample, SampleIter};
pub use model::{AmbientKind, AmbientModel, UnknownAmbientKind, SH_KEYS, SIX_DIRECTION_KEYS};
pub use procedural::Procedural;
pub use volume::{ProbeGrid, ProbeVolume};

// Last: the layer check (and module_cycles.py) read a file only up to its first `cfg(test)`.
#[cfg(test)]
mod layers;
