//! The renderer, a conductor over named parts: it puts a scene on the GPU
//! ([`super::resident`]), plans the frame once ([`super::plan`]), records the forward pass
//! ([`super::forward`]) into its own offscreen target and reads the frame back
//! ([`super::targets`]), or into a caller's checked command buffer and image
//! ([`Renderer::record`], [`super::render_target`]); then it evicts what no longer needs to
//! stay on the GPU and destroys what the GPU is past ([`super::deletion`]).
//!
//! A steady-state frame allocates nothing on the GPU: pipelines, descriptor sets, meshes,
//! irradiance cubes and targets are made on first need and kept while frames use them.
#![forbid(unsafe_code)]

use ash::vk;

use super::convexity::is_convex;
use super::deletion::DeletionQueue;
use super::error::RenderError;
use super::features::{ShaderSelection, TargetFormat};
use super::forward::{Draw, ForwardFrame, ForwardPass, FrameInputs};
use super::gpu_layout::FrameUniforms;
use super::plan::{plan, FrameOptions, FramePlan};
use super::render_target::RenderTarget;
use super::resident::{CacheLimits, ResidentScene};
use super::targets::{Targets, DEPTH_FORMAT};
use super::volume::Volumes;
use crate::frame::{DisplayImage, Frame};
use std::borrow::Cow;

use crate::scene::{Ambient, Scene, MAX_LIGHTS};
use crate::vk::sync::ImageState;
use crate::vk::{
    Attachment, Buffer, ExternalCommandBuffer, ExternalState, Gpu, Image, ImageDesc, TimestampPool,
    UsePoint,
};

mod bake;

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

/// What a renderer holds on the GPU now ([`Renderer::resource_stats`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ResourceStats {
    /// Meshes (a vertex and an index buffer each).
    pub meshes: usize,
    /// Irradiance cubes, uploaded or filtered (the empty cube not counted).
    pub cubes: usize,
    /// Bytes of the meshes' buffers and the cubes' images.
    pub resident_bytes: u64,
    /// Forward pipelines (one per fragment variant and attachment formats used).
    pub pipelines: usize,
    /// Descriptor sets of the forward pass (one per pipeline and cube used).
    pub descriptor_sets: usize,
    /// Objects evicted or replaced but not destroyed yet: the GPU may not be past them.
    pub retired: usize,
    /// Frames rendered or recorded so far.
    pub frames: u64,
}

/// Renders scenes offscreen on one [`Gpu`], or records them into a caller's command buffer
/// and image ([`Renderer::record`]).
///
/// Memory stays bounded however many scenes it draws: meshes and cubes of scenes that were
/// dropped are evicted after the next frame, and beyond [`CacheLimits`] the least recently
/// drawn go too ([`Renderer::set_cache_limits`]). What a frame recorded into a caller's
/// command buffer used is destroyed only after the caller declares that recording complete
/// ([`Gpu::recordings_completed`]), or with the renderer.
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
/// // The floor and the three balls share two meshes; no cube (the ambient is a model).
/// let stats = renderer.resource_stats();
/// assert_eq!((stats.meshes, stats.cubes, stats.frames), (2, 0, 1));
/// drop((renderer, gpu));
/// assert_eq!(log.errors() + log.warnings(), 0);
/// # Ok(())
/// # }
/// ```
pub struct Renderer {
    gpu: Gpu,
    selection: ShaderSelection,
    forward: ForwardPass,
    resident: ResidentScene,
    /// Probe volumes baked and uploaded.
    volumes: Volumes,
    deletions: DeletionQueue,
    /// The offscreen target of [`Renderer::render`] and [`Renderer::draw`]: used by ambit's
    /// own (waited-for) submissions only, so a replaced one is dropped at once.
    targets: Option<Targets>,
    /// Whether `targets` holds a frame read back since they were (re)created.
    read: bool,
    /// ambit's depth image for [`Renderer::record`] when the caller brings none, and the
    /// last recording that used it.
    record_depth: Option<(Image, UsePoint)>,
    timestamps: Option<TimestampPool>,
    last_times: PassTimes,
    /// Frames begun so far: the clock by which the resident scene evicts.
    clock: u64,
    /// Whether bakes read their captures back ([`Renderer::keep_bake_captures`]).
    keep_captures: bool,
    /// Whether frames are read back in place where the device allows it
    /// ([`Renderer::set_read_in_place`]).
    read_in_place: bool,
}

