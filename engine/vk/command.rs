//! Command recording and synchronous submission.

use ash::vk;

use super::descriptor::DescriptorSet;
use super::device::{Counters, Gpu, Shared};
use super::error::{Check, VkError};
use super::external::{ExternalCommandBuffer, ExternalImage, ExternalState};
use super::pipeline::Program;
use super::query::TimestampPool;
use super::resources::{texel_size, Buffer, Image};
use super::sync::{buffer_barrier, image_barrier, BufferState, ImageState, StateTracker};
use super::timeline::UsePoint;

/// Records one submission (or into a caller's command buffer). Borrows every resource it
/// records for `'a`, so none can be dropped before [`Gpu::submit`] has waited for the work.
///
/// It tracks the state of each of ambit's [`Image`]s: a barrier's declared `from` state is
/// checked against the state the image is in (a mismatch panics naming the image: a
/// programming error), [`Recorder::transition`] needs no `from` at all, and copies and
/// attachments check that their image is in the state they use. The final states are
/// committed to the images when the submission completes (or the caller's recording ends).
pub struct Recorder<'a> {
    shared: &'a Shared,
    cb: vk::CommandBuffer,
    bound: Option<(
        vk::PipelineBindPoint,
        vk::PipelineLayout,
        vk::ShaderStageFlags,
    )>,
    tracker: StateTracker,
    images: Vec<&'a Image>,
    point: UsePoint,
    _borrows: std::marker::PhantomData<&'a ()>,
}

/// A colour or depth attachment: one of ambit's images or one of the caller's.
#[derive(Clone, Copy)]
pub enum Attachment<'a> {
    /// ambit's image (tracked: it must be in the attachment state).
    Own(&'a Image),
    /// The caller's image, in the attachment layout by the caller's or ambit's barrier.
    External(&'a ExternalImage),
}

impl Attachment<'_> {
    fn view_extent(&self) -> (vk::ImageView, vk::Extent2D) {
        match self {
            Attachment::Own(i) => (
                i.view,
                vk::Extent2D {
                    width: i.width(),
                    height: i.height(),
                },
            ),
            Attachment::External(e) => (e.view, e.extent()),
        }
    }
}

impl Gpu {
    /// Records into the caller's command buffer with `record` (nothing is submitted: the
    /// caller submits and synchronises). The image states the recording leaves are committed
    /// when `record` succeeds; when it fails they are reset to `Undefined` and the command
    /// buffer holds a partial recording the caller must discard.
    pub fn record_into<'a, T>(
        &'a self,
        cmd: &'a mut ExternalCommandBuffer,
        record: impl FnOnce(&mut Recorder<'a>) -> Result<T, VkError>,
    ) -> Result<T, VkError> {
        let serial = self.shared.timeline.begin_recording();
        let mut rec = Recorder::new(&self.shared, cmd.raw, UsePoint::of_recording(serial));
        let result = record(&mut rec);
        rec.commit(result.is_ok());
        result
    }
}

