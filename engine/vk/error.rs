//! Errors of the Vulkan layer, each naming its cause and, where one exists, the fix.

use ash::vk;

/// Debian package that provides lavapipe, Mesa's CPU Vulkan driver.
pub const LAVAPIPE_HINT: &str =
    "install a Vulkan driver, e.g. `apt-get install mesa-vulkan-drivers` for lavapipe (CPU)";

/// A failure in the Vulkan layer.
#[derive(Debug, thiserror::Error)]
pub enum VkError {
    #[error("Vulkan loader not found ({reason}); install it with `apt-get install libvulkan1`")]
    LoaderMissing { reason: String },
    #[error(
        "no Vulkan driver (ICD) found: {LAVAPIPE_HINT}; check VK_DRIVER_FILES/VK_ICD_FILENAMES"
    )]
    NoDriver,
    #[error("validation layer VK_LAYER_KHRONOS_validation requested but not installed; install it with `apt-get install vulkan-validationlayers` or set AMBIT_VALIDATION=off")]
    ValidationLayerMissing,
    #[error("no suitable Vulkan device (need Vulkan 1.3 with a graphics+compute queue); found: {found}. {LAVAPIPE_HINT}")]
    NoSuitableDevice { found: String },
    #[error("no Vulkan device matches \"{wanted}\" (AMBIT_DEVICE / --device); available: {found}")]
    DeviceNotFound { wanted: String, found: String },
    #[error("{what} of {requested} exceeds the device limit {limit}")]
    LimitExceeded {
        what: &'static str,
        requested: u64,
        limit: u64,
    },
    #[error("{what} must be non-zero")]
    Zero { what: &'static str },
    #[error("out of {0} memory")]
    OutOfMemory(&'static str),
    #[error("GPU memory allocation for {name} failed: {reason}")]
    Allocation { name: String, reason: String },
    #[error("ambit needs {what}: {reason}")]
    Requirement { what: String, reason: String },
    #[error("image layout {layout} is not in ambit's table of layouts (vk::sync::layout_access); declare its stages and accesses with ExternalState::custom")]
    UnsupportedLayout { layout: String },
    #[error("barrier on image \"{image}\": declared {declared}, but it is in {actual}")]
    WrongState {
        image: String,
        declared: String,
        actual: String,
    },
    #[error("the Vulkan device was lost")]
    DeviceLost,
    #[error("{call} failed: {result}")]
    Call {
        call: &'static str,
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
