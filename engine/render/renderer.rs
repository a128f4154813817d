//! The renderer: uploads a scene, draws it with the forward pass into a target of the format
//! its outputs need, and reads the frame back. Pipelines (one per fragment variant, target
//! format and depth use), descriptor sets, meshes, irradiance cubes and targets are created on
//! first need and kept; a steady-state frame allocates nothing on the GPU: it rewrites the
//! one uniform buffer, records and submits.
#![forbid(unsafe_code)]

use std::collections::HashMap;
use std::sync::Arc;

use ash::vk;

use super::features::{
    choose_variant, depth_needed, is_convex, FeatureSet, OutputNeeds, VariantChoice,
};
use super::gpu_layout::{pack_ambient, DrawPush, FrameUniforms, GpuMaterial, PackedAmbient};
use super::irradiance::IrradianceFilter;
use super::readback::Readback;
use super::shaders;
use super::targets::{Targets, DEPTH_FORMAT};
use crate::frame::{DisplayImage, Frame};
use crate::lighting::cubemap::Cubemap;
use crate::lighting::environment::Environment;
use crate::lighting::AmbientKind;
use crate::lighting::AmbientModel;
use crate::scene::{Ambient, Mesh, Scene, MAX_LIGHTS};
use crate::vk::shader::ShaderModuleInfo;
use crate::vk::sync::{BufferState, ImageState};
use crate::vk::{
    Buffer, BufferDesc, DescriptorSet, DescriptorWrite, Gpu, GraphicsDesc, Image, ImageDesc,
    MemoryLocation, Program, RowPitch, Sampler, TimestampPool, VertexLayout, VkError,
};

pub use super::features::{ShaderSelection, TargetFormat};

/// A failure while rendering.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(transparent)]
    Vk(#[from] VkError),
    #[error("scene has {0} lights; at most {MAX_LIGHTS} are supported")]
    TooManyLights(usize),
    #[error("object \"{object}\": index {index} out of range for {vertices} vertices")]
    BadIndex {
        object: String,
        index: u32,
        vertices: usize,
    },
    #[error("{0}")]
    Unsupported(String),
    #[error("no frame has been read back yet")]
    NothingRead,
}

/// How one frame is rendered: which fragment shader and which colour target.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameOptions {
    pub selection: ShaderSelection,
    pub format: TargetFormat,
}

impl FrameOptions {
    /// The specialised variant into the cheapest target that serves `needs`.
    pub fn for_outputs(needs: OutputNeeds) -> FrameOptions {
        FrameOptions {
            selection: ShaderSelection::Specialized,
            format: TargetFormat::for_outputs(needs),
        }
    }
}

impl Default for FrameOptions {
    /// Float output (what [`Renderer::render`] returns).
    fn default() -> Self {
        FrameOptions::for_outputs(OutputNeeds::FLOAT)
    }
}

/// What a frame will run: the scene's features, the chosen fragment variant and the target.
#[derive(Clone, Debug)]
pub struct FramePlan {
    pub features: FeatureSet,
    pub variant: VariantChoice,
    pub format: TargetFormat,
    /// Whether the frame uses a depth attachment (cleared, tested, never stored); see
    /// [`depth_needed`].
    pub depth: bool,
}

/// GPU time of each pass of the last frame, in milliseconds.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PassTimes {
    pub passes: Vec<(&'static str, f64)>,
}

impl PassTimes {
    /// The time of pass `name`, if it ran.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.passes
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, t)| *t)
    }
}

/// Identity of a GPU irradiance cube: the address of its source (kept alive in the cache).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum CubeKey {
    Uploaded(*const Cubemap),
    Filtered(*const Environment, u32),
}

/// What a cached cube was made from.
enum CubeSource {
    Map(Arc<Cubemap>),
    Environment(Arc<Environment>),
}

/// A forward pipeline: fragment module, colour format, depth.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct PipelineKey {
    fragment: *const ShaderModuleInfo,
    format: TargetFormat,
    depth: bool,
}

struct GpuMesh {
    vertices: Buffer,
    indices: Buffer,
    count: u32,
    /// [`is_convex`], computed once at upload.
    convex: bool,
}

