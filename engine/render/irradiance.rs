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
use crate::lighting::image::cubemap::Cubemap;
use crate::lighting::pyramid::{Node, Pyramid};
use crate::lighting::{Environment, Sample};
use crate::vk::sync::ImageState;
use crate::vk::{
    Buffer, DescriptorSet, DescriptorWrite, ExternalImage, ExternalState, Gpu, Image, ImageDesc,
    Program, Recorder, VkError,
};

/// Push constants of the filter (mirrors `FilterPush` in irradiance_filter.comp).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct FilterPush {
    /// Cube face size in texels.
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
    /// Red: first moment in xyz, sign in w.
    pub r: [f32; 4],
    /// Green, likewise.
    pub g: [f32; 4],
    /// Blue, likewise.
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
        let nodes = Self::nodes(env, resolution, mode)?;
        let _t = crate::timings::phase("filter on GPU");
        self.run_nodes(gpu, &nodes, resolution, CHUNK)
    }

    /// The nodes of `env` for a `resolution`² cube in `mode` (every sample, or a pyramid cut).
    fn nodes(
        env: &Environment,
        resolution: u32,
        mode: FilterMode,
    ) -> Result<Vec<EnvNode>, VkError> {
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
        let _t = crate::timings::phase("filter nodes");
        Ok(if exact {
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
        })
    }

    /// Filters `env` ([`FilterMode::Auto`]) into the caller's cube image: six
    /// `size × size` layers of `R32G32B32A32_SFLOAT` with `STORAGE` usage, given with a
    /// `TYPE_2D_ARRAY` view ([`ExternalImage::new_cube`]), taken from state `from` and left
    /// in `to` (e.g. `SHADER_READ_ONLY_OPTIMAL` to sample it with linear, seamless filtering
    /// at `n`: the cubemap model's `l_A(n)`). Texel `(face, i, j)` holds `E/π` at the
    /// direction of its centre (Vulkan's face table). Submits on ambit's queue and waits:
    /// a load-time step, not a per-frame one.
    pub fn filter_into(
        &self,
        gpu: &Gpu,
        env: &Environment,
        target: &ExternalImage,
        from: ExternalState,
        to: ExternalState,
    ) -> Result<(), VkError> {
        let format = target.format();
        if target.layers() != 6 || format != vk::Format::R32G32B32A32_SFLOAT {
            return Err(VkError::Requirement {
                what: "a cube target of six R32G32B32A32_SFLOAT layers".into(),
                reason: format!("got {} layers of {format:?}", target.layers()),
            });
        }
        let extent = target.extent();
        if extent.width != extent.height || extent.width == 0 {
            return Err(VkError::Requirement {
                what: "square, non-empty cube faces".into(),
                reason: format!("got {} × {}", extent.width, extent.height),
            });
        }
        let resolution = extent.width;
        let nodes = Self::nodes(env, resolution, FilterMode::Auto)?;
        let (buffers, dispatches) = Self::node_buffers(gpu, &nodes, CHUNK)?;
        let sets = self.sets(gpu, &buffers, DescriptorWrite::ExternalStorageImage(target))?;
        let write = ExternalState::from(ImageState::ComputeWrite);
        gpu.submit("irradiance filter into caller's cube", |rec| {
            rec.external_barrier(target, from, write);
            self.record_dispatches(rec, &sets, &dispatches, resolution, |rec| {
                rec.external_barrier(target, write, write)
            });
            rec.external_barrier(target, write, to);
            Ok(())
        })
    }

    /// Storage buffers of at most [`NODES_PER_BUFFER`] nodes, and every `(buffer, first,
    /// count)` chunk of at most `chunk` nodes in order.
    #[allow(clippy::type_complexity)]
    fn node_buffers(
        gpu: &Gpu,
        nodes: &[EnvNode],
        chunk: u32,
    ) -> Result<(Vec<Buffer>, Vec<(usize, u32, u32)>), VkError> {
        if nodes.is_empty() {
            return Err(VkError::Zero {
                what: "environment node count",
            });
        }
        let chunk = chunk.max(1);
        let mut buffers = Vec::new();
        let mut dispatches = Vec::new();
        for (k, part) in nodes.chunks(NODES_PER_BUFFER).enumerate() {
            buffers.push(Buffer::with_data(
                gpu,
                &format!("environment nodes {k}"),
                vk::BufferUsageFlags::STORAGE_BUFFER,
                bytemuck::cast_slice(part),
            )?);
            let len = part.len() as u32;
            let mut first = 0u32;
            while first < len {
                let count = chunk.min(len - first);
                dispatches.push((k, first, count));
                first += count;
            }
        }
        Ok((buffers, dispatches))
    }

    fn sets(
        &self,
        gpu: &Gpu,
        buffers: &[Buffer],
        image: DescriptorWrite<'_>,
    ) -> Result<Vec<DescriptorSet>, VkError> {
        buffers
            .iter()
            .map(|buffer| {
                let image = match &image {
                    DescriptorWrite::StorageImage(i) => DescriptorWrite::StorageImage(i),
                    DescriptorWrite::ExternalStorageImage(e) => {
                        DescriptorWrite::ExternalStorageImage(e)
                    }
                    _ => unreachable!("the filter writes a storage image"),
                };
                DescriptorSet::new(
                    gpu,
                    &self.program,
                    &[(0, DescriptorWrite::StorageBuffer(buffer)), (1, image)],
                )
            })
            .collect()
    }

    /// Binds the program and records every chunk's dispatch; `between` records the barrier
    /// that makes each chunk see the previous one's sum.
    fn record_dispatches<'a>(
        &'a self,
        rec: &mut Recorder<'a>,
        sets: &'a [DescriptorSet],
        dispatches: &[(usize, u32, u32)],
        resolution: u32,
        mut between: impl FnMut(&mut Recorder<'a>),
    ) {
        let groups = resolution.div_ceil(8);
        let last = dispatches.len() - 1;
        rec.bind_program(&self.program);
        for (k, &(b, first, count)) in dispatches.iter().enumerate() {
            if k > 0 {
                between(rec);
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
        let (buffers, dispatches) = Self::node_buffers(gpu, nodes, chunk)?;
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
        let sets = self.sets(gpu, &buffers, DescriptorWrite::StorageImage(&cube))?;
        gpu.submit("irradiance filter", |rec| {
            rec.barrier(
                &[(&cube, ImageState::Undefined, ImageState::ComputeWrite)],
                &[],
            );
            self.record_dispatches(rec, &sets, &dispatches, resolution, |rec| {
                // Each chunk reads what the previous one wrote.
                rec.transition(&[(&cube, ImageState::ComputeWrite)], &[]);
            });
            rec.transition(&[(&cube, ImageState::ShaderRead)], &[]);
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
