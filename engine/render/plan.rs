//! Frame options and plans: how a frame is asked for ([`FrameOptions`]) and what it will run
//! ([`FramePlan`]: the scene's features, the fragment variant, the target format, depth).
//! Planning is pure; the renderer plans each frame once, with the convexity of the meshes
//! it already holds.
#![forbid(unsafe_code)]

use super::features::{
    choose_variant, depth_needed, FeatureSet, OutputNeeds, ShaderSelection, TargetFormat,
    VariantChoice,
};
use crate::scene::Scene;

/// How one frame is rendered: which fragment shader and which colour target.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameOptions {
    /// Specialized variant or the uber shader.
    pub selection: ShaderSelection,
    /// The colour target's format.
    pub format: TargetFormat,
}

impl FrameOptions {
    /// The specialized variant into the cheapest target that serves `needs`.
    pub fn for_outputs(needs: OutputNeeds) -> FrameOptions {
        FrameOptions {
            selection: ShaderSelection::Specialized,
            format: TargetFormat::for_outputs(needs),
        }
    }
}

impl Default for FrameOptions {
    /// Float output (what [`super::Renderer::render`] returns).
    fn default() -> Self {
        FrameOptions::for_outputs(OutputNeeds::FLOAT)
    }
}

/// What a frame will run: the scene's features, the chosen fragment variant and the target.
#[derive(Clone, Debug)]
pub struct FramePlan {
    /// What the scene's frame computes.
    pub features: FeatureSet,
    /// The fragment shader and why.
    pub variant: VariantChoice,
    /// The colour target's format.
    pub format: TargetFormat,
    /// Whether the frame uses a depth attachment (cleared, tested, never stored): not when
    /// every object is one-sided and convex and their screen bounds are disjoint, so that no
    /// pixel is covered twice; always when the caller brings a depth image.
    pub depth: bool,
}

/// The plan of `scene` under `options`; `convex(i)`: whether object `i`'s mesh is convex
/// (see `convexity::is_convex`).
pub(crate) fn plan(
    scene: &Scene,
    options: &FrameOptions,
    convex: impl Fn(usize) -> bool,
) -> FramePlan {
    // What the target can serve: a display image always, float pixels from rgba32f.
    let needs = OutputNeeds {
        display: true,
        float: options.format == TargetFormat::Rgba32F,
    };
    let features = FeatureSet::of(scene, needs);
    FramePlan {
        variant: choose_variant(&features, options.selection),
        features,
        format: options.format,
        depth: depth_needed(scene, convex),
    }
}
