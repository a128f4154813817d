//! Resource states and the pure table that turns a transition between two of them into a
//! synchronization2 barrier. No `ALL_COMMANDS`: each state names the stages that touch it.

use ash::vk;

/// What an image is used for between two barriers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ImageState {
    /// Contents undefined (freshly created, or about to be fully overwritten).
    Undefined,
    /// Written by a copy (`TRANSFER_DST_OPTIMAL`).
    TransferDst,
    /// Read by a copy (`TRANSFER_SRC_OPTIMAL`).
    TransferSrc,
    /// Rendered to as the colour attachment.
    ColorAttachment,
    /// Tested and written as the depth attachment.
    DepthAttachment,
    /// Sampled by fragment or compute shaders.
    ShaderRead,
    /// Written (and read) as a storage image by compute shaders.
    ComputeWrite,
    /// Read by the host after the submission, in place (a linearly tiled, host-visible image:
    /// `GENERAL`, the layout host access needs).
    HostRead,
}

/// What a buffer is used for between two barriers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BufferState {
    /// Written by the host before submission (made visible by the submission itself).
    HostWrite,
    /// Read by a copy.
    TransferSrc,
    /// Written by a copy or `vkCmdUpdateBuffer`.
    TransferDst,
    /// Read by the host after the submission.
    HostRead,
    /// Written (and read) by compute shaders.
    ComputeWrite,
    /// Read by vertex, fragment or compute shaders (uniform or storage).
    ShaderRead,
}

/// `(stages, access, layout)` of an image state.
pub fn image_access(
    state: ImageState,
) -> (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout) {
    use vk::{AccessFlags2 as A, ImageLayout as L, PipelineStageFlags2 as S};
    match state {
        ImageState::Undefined => (S::NONE, A::NONE, L::UNDEFINED),
        ImageState::TransferDst => (
            S::COPY | S::CLEAR,
            A::TRANSFER_WRITE,
            L::TRANSFER_DST_OPTIMAL,
        ),
        ImageState::TransferSrc => (S::COPY, A::TRANSFER_READ, L::TRANSFER_SRC_OPTIMAL),
        ImageState::ColorAttachment => (
            S::COLOR_ATTACHMENT_OUTPUT,
            A::COLOR_ATTACHMENT_READ | A::COLOR_ATTACHMENT_WRITE,
            L::COLOR_ATTACHMENT_OPTIMAL,
        ),
        ImageState::DepthAttachment => (
            S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS,
            A::DEPTH_STENCIL_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_WRITE,
            L::DEPTH_ATTACHMENT_OPTIMAL,
        ),
        ImageState::ShaderRead => (
            S::FRAGMENT_SHADER | S::COMPUTE_SHADER,
            A::SHADER_SAMPLED_READ,
            L::SHADER_READ_ONLY_OPTIMAL,
        ),
        ImageState::ComputeWrite => (
            S::COMPUTE_SHADER,
            A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE,
            L::GENERAL,
        ),
        ImageState::HostRead => (S::HOST, A::HOST_READ, L::GENERAL),
    }
}

/// `(stages, access)` of a buffer state.
pub fn buffer_access(state: BufferState) -> (vk::PipelineStageFlags2, vk::AccessFlags2) {
    use vk::{AccessFlags2 as A, PipelineStageFlags2 as S};
    match state {
        BufferState::HostWrite => (S::HOST, A::HOST_WRITE),
        BufferState::TransferSrc => (S::COPY, A::TRANSFER_READ),
        BufferState::TransferDst => (S::COPY, A::TRANSFER_WRITE),
        BufferState::HostRead => (S::HOST, A::HOST_READ),
        BufferState::ComputeWrite => (
            S::COMPUTE_SHADER,
            A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE,
        ),
        BufferState::ShaderRead => (
            S::VERTEX_SHADER | S::FRAGMENT_SHADER | S::COMPUTE_SHADER,
            A::SHADER_STORAGE_READ | A::UNIFORM_READ,
        ),
    }
}

/// The barrier for an image transition (pure; the image handle and range are filled in by
/// the recorder).
pub fn image_barrier(from: ImageState, to: ImageState) -> vk::ImageMemoryBarrier2<'static> {
    let (src_stage, src_access, old_layout) = image_access(from);
    let (dst_stage, dst_access, new_layout) = image_access(to);
    vk::ImageMemoryBarrier2::default()
        .src_stage_mask(src_stage)
        .src_access_mask(src_access)
        .dst_stage_mask(dst_stage)
        .dst_access_mask(dst_access)
        .old_layout(old_layout)
        .new_layout(new_layout)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
}

