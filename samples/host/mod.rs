//! A minimal host "engine" written with plain `ash`: what a team embedding ambit already
//! has. It creates its own instance (with the validation layer when `AMBIT_VALIDATION` asks
//! for it, and its own messenger counting what the layer reports), device, queue, images,
//! buffers and command buffers, and destroys them itself. Shared by the samples and their
//! test; nothing here comes from ambit but [`ambit::vk::Gpu::required_features`] and the
//! [`ambit::vk::RawGpu`] it hands over.
#![allow(dead_code)]

use std::ffi::{c_void, CStr};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

use ambit::vk::raw as vk;
use ambit::vk::{EnabledFeatures, Gpu, RawGpu};
use anyhow::{bail, Context};

/// What the host's messenger counted.
#[derive(Default)]
pub struct Messages {
    errors: AtomicU64,
    warnings: AtomicU64,
    texts: Mutex<Vec<String>>,
}

unsafe extern "system" fn on_message(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the loader passes valid data for the call; `user` is the host's boxed
    // `Messages`, freed only after the messenger is destroyed.
    let (messages, text) = unsafe {
        let data = &*data;
        let text = if data.p_message.is_null() {
            String::new()
        } else {
            CStr::from_ptr(data.p_message)
                .to_string_lossy()
                .into_owned()
        };
        (&*(user as *const Messages), text)
    };
    let counter = if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        &messages.errors
    } else if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING) {
        &messages.warnings
    } else {
        return vk::FALSE;
    };
    counter.fetch_add(1, Ordering::SeqCst);
    eprintln!("host validation: {text}");
    messages.texts.lock().unwrap().push(text);
    vk::FALSE
}

/// An image of the host with its memory and a view.
pub struct HostImage {
    pub image: vk::Image,
    pub view: vk::ImageView,
    memory: vk::DeviceMemory,
    pub format: vk::Format,
    pub width: u32,
    pub height: u32,
    /// 1, or 6 for a cube.
    pub layers: u32,
}

/// A host-visible buffer, mapped.
pub struct HostBuffer {
    pub buffer: vk::Buffer,
    memory: vk::DeviceMemory,
    ptr: *mut u8,
    pub size: u64,
}

impl HostBuffer {
    /// The mapped bytes (read after the GPU work that wrote them completed).
    pub fn bytes(&self) -> &[u8] {
        // SAFETY: the memory is mapped for the buffer's whole size, host-coherent.
        unsafe { std::slice::from_raw_parts(self.ptr, self.size as usize) }
    }

    /// Writes `data` at the start.
    pub fn write(&mut self, data: &[u8]) {
        assert!(data.len() as u64 <= self.size);
        // SAFETY: as above; no GPU work reads it while the host writes.
        unsafe { std::ptr::copy_nonoverlapping(data.as_ptr(), self.ptr, data.len()) };
    }
}

/// The host: instance, device, one graphics + compute queue, a command pool.
pub struct Host {
    pub entry: ash::Entry,
    pub instance: ash::Instance,
    pub physical: vk::PhysicalDevice,
    pub device: ash::Device,
    pub queue: vk::Queue,
    pub family: u32,
    pub validation: bool,
    debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    messages: *mut Messages,
    pool: vk::CommandPool,
}

