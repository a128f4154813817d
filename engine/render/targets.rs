//! Offscreen render targets (colour in the format the outputs need, optional depth) and their
//! readback as display or float images.
#![forbid(unsafe_code)]

use std::cell::Cell;

use ash::vk;
use glam::Vec4;

use super::features::TargetFormat;
use super::readback::{half_srgb8_table, half_table, rgba32f_texels, Readback};
use crate::color::srgb8_to_linear;
use crate::frame::{DisplayImage, Frame};
use crate::vk::sync::ImageState;
use crate::vk::{
    texel_size, Buffer, Gpu, Image, ImageDesc, Recorder, RowPitch, VkError, IN_PLACE_USAGE,
};

/// Depth format (the reference stores depth as `f32` too).
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

impl TargetFormat {
    /// The Vulkan format.
    pub fn vk(self) -> vk::Format {
        match self {
            TargetFormat::Rgba8Srgb => vk::Format::R8G8B8A8_SRGB,
            TargetFormat::Rgba16F => vk::Format::R16G16B16A16_SFLOAT,
            TargetFormat::Rgba32F => vk::Format::R32G32B32A32_SFLOAT,
        }
    }
}

/// How the host gets the colour target's texels.
enum HostPath {
    /// The colour image itself is host-readable (a CPU device, [`crate::vk::InPlaceTarget`]):
    /// a barrier, then its own rows.
    InPlace,
    /// A copy into a host-visible buffer with a padded row pitch.
    Copy(Readback),
}

/// A colour (+ depth) target of one size and format, read back in place or through a
/// host-visible buffer.
pub struct Targets {
    /// The colour image.
    pub color: Image,
    /// The depth image, when the frame tests depth.
    pub depth: Option<Image>,
    format: TargetFormat,
    host: HostPath,
    /// The colour image's state after the last recorded command (submissions are
    /// synchronous, so it is also the state when the next recording starts).
    color_state: Cell<ImageState>,
}

impl Targets {
    /// Creates targets of `width × height` (checked against the device's limits), read in
    /// place when `in_place` and the device allows it ([`crate::vk::DeviceInfo::reads_in_place`]).
    pub fn new(
        gpu: &Gpu,
        width: u32,
        height: u32,
        format: TargetFormat,
        depth: bool,
        in_place: bool,
    ) -> Result<Targets, VkError> {
        let in_place = in_place && gpu.info().reads_in_place(format.vk(), width, height);
        let desc = ImageDesc::new_2d(
            format!("color {}", format.name()),
            format.vk(),
            width,
            height,
            IN_PLACE_USAGE,
        );
        let color = Image::new(gpu, &if in_place { desc.read_in_place() } else { desc })?;
        let depth = if depth {
            Some(Image::new(
                gpu,
                &ImageDesc::new_2d(
                    "depth",
                    DEPTH_FORMAT,
                    width,
                    height,
                    vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
                ),
            )?)
        } else {
            None
        };
        let host = if in_place {
            HostPath::InPlace
        } else {
            HostPath::Copy(Readback::new(gpu, "color readback", &color)?)
        };
        Ok(Targets {
            color,
            depth,
            format,
            host,
            color_state: Cell::new(ImageState::Undefined),
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.color.width()
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.color.height()
    }

    /// The colour format.
    pub fn format(&self) -> TargetFormat {
        self.format
    }

    /// Whether the host reads the colour image in place (no copy).
    pub fn reads_in_place(&self) -> bool {
        matches!(self.host, HostPath::InPlace)
    }

    /// Whether these targets serve a frame of this size, format and depth need.
    pub fn fits(&self, width: u32, height: u32, format: TargetFormat, depth: bool) -> bool {
        self.width() == width
            && self.height() == height
            && self.format == format
            && self.depth.is_some() == depth
    }

    /// Records the transitions into attachment states (previous contents discarded: both
    /// attachments are cleared on load).
    pub fn begin<'a>(&'a self, rec: &mut Recorder<'a>) {
        let mut images = vec![(
            &self.color,
            ImageState::Undefined,
            ImageState::ColorAttachment,
        )];
        if let Some(d) = &self.depth {
            images.push((d, ImageState::Undefined, ImageState::DepthAttachment));
        }
        rec.barrier(&images, &[]);
        self.color_state.set(ImageState::ColorAttachment);
    }

    /// Records what makes the colour target (rendered by an earlier [`Targets::begin`], in
    /// this submission or a previous one) readable by the host: a barrier when it is read in
    /// place, else the copy into the readback buffer.
    ///
    /// # Panics
    /// If nothing was rendered into the target yet (a programming error).
    pub fn record_readback<'a>(&'a self, rec: &mut Recorder<'a>) {
        let from = self.color_state.get();
        assert_ne!(from, ImageState::Undefined, "read back before rendering");
        match &self.host {
            HostPath::InPlace => {
                if from != ImageState::HostRead {
                    rec.barrier(&[(&self.color, from, ImageState::HostRead)], &[]);
                }
                self.color_state.set(ImageState::HostRead);
            }
            HostPath::Copy(readback) => {
                readback.record(rec, &self.color, from);
                self.color_state.set(ImageState::TransferSrc);
            }
        }
    }