/// The barrier for a buffer transition (pure, handle filled in by the recorder).
pub fn buffer_barrier(from: BufferState, to: BufferState) -> vk::BufferMemoryBarrier2<'static> {
    let (src_stage, src_access) = buffer_access(from);
    let (dst_stage, dst_access) = buffer_access(to);
    vk::BufferMemoryBarrier2::default()
        .src_stage_mask(src_stage)
        .src_access_mask(src_access)
        .dst_stage_mask(dst_stage)
        .dst_access_mask(dst_access)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .offset(0)
        .size(vk::WHOLE_SIZE)
}

/// The state a recording has left each image in, checked against what the recording declares
/// (pure: images are keyed by an id, the recorder maps handles to ids).
#[derive(Clone, Debug, Default)]
pub struct StateTracker {
    states: Vec<(u64, ImageState)>,
}

/// A declared `from` state that disagrees with the tracked one.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StateMismatch {
    /// The state the barrier declared.
    pub declared: ImageState,
    /// The state the image is actually in.
    pub actual: ImageState,
}

impl StateTracker {
    /// The image's state: the one this recording left it in, else `committed` (its state when
    /// the recording began).
    pub fn current(&self, id: u64, committed: ImageState) -> ImageState {
        self.states
            .iter()
            .find(|(i, _)| *i == id)
            .map_or(committed, |(_, s)| *s)
    }

    /// Records a transition `from → to`. `from = Undefined` is always accepted (it discards
    /// the contents, whatever the state); any other `from` must be the current state.
    pub fn transition(
        &mut self,
        id: u64,
        committed: ImageState,
        from: ImageState,
        to: ImageState,
    ) -> Result<(), StateMismatch> {
        let actual = self.current(id, committed);
        if from != ImageState::Undefined && from != actual {
            return Err(StateMismatch {
                declared: from,
                actual,
            });
        }
        match self.states.iter_mut().find(|(i, _)| *i == id) {
            Some(entry) => entry.1 = to,
            None => self.states.push((id, to)),
        }
        Ok(())
    }

    /// Every image touched by the recording with its final state.
    pub fn finals(&self) -> &[(u64, ImageState)] {
        &self.states
    }
}

/// An image state as a byte (for the atomic each image keeps).
pub(crate) fn state_to_u8(s: ImageState) -> u8 {
    ALL_IMAGE_STATES
        .iter()
        .position(|x| *x == s)
        .expect("every state is listed") as u8
}

/// The inverse of [`state_to_u8`].
pub(crate) fn state_from_u8(v: u8) -> ImageState {
    ALL_IMAGE_STATES
        .get(v as usize)
        .copied()
        .unwrap_or(ImageState::Undefined)
}

/// Every image state, in a fixed order.
pub const ALL_IMAGE_STATES: [ImageState; 8] = [
    ImageState::Undefined,
    ImageState::TransferDst,
    ImageState::TransferSrc,
    ImageState::ColorAttachment,
    ImageState::DepthAttachment,
    ImageState::ShaderRead,
    ImageState::ComputeWrite,
    ImageState::HostRead,
];

