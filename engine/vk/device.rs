//! Physical-device selection, the logical device, its queue and the memory allocator.

use std::ffi::CStr;
use std::mem::ManuallyDrop;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

use super::error::{Check, VkError};
use super::instance::{Instance, ValidationLog, ValidationMode};

/// How to open the GPU.
#[derive(Clone, Debug)]
pub struct GpuOptions {
    pub validation: ValidationMode,
    /// Pick the device whose name contains this (case-insensitive).
    pub device_name: Option<String>,
}

impl GpuOptions {
    /// Options from the environment: `AMBIT_VALIDATION` and `AMBIT_DEVICE`.
    pub fn from_env() -> GpuOptions {
        GpuOptions {
            validation: ValidationMode::from_env(),
            device_name: std::env::var("AMBIT_DEVICE").ok().filter(|s| !s.is_empty()),
        }
    }
}

/// What the selected device is and the limits the engine checks.
#[derive(Clone, Debug)]
pub struct DeviceInfo {
    pub name: String,
    pub device_type: String,
    pub driver: String,
    pub api_version: String,
    pub max_image_dimension_2d: u32,
    pub max_image_dimension_cube: u32,
    pub max_push_constants_size: u32,
    pub max_uniform_buffer_range: u32,
    pub max_compute_work_group_invocations: u32,
    pub sub_pixel_precision_bits: u32,
    /// Nanoseconds per timestamp tick; `None` when the queue has no timestamps.
    pub timestamp_period_ns: Option<f32>,
    pub validation: bool,
}

/// How many Vulkan objects of each kind the engine has created on a device (destroyed ones
/// included): steady-state frames must leave these unchanged.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ObjectCounts {
    pub buffers: u64,
    pub images: u64,
    pub descriptor_sets: u64,
    pub pipelines: u64,
    pub command_buffers: u64,
    pub fences: u64,
}

/// The live counters behind [`ObjectCounts`].
#[derive(Debug, Default)]
pub(crate) struct Counters {
    pub buffers: AtomicU64,
    pub images: AtomicU64,
    pub descriptor_sets: AtomicU64,
    pub pipelines: AtomicU64,
    pub command_buffers: AtomicU64,
    pub fences: AtomicU64,
}

impl Counters {
    pub fn bump(counter: &AtomicU64) {
        counter.fetch_add(1, Ordering::Relaxed);
    }

    fn snapshot(&self) -> ObjectCounts {
        let get = |c: &AtomicU64| c.load(Ordering::Relaxed);
        ObjectCounts {
            buffers: get(&self.buffers),
            images: get(&self.images),
            descriptor_sets: get(&self.descriptor_sets),
            pipelines: get(&self.pipelines),
            command_buffers: get(&self.command_buffers),
            fences: get(&self.fences),
        }
    }
}

/// The command pool with the command buffer and fence kept between submissions (both idle
/// when stored: the fence unsignalled, the buffer reset by its next `vkBeginCommandBuffer`).
pub(crate) struct CommandState {
    pub pool: vk::CommandPool,
    pub spare: Option<(vk::CommandBuffer, vk::Fence)>,
}

/// The device core shared by every resource (see the module invariants in `vk`).
pub(crate) struct Shared {
    pub instance: Instance,
    pub device: ash::Device,
    pub debug_device: Option<ash::ext::debug_utils::Device>,
    pub queue: Mutex<vk::Queue>,
    pub command_pool: Mutex<CommandState>,
    pub counters: Counters,
    pub allocator: ManuallyDrop<Mutex<Allocator>>,
    pub info: DeviceInfo,
}

impl Shared {
    pub fn allocator(&self) -> MutexGuard<'_, Allocator> {
        self.allocator.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Gives a Vulkan object a debug name (shown by the validation layer and tools).
    pub fn set_name<H: vk::Handle>(&self, handle: H, name: &str) {
        let Some(debug) = &self.debug_device else {
            return;
        };
        let Ok(name) = std::ffi::CString::new(name) else {
            return;
        };
        let info = vk::DebugUtilsObjectNameInfoEXT::default()
            .object_handle(handle)
            .object_name(&name);
        // SAFETY: `handle` is a live object of this device; `info` lives through the call.
        let _ = unsafe { debug.set_debug_utils_object_name(&info) };
    }
}

impl Drop for Shared {
    fn drop(&mut self) {
        // SAFETY: every resource holds an `Arc<Shared>`, so none is alive now; after waiting
        // idle no command buffer is pending. Teardown follows creation in reverse.
        unsafe {
            let _ = self.device.device_wait_idle();
            let state = self
                .command_pool
                .get_mut()
                .unwrap_or_else(|p| p.into_inner());
            if let Some((_, fence)) = state.spare.take() {
                self.device.destroy_fence(fence, None);
            }
            // Frees the spare command buffer too.
            self.device.destroy_command_pool(state.pool, None);
            ManuallyDrop::drop(&mut self.allocator);
            self.device.destroy_device(None);
            self.instance.destroy();
        }
    }
}

