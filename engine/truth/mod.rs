//! The truth for the ambient term (conventions.md, "Ambient from the scene"): the indirect
//! diffuse light `E_ind(x, n)/π` a point receives from the scene itself, estimated on the CPU
//! by tracing rays against the scene's triangles, and the frame that shows it in place of
//! `l_A(x)·m_A` (`ambit render --truth`). It is what probe volumes and global models are
//! graded against (`ambit study --probes`).
//!
//! - [`bvh`]: the world-space triangles in a BVH (`obvhs`), with the rasterizer's face rules.
//! - [`trace`]: the estimator at one point (stratified cosine-weighted directions, paths of
//!   the scene's bounce count, radiance at each vertex from the reference's shading
//!   equation), its random numbers and what escaping rays see ([`Sky`]).
//! - [`frame`]: the whole frame on the reference's raster, its standard errors.
//!
//! Layering: below `render/` and the CLI; above `scene/`, `lighting/` and `reference/`
//! (whose raster and shading it reuses, so `--truth` and `--reference` differ only in the
//! ambient term). No GPU.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod bvh;
pub mod frame;
pub mod trace;

pub use frame::{render, TruthFrame};
pub use trace::Sky;

use crate::reference::{ReferenceError, ReferenceOptions};
use crate::scene::{Ambient, Scene};

/// The default samples per pixel of `ambit render --truth`.
pub const DEFAULT_SAMPLES: u32 = 256;

/// How the truth is estimated.
#[derive(Clone, Debug, PartialEq)]
pub struct TruthOptions {
    /// Samples (paths) per pixel, ≥ 1; a square number gives a jittered grid.
    pub samples: u32,
    /// Seed of every pixel's random stream.
    pub seed: u64,
    /// Bounces, ≥ 1 (1: the surfaces a ray meets carry direct light and emission only).
    pub bounces: u32,
    /// What rays that escape see.
    pub sky: Sky,
    /// The raster that finds each pixel's surface (the reference's).
    pub reference: ReferenceOptions,
}

impl TruthOptions {
    /// The options for `scene`: its probes' bounce count ([`bounces_of`]), what its probes
    /// see where nothing is hit as the sky (the environment cube of `[ambient.probes]`, else
    /// the background), `samples` per pixel, seed 0.
    pub fn for_scene(scene: &Scene, samples: u32) -> TruthOptions {
        let sky = match &scene.ambient {
            Ambient::Bake(b) => b.environment.clone().map(Sky::Cubemap),
            _ => None,
        };
        TruthOptions {
            samples,
            seed: 0,
            bounces: bounces_of(scene),
            sky: sky.unwrap_or(Sky::Color(scene.background.as_dvec3())),
            reference: ReferenceOptions::default(),
        }
    }
}

/// The bounce count of `scene`'s probe volume still to bake; 1 for every other ambient.
pub fn bounces_of(scene: &Scene) -> u32 {
    match &scene.ambient {
        Ambient::Bake(b) => b.bounces,
        _ => 1,
    }
}

/// Why the truth cannot be rendered.
#[derive(Debug, thiserror::Error)]
pub enum TruthError {
    /// The raster failed (the framebuffer or a mesh).
    #[error(transparent)]
    Reference(#[from] ReferenceError),
    /// `samples = 0`.
    #[error("the truth needs at least one sample per pixel (--samples 0)")]
    NoSamples,
    /// `bounces = 0`.
    #[error("the truth needs at least one bounce")]
    NoBounces,
}
