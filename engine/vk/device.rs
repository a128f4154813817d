//! Physical-device selection, the logical device, its queue and the memory allocator.

use std::ffi::CStr;
use std::mem::ManuallyDrop;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

use super::error::{Check, VkError};
use super::instance::{Instance, ValidationLog, ValidationMode};
use super::timeline::{Timeline, UsePoint};

/// How to open the GPU.
#[derive(Clone, Debug)]
pub struct GpuOptions {
    /// Whether to enable the validation layer.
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
    /// The device's name (`VkPhysicalDeviceProperties::deviceName`).
    pub name: String,
    /// Discrete, integrated, virtual GPU, CPU or other.
    pub device_type: DeviceType,
    /// Driver name and version.
    pub driver: String,
    /// The device's Vulkan version, `major.minor.patch`.
    pub api_version: String,
    /// `maxImageDimension2D`.
    pub max_image_dimension_2d: u32,
    /// `maxImageDimensionCube`.
    pub max_image_dimension_cube: u32,
    /// `maxImageDimension3D`.
    pub max_image_dimension_3d: u32,
    /// Whether `R32G32B32A32_SFLOAT` images can be sampled with linear filtering
    /// (`SAMPLED_IMAGE_FILTER_LINEAR` in optimal tiling; optional in Vulkan).
    pub linear_filter_rgba32f: bool,
    /// `maxPushConstantsSize`, bytes.
    pub max_push_constants_size: u32,
    /// `maxUniformBufferRange`, bytes.
    pub max_uniform_buffer_range: u32,
    /// `minUniformBufferOffsetAlignment`, bytes: what a dynamic uniform window's start
    /// must be a multiple of.
    pub min_uniform_buffer_offset_alignment: u64,
    /// `maxComputeWorkGroupInvocations`.
    pub max_compute_work_group_invocations: u32,
    /// `subPixelPrecisionBits`.
    pub sub_pixel_precision_bits: u32,
    /// Nanoseconds per timestamp tick; `None` when the queue has no timestamps.
    pub timestamp_period_ns: Option<f32>,
    /// Whether the validation layer is on.
    pub validation: bool,
    /// The colour formats frames can be read from in place (see [`InPlaceTarget`]).
    pub in_place_targets: Vec<InPlaceTarget>,
}

/// A colour format a CPU device renders into a host-visible, linearly tiled image, read by
/// the host in place instead of copied into a buffer first. Only on CPU devices (lavapipe):
/// their device memory is host memory and linear their native layout, so the frame costs the
/// same and the copy (a first touch of every page of a fresh buffer) goes. GPUs keep
/// optimally tiled images and the copy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InPlaceTarget {
    /// The format.
    pub format: vk::Format,
    /// The largest image a linear colour attachment of this format may be.
    pub max_width: u32,
    /// As `max_width`, in height.
    pub max_height: u32,
}

/// The usage of the renderer's colour targets, read in place or not: rendered to, and copied
/// from (a bake's probe captures are copied into the reduction's buffer).
pub const IN_PLACE_USAGE: vk::ImageUsageFlags = vk::ImageUsageFlags::from_raw(
    vk::ImageUsageFlags::COLOR_ATTACHMENT.as_raw() | vk::ImageUsageFlags::TRANSFER_SRC.as_raw(),
);

/// The colour target formats the renderer may read in place.
const IN_PLACE_CANDIDATES: [vk::Format; 3] = [
    vk::Format::R8G8B8A8_SRGB,
    vk::Format::R16G16B16A16_SFLOAT,
    vk::Format::R32G32B32A32_SFLOAT,
];

impl DeviceInfo {
    /// Whether a `width × height` colour target of `format` can be read in place.
    pub fn reads_in_place(&self, format: vk::Format, width: u32, height: u32) -> bool {
        self.in_place_targets
            .iter()
            .any(|t| t.format == format && width <= t.max_width && height <= t.max_height)
    }

