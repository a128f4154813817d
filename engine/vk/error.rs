//! Errors of the Vulkan layer, each naming its cause and, where one exists, the fix.

use ash::vk;

/// Debian package that provides lavapipe, Mesa's CPU Vulkan driver.
pub const LAVAPIPE_HINT: &str =
    "install a Vulkan driver, e.g. `apt-get install mesa-vulkan-drivers` for lavapipe (CPU)";

/// A failure in the Vulkan layer. Each message says what failed and, where a user can fix
/// it, how.
#[derive(Debug, thiserror::Error)]
pub enum VkError {
    /// The Vulkan loader (`libvulkan.so.1`) could not be opened.
    #[error("Vulkan loader not found ({reason}); install it with `apt-get install libvulkan1`")]
    LoaderMissing {
        /// The loader's error.
        reason: String,
    },
    /// The loader found no driver.
    #[error(
        "no Vulkan driver (ICD) found: {LAVAPIPE_HINT}; check VK_DRIVER_FILES/VK_ICD_FILENAMES"
    )]
    NoDriver,
    /// `AMBIT_VALIDATION=require` but the Khronos validation layer is not installed.
    #[error("validation layer VK_LAYER_KHRONOS_validation requested but not installed; install it with `apt-get install vulkan-validationlayers` or set AMBIT_VALIDATION=off")]
    ValidationLayerMissing,
    /// No device has Vulkan 1.3 and a graphics + compute queue.
    #[error("no suitable Vulkan device (need Vulkan 1.3 with a graphics+compute queue); found: {found}. {LAVAPIPE_HINT}")]
    NoSuitableDevice {
        /// The devices there are.
        found: String,
    },
    /// No device name contains the requested one.
    #[error("no Vulkan device matches \"{wanted}\" (AMBIT_DEVICE / --device); available: {found}")]
    DeviceNotFound {
        /// The requested name.
        wanted: String,
        /// The devices there are.
        found: String,
    },
    /// A size exceeds a device limit.
    #[error("{what} of {requested} exceeds the device limit {limit}")]
    LimitExceeded {
        /// What was requested (e.g. "image width").
        what: &'static str,
        /// The requested value.
        requested: u64,
        /// The device's limit.
        limit: u64,
    },
    /// A size that must be positive is zero.
    #[error("{what} must be non-zero")]
    Zero {
        /// What is zero.
        what: &'static str,
    },
    /// `VK_ERROR_OUT_OF_{HOST,DEVICE}_MEMORY`: "host" or "device".
    #[error("out of {0} memory")]
    OutOfMemory(&'static str),
    /// gpu-allocator could not allocate (or make) memory.
    #[error("GPU memory allocation for {name} failed: {reason}")]
    Allocation {
        /// The resource's debug name.
        name: String,
        /// The allocator's error.
        reason: String,
    },
    /// A caller's device, queue or image lacks what ambit needs ([`super::Gpu::from_raw`],
    /// the embedding calls): the message names the missing feature, version or property.
    #[error("ambit needs {what}: {reason}")]
    Requirement {
        /// What ambit needs (e.g. "the device feature synchronization2").
        what: String,
        /// Why it is not there, and how to provide it.
        reason: String,
    },
    /// A layout outside [`super::sync::layout_access`]'s table, given without stages.
    #[error("image layout {layout} is not in ambit's table of layouts (vk::sync::layout_access); declare its stages and accesses with ExternalState::custom")]
    UnsupportedLayout {
        /// The layout, as `Debug` prints it.
        layout: String,
    },
    /// A barrier declared a `from` state other than the one the recorder tracks.
    #[error("barrier on image \"{image}\": declared {declared}, but it is in {actual}")]
    WrongState {
        /// The image's debug name.
        image: String,
        /// The declared state.
        declared: String,
        /// The tracked state.
        actual: String,
    },
    /// `VK_ERROR_DEVICE_LOST`.
    #[error("the Vulkan device was lost")]
    DeviceLost,
    /// Any other failing `VkResult`.
    #[error("{call} failed: {result}")]
    Call {
        /// The Vulkan call.
        call: &'static str,
        /// What it returned.
        result: vk::Result,
    },
}

impl VkError {
    /// Maps a `VkResult` error from `call` to the error a user can act on.
    pub(crate) fn from_result(call: &'static str, result: vk::Result) -> VkError {
        match result {
            vk::Result::ERROR_OUT_OF_HOST_MEMORY => VkError::OutOfMemory("host"),
            vk::Result::ERROR_OUT_OF_DEVICE_MEMORY => VkError::OutOfMemory("device"),
            vk::Result::ERROR_DEVICE_LOST => VkError::DeviceLost,
            vk::Result::ERROR_INCOMPATIBLE_DRIVER => VkError::NoDriver,
            vk::Result::ERROR_LAYER_NOT_PRESENT => VkError::ValidationLayerMissing,
            result => VkError::Call { call, result },
        }
    }
}

/// `result.map_err(...)` with the call's name.
pub(crate) trait Check<T> {
    fn check(self, call: &'static str) -> Result<T, VkError>;
}

impl<T> Check<T> for Result<T, vk::Result> {
    fn check(self, call: &'static str) -> Result<T, VkError> {
        self.map_err(|r| VkError::from_result(call, r))
    }
}
