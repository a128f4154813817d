//! The Vulkan layer: the only module with `unsafe` code.
//!
//! Every raw `ash` call lives here, behind safe types that own their Vulkan objects:
//! [`Gpu`] (instance, device, queue, allocator), [`Buffer`], [`Image`], [`Sampler`],
//! [`Program`] (pipeline + layouts), [`DescriptorSet`], [`TimestampPool`], and the
//! [`Recorder`] that records one submission.
//!
//! Invariants that make the safe API sound:
//! - Every submission is waited for before [`Gpu::submit`] returns, so no GPU work is in flight
//!   when a resource is dropped; a [`Recorder`] borrows what it records, so nothing it uses can
//!   be dropped before its submission completes. Recordings into a caller's command buffer
//!   ([`Gpu::record_into`]) move that duty to the caller, who vouched for it when wrapping
//!   the buffer ([`ExternalCommandBuffer::new`] is `unsafe`), and who alone can declare such
//!   recordings complete ([`Gpu::recordings_completed`], `unsafe` too). Owners that replace
//!   or evict resources while recordings may be in flight keep them until
//!   [`Gpu::is_complete`] says the GPU is past their [`UsePoint`] (module `timeline`).
//! - A [`Gpu`] made by [`Gpu::from_raw`] wraps the caller's instance and device and never
//!   destroys them; one made by [`Gpu::new`] owns and destroys its own.
//! - Every resource holds an `Arc` of the device core, which is destroyed last: its `Drop`
//!   waits idle, frees the command pool, drops the allocator, destroys the device, the
//!   debug messenger and the instance, in that order.
#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

mod calibrate;
mod command;
mod descriptor;
mod device;
mod error;
mod external;
mod host_allocator;
mod instance;
mod pipeline;
mod query;
mod resources;
pub mod shader;
pub mod spirv_cost;
pub mod spirv_spec;
pub mod sync;
mod timeline;

pub use ash::vk as raw;
pub use command::{Attachment, Recorder, RowPitch};
pub use descriptor::{DescriptorSet, DescriptorWrite};
pub use device::{
    frame_too_large, DeviceInfo, DeviceType, EnabledFeatures, Gpu, GpuOptions, InPlaceTarget,
    LiveObjects, MemoryUsage, ObjectCounts, RawGpu, IN_PLACE_USAGE, REQUIRED_API_VERSION,
    REQUIRED_FEATURES,
};
pub use error::VkError;
pub use external::{ExternalCommandBuffer, ExternalImage, ExternalState};
pub use host_allocator::retain_freed_host_memory;
pub use instance::{ValidationLog, ValidationMode};
pub use pipeline::{GraphicsDesc, Program, VertexLayout};
pub use query::{Anchor, TimestampPlacement, TimestampPool};
pub use resources::{
    texel_size, Buffer, BufferDesc, Image, ImageDesc, ImageKind, MemoryLocation, Sampler,
};
pub use timeline::UsePoint;