    /// Why a `width × height` frame cannot be rendered on this device (a side over
    /// `maxImageDimension2D`), or `None` when it can.
    pub fn frame_too_large(&self, width: u32, height: u32) -> Option<String> {
        frame_too_large(width, height, self.max_image_dimension_2d)
    }
}

/// Why a `width × height` frame does not fit images of at most `limit` texels a side, or
/// `None` when it does.
pub fn frame_too_large(width: u32, height: u32, limit: u32) -> Option<String> {
    (width > limit || height > limit)
        .then(|| format!("{width}x{height} exceeds the device's largest image ({limit}x{limit})"))
}

/// What kind of device it is (`VkPhysicalDeviceType`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DeviceType {
    /// A discrete GPU.
    DiscreteGpu,
    /// A GPU integrated with the host's CPU.
    IntegratedGpu,
    /// A virtual GPU (a virtualised environment's).
    VirtualGpu,
    /// An implementation running on the host's CPU (lavapipe).
    Cpu,
    /// Any other type.
    Other,
}

impl DeviceType {
    /// The type of a `VkPhysicalDeviceType`.
    pub fn from_vk(t: vk::PhysicalDeviceType) -> DeviceType {
        match t {
            vk::PhysicalDeviceType::DISCRETE_GPU => DeviceType::DiscreteGpu,
            vk::PhysicalDeviceType::INTEGRATED_GPU => DeviceType::IntegratedGpu,
            vk::PhysicalDeviceType::VIRTUAL_GPU => DeviceType::VirtualGpu,
            vk::PhysicalDeviceType::CPU => DeviceType::Cpu,
            _ => DeviceType::Other,
        }
    }

    /// How it is written in reports: `discrete GPU`, `integrated GPU`, `virtual GPU`, `CPU`
    /// or `other`.
    pub fn name(self) -> &'static str {
        match self {
            DeviceType::DiscreteGpu => "discrete GPU",
            DeviceType::IntegratedGpu => "integrated GPU",
            DeviceType::VirtualGpu => "virtual GPU",
            DeviceType::Cpu => "CPU",
            DeviceType::Other => "other",
        }
    }

    /// Preference among suitable devices: real GPUs first, then CPU implementations.
    fn rank(self) -> u32 {
        match self {
            DeviceType::DiscreteGpu => 0,
            DeviceType::IntegratedGpu => 1,
            DeviceType::VirtualGpu => 2,
            DeviceType::Cpu => 3,
            DeviceType::Other => 4,
        }
    }
}

impl std::fmt::Display for DeviceType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// How many Vulkan objects of each kind the engine has created on a device (destroyed ones
/// included): steady-state frames must leave these unchanged.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ObjectCounts {
    /// Buffers.
    pub buffers: u64,
    /// Images.
    pub images: u64,
    /// Descriptor sets.
    pub descriptor_sets: u64,
    /// Pipelines.
    pub pipelines: u64,
    /// Command buffers.
    pub command_buffers: u64,
    /// Fences.
    pub fences: u64,
}

/// How many of the engine's Vulkan objects of each kind exist on a device now (created and
/// not yet destroyed): what a long-running host watches to see that memory stays bounded.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LiveObjects {
    /// Buffers.
    pub buffers: u64,
    /// Images.
    pub images: u64,
    /// Descriptor sets (each with its own pool).
    pub descriptor_sets: u64,
    /// Pipelines.
    pub pipelines: u64,
}

/// What the memory allocator holds (gpu-allocator's report; a shared allocator's
/// allocations of the caller's included).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MemoryUsage {
    /// Live allocations.
    pub allocations: usize,
    /// Bytes of all live allocations.
    pub allocated_bytes: u64,
    /// Bytes of the device memory blocks the allocator holds (allocated or free).
    pub reserved_bytes: u64,
}

