//! The irradiance-cubemap filter pass: a compute shader convolving an environment with the
//! clamped cosine (`shaders/irradiance_filter.comp`), the GPU twin of
//! [`crate::lighting::irradiance::irradiance_cubemap`].
//!
//! The environment travels as nodes (per channel the first moment `Σ L ΔΩ ω` and a sign):
//! either every sample (exact) or the nodes of a pyramid cut (the fast path for large
//! environments, [`crate::lighting::pyramid`], error bound in its docs). The sum is split into
//! dispatches of at most [`CHUNK`] nodes that accumulate in the output image, and the nodes
//! into storage buffers of at most [`NODES_PER_BUFFER`], so any environment size is summed
//! completely on any driver.
#![forbid(unsafe_code)]

use ash::vk;
use bytemuck::{Pod, Zeroable};

use super::readback::Readback;
use super::shaders;
use crate::lighting::cubemap::Cubemap;
use crate::lighting::environment::{Environment, Sample};
use crate::lighting::pyramid::{Node, Pyramid};
use crate::vk::sync::ImageState;
use crate::vk::{Buffer, DescriptorSet, DescriptorWrite, Gpu, Image, ImageDesc, Program, VkError};

/// Push constants of the filter (mirrors `FilterPush` in irradiance_filter.comp).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct FilterPush {
    pub resolution: u32,
    /// First node of this dispatch's chunk (within the bound buffer).
    pub first: u32,
    /// Nodes in this chunk, at most [`CHUNK`].
    pub count: u32,
    /// Bit 0: add to the running sum in the image; bit 1: last chunk, scale by 1/π.
    pub flags: u32,
}

/// One environment node in the storage buffer (mirrors `EnvNode`, std430): per channel, the
/// first moment `Σ L ΔΩ ω` in xyz and the sign of the radiance in w.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct EnvNode {
    pub r: [f32; 4],
    pub g: [f32; 4],
    pub b: [f32; 4],
}

impl EnvNode {
    /// A single sample: the exact term `L·max(0, n·ω)·ΔΩ`.
    pub fn sample(s: &Sample) -> EnvNode {
        let ch = |l: f64| {
            let m = s.dir * (l * s.solid_angle);
            let sign = if l < 0.0 { -1.0 } else { 1.0 };
            [m.x as f32, m.y as f32, m.z as f32, sign]
        };
        EnvNode {
            r: ch(s.radiance.x),
            g: ch(s.radiance.y),
            b: ch(s.radiance.z),
        }
    }

    /// A node of a pyramid cut (its radiance has one sign per channel).
    pub fn of(node: &Node) -> EnvNode {
        let signs = node.moments.signs();
        let ch = |c: usize| {
            let m = node.moments.first[c];
            [m.x as f32, m.y as f32, m.z as f32, signs[c] as f32]
        };
        EnvNode {
            r: ch(0),
            g: ch(1),
            b: ch(2),
        }
    }
}

/// Nodes summed by one dispatch. llvmpipe ends a shader loop after 65535 iterations without
/// an error (gallivm's `LP_MAX_TGSI_LOOP_ITERATIONS`; measured in README, "Real-size
/// environments"); other drivers have watchdogs instead. Chunks of 16 k keep every dispatch far
/// below both, whatever the driver counts.
pub const CHUNK: u32 = 16384;

/// Nodes per storage buffer: 2²¹ × 48 bytes = 96 MiB, under lavapipe's 128 MiB
/// `maxStorageBufferRange` (and every driver's guaranteed 128 MiB).
pub const NODES_PER_BUFFER: usize = 1 << 21;

/// Above this many `samples × output texels`, [`IrradianceFilter::run`] sums a pyramid cut
/// instead of every sample.
pub const EXACT_WORK_LIMIT: u64 = 64 << 20;

/// How the filter sums the environment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FilterMode {
    /// Every sample, exactly.
    Exact,
    /// The pyramid cut of [`crate::lighting::pyramid::Pyramid::cut`] (error bound in its docs).
    Pyramid,
    /// Exact when `samples × texels` ≤ [`EXACT_WORK_LIMIT`], otherwise the pyramid.
    Auto,
}

/// The compiled filter, reusable for any environment and resolution.
pub struct IrradianceFilter {
    program: Program,
}

impl IrradianceFilter {
    /// Builds the compute pipeline.
    pub fn new(gpu: &Gpu) -> Result<IrradianceFilter, VkError> {
        Self::with_variant(gpu, "default")
    }

