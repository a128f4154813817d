//! The GPU bake's reduction pass (`shaders/probe_reduce.comp`): probe captures that the
//! forward pass rendered and copied into one storage buffer ([`CaptureBuffer`]), reduced to
//! the [`MOMENT_ROWS`] moments of each capture ([`crate::lighting::fit::moments`]) in one
//! dispatch per batch, one workgroup per probe; only the moments are read back. The fits are
//! finished on the CPU from them ([`crate::lighting::fit::moments::fit_moments`]).
//!
//! Layouts: [`ReducePush`] mirrors the shader's push constants; the captures are RGBA32F
//! face frames as rendered (row-major, face after face, probe after probe), the weights 16
//! floats per cube texel ([`GpuWeights`]), the environment behind the captures one `vec4`
//! per cube texel (`environment − background`), the moments one `vec4` per row (xyz used),
//! probe after probe. Checked against the reflected SPIR-V in tests/cpu/filter_layout.rs.
#![forbid(unsafe_code)]

use ash::vk;
use bytemuck::{Pod, Zeroable};
use glam::{DVec3, Vec3};

use super::pass_timer::PassTimer;
use super::shaders;
use crate::lighting::fit::moments::{moment_weights, CaptureMoments, MOMENT_ROWS};
use crate::lighting::image::cubemap::Cubemap;
use crate::vk::sync::BufferState;
use crate::vk::{
    Buffer, BufferDesc, DescriptorSet, DescriptorWrite, Gpu, MemoryLocation, Program, VkError,
};

/// Invocations per workgroup of the reduction (`GROUP` in the shader).
pub const GROUP: u32 = 128;

/// Bytes of capture texels one batch may hold (a storage buffer's range must fit
/// `maxStorageBufferRange`; 128 MiB on lavapipe).
pub const BATCH_BYTES: u64 = 64 << 20;

/// Push constants of the reduction (mirrors `ReducePush` in probe_reduce.comp).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct ReducePush {
    /// Capture face size, texels.
    pub resolution: u32,
    /// Texels per capture, `6·resolution²`.
    pub texels: u32,
    /// Bit 0: put the environment behind the captures.
    pub flags: u32,
    /// Index of the batch's first probe in the moments buffer.
    pub first_probe: u32,
}

const _: () = {
    use std::mem::{offset_of, size_of};
    assert!(offset_of!(ReducePush, texels) == 4);
    assert!(offset_of!(ReducePush, flags) == 8);
    assert!(offset_of!(ReducePush, first_probe) == 12);
    assert!(size_of::<ReducePush>() == 16);
    assert!(size_of::<GpuWeights>() == 64);
};

/// The moment weights of one cube texel (std430, four `vec4` in the shader's `Weights`
/// buffer): row `r` is float `r`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuWeights {
    /// The [`MOMENT_ROWS`] weights, rounded to f32.
    pub w: [f32; MOMENT_ROWS],
}

/// Bytes of one capture's texels of face size `resolution` (RGBA32F).
pub fn capture_bytes(resolution: u32) -> u64 {
    6 * u64::from(resolution) * u64::from(resolution) * 16
}

/// Probes per batch for face size `resolution` (at least one).
pub fn batch_probes(resolution: u32, probes: usize) -> usize {
    ((BATCH_BYTES / capture_bytes(resolution)).max(1) as usize).min(probes.max(1))
}

/// The storage buffer that a batch's captures are copied into, face frame after face frame.
pub struct CaptureBuffer {
    /// The buffer (storage, transfer destination; host-visible when the captures are kept).
    pub buffer: Buffer,
    /// Face size of the captures.
    pub resolution: u32,
    /// Probes it holds.
    pub probes: usize,
}

impl CaptureBuffer {
    /// A buffer for `probes` captures of face size `resolution`; `host` makes it readable
    /// by the host ([`CaptureBuffer::faces`]).
    pub fn new(gpu: &Gpu, resolution: u32, probes: usize, host: bool) -> Result<Self, VkError> {
        let location = if host {
            MemoryLocation::GpuToCpu
        } else {
            MemoryLocation::GpuOnly
        };
        let buffer = Buffer::new(
            gpu,
            &BufferDesc::new(
                "probe captures",
                capture_bytes(resolution) * probes as u64,
                vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
                location,
            ),
        )?;
        Ok(CaptureBuffer {
            buffer,
            resolution,
            probes,
        })
    }

    /// Byte offset of face `face` of the batch's probe `probe`.
    pub fn offset(&self, probe: usize, face: usize) -> u64 {
        capture_bytes(self.resolution) * probe as u64
            + (face as u64) * capture_bytes(self.resolution) / 6
    }

    /// The six face frames' pixels (RGBA) of the batch's probe `probe`, as rendered (a
    /// host-visible buffer, after the submissions that wrote it).
    pub fn faces(&self, probe: usize) -> [Vec<glam::Vec4>; 6] {
        let bytes = self.buffer.read();
        std::array::from_fn(|face| {
            let start = self.offset(probe, face) as usize;
            let len = capture_bytes(self.resolution) as usize / 6;
            bytemuck::pod_collect_to_vec::<u8, [f32; 4]>(&bytes[start..start + len])
                .into_iter()
                .map(glam::Vec4::from_array)
                .collect()
        })
    }
}