/// The counters behind [`ObjectCounts`] (created so far) and [`LiveObjects`] (alive now).
#[derive(Debug, Default)]
pub(crate) struct Counters {
    pub buffers: AtomicU64,
    pub images: AtomicU64,
    pub descriptor_sets: AtomicU64,
    pub pipelines: AtomicU64,
    pub command_buffers: AtomicU64,
    pub fences: AtomicU64,
    pub live_buffers: AtomicU64,
    pub live_images: AtomicU64,
    pub live_descriptor_sets: AtomicU64,
    pub live_pipelines: AtomicU64,
    /// Counts down to an injected allocation failure: at 1 the next allocation fails (and
    /// the count goes to 0, no failure pending); see [`Gpu::fail_allocation`].
    #[cfg(feature = "test-support")]
    pub fail_allocation_in: AtomicU64,
}

impl Counters {
    /// Whether the allocation being made now is the one [`Gpu::fail_allocation`] asked to fail.
    #[cfg(feature = "test-support")]
    pub fn injected_allocation_failure(&self) -> bool {
        self.fail_allocation_in
            .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |n| n.checked_sub(1))
            == Ok(1)
    }

    pub fn bump(counter: &AtomicU64) {
        counter.fetch_add(1, Ordering::Relaxed);
    }

    /// One object of a live counter fewer (its owner's `Drop`).
    pub fn drop_one(counter: &AtomicU64) {
        counter.fetch_sub(1, Ordering::Relaxed);
    }

    fn live(&self) -> LiveObjects {
        let get = |c: &AtomicU64| c.load(Ordering::Relaxed);
        LiveObjects {
            buffers: get(&self.live_buffers),
            images: get(&self.live_images),
            descriptor_sets: get(&self.live_descriptor_sets),
            pipelines: get(&self.live_pipelines),
        }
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

/// The memory allocator: ambit's own, or the caller's (shared, never dropped by ambit
/// while the caller holds it).
pub(crate) enum AllocatorRef {
    Own(ManuallyDrop<Box<Mutex<Allocator>>>),
    Caller(Arc<Mutex<Allocator>>),
}

/// The device core shared by every resource (see the module invariants in `vk`).
pub(crate) struct Shared {
    pub instance: Instance,
    pub device: ash::Device,
    /// Whether ambit created the device (and the instance): only then does it destroy them.
    pub owns_device: bool,
    pub debug_device: Option<ash::ext::debug_utils::Device>,
    pub queue: Mutex<vk::Queue>,
    pub command_pool: Mutex<CommandState>,
    pub counters: Counters,
    /// Where ambit's submissions and the caller's recordings stand (deferred deletion).
    pub timeline: Timeline,
    pub allocator: AllocatorRef,
    pub info: DeviceInfo,
    /// `VK_EXT_calibrated_timestamps`, when enabled on ambit's own device (`calibrate`).
    pub calibrator: std::sync::OnceLock<super::calibrate::Calibrator>,
    /// When the last fence wait of [`Gpu::submit`] returned (`calibrate`'s fallback).
    pub last_fence: Mutex<Option<std::time::Instant>>,
}

impl Shared {
    pub fn allocator(&self) -> MutexGuard<'_, Allocator> {
        let mutex = match &self.allocator {
            AllocatorRef::Own(a) => &***a,
            AllocatorRef::Caller(a) => &**a,
        };
        mutex.lock().unwrap_or_else(|p| p.into_inner())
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
        // SAFETY: every resource holds an `Arc<Shared>`, so none is alive now. On ambit's own
        // device, waiting idle leaves no command buffer pending; on a caller's device every
        // submission of ambit's pool was waited for by `Gpu::submit`, and the caller has
        // completed the command buffers ambit recorded into (`ExternalCommandBuffer::new`'s
        // contract), so nothing of ambit's is in use. Teardown follows creation in reverse;
        // the caller's device, instance and allocator are left alone.
        unsafe {
            if self.owns_device {
                let _ = self.device.device_wait_idle();
            }
            let state = self
                .command_pool
                .get_mut()
                .unwrap_or_else(|p| p.into_inner());
            if let Some((_, fence)) = state.spare.take() {
                self.device.destroy_fence(fence, None);
            }
            // Frees the spare command buffer too.
            self.device.destroy_command_pool(state.pool, None);
            if let AllocatorRef::Own(a) = &mut self.allocator {
                ManuallyDrop::drop(a);
            }
            if self.owns_device {
                self.device.destroy_device(None);
            }
            self.instance.destroy();
        }
    }
}