    /// The rows of the last readback, `width × texel size` bytes each, top to bottom: the
    /// colour image's own memory or the readback buffer's (no copy either way).
    fn rows(&self) -> Box<dyn ExactSizeIterator<Item = &[u8]> + '_> {
        match &self.host {
            HostPath::InPlace => Box::new(
                self.color
                    .host_rows()
                    .expect("an in-place target is host-readable"),
            ),
            HostPath::Copy(readback) => Box::new(readback.rows()),
        }
    }

    /// Records the copy of the colour image (rendered before, as for
    /// [`Targets::record_readback`]) into `buffer` from byte `offset` on, rows tightly
    /// packed, for the GPU to read later (a later barrier makes it visible).
    ///
    /// # Panics
    /// If nothing was rendered into the target yet, or `buffer` is too small.
    pub fn record_copy<'a>(&'a self, rec: &mut Recorder<'a>, buffer: &'a Buffer, offset: u64) {
        let from = self.color_state.get();
        assert_ne!(from, ImageState::Undefined, "copy before rendering");
        if from != ImageState::TransferSrc {
            rec.barrier(&[(&self.color, from, ImageState::TransferSrc)], &[]);
        }
        let pitch = RowPitch::aligned(&self.color, texel_size(self.color.desc().format));
        rec.copy_image_to_buffer_at(&self.color, buffer, offset, pitch);
        self.color_state.set(ImageState::TransferSrc);
    }

    /// The linear float frame read back by the last submission that recorded
    /// [`Targets::record_readback`] (alpha = coverage). An 8-bit target is decoded from
    /// sRGB, so it holds only the display range [0, 1] at 8-bit precision.
    pub fn frame(&self) -> Frame {
        let _t = crate::timings::phase("readback");
        let (width, height) = (self.width(), self.height());
        let pixels = match self.format {
            TargetFormat::Rgba32F => rgba32f_texels(self.rows()),
            TargetFormat::Rgba16F => {
                let table = half_table();
                self.rows()
                    .flat_map(|row| {
                        row.chunks_exact(8).map(|t| {
                            let h: [u16; 4] = bytemuck::pod_read_unaligned(t);
                            Vec4::from_array(h.map(|v| table[v as usize]))
                        })
                    })
                    .collect()
            }
            TargetFormat::Rgba8Srgb => self
                .rows()
                .flat_map(|row| {
                    row.chunks_exact(4).map(|t| {
                        Vec4::new(
                            srgb8_to_linear(t[0]),
                            srgb8_to_linear(t[1]),
                            srgb8_to_linear(t[2]),
                            t[3] as f32 / 255.0,
                        )
                    })
                })
                .collect(),
        };
        Frame {
            width,
            height,
            pixels,
        }
    }

    /// The display image (clamped, sRGB, 8-bit RGB) of the last readback, in one pass over the
    /// mapped buffer: an 8-bit target's own bytes less alpha; a half-float target through a
    /// table of every half's display code.
    pub fn display_image(&self) -> DisplayImage {
        let _t = crate::timings::phase("readback");
        let (width, height) = (self.width(), self.height());
        match self.format {
            TargetFormat::Rgba8Srgb => {
                let mut rgb = Vec::with_capacity(width as usize * height as usize * 3);
                for row in self.rows() {
                    for t in row.chunks_exact(4) {
                        rgb.extend_from_slice(&t[..3]);
                    }
                }
                DisplayImage { width, height, rgb }
            }
            TargetFormat::Rgba16F => {
                let rows: Vec<&[u8]> = self.rows().collect();
                let mut rgb = vec![0u8; width as usize * height as usize * 3];
                encode_half_rows(&rows, &mut rgb);
                DisplayImage { width, height, rgb }
            }
            TargetFormat::Rgba32F => DisplayImage::from_frame(&self.frame()),
        }
    }
}

