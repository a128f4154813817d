//! Resource states and the pure table that turns a transition between two of them into a
//! synchronization2 barrier. No `ALL_COMMANDS`: each state names the stages that touch it.

use ash::vk;

/// What an image is used for between two barriers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ImageState {
    /// Contents undefined (freshly created, or about to be fully overwritten).
    Undefined,
    TransferDst,
    TransferSrc,
    ColorAttachment,
    DepthAttachment,
    /// Sampled by fragment or compute shaders.
    ShaderRead,
    /// Written (and read) as a storage image by compute shaders.
    ComputeWrite,
}

/// What a buffer is used for between two barriers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BufferState {
    /// Written by the host before submission (made visible by the submission itself).
    HostWrite,
    TransferSrc,
    TransferDst,
    /// Read by the host after the submission.
    HostRead,
    ComputeWrite,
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
    fn no_state_uses_all_commands() {
        for s in [
            ImageState::Undefined,
            ImageState::TransferDst,
            ImageState::TransferSrc,
            ImageState::ColorAttachment,
            ImageState::DepthAttachment,
            ImageState::ShaderRead,
            ImageState::ComputeWrite,
        ] {
            assert!(!image_access(s)
                .0
                .contains(vk::PipelineStageFlags2::ALL_COMMANDS));
        }
    }
}