    /// Builds a variant of the shader (`"flat"`: the sum as one plain loop, for measuring
    /// the driver's loop limit).
    pub fn with_variant(gpu: &Gpu, variant: &str) -> Result<IrradianceFilter, VkError> {
        Ok(IrradianceFilter {
            program: Program::compute(
                gpu,
                "irradiance filter",
                shaders::module("irradiance_filter.comp", variant),
            )?,
        })
    }

    /// Filters `env` into a `resolution`² irradiance cube (`E/π`), left in `ShaderRead`:
    /// [`FilterMode::Auto`].
    pub fn run(&self, gpu: &Gpu, env: &Environment, resolution: u32) -> Result<Image, VkError> {
        self.run_mode(gpu, env, resolution, FilterMode::Auto)
    }

    /// [`IrradianceFilter::run`] with an explicit [`FilterMode`].
    pub fn run_mode(
        &self,
        gpu: &Gpu,
        env: &Environment,
        resolution: u32,
        mode: FilterMode,
    ) -> Result<Image, VkError> {
        if env.is_empty() {
            return Err(VkError::Zero {
                what: "environment sample count",
            });
        }
        let texels = 6 * resolution as u64 * resolution as u64;
        let exact = match mode {
            FilterMode::Exact => true,
            FilterMode::Pyramid => false,
            FilterMode::Auto => env.len() as u64 * texels <= EXACT_WORK_LIMIT,
        };
        let t = crate::timings::phase("filter nodes");
        let nodes: Vec<EnvNode> = if exact {
            env.iter().map(|s| EnvNode::sample(&s)).collect()
        } else {
            let cut = Pyramid::new(env).cut(resolution);
            log::info!(
                "irradiance filter: {} samples -> {} pyramid nodes (from face size {})",
                env.len(),
                cut.nodes.len(),
                cut.level
            );
            cut.nodes.iter().map(EnvNode::of).collect()
        };
        t.end();
        let _t = crate::timings::phase("filter on GPU");
        self.run_nodes(gpu, &nodes, resolution, CHUNK)
    }

    /// Sums `nodes` into a `resolution`² cube, `chunk` nodes per dispatch (at most
    /// [`NODES_PER_BUFFER`] nodes per storage buffer). A `chunk` above the driver's loop limit
    /// shows what the limit does; everything else uses [`CHUNK`].
    pub fn run_nodes(
        &self,
        gpu: &Gpu,
        nodes: &[EnvNode],
        resolution: u32,
        chunk: u32,
    ) -> Result<Image, VkError> {
        if nodes.is_empty() {
            return Err(VkError::Zero {
                what: "environment node count",
            });
        }
        let chunk = chunk.max(1);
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
        let mut buffers = Vec::new();
        for (k, part) in nodes.chunks(NODES_PER_BUFFER).enumerate() {
            let buffer = Buffer::with_data(
                gpu,
                &format!("environment nodes {k}"),
                vk::BufferUsageFlags::STORAGE_BUFFER,
                bytemuck::cast_slice(part),
            )?;
            buffers.push((buffer, part.len() as u32));
        }
        let sets = buffers
            .iter()
            .map(|(buffer, _)| {
                DescriptorSet::new(
                    gpu,
                    &self.program,
                    &[
                        (0, DescriptorWrite::StorageBuffer(buffer)),
                        (1, DescriptorWrite::StorageImage(&cube)),
                    ],
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        // Every (buffer, first, count) chunk in order.
        let mut dispatches = Vec::new();
        for (b, (_, len)) in buffers.iter().enumerate() {
            let mut first = 0u32;
            while first < *len {
                let count = chunk.min(len - first);
                dispatches.push((b, first, count));
                first += count;
            }
        }
        let groups = resolution.div_ceil(8);
        let last = dispatches.len() - 1;
        gpu.submit("irradiance filter", |rec| {
            rec.barrier(
                &[(&cube, ImageState::Undefined, ImageState::ComputeWrite)],
                &[],
            );
            rec.bind_program(&self.program);
            for (k, &(b, first, count)) in dispatches.iter().enumerate() {
                if k > 0 {
                    // Each chunk reads what the previous one wrote.
                    rec.barrier(
                        &[(&cube, ImageState::ComputeWrite, ImageState::ComputeWrite)],
                        &[],
                    );
                }
                rec.bind_set(&sets[b]);
                rec.push_constants(&FilterPush {
                    resolution,
                    first,
                    count,
                    flags: u32::from(k > 0) | (u32::from(k == last) << 1),
                });
                rec.dispatch(groups, groups, 6);
            }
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