/// The stages and accesses Vulkan associates with a layout a caller declares for its own
/// image (pure). `None` for layouts ambit does not know how to synchronise with.
///
/// | layout | stages | access |
/// |---|---|---|
/// | `UNDEFINED` | none | none (contents discarded) |
/// | `COLOR_ATTACHMENT_OPTIMAL` | colour attachment output | colour attachment read + write |
/// | `DEPTH_ATTACHMENT_OPTIMAL`, `DEPTH_STENCIL_ATTACHMENT_OPTIMAL` | early + late fragment tests | depth-stencil read + write |
/// | `SHADER_READ_ONLY_OPTIMAL`, `READ_ONLY_OPTIMAL` | fragment + compute shader | sampled read |
/// | `TRANSFER_SRC_OPTIMAL` | copy + blit | transfer read |
/// | `TRANSFER_DST_OPTIMAL` | copy + blit + clear | transfer write |
/// | `GENERAL` | compute shader | storage read + write |
/// | `PRESENT_SRC_KHR` | none | none (the presentation engine waits on a semaphore) |
pub fn layout_access(
    layout: vk::ImageLayout,
) -> Option<(vk::PipelineStageFlags2, vk::AccessFlags2)> {
    use vk::{AccessFlags2 as A, ImageLayout as L, PipelineStageFlags2 as S};
    Some(match layout {
        L::UNDEFINED | L::PRESENT_SRC_KHR => (S::NONE, A::NONE),
        L::COLOR_ATTACHMENT_OPTIMAL => (
            S::COLOR_ATTACHMENT_OUTPUT,
            A::COLOR_ATTACHMENT_READ | A::COLOR_ATTACHMENT_WRITE,
        ),
        L::DEPTH_ATTACHMENT_OPTIMAL | L::DEPTH_STENCIL_ATTACHMENT_OPTIMAL => (
            S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS,
            A::DEPTH_STENCIL_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_WRITE,
        ),
        L::SHADER_READ_ONLY_OPTIMAL | L::READ_ONLY_OPTIMAL => (
            S::FRAGMENT_SHADER | S::COMPUTE_SHADER,
            A::SHADER_SAMPLED_READ,
        ),
        L::TRANSFER_SRC_OPTIMAL => (S::COPY | S::BLIT, A::TRANSFER_READ),
        L::TRANSFER_DST_OPTIMAL => (S::COPY | S::BLIT | S::CLEAR, A::TRANSFER_WRITE),
        L::GENERAL => (
            S::COMPUTE_SHADER,
            A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE,
        ),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attachment_to_copy_source_waits_for_attachment_writes() {
        let b = image_barrier(ImageState::ColorAttachment, ImageState::TransferSrc);
        assert_eq!(b.old_layout, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
        assert_eq!(b.new_layout, vk::ImageLayout::TRANSFER_SRC_OPTIMAL);
        assert!(b
            .src_access_mask
            .contains(vk::AccessFlags2::COLOR_ATTACHMENT_WRITE));
        assert!(b
            .src_stage_mask
            .contains(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT));
        assert_eq!(b.dst_access_mask, vk::AccessFlags2::TRANSFER_READ);
    }

    #[test]
    fn the_tracker_catches_a_wrong_declared_state() {
        let mut t = StateTracker::default();
        let committed = ImageState::ShaderRead;
        assert_eq!(
            t.transition(
                7,
                committed,
                ImageState::TransferDst,
                ImageState::TransferSrc
            ),
            Err(StateMismatch {
                declared: ImageState::TransferDst,
                actual: ImageState::ShaderRead
            })
        );
        t.transition(
            7,
            committed,
            ImageState::ShaderRead,
            ImageState::TransferSrc,
        )
        .unwrap();
        assert_eq!(t.current(7, committed), ImageState::TransferSrc);
        // Undefined discards whatever the image holds.
        t.transition(
            7,
            committed,
            ImageState::Undefined,
            ImageState::ColorAttachment,
        )
        .unwrap();
        assert_eq!(t.finals(), &[(7, ImageState::ColorAttachment)]);
        assert_eq!(
            t.current(8, ImageState::DepthAttachment),
            ImageState::DepthAttachment
        );
        for s in ALL_IMAGE_STATES {
            assert_eq!(state_from_u8(state_to_u8(s)), s);
        }
    }

    #[test]
    fn caller_layouts_map_to_their_stages() {
        let (stage, access) = layout_access(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL).unwrap();
        assert!(stage.contains(vk::PipelineStageFlags2::FRAGMENT_SHADER));
        assert_eq!(access, vk::AccessFlags2::SHADER_SAMPLED_READ);
        assert_eq!(
            layout_access(vk::ImageLayout::UNDEFINED),
            Some((vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE))
        );
        assert_eq!(layout_access(vk::ImageLayout::PREINITIALIZED), None);
    }

    #[test]
    fn no_state_uses_all_commands() {
        // The host reads a linear image in GENERAL, the one layout host access allows besides
        // PREINITIALIZED (Vulkan spec, "Image Layouts").
        assert_eq!(
            image_access(ImageState::HostRead),
            (
                vk::PipelineStageFlags2::HOST,
                vk::AccessFlags2::HOST_READ,
                vk::ImageLayout::GENERAL
            )
        );
        for s in ALL_IMAGE_STATES {
            assert!(!image_access(s)
                .0
                .contains(vk::PipelineStageFlags2::ALL_COMMANDS));
        }
    }
}
