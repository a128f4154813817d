//! The caller's render target for [`super::Renderer::record`]: its images with their states
//! before and after ambit's commands, and the checks of formats, layers and extents (pure)
//! that run before anything is recorded.
#![forbid(unsafe_code)]

use ash::vk;

use super::error::RenderError;
use super::features::TargetFormat;
use crate::vk::{ExternalImage, ExternalState};

/// One of the caller's images for [`super::Renderer::record`], with the state it is in when
/// the recorded commands start and the state to leave it in.
#[derive(Clone, Copy, Debug)]
pub struct TargetImage<'t> {
    /// The image and its view.
    pub image: &'t ExternalImage,
    /// Its state before ambit's commands (what the caller's earlier work left).
    pub from: ExternalState,
    /// The state ambit's commands leave it in (what the caller's later work expects).
    pub to: ExternalState,
}

impl<'t> TargetImage<'t> {
    /// An image going from layout `from` to layout `to`, with the stages and accesses of
    /// [`crate::vk::sync::layout_access`]; an error names a layout the table lacks.
    pub fn new(
        image: &'t ExternalImage,
        from: vk::ImageLayout,
        to: vk::ImageLayout,
    ) -> Result<TargetImage<'t>, RenderError> {
        Ok(TargetImage {
            image,
            from: ExternalState::layout(from)?,
            to: ExternalState::layout(to)?,
        })
    }
}

/// The caller's colour image and optional depth image for [`super::Renderer::record`].
///
/// Colour: `R8G8B8A8_SRGB`, `B8G8R8A8_SRGB`, `R16G16B16A16_SFLOAT` or `R32G32B32A32_SFLOAT`,
/// with `COLOR_ATTACHMENT` usage; cleared to the scene's background (alpha 0), then drawn.
/// Depth (optional): `D32_SFLOAT`, `D16_UNORM` or `X8_D24_UNORM_PACK32`, the colour's extent,
/// `DEPTH_STENCIL_ATTACHMENT` usage; cleared to 1 and tested `LESS`; its contents afterwards
/// are undefined (not stored). Without one, ambit uses a depth image of its own when the
/// scene needs depth testing.
#[derive(Clone, Copy, Debug)]
pub struct RenderTarget<'t> {
    /// The colour attachment.
    pub color: TargetImage<'t>,
    /// The depth attachment, if the caller brings one.
    pub depth: Option<TargetImage<'t>>,
}

const COLOR_FORMATS: [vk::Format; 4] = [
    vk::Format::R8G8B8A8_SRGB,
    vk::Format::B8G8R8A8_SRGB,
    vk::Format::R16G16B16A16_SFLOAT,
    vk::Format::R32G32B32A32_SFLOAT,
];

const DEPTH_FORMATS: [vk::Format; 3] = [
    vk::Format::D32_SFLOAT,
    vk::Format::D16_UNORM,
    vk::Format::X8_D24_UNORM_PACK32,
];

impl RenderTarget<'_> {
    /// Checks formats and extents (pure); the target format the frame plan reports.
    pub(crate) fn check(&self) -> Result<TargetFormat, RenderError> {
        let color = self.color.image;
        let format = match color.format() {
            vk::Format::R32G32B32A32_SFLOAT => TargetFormat::Rgba32F,
            vk::Format::R16G16B16A16_SFLOAT => TargetFormat::Rgba16F,
            f if COLOR_FORMATS.contains(&f) => TargetFormat::Rgba8Srgb,
            f => {
                return Err(RenderError::Target(format!(
                    "colour format {f:?} is not supported (use one of {COLOR_FORMATS:?})"
                )))
            }
        };
        if color.layers() != 1 {
            return Err(RenderError::Target(
                "the colour image must be a 2D image (one layer)".into(),
            ));
        }
        if let Some(d) = &self.depth {
            if !DEPTH_FORMATS.contains(&d.image.format()) {
                return Err(RenderError::Target(format!(
                    "depth format {:?} is not supported (use one of {DEPTH_FORMATS:?})",
                    d.image.format()
                )));
            }
            if d.image.extent() != color.extent() {
                return Err(RenderError::Target(format!(
                    "depth extent {:?} differs from the colour extent {:?}",
                    d.image.extent(),
                    color.extent()
                )));
            }
        }
        Ok(format)
    }

    /// The colour image's extent in pixels.
    pub(crate) fn extent(&self) -> (u32, u32) {
        let e = self.color.image.extent();
        (e.width, e.height)
    }
}