impl Renderer {
    /// A renderer on `gpu` using specialized shaders.
    pub fn new(gpu: &Gpu) -> Result<Renderer, RenderError> {
        Self::with_selection(gpu, ShaderSelection::Specialized)
    }

    /// A renderer whose [`Renderer::render`] uses `selection`.
    pub fn with_selection(gpu: &Gpu, selection: ShaderSelection) -> Result<Renderer, RenderError> {
        Ok(Renderer {
            gpu: gpu.clone(),
            selection,
            forward: ForwardPass::new(gpu)?,
            resident: ResidentScene::new(gpu)?,
            volumes: Volumes::default(),
            deletions: DeletionQueue::default(),
            targets: None,
            read: false,
            record_depth: None,
            timestamps: TimestampPool::new(gpu, 3)?,
            last_times: PassTimes::default(),
            clock: 0,
            keep_captures: false,
            read_in_place: true,
        })
    }

    /// The GPU this renderer draws on.
    pub fn gpu(&self) -> &Gpu {
        &self.gpu
    }

    /// GPU times of the passes of the last rendered frame.
    pub fn last_pass_times(&self) -> &PassTimes {
        &self.last_times
    }

    /// What the renderer holds on the GPU now.
    pub fn resource_stats(&self) -> ResourceStats {
        ResourceStats {
            meshes: self.resident.meshes(),
            cubes: self.resident.cubes(),
            resident_bytes: self.resident.bytes(),
            pipelines: self.forward.pipelines(),
            descriptor_sets: self.forward.descriptor_sets(),
            retired: self.deletions.len(),
            frames: self.clock,
        }
    }

    /// Whether the specialized variants compile the scene's materials and lights into their
    /// pipelines, one pipeline per material, when it has at most
    /// [`BAKED_MATERIALS`](super::BAKED_MATERIALS) of them (the default, fastest for frames of
    /// a scene that holds still), or read them from uniforms. Turn it off when the lights or
    /// materials change every frame: each change otherwise compiles new pipelines (tens of
    /// milliseconds on llvmpipe). The scene's ambient is compiled in either way. Frames differ
    /// between the two settings by f32 rounding; takes effect from the next frame.
    pub fn set_compile_in_scene(&mut self, on: bool) {
        self.forward.set_compile_in_scene(on);
    }

    /// Whether frames are read back in place where the device allows it (the default: a CPU
    /// device's colour target is then a host-readable linear image, and no copy into a
    /// buffer is made, [`crate::vk::InPlaceTarget`]), or always through that copy. The same
    /// frames either way, bit for bit; takes effect from the next frame.
    pub fn set_read_in_place(&mut self, on: bool) {
        if on != self.read_in_place {
            self.read_in_place = on;
            self.targets = None;
            self.read = false;
        }
    }

    /// Whether the last frame's target is read in place (see [`Renderer::set_read_in_place`]).
    pub fn reads_in_place(&self) -> bool {
        self.targets.as_ref().is_some_and(Targets::reads_in_place)
    }

    /// How many meshes and cubes (and bytes of them) of scenes still alive stay on the GPU
    /// between frames (applied after the next frame).
    pub fn set_cache_limits(&mut self, limits: CacheLimits) {
        self.resident.set_limits(limits);
    }

    /// What [`Renderer::draw`] would run for `scene` with `options` (no GPU work).
    pub fn plan(scene: &Scene, options: &FrameOptions) -> FramePlan {
        plan(scene, options, |i| is_convex(&scene.objects[i].mesh))
    }

