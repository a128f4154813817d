//! Rendering on the GPU: layouts shared with the shaders, feature analysis, passes and the
//! renderer.
//!
//! Where things live (one public path per item: the types most callers touch are re-exported
//! here from private modules; function families stay in their public modules):
//!
//! | at `ambit::render` | from (private) | job |
//! |---|---|---|
//! | [`Renderer`], [`PassTimes`], [`ResourceStats`] | `renderer` | the conductor: prepare, plan, record, read back, evict |
//! | [`FrameOptions`], [`FramePlan`] | `plan` | how a frame is asked for, what it will run (computed once a frame) |
//! | [`FeatureSet`], [`VariantChoice`], [`OutputNeeds`], [`ShaderSelection`], [`TargetFormat`] | `features` | what a scene calls for and the fragment variant that simulates only that (pure) |
//! | [`RenderTarget`], [`TargetImage`] | `render_target` | the caller's images for [`Renderer::record`] and their checks |
//! | [`CacheLimits`], [`upload_cubemap`] | `resident` | the GPU-resident scene: meshes and cubes, uploaded on first need, evicted |
//! | [`RenderError`] | `error` | the renderer's errors |
//! | [`SPECIALIZED_PIPELINES`] | `forward` | the forward pass (`new` once, `prepare` + `record` per frame; pipelines per variant, and per ambient for the specialized ones) |
//! | — | `convexity` | whether a mesh is convex (depth elision), through a tree of bounding balls |
//! | — | `deletion` | deferred deletion: retired objects kept until the GPU is past their last use |
//!
//! Public modules: [`gpu_layout`] (the layouts the shaders mirror, [`gpu_layout::pack_ambient`]),
//! [`irradiance`] (the irradiance-filter pass), [`probe`] (the ambient probe pass),
//! [`pass_timer`] (GPU pass times of the compute passes for the trace),
//! [`probe_reduce`] (the GPU bake's reduction of probe captures to their moments),
//! [`readback`] (image readback and half-float tables), [`shaders`] (the compiled modules),
//! [`targets`] (the renderer's offscreen targets), and, with the `test-support` feature,
//! `test_support` (round trips through the GPU for the Vulkan layer's tests).
#![warn(missing_docs)]

mod convexity;
mod deletion;
mod error;
mod explain;
mod features;
pub mod filter_bench;
mod forward;
pub mod gpu_layout;
pub mod irradiance;
pub mod pass_timer;
mod plan;
pub mod probe;
pub mod probe_env;
pub mod probe_reduce;
pub mod readback;
mod render_target;
mod renderer;
mod resident;
pub mod shaders;
pub mod targets;
#[cfg(feature = "test-support")]
pub mod test_support;
mod volume;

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

pub use error::RenderError;
pub use features::{
    FeatureSet, OutputNeeds, ShaderSelection, TargetFormat, UnknownName, VariantChoice,
};
pub use forward::{BAKED_MATERIALS, SPECIALIZED_PIPELINES};
pub use plan::{FrameOptions, FramePlan};
pub use render_target::{RenderTarget, TargetImage};
pub use renderer::{PassTimes, Renderer, ResourceStats};
pub use resident::{upload_cubemap, CacheLimits};
