//! The forward pass: one draw per object into a colour (and optional depth) attachment,
//! shaded by the frame's fragment variant.
//!
//! Pass shape: [`ForwardPass::new`] once (the uniform and material buffers, the sampler);
//! [`ForwardPass::prepare`] per frame, which makes what the frame needs on first need (the
//! pipeline of its fragment variant and attachment formats, the descriptor set of that
//! pipeline and irradiance cube, a larger material buffer) and packs its materials;
//! [`ForwardPass::record`] per frame, which records the frame's uniform and material updates
//! (`vkCmdUpdateBuffer`: each recording carries its own, so frames in flight never share
//! host-written memory), the caller's attachment transitions, then the draws.
//!
//! Each object's material is a 64-byte window of one uniform buffer, bound per draw with a
//! dynamic offset (`UNIFORM_BUFFER_DYNAMIC` at binding 3): the fragment shader reads it at
//! constant offsets, which llvmpipe turns into one scalar load per member. A storage buffer
//! indexed by the object (what it replaced) was loaded lane by lane in every fragment.
//!
//! Pipelines are one per compiled fragment variant, colour format and depth format, and, for
//! the specialized variants, per ambient and per compiled-in material: those take the frame's
//! ambient slots, and for a scene with at most [`BAKED_MATERIALS`] materials the drawn
//! object's material and the frame's lights, as specialization constants
//! (`shaders/include/ambient_spec.glsl`, `draw_spec.glsl`; llvmpipe pays a branch per
//! component of a uniform load in a fragment shader). Draws switch pipelines as their
//! material changes. Pipelines without constants (a set fixed at build time) are kept for
//! the pass's lifetime; of those with constants the [`SPECIALIZED_PIPELINES`] most recently
//! used are kept and older ones retired with their descriptor sets ([`ForwardPass::evict`]).
//! Descriptor sets are retired with the cube they bind ([`ForwardPass::forget_cubes`]) and
//! all of them with the material buffer when it grows, through the renderer's
//! [`DeletionQueue`].
#![forbid(unsafe_code)]

use std::collections::HashMap;

use ash::vk;
use glam::Mat4;

use super::deletion::DeletionQueue;
use super::gpu_layout::{
    forward_spec_constants, DrawPush, FrameUniforms, GpuMaterial, DRAW_SPEC_SWITCH,
    FORWARD_SPEC_CONSTANTS,
};
use super::resident::{CubeId, GpuMesh};
use super::shaders;
use super::volume::{GpuVolume, VolumeId};
use crate::scene::Scene;
use crate::vk::shader::ShaderModuleInfo;
use crate::vk::sync::BufferState;
use crate::vk::{
    Attachment, Buffer, BufferDesc, DescriptorSet, DescriptorWrite, Gpu, GraphicsDesc, Image,
    MemoryLocation, Program, Recorder, Sampler, UsePoint, VertexLayout, VkError,
};

const VERTEX_STRIDE: u32 = 24;

/// Interleaved position and normal, both `vec3` (what [`super::resident`] uploads).
fn vertex_layout() -> VertexLayout {
    VertexLayout {
        stride: VERTEX_STRIDE,
        attributes: vec![
            (0, vk::Format::R32G32B32_SFLOAT, 0),
            (1, vk::Format::R32G32B32_SFLOAT, 12),
        ],
    }
}

/// Pipelines with specialization constants (one per ambient, and per material compiled in)
/// kept at most: the most recently used. Room for four scenes of four materials drawn in
/// turn; each costs llvmpipe a shader compilation (10-40 ms to create, more at its first
/// draw).
pub const SPECIALIZED_PIPELINES: usize = 16;

/// A forward pipeline: fragment module, colour format, depth format, and the values of the
/// module's specialization constants by `SpecId` (`forward_spec_constants`: the ambient
/// slots, the switch, a material and the lights; 0 where the module has none).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct PipelineKey {
    fragment: *const ShaderModuleInfo,
    color: vk::Format,
    depth: Option<vk::Format>,
    constants: [u32; FORWARD_SPEC_CONSTANTS],
}