/// Renders scenes offscreen on one [`Gpu`].
pub struct Renderer {
    gpu: Gpu,
    selection: ShaderSelection,
    pipelines: HashMap<PipelineKey, Program>,
    /// Descriptor sets by pipeline and bound cube (they point at `uniforms`).
    sets: HashMap<(PipelineKey, Option<CubeKey>), DescriptorSet>,
    /// The per-frame uniform block, rewritten every frame (frames are synchronous).
    uniforms: Buffer,
    /// One [`GpuMaterial`] per object, rewritten every frame; grown (and the descriptor sets
    /// rebuilt) only when a scene has more objects than it holds.
    materials: Buffer,
    material_capacity: usize,
    meshes: HashMap<*const Mesh, (Arc<Mesh>, GpuMesh)>,
    targets: Option<Targets>,
    /// Whether `targets` holds a frame read back since they were (re)created.
    read: bool,
    sampler: Sampler,
    /// 1×1 black cube bound when the ambient model samples no cubemap.
    empty_cube: Image,
    filter: Option<IrradianceFilter>,
    /// GPU cubes by source; the source is kept alive so its address stays a valid key.
    cubes: HashMap<CubeKey, (CubeSource, Image)>,
    timestamps: Option<TimestampPool>,
    last_times: PassTimes,
}

const VERTEX_STRIDE: u32 = 24;

fn vertex_layout() -> VertexLayout {
    VertexLayout {
        stride: VERTEX_STRIDE,
        attributes: vec![
            (0, vk::Format::R32G32B32_SFLOAT, 0),
            (1, vk::Format::R32G32B32_SFLOAT, 12),
        ],
    }
}

/// Uploads a CPU cubemap into a sampled RGBA32F cube image (left in `ShaderRead`).
pub fn upload_cubemap(gpu: &Gpu, name: &str, map: &Cubemap) -> Result<Image, VkError> {
    let image = Image::new(
        gpu,
        &ImageDesc::new_cube(
            name,
            vk::Format::R32G32B32A32_SFLOAT,
            map.size,
            vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
        ),
    )?;
    let texels: Vec<[f32; 4]> = map
        .faces
        .iter()
        .flat_map(|f| f.iter().map(|c| [c.x, c.y, c.z, 1.0]))
        .collect();
    let staging = Buffer::with_data(
        gpu,
        "cubemap staging",
        vk::BufferUsageFlags::TRANSFER_SRC,
        bytemuck::cast_slice(&texels),
    )?;
    let pitch = RowPitch {
        bytes: map.size * 16,
    };
    gpu.submit("upload cubemap", |rec| {
        rec.barrier(
            &[(&image, ImageState::Undefined, ImageState::TransferDst)],
            &[],
        );
        rec.copy_buffer_to_image(&staging, &image, pitch);
        rec.barrier(
            &[(&image, ImageState::TransferDst, ImageState::ShaderRead)],
            &[],
        );
        Ok(())
    })?;
    Ok(image)
}

/// Whether the renderer filters an environment's irradiance cube on the CPU rather than with
/// the compute pass: on a CPU device (lavapipe) when the pass would sum a pyramid cut
/// ([`crate::render::irradiance::EXACT_WORK_LIMIT`]), where the CPU walk
/// ([`crate::lighting::irradiance::irradiance_cubemap`], same error bound) is faster than the
/// shader's loop over every node at every texel (README, "Real-size environments").
fn filters_on_the_cpu(gpu: &Gpu, env: &Environment, resolution: u32) -> bool {
    let texels = 6 * resolution as u64 * resolution as u64;
    gpu.info().device_type == "CPU"
        && env.len() as u64 * texels > crate::render::irradiance::EXACT_WORK_LIMIT
}

impl Renderer {
    /// A renderer on `gpu` using specialised shaders.
    pub fn new(gpu: &Gpu) -> Result<Renderer, RenderError> {
        Self::with_selection(gpu, ShaderSelection::Specialized)
    }