/// The device features ambit needs, all core Vulkan 1.3 (`VkPhysicalDeviceVulkan13Features`).
/// No extension is needed (`VK_EXT_calibrated_timestamps` is enabled when offered: traces).
pub const REQUIRED_FEATURES: [&str; 2] = ["dynamicRendering", "synchronization2"];

/// The Vulkan version ambit needs of the instance (`VkApplicationInfo::apiVersion`) and of the
/// physical device.
pub const REQUIRED_API_VERSION: u32 = vk::API_VERSION_1_3;

/// Which of [`REQUIRED_FEATURES`] the caller enabled when creating its device.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EnabledFeatures {
    /// `VkPhysicalDeviceVulkan13Features::dynamicRendering`.
    pub dynamic_rendering: bool,
    /// `VkPhysicalDeviceVulkan13Features::synchronization2`.
    pub synchronization2: bool,
}

impl EnabledFeatures {
    /// What the caller chained into its `VkDeviceCreateInfo`.
    pub fn from_vulkan13(f: &vk::PhysicalDeviceVulkan13Features<'_>) -> EnabledFeatures {
        EnabledFeatures {
            dynamic_rendering: f.dynamic_rendering == vk::TRUE,
            synchronization2: f.synchronization2 == vk::TRUE,
        }
    }

    fn list(&self) -> [(&'static str, bool); 2] {
        [
            (REQUIRED_FEATURES[0], self.dynamic_rendering),
            (REQUIRED_FEATURES[1], self.synchronization2),
        ]
    }
}

/// The caller's Vulkan objects that [`Gpu::from_raw`] wraps. ambit clones the `ash` tables
/// (cheap) and never destroys any of these.
pub struct RawGpu {
    /// The loader the instance was created with.
    pub entry: ash::Entry,
    /// The caller's instance.
    pub instance: ash::Instance,
    /// `VkApplicationInfo::apiVersion` the instance was created with (≥ 1.3).
    pub instance_api_version: u32,
    /// The physical device the device was created on.
    pub physical_device: vk::PhysicalDevice,
    /// The caller's device.
    pub device: ash::Device,
    /// A queue of `queue_family`; ambit submits to it only from the calls that say so.
    pub queue: vk::Queue,
    /// The queue's family: it must support graphics and compute.
    pub queue_family: u32,
    /// The device features the caller enabled (checked against [`REQUIRED_FEATURES`]).
    pub enabled_features: EnabledFeatures,
    /// Whether the instance has `VK_EXT_debug_utils` enabled: ambit then names its objects.
    pub debug_utils: bool,
    /// Whether the caller enabled the validation layer (reported in [`DeviceInfo`]; the
    /// caller's own messenger receives the messages).
    pub validation: bool,
    /// The caller's allocator, shared; `None`: ambit makes its own on the caller's device.
    pub allocator: Option<Arc<Mutex<Allocator>>>,
}

fn version_name(v: u32) -> String {
    format!(
        "{}.{}.{}",
        vk::api_version_major(v),
        vk::api_version_minor(v),
        vk::api_version_patch(v)
    )
}

/// Checks a caller's device against what ambit needs; the error names the first gap (pure
/// but for the queries on `raw`).
fn check_requirements(raw: &RawGpu) -> Result<(), VkError> {
    let gap = |what: String, reason: String| Err(VkError::Requirement { what, reason });
    if raw.instance_api_version < REQUIRED_API_VERSION {
        return gap(
            "an instance of Vulkan 1.3".into(),
            format!(
                "it was created with apiVersion {}; set VkApplicationInfo::apiVersion to 1.3",
                version_name(raw.instance_api_version)
            ),
        );
    }
    // SAFETY: the caller guarantees a live instance and one of its physical devices.
    let props = unsafe {
        raw.instance
            .get_physical_device_properties(raw.physical_device)
    };
    if props.api_version < REQUIRED_API_VERSION {
        return gap(
            "a Vulkan 1.3 device".into(),
            format!("the device supports {}", version_name(props.api_version)),
        );
    }
    // SAFETY: as above.
    let families = unsafe {
        raw.instance
            .get_physical_device_queue_family_properties(raw.physical_device)
    };
    let wanted = vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE;
    match families.get(raw.queue_family as usize) {
        None => {
            return gap(
                "a valid queue family".into(),
                format!(
                    "queue family {} does not exist (the device has {})",
                    raw.queue_family,
                    families.len()
                ),
            )
        }
        Some(f) if !f.queue_flags.contains(wanted) => {
            return gap(
                "a graphics + compute queue".into(),
                format!(
                    "queue family {} supports {:?}",
                    raw.queue_family, f.queue_flags
                ),
            )
        }
        Some(_) => {}
    }
    let mut supported13 = vk::PhysicalDeviceVulkan13Features::default();
    let mut features2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut supported13);
    // SAFETY: as above; the chain lives through the call.
    unsafe {
        raw.instance
            .get_physical_device_features2(raw.physical_device, &mut features2)
    };
    let supported = EnabledFeatures::from_vulkan13(&supported13);
    for ((name, enabled), (_, available)) in raw
        .enabled_features
        .list()
        .into_iter()
        .zip(supported.list())
    {
        if !available {
            return gap(
                format!("the device feature {name}"),
                "the device does not support it".into(),
            );
        }
        if !enabled {
            return gap(
                format!("the device feature {name}"),
                "it is not enabled: chain Gpu::required_features() into VkDeviceCreateInfo".into(),
            );
        }
    }
    Ok(())
}