/// A pipeline with its last use and the [`ForwardPass`] clock at that use.
struct Pipeline {
    program: Program,
    used: UsePoint,
    last_frame: u64,
    /// Whether it has specialization constants (and so counts towards
    /// [`SPECIALIZED_PIPELINES`]).
    specialized: bool,
}

/// A descriptor set: the pipeline it is laid out for, the irradiance cube it binds (`None`:
/// the renderer's empty cube) and the probe volume (volume variants only).
type SetKey = (PipelineKey, Option<CubeId>, Option<VolumeId>);

/// The binding of the probe volume's uniform block (`shaders/include/volume.glsl`); its 3D
/// texture and sampler follow at the next two.
pub(crate) const VOLUME_BINDING: u32 = 4;

/// Whether `module` samples a probe volume.
pub(crate) fn reads_volume(module: &ShaderModuleInfo) -> bool {
    module.bindings.iter().any(|b| b.binding == VOLUME_BINDING)
}

/// What a frame needs of the pass, besides its draws.
pub(crate) struct FrameInputs<'s> {
    /// The fragment variant.
    pub fragment: &'static ShaderModuleInfo,
    /// The colour attachment's format.
    pub color: vk::Format,
    /// The depth attachment's format, when the frame tests depth.
    pub depth: Option<vk::Format>,
    /// The irradiance cube bound (its identity, `None` for the empty cube, and the image).
    pub cube: (Option<CubeId>, &'s Image),
    /// The probe volume's block and texture, when the scene has a volume.
    pub volume: Option<(VolumeId, &'s GpuVolume)>,
    /// The frame's uniform block.
    pub uniforms: FrameUniforms,
    /// The scene: its objects' materials and its background.
    pub scene: &'s Scene,
}

/// One frame of the pass, prepared: what [`ForwardPass::record`] records.
pub(crate) struct ForwardFrame {
    /// The descriptor sets (and so the pipelines) the frame draws with: one, or one per
    /// material compiled in.
    sets: Vec<SetKey>,
    /// Per object, the index in `sets` of its draw's set (empty: every draw uses `sets[0]`).
    draw_sets: Vec<usize>,
    uniforms: FrameUniforms,
    /// The objects' [`GpuMaterial`]s, [`ForwardPass::material_stride`] bytes apart.
    materials: Vec<u8>,
    clear: [f32; 4],
}

/// One object's draw: its mesh on the GPU, transform and sidedness (its material is the
/// `index`-th of the frame's).
pub(crate) struct Draw<'a> {
    pub mesh: &'a GpuMesh,
    pub transform: Mat4,
    pub two_sided: bool,
}

/// The forward pass (see the module docs).
pub(crate) struct ForwardPass {
    pipelines: HashMap<PipelineKey, Pipeline>,
    /// Frames marked used so far (the recency of [`Pipeline::last_frame`]).
    clock: u64,
    /// Whether the materials and lights of a scene with few materials are compiled in
    /// ([`ForwardPass::set_compile_in_scene`]).
    compile_in_scene: bool,
    /// Descriptor sets with their last use (they point at `uniforms`, `materials`, a cube).
    sets: HashMap<SetKey, (DescriptorSet, UsePoint)>,
    /// The per-frame uniform block, rewritten by every recorded frame (device-local).
    uniforms: Buffer,
    /// One [`GpuMaterial`] per object, `material_stride` bytes apart, rewritten by every
    /// recorded frame; grown (and the descriptor sets retired) only when a scene has more
    /// objects than it holds.
    materials: Buffer,
    material_capacity: usize,
    /// Bytes from one object's material window to the next: the size of a [`GpuMaterial`]
    /// rounded up to the device's `minUniformBufferOffsetAlignment`.
    material_stride: usize,
    materials_use: UsePoint,
    sampler: Sampler,
}

