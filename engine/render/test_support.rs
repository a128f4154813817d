//! Test hooks for the transfer paths (feature `test-support`, which `cargo test` enables
//! through the crate's dev-dependency on itself): round trips of a buffer and of an image
//! through the GPU, bit for bit.
#![forbid(unsafe_code)]

use ash::vk;

use super::readback::Readback;
use crate::vk::sync::{BufferState, ImageState};
use crate::vk::{Buffer, BufferDesc, Gpu, Image, ImageDesc, MemoryLocation, RowPitch, VkError};

/// Uploads `data` to a new host-visible buffer and reads it back through a GPU copy into a
/// second buffer.
pub fn round_trip_buffer(gpu: &Gpu, data: &[u8]) -> Result<Vec<u8>, VkError> {
    let src = Buffer::with_data(
        gpu,
        "round-trip src",
        vk::BufferUsageFlags::TRANSFER_SRC,
        data,
    )?;
    let dst = Buffer::new(
        gpu,
        &BufferDesc::new(
            "round-trip dst",
            data.len() as u64,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        ),
    )?;
    gpu.submit("buffer round trip", |rec| {
        rec.copy_buffer(&src, &dst, data.len() as u64);
        rec.barrier(
            &[],
            &[(&dst, BufferState::TransferDst, BufferState::HostRead)],
        );
        Ok(())
    })?;
    Ok(dst.read().to_vec())
}

/// Uploads RGBA32F texels (`width × height × layers`, tightly packed) to an image, copies it
/// back with a row pitch aligned to `pitch_align` bytes, and unpacks the rows.
pub fn round_trip_image(
    gpu: &Gpu,
    width: u32,
    height: u32,
    cube: bool,
    texels: &[[f32; 4]],
    pitch_align: u32,
) -> Result<Vec<[f32; 4]>, VkError> {
    let usage = vk::ImageUsageFlags::TRANSFER_SRC | vk::ImageUsageFlags::TRANSFER_DST;
    let desc = if cube {
        ImageDesc::new_cube(
            "round-trip cube",
            vk::Format::R32G32B32A32_SFLOAT,
            width,
            usage,
        )
    } else {
        ImageDesc::new_2d(
            "round-trip image",
            vk::Format::R32G32B32A32_SFLOAT,
            width,
            height,
            usage,
        )
    };
    let image = Image::new(gpu, &desc)?;
    let staging = Buffer::with_data(
        gpu,
        "round-trip up",
        vk::BufferUsageFlags::TRANSFER_SRC,
        bytemuck::cast_slice(texels),
    )?;
    let readback = Readback::with_align(gpu, "round-trip down", &image, pitch_align)?;
    gpu.submit("image round trip", |rec| {
        rec.barrier(
            &[(&image, ImageState::Undefined, ImageState::TransferDst)],
            &[],
        );
        rec.copy_buffer_to_image(&staging, &image, RowPitch { bytes: width * 16 });
        readback.record(rec, &image, ImageState::TransferDst);
        Ok(())
    })?;
    Ok(readback.texels().iter().map(|t| t.to_array()).collect())
}
