//! Buffers, images with their views, and samplers, each owning its memory.

use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};

use super::device::{Counters, Gpu, Shared};
use super::error::{Check, VkError};
use super::sync::{state_from_u8, state_to_u8, ImageState};

/// Where a resource's memory lives.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MemoryLocation {
    /// Device-local; filled by transfers.
    GpuOnly,
    /// Host-visible, written by the CPU and read by the GPU (uniforms, meshes, staging).
    CpuToGpu,
    /// Host-visible and cached, written by the GPU and read back by the CPU.
    GpuToCpu,
}

fn to_allocator(location: MemoryLocation) -> gpu_allocator::MemoryLocation {
    match location {
        MemoryLocation::GpuOnly => gpu_allocator::MemoryLocation::GpuOnly,
        MemoryLocation::CpuToGpu => gpu_allocator::MemoryLocation::CpuToGpu,
        MemoryLocation::GpuToCpu => gpu_allocator::MemoryLocation::GpuToCpu,
    }
}

/// Description of a buffer.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct BufferDesc {
    /// Debug name.
    pub name: String,
    /// Size in bytes.
    pub size: u64,
    /// Vulkan usage.
    pub usage: vk::BufferUsageFlags,
    /// Where its memory lives.
    pub location: MemoryLocation,
}

impl BufferDesc {
    /// A buffer of `size` bytes.
    pub fn new(
        name: impl Into<String>,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> BufferDesc {
        BufferDesc {
            name: name.into(),
            size,
            usage,
            location,
        }
    }
}

/// A buffer and its memory.
pub struct Buffer {
    shared: Arc<Shared>,
    pub(crate) raw: vk::Buffer,
    allocation: Option<Allocation>,
    desc: BufferDesc,
}

fn allocate(
    shared: &Shared,
    name: &str,
    requirements: vk::MemoryRequirements,
    location: MemoryLocation,
    linear: bool,
) -> Result<Allocation, VkError> {
    #[cfg(feature = "test-support")]
    if shared.counters.injected_allocation_failure() {
        return Err(VkError::Allocation {
            name: name.to_string(),
            reason: gpu_allocator::AllocationError::OutOfMemory.to_string(),
        });
    }
    shared
        .allocator()
        .allocate(&AllocationCreateDesc {
            name,
            requirements,
            location: to_allocator(location),
            linear,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        })
        .map_err(|e| VkError::Allocation {
            name: name.to_string(),
            reason: e.to_string(),
        })
}

impl Buffer {
    /// Creates a buffer and binds fresh memory to it.
    pub fn new(gpu: &Gpu, desc: &BufferDesc) -> Result<Buffer, VkError> {
        if desc.size == 0 {
            return Err(VkError::Zero {
                what: "buffer size",
            });
        }
        let shared = gpu.shared.clone();
        let info = vk::BufferCreateInfo::default()
            .size(desc.size)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid device and create info (non-zero size, caller's usage flags).
        let raw = unsafe { shared.device.create_buffer(&info, None) }.check("vkCreateBuffer")?;
        Counters::bump(&shared.counters.buffers);
        // SAFETY: `raw` is a live buffer of this device.
        let requirements = unsafe { shared.device.get_buffer_memory_requirements(raw) };
        let allocation = match allocate(&shared, &desc.name, requirements, desc.location, true) {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: the buffer was never bound or used.
                unsafe { shared.device.destroy_buffer(raw, None) };
                return Err(e);
            }
        };
        // SAFETY: the allocation satisfies `requirements` and is bound once.
        let bound = unsafe {
            shared
                .device
                .bind_buffer_memory(raw, allocation.memory(), allocation.offset())
        };
        let buffer = Buffer {
            shared,
            raw,
            allocation: Some(allocation),
            desc: desc.clone(),
        };
        Counters::bump(&buffer.shared.counters.live_buffers);
        bound.check("vkBindBufferMemory")?;
        buffer.shared.set_name(raw, &desc.name);
        Ok(buffer)
    }