    /// The plan of a frame of `scene`, with the convexity computed at upload (prepared).
    fn plan_prepared(&self, scene: &Scene, options: &FrameOptions) -> FramePlan {
        plan(scene, options, |i| {
            self.resident.mesh(&scene.objects[i].mesh).convex
        })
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
        self.frame_pass(scene, options, FrameOut::ReadBack)
    }

    /// Renders `scene` without reading it back (what a benchmark frame measures).
    pub fn draw(
        &mut self,
        scene: &Scene,
        options: &FrameOptions,
    ) -> Result<FramePlan, RenderError> {
        self.frame_pass(scene, options, FrameOut::Keep)
    }

    /// Renders `scene` and copies the frame (RGBA32F, tightly packed rows) into `buffer` at
    /// byte `offset`, without reading it back: a probe capture of the GPU bake.
    pub(crate) fn render_into(
        &mut self,
        scene: &Scene,
        options: &FrameOptions,
        buffer: &Buffer,
        offset: u64,
    ) -> Result<FramePlan, RenderError> {
        self.frame_pass(scene, options, FrameOut::CopyTo(buffer, offset))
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
    /// ambient asks for it) ahead of the first frame, and destroys what the GPU is past.
    /// [`Renderer::record`] and the render calls do this on first need; the upload and the
    /// filter submit on the queue and wait, so a caller that records into its own command
    /// buffers may call this at load time to keep its frame loop free of waits. What is
    /// prepared stays through the next frame, and after it while it is drawn or within the
    /// [`CacheLimits`].
    ///
    /// A probe volume still to bake ([`Ambient::Bake`]) is baked here, once per
    /// `Arc<ProbeBake>`, with this renderer's forward pass ([`Renderer::bake`]).
    pub fn prepare(&mut self, scene: &Scene) -> Result<(), RenderError> {
        if scene.lights.len() > MAX_LIGHTS {
            return Err(RenderError::TooManyLights(scene.lights.len()));
        }
        self.bake(scene)?;
        let scene = self.shaded(scene);
        self.deletions.collect(&self.gpu);
        self.resident.prepare(&scene, self.clock)
    }

    /// `scene` with the ambient its frames shade with: a baked volume in place of the bake,
    /// a one-probe volume as its model (borrowed when nothing changes). Baked first.
    fn shaded<'s>(&self, scene: &'s Scene) -> Cow<'s, Scene> {
        match (&scene.ambient, self.volumes.effective(&scene.ambient)) {
            (Ambient::Bake(_) | Ambient::Volume(_), Some(ambient)) => Cow::Owned(Scene {
                ambient,
                objects: scene.objects.clone(),
                lights: scene.lights.clone(),
                ambient_auto: scene.ambient_auto.clone(),
                ..*scene
            }),
            _ => Cow::Borrowed(scene),
        }
    }

    /// Prepares the forward pass's part of a frame of `scene` into a colour target of
    /// `color` format, `depth` format (if any) and `extent`.
    fn forward_frame(
        &mut self,
        scene: &Scene,
        plan: &FramePlan,
        (color, depth): (vk::Format, Option<vk::Format>),
        (width, height): (u32, u32),
    ) -> Result<ForwardFrame, RenderError> {
        let (packed, cube_id, cube) = self.resident.ambient(&scene.ambient);
        let volume = match &scene.ambient {
            Ambient::Volume(v) => Some(self.volumes.upload(&self.gpu, v)?),
            _ => None,
        };
        let inputs = FrameInputs {
            fragment: plan.variant.module,
            color,
            depth,
            cube: (cube_id, cube),
            volume,
            uniforms: FrameUniforms::with_packed_ambient(
                &scene.camera,
                width,
                height,
                &scene.lights,
                packed,
            ),
            scene,
        };
        Ok(self
            .forward
            .prepare(&self.gpu, &inputs, &mut self.deletions)?)
    }

    /// After the frame recorded at `point`: notes the uses, evicts, destroys what the GPU is
    /// past, and advances the clock.
    fn finish_frame(&mut self, scene: &Scene, frame: &ForwardFrame, point: UsePoint) {
        self.resident.mark_used(scene, point);
        if let Ambient::Volume(v) = &scene.ambient {
            self.volumes.mark_used(v, point);
        }
        self.forward.mark_used(frame, point);
        self.forward.evict(&mut self.deletions);
        let evicted = self.resident.evict(self.clock, &mut self.deletions);
        self.forward.forget_cubes(&evicted, &mut self.deletions);
        let evicted = self.volumes.evict(&mut self.deletions);
        self.forward.forget_volumes(&evicted, &mut self.deletions);
        self.deletions.collect(&self.gpu);
        self.clock += 1;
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
    /// What this recording uses and the renderer later evicts (a dropped scene's meshes, a
    /// replaced depth image) is destroyed only once the caller has declared the recording
    /// complete ([`Gpu::recordings_completed`] with [`Gpu::recordings`] read after this call),
    /// otherwise when the renderer is dropped.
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
        let extent = target.extent();
        let options = FrameOptions {
            selection: self.selection,
            format,
        };
        self.prepare(scene)?;
        let shaded = self.shaded(scene);
        let scene = &*shaded;
        let mut plan = self.plan_prepared(scene, &options);
        let own_depth = target.depth.is_none() && plan.depth;
        plan.depth |= target.depth.is_some();
        if own_depth {
            self.fit_record_depth(extent)?;
        }
        let depth_format = match &target.depth {
            Some(d) => Some(d.image.format()),
            None => own_depth.then_some(DEPTH_FORMAT),
        };
        let frame = self.forward_frame(
            scene,
            &plan,
            (target.color.image.format(), depth_format),
            extent,
        )?;
        let own = match (&self.record_depth, own_depth) {
            (Some((image, _)), true) => Some(image),
            _ => None,
        };
        let draws = draws(&self.resident, scene);
        let forward = &self.forward;
        let color_state = ExternalState::from(ImageState::ColorAttachment);
        let depth_state = ExternalState::from(ImageState::DepthAttachment);
        let point = self.gpu.record_into(cmd, |rec| {
            forward.record(rec, &frame, &draws, |rec| {
                rec.external_barrier(target.color.image, target.color.from, color_state);
                let depth = match (&target.depth, own) {
                    (Some(d), _) => {
                        rec.external_barrier(d.image, d.from, depth_state);
                        Some(Attachment::External(d.image))
                    }
                    (None, Some(own)) => {
                        // From the tracked state: after the first frame, a depth-to-depth
                        // barrier orders this frame's depth writes after the previous
                        // frame's (frames may be in flight together).
                        rec.transition(&[(own, ImageState::DepthAttachment)], &[]);
                        Some(Attachment::Own(own))
                    }
                    (None, None) => None,
                };
                (Attachment::External(target.color.image), depth)
            });
            rec.external_barrier(target.color.image, color_state, target.color.to);
            if let Some(d) = &target.depth {
                rec.external_barrier(d.image, depth_state, d.to);
            }
            Ok(rec.use_point())
        })?;
        if let (Some((_, used)), true) = (&mut self.record_depth, own_depth) {
            *used = used.merge(point);
        }
        self.finish_frame(scene, &frame, point);
        Ok(plan)
    }

    /// Makes ambit's depth image for [`Renderer::record`] `extent` in size, retiring the
    /// old one.
    fn fit_record_depth(&mut self, (width, height): (u32, u32)) -> Result<(), RenderError> {
        let fits = self
            .record_depth
            .as_ref()
            .is_some_and(|(d, _)| d.width() == width && d.height() == height);
        if !fits {
            let image = Image::new(
                &self.gpu,
                &ImageDesc::new_2d(
                    "record depth",
                    DEPTH_FORMAT,
                    width,
                    height,
                    vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
                ),
            )?;
            if let Some((old, used)) = self.record_depth.replace((image, UsePoint::NONE)) {
                self.deletions.retire(used, old);
            }
        }
        Ok(())
    }

    /// Makes the offscreen targets fit a frame (dropping the old ones: only ambit's own
    /// submissions, all complete, used them).
    fn fit_targets(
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
            self.targets = Some(Targets::new(
                &self.gpu,
                width,
                height,
                format,
                depth,
                self.read_in_place,
            )?);
        }
        Ok(())
    }

    fn frame_pass(
        &mut self,
        scene: &Scene,
        options: &FrameOptions,
        out: FrameOut<'_>,
    ) -> Result<FramePlan, RenderError> {
        let read_back = matches!(out, FrameOut::ReadBack);
        self.prepare(scene)?;
        let shaded = self.shaded(scene);
        let scene = &*shaded;
        // The offscreen target's format and depth follow the plan (depth only when needed).
        let plan = self.plan_prepared(scene, options);
        self.fit_targets(scene.width, scene.height, options.format, plan.depth)?;
        let frame = self.forward_frame(
            scene,
            &plan,
            (options.format.vk(), plan.depth.then_some(DEPTH_FORMAT)),
            (scene.width, scene.height),
        )?;
        let targets = self.targets.as_ref().expect("targets fitted above");
        let timestamps = self.timestamps.as_ref();
        let draws = draws(&self.resident, scene);
        let forward = &self.forward;
        let point = self.gpu.submit("forward frame", |rec| {
            if let Some(ts) = timestamps {
                rec.reset_timestamps(ts);
                rec.write_timestamp(ts, 0, vk::PipelineStageFlags2::TOP_OF_PIPE);
            }
            forward.record(rec, &frame, &draws, |rec| {
                targets.begin(rec);
                (
                    Attachment::Own(&targets.color),
                    targets.depth.as_ref().map(Attachment::Own),
                )
            });
            if let Some(ts) = timestamps {
                rec.write_timestamp(ts, 1, vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT);
            }
            if read_back {
                targets.record_readback(rec);
                if let Some(ts) = timestamps {
                    rec.write_timestamp(ts, 2, vk::PipelineStageFlags2::COPY);
                }
            }
            if let FrameOut::CopyTo(buffer, offset) = out {
                targets.record_copy(rec, buffer, offset);
            }
            Ok(rec.use_point())
        })?;
        self.read = read_back;
        if let Some(ts) = timestamps {
            let t = ts.read_ns(if read_back { 3 } else { 2 })?;
            let mut passes = vec![("forward", (t[1] - t[0]) / 1e6)];
            if read_back {
                passes.push(("readback", (t[2] - t[1]) / 1e6));
            }
            if crate::trace::gpu_listening() {
                self.trace_passes(&passes, &t, point.submission())?;
            }
            self.last_times = PassTimes { passes };
        }
        self.finish_frame(scene, &frame, point);
        Ok(plan)
    }
}

