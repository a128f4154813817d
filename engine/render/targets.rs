//! Offscreen render targets and their readback.
#![forbid(unsafe_code)]

use ash::vk;
use glam::Vec4;

use crate::frame::Frame;
use crate::vk::sync::{BufferState, ImageState};
use crate::vk::{Buffer, BufferDesc, Gpu, Image, ImageDesc, MemoryLocation, Recorder, VkError};

/// Colour format of the HDR target: 32-bit float so the comparison with the f64 reference is
/// limited by shading, not storage.
pub const COLOR_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
/// Depth format.
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;
/// Row alignment of readback buffers (bytes): a real pitch, so readback must honour it.
pub const READBACK_ROW_ALIGN: u32 = 256;

/// A colour + depth target of one size with its host-visible readback buffer.
pub struct Targets {
    pub color: Image,
    pub depth: Image,
    readback: Buffer,
    pitch: crate::vk::RowPitch,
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
        let pitch = crate::vk::RowPitch::aligned(&color, READBACK_ROW_ALIGN);
        let readback = Buffer::new(
            gpu,
            &BufferDesc::new(
                "hdr readback",
                pitch.bytes as u64 * height as u64,
                vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuToCpu,
            ),
        )?;
        Ok(Targets {
            color,
            depth,
            readback,
            pitch,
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
        rec.barrier(
            &[(
                &self.color,
                ImageState::ColorAttachment,
                ImageState::TransferSrc,
            )],
            &[],
        );
        rec.copy_image_to_buffer(&self.color, &self.readback, self.pitch);
        rec.barrier(
            &[],
            &[(
                &self.readback,
                BufferState::TransferDst,
                BufferState::HostRead,
            )],
        );
    }

    /// The frame read back by the last submission that recorded [`Targets::record_readback`].
    pub fn frame(&self) -> Frame {
        read_rgba32f(
            self.readback.read(),
            self.width(),
            self.height(),
            self.pitch.bytes,
        )
    }
}

/// Unpacks RGBA32F rows `pitch` bytes apart (pure).
pub fn read_rgba32f(bytes: &[u8], width: u32, height: u32, pitch: u32) -> Frame {
    let mut pixels = Vec::with_capacity(width as usize * height as usize);
    for row in 0..height as usize {
        let start = row * pitch as usize;
        let line = &bytes[start..start + width as usize * 16];
        pixels.extend(line.chunks_exact(16).map(|t| {
            let c: [f32; 4] = bytemuck::pod_read_unaligned(t);
            Vec4::from_array(c)
        }));
    }
    Frame {
        width,
        height,
        pixels,
    }
}
