//! Sample 1, embedding: a host program creates its own Vulkan instance and device with
//! plain `ash` (`samples/host`), hands them to ambit (`Gpu::from_raw`), records ambit's
//! forward pass into its own command buffer and its own image (`Renderer::record`), copies
//! the image into its own buffer, and checks the pixels against ambit's CPU reference
//! renderer. Three frames are recorded into three command buffers submitted together: no
//! wait between frames; the first with ambit's own depth image, the last two with the
//! host's (the last frame is the one checked). Exits non-zero when a check fails or the validation layer (the
//! host's own messenger) reports anything.
//!
//! `AMBIT_VALIDATION=require cargo run --example embed -- [WIDTH HEIGHT]`

// The host, relative to this file: the example's own module, or this sample's when
// tests/samples.rs includes the file.
#[path = "host/mod.rs"]
mod host;

use ambit::compare::{compare, Tolerance};
use ambit::frame::Frame;
use ambit::reference::{render as reference_render, ReferenceOptions};
use ambit::render::{RenderTarget, Renderer, TargetImage};
use ambit::vk::raw as vk;
use ambit::vk::{ExternalCommandBuffer, ExternalImage, Gpu};
use anyhow::ensure;

use self::host::Host;

/// Renders the default scene at `width × height` through the host's device; returns the
/// frame read back from the host's image.
pub fn run(width: u32, height: u32) -> anyhow::Result<Frame> {
    let host = Host::new()?;
    let format = vk::Format::R32G32B32A32_SFLOAT;
    let color = host.image(
        width,
        height,
        format,
        vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
    )?;
    let depth_format = vk::Format::D32_SFLOAT;
    let depth = host.image(
        width,
        height,
        depth_format,
        vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
    )?;
    let readback = host.buffer(
        width as u64 * height as u64 * 16,
        vk::BufferUsageFlags::TRANSFER_DST,
    )?;
    let mut scene = ambit::scene::default_scene();
    scene.width = width;
    scene.height = height;
    {
        let gpu = Gpu::from_raw(host.raw_gpu())?;
        ensure!(!gpu.owns_device(), "ambit must not own the host's device");
        let mut renderer = Renderer::new(&gpu)?;
        // Uploads and pipelines now, so the frame loop below never waits.
        renderer.prepare(&scene)?;
        // SAFETY: the host's image and view, alive until after the submission completes.
        let image =
            unsafe { ExternalImage::new_2d(color.image, color.view, format, width, height) };
        // SAFETY: as above, the host's depth image and view.
        let depth_image =
            unsafe { ExternalImage::new_2d(depth.image, depth.view, depth_format, width, height) };
        let mut cbs = Vec::new();
        for frame in 0..3 {
            let cb = host.begin()?;
            // SAFETY: a primary command buffer of the host's device and queue family, in the
            // recording state; it completes (submit_and_wait) before the renderer is dropped.
            let mut cmd = unsafe { ExternalCommandBuffer::new(cb) };
            // Frame 0 starts from UNDEFINED; every frame leaves the image ready for the copy.
            let from = if frame == 0 {
                vk::ImageLayout::UNDEFINED
            } else {
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL
            };
            // Frame 0 lets ambit bring its own depth image; frames 1 and 2 use the host's
            // (first from UNDEFINED, then from the layout frame 1 left it in).
            let depth_from = if frame == 1 {
                vk::ImageLayout::UNDEFINED
            } else {
                vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL
            };
            let target = RenderTarget {
                color: TargetImage::new(&image, from, vk::ImageLayout::TRANSFER_SRC_OPTIMAL)?,
                depth: (frame > 0)
                    .then(|| {
                        TargetImage::new(
                            &depth_image,
                            depth_from,
                            vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
                        )
                    })
                    .transpose()?,
            };
            renderer.record(&scene, &mut cmd, &target)?;
            host.record_copy_to_buffer(cb, &color, 16, &readback);
            cbs.push(cb);
        }
        host.submit_and_wait(&cbs)?;
        // ambit's objects go; the host's device stays.
    }
    let texels: &[[f32; 4]] = bytemuck::cast_slice(readback.bytes());
    let frame = Frame {
        width,
        height,
        pixels: texels.iter().map(|t| glam::Vec4::from_array(*t)).collect(),
    };
    let reference = reference_render(&scene, &ReferenceOptions::default())?;
    let report = compare(
        &frame,
        &reference.frame,
        &Tolerance::default(),
        Some(&reference.edge_mask),
    )?;
    print!("{report}");
    ensure!(
        report.passed,
        "the embedded frame differs from the CPU reference"
    );
    host.destroy_image(color);
    host.destroy_image(depth);
    host.destroy_buffer(readback);
    host.finish()?;
    Ok(frame)
}

#[allow(dead_code)]
fn main() -> anyhow::Result<()> {
    env_logger::init();
    let args: Vec<u32> = std::env::args()
        .skip(1)
        .map(|a| a.parse())
        .collect::<Result<_, _>>()?;
    let (w, h) = match args[..] {
        [w, h] => (w, h),
        _ => (160, 120),
    };
    run(w, h)?;
    println!("embed: {w}x{h} frame matches the CPU reference; no validation message");
    Ok(())
}
