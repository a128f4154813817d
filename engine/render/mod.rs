//! Rendering on the GPU: layouts shared with the shaders, feature analysis, passes and the
//! renderer.
#![warn(missing_docs)]

mod explain;
pub mod features;
pub mod gpu_layout;
pub mod irradiance;
pub mod probe;
pub mod probe_env;
pub mod readback;
pub mod renderer;
pub mod shaders;
pub mod targets;

/// The GLSL of ambit's ambient models, standalone (no bindings, no includes): paste it into
/// a shader of your own after `#define AMBIENT_PARAMS <a vec4[9] holding what
/// [`gpu_layout::pack_ambient`] returns>` (and optionally `AMBIENT_CUBE`, a `samplerCube`), then
/// call `ambient_radiance(model, n)`. The file documents the layout of every model's parameters.
///
/// ```
/// use ambit::lighting::AmbientModel;
/// use ambit::render::gpu_layout::pack_ambient;
/// use glam::Vec3;
///
/// let sky = AmbientModel::Hemispheric {
///     sky: Vec3::new(0.3, 0.4, 0.6),
///     ground: Vec3::new(0.1, 0.1, 0.1),
///     direction: Vec3::Y,
/// };
/// // What a uniform block `uint model; vec4 p[9];` receives.
/// let (kind, p) = pack_ambient(&sky);
/// assert_eq!(kind as u32, 2); // AMBIENT_HEMISPHERIC in ambient.glsl
/// assert_eq!(p[0], [0.3, 0.4, 0.6, 0.0]); // sky, then ground, then the direction
/// assert!(ambit::render::AMBIENT_GLSL.contains("vec3 ambient_radiance(uint model, vec3 n)"));
/// ```
pub const AMBIENT_GLSL: &str = include_str!("../../shaders/include/ambient.glsl");

pub use features::{FeatureSet, OutputNeeds, ShaderSelection, TargetFormat, VariantChoice};
pub use renderer::{
    FrameOptions, FramePlan, PassTimes, RenderError, RenderTarget, Renderer, TargetImage,
};