/// Display codes (sRGB, 8-bit RGB, alpha dropped) of RGBA16F `rows` into `rgb` (3 bytes a
/// texel, rows back to back), through the table of every half's code. A 1080p frame is split
/// into row bands over the cores (~2 M texels: 17 ms on one thread of the 2-core machine).
fn encode_half_rows(rows: &[&[u8]], rgb: &mut [u8]) {
    let Some(first) = rows.first() else {
        return;
    };
    let row_out = first.len() / 8 * 3;
    debug_assert_eq!(rgb.len(), rows.len() * row_out);
    let table = half_srgb8_table();
    let band = |rows: &[&[u8]], out: &mut [u8]| {
        for (row, out) in rows.iter().zip(out.chunks_exact_mut(row_out)) {
            for (t, o) in row.chunks_exact(8).zip(out.chunks_exact_mut(3)) {
                o[0] = table[u16::from_le_bytes([t[0], t[1]]) as usize];
                o[1] = table[u16::from_le_bytes([t[2], t[3]]) as usize];
                o[2] = table[u16::from_le_bytes([t[4], t[5]]) as usize];
            }
        }
    };
    // Threads pay off from about 256 K texels (a thread costs ~20 µs to start).
    let threads = if rows.len() * row_out < 3 << 18 {
        1
    } else {
        std::thread::available_parallelism().map_or(1, |n| n.get().min(8))
    };
    if threads <= 1 || row_out == 0 {
        band(rows, rgb);
        return;
    }
    let per = rows.len().div_ceil(threads);
    std::thread::scope(|scope| {
        for (rows, out) in rows.chunks(per).zip(rgb.chunks_mut(per * row_out)) {
            scope.spawn(move || band(rows, out));
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::readback::half_table;

    #[test]
    fn half_rows_encode_to_each_halfs_display_code_on_one_thread_and_on_several() {
        // Every 16-bit pattern appears (NaN, ±Inf, negatives, subnormals), in frames below
        // and above the threading threshold, with rows longer than the texels (a pitch).
        for (width, height) in [(3usize, 2usize), (1024, 300), (1000, 301)] {
            let pitch = width * 8 + 24;
            let mut bytes = vec![0u8; pitch * height];
            let mut k: u32 = 7;
            for r in 0..height {
                for t in bytes[r * pitch..r * pitch + width * 8].chunks_exact_mut(2) {
                    k = k.wrapping_mul(2_654_435_761).wrapping_add(40_503);
                    t.copy_from_slice(&((k >> 16) as u16).to_le_bytes());
                }
            }
            let rows: Vec<&[u8]> = (0..height)
                .map(|r| &bytes[r * pitch..r * pitch + width * 8])
                .collect();
            let mut rgb = vec![0u8; width * height * 3];
            encode_half_rows(&rows, &mut rgb);
            let table = half_table();
            for (i, px) in rgb.chunks_exact(3).enumerate() {
                let (r, x) = (i / width, i % width);
                for (c, &got) in px.iter().enumerate() {
                    let at = r * pitch + x * 8 + 2 * c;
                    let h = u16::from_le_bytes([bytes[at], bytes[at + 1]]);
                    let want = crate::color::encode_srgb8(table[h as usize]);
                    assert_eq!(got, want, "{width}x{height} texel {i} channel {c}");
                }
            }
        }
        // No rows: nothing to do.
        encode_half_rows(&[], &mut []);
    }
}