/// An open GPU: instance, device, one graphics+compute queue and the allocator.
/// Cheap to clone (an `Arc`).
#[derive(Clone)]
pub struct Gpu {
    pub(crate) shared: Arc<Shared>,
}

fn type_name(t: vk::PhysicalDeviceType) -> &'static str {
    match t {
        vk::PhysicalDeviceType::DISCRETE_GPU => "discrete GPU",
        vk::PhysicalDeviceType::INTEGRATED_GPU => "integrated GPU",
        vk::PhysicalDeviceType::VIRTUAL_GPU => "virtual GPU",
        vk::PhysicalDeviceType::CPU => "CPU",
        _ => "other",
    }
}

/// Preference among suitable devices: real GPUs first, then CPU implementations (lavapipe).
fn type_rank(t: vk::PhysicalDeviceType) -> u32 {
    match t {
        vk::PhysicalDeviceType::DISCRETE_GPU => 0,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 3,
        _ => 4,
    }
}

struct Candidate {
    physical: vk::PhysicalDevice,
    props: vk::PhysicalDeviceProperties,
    family: Option<u32>,
    name: String,
}

impl Gpu {
    /// Opens the GPU with the options from the environment.
    pub fn from_env() -> Result<Gpu, VkError> {
        Gpu::new(&GpuOptions::from_env())
    }

    /// Opens the GPU: validation per `options`, device chosen by name or by type preference.
    pub fn new(options: &GpuOptions) -> Result<Gpu, VkError> {
        let mut instance = Instance::new(options.validation)?;
        match Self::open_device(&instance, options) {
            Ok((physical, device, family, info)) => {
                Ok(Self::finish(instance, physical, device, family, info)?)
            }
            Err(e) => {
                // SAFETY: no device was created from this instance.
                unsafe { instance.destroy() };
                Err(e)
            }
        }
    }

    fn candidates(instance: &Instance) -> Result<Vec<Candidate>, VkError> {
        // SAFETY: enumeration on a live instance.
        let physicals = unsafe { instance.raw.enumerate_physical_devices() }
            .check("vkEnumeratePhysicalDevices")?;
        Ok(physicals
            .into_iter()
            .map(|physical| {
                // SAFETY: `physical` comes from this instance.
                let props = unsafe { instance.raw.get_physical_device_properties(physical) };
                // SAFETY: as above.
                let families = unsafe {
                    instance
                        .raw
                        .get_physical_device_queue_family_properties(physical)
                };
                let wanted = vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE;
                let family = families
                    .iter()
                    .position(|f| f.queue_flags.contains(wanted))
                    .map(|i| i as u32);
                let name = props
                    .device_name_as_c_str()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default();
                Candidate {
                    physical,
                    props,
                    family,
                    name,
                }
            })
            .collect())
    }