    /// Creates a host-visible buffer holding `data`.
    pub fn with_data(
        gpu: &Gpu,
        name: &str,
        usage: vk::BufferUsageFlags,
        data: &[u8],
    ) -> Result<Buffer, VkError> {
        let mut b = Buffer::new(
            gpu,
            &BufferDesc::new(name, data.len() as u64, usage, MemoryLocation::CpuToGpu),
        )?;
        b.write(0, data);
        Ok(b)
    }

    /// Size in bytes.
    pub fn size(&self) -> u64 {
        self.desc.size
    }

    /// Copies `data` into the buffer at `offset`.
    ///
    /// # Panics
    /// If the buffer is not host-visible or the range is out of bounds (programming errors).
    pub fn write(&mut self, offset: u64, data: &[u8]) {
        let slice = self
            .allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .expect("write needs a host-visible buffer");
        slice[offset as usize..offset as usize + data.len()].copy_from_slice(data);
    }

    /// The buffer's contents (host-visible buffers only; call after the GPU work completed,
    /// which every [`Gpu::submit`] guarantees on return).
    ///
    /// # Panics
    /// If the buffer is not host-visible.
    pub fn read(&self) -> &[u8] {
        let slice = self
            .allocation
            .as_ref()
            .and_then(|a| a.mapped_slice())
            .expect("read needs a host-visible buffer");
        &slice[..self.desc.size as usize]
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: no GPU work is pending (module invariant); the buffer is destroyed once.
        unsafe { self.shared.device.destroy_buffer(self.raw, None) };
        if let Some(a) = self.allocation.take() {
            let _ = self.shared.allocator().free(a);
        }
        Counters::drop_one(&self.shared.counters.live_buffers);
    }
}

/// 2D image, cubemap or 3D image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ImageKind {
    /// One 2D layer.
    D2,
    /// Six layers, `+X, −X, +Y, −Y, +Z, −Z`, with a cube view (and a 2D-array view for
    /// storage writes, since naga cannot write `imageCube`).
    Cube,
    /// A 3D image `depth` texels deep (one layer, a 3D view): sampled with trilinear
    /// filtering, e.g. a probe volume's parameters.
    D3 {
        /// Depth in texels.
        depth: u32,
    },
}

/// Description of an image (one mip level).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct ImageDesc {
    /// Debug name.
    pub name: String,
    /// 2D or cube.
    pub kind: ImageKind,
    /// Texel format.
    pub format: vk::Format,
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Vulkan usage.
    pub usage: vk::ImageUsageFlags,
    /// Linearly tiled in host-visible memory, so the host reads it in place
    /// ([`Image::host_rows`]; 2D only, and only where [`super::DeviceInfo::reads_in_place`]).
    pub host_readable: bool,
}

impl ImageDesc {
    /// A 2D image.
    pub fn new_2d(
        name: impl Into<String>,
        format: vk::Format,
        width: u32,
        height: u32,
        usage: vk::ImageUsageFlags,
    ) -> ImageDesc {
        ImageDesc {
            name: name.into(),
            kind: ImageKind::D2,
            format,
            width,
            height,
            usage,
            host_readable: false,
        }
    }

    /// A cubemap with `size × size` faces.
    pub fn new_cube(
        name: impl Into<String>,
        format: vk::Format,
        size: u32,
        usage: vk::ImageUsageFlags,
    ) -> ImageDesc {
        ImageDesc {
            name: name.into(),
            kind: ImageKind::Cube,
            format,
            width: size,
            height: size,
            usage,
            host_readable: false,
        }
    }