    /// A renderer whose [`Renderer::render`] uses `selection`.
    pub fn with_selection(gpu: &Gpu, selection: ShaderSelection) -> Result<Renderer, RenderError> {
        let black = Cubemap {
            size: 1,
            faces: std::array::from_fn(|_| vec![glam::Vec3::ZERO]),
        };
        Ok(Renderer {
            gpu: gpu.clone(),
            selection,
            pipelines: HashMap::new(),
            sets: HashMap::new(),
            uniforms: Buffer::new(
                gpu,
                &BufferDesc::new(
                    "frame uniforms",
                    std::mem::size_of::<FrameUniforms>() as u64,
                    vk::BufferUsageFlags::UNIFORM_BUFFER,
                    MemoryLocation::CpuToGpu,
                ),
            )?,
            materials: Self::materials_buffer(gpu, 64)?,
            material_capacity: 64,
            meshes: HashMap::new(),
            targets: None,
            read: false,
            sampler: Sampler::linear_clamp(gpu, "irradiance sampler")?,
            empty_cube: upload_cubemap(gpu, "empty cube", &black)?,
            filter: None,
            cubes: HashMap::new(),
            timestamps: TimestampPool::new(gpu, 3)?,
            last_times: PassTimes::default(),
        })
    }

    fn materials_buffer(gpu: &Gpu, capacity: usize) -> Result<Buffer, VkError> {
        Buffer::new(
            gpu,
            &BufferDesc::new(
                "object materials",
                (capacity * std::mem::size_of::<GpuMaterial>()) as u64,
                vk::BufferUsageFlags::STORAGE_BUFFER,
                MemoryLocation::CpuToGpu,
            ),
        )
    }

    /// Writes every object's material, growing the buffer (and dropping the descriptor sets
    /// that point at the old one) when the scene has more objects than it holds.
    fn write_materials(&mut self, scene: &Scene) -> Result<(), RenderError> {
        let needed = scene.objects.len().max(1);
        if needed > self.material_capacity {
            let capacity = needed.next_power_of_two();
            self.sets.clear();
            self.materials = Self::materials_buffer(&self.gpu, capacity)?;
            self.material_capacity = capacity;
        }
        let packed: Vec<GpuMaterial> = scene
            .objects
            .iter()
            .map(|o| GpuMaterial::new(&o.material))
            .collect();
        self.materials.write(0, bytemuck::cast_slice(&packed));
        Ok(())
    }

    /// The GPU this renderer draws on.
    pub fn gpu(&self) -> &Gpu {
        &self.gpu
    }

    /// GPU times of the passes of the last rendered frame.
    pub fn last_pass_times(&self) -> &PassTimes {
        &self.last_times
    }

    /// Number of forward pipelines created so far.
    pub fn pipeline_count(&self) -> usize {
        self.pipelines.len()
    }

    /// What [`Renderer::draw`] would run for `scene` with `options` (no GPU work).
    pub fn plan(scene: &Scene, options: &FrameOptions) -> FramePlan {
        Self::plan_with(scene, options, |i| is_convex(&scene.objects[i].mesh))
    }

    fn plan_with(
        scene: &Scene,
        options: &FrameOptions,
        convex: impl Fn(usize) -> bool,
    ) -> FramePlan {
        // What the target can serve: a display image always, float pixels from rgba32f.
        let needs = OutputNeeds {
            display: true,
            float: options.format == TargetFormat::Rgba32F,
        };
        let features = FeatureSet::of(scene, needs);
        FramePlan {
            variant: choose_variant(&features, options.selection),
            features,
            format: options.format,
            depth: depth_needed(scene, convex),
        }
    }

    fn pipeline(
        &mut self,
        key: PipelineKey,
        fragment: &'static ShaderModuleInfo,
    ) -> Result<(), RenderError> {
        if !self.pipelines.contains_key(&key) {
            let start = std::time::Instant::now();
            let program = Program::graphics(
                &self.gpu,
                &GraphicsDesc {
                    name: "forward",
                    vertex: shaders::module("forward.vert", "default"),
                    fragment,
                    vertex_layout: vertex_layout(),
                    color_format: key.format.vk(),
                    depth_format: key.depth.then_some(DEPTH_FORMAT),
                },
            )?;
            log::debug!(
                "forward pipeline {} ({}, depth {}): created in {:.2} ms",
                fragment.variant,
                key.format.name(),
                key.depth,
                start.elapsed().as_secs_f64() * 1e3
            );
            self.pipelines.insert(key, program);
        }
        Ok(())
    }