/// An open GPU: instance, device, one graphics+compute queue and the allocator.
/// Cheap to clone (an `Arc`).
#[derive(Clone)]
pub struct Gpu {
    pub(crate) shared: Arc<Shared>,
}

/// What a physical device is, its limits and the queue family's timestamp support.
fn device_info(
    instance: &ash::Instance,
    physical: vk::PhysicalDevice,
    family: u32,
    validation: bool,
) -> DeviceInfo {
    // SAFETY: `physical` belongs to `instance` (both live); the chain lives through the call.
    let (props, driver, families, rgba32f) = unsafe {
        let props = instance.get_physical_device_properties(physical);
        let rgba32f = instance
            .get_physical_device_format_properties(physical, vk::Format::R32G32B32A32_SFLOAT);
        let mut driver = vk::PhysicalDeviceDriverProperties::default();
        let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver);
        instance.get_physical_device_properties2(physical, &mut props2);
        let name = CStr::from_ptr(driver.driver_name.as_ptr())
            .to_string_lossy()
            .into_owned();
        let ver = CStr::from_ptr(driver.driver_info.as_ptr())
            .to_string_lossy()
            .into_owned();
        let families = instance.get_physical_device_queue_family_properties(physical);
        (
            props,
            format!("{name} {ver}").trim().to_string(),
            families,
            rgba32f,
        )
    };
    let in_place_targets = if props.device_type == vk::PhysicalDeviceType::CPU {
        IN_PLACE_CANDIDATES
            .iter()
            .filter_map(|&format| {
                // SAFETY: as above; a plain query.
                let p = unsafe {
                    instance.get_physical_device_image_format_properties(
                        physical,
                        format,
                        vk::ImageType::TYPE_2D,
                        vk::ImageTiling::LINEAR,
                        IN_PLACE_USAGE,
                        vk::ImageCreateFlags::empty(),
                    )
                }
                .ok()?;
                Some(InPlaceTarget {
                    format,
                    max_width: p.max_extent.width,
                    max_height: p.max_extent.height,
                })
            })
            .collect()
    } else {
        Vec::new()
    };
    let limits = &props.limits;
    DeviceInfo {
        name: props
            .device_name_as_c_str()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        device_type: DeviceType::from_vk(props.device_type),
        driver,
        api_version: version_name(props.api_version),
        max_image_dimension_2d: limits.max_image_dimension2_d,
        max_image_dimension_cube: limits.max_image_dimension_cube,
        max_image_dimension_3d: limits.max_image_dimension3_d,
        linear_filter_rgba32f: rgba32f
            .optimal_tiling_features
            .contains(vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR),
        max_push_constants_size: limits.max_push_constants_size,
        max_uniform_buffer_range: limits.max_uniform_buffer_range,
        min_uniform_buffer_offset_alignment: limits.min_uniform_buffer_offset_alignment,
        max_compute_work_group_invocations: limits.max_compute_work_group_invocations,
        sub_pixel_precision_bits: limits.sub_pixel_precision_bits,
        timestamp_period_ns: families
            .get(family as usize)
            .is_some_and(|f| f.timestamp_valid_bits > 0)
            .then_some(limits.timestamp_period),
        validation,
        in_place_targets,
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
            Ok((physical, device, family, info, calibrated)) => {
                // SAFETY: `family` was used to create the device with one queue.
                let queue = unsafe { device.get_device_queue(family, 0) };
                let gpu = Self::finish(instance, physical, device, (family, queue), info, None)?;
                if calibrated {
                    let s = &gpu.shared;
                    let c = super::calibrate::Calibrator::new(&s.instance, &s.device);
                    let _ = s.calibrator.set(c);
                }
                Ok(gpu)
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
    ) -> Result<(vk::PhysicalDevice, ash::Device, u32, DeviceInfo, bool), VkError> {
        let all = Self::candidates(instance)?;
        if all.is_empty() {
            return Err(VkError::NoDriver);
        }
        let found = all
            .iter()
            .map(|c| format!("{} ({})", c.name, DeviceType::from_vk(c.props.device_type)))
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
                .min_by_key(|c| DeviceType::from_vk(c.props.device_type).rank()),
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
        // The one optional extension: GPU timestamps on the host clock (traces).
        let calibrated = super::calibrate::extension(instance, c.physical);
        let extensions: Vec<_> = calibrated.iter().map(|n| n.as_ptr()).collect();
        let info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_info)
            .enabled_extension_names(&extensions)
            .push_next(&mut features13);
        // SAFETY: `c.physical` belongs to `instance`; `info` and its chain live through the call.
        let device = unsafe { instance.raw.create_device(c.physical, &info, None) }
            .check("vkCreateDevice")?;

        let info = device_info(&instance.raw, c.physical, family, instance.validation);
        Ok((c.physical, device, family, info, calibrated.is_some()))
    }

    /// Wraps a caller's instance, device and queue (see the README, "Embedding ambit"):
    /// checks [`REQUIRED_API_VERSION`], the queue family and [`REQUIRED_FEATURES`], naming
    /// the first one missing. ambit creates nothing global (no instance, device or debug
    /// messenger; its own allocator only when `raw.allocator` is `None`), only the objects of
    /// its own work (a command pool for its synchronous submissions, pipelines, buffers,
    /// images), and destroys exactly those: the caller destroys its device after the last
    /// clone of this `Gpu` and everything made from it is dropped.
    ///
    /// ```no_run
    /// use ambit::vk::raw as vk;
    /// use ambit::vk::{EnabledFeatures, Gpu, RawGpu, VkError};
    ///
    /// /// The host created `device` with `Gpu::required_features()` chained in.
    /// fn wrap(
    ///     entry: &ash::Entry,
    ///     instance: &ash::Instance,
    ///     physical_device: vk::PhysicalDevice,
    ///     device: &ash::Device,
    ///     queue: vk::Queue,
    ///     queue_family: u32,
    /// ) -> Result<Gpu, VkError> {
    ///     Gpu::from_raw(RawGpu {
    ///         entry: entry.clone(),
    ///         instance: instance.clone(),
    ///         instance_api_version: vk::API_VERSION_1_3,
    ///         physical_device,
    ///         device: device.clone(),
    ///         queue,
    ///         queue_family,
    ///         enabled_features: EnabledFeatures::from_vulkan13(&Gpu::required_features()),
    ///         debug_utils: false,
    ///         validation: false,
    ///         allocator: None,
    ///     })
    /// }
    /// ```
    pub fn from_raw(raw: RawGpu) -> Result<Gpu, VkError> {
        check_requirements(&raw)?;
        let info = device_info(
            &raw.instance,
            raw.physical_device,
            raw.queue_family,
            raw.validation,
        );
        let instance = Instance::borrowed(raw.entry, raw.instance, raw.debug_utils, raw.validation);
        let allocator = raw.allocator.map(AllocatorRef::Caller);
        Self::finish(
            instance,
            raw.physical_device,
            raw.device,
            (raw.queue_family, raw.queue),
            info,
            allocator,
        )
    }

    /// What ambit needs enabled in `VkPhysicalDeviceVulkan13Features`, to chain into the
    /// caller's `VkDeviceCreateInfo` (its `p_next` is null).
    pub fn required_features() -> vk::PhysicalDeviceVulkan13Features<'static> {
        vk::PhysicalDeviceVulkan13Features::default()
            .dynamic_rendering(true)
            .synchronization2(true)
    }

    /// Whether ambit created this device (`Gpu::new`) or wraps a caller's (`Gpu::from_raw`).
    pub fn owns_device(&self) -> bool {
        self.shared.owns_device
    }

    /// Completes a `Gpu` on an owned device (`allocator: None`, queue 0 of `family` fetched)
    /// or a caller's one (queue given). On error, an owned device and instance are destroyed.
    fn finish(
        instance: Instance,
        physical: vk::PhysicalDevice,
        device: ash::Device,
        (family, queue): (u32, vk::Queue),
        info: DeviceInfo,
        allocator: Option<AllocatorRef>,
    ) -> Result<Gpu, VkError> {
        let owns_device = instance.owned;
        let destroy_all = |mut instance: Instance, device: &ash::Device| {
            // SAFETY: nothing else was created from `device` yet; a caller's device and
            // instance are left alone (`destroy` only releases the log of a borrowed one).
            unsafe {
                if owns_device {
                    device.destroy_device(None);
                }
                instance.destroy();
            }
        };
        let allocator = match allocator {
            Some(a) => a,
            None => match Allocator::new(&AllocatorCreateDesc {
                instance: instance.raw.clone(),
                device: device.clone(),
                physical_device: physical,
                debug_settings: Default::default(),
                buffer_device_address: false,
                allocation_sizes: Default::default(),
            }) {
                Ok(a) => AllocatorRef::Own(ManuallyDrop::new(Box::new(Mutex::new(a)))),
                Err(e) => {
                    destroy_all(instance, &device);
                    return Err(VkError::Allocation {
                        name: "allocator".into(),
                        reason: e.to_string(),
                    });
                }
            },
        };
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid device and create info.
        let pool = match unsafe { device.create_command_pool(&pool_info, None) } {
            Ok(p) => p,
            Err(e) => {
                if let AllocatorRef::Own(mut a) = allocator {
                    // SAFETY: dropped once, before the device.
                    unsafe { ManuallyDrop::drop(&mut a) };
                }
                destroy_all(instance, &device);
                return Err(VkError::from_result("vkCreateCommandPool", e));
            }
        };
        let debug_device = instance
            .naming
            .then(|| ash::ext::debug_utils::Device::new(&instance.raw, &device));
        let shared = Shared {
            instance,
            device,
            owns_device,
            debug_device,
            queue: Mutex::new(queue),
            command_pool: Mutex::new(CommandState { pool, spare: None }),
            counters: Counters::default(),
            timeline: Timeline::default(),
            allocator,
            info,
            calibrator: std::sync::OnceLock::new(),
            last_fence: Mutex::new(None),
        };
        if owns_device {
            shared.set_name(queue, "ambit queue");
        }
        Ok(Gpu {
            shared: Arc::new(shared),
        })
    }

    /// How many objects of each kind were created on this device so far.
    pub fn object_counts(&self) -> ObjectCounts {
        self.shared.counters.snapshot()
    }

    /// How many of ambit's buffers, images, descriptor sets and pipelines exist on this
    /// device now.
    pub fn live_objects(&self) -> LiveObjects {
        self.shared.counters.live()
    }

    /// What the memory allocator holds now.
    pub fn memory_usage(&self) -> MemoryUsage {
        let report = self.shared.allocator().generate_report();
        MemoryUsage {
            allocations: report.allocations.len(),
            allocated_bytes: report.total_allocated_bytes,
            reserved_bytes: report.total_capacity_bytes,
        }
    }

    /// Whether the GPU is past `point`: its submission has completed and the caller has
    /// declared its recording complete ([`Gpu::recordings_completed`]). See
    /// [`UsePoint`] for the two timelines.
    pub fn is_complete(&self, point: UsePoint) -> bool {
        self.shared.timeline.is_complete(point)
    }

    /// How many recordings into callers' command buffers were made on this device so far:
    /// the number of the latest one (what to pass to [`Gpu::recordings_completed`] once the
    /// command buffers recorded up to now have completed).
    pub fn recordings(&self) -> u64 {
        self.shared.timeline.recordings()
    }

    /// Declares recordings `1..=through` complete (values past [`Gpu::recordings`] count as
    /// [`Gpu::recordings`]): what they used may now be destroyed, e.g. what a
    /// `Renderer` evicted from its caches after a frame recorded into the caller's command
    /// buffer. Until this is called, such objects are kept until their owner is dropped.
    ///
    /// # Safety
    /// Every command buffer that ambit recorded into with one of these recordings
    /// ([`Gpu::record_into`], `Renderer::record`) has completed execution or was reset, and
    /// will not be submitted again: e.g. the host waited for the fence of the submission that
    /// carried the last of them.
    pub unsafe fn recordings_completed(&self, through: u64) {
        self.shared.timeline.declare_recordings_complete(through);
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

    /// Makes the `n`-th device-memory allocation from now on fail as the allocator fails when
    /// the device has no memory left (`n = 1`: the next one; `0`: none). Test support for
    /// the fault tests (feature `test-support`). Returns the count it replaces: non-zero when
    /// the failure asked for before was never reached.
    #[cfg(feature = "test-support")]
    pub fn fail_allocation(&self, n: u64) -> u64 {
        self.shared
            .counters
            .fail_allocation_in
            .swap(n, Ordering::Relaxed)
    }

    /// Reports a message through the debug messenger as a layer would (test support, feature
    /// `test-support`).
    #[cfg(feature = "test-support")]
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
    /// proving that the layer's messages are counted (feature `test-support`).
    #[cfg(feature = "test-support")]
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_fits_up_to_the_limit_on_each_side() {
        assert_eq!(frame_too_large(16384, 16384, 16384), None);
        assert_eq!(frame_too_large(1, 1, 1), None);
        assert_eq!(
            frame_too_large(16385, 8, 16384).as_deref(),
            Some("16385x8 exceeds the device's largest image (16384x16384)")
        );
        assert_eq!(
            frame_too_large(8, 16385, 16384).as_deref(),
            Some("8x16385 exceeds the device's largest image (16384x16384)")
        );
        assert!(frame_too_large(9000, 9000, 8192).is_some());
    }
}
