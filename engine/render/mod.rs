//! Rendering on the GPU: layouts shared with the shaders, passes and the renderer.

pub mod gpu_layout;
pub mod renderer;
pub mod shaders;
pub mod targets;

pub use renderer::{PassTimes, RenderError, Renderer, ShaderSelection};
pub mod irradiance;
pub mod probe;
pub mod readback;
