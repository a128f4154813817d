//! The renderer's error type.
#![forbid(unsafe_code)]

use crate::scene::MAX_LIGHTS;
use crate::vk::VkError;

/// A failure while rendering.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(transparent)]
    /// A failure of the Vulkan layer.
    Vk(#[from] VkError),
    #[error("scene has {0} lights; at most {MAX_LIGHTS} are supported")]
    /// More lights than the uniform block holds.
    TooManyLights(usize),
    #[error("object \"{object}\": index {index} out of range for {vertices} vertices")]
    /// A mesh index past its vertices.
    BadIndex {
        /// The object's name.
        object: String,
        /// The bad index.
        index: u32,
        /// The mesh's vertex count.
        vertices: usize,
    },
    #[error("{0}")]
    /// Something the renderer cannot draw, said in the message.
    Unsupported(String),
    #[error("no frame has been read back yet")]
    /// A frame was asked for before any was read back.
    NothingRead,
    #[error("probe bake: {0}")]
    /// Baking a probe volume failed.
    Bake(Box<crate::probes::BakeError<RenderError>>),
    #[error("render target: {0}")]
    /// The caller's render target is unusable (format, layers, extent), said in the message.
    Target(String),
}
