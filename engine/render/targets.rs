//! Offscreen render targets (colour in the format the outputs need, optional depth) and their
//! readback as display or float images.
#![forbid(unsafe_code)]

use std::cell::Cell;

use ash::vk;
use glam::Vec4;

use super::features::TargetFormat;
use super::readback::{half_srgb8_table, half_table, Readback};
use crate::color::srgb8_to_linear;
use crate::frame::{DisplayImage, Frame};
use crate::vk::sync::ImageState;
use crate::vk::{texel_size, Buffer, Gpu, Image, ImageDesc, Recorder, RowPitch, VkError};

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

/// A colour (+ depth) target of one size and format with its host-visible readback buffer.
pub struct Targets {
    /// The colour image.
    pub color: Image,
    /// The depth image, when the frame tests depth.
    pub depth: Option<Image>,
    format: TargetFormat,
    readback: Readback,
    /// The colour image's state after the last recorded command (submissions are
    /// synchronous, so it is also the state when the next recording starts).
    color_state: Cell<ImageState>,
}

impl Targets {
    /// Creates targets of `width × height` (checked against the device's limits).
    pub fn new(
        gpu: &Gpu,
        width: u32,
        height: u32,
        format: TargetFormat,
        depth: bool,
    ) -> Result<Targets, VkError> {
        let color = Image::new(
            gpu,
            &ImageDesc::new_2d(
                format!("color {}", format.name()),
                format.vk(),
                width,
                height,
                vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
            ),
        )?;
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
        let readback = Readback::new(gpu, "color readback", &color)?;
        Ok(Targets {
            color,
            depth,
            format,
            readback,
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

    /// Records the copy of the colour target (rendered by an earlier [`Targets::begin`], in
    /// this submission or a previous one) into the readback buffer.
    ///
    /// # Panics
    /// If nothing was rendered into the target yet (a programming error).
    pub fn record_readback<'a>(&'a self, rec: &mut Recorder<'a>) {
        let from = self.color_state.get();
        assert_ne!(from, ImageState::Undefined, "read back before rendering");
        self.readback.record(rec, &self.color, from);
        self.color_state.set(ImageState::TransferSrc);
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
            TargetFormat::Rgba32F => self.readback.texels(),
            TargetFormat::Rgba16F => {
                let table = half_table();
                self.readback
                    .rows()
                    .flat_map(|row| {
                        row.chunks_exact(8).map(|t| {
                            let h: [u16; 4] = bytemuck::pod_read_unaligned(t);
                            Vec4::from_array(h.map(|v| table[v as usize]))
                        })
                    })
                    .collect()
            }
            TargetFormat::Rgba8Srgb => self
                .readback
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
                for row in self.readback.rows() {
                    for t in row.chunks_exact(4) {
                        rgb.extend_from_slice(&t[..3]);
                    }
                }
                DisplayImage { width, height, rgb }
            }
            TargetFormat::Rgba16F => {
                let table = half_srgb8_table();
                let mut rgb = Vec::with_capacity(width as usize * height as usize * 3);
                for row in self.readback.rows() {
                    for t in row.chunks_exact(8) {
                        for c in 0..3 {
                            let h = u16::from_le_bytes([t[2 * c], t[2 * c + 1]]);
                            rgb.push(table[h as usize]);
                        }
                    }
                }
                DisplayImage { width, height, rgb }
            }
            TargetFormat::Rgba32F => DisplayImage::from_frame(&self.frame()),
        }
    }
}