/// Where a frame of [`Renderer::frame_pass`] goes after the forward pass.
enum FrameOut<'b> {
    /// Stays in the target (a benchmark frame).
    Keep,
    /// Read back to the host.
    ReadBack,
    /// Copied into a buffer at a byte offset (a probe capture).
    CopyTo(&'b Buffer, u64),
}

impl Renderer {
    /// Emits the GPU time of each pass of submission `submission` (timestamps `t`, pass `i`
    /// from `t[i]` to `t[i + 1]`) on the host clock, for the trace.
    fn trace_passes(
        &self,
        passes: &[(&'static str, f64)],
        t: &[f64],
        submission: u64,
    ) -> Result<(), RenderError> {
        let names: Vec<&'static str> = passes.iter().map(|(name, _)| *name).collect();
        Ok(super::pass_timer::emit_passes(
            &self.gpu, &names, t, submission,
        )?)
    }
}

/// The draws of `scene`'s objects, in order, from their meshes on the GPU (prepared).
fn draws<'a>(resident: &'a ResidentScene, scene: &Scene) -> Vec<Draw<'a>> {
    scene
        .objects
        .iter()
        .map(|o| Draw {
            mesh: resident.mesh(&o.mesh),
            transform: o.transform,
            two_sided: o.two_sided,
        })
        .collect()
}