#[cold]
fn missing_volume(fragment: &ShaderModuleInfo) -> ! {
    panic!(
        "fragment variant {} samples a probe volume the frame does not have (a renderer bug)",
        fragment.variant
    )
}

/// The bindings of the forward programs that are dynamic uniform windows: the object's
/// material (`shaders/include/draw.glsl`).
const DYNAMIC_UNIFORMS: &[u32] = &[MATERIAL_BINDING];

/// The binding of the object's material window.
const MATERIAL_BINDING: u32 = 3;

/// Bytes from one material window to the next for a device's uniform offset alignment.
fn material_stride(alignment: u64) -> usize {
    let size = std::mem::size_of::<GpuMaterial>();
    size.next_multiple_of(alignment.max(1) as usize)
}

fn materials_buffer(gpu: &Gpu, capacity: usize, stride: usize) -> Result<Buffer, VkError> {
    Buffer::new(
        gpu,
        &BufferDesc::new(
            "object materials",
            (capacity * stride) as u64,
            vk::BufferUsageFlags::UNIFORM_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuOnly,
        ),
    )
}

/// The objects' materials as the material buffer holds them: one [`GpuMaterial`] every
/// `stride` bytes (pure).
fn pack_materials(materials: &[GpuMaterial], stride: usize) -> Vec<u8> {
    let mut bytes = vec![0u8; materials.len() * stride];
    for (window, m) in bytes.chunks_exact_mut(stride).zip(materials) {
        window[..std::mem::size_of::<GpuMaterial>()].copy_from_slice(bytemuck::bytes_of(m));
    }
    bytes
}

/// Distinct materials a scene may have for them to be compiled into the pipelines of a
/// variant that takes them (one pipeline each); beyond this the material window is read.
/// Each costs llvmpipe a shader compilation (README, "The frame").
pub const BAKED_MATERIALS: usize = 4;

/// The objects' `materials` that `fragment` takes as specialization constants, distinct (by
/// their bits), and per object the index of its own among them: none when the module does
/// not take them or there are more than [`BAKED_MATERIALS`] (pure).
fn baked_materials(
    fragment: &ShaderModuleInfo,
    materials: &[GpuMaterial],
) -> (Vec<GpuMaterial>, Vec<usize>) {
    if !fragment.spec_ids.contains(&DRAW_SPEC_SWITCH) {
        return (Vec::new(), Vec::new());
    }
    let mut distinct: Vec<GpuMaterial> = Vec::new();
    let mut index = Vec::with_capacity(materials.len());
    for &m in materials {
        let bits = bytemuck::bytes_of(&m);
        let at = match distinct.iter().position(|d| bytemuck::bytes_of(d) == bits) {
            Some(at) => at,
            None if distinct.len() == BAKED_MATERIALS => return (Vec::new(), Vec::new()),
            None => {
                distinct.push(m);
                distinct.len() - 1
            }
        };
        index.push(at);
    }
    (distinct, index)
}

impl ForwardPass {
    /// The buffers and sampler every frame uses; pipelines and sets come on first need.
    pub fn new(gpu: &Gpu) -> Result<ForwardPass, VkError> {
        let stride = material_stride(gpu.info().min_uniform_buffer_offset_alignment);
        Ok(ForwardPass {
            pipelines: HashMap::new(),
            clock: 0,
            compile_in_scene: true,
            sets: HashMap::new(),
            uniforms: Buffer::new(
                gpu,
                &BufferDesc::new(
                    "frame uniforms",
                    std::mem::size_of::<FrameUniforms>() as u64,
                    vk::BufferUsageFlags::UNIFORM_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
                    MemoryLocation::GpuOnly,
                ),
            )?,
            materials: materials_buffer(gpu, 64, stride)?,
            material_capacity: 64,
            material_stride: stride,
            materials_use: UsePoint::NONE,
            sampler: Sampler::linear_clamp(gpu, "irradiance sampler")?,
        })
    }

