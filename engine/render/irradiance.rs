//! The irradiance-cubemap filter pass: a compute shader convolving an environment with the
//! clamped cosine (`shaders/irradiance_filter.comp`), the GPU twin of
//! [`crate::lighting::irradiance::irradiance_cubemap`].
#![forbid(unsafe_code)]

use ash::vk;
use bytemuck::{Pod, Zeroable};

use super::readback::Readback;
use super::shaders;
use crate::lighting::cubemap::Cubemap;
use crate::lighting::environment::Environment;
use crate::vk::sync::ImageState;
use crate::vk::{Buffer, DescriptorSet, DescriptorWrite, Gpu, Image, ImageDesc, Program, VkError};

/// Push constants of the filter (mirrors `FilterPush` in irradiance_filter.comp).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct FilterPush {
    pub resolution: u32,
    pub sample_count: u32,
}

/// One environment sample in the storage buffer (mirrors `EnvSample`, std430).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct EnvSample {
    /// Unit direction, solid angle in w.
    pub dir_solid_angle: [f32; 4],
    /// Radiance in xyz.
    pub radiance: [f32; 4],
}

/// The compiled filter, reusable for any environment and resolution.
pub struct IrradianceFilter {
    program: Program,
}

impl IrradianceFilter {
    /// Builds the compute pipeline.
    pub fn new(gpu: &Gpu) -> Result<IrradianceFilter, VkError> {
        Ok(IrradianceFilter {
            program: Program::compute(
                gpu,
                "irradiance filter",
                shaders::module("irradiance_filter.comp", "default"),
            )?,
        })
    }

    /// Filters `env` into a `resolution`² irradiance cube (`E/π`), left in `ShaderRead`.
    pub fn run(&self, gpu: &Gpu, env: &Environment, resolution: u32) -> Result<Image, VkError> {
        if env.samples.is_empty() {
            return Err(VkError::Zero {
                what: "environment sample count",
            });
        }
        let samples: Vec<EnvSample> = env
            .samples
            .iter()
            .map(|s| EnvSample {
                dir_solid_angle: [
                    s.dir.x as f32,
                    s.dir.y as f32,
                    s.dir.z as f32,
                    s.solid_angle as f32,
                ],
                radiance: [
                    s.radiance.x as f32,
                    s.radiance.y as f32,
                    s.radiance.z as f32,
                    0.0,
                ],
            })
            .collect();
        let buffer = Buffer::with_data(
            gpu,
            "environment samples",
            vk::BufferUsageFlags::STORAGE_BUFFER,
            bytemuck::cast_slice(&samples),
        )?;
        let cube = Image::new(
            gpu,
            &ImageDesc::new_cube(
                "irradiance cube",
                vk::Format::R32G32B32A32_SFLOAT,
                resolution,
                vk::ImageUsageFlags::STORAGE
                    | vk::ImageUsageFlags::SAMPLED
                    | vk::ImageUsageFlags::TRANSFER_SRC,
            ),
        )?;
        let set = DescriptorSet::new(
            gpu,
            &self.program,
            &[
                (0, DescriptorWrite::StorageBuffer(&buffer)),
                (1, DescriptorWrite::StorageImage(&cube)),
            ],
        )?;
        let push = FilterPush {
            resolution,
            sample_count: samples.len() as u32,
        };
        let groups = resolution.div_ceil(8);
        gpu.submit("irradiance filter", |rec| {
            rec.barrier(
                &[(&cube, ImageState::Undefined, ImageState::ComputeWrite)],
                &[],
            );
            rec.bind_program(&self.program);
            rec.bind_set(&set);
            rec.push_constants(&push);
            rec.dispatch(groups, groups, 6);
            rec.barrier(
                &[(&cube, ImageState::ComputeWrite, ImageState::ShaderRead)],
                &[],
            );
            Ok(())
        })?;
        Ok(cube)
    }
}

/// Reads a cube image (in `ShaderRead`, RGBA32F) back into a CPU cubemap; it is left in
/// `ShaderRead`.
pub fn read_cube(gpu: &Gpu, cube: &Image) -> Result<Cubemap, VkError> {
    let readback = Readback::new(gpu, "cube readback", cube)?;
    gpu.submit("cube readback", |rec| {
        readback.record(rec, cube, ImageState::ShaderRead);
        rec.barrier(
            &[(cube, ImageState::TransferSrc, ImageState::ShaderRead)],
            &[],
        );
        Ok(())
    })?;
    let texels = readback.texels();
    let face_len = (cube.width() * cube.width()) as usize;
    let faces = std::array::from_fn(|f| {
        texels[f * face_len..(f + 1) * face_len]
            .iter()
            .map(|t| t.truncate())
            .collect()
    });
    Ok(Cubemap {
        size: cube.width(),
        faces,
    })
}
