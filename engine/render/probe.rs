//! The ambient probe pass: `l_A(n)` of an ambient model over every direction of an
//! equirectangular image, evaluated by the same shader code as the forward pass
//! (`shaders/ambient_probe.comp` includes `ambient.glsl` through `ambient_bindings.glsl`).
#![forbid(unsafe_code)]

use ash::vk;
use bytemuck::{Pod, Zeroable};

use super::gpu_layout::{pack_ambient, FrameUniforms, PackedAmbient};
use super::pass_timer::PassTimer;
use super::readback::Readback;
use super::resident::upload_cubemap;
use super::shaders;
use crate::frame::Frame;
use crate::lighting::image::cubemap::Cubemap;
use crate::lighting::{AmbientKind, AmbientModel};
use crate::vk::sync::ImageState;
use crate::vk::{
    Buffer, DescriptorSet, DescriptorWrite, Gpu, Image, ImageDesc, Program, Sampler, VkError,
};

/// Push constants of the probe (mirrors `ProbePush` in ambient_probe.comp).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct ProbePush {
    /// Output width in texels.
    pub width: u32,
    /// Output height in texels.
    pub height: u32,
}

/// The compiled probe pass.
pub struct AmbientProbe {
    program: Program,
    sampler: Sampler,
}

impl AmbientProbe {
    /// Builds the compute pipeline.
    pub fn new(gpu: &Gpu) -> Result<AmbientProbe, VkError> {
        Ok(AmbientProbe {
            program: Program::compute(
                gpu,
                "ambient probe",
                shaders::module("ambient_probe.comp", "default"),
            )?,
            sampler: Sampler::linear_clamp(gpu, "probe sampler")?,
        })
    }

    /// Renders `model` into a `width × width/2` equirect frame (a cubemap model's CPU map is
    /// uploaded and sampled).
    pub fn render(&self, gpu: &Gpu, model: &AmbientModel, width: u32) -> Result<Frame, VkError> {
        let cube = match model {
            AmbientModel::Cubemap(map) => upload_cubemap(gpu, "probe cube", map)?,
            _ => upload_cubemap(
                gpu,
                "probe empty cube",
                &Cubemap::filled(1, glam::Vec3::ZERO),
            )?,
        };
        self.run(gpu, pack_ambient(model), &cube, width)
    }

    /// Renders the cubemap model with an irradiance cube that already lives on the GPU
    /// (e.g. from [`super::irradiance::IrradianceFilter`]; in `ShaderRead`).
    pub fn render_cube(&self, gpu: &Gpu, cube: &Image, width: u32) -> Result<Frame, VkError> {
        self.run(gpu, (AmbientKind::Cubemap, [[0.0; 4]; 9]), cube, width)
    }

    fn run(
        &self,
        gpu: &Gpu,
        ambient: PackedAmbient,
        cube: &Image,
        width: u32,
    ) -> Result<Frame, VkError> {
        let height = (width / 2).max(1);
        let camera = crate::scene::Camera {
            position: glam::Vec3::ZERO,
            target: glam::Vec3::NEG_Z,
            up: glam::Vec3::Y,
            projection: crate::scene::Projection::Orthographic { half_height: 1.0 },
            near: 0.1,
            far: 1.0,
        };
        let uniforms = FrameUniforms::with_packed_ambient(&camera, width, height, &[], ambient);
        let uniform_buffer = Buffer::with_data(
            gpu,
            "probe uniforms",
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            bytemuck::bytes_of(&uniforms),
        )?;
        let target = Image::new(
            gpu,
            &ImageDesc::new_2d(
                "probe",
                vk::Format::R32G32B32A32_SFLOAT,
                width,
                height,
                vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC,
            ),
        )?;
        let readback = Readback::new(gpu, "probe readback", &target)?;
        let set = DescriptorSet::new(
            gpu,
            &self.program,
            &[
                (0, DescriptorWrite::UniformBuffer(&uniform_buffer)),
                (1, DescriptorWrite::SampledImage(cube)),
                (2, DescriptorWrite::Sampler(&self.sampler)),
                (3, DescriptorWrite::StorageImage(&target)),
            ],
        )?;
        let push = ProbePush { width, height };
        let timer = PassTimer::for_trace(gpu)?;
        let point = gpu.submit("ambient probe", |rec| {
            timer.start(rec);
            rec.barrier(
                &[(&target, ImageState::Undefined, ImageState::ComputeWrite)],
                &[],
            );
            rec.bind_program(&self.program);
            rec.bind_set(&set);
            rec.push_constants(&push);
            rec.dispatch(width.div_ceil(8), height.div_ceil(8), 1);
            timer.stop(rec);
            readback.record(rec, &target, ImageState::ComputeWrite);
            Ok(rec.use_point())
        })?;
        timer.emit(gpu, "ambient probe", point.submission())?;
        Ok(Frame {
            width,
            height,
            pixels: readback.texels(),
        })
    }
}