    /// Whether the specialized variants compile in the materials and lights of a scene with
    /// at most [`BAKED_MATERIALS`] materials (the default), or read them from the material
    /// window and the uniform block. A frame's image depends on the scene and this setting
    /// only, never on the frames before it.
    pub fn set_compile_in_scene(&mut self, on: bool) {
        self.compile_in_scene = on;
    }

    /// Pipelines made so far.
    pub fn pipelines(&self) -> usize {
        self.pipelines.len()
    }

    /// Descriptor sets held.
    pub fn descriptor_sets(&self) -> usize {
        self.sets.len()
    }

    /// Makes what the frame needs (pipeline, material capacity, descriptor set) and packs
    /// its materials; what it replaces goes to `deletions`.
    pub fn prepare(
        &mut self,
        gpu: &Gpu,
        inputs: &FrameInputs<'_>,
        deletions: &mut DeletionQueue,
    ) -> Result<ForwardFrame, VkError> {
        let fragment = inputs.fragment;
        let scene = inputs.scene;
        self.reserve_materials(gpu, scene.objects.len().max(1), deletions)?;
        let (cube_id, cube) = inputs.cube;
        let volume = inputs.volume.filter(|_| reads_volume(fragment));
        if reads_volume(fragment) && volume.is_none() {
            missing_volume(fragment);
        }
        let uniforms = &inputs.uniforms;
        let lights = &uniforms.lights[..uniforms.light_count as usize];
        let key = |baked: Option<&GpuMaterial>| {
            // The key holds the values of the module's own constants only (0 elsewhere).
            let all = forward_spec_constants(&uniforms.ambient, baked.map(|m| (m, lights)));
            let mut constants = [0; FORWARD_SPEC_CONSTANTS];
            for &id in fragment.spec_ids {
                constants[id as usize] = all[id as usize];
            }
            PipelineKey {
                fragment,
                color: inputs.color,
                depth: inputs.depth,
                constants,
            }
        };
        let materials: Vec<GpuMaterial> = (scene.objects.iter())
            .map(|o| GpuMaterial::new(&o.material))
            .collect();
        let (baked, draw_sets) = if self.compile_in_scene {
            baked_materials(fragment, &materials)
        } else {
            (Vec::new(), Vec::new())
        };
        let mut keys: Vec<PipelineKey> = baked.iter().map(|m| key(Some(m))).collect();
        if keys.is_empty() {
            keys.push(key(None));
        }
        let mut sets = Vec::with_capacity(keys.len());
        for key in keys {
            self.pipeline(gpu, key, fragment)?;
            let set_key = (key, cube_id, volume.map(|(id, _)| id));
            if !self.sets.contains_key(&set_key) {
                let mut writes = vec![
                    (0, DescriptorWrite::UniformBuffer(&self.uniforms)),
                    (1, DescriptorWrite::SampledImage(cube)),
                    (2, DescriptorWrite::Sampler(&self.sampler)),
                    (
                        MATERIAL_BINDING,
                        DescriptorWrite::DynamicUniformBuffer(
                            &self.materials,
                            std::mem::size_of::<GpuMaterial>() as u64,
                        ),
                    ),
                ];
                if let Some((_, v)) = volume {
                    writes.push((VOLUME_BINDING, DescriptorWrite::UniformBuffer(&v.header)));
                    writes.push((VOLUME_BINDING + 1, DescriptorWrite::SampledImage(&v.slots)));
                    writes.push((VOLUME_BINDING + 2, DescriptorWrite::Sampler(&self.sampler)));
                }
                let set = DescriptorSet::new(gpu, &self.pipelines[&key].program, &writes)?;
                self.sets.insert(set_key, (set, UsePoint::NONE));
            }
            sets.push(set_key);
        }
        let b = scene.background;
        Ok(ForwardFrame {
            sets,
            draw_sets,
            uniforms: inputs.uniforms,
            materials: pack_materials(&materials, self.material_stride),
            clear: [b.x, b.y, b.z, 0.0],
        })
    }

