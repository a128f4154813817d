//! An energy-preserving downsampling pyramid of an environment, and the two ways irradiance is
//! computed from it: exactly (a tree walk that refines only where the horizon cuts a cell) and
//! approximately with a stated error bound (a *cut* of the pyramid, for the GPU filter).
//!
//! Cells are those of cubes of face size `R = 1, 2, 4, …, finest` (Vulkan face table,
//! [`crate::lighting::image::cubemap`]); every sample of the environment (any set: equirect pixels,
//! cube texels, procedural discs) belongs to the finest cell its direction falls in, and a cell
//! of face size `R` is the union of its four children of face size `2R`. A cell `g` stores per
//! channel `c`
//!
//! ```text
//! M_gc = Σ_k L_kc ΔΩ_k ω_k     (first moment: the sum of radiance × solid angle × direction)
//! P⁺_gc, P⁻_gc                 (Σ of the positive and of the negative L_kc ΔΩ_k)
//! ```
//!
//! which merges exactly under union (energy, i.e. `Σ L ΔΩ`, is preserved at every level), plus
//! the bounding cone of the cell (centre direction `a_g`, half-angle `r_g`, from its corners).
//!
//! **Exact irradiance** ([`Pyramid::irradiance`]): `E(n) = Σ_k L_k ΔΩ_k max(0, n·ω_k)`. For a cell
//! wholly above the horizon of `n` (`n·a ≥ sin r`) every `max` is the identity, so its samples
//! add `n·M` exactly; a cell wholly below (`n·a ≤ −sin r`) adds 0; only cells the horizon cuts
//! are refined, down to the samples of the finest cells. The result is the brute-force sum up to
//! rounding, at a cost of about the number of cells along one great circle per level plus the
//! samples of the cut finest cells (for 8 M samples: ~30 k operations per normal instead of 8 M).
//!
//! **Cut** ([`Pyramid::cut`]): a set of nodes (cells of mixed levels, or single samples) that
//! partition the samples, each evaluated as `max(0, n·M)` (sign-aware) with no refinement: the
//! GPU filter's fast path. A node whose cell lies on one side of the horizon is again exact;
//! one the horizon cuts errs by the Jensen gap of the clamped cosine, which is bounded by
//!
//! ```text
//! 0 ≤ Σ w max(0, n·ω) − max(0, n·M) ≤ ½ Σ w |n·ω − n·μ| ≤ ½ P · min(sin r, √(1 − |μ|²))
//! ```
//!
//! with `w = |L| ΔΩ`, `P = Σ w`, `μ = Σ w ω / P` (Cauchy–Schwarz with `Σ w |ω|² = P`). So at
//! every normal the cut's error in `E/π` is at most `(1/π) Σ_{nodes the horizon cuts} e_g`,
//! `e_g = ½ P_g min(sin r_g, s_g)`, [`Cut::bound_at`]. The cut starts at the level
//! [`cut_level`] picks from the output face size and splits every node with `e_g > τ`, or with
//! radiance of both signs, down to single samples where needed; `τ` is chosen so the bound is
//! at most [`CUT_TOLERANCE`] of the environment's mean radiance (per channel, measured against
//! the brute force in `tests/environment_scale.rs`).
//!
//! Files, lowest first: `build` (the cells, their moments and cones, built from the samples),
//! `cut` (the cut and the rule that keeps a cell whole), `walk` (the one tree walk behind the
//! exact and the bounded irradiance), `flat` (the cut's walk flattened for the GPU filter).
#![forbid(unsafe_code)]

mod build;
mod cut;
mod flat;
mod walk;

pub use build::{finest_size, Moments, Pyramid, MAX_FINEST};
pub use cut::{cut_level, Cut, Node, CUT_TOLERANCE};
pub use flat::{WalkNode, WalkTree};
pub use walk::{EXACT_WALK_LIMIT, WALK_RESOLUTION};