/// The reduction pass with the weights of one capture face size on the GPU.
pub struct ProbeReduction {
    program: Program,
    resolution: u32,
    weights: Buffer,
    behind: Buffer,
    has_environment: bool,
    /// One row block per probe of the bake.
    moments: Buffer,
    probes: usize,
}

impl ProbeReduction {
    /// The pass for a bake of `probes` captures of face size `resolution`, with the
    /// environment (a cube of that face size) put behind them over `background` when given.
    pub fn new(
        gpu: &Gpu,
        resolution: u32,
        probes: usize,
        environment: Option<&Cubemap>,
        background: Vec3,
    ) -> Result<ProbeReduction, VkError> {
        let weights: Vec<GpuWeights> = moment_weights(resolution)
            .iter()
            .map(|w| GpuWeights {
                w: w.map(|x| x as f32),
            })
            .collect();
        let weights = Buffer::with_data(
            gpu,
            "moment weights",
            vk::BufferUsageFlags::STORAGE_BUFFER,
            bytemuck::cast_slice(&weights),
        )?;
        let behind: Vec<[f32; 4]> = match environment {
            Some(env) => {
                assert_eq!(env.size, resolution, "environment of the capture's size");
                env.faces
                    .iter()
                    .flatten()
                    .map(|e| (*e - background).extend(0.0).to_array())
                    .collect()
            }
            None => vec![[0.0; 4]],
        };
        let behind = Buffer::with_data(
            gpu,
            "capture environment",
            vk::BufferUsageFlags::STORAGE_BUFFER,
            bytemuck::cast_slice(&behind),
        )?;
        let moments = Buffer::new(
            gpu,
            &BufferDesc::new(
                "capture moments",
                (probes.max(1) * MOMENT_ROWS * 16) as u64,
                vk::BufferUsageFlags::STORAGE_BUFFER,
                MemoryLocation::GpuToCpu,
            ),
        )?;
        Ok(ProbeReduction {
            program: Program::compute(
                gpu,
                "probe reduction",
                shaders::module("probe_reduce.comp", "default"),
            )?,
            resolution,
            weights,
            behind,
            has_environment: environment.is_some(),
            moments,
            probes,
        })
    }

    /// Reduces the `count` captures of `batch` (copied there by earlier submissions on the
    /// queue) into the moments of probes `first .. first + count`, in one dispatch.
    pub fn reduce(
        &self,
        gpu: &Gpu,
        batch: &CaptureBuffer,
        first: usize,
        count: usize,
    ) -> Result<(), VkError> {
        assert_eq!(
            batch.resolution, self.resolution,
            "captures of the pass's size"
        );
        assert!(count <= batch.probes && first + count <= self.probes);
        if count == 0 {
            return Ok(());
        }
        let set = DescriptorSet::new(
            gpu,
            &self.program,
            &[
                (0, DescriptorWrite::StorageBuffer(&batch.buffer)),
                (1, DescriptorWrite::StorageBuffer(&self.weights)),
                (2, DescriptorWrite::StorageBuffer(&self.behind)),
                (3, DescriptorWrite::StorageBuffer(&self.moments)),
            ],
        )?;
        let push = ReducePush {
            resolution: self.resolution,
            texels: 6 * self.resolution * self.resolution,
            flags: u32::from(self.has_environment),
            first_probe: first as u32,
        };
        let timer = PassTimer::for_trace(gpu)?;
        let point = gpu.submit("probe reduction", |rec| {
            timer.start(rec);
            // The copies of the earlier submissions (earlier in submission order: in this
            // barrier's first scope), and the previous batch's writes of the moments.
            rec.barrier(
                &[],
                &[
                    (
                        &batch.buffer,
                        BufferState::TransferDst,
                        BufferState::ShaderRead,
                    ),
                    (
                        &self.moments,
                        BufferState::ComputeWrite,
                        BufferState::ComputeWrite,
                    ),
                ],
            );
            rec.bind_program(&self.program);
            rec.bind_set(&set);
            rec.push_constants(&push);
            rec.dispatch(count as u32, 1, 1);
            timer.stop(rec);
            rec.barrier(
                &[],
                &[
                    (
                        &self.moments,
                        BufferState::ComputeWrite,
                        BufferState::HostRead,
                    ),
                    // The next batch's copies overwrite what this dispatch read.
                    (
                        &batch.buffer,
                        BufferState::ShaderRead,
                        BufferState::TransferDst,
                    ),
                ],
            );
            Ok(rec.use_point())
        })?;
        timer.emit(gpu, "probe reduction", point.submission())
    }

    /// The moments of every probe, as the dispatches left them (f32 sums, widened).
    pub fn moments(&self) -> Vec<CaptureMoments> {
        let rows: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(self.moments.read());
        (0..self.probes)
            .map(|p| CaptureMoments {
                rows: std::array::from_fn(|r| {
                    let v = rows[p * MOMENT_ROWS + r];
                    DVec3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2]))
                }),
            })
            .collect()
    }
}