impl Gpu {
    /// Records commands with `record`, submits them and waits for completion.
    pub fn submit<'a, T>(
        &'a self,
        label: &str,
        record: impl FnOnce(&mut Recorder<'a>) -> Result<T, VkError>,
    ) -> Result<T, VkError> {
        let shared = &*self.shared;
        let device = &shared.device;
        let mut state = shared
            .command_pool
            .lock()
            .unwrap_or_else(|p| p.into_inner());
        // Reuse the idle command buffer and fence of the last submission, or make them.
        let (cb, fence) = match state.spare.take() {
            Some(pair) => pair,
            None => {
                let alloc = vk::CommandBufferAllocateInfo::default()
                    .command_pool(state.pool)
                    .level(vk::CommandBufferLevel::PRIMARY)
                    .command_buffer_count(1);
                // SAFETY: the pool is externally synchronized by its mutex, held until the end.
                let cb = unsafe { device.allocate_command_buffers(&alloc) }
                    .check("vkAllocateCommandBuffers")?[0];
                Counters::bump(&shared.counters.command_buffers);
                // SAFETY: valid device.
                match unsafe { device.create_fence(&vk::FenceCreateInfo::default(), None) } {
                    Ok(f) => {
                        Counters::bump(&shared.counters.fences);
                        (cb, f)
                    }
                    Err(e) => {
                        // SAFETY: never submitted.
                        unsafe { device.free_command_buffers(state.pool, &[cb]) };
                        return Err(VkError::from_result("vkCreateFence", e));
                    }
                }
            }
        };
        // Numbered under the pool's lock (submission order); complete on every way out, when
        // nothing of it can run any more (waited for, never submitted, or waited idle).
        let serial = shared.timeline.begin_submission();
        let _complete = CompleteOnExit { shared, serial };
        // The trace's spans (`ambit::trace`): the submission around its record, submit and
        // wait; GPU pass events name the submission they ran in by its number.
        let _span = tracing::info_span!("submission", label, submission = serial).entered();
        let recording = tracing::info_span!("phase", label = "record").entered();
        let pool = state.pool;
        let discard = |cb, fence| {
            // SAFETY: the buffer is not pending (never submitted, or waited for, or the device
            // is idle after an error); the fence is not in use by a pending submission.
            unsafe {
                device.free_command_buffers(pool, &[cb]);
                device.destroy_fence(fence, None);
            }
        };
        shared.set_name(cb, label);
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: the buffer is initial or executable-and-idle; the pool was created with
        // RESET_COMMAND_BUFFER, so beginning resets it implicitly.
        if let Err(e) = unsafe { device.begin_command_buffer(cb, &begin) } {
            discard(cb, fence);
            return Err(VkError::from_result("vkBeginCommandBuffer", e));
        }
        let mut rec = Recorder::new(shared, cb, UsePoint::of_submission(serial));
        let result = record(&mut rec);
        // SAFETY: the buffer is in the recording state.
        let ended = unsafe { device.end_command_buffer(cb) };
        drop(recording);
        let value = match (result, ended) {
            (Ok(v), Ok(())) => v,
            (Err(e), _) => {
                rec.commit(false);
                discard(cb, fence);
                return Err(e);
            }
            (Ok(_), Err(e)) => {
                rec.commit(false);
                discard(cb, fence);
                return Err(VkError::from_result("vkEndCommandBuffer", e));
            }
        };
        let cbs = [cb];
        let submit = vk::SubmitInfo::default().command_buffers(&cbs);
        let queue = shared.queue.lock().unwrap_or_else(|p| p.into_inner());
        let submitting = tracing::info_span!("phase", label = "submit").entered();
        // SAFETY: the queue is externally synchronized by its mutex; the command buffer is
        // executable; the fence is unsignalled; we wait on it before reusing anything.
        let outcome = unsafe { device.queue_submit(*queue, &[submit], fence) }
            .check("vkQueueSubmit")
            .and_then(|()| {
                drop(submitting);
                let _wait = tracing::info_span!("phase", label = "wait").entered();
                // SAFETY: the fence was just submitted with the work.
                let waited = unsafe { device.wait_for_fences(&[fence], true, u64::MAX) }
                    .check("vkWaitForFences");
                *shared.last_fence.lock().unwrap_or_else(|p| p.into_inner()) =
                    Some(std::time::Instant::now());
                waited
            });
        drop(queue);
        // SAFETY: the submission has completed, so the fence can be reset.
        let reset =
            outcome.and_then(|()| unsafe { device.reset_fences(&[fence]) }.check("vkResetFences"));
        rec.commit(reset.is_ok());
        match reset {
            Ok(()) => {
                state.spare = Some((cb, fence));
                Ok(value)
            }
            Err(e) => {
                // SAFETY: wait for whatever may still run before freeing what it uses: the
                // whole device when it is ambit's, else only ambit's queue (a caller's other
                // queues are none of ambit's business).
                let _ = unsafe {
                    if shared.owns_device {
                        device.device_wait_idle()
                    } else {
                        let queue = shared.queue.lock().unwrap_or_else(|p| p.into_inner());
                        device.queue_wait_idle(*queue)
                    }
                };
                discard(cb, fence);
                Err(e)
            }
        }
    }
}

