//! The study's **settings** (a model with its options: `sh9_cmgen`, `cubemap_16`, ...), their
//! costs, and `model = "auto"`: the cheapest setting whose relative RMSE against the exact
//! `E/π` is within a budget.
//!
//! Cost is either **measured** (a `study.json` written by `ambit study` on this device: the
//! median GPU time of the forward pass at 1920×1080) or **static**: the weighted SPIR-V
//! instruction count of the model's term in the specialized fragment shader
//! ([`MODEL_STATIC_COST`], baked by `build.rs` with `vk::spirv_cost`). Candidates whose cost
//! cannot be told apart from the cheapest's (measured: 95% intervals overlap; static: equal,
//! as every cubemap face size has the same shader) are ranked by bytes, then error.
//!
//! Files, lowest first: `setting` (the settings, their names, bytes, static costs and fits),
//! `costs` (where costs come from: [`CostTable`]), `choose` (the choice itself: [`choose`]),
//! `volume` (`auto` with `[ambient.probes]`: the cheapest probe volume within the budget at
//! held-out points, [`choose_volume`]; the captures are the bake's, `crate::probes::search`).
#![forbid(unsafe_code)]

mod choose;
mod costs;
mod setting;
mod volume;

pub use choose::{choose, AutoChoice, AutoError, Candidate};
pub use costs::{CostTable, CostsError, Measured};
pub use setting::{
    Setting, UnknownSetting, CUBE_TEXEL_BYTES, MODEL_STATIC_COST, VOLUME_STATIC_COST,
};
pub use volume::{
    choose_volume, counts_ladder, held_out_error, held_out_points, volume_bytes,
    volume_static_cost, HeldOut, VolumeCandidate, VolumeChoice, MAX_HELD_PER_AXIS, VOLUME_MODELS,
};