    /// A 3D image of `width × height × depth` texels.
    pub fn new_3d(
        name: impl Into<String>,
        format: vk::Format,
        [width, height, depth]: [u32; 3],
        usage: vk::ImageUsageFlags,
    ) -> ImageDesc {
        ImageDesc {
            name: name.into(),
            kind: ImageKind::D3 { depth },
            format,
            width,
            height,
            usage,
            host_readable: false,
        }
    }

    /// The same image, linearly tiled in host-visible memory ([`ImageDesc::host_readable`]).
    pub fn read_in_place(mut self) -> ImageDesc {
        self.host_readable = true;
        self
    }

    /// Array layers.
    pub fn layers(&self) -> u32 {
        match self.kind {
            ImageKind::D2 | ImageKind::D3 { .. } => 1,
            ImageKind::Cube => 6,
        }
    }

    /// Depth in texels (1 but for a 3D image).
    pub fn depth(&self) -> u32 {
        match self.kind {
            ImageKind::D3 { depth } => depth,
            ImageKind::D2 | ImageKind::Cube => 1,
        }
    }

    /// The aspect of the format.
    pub fn aspect(&self) -> vk::ImageAspectFlags {
        aspect_of(self.format)
    }
}

/// Image aspect of a format (pure).
pub fn aspect_of(format: vk::Format) -> vk::ImageAspectFlags {
    match format {
        vk::Format::D32_SFLOAT | vk::Format::D16_UNORM | vk::Format::X8_D24_UNORM_PACK32 => {
            vk::ImageAspectFlags::DEPTH
        }
        _ => vk::ImageAspectFlags::COLOR,
    }
}

/// Bytes per texel of the formats the engine uses (pure).
pub fn texel_size(format: vk::Format) -> u32 {
    match format {
        vk::Format::R32G32B32A32_SFLOAT => 16,
        vk::Format::R16G16B16A16_SFLOAT => 8,
        vk::Format::R8G8B8A8_UNORM | vk::Format::R8G8B8A8_SRGB | vk::Format::D32_SFLOAT => 4,
        vk::Format::R32_SFLOAT | vk::Format::R32_UINT => 4,
        other => panic!("texel size of {other:?} is not known to ambit"),
    }
}

/// An image, its memory and its views.
pub struct Image {
    shared: Arc<Shared>,
    pub(crate) raw: vk::Image,
    /// The default view: 2D, or cube for a cubemap (null for transfer-only images).
    pub(crate) view: vk::ImageView,
    /// A 2D-array view of all layers (cubemaps with storage usage only).
    pub(crate) array_view: Option<vk::ImageView>,
    allocation: Option<Allocation>,
    desc: ImageDesc,
    /// Where its texels lie in the mapped memory (host-readable images only).
    host_layout: Option<vk::SubresourceLayout>,
    /// The state the last completed recording left it in (see [`Image::state`]).
    state: AtomicU8,
}

