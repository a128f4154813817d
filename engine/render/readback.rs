//! Reading images back to the host through a buffer with a padded row pitch.
#![forbid(unsafe_code)]

use ash::vk;
use glam::Vec4;

use crate::vk::sync::{BufferState, ImageState};
use crate::vk::{
    texel_size, Buffer, BufferDesc, Gpu, Image, MemoryLocation, Recorder, RowPitch, VkError,
};

/// Row alignment of readback buffers (bytes): a real pitch, so every reader must honour it.
pub const READBACK_ROW_ALIGN: u32 = 256;

/// A host-visible buffer sized for every layer of one image, rows
/// [`READBACK_ROW_ALIGN`]-aligned, layers one after the other.
pub struct Readback {
    buffer: Buffer,
    pitch: RowPitch,
    width: u32,
    rows: u32,
    texel: u32,
}

impl Readback {
    /// A readback buffer for `image` (any colour format, any layer count).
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
            texel: texel_size(image.desc().format),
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

    /// The RGBA32F texels read by the last submission that recorded [`Readback::record`],
    /// rows unpadded, layer after layer.
    ///
    /// # Panics
    /// If the image was not RGBA32F.
    pub fn texels(&self) -> Vec<Vec4> {
        assert_eq!(self.texel, 16, "texels() reads RGBA32F images");
        rgba32f_texels(self.rows())
    }

    /// The rows read by the last submission, each `width × texel size` bytes straight from
    /// the mapped buffer (no copy), layer after layer.
    pub fn rows(&self) -> impl ExactSizeIterator<Item = &[u8]> + '_ {
        let bytes = self.buffer.read();
        let (pitch, tight) = (
            self.pitch.bytes as usize,
            (self.width * self.texel) as usize,
        );
        (0..self.rows as usize).map(move |r| &bytes[r * pitch..r * pitch + tight])
    }
}

/// The RGBA32F texels of `rows` (each its texels only, no padding), row after row (pure).
pub fn rgba32f_texels<'a>(rows: impl IntoIterator<Item = &'a [u8]>) -> Vec<Vec4> {
    rows.into_iter()
        .flat_map(|row| {
            row.chunks_exact(16)
                .map(|t| Vec4::from_array(bytemuck::pod_read_unaligned::<[f32; 4]>(t)))
        })
        .collect()
}

/// The value of an IEEE 754 binary16 bit pattern (exact: every half is an `f32`).
pub fn half_to_f32(h: u16) -> f32 {
    let sign = if h & 0x8000 != 0 { -1.0f32 } else { 1.0 };
    let exponent = ((h >> 10) & 0x1f) as i32;
    let mantissa = (h & 0x3ff) as f32;
    match exponent {
        0 => sign * mantissa * (2.0f32).powi(-24),
        31 if mantissa == 0.0 => sign * f32::INFINITY,
        31 => f32::NAN,
        e => sign * (1.0 + mantissa / 1024.0) * (2.0f32).powi(e - 15),
    }
}

/// The largest finite half float: what an RGBA16F frame holds at most.
pub const HALF_MAX: f32 = 65504.0;

/// [`half_to_f32`] of every bit pattern, built once (256 KiB): readback converts 8 M halves
/// per 1080p frame. ±Inf saturate at ±[`HALF_MAX`]: a driver may turn a value past the
/// format's range into Inf on write (lavapipe saturates it itself), and no Inf leaves a
/// half-float frame.
pub fn half_table() -> &'static [f32] {
    static TABLE: std::sync::OnceLock<Vec<f32>> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        (0..=u16::MAX)
            .map(|h| {
                let v = half_to_f32(h);
                if v.is_infinite() {
                    v.signum() * HALF_MAX
                } else {
                    v
                }
            })
            .collect()
    })
}

/// The display code (`encode_srgb8`: clamp, sRGB, 8-bit) of every half-float bit pattern,
/// built once (64 KiB): an RGBA16F target becomes a PNG in one table lookup per channel.
pub fn half_srgb8_table() -> &'static [u8] {
    static TABLE: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        half_table()
            .iter()
            .map(|&v| crate::color::encode_srgb8(v))
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halves_decode_to_their_published_values() {
        assert_eq!(half_to_f32(0x3c00), 1.0);
        assert_eq!(half_to_f32(0xc000), -2.0);
        assert_eq!(half_to_f32(0x7bff), 65504.0);
        assert_eq!(half_to_f32(0x0001), 2.0f32.powi(-24));
        assert_eq!(half_to_f32(0x3555), 0.333_251_95);
        assert_eq!(half_to_f32(0x7c00), f32::INFINITY);
        assert!(half_to_f32(0x7e00).is_nan());
        assert_eq!(half_to_f32(0x8000), 0.0);
    }

    #[test]
    fn the_frame_table_saturates_infinities_and_keeps_every_other_value() {
        let t = half_table();
        assert_eq!(t[0x7c00], HALF_MAX);
        assert_eq!(t[0xfc00], -HALF_MAX);
        assert!(t[0x7e00].is_nan());
        for h in (0..=u16::MAX).filter(|&h| h & 0x7fff != 0x7c00 && h & 0x7c00 != 0x7c00) {
            assert_eq!(
                t[h as usize].to_bits(),
                half_to_f32(h).to_bits(),
                "{h:#06x}"
            );
        }
    }

    #[test]
    fn rgba32f_rows_decode_to_their_texels_in_order() {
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
        // The rows as `Readback::rows` cuts them: 32 bytes of texels every 48.
        let texels = rgba32f_texels(bytes.chunks_exact(48).map(|r| &r[..32]));
        assert_eq!(texels.len(), 6);
        assert_eq!(texels[3], Vec4::new(110.0, 111.0, 112.0, 113.0));
        assert_eq!(texels[4], Vec4::new(200.0, 201.0, 202.0, 203.0));
    }
}
