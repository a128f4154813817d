//! Rendering on the GPU: layouts shared with the shaders, feature analysis, passes and the
//! renderer.

pub mod features;
pub mod gpu_layout;
pub mod irradiance;
pub mod probe;
pub mod readback;
pub mod renderer;
pub mod shaders;
pub mod targets;

pub use features::{FeatureSet, OutputNeeds, ShaderSelection, TargetFormat, VariantChoice};
pub use renderer::{FrameOptions, FramePlan, PassTimes, RenderError, Renderer};
