//! Handles that belong to the caller: a command buffer ambit records into, and images (with
//! a view) ambit renders or filters into. ambit never creates, frees or destroys them.
//!
//! Constructing one is `unsafe`: the caller vouches for the handles (see each `# Safety`);
//! everything recorded through them afterwards is checked by ambit where it can (formats,
//! extents, declared layouts) and by the validation layer otherwise.

use ash::vk;

use super::error::VkError;
use super::resources::aspect_of;
use super::sync::layout_access;

/// A primary command buffer of the caller, in the recording state, that ambit records into.
#[derive(Debug)]
pub struct ExternalCommandBuffer {
    pub(crate) raw: vk::CommandBuffer,
}

impl ExternalCommandBuffer {
    /// Wraps the caller's command buffer.
    ///
    /// # Safety
    /// `raw` must be a primary command buffer allocated from the device the [`super::Gpu`] it
    /// is used with wraps, from a pool of the queue family that `Gpu` was given, in the
    /// recording state whenever ambit records into it, and not recorded into by another thread
    /// at the same time. Everything ambit records refers to ambit's own objects (pipelines,
    /// buffers, images of the renderer and the scene's meshes): the command buffer must have
    /// completed execution (or been reset) before those are dropped. ambit drops them when
    /// their owner (e.g. the `Renderer`) is dropped, or earlier only once the caller has
    /// declared the recording complete with [`super::Gpu::recordings_completed`].
    pub unsafe fn new(raw: vk::CommandBuffer) -> ExternalCommandBuffer {
        ExternalCommandBuffer { raw }
    }

    /// The wrapped handle.
    pub fn raw(&self) -> vk::CommandBuffer {
        self.raw
    }
}

/// One of the caller's images with a view ambit may use: a 2D colour or depth attachment, or
/// a cube (six layers) written through a 2D-array storage view.
#[derive(Clone, Copy, Debug)]
pub struct ExternalImage {
    pub(crate) raw: vk::Image,
    pub(crate) view: vk::ImageView,
    format: vk::Format,
    extent: vk::Extent2D,
    layers: u32,
}

impl ExternalImage {
    /// A 2D image (one layer, one mip level used: level 0) and a 2D view of it.
    ///
    /// # Safety
    /// `image` and `view` must be live objects of the device the image is used with, `view` a
    /// `TYPE_2D` view of mip level 0, layer 0 of `image` with `format`; `image` must be
    /// `width × height` with the usage each use needs (`COLOR_ATTACHMENT` or
    /// `DEPTH_STENCIL_ATTACHMENT`), and both must outlive the execution of every command
    /// buffer ambit records them into.
    pub unsafe fn new_2d(
        image: vk::Image,
        view: vk::ImageView,
        format: vk::Format,
        width: u32,
        height: u32,
    ) -> ExternalImage {
        ExternalImage {
            raw: image,
            view,
            format,
            extent: vk::Extent2D { width, height },
            layers: 1,
        }
    }

    /// A cube-compatible image of six `size × size` layers (`+X, −X, +Y, −Y, +Z, −Z`) and a
    /// `TYPE_2D_ARRAY` view of all six, for storage writes.
    ///
    /// # Safety
    /// As [`ExternalImage::new_2d`], with `view` a `TYPE_2D_ARRAY` view of the six layers of
    /// mip level 0 and `image` created with `STORAGE` usage.
    pub unsafe fn new_cube(
        image: vk::Image,
        array_view: vk::ImageView,
        format: vk::Format,
        size: u32,
    ) -> ExternalImage {
        ExternalImage {
            raw: image,
            view: array_view,
            format,
            extent: vk::Extent2D {
                width: size,
                height: size,
            },
            layers: 6,
        }
    }

    /// The image's format.
    pub fn format(&self) -> vk::Format {
        self.format
    }

    /// Width and height in texels.
    pub fn extent(&self) -> vk::Extent2D {
        self.extent
    }

    /// Array layers (1, or 6 for a cube).
    pub fn layers(&self) -> u32 {
        self.layers
    }

    pub(crate) fn range(&self) -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange::default()
            .aspect_mask(aspect_of(self.format))
            .base_mip_level(0)
            .level_count(1)
            .base_array_layer(0)
            .layer_count(self.layers)
    }
}

/// A layout of a caller's image with the stages and accesses that use it there: what a
/// barrier into or out of ambit's work synchronises with ([`layout_access`] documents the
/// table). Build one with [`ExternalState::layout`], or spell it out with
/// [`ExternalState::custom`] for a use the table does not cover.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ExternalState {
    /// The image layout.
    pub layout: vk::ImageLayout,
    /// Stages that use (or last used) the image in this layout.
    pub stages: vk::PipelineStageFlags2,
    /// Their accesses.
    pub access: vk::AccessFlags2,
}

impl ExternalState {
    /// The state of `layout` per [`layout_access`]; an error names a layout it does not know.
    pub fn layout(layout: vk::ImageLayout) -> Result<ExternalState, VkError> {
        let (stages, access) = layout_access(layout).ok_or(VkError::UnsupportedLayout {
            layout: format!("{layout:?}"),
        })?;
        Ok(ExternalState {
            layout,
            stages,
            access,
        })
    }

    /// A state with explicit stages and accesses.
    pub fn custom(
        layout: vk::ImageLayout,
        stages: vk::PipelineStageFlags2,
        access: vk::AccessFlags2,
    ) -> ExternalState {
        ExternalState {
            layout,
            stages,
            access,
        }
    }

    /// The barrier from `self` to `to` (pure; the recorder fills in the image and range).
    pub fn barrier_to(&self, to: &ExternalState) -> vk::ImageMemoryBarrier2<'static> {
        vk::ImageMemoryBarrier2::default()
            .src_stage_mask(self.stages)
            .src_access_mask(self.access)
            .dst_stage_mask(to.stages)
            .dst_access_mask(to.access)
            .old_layout(self.layout)
            .new_layout(to.layout)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
    }
}

impl From<super::sync::ImageState> for ExternalState {
    /// ambit's own state tables, for a barrier between a caller's state and one of ambit's.
    fn from(s: super::sync::ImageState) -> ExternalState {
        let (stages, access, layout) = super::sync::image_access(s);
        ExternalState {
            layout,
            stages,
            access,
        }
    }
}