    fn upload_mesh(&mut self, name: &str, mesh: &Arc<Mesh>) -> Result<(), RenderError> {
        let key = Arc::as_ptr(mesh);
        if self.meshes.contains_key(&key) {
            return Ok(());
        }
        if let Some(&bad) = mesh
            .indices
            .iter()
            .find(|&&i| i as usize >= mesh.positions.len())
        {
            return Err(RenderError::BadIndex {
                object: name.to_string(),
                index: bad,
                vertices: mesh.positions.len(),
            });
        }
        let interleaved: Vec<[f32; 6]> = mesh
            .positions
            .iter()
            .zip(&mesh.normals)
            .map(|(p, n)| [p.x, p.y, p.z, n.x, n.y, n.z])
            .collect();
        let gpu_mesh = GpuMesh {
            vertices: Buffer::with_data(
                &self.gpu,
                &format!("{name} vertices"),
                vk::BufferUsageFlags::VERTEX_BUFFER,
                bytemuck::cast_slice(&interleaved),
            )?,
            indices: Buffer::with_data(
                &self.gpu,
                &format!("{name} indices"),
                vk::BufferUsageFlags::INDEX_BUFFER,
                bytemuck::cast_slice(&mesh.indices),
            )?,
            count: mesh.indices.len() as u32,
            convex: is_convex(mesh),
        };
        self.meshes.insert(key, (mesh.clone(), gpu_mesh));
        Ok(())
    }

    fn targets(
        &mut self,
        width: u32,
        height: u32,
        format: TargetFormat,
        depth: bool,
    ) -> Result<(), RenderError> {
        let fits = self
            .targets
            .as_ref()
            .is_some_and(|t| t.fits(width, height, format, depth));
        if !fits {
            self.targets = None;
            self.read = false;
            self.targets = Some(Targets::new(&self.gpu, width, height, format, depth)?);
        }
        Ok(())
    }

    /// Packs the ambient model and makes sure its cubemap (if any) is on the GPU: uploaded
    /// from the CPU, or filtered from an environment by the compute pass. Cubes are cached
    /// per source (and resolution), so re-rendering a scene filters nothing again.
    fn prepare_ambient(
        &mut self,
        ambient: &Ambient,
    ) -> Result<(PackedAmbient, Option<CubeKey>), RenderError> {
        let (packed, key, source) = match ambient {
            Ambient::Model(m) => match m {
                AmbientModel::Cubemap(map) => (
                    pack_ambient(m),
                    CubeKey::Uploaded(Arc::as_ptr(map)),
                    CubeSource::Map(map.clone()),
                ),
                _ => return Ok((pack_ambient(m), None)),
            },
            Ambient::FilteredCubemap {
                environment,
                resolution,
            } => (
                // The map lives only on the GPU; the model carries no other parameter.
                (AmbientKind::Cubemap, [[0.0; 4]; 9]),
                CubeKey::Filtered(Arc::as_ptr(environment), *resolution),
                CubeSource::Environment(environment.clone()),
            ),
        };
        if !self.cubes.contains_key(&key) {
            let image = match (&source, key) {
                (CubeSource::Map(map), _) => upload_cubemap(&self.gpu, "irradiance", map)?,
                (CubeSource::Environment(env), CubeKey::Filtered(_, resolution))
                    if filters_on_the_cpu(&self.gpu, env, resolution) =>
                {
                    let _t = crate::timings::phase("filter on the CPU");
                    let map = crate::lighting::irradiance::irradiance_cubemap(env, resolution);
                    upload_cubemap(&self.gpu, "irradiance", &map)?
                }
                (CubeSource::Environment(env), CubeKey::Filtered(_, resolution)) => {
                    if self.filter.is_none() {
                        self.filter = Some(IrradianceFilter::new(&self.gpu)?);
                    }
                    let filter = self.filter.as_ref().expect("created above");
                    filter.run(&self.gpu, env, resolution)?
                }
                (CubeSource::Environment(_), CubeKey::Uploaded(_)) => {
                    unreachable!("environment sources have filtered keys")
                }
            };
            self.cubes.insert(key, (source, image));
        }
        Ok((packed, Some(key)))
    }

    /// Number of irradiance cubes held on the GPU (uploaded or filtered).
    pub fn cached_cubemaps(&self) -> usize {
        self.cubes.len()
    }