impl Image {
    /// Creates an image, its memory and views. Checks the size against device limits.
    ///
    /// # Panics
    /// If a host-readable image is not 2D (a programming error).
    pub fn new(gpu: &Gpu, desc: &ImageDesc) -> Result<Image, VkError> {
        let info_limits = gpu.info();
        let limit = match desc.kind {
            ImageKind::D2 => info_limits.max_image_dimension_2d,
            ImageKind::Cube => info_limits.max_image_dimension_cube,
            ImageKind::D3 { .. } => info_limits.max_image_dimension_3d,
        };
        for (what, v) in [
            ("image width", desc.width),
            ("image height", desc.height),
            ("image depth", desc.depth()),
        ] {
            if v == 0 {
                return Err(VkError::Zero { what });
            }
            if v > limit {
                return Err(VkError::LimitExceeded {
                    what,
                    requested: v as u64,
                    limit: limit as u64,
                });
            }
        }
        assert!(
            !desc.host_readable || desc.kind == ImageKind::D2,
            "{}: host-readable images are 2D",
            desc.name
        );
        let shared = gpu.shared.clone();
        let (flags, image_type) = match desc.kind {
            ImageKind::D2 => (vk::ImageCreateFlags::empty(), vk::ImageType::TYPE_2D),
            ImageKind::Cube => (
                vk::ImageCreateFlags::CUBE_COMPATIBLE,
                vk::ImageType::TYPE_2D,
            ),
            ImageKind::D3 { .. } => (vk::ImageCreateFlags::empty(), vk::ImageType::TYPE_3D),
        };
        let info = vk::ImageCreateInfo::default()
            .flags(flags)
            .image_type(image_type)
            .format(desc.format)
            .extent(vk::Extent3D {
                width: desc.width,
                height: desc.height,
                depth: desc.depth(),
            })
            .mip_levels(1)
            .array_layers(desc.layers())
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(if desc.host_readable {
                vk::ImageTiling::LINEAR
            } else {
                vk::ImageTiling::OPTIMAL
            })
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid device; extent checked against limits above (a 3D image has one
        // layer and no cube flag, as VUID-VkImageCreateInfo-imageType-00961 asks; a linear
        // one is 2D, its format and size checked by the caller through `reads_in_place`).
        let raw = unsafe { shared.device.create_image(&info, None) }.check("vkCreateImage")?;
        Counters::bump(&shared.counters.images);
        let mut image = Image {
            shared,
            raw,
            view: vk::ImageView::null(),
            array_view: None,
            allocation: None,
            desc: desc.clone(),
            host_layout: None,
            state: AtomicU8::new(state_to_u8(ImageState::Undefined)),
        };
        Counters::bump(&image.shared.counters.live_images);
        // SAFETY: `raw` is a live image of this device.
        let requirements = unsafe { image.shared.device.get_image_memory_requirements(raw) };
        let (location, linear) = if desc.host_readable {
            (MemoryLocation::GpuToCpu, true)
        } else {
            (MemoryLocation::GpuOnly, false)
        };
        let allocation = allocate(&image.shared, &desc.name, requirements, location, linear)?;
        // SAFETY: the allocation satisfies `requirements`; bound once.
        let bound = unsafe {
            image
                .shared
                .device
                .bind_image_memory(raw, allocation.memory(), allocation.offset())
        };
        image.allocation = Some(allocation);
        bound.check("vkBindImageMemory")?;
        if desc.host_readable {
            let subresource = vk::ImageSubresource::default().aspect_mask(desc.aspect());
            // SAFETY: `raw` is a live, linearly tiled 2D image of this device (the tiling the
            // query is defined for); the subresource is its one mip level and layer.
            let layout = unsafe {
                image
                    .shared
                    .device
                    .get_image_subresource_layout(raw, subresource)
            };
            image.host_layout = Some(layout);
        }
        let view_type = match desc.kind {
            ImageKind::D2 => vk::ImageViewType::TYPE_2D,
            ImageKind::Cube => vk::ImageViewType::CUBE,
            ImageKind::D3 { .. } => vk::ImageViewType::TYPE_3D,
        };
        let viewable = vk::ImageUsageFlags::SAMPLED
            | vk::ImageUsageFlags::STORAGE
            | vk::ImageUsageFlags::COLOR_ATTACHMENT
            | vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT;
        if desc.usage.intersects(viewable) {
            image.view = image.make_view(view_type)?;
        }
        if desc.kind == ImageKind::Cube && desc.usage.contains(vk::ImageUsageFlags::STORAGE) {
            image.array_view = Some(image.make_view(vk::ImageViewType::TYPE_2D_ARRAY)?);
        }
        image.shared.set_name(raw, &desc.name);
        Ok(image)
    }

    fn make_view(&self, view_type: vk::ImageViewType) -> Result<vk::ImageView, VkError> {
        let info = vk::ImageViewCreateInfo::default()
            .image(self.raw)
            .view_type(view_type)
            .format(self.desc.format)
            .subresource_range(self.full_range());
        // SAFETY: the image is live with memory bound; the range covers its layers.
        unsafe { self.shared.device.create_image_view(&info, None) }.check("vkCreateImageView")
    }

    pub(crate) fn full_range(&self) -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange::default()
            .aspect_mask(self.desc.aspect())
            .base_mip_level(0)
            .level_count(1)
            .base_array_layer(0)
            .layer_count(self.desc.layers())
    }

