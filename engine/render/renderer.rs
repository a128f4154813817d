//! The renderer: uploads a scene, draws it with the forward pass into a target of the format
//! its outputs need, and reads the frame back; or records the same pass into a caller's
//! command buffer and image ([`Renderer::record`]). Pipelines (one per fragment variant,
//! target format and depth format), descriptor sets, meshes, irradiance cubes and targets are
//! created on first need and kept; a steady-state frame allocates nothing on the GPU: it
//! records the frame's uniforms and materials into the command buffer itself
//! (`vkCmdUpdateBuffer`), so frames in flight never share host-written memory.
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
use crate::lighting::image::cubemap::Cubemap;
use crate::lighting::AmbientKind;
use crate::lighting::AmbientModel;
use crate::lighting::Environment;
use crate::scene::{Ambient, Mesh, Scene, MAX_LIGHTS};
use crate::vk::shader::ShaderModuleInfo;
use crate::vk::sync::{BufferState, ImageState};
use crate::vk::{
    Attachment, Buffer, BufferDesc, DescriptorSet, DescriptorWrite, ExternalCommandBuffer,
    ExternalImage, ExternalState, Gpu, GraphicsDesc, Image, ImageDesc, MemoryLocation, Program,
    Recorder, RowPitch, Sampler, TimestampPool, VertexLayout, VkError,
};

pub use super::features::{ShaderSelection, TargetFormat};

/// A failure while rendering.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(transparent)]
    /// A failure of the Vulkan layer.
    Vk(#[from] VkError),
    #[error("scene has {0} lights; at most {MAX_LIGHTS} are supported")]
    /// More lights than the uniform block holds.
    TooManyLights(usize),
    #[error("object \"{object}\": index {index} out of range for {vertices} vertices")]
    /// A mesh index past its vertices.
    BadIndex {
        /// The object's name.
        object: String,
        /// The bad index.
        index: u32,
        /// The mesh's vertex count.
        vertices: usize,
    },
    #[error("{0}")]
    /// Something the renderer cannot draw, said in the message.
    Unsupported(String),
    #[error("no frame has been read back yet")]
    /// A frame was asked for before any was read back.
    NothingRead,
    #[error("render target: {0}")]
    /// The caller's render target is unusable (format, layers, extent), said in the message.
    Target(String),
}

/// One of the caller's images for [`Renderer::record`], with the state it is in when the
/// recorded commands start and the state to leave it in.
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

/// The caller's colour image and optional depth image for [`Renderer::record`].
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
    fn check(&self) -> Result<TargetFormat, RenderError> {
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
}

/// How one frame is rendered: which fragment shader and which colour target.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameOptions {
    /// Specialised variant or the uber shader.
    pub selection: ShaderSelection,
    /// The colour target's format.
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
    /// What the scene's frame computes.
    pub features: FeatureSet,
    /// The fragment shader and why.
    pub variant: VariantChoice,
    /// The colour target's format.
    pub format: TargetFormat,
    /// Whether the frame uses a depth attachment (cleared, tested, never stored); see
    /// [`depth_needed`].
    pub depth: bool,
}

/// GPU time of each pass of the last frame, in milliseconds.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PassTimes {
    /// `(pass name, milliseconds)` in recording order: `forward`, `readback`.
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

/// A forward pipeline: fragment module, colour format, depth format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct PipelineKey {
    fragment: *const ShaderModuleInfo,
    color: vk::Format,
    depth: Option<vk::Format>,
}

/// Everything one frame records, prepared before recording.
struct FrameSetup {
    plan: FramePlan,
    key: PipelineKey,
    set_key: (PipelineKey, Option<CubeKey>),
    uniforms: FrameUniforms,
    materials: Vec<GpuMaterial>,
    clear: [f32; 4],
}

struct GpuMesh {
    vertices: Buffer,
    indices: Buffer,
    count: u32,
    /// [`is_convex`], computed once at upload.
    convex: bool,
}