    fn pipeline(
        &mut self,
        gpu: &Gpu,
        key: PipelineKey,
        fragment: &'static ShaderModuleInfo,
    ) -> Result<(), VkError> {
        if self.pipelines.contains_key(&key) {
            return Ok(());
        }
        let start = std::time::Instant::now();
        // Each specialization constant's value, in the module's `spec_ids` order.
        let constants: Vec<u32> = (fragment.spec_ids.iter())
            .map(|&id| key.constants[id as usize])
            .collect();
        let program = Program::graphics(
            gpu,
            &GraphicsDesc {
                name: "forward",
                vertex: shaders::module("forward.vert", "default"),
                fragment,
                vertex_layout: vertex_layout(),
                color_format: key.color,
                depth_format: key.depth,
                dynamic_uniforms: DYNAMIC_UNIFORMS,
                fragment_constants: &constants,
            },
        )?;
        log::debug!(
            "forward pipeline {} ({:?}, depth {:?}, {} specialization constants): created in \
             {:.2} ms",
            fragment.variant,
            key.color,
            key.depth,
            constants.len(),
            start.elapsed().as_secs_f64() * 1e3
        );
        let pipeline = Pipeline {
            program,
            used: UsePoint::NONE,
            last_frame: self.clock,
            specialized: !constants.is_empty(),
        };
        self.pipelines.insert(key, pipeline);
        Ok(())
    }

    /// Retires the specialized pipelines beyond [`SPECIALIZED_PIPELINES`], least recently
    /// used first, with the descriptor sets laid out for them (call after a frame's
    /// [`ForwardPass::mark_used`]: the frame's own pipeline is the most recent).
    pub fn evict(&mut self, deletions: &mut DeletionQueue) {
        let mut specialized: Vec<(u64, PipelineKey)> = (self.pipelines.iter())
            .filter(|(_, p)| p.specialized)
            .map(|(k, p)| (p.last_frame, *k))
            .collect();
        if specialized.len() <= SPECIALIZED_PIPELINES {
            return;
        }
        specialized.sort_unstable_by_key(|&(last, _)| last);
        let excess = specialized.len() - SPECIALIZED_PIPELINES;
        for (_, key) in specialized.into_iter().take(excess) {
            let gone: Vec<SetKey> = (self.sets.keys())
                .filter(|(k, _, _)| *k == key)
                .copied()
                .collect();
            for set_key in gone {
                if let Some((set, used)) = self.sets.remove(&set_key) {
                    deletions.retire(used, set);
                }
            }
            if let Some(p) = self.pipelines.remove(&key) {
                deletions.retire(p.used, p.program);
            }
        }
    }

    /// Grows the material buffer to hold `needed` materials (the next power of two),
    /// retiring the old one and every descriptor set, which point at it.
    fn reserve_materials(
        &mut self,
        gpu: &Gpu,
        needed: usize,
        deletions: &mut DeletionQueue,
    ) -> Result<(), VkError> {
        if needed <= self.material_capacity {
            return Ok(());
        }
        let capacity = needed.next_power_of_two();
        let old = std::mem::replace(
            &mut self.materials,
            materials_buffer(gpu, capacity, self.material_stride)?,
        );
        deletions.retire(std::mem::take(&mut self.materials_use), old);
        for (_, (set, used)) in self.sets.drain() {
            deletions.retire(used, set);
        }
        self.material_capacity = capacity;
        Ok(())
    }

    /// Retires the descriptor sets that bind the cubes `evicted`.
    pub fn forget_cubes(&mut self, evicted: &[CubeId], deletions: &mut DeletionQueue) {
        if evicted.is_empty() {
            return;
        }
        let gone: Vec<SetKey> = self
            .sets
            .keys()
            .filter(|(_, cube, _)| cube.is_some_and(|c| evicted.contains(&c)))
            .copied()
            .collect();
        for key in gone {
            if let Some((set, used)) = self.sets.remove(&key) {
                deletions.retire(used, set);
            }
        }
    }