    fn open_device(
        instance: &Instance,
        options: &GpuOptions,
    ) -> Result<(vk::PhysicalDevice, ash::Device, u32, DeviceInfo), VkError> {
        let all = Self::candidates(instance)?;
        if all.is_empty() {
            return Err(VkError::NoDriver);
        }
        let found = all
            .iter()
            .map(|c| format!("{} ({})", c.name, type_name(c.props.device_type)))
            .collect::<Vec<_>>()
            .join(", ");
        let suitable =
            |c: &&Candidate| c.family.is_some() && c.props.api_version >= vk::API_VERSION_1_3;
        let chosen = match &options.device_name {
            Some(wanted) => {
                let w = wanted.to_lowercase();
                let c = all
                    .iter()
                    .find(|c| c.name.to_lowercase().contains(&w))
                    .ok_or_else(|| VkError::DeviceNotFound {
                        wanted: wanted.clone(),
                        found: found.clone(),
                    })?;
                Some(c).filter(suitable)
            }
            None => all
                .iter()
                .filter(suitable)
                .min_by_key(|c| type_rank(c.props.device_type)),
        };
        let c = chosen.ok_or(VkError::NoSuitableDevice { found })?;
        let family = c.family.expect("suitable devices have a queue family");

        let priorities = [1.0f32];
        let queue_info = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(family)
            .queue_priorities(&priorities)];
        let mut features13 = vk::PhysicalDeviceVulkan13Features::default()
            .dynamic_rendering(true)
            .synchronization2(true);
        let info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_info)
            .push_next(&mut features13);
        // SAFETY: `c.physical` belongs to `instance`; `info` and its chain live through the call.
        let device = unsafe { instance.raw.create_device(c.physical, &info, None) }
            .check("vkCreateDevice")?;

        // SAFETY: as above.
        let driver = unsafe {
            let mut driver = vk::PhysicalDeviceDriverProperties::default();
            let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver);
            instance
                .raw
                .get_physical_device_properties2(c.physical, &mut props2);
            let name = CStr::from_ptr(driver.driver_name.as_ptr())
                .to_string_lossy()
                .into_owned();
            let ver = CStr::from_ptr(driver.driver_info.as_ptr())
                .to_string_lossy()
                .into_owned();
            format!("{name} {ver}").trim().to_string()
        };
        // SAFETY: as above.
        let families = unsafe {
            instance
                .raw
                .get_physical_device_queue_family_properties(c.physical)
        };
        let limits = &c.props.limits;
        let v = c.props.api_version;
        let info = DeviceInfo {
            name: c.name.clone(),
            device_type: type_name(c.props.device_type).to_string(),
            driver,
            api_version: format!(
                "{}.{}.{}",
                vk::api_version_major(v),
                vk::api_version_minor(v),
                vk::api_version_patch(v)
            ),
            max_image_dimension_2d: limits.max_image_dimension2_d,
            max_image_dimension_cube: limits.max_image_dimension_cube,
            max_push_constants_size: limits.max_push_constants_size,
            max_uniform_buffer_range: limits.max_uniform_buffer_range,
            max_compute_work_group_invocations: limits.max_compute_work_group_invocations,
            sub_pixel_precision_bits: limits.sub_pixel_precision_bits,
            timestamp_period_ns: (families[family as usize].timestamp_valid_bits > 0)
                .then_some(limits.timestamp_period),
            validation: instance.validation,
        };
        Ok((c.physical, device, family, info))
    }

    fn finish(
        instance: Instance,
        physical: vk::PhysicalDevice,
        device: ash::Device,
        family: u32,
        info: DeviceInfo,
    ) -> Result<Gpu, VkError> {
        let destroy_all = |mut instance: Instance, device: &ash::Device| {
            // SAFETY: nothing else was created from `device` yet.
            unsafe {
                device.destroy_device(None);
                instance.destroy();
            }
        };
        let allocator = match Allocator::new(&AllocatorCreateDesc {
            instance: instance.raw.clone(),
            device: device.clone(),
            physical_device: physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        }) {
            Ok(a) => a,
            Err(e) => {
                destroy_all(instance, &device);
                return Err(VkError::Allocation {
                    name: "allocator".into(),
                    reason: e.to_string(),
                });
            }
        };
        // SAFETY: `family` was used to create the device with one queue.
        let queue = unsafe { device.get_device_queue(family, 0) };
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid device and create info.
        let pool = match unsafe { device.create_command_pool(&pool_info, None) } {
            Ok(p) => p,
            Err(e) => {
                drop(allocator);
                destroy_all(instance, &device);
                return Err(VkError::from_result("vkCreateCommandPool", e));
            }
        };
        let debug_device = instance
            .debug
            .as_ref()
            .map(|_| ash::ext::debug_utils::Device::new(&instance.raw, &device));
        let shared = Shared {
            instance,
            device,
            debug_device,
            queue: Mutex::new(queue),
            command_pool: Mutex::new(CommandState { pool, spare: None }),
            counters: Counters::default(),
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
            info,
        };
        shared.set_name(queue, "ambit queue");
        Ok(Gpu {
            shared: Arc::new(shared),
        })
    }

    /// How many objects of each kind were created on this device so far.
    pub fn object_counts(&self) -> ObjectCounts {
        self.shared.counters.snapshot()
    }

    /// The selected device and its limits.
    pub fn info(&self) -> &DeviceInfo {
        &self.shared.info
    }

    /// The validation messages counted so far (kept alive past the device's destruction).
    pub fn validation_log(&self) -> Arc<ValidationLog> {
        self.shared.instance.log.clone()
    }

    /// Whether the validation layer is enabled.
    pub fn validation_enabled(&self) -> bool {
        self.shared.instance.validation
    }

    /// Reports a message through the debug messenger as a layer would (test support).
    pub fn inject_validation_message(&self, error: bool, text: &CStr) -> bool {
        let severity = if error {
            vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
        } else {
            vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
        };
        self.shared.instance.inject_message(severity, text)
    }

    /// Provokes one real, harmless validation error: creates (and destroys) a buffer with
    /// no usage flags (VUID-VkBufferCreateInfo-usage-requiredbitmask). Test support for
    /// proving that the layer's messages are counted.
    pub fn provoke_validation_error(&self) -> Result<(), VkError> {
        let info = vk::BufferCreateInfo::default()
            .size(16)
            .usage(vk::BufferUsageFlags::empty());
        // SAFETY: the create info is invalid only in its usage flags, which implementations
        // ignore for creation; the buffer is never bound or used, and is destroyed at once.
        unsafe {
            let buffer = self
                .shared
                .device
                .create_buffer(&info, None)
                .check("vkCreateBuffer")?;
            self.shared.device.destroy_buffer(buffer, None);
        }
        Ok(())
    }
}