/// Marks a submission complete when [`Gpu::submit`] returns (or unwinds).
struct CompleteOnExit<'s> {
    shared: &'s Shared,
    serial: u64,
}

impl Drop for CompleteOnExit<'_> {
    fn drop(&mut self) {
        self.shared.timeline.complete_submission(self.serial);
    }
}

/// A copy between an image and a buffer with an explicit row pitch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RowPitch {
    /// Bytes from the start of one row to the next in the buffer.
    pub bytes: u32,
}

impl RowPitch {
    /// The tightly packed pitch rounded up to `align` bytes (`align` a multiple of the texel size).
    pub fn aligned(image: &Image, align: u32) -> RowPitch {
        let tight = image.width() * texel_size(image.desc().format);
        RowPitch {
            bytes: tight.div_ceil(align) * align,
        }
    }
}

impl<'a> Recorder<'a> {
    fn new(shared: &'a Shared, cb: vk::CommandBuffer, point: UsePoint) -> Recorder<'a> {
        Recorder {
            shared,
            cb,
            bound: None,
            tracker: StateTracker::default(),
            images: Vec::new(),
            point,
            _borrows: std::marker::PhantomData,
        }
    }

    /// Stores the tracked final states in the images (`Undefined` when the work failed).
    fn commit(&mut self, ok: bool) {
        for image in self.images.drain(..) {
            let state = if ok {
                self.tracker.current(image.id(), image.state())
            } else {
                ImageState::Undefined
            };
            image.set_state(state);
        }
        self.tracker = StateTracker::default();
    }

    fn device(&self) -> &ash::Device {
        &self.shared.device
    }

    /// The point of this recording on the GPU's timelines: what a resource recorded here
    /// must wait for before it is destroyed ([`Gpu::is_complete`]).
    pub fn use_point(&self) -> UsePoint {
        self.point
    }

    /// The state `image` is in at this point of the recording.
    pub fn state_of(&self, image: &Image) -> ImageState {
        self.tracker.current(image.id(), image.state())
    }

    /// Panics unless `image` is in `state` here (a programming error in a pass).
    fn expect_state(&self, image: &Image, state: ImageState, what: &str) {
        let actual = self.state_of(image);
        assert_eq!(
            actual,
            state,
            "{what}: image \"{}\" is in {actual:?}, not {state:?}",
            image.desc().name
        );
    }

    /// Moves each image from the state it is in (tracked) to the given one, and buffers
    /// between declared states, in one barrier command. An image already in its target state
    /// gets a barrier only when that state writes (write-after-write ordering).
    pub fn transition(
        &mut self,
        images: &[(&'a Image, ImageState)],
        buffers: &[(&'a Buffer, BufferState, BufferState)],
    ) {
        let declared: Vec<_> = images
            .iter()
            .map(|(img, to)| (*img, self.state_of(img), *to))
            .filter(|(_, from, to)| {
                from != to
                    || matches!(
                        to,
                        ImageState::ComputeWrite
                            | ImageState::TransferDst
                            | ImageState::ColorAttachment
                            | ImageState::DepthAttachment
                    )
            })
            .collect();
        if declared.is_empty() && buffers.is_empty() {
            return;
        }
        self.barrier(&declared, buffers);
    }

    /// Transitions images and buffers between declared states in one barrier command.
    ///
    /// # Panics
    /// If an image's declared `from` is neither `Undefined` (discard the contents) nor the
    /// state the recorder tracks for it (a programming error; the message names the image).
    /// [`Recorder::try_barrier`] returns that error instead.
    pub fn barrier(
        &mut self,
        images: &[(&'a Image, ImageState, ImageState)],
        buffers: &[(&'a Buffer, BufferState, BufferState)],
    ) {
        if let Err(e) = self.try_barrier(images, buffers) {
            panic!("{e}");
        }
    }

    /// [`Recorder::barrier`], returning [`VkError::WrongState`] (and recording nothing) when a
    /// declared `from` disagrees with the tracked state.
    pub fn try_barrier(
        &mut self,
        images: &[(&'a Image, ImageState, ImageState)],
        buffers: &[(&'a Buffer, BufferState, BufferState)],
    ) -> Result<(), VkError> {
        let mut tracker = self.tracker.clone();
        for (img, from, to) in images {
            tracker
                .transition(img.id(), img.state(), *from, *to)
                .map_err(|m| VkError::WrongState {
                    image: img.desc().name.clone(),
                    declared: format!("{:?}", m.declared),
                    actual: format!("{:?}", m.actual),
                })?;
        }
        self.tracker = tracker;
        for (img, _, _) in images {
            if !self.images.iter().any(|i| std::ptr::eq(*i, *img)) {
                self.images.push(img);
            }
        }
        let image_barriers: Vec<_> = images
            .iter()
            .map(|(img, from, to)| {
                image_barrier(*from, *to)
                    .image(img.raw)
                    .subresource_range(img.full_range())
            })
            .collect();
        let buffer_barriers: Vec<_> = buffers
            .iter()
            .map(|(buf, from, to)| buffer_barrier(*from, *to).buffer(buf.raw))
            .collect();
        let dep = vk::DependencyInfo::default()
            .image_memory_barriers(&image_barriers)
            .buffer_memory_barriers(&buffer_barriers);
        // SAFETY: recording state; handles are live for 'a.
        unsafe { self.device().cmd_pipeline_barrier2(self.cb, &dep) };
        Ok(())
    }

    /// Transitions a caller's image between two states it declares (ambit cannot track the
    /// caller's images: what it did before and does after are its own).
    pub fn external_barrier(
        &mut self,
        image: &'a ExternalImage,
        from: ExternalState,
        to: ExternalState,
    ) {
        let barrier = [from
            .barrier_to(&to)
            .image(image.raw)
            .subresource_range(image.range())];
        let dep = vk::DependencyInfo::default().image_memory_barriers(&barrier);
        // SAFETY: recording state; the caller vouched for the image (`ExternalImage::new_2d`).
        unsafe { self.device().cmd_pipeline_barrier2(self.cb, &dep) };
    }

    /// Writes `data` into a device buffer (with `TRANSFER_DST` usage) at `offset` from the
    /// command buffer itself (`vkCmdUpdateBuffer`, in pieces of at most 65536 bytes): the
    /// bytes travel with the recording, so recordings in flight never share host memory.
    /// The buffer must be in `TransferDst` (declare it with a barrier).
    ///
    /// # Panics
    /// If `offset` or the length is not a multiple of 4, or the range is out of bounds.
    pub fn update_buffer(&mut self, buffer: &'a Buffer, offset: u64, data: &[u8]) {
        assert!(
            offset % 4 == 0 && data.len() % 4 == 0,
            "update_buffer needs 4-byte multiples"
        );
        assert!(
            offset + data.len() as u64 <= buffer.size(),
            "update_buffer out of bounds"
        );
        for (k, piece) in data.chunks(65536).enumerate() {
            // SAFETY: recording state outside a render pass (by contract of the caller's
            // barrier order; validated in tests); sizes checked above.
            unsafe {
                self.device().cmd_update_buffer(
                    self.cb,
                    buffer.raw,
                    offset + k as u64 * 65536,
                    piece,
                )
            };
        }
    }

    fn layer_copy(image: &Image, pitch: RowPitch) -> Vec<vk::BufferImageCopy> {
        let texel = texel_size(image.desc().format);
        let layer_bytes = pitch.bytes as u64 * image.height() as u64 * image.depth() as u64;
        (0..image.desc().layers())
            .map(|layer| {
                vk::BufferImageCopy::default()
                    .buffer_offset(layer as u64 * layer_bytes)
                    .buffer_row_length(pitch.bytes / texel)
                    .buffer_image_height(image.height())
                    .image_subresource(
                        vk::ImageSubresourceLayers::default()
                            .aspect_mask(image.desc().aspect())
                            .mip_level(0)
                            .base_array_layer(layer)
                            .layer_count(1),
                    )
                    .image_extent(vk::Extent3D {
                        width: image.width(),
                        height: image.height(),
                        depth: image.depth(),
                    })
            })
            .collect()
    }

    fn check_copy_size(image: &Image, buffer: &Buffer, pitch: RowPitch) {
        Self::check_copy_size_at(image, buffer, 0, pitch);
    }

    fn check_copy_size_at(image: &Image, buffer: &Buffer, offset: u64, pitch: RowPitch) {
        let texel = texel_size(image.desc().format);
        assert!(
            offset % u64::from(texel.max(4)) == 0,
            "buffer offset {offset} is not a multiple of the texel size {texel}"
        );
        assert!(
            pitch.bytes % texel == 0 && pitch.bytes >= image.width() * texel,
            "row pitch {} does not fit {} texels of {texel} bytes",
            pitch.bytes,
            image.width()
        );
        let needed = pitch.bytes as u64
            * image.height() as u64
            * image.depth() as u64
            * image.desc().layers() as u64;
        assert!(
            buffer.size() >= offset + needed,
            "copy needs {needed} bytes from {offset}, buffer has {}",
            buffer.size()
        );
    }

    /// Copies every layer of `image` (in `TransferSrc`) into `buffer`, rows `pitch` apart,
    /// layers one after the other.
    ///
    /// # Panics
    /// If the buffer is too small for the pitch (a programming error).
    pub fn copy_image_to_buffer(&mut self, image: &'a Image, buffer: &'a Buffer, pitch: RowPitch) {
        self.copy_image_to_buffer_at(image, buffer, 0, pitch);
    }

    /// [`Recorder::copy_image_to_buffer`] into `buffer` from byte `offset` on (a multiple of
    /// the texel size).
    ///
    /// # Panics
    /// If the buffer is too small from `offset` on, or `offset` is not a multiple of the
    /// texel size (programming errors).
    pub fn copy_image_to_buffer_at(
        &mut self,
        image: &'a Image,
        buffer: &'a Buffer,
        offset: u64,
        pitch: RowPitch,
    ) {
        Self::check_copy_size_at(image, buffer, offset, pitch);
        self.expect_state(image, ImageState::TransferSrc, "copy_image_to_buffer");
        let mut regions = Self::layer_copy(image, pitch);
        for r in &mut regions {
            r.buffer_offset += offset;
        }
        // SAFETY: sizes checked above; the image is in TRANSFER_SRC_OPTIMAL by contract of the
        // preceding barrier (the validation layer checks it in tests).
        unsafe {
            self.device().cmd_copy_image_to_buffer(
                self.cb,
                image.raw,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                buffer.raw,
                &regions,
            )
        };
    }

    /// Copies `buffer` (rows `pitch` apart, a 3D image's slices and then layers one after the
    /// other) into every layer of `image` (in `TransferDst`).
    ///
    /// # Panics
    /// If the buffer is too small for the pitch (a programming error).
    pub fn copy_buffer_to_image(&mut self, buffer: &'a Buffer, image: &'a Image, pitch: RowPitch) {
        Self::check_copy_size(image, buffer, pitch);
        self.expect_state(image, ImageState::TransferDst, "copy_buffer_to_image");
        let regions = Self::layer_copy(image, pitch);
        // SAFETY: as in `copy_image_to_buffer`.
        unsafe {
            self.device().cmd_copy_buffer_to_image(
                self.cb,
                buffer.raw,
                image.raw,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &regions,
            )
        };
    }

    /// Copies `size` bytes between buffers.
    ///
    /// # Panics
    /// If either buffer is smaller than `size`.
    pub fn copy_buffer(&mut self, src: &'a Buffer, dst: &'a Buffer, size: u64) {
        assert!(
            src.size() >= size && dst.size() >= size,
            "copy out of bounds"
        );
        let region = vk::BufferCopy::default().size(size);
        // SAFETY: bounds checked above.
        unsafe {
            self.device()
                .cmd_copy_buffer(self.cb, src.raw, dst.raw, &[region])
        };
    }

    /// Begins dynamic rendering into `color` (in `ColorAttachment`) with an optional `depth`
    /// (in `DepthAttachment`), clearing both; sets a full viewport and scissor.
    pub fn begin_rendering(&mut self, color: &'a Image, clear: [f32; 4], depth: Option<&'a Image>) {
        self.begin_rendering_to(Attachment::Own(color), clear, depth.map(Attachment::Own));
    }

    /// [`Recorder::begin_rendering`] into either kind of [`Attachment`]: ambit's images are
    /// checked to be in their attachment states; the caller's must be in
    /// `COLOR_ATTACHMENT_OPTIMAL` / `DEPTH_ATTACHMENT_OPTIMAL` and of the colour's extent.
    ///
    /// # Panics
    /// If one of ambit's images is not in its attachment state, or the depth extent differs.
    pub fn begin_rendering_to(
        &mut self,
        color: Attachment<'a>,
        clear: [f32; 4],
        depth: Option<Attachment<'a>>,
    ) {
        if let Attachment::Own(i) = color {
            self.expect_state(i, ImageState::ColorAttachment, "begin_rendering colour");
        }
        if let Some(Attachment::Own(d)) = depth {
            self.expect_state(d, ImageState::DepthAttachment, "begin_rendering depth");
        }
        let (color_view, extent) = color.view_extent();
        let depth_view = depth.map(|d| {
            let (view, e) = d.view_extent();
            assert_eq!(e, extent, "depth and colour attachments differ in size");
            view
        });
        let color_att = [vk::RenderingAttachmentInfo::default()
            .image_view(color_view)
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(vk::ClearValue {
                color: vk::ClearColorValue { float32: clear },
            })];
        let depth_att = depth_view.map(|view| {
            vk::RenderingAttachmentInfo::default()
                .image_view(view)
                .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::DONT_CARE)
                .clear_value(vk::ClearValue {
                    depth_stencil: vk::ClearDepthStencilValue {
                        depth: 1.0,
                        stencil: 0,
                    },
                })
        });
        let mut info = vk::RenderingInfo::default()
            .render_area(extent.into())
            .layer_count(1)
            .color_attachments(&color_att);
        if let Some(d) = depth_att.as_ref() {
            info = info.depth_attachment(d);
        }
        let viewport = vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: extent.width as f32,
            height: extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        // SAFETY: recording state; views live for 'a; dynamic rendering is enabled at device
        // creation.
        unsafe {
            self.device().cmd_begin_rendering(self.cb, &info);
            self.device().cmd_set_viewport(self.cb, 0, &[viewport]);
            self.device().cmd_set_scissor(self.cb, 0, &[extent.into()]);
        }
    }

    /// Ends dynamic rendering.
    pub fn end_rendering(&mut self) {
        // SAFETY: paired with `begin_rendering` by the caller (validated in tests).
        unsafe { self.device().cmd_end_rendering(self.cb) };
    }

    /// Binds a graphics or compute program.
    pub fn bind_program(&mut self, program: &'a Program) {
        // SAFETY: recording state; the pipeline lives for 'a.
        unsafe {
            self.device()
                .cmd_bind_pipeline(self.cb, program.bind_point, program.pipeline)
        };
        self.bound = Some((program.bind_point, program.layout, program.push_stages));
    }

    fn bound(
        &self,
    ) -> (
        vk::PipelineBindPoint,
        vk::PipelineLayout,
        vk::ShaderStageFlags,
    ) {
        self.bound.expect("bind a program first")
    }

    /// Binds descriptor set 0 for the bound program.
    pub fn bind_set(&mut self, set: &'a DescriptorSet) {
        let (point, layout, _) = self.bound();
        // SAFETY: the set was allocated with the bound program's layout (checked by
        // validation in tests) and lives for 'a.
        unsafe {
            self.device()
                .cmd_bind_descriptor_sets(self.cb, point, layout, 0, &[set.raw], &[])
        };
    }

    /// Binds descriptor set 0 for the bound program with the start of each of its dynamic
    /// uniform windows, in binding order (one offset per dynamic binding, each a multiple of
    /// the device's `min_uniform_buffer_offset_alignment`, the window inside its buffer).
    pub fn bind_set_at(&mut self, set: &'a DescriptorSet, offsets: &[u32]) {
        let (point, layout, _) = self.bound();
        // SAFETY: as in `bind_set`; the offsets' count, alignment and bounds are the
        // caller's contract (validated in tests).
        unsafe {
            self.device()
                .cmd_bind_descriptor_sets(self.cb, point, layout, 0, &[set.raw], offsets)
        };
    }

    /// Sets the push constants of the bound program from a `Pod` value at offset 0.
    pub fn push_constants<T: bytemuck::Pod>(&mut self, value: &T) {
        let (_, layout, stages) = self.bound();
        // SAFETY: the layout declares a push-constant range covering `T` for `stages`
        // (programs are built from reflected ranges; validated in tests).
        unsafe {
            self.device()
                .cmd_push_constants(self.cb, layout, stages, 0, bytemuck::bytes_of(value))
        };
    }

    /// Sets the dynamic cull mode of the bound graphics program: back faces culled, or none.
    pub fn set_cull_back(&mut self, cull_back: bool) {
        let mode = if cull_back {
            vk::CullModeFlags::BACK
        } else {
            vk::CullModeFlags::NONE
        };
        // SAFETY: recording state; graphics programs declare CULL_MODE dynamic, a core
        // Vulkan 1.3 state (the device is created at 1.3).
        unsafe { self.device().cmd_set_cull_mode(self.cb, mode) };
    }

    /// Binds a vertex buffer at binding 0 and a `u32` index buffer.
    pub fn bind_mesh(&mut self, vertices: &'a Buffer, indices: &'a Buffer) {
        // SAFETY: both buffers live for 'a with the right usage (set at creation).
        unsafe {
            self.device()
                .cmd_bind_vertex_buffers(self.cb, 0, &[vertices.raw], &[0]);
            self.device()
                .cmd_bind_index_buffer(self.cb, indices.raw, 0, vk::IndexType::UINT32);
        }
    }

    /// Draws `count` indices of the bound index buffer.
    pub fn draw_indexed(&mut self, count: u32) {
        // SAFETY: recording inside a render pass with a bound pipeline; index values are
        // checked against the vertex count when meshes are uploaded.
        unsafe { self.device().cmd_draw_indexed(self.cb, count, 1, 0, 0, 0) };
    }

    /// Dispatches the bound compute program.
    pub fn dispatch(&mut self, x: u32, y: u32, z: u32) {
        // SAFETY: recording state with a bound compute pipeline.
        unsafe { self.device().cmd_dispatch(self.cb, x, y, z) };
    }

    /// Resets a timestamp pool's queries (must precede writes in the same submission).
    pub fn reset_timestamps(&mut self, pool: &'a TimestampPool) {
        // SAFETY: the range lies within the pool.
        unsafe {
            self.device()
                .cmd_reset_query_pool(self.cb, pool.raw, 0, pool.capacity)
        };
    }

    /// Writes timestamp `index` after all previously recorded work reaches `stage`.
    ///
    /// # Panics
    /// If `index` is outside the pool.
    pub fn write_timestamp(
        &mut self,
        pool: &'a TimestampPool,
        index: u32,
        stage: vk::PipelineStageFlags2,
    ) {
        assert!(index < pool.capacity, "timestamp index out of range");
        // SAFETY: index checked; the query was reset earlier in the submission by contract
        // (validated in tests).
        unsafe {
            self.device()
                .cmd_write_timestamp2(self.cb, stage, pool.raw, index)
        };
    }
}
