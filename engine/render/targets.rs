//! Offscreen render targets and their readback.
#![forbid(unsafe_code)]

use ash::vk;

use super::readback::Readback;
use crate::frame::Frame;
use crate::vk::sync::ImageState;
use crate::vk::{Gpu, Image, ImageDesc, Recorder, VkError};

/// Colour format of the HDR target: 32-bit float so the comparison with the f64 reference is
/// limited by shading, not storage.
pub const COLOR_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
/// Depth format.
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

/// A colour + depth target of one size with its host-visible readback buffer.
pub struct Targets {
    pub color: Image,
    pub depth: Image,
    readback: Readback,
}

impl Targets {
    /// Creates targets of `width × height` (checked against the device's limits).
    pub fn new(gpu: &Gpu, width: u32, height: u32) -> Result<Targets, VkError> {
        let color = Image::new(
            gpu,
            &ImageDesc::new_2d(
                "hdr color",
                COLOR_FORMAT,
                width,
                height,
                vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
            ),
        )?;
        let depth = Image::new(
            gpu,
            &ImageDesc::new_2d(
                "depth",
                DEPTH_FORMAT,
                width,
                height,
                vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
            ),
        )?;
        let readback = Readback::new(gpu, "hdr readback", &color)?;
        Ok(Targets {
            color,
            depth,
            readback,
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

    /// Records the transitions into attachment states (contents discarded).
    pub fn begin<'a>(&'a self, rec: &mut Recorder<'a>) {
        rec.barrier(
            &[
                (
                    &self.color,
                    ImageState::Undefined,
                    ImageState::ColorAttachment,
                ),
                (
                    &self.depth,
                    ImageState::Undefined,
                    ImageState::DepthAttachment,
                ),
            ],
            &[],
        );
    }

    /// Records the copy of the colour target into the readback buffer.
    pub fn record_readback<'a>(&'a self, rec: &mut Recorder<'a>) {
        self.readback
            .record(rec, &self.color, ImageState::ColorAttachment);
    }

    /// The frame read back by the last submission that recorded [`Targets::record_readback`].
    pub fn frame(&self) -> Frame {
        Frame {
            width: self.width(),
            height: self.height(),
            pixels: self.readback.texels(),
        }
    }
}