    /// The state the image is in after the last recording that used it: tracked by the
    /// [`super::Recorder`] (submitted recordings are complete when [`Gpu::submit`] returns;
    /// a recording into a caller's command buffer counts once recorded). `Undefined` after a
    /// failed submission.
    pub fn state(&self) -> ImageState {
        state_from_u8(self.state.load(Ordering::Acquire))
    }

    pub(crate) fn set_state(&self, state: ImageState) {
        self.state.store(state_to_u8(state), Ordering::Release);
    }

    /// The key the recorder tracks this image by.
    pub(crate) fn id(&self) -> u64 {
        vk::Handle::as_raw(self.raw)
    }

    /// The description it was made from.
    pub fn desc(&self) -> &ImageDesc {
        &self.desc
    }

    /// Width in texels.
    pub fn width(&self) -> u32 {
        self.desc.width
    }

    /// Height in texels.
    pub fn height(&self) -> u32 {
        self.desc.height
    }

    /// Depth in texels (1 but for a 3D image).
    pub fn depth(&self) -> u32 {
        self.desc.depth()
    }

    /// The rows of a host-readable image straight from its mapped memory, `width × texel
    /// size` bytes each, top to bottom; `None` for other images. The texels are those of the
    /// last completed submission that left the image in [`ImageState::HostRead`].
    pub fn host_rows(&self) -> Option<impl ExactSizeIterator<Item = &[u8]> + '_> {
        let layout = self.host_layout?;
        let bytes = self.allocation.as_ref()?.mapped_slice()?;
        let (offset, pitch) = (layout.offset as usize, layout.row_pitch as usize);
        let tight = (self.desc.width * texel_size(self.desc.format)) as usize;
        Some((0..self.desc.height as usize).map(move |r| {
            let start = offset + r * pitch;
            &bytes[start..start + tight]
        }))
    }
}

impl Drop for Image {
    fn drop(&mut self) {
        // SAFETY: no GPU work is pending (module invariant); each object destroyed once,
        // views before the image.
        unsafe {
            if let Some(v) = self.array_view.take() {
                self.shared.device.destroy_image_view(v, None);
            }
            if self.view != vk::ImageView::null() {
                self.shared.device.destroy_image_view(self.view, None);
            }
            self.shared.device.destroy_image(self.raw, None);
        }
        if let Some(a) = self.allocation.take() {
            let _ = self.shared.allocator().free(a);
        }
        Counters::drop_one(&self.shared.counters.live_images);
    }
}

/// A sampler: linear filtering, clamp-to-edge (cubemaps sample seamlessly in Vulkan).
pub struct Sampler {
    shared: Arc<Shared>,
    pub(crate) raw: vk::Sampler,
}

impl Sampler {
    /// A linear, clamp-to-edge sampler without mipmapping.
    pub fn linear_clamp(gpu: &Gpu, name: &str) -> Result<Sampler, VkError> {
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::LINEAR)
            .min_filter(vk::Filter::LINEAR)
            .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .max_lod(0.0);
        let shared = gpu.shared.clone();
        // SAFETY: valid device and create info.
        let raw = unsafe { shared.device.create_sampler(&info, None) }.check("vkCreateSampler")?;
        shared.set_name(raw, name);
        Ok(Sampler { shared, raw })
    }
}

impl Drop for Sampler {
    fn drop(&mut self) {
        // SAFETY: no GPU work is pending (module invariant).
        unsafe { self.shared.device.destroy_sampler(self.raw, None) };
    }
}