impl Host {
    /// Creates the host's Vulkan 1.3 instance and device (with the features ambit needs).
    /// `AMBIT_VALIDATION=require` (or `on`, `1`) makes the validation layer mandatory.
    pub fn new() -> anyhow::Result<Host> {
        let want_validation = matches!(
            std::env::var("AMBIT_VALIDATION").as_deref(),
            Ok("require") | Ok("on") | Ok("1")
        );
        // SAFETY: loads the system's Vulkan loader.
        let entry = unsafe { ash::Entry::load() }.context("loading the Vulkan loader")?;
        let layer = c"VK_LAYER_KHRONOS_validation";
        // SAFETY: plain enumeration.
        let has_layer = unsafe { entry.enumerate_instance_layer_properties() }?
            .iter()
            .any(|l| l.layer_name_as_c_str() == Ok(layer));
        if want_validation && !has_layer {
            bail!("AMBIT_VALIDATION=require but VK_LAYER_KHRONOS_validation is not installed");
        }
        let validation = want_validation;
        let app = vk::ApplicationInfo::default()
            .application_name(c"ambit host sample")
            .api_version(vk::API_VERSION_1_3);
        let layers = if validation {
            vec![layer.as_ptr()]
        } else {
            vec![]
        };
        let extensions = [ash::ext::debug_utils::NAME.as_ptr()];
        let messages = Box::into_raw(Box::<Messages>::default());
        let messenger_info = vk::DebugUtilsMessengerCreateInfoEXT::default()
            .message_severity(
                vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
                    | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING,
            )
            .message_type(
                vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                    | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE
                    | vk::DebugUtilsMessageTypeFlagsEXT::GENERAL,
            )
            .pfn_user_callback(Some(on_message))
            .user_data(messages as *mut c_void);
        let info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layers)
            .enabled_extension_names(&extensions);
        // SAFETY: `info` lives through the call.
        let instance = unsafe { entry.create_instance(&info, None) }.context("vkCreateInstance")?;
        let loader = ash::ext::debug_utils::Instance::new(&entry, &instance);
        // SAFETY: debug utils is enabled; `messages` outlives the messenger.
        let messenger = unsafe { loader.create_debug_utils_messenger(&messenger_info, None) }?;
        // SAFETY: enumeration on a live instance.
        let physicals = unsafe { instance.enumerate_physical_devices() }?;
        let (physical, family) = physicals
            .iter()
            .find_map(|&p| {
                // SAFETY: `p` belongs to `instance`.
                let props = unsafe { instance.get_physical_device_properties(p) };
                // SAFETY: as above.
                let families = unsafe { instance.get_physical_device_queue_family_properties(p) };
                let wanted = vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE;
                let family = families
                    .iter()
                    .position(|f| f.queue_flags.contains(wanted))?;
                (props.api_version >= vk::API_VERSION_1_3).then_some((p, family as u32))
            })
            .context("no Vulkan 1.3 device with a graphics + compute queue")?;
        let priorities = [1.0f32];
        let queues = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(family)
            .queue_priorities(&priorities)];
        let mut features13 = Gpu::required_features();
        let info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queues)
            .push_next(&mut features13);
        // SAFETY: `physical` belongs to `instance`; the chain lives through the call.
        let device = unsafe { instance.create_device(physical, &info, None) }?;
        // SAFETY: one queue of `family` was created.
        let queue = unsafe { device.get_device_queue(family, 0) };
        let pool_info = vk::CommandPoolCreateInfo::default().queue_family_index(family);
        // SAFETY: valid device.
        let pool = unsafe { device.create_command_pool(&pool_info, None) }?;
        Ok(Host {
            entry,
            instance,
            physical,
            device,
            queue,
            family,
            validation,
            debug: Some((loader, messenger)),
            messages,
            pool,
        })
    }

    /// The objects ambit wraps (`Gpu::from_raw`), with the features enabled above.
    pub fn raw_gpu(&self) -> RawGpu {
        RawGpu {
            entry: self.entry.clone(),
            instance: self.instance.clone(),
            instance_api_version: vk::API_VERSION_1_3,
            physical_device: self.physical,
            device: self.device.clone(),
            queue: self.queue,
            queue_family: self.family,
            enabled_features: EnabledFeatures::from_vulkan13(&Gpu::required_features()),
            debug_utils: true,
            validation: self.validation,
            allocator: None,
        }
    }

    fn memory(
        &self,
        req: vk::MemoryRequirements,
        flags: vk::MemoryPropertyFlags,
    ) -> anyhow::Result<vk::DeviceMemory> {
        // SAFETY: live physical device.
        let props = unsafe {
            self.instance
                .get_physical_device_memory_properties(self.physical)
        };
        let index = (0..props.memory_type_count)
            .find(|&i| {
                req.memory_type_bits & (1 << i) != 0
                    && props.memory_types[i as usize]
                        .property_flags
                        .contains(flags)
            })
            .context("no suitable memory type")?;
        let info = vk::MemoryAllocateInfo::default()
            .allocation_size(req.size)
            .memory_type_index(index);
        // SAFETY: valid device and info.
        Ok(unsafe { self.device.allocate_memory(&info, None) }?)
    }

    /// A 2D image with device-local memory and a 2D view.
    pub fn image(
        &self,
        width: u32,
        height: u32,
        format: vk::Format,
        usage: vk::ImageUsageFlags,
    ) -> anyhow::Result<HostImage> {
        self.make_image(width, height, 1, format, usage)
    }

    /// A cube-compatible image of six `size²` layers with a 2D-array view of all six.
    pub fn cube_image(
        &self,
        size: u32,
        format: vk::Format,
        usage: vk::ImageUsageFlags,
    ) -> anyhow::Result<HostImage> {
        self.make_image(size, size, 6, format, usage)
    }

    fn make_image(
        &self,
        width: u32,
        height: u32,
        layers: u32,
        format: vk::Format,
        usage: vk::ImageUsageFlags,
    ) -> anyhow::Result<HostImage> {
        let flags = if layers == 6 {
            vk::ImageCreateFlags::CUBE_COMPATIBLE
        } else {
            vk::ImageCreateFlags::empty()
        };
        let info = vk::ImageCreateInfo::default()
            .flags(flags)
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D {
                width,
                height,
                depth: 1,
            })
            .mip_levels(1)
            .array_layers(layers)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid device and info; memory bound once; view of the whole image.
        unsafe {
            let image = self.device.create_image(&info, None)?;
            let memory = self.memory(
                self.device.get_image_memory_requirements(image),
                vk::MemoryPropertyFlags::DEVICE_LOCAL,
            )?;
            self.device.bind_image_memory(image, memory, 0)?;
            let aspect = match format {
                vk::Format::D16_UNORM
                | vk::Format::X8_D24_UNORM_PACK32
                | vk::Format::D32_SFLOAT => vk::ImageAspectFlags::DEPTH,
                vk::Format::D16_UNORM_S8_UINT
                | vk::Format::D24_UNORM_S8_UINT
                | vk::Format::D32_SFLOAT_S8_UINT => {
                    vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL
                }
                vk::Format::S8_UINT => vk::ImageAspectFlags::STENCIL,
                _ => vk::ImageAspectFlags::COLOR,
            };
            let view_info = vk::ImageViewCreateInfo::default()
                .image(image)
                .view_type(if layers == 6 {
                    vk::ImageViewType::TYPE_2D_ARRAY
                } else {
                    vk::ImageViewType::TYPE_2D
                })
                .format(format)
                .subresource_range(
                    vk::ImageSubresourceRange::default()
                        .aspect_mask(aspect)
                        .level_count(1)
                        .layer_count(layers),
                );
            let view = self.device.create_image_view(&view_info, None)?;
            Ok(HostImage {
                image,
                view,
                memory,
                format,
                width,
                height,
                layers,
            })
        }
    }

    /// A host-visible, host-coherent buffer, mapped.
    pub fn buffer(&self, size: u64, usage: vk::BufferUsageFlags) -> anyhow::Result<HostBuffer> {
        let info = vk::BufferCreateInfo::default().size(size).usage(usage);
        // SAFETY: valid device and info; memory bound once and mapped whole.
        unsafe {
            let buffer = self.device.create_buffer(&info, None)?;
            let memory = self.memory(
                self.device.get_buffer_memory_requirements(buffer),
                vk::MemoryPropertyFlags::HOST_VISIBLE | vk::MemoryPropertyFlags::HOST_COHERENT,
            )?;
            self.device.bind_buffer_memory(buffer, memory, 0)?;
            let ptr =
                self.device
                    .map_memory(memory, 0, vk::WHOLE_SIZE, vk::MemoryMapFlags::empty())?
                    as *mut u8;
            Ok(HostBuffer {
                buffer,
                memory,
                ptr,
                size,
            })
        }
    }

    /// A primary command buffer of the host's pool, begun.
    pub fn begin(&self) -> anyhow::Result<vk::CommandBuffer> {
        let info = vk::CommandBufferAllocateInfo::default()
            .command_pool(self.pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: valid pool; used from this thread only.
        unsafe {
            let cb = self.device.allocate_command_buffers(&info)?[0];
            self.device.begin_command_buffer(
                cb,
                &vk::CommandBufferBeginInfo::default()
                    .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
            )?;
            Ok(cb)
        }
    }

    /// Ends `cbs`, submits them in order in one batch, waits on a fence and frees them.
    pub fn submit_and_wait(&self, cbs: &[vk::CommandBuffer]) -> anyhow::Result<()> {
        // SAFETY: the buffers are recording and ours; the fence is waited for before anything
        // is freed.
        unsafe {
            for cb in cbs {
                self.device.end_command_buffer(*cb)?;
            }
            let fence = self
                .device
                .create_fence(&vk::FenceCreateInfo::default(), None)?;
            let submit = vk::SubmitInfo::default().command_buffers(cbs);
            self.device.queue_submit(self.queue, &[submit], fence)?;
            self.device.wait_for_fences(&[fence], true, u64::MAX)?;
            self.device.destroy_fence(fence, None);
            self.device.free_command_buffers(self.pool, cbs);
        }
        Ok(())
    }

    /// Records: every layer of `image` (in `TRANSFER_SRC_OPTIMAL`) copied tightly into
    /// `buffer`, layer after layer, made visible to the host.
    pub fn record_copy_to_buffer(
        &self,
        cb: vk::CommandBuffer,
        image: &HostImage,
        texel: u32,
        buffer: &HostBuffer,
    ) {
        let region = vk::BufferImageCopy::default()
            .image_subresource(
                vk::ImageSubresourceLayers::default()
                    .aspect_mask(vk::ImageAspectFlags::COLOR)
                    .layer_count(image.layers),
            )
            .image_extent(vk::Extent3D {
                width: image.width,
                height: image.height,
                depth: 1,
            });
        assert!(buffer.size >= (image.width * image.height * texel * image.layers) as u64);
        let to_host = [vk::BufferMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COPY)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::HOST)
            .dst_access_mask(vk::AccessFlags2::HOST_READ)
            .buffer(buffer.buffer)
            .size(vk::WHOLE_SIZE)];
        // SAFETY: recording; sizes checked; the image is in TRANSFER_SRC_OPTIMAL by the
        // caller's earlier barrier (checked by the validation layer).
        unsafe {
            self.device.cmd_copy_image_to_buffer(
                cb,
                image.image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                buffer.buffer,
                &[region],
            );
            self.device.cmd_pipeline_barrier2(
                cb,
                &vk::DependencyInfo::default().buffer_memory_barriers(&to_host),
            );
        }
    }

    /// Destroys an image of the host.
    pub fn destroy_image(&self, image: HostImage) {
        // SAFETY: no pending work uses it (every submission was waited for).
        unsafe {
            self.device.destroy_image_view(image.view, None);
            self.device.destroy_image(image.image, None);
            self.device.free_memory(image.memory, None);
        }
    }

    /// Destroys a buffer of the host.
    pub fn destroy_buffer(&self, buffer: HostBuffer) {
        // SAFETY: as above; freeing the memory unmaps it.
        unsafe {
            self.device.destroy_buffer(buffer.buffer, None);
            self.device.free_memory(buffer.memory, None);
        }
    }

    /// Fails if the host's messenger saw any validation error or warning so far.
    pub fn check_validation(&self) -> anyhow::Result<()> {
        // SAFETY: `messages` lives until `drop`.
        let m = unsafe { &*self.messages };
        let (e, w) = (
            m.errors.load(Ordering::SeqCst),
            m.warnings.load(Ordering::SeqCst),
        );
        if e + w > 0 {
            bail!(
                "validation reported {e} errors and {w} warnings:\n{}",
                m.texts.lock().unwrap().join("\n")
            );
        }
        Ok(())
    }

    /// Destroys everything the host made (after ambit is gone) and checks validation, which
    /// reports leaks of ambit's objects at `vkDestroyDevice`.
    pub fn finish(mut self) -> anyhow::Result<()> {
        self.teardown();
        // SAFETY: the messenger is destroyed; nothing refers to `messages` any more.
        let m = unsafe { Box::from_raw(self.messages) };
        self.messages = std::ptr::null_mut();
        let (e, w) = (
            m.errors.load(Ordering::SeqCst),
            m.warnings.load(Ordering::SeqCst),
        );
        if e + w > 0 {
            bail!(
                "validation reported {e} errors and {w} warnings:\n{}",
                m.texts.lock().unwrap().join("\n")
            );
        }
        Ok(())
    }

    fn teardown(&mut self) {
        if let Some((loader, messenger)) = self.debug.take() {
            // SAFETY: every object the host made is destroyed by its owner before; the device
            // goes before the messenger so leak reports reach it.
            unsafe {
                self.device.destroy_command_pool(self.pool, None);
                self.device.destroy_device(None);
                loader.destroy_debug_utils_messenger(messenger, None);
                self.instance.destroy_instance(None);
            }
        }
    }
}

impl Drop for Host {
    fn drop(&mut self) {
        self.teardown();
        if !self.messages.is_null() {
            // SAFETY: the messenger is gone (teardown); freed once.
            drop(unsafe { Box::from_raw(self.messages) });
        }
    }
}