    /// Retires the descriptor sets that bind the volumes `evicted`.
    pub fn forget_volumes(&mut self, evicted: &[VolumeId], deletions: &mut DeletionQueue) {
        let gone: Vec<SetKey> = self
            .sets
            .keys()
            .filter(|(_, _, v)| v.is_some_and(|v| evicted.contains(&v)))
            .copied()
            .collect();
        for key in gone {
            if let Some((set, used)) = self.sets.remove(&key) {
                deletions.retire(used, set);
            }
        }
    }

    /// Records `frame`: the uniform and material updates (outside any render pass), then
    /// `attach`, which records the attachments' transitions into their attachment states
    /// and returns them, then the draws (cleared to the scene's background, alpha 0).
    ///
    /// Barriers of the updates: uniforms and materials shader read → transfer write →
    /// vertex/fragment shader read.
    pub fn record<'a>(
        &'a self,
        rec: &mut Recorder<'a>,
        frame: &ForwardFrame,
        draws: &[Draw<'a>],
        attach: impl FnOnce(&mut Recorder<'a>) -> (Attachment<'a>, Option<Attachment<'a>>),
    ) {
        self.record_updates(rec, frame);
        let (color, depth) = attach(rec);
        rec.begin_rendering_to(color, frame.clear, depth);
        // Each of the frame's pipelines with its set, looked up once (their keys hold every
        // specialization constant).
        let bindings: Vec<(&Program, &DescriptorSet)> = (frame.sets.iter())
            .map(|key| (&self.pipelines[&key.0].program, &self.sets[key].0))
            .collect();
        let mut cull: Option<bool> = None;
        let mut bound: Option<&GpuMesh> = None;
        let mut program: Option<usize> = None;
        for (index, d) in draws.iter().enumerate() {
            let s = frame.draw_sets.get(index).copied().unwrap_or(0);
            let (pipeline, set) = bindings[s];
            if program != Some(s) {
                rec.bind_program(pipeline);
                program = Some(s);
            }
            if cull != Some(!d.two_sided) {
                rec.set_cull_back(!d.two_sided);
                cull = Some(!d.two_sided);
            }
            if !bound.is_some_and(|b| std::ptr::eq(b, d.mesh)) {
                rec.bind_mesh(&d.mesh.vertices, &d.mesh.indices);
                bound = Some(d.mesh);
            }
            rec.bind_set_at(set, &[(index * self.material_stride) as u32]);
            rec.push_constants(&DrawPush::new(d.transform, index as u32));
            rec.draw_indexed(d.mesh.count);
        }
        rec.end_rendering();
    }

    fn record_updates<'a>(&'a self, rec: &mut Recorder<'a>, frame: &ForwardFrame) {
        let buffers = [&self.uniforms, &self.materials];
        let to_dst: Vec<_> = buffers
            .iter()
            .map(|b| (*b, BufferState::ShaderRead, BufferState::TransferDst))
            .collect();
        rec.barrier(&[], &to_dst);
        rec.update_buffer(&self.uniforms, 0, bytemuck::bytes_of(&frame.uniforms));
        rec.update_buffer(&self.materials, 0, &frame.materials);
        let to_read: Vec<_> = buffers
            .iter()
            .map(|b| (*b, BufferState::TransferDst, BufferState::ShaderRead))
            .collect();
        rec.barrier(&[], &to_read);
    }

    /// Notes that the submission or recording at `point` used `frame`'s set and buffers.
    pub fn mark_used(&mut self, frame: &ForwardFrame, point: UsePoint) {
        self.clock += 1;
        for key in &frame.sets {
            if let Some((_, used)) = self.sets.get_mut(key) {
                *used = used.merge(point);
            }
            if let Some(p) = self.pipelines.get_mut(&key.0) {
                p.used = p.used.merge(point);
                p.last_frame = self.clock;
            }
        }
        self.materials_use = self.materials_use.merge(point);
    }
}