    /// Renders `scene` with this renderer's shader selection into a float target and returns
    /// the linear HDR frame (alpha = coverage).
    pub fn render(&mut self, scene: &Scene) -> Result<Frame, RenderError> {
        let options = FrameOptions {
            selection: self.selection,
            format: TargetFormat::Rgba32F,
        };
        self.render_with(scene, &options)?;
        self.frame()
    }

    /// Renders `scene` and reads the frame back; take it with [`Renderer::frame`] or
    /// [`Renderer::display_image`].
    pub fn render_with(
        &mut self,
        scene: &Scene,
        options: &FrameOptions,
    ) -> Result<FramePlan, RenderError> {
        self.frame_pass(scene, options, true)
    }

    /// Renders `scene` without reading it back (what a benchmark frame measures).
    pub fn draw(
        &mut self,
        scene: &Scene,
        options: &FrameOptions,
    ) -> Result<FramePlan, RenderError> {
        self.frame_pass(scene, options, false)
    }

    /// Reads back the target of the last [`Renderer::draw`] (or render) on its own.
    pub fn read_back(&mut self) -> Result<(), RenderError> {
        let targets = self.targets.as_ref().ok_or(RenderError::NothingRead)?;
        self.gpu.submit("read back", |rec| {
            targets.record_readback(rec);
            Ok(())
        })?;
        self.read = true;
        Ok(())
    }

    /// The linear float frame last read back.
    pub fn frame(&self) -> Result<Frame, RenderError> {
        self.read_targets().map(Targets::frame)
    }

    /// The display image (8-bit sRGB RGB) last read back.
    pub fn display_image(&self) -> Result<DisplayImage, RenderError> {
        self.read_targets().map(Targets::display_image)
    }

    fn read_targets(&self) -> Result<&Targets, RenderError> {
        match &self.targets {
            Some(t) if self.read => Ok(t),
            _ => Err(RenderError::NothingRead),
        }
    }

    fn frame_pass(
        &mut self,
        scene: &Scene,
        options: &FrameOptions,
        read_back: bool,
    ) -> Result<FramePlan, RenderError> {
        if scene.lights.len() > MAX_LIGHTS {
            return Err(RenderError::TooManyLights(scene.lights.len()));
        }
        for o in &scene.objects {
            self.upload_mesh(&o.name, &o.mesh)?;
        }
        let plan = Self::plan_with(scene, options, |i| {
            self.meshes[&Arc::as_ptr(&scene.objects[i].mesh)].1.convex
        });
        let (packed, cube_key) = self.prepare_ambient(&scene.ambient)?;
        self.targets(scene.width, scene.height, plan.format, plan.depth)?;
        let key = PipelineKey {
            fragment: plan.variant.module,
            format: plan.format,
            depth: plan.depth,
        };
        self.pipeline(key, plan.variant.module)?;
        // The previous frame has completed (submissions are synchronous).
        self.write_materials(scene)?;
        let set_key = (key, cube_key);
        if !self.sets.contains_key(&set_key) {
            let cube = cube_key.map_or(&self.empty_cube, |k| &self.cubes[&k].1);
            let set = DescriptorSet::new(
                &self.gpu,
                &self.pipelines[&key],
                &[
                    (0, DescriptorWrite::UniformBuffer(&self.uniforms)),
                    (1, DescriptorWrite::SampledImage(cube)),
                    (2, DescriptorWrite::Sampler(&self.sampler)),
                    (3, DescriptorWrite::StorageBuffer(&self.materials)),
                ],
            )?;
            self.sets.insert(set_key, set);
        }
        let uniforms = FrameUniforms::with_packed_ambient(
            &scene.camera,
            scene.width,
            scene.height,
            &scene.lights,
            packed,
        );
        // The previous frame has completed (submissions are synchronous).
        self.uniforms.write(0, bytemuck::bytes_of(&uniforms));

        let program = &self.pipelines[&key];
        let set = &self.sets[&set_key];
        let targets = self.targets.as_ref().expect("targets prepared above");
        let meshes = &self.meshes;
        let clear = [
            scene.background.x,
            scene.background.y,
            scene.background.z,
            0.0,
        ];
        let timestamps = self.timestamps.as_ref();
        self.gpu.submit("forward frame", |rec| {
            if let Some(ts) = timestamps {
                rec.reset_timestamps(ts);
                rec.write_timestamp(ts, 0, vk::PipelineStageFlags2::TOP_OF_PIPE);
            }
            targets.begin(rec);
            rec.begin_rendering(&targets.color, clear, targets.depth.as_ref());
            rec.bind_program(program);
            rec.bind_set(set);
            let mut cull: Option<bool> = None;
            let mut bound: Option<*const Mesh> = None;
            for (index, o) in scene.objects.iter().enumerate() {
                let mesh_key = Arc::as_ptr(&o.mesh);
                let (_, mesh) = &meshes[&mesh_key];
                if cull != Some(!o.two_sided) {
                    rec.set_cull_back(!o.two_sided);
                    cull = Some(!o.two_sided);
                }
                if bound != Some(mesh_key) {
                    rec.bind_mesh(&mesh.vertices, &mesh.indices);
                    bound = Some(mesh_key);
                }
                rec.push_constants(&DrawPush::new(o.transform, index as u32));
                rec.draw_indexed(mesh.count);
            }
            rec.end_rendering();
            if let Some(ts) = timestamps {
                rec.write_timestamp(ts, 1, vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT);
            }
            if read_back {
                targets.record_readback(rec);
                if let Some(ts) = timestamps {
                    rec.write_timestamp(ts, 2, vk::PipelineStageFlags2::COPY);
                }
            }
            Ok(())
        })?;
        self.read = read_back;
        if let Some(ts) = timestamps {
            let t = ts.read_ns(if read_back { 3 } else { 2 })?;
            let mut passes = vec![("forward", (t[1] - t[0]) / 1e6)];
            if read_back {
                passes.push(("readback", (t[2] - t[1]) / 1e6));
            }
            self.last_times = PassTimes { passes };
        }
        Ok(plan)
    }
}

