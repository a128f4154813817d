//! Reading RGBA32F images back to the host through a buffer with a padded row pitch.
#![forbid(unsafe_code)]

use ash::vk;
use glam::Vec4;

use crate::vk::sync::{BufferState, ImageState};
use crate::vk::{Buffer, BufferDesc, Gpu, Image, MemoryLocation, Recorder, RowPitch, VkError};

/// Row alignment of readback buffers (bytes): a real pitch, so every reader must honour it.
pub const READBACK_ROW_ALIGN: u32 = 256;

/// A host-visible buffer sized for every layer of one RGBA32F image, rows
/// [`READBACK_ROW_ALIGN`]-aligned, layers one after the other.
pub struct Readback {
    buffer: Buffer,
    pitch: RowPitch,
    width: u32,
    rows: u32,
}

impl Readback {
    /// A readback buffer for `image` (RGBA32F, any layer count).
    pub fn new(gpu: &Gpu, name: &str, image: &Image) -> Result<Readback, VkError> {
        Self::with_align(gpu, name, image, READBACK_ROW_ALIGN)
    }

    /// As [`Readback::new`] with another row alignment (a multiple of 16 bytes).
    pub fn with_align(
        gpu: &Gpu,
        name: &str,
        image: &Image,
        align: u32,
    ) -> Result<Readback, VkError> {
        let pitch = RowPitch::aligned(image, align);
        let rows = image.height() * image.desc().layers();
        let buffer = Buffer::new(
            gpu,
            &BufferDesc::new(
                name,
                pitch.bytes as u64 * rows as u64,
                vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuToCpu,
            ),
        )?;
        Ok(Readback {
            buffer,
            pitch,
            width: image.width(),
            rows,
        })
    }

    /// Records the copy of `image` from state `from` (left in `TransferSrc`) and makes it
    /// visible to the host.
    pub fn record<'a>(&'a self, rec: &mut Recorder<'a>, image: &'a Image, from: ImageState) {
        if from != ImageState::TransferSrc {
            rec.barrier(&[(image, from, ImageState::TransferSrc)], &[]);
        }
        rec.copy_image_to_buffer(image, &self.buffer, self.pitch);
        rec.barrier(
            &[],
            &[(
                &self.buffer,
                BufferState::TransferDst,
                BufferState::HostRead,
            )],
        );
    }

    /// The texels read by the last submission that recorded [`Readback::record`], rows
    /// unpadded, layer after layer.
    pub fn texels(&self) -> Vec<Vec4> {
        unpack_rgba32f(self.buffer.read(), self.width, self.rows, self.pitch.bytes)
    }
}

/// Unpacks `rows` rows of `width` RGBA32F texels stored `pitch` bytes apart (pure).
pub fn unpack_rgba32f(bytes: &[u8], width: u32, rows: u32, pitch: u32) -> Vec<Vec4> {
    let mut out = Vec::with_capacity(width as usize * rows as usize);
    for row in 0..rows as usize {
        let start = row * pitch as usize;
        let line = &bytes[start..start + width as usize * 16];
        out.extend(
            line.chunks_exact(16)
                .map(|t| Vec4::from_array(bytemuck::pod_read_unaligned::<[f32; 4]>(t))),
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unpacking_skips_the_row_padding() {
        // 2 texels per row, rows 48 bytes apart (16 bytes of padding filled with 9s).
        let mut bytes = Vec::new();
        for row in 0..3 {
            for t in 0..2 {
                for c in 0..4 {
                    bytes.extend_from_slice(&((row * 100 + t * 10 + c) as f32).to_le_bytes());
                }
            }
            bytes.extend_from_slice(&[9u8; 16]);
        }
        let texels = unpack_rgba32f(&bytes, 2, 3, 48);
        assert_eq!(texels.len(), 6);
        assert_eq!(texels[3], Vec4::new(110.0, 111.0, 112.0, 113.0));
        assert_eq!(texels[4], Vec4::new(200.0, 201.0, 202.0, 203.0));
    }
}