/// Renders scenes offscreen on one [`Gpu`], or records them into a caller's command buffer
/// and image ([`Renderer::record`]).
///
/// ```
/// # fn main() -> Result<(), Box<dyn std::error::Error>> {
/// use ambit::render::Renderer;
/// use ambit::vk::Gpu;
///
/// let gpu = Gpu::from_env()?; // AMBIT_VALIDATION, AMBIT_DEVICE
/// let log = gpu.validation_log();
/// let mut renderer = Renderer::new(&gpu)?;
/// let mut scene = ambit::scene::default_scene();
/// (scene.width, scene.height) = (64, 36);
/// let frame = renderer.render(&scene)?; // linear RGBA32F, alpha = coverage
/// assert_eq!(frame.pixels.len(), 64 * 36);
/// assert!(renderer.last_pass_times().get("forward").is_some());
/// drop((renderer, gpu));
/// assert_eq!(log.errors() + log.warnings(), 0);
/// # Ok(())
/// # }
/// ```
pub struct Renderer {
    gpu: Gpu,
    selection: ShaderSelection,
    pipelines: HashMap<PipelineKey, Program>,
    /// Descriptor sets by pipeline and bound cube (they point at `uniforms`).
    sets: HashMap<(PipelineKey, Option<CubeKey>), DescriptorSet>,
    /// The per-frame uniform block, rewritten by every recorded frame (device-local,
    /// updated from the command buffer).
    uniforms: Buffer,
    /// One [`GpuMaterial`] per object, rewritten by every recorded frame; grown (and the
    /// descriptor sets rebuilt) only when a scene has more objects than it holds.
    materials: Buffer,
    material_capacity: usize,
    /// Replaced buffers and sets, kept until the renderer is dropped: a caller's command
    /// buffer in flight may still use them.
    retired: Vec<(Buffer, Vec<DescriptorSet>)>,
    /// ambit's depth image for [`Renderer::record`] when the caller brings none.
    record_depth: Option<Image>,
    retired_images: Vec<Image>,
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
                    vk::BufferUsageFlags::UNIFORM_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
                    MemoryLocation::GpuOnly,
                ),
            )?,
            materials: Self::materials_buffer(gpu, 64)?,
            material_capacity: 64,
            retired: Vec::new(),
            record_depth: None,
            retired_images: Vec::new(),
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
                vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuOnly,
            ),
        )
    }

    /// Every object's material, packed; grows the buffer (retiring it and the descriptor
    /// sets that point at it) when the scene has more objects than it holds.
    fn materials_for(&mut self, scene: &Scene) -> Result<Vec<GpuMaterial>, RenderError> {
        let needed = scene.objects.len().max(1);
        if needed > self.material_capacity {
            let capacity = needed.next_power_of_two();
            let sets = self.sets.drain().map(|(_, s)| s).collect();
            let old = std::mem::replace(
                &mut self.materials,
                Self::materials_buffer(&self.gpu, capacity)?,
            );
            self.retired.push((old, sets));
            self.material_capacity = capacity;
        }
        Ok(scene
            .objects
            .iter()
            .map(|o| GpuMaterial::new(&o.material))
            .collect())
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
                    color_format: key.color,
                    depth_format: key.depth,
                },
            )?;
            log::debug!(
                "forward pipeline {} ({:?}, depth {:?}): created in {:.2} ms",
                fragment.variant,
                key.color,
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

    /// Uploads what `scene` needs on the GPU (meshes, the irradiance cube, filtered if the
    /// ambient asks for it) ahead of the first frame. [`Renderer::record`] and the render
    /// calls do this on first need; the upload and the filter submit on the queue and wait,
    /// so a caller that records into its own command buffers may call this at load time to
    /// keep its frame loop free of waits.
    pub fn prepare(&mut self, scene: &Scene) -> Result<(), RenderError> {
        if scene.lights.len() > MAX_LIGHTS {
            return Err(RenderError::TooManyLights(scene.lights.len()));
        }
        for o in &scene.objects {
            self.upload_mesh(&o.name, &o.mesh)?;
        }
        self.prepare_ambient(&scene.ambient)?;
        Ok(())
    }

    /// Prepares one frame of `scene` into a colour target of `color` format and `extent`;
    /// `depth`: the caller's depth format, else ambit's when the scene needs depth.
    fn setup(
        &mut self,
        scene: &Scene,
        options: &FrameOptions,
        color: vk::Format,
        depth: Option<vk::Format>,
        (width, height): (u32, u32),
    ) -> Result<FrameSetup, RenderError> {
        self.prepare(scene)?;
        let mut plan = Self::plan_with(scene, options, |i| {
            self.meshes[&Arc::as_ptr(&scene.objects[i].mesh)].1.convex
        });
        let (packed, cube_key) = self.prepare_ambient(&scene.ambient)?;
        let depth = depth.or(plan.depth.then_some(DEPTH_FORMAT));
        plan.depth = depth.is_some();
        let key = PipelineKey {
            fragment: plan.variant.module,
            color,
            depth,
        };
        self.pipeline(key, plan.variant.module)?;
        let materials = self.materials_for(scene)?;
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
        let uniforms =
            FrameUniforms::with_packed_ambient(&scene.camera, width, height, &scene.lights, packed);
        let b = scene.background;
        Ok(FrameSetup {
            plan,
            key,
            set_key,
            uniforms,
            materials,
            clear: [b.x, b.y, b.z, 0.0],
        })
    }

    /// Records the frame's uniform and material updates (outside any render pass).
    fn record_updates<'a>(&'a self, rec: &mut Recorder<'a>, setup: &FrameSetup) {
        let buffers = [&self.uniforms, &self.materials];
        let to_dst: Vec<_> = buffers
            .iter()
            .map(|b| (*b, BufferState::ShaderRead, BufferState::TransferDst))
            .collect();
        rec.barrier(&[], &to_dst);
        rec.update_buffer(&self.uniforms, 0, bytemuck::bytes_of(&setup.uniforms));
        rec.update_buffer(&self.materials, 0, bytemuck::cast_slice(&setup.materials));
        let to_read: Vec<_> = buffers
            .iter()
            .map(|b| (*b, BufferState::TransferDst, BufferState::ShaderRead))
            .collect();
        rec.barrier(&[], &to_read);
    }

    /// Records the forward pass into attachments already in their attachment states.
    fn record_draws<'a>(
        &'a self,
        rec: &mut Recorder<'a>,
        setup: &FrameSetup,
        scene: &'a Scene,
        color: Attachment<'a>,
        depth: Option<Attachment<'a>>,
    ) {
        let program = &self.pipelines[&setup.key];
        let set = &self.sets[&setup.set_key];
        rec.begin_rendering_to(color, setup.clear, depth);
        rec.bind_program(program);
        rec.bind_set(set);
        let mut cull: Option<bool> = None;
        let mut bound: Option<*const Mesh> = None;
        for (index, o) in scene.objects.iter().enumerate() {
            let mesh_key = Arc::as_ptr(&o.mesh);
            let (_, mesh) = &self.meshes[&mesh_key];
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
    }

    /// Records a frame of `scene` into the caller's command buffer and image: the frame's
    /// uniform and material updates, a barrier taking the colour (and depth) image from its
    /// declared state to the attachment layout, the forward pass (cleared to the scene's
    /// background, alpha 0), and a barrier into the declared final state. Nothing is
    /// submitted and nothing waits: the caller submits `cmd` on the queue it gave
    /// [`Gpu::from_raw`], and may record the next frame before this one completes (each
    /// recording carries its own uniforms). The projection's aspect ratio is the target's;
    /// `scene.width` and `scene.height` are not used.
    ///
    /// The first frame of a scene (or of a new target format) uploads meshes, builds the
    /// pipeline and may filter the irradiance cube, which submits and waits on the queue:
    /// call [`Renderer::prepare`] first to do that at a time of the caller's choosing.
    ///
    /// Barriers, in recording order (all `synchronization2`, no `ALL_COMMANDS`):
    /// 1. uniforms and materials: shader read → transfer write (`vkCmdUpdateBuffer`) →
    ///    vertex/fragment shader read;
    /// 2. colour: `target.color.from` → `COLOR_ATTACHMENT_OPTIMAL` (colour attachment
    ///    output, read + write); depth likewise into `DEPTH_ATTACHMENT_OPTIMAL` (early + late
    ///    fragment tests), ambit's own depth image from `UNDEFINED`;
    /// 3. after the pass: colour attachment → `target.color.to`, depth → `target.depth.to`.
    pub fn record(
        &mut self,
        scene: &Scene,
        cmd: &mut ExternalCommandBuffer,
        target: &RenderTarget<'_>,
    ) -> Result<FramePlan, RenderError> {
        let format = target.check()?;
        let extent = target.color.image.extent();
        let options = FrameOptions {
            selection: self.selection,
            format,
        };
        let setup = self.setup(
            scene,
            &options,
            target.color.image.format(),
            target.depth.map(|d| d.image.format()),
            (extent.width, extent.height),
        )?;
        if target.depth.is_none() && setup.plan.depth {
            let fits = self
                .record_depth
                .as_ref()
                .is_some_and(|d| d.width() == extent.width && d.height() == extent.height);
            if !fits {
                let image = Image::new(
                    &self.gpu,
                    &ImageDesc::new_2d(
                        "record depth",
                        DEPTH_FORMAT,
                        extent.width,
                        extent.height,
                        vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
                    ),
                )?;
                if let Some(old) = self.record_depth.replace(image) {
                    self.retired_images.push(old);
                }
            }
        }
        let own_depth = (target.depth.is_none() && setup.plan.depth)
            .then(|| self.record_depth.as_ref().expect("created above"));
        let color_state = ExternalState::from(ImageState::ColorAttachment);
        let depth_state = ExternalState::from(ImageState::DepthAttachment);
        let this = &*self;
        this.gpu.record_into(cmd, |rec| {
            this.record_updates(rec, &setup);
            rec.external_barrier(target.color.image, target.color.from, color_state);
            let depth = match (&target.depth, own_depth) {
                (Some(d), _) => {
                    rec.external_barrier(d.image, d.from, depth_state);
                    Some(Attachment::External(d.image))
                }
                (None, Some(own)) => {
                    // From the tracked state: after the first frame, a depth-to-depth barrier
                    // orders this frame's depth writes after the previous frame's (frames may
                    // be in flight together).
                    rec.transition(&[(own, ImageState::DepthAttachment)], &[]);
                    Some(Attachment::Own(own))
                }
                (None, None) => None,
            };
            this.record_draws(
                rec,
                &setup,
                scene,
                Attachment::External(target.color.image),
                depth,
            );
            rec.external_barrier(target.color.image, color_state, target.color.to);
            if let Some(d) = &target.depth {
                rec.external_barrier(d.image, depth_state, d.to);
            }
            Ok(())
        })?;
        Ok(setup.plan)
    }

    fn frame_pass(
        &mut self,
        scene: &Scene,
        options: &FrameOptions,
        read_back: bool,
    ) -> Result<FramePlan, RenderError> {
        // The offscreen target's format and depth follow the plan (depth only when needed).
        self.prepare(scene)?;
        let needs_depth = Self::plan_with(scene, options, |i| {
            self.meshes[&Arc::as_ptr(&scene.objects[i].mesh)].1.convex
        })
        .depth;
        self.targets(scene.width, scene.height, options.format, needs_depth)?;
        let setup = self.setup(
            scene,
            options,
            options.format.vk(),
            needs_depth.then_some(DEPTH_FORMAT),
            (scene.width, scene.height),
        )?;
        let targets = self.targets.as_ref().expect("targets prepared above");
        let timestamps = self.timestamps.as_ref();
        let this = &*self;
        self.gpu.submit("forward frame", |rec| {
            if let Some(ts) = timestamps {
                rec.reset_timestamps(ts);
                rec.write_timestamp(ts, 0, vk::PipelineStageFlags2::TOP_OF_PIPE);
            }
            this.record_updates(rec, &setup);
            targets.begin(rec);
            this.record_draws(
                rec,
                &setup,
                scene,
                Attachment::Own(&targets.color),
                targets.depth.as_ref().map(Attachment::Own),
            );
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
        Ok(setup.plan)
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