/// Uploads `data` to a new host-visible buffer and reads it back through a GPU copy into a
/// second buffer (test support for the transfer path).
pub fn round_trip_buffer(gpu: &Gpu, data: &[u8]) -> Result<Vec<u8>, VkError> {
    let src = Buffer::with_data(
        gpu,
        "round-trip src",
        vk::BufferUsageFlags::TRANSFER_SRC,
        data,
    )?;
    let dst = Buffer::new(
        gpu,
        &BufferDesc::new(
            "round-trip dst",
            data.len() as u64,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        ),
    )?;
    gpu.submit("buffer round trip", |rec| {
        rec.copy_buffer(&src, &dst, data.len() as u64);
        rec.barrier(
            &[],
            &[(&dst, BufferState::TransferDst, BufferState::HostRead)],
        );
        Ok(())
    })?;
    Ok(dst.read().to_vec())
}

/// Uploads RGBA32F texels (`width × height × layers`, tightly packed) to an image, copies it
/// back with a row pitch aligned to `pitch_align` bytes, and unpacks the rows (test support
/// for uploads and pitched readback).
pub fn round_trip_image(
    gpu: &Gpu,
    width: u32,
    height: u32,
    cube: bool,
    texels: &[[f32; 4]],
    pitch_align: u32,
) -> Result<Vec<[f32; 4]>, VkError> {
    let usage = vk::ImageUsageFlags::TRANSFER_SRC | vk::ImageUsageFlags::TRANSFER_DST;
    let desc = if cube {
        ImageDesc::new_cube(
            "round-trip cube",
            vk::Format::R32G32B32A32_SFLOAT,
            width,
            usage,
        )
    } else {
        ImageDesc::new_2d(
            "round-trip image",
            vk::Format::R32G32B32A32_SFLOAT,
            width,
            height,
            usage,
        )
    };
    let image = Image::new(gpu, &desc)?;
    let staging = Buffer::with_data(
        gpu,
        "round-trip up",
        vk::BufferUsageFlags::TRANSFER_SRC,
        bytemuck::cast_slice(texels),
    )?;
    let readback = Readback::with_align(gpu, "round-trip down", &image, pitch_align)?;
    gpu.submit("image round trip", |rec| {
        rec.barrier(
            &[(&image, ImageState::Undefined, ImageState::TransferDst)],
            &[],
        );
        rec.copy_buffer_to_image(&staging, &image, RowPitch { bytes: width * 16 });
        readback.record(rec, &image, ImageState::TransferDst);
        Ok(())
    })?;
    Ok(readback.texels().iter().map(|t| t.to_array()).collect())
}
