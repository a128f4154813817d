//! Instance creation, the validation layer and the debug-utils messenger that counts its
//! messages.

use std::ffi::{c_void, CStr};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use ash::vk;

use super::error::{Check, VkError};

pub(crate) const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// Whether to enable `VK_LAYER_KHRONOS_validation`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ValidationMode {
    /// Enable it when installed.
    Auto,
    /// Fail when it is not installed (the test suite uses this).
    Require,
    /// Never enable it (the default: the layer costs 50-100 ms per process and slows every
    /// call).
    Disable,
}

impl ValidationMode {
    /// Reads `AMBIT_VALIDATION` (`require`, `auto`, `off`; unset or empty means `off`).
    pub fn from_env() -> ValidationMode {
        match std::env::var("AMBIT_VALIDATION").as_deref() {
            Ok("require") | Ok("on") | Ok("1") => ValidationMode::Require,
            Ok("auto") => ValidationMode::Auto,
            _ => ValidationMode::Disable,
        }
    }
}

/// Messages reported through the debug-utils messenger, counted by severity.
/// Outlives the device: leaks reported at `vkDestroyDevice` are still counted.
#[derive(Debug, Default)]
pub struct ValidationLog {
    errors: AtomicU64,
    warnings: AtomicU64,
    messages: Mutex<Vec<String>>,
}

impl ValidationLog {
    /// Errors reported so far.
    pub fn errors(&self) -> u64 {
        self.errors.load(Ordering::SeqCst)
    }

    /// Warnings reported so far.
    pub fn warnings(&self) -> u64 {
        self.warnings.load(Ordering::SeqCst)
    }

    /// The texts of the errors and warnings (the first 64).
    pub fn messages(&self) -> Vec<String> {
        self.messages
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
    }

    /// Counts and logs one message. Loader messages (type GENERAL) are counted but logged at
    /// debug level: the error they accompany is reported to the user with its fix.
    fn record(
        &self,
        severity: vk::DebugUtilsMessageSeverityFlagsEXT,
        types: vk::DebugUtilsMessageTypeFlagsEXT,
        text: String,
    ) {
        let quiet = types == vk::DebugUtilsMessageTypeFlagsEXT::GENERAL;
        let counter = if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
            if quiet {
                log::debug!("vulkan loader: {text}");
            } else {
                log::error!("vulkan: {text}");
            }
            &self.errors
        } else if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING) {
            if quiet {
                log::debug!("vulkan loader: {text}");
            } else {
                log::warn!("vulkan: {text}");
            }
            &self.warnings
        } else {
            log::debug!("vulkan: {text}");
            return;
        };
        counter.fetch_add(1, Ordering::SeqCst);
        let mut messages = self.messages.lock().unwrap_or_else(|p| p.into_inner());
        if messages.len() < 64 {
            messages.push(text);
        }
    }
}

unsafe extern "system" fn debug_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the loader passes valid callback data for the duration of the call, and `user`
    // is the `ValidationLog` pointer that `Instance` keeps alive until after the messenger is
    // destroyed.
    let (log, text) = unsafe {
        let log = &*(user as *const ValidationLog);
        let data = &*data;
        let text = if data.p_message.is_null() {
            String::from("(no message)")
        } else {
            CStr::from_ptr(data.p_message)
                .to_string_lossy()
                .into_owned()
        };
        (log, text)
    };
    log.record(severity, types, text);
    vk::FALSE
}

/// The Vulkan instance with its optional messenger.
pub(crate) struct Instance {
    /// Keeps the loader library loaded for as long as the instance lives.
    pub entry: ash::Entry,
    pub raw: ash::Instance,
    pub debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    pub validation: bool,
    /// Whether ambit created the instance (and so destroys it).
    pub owned: bool,
    /// Whether `VK_EXT_debug_utils` is enabled, so objects can be named.
    pub naming: bool,
    /// Raw pointer from `Arc::into_raw`, owned by this instance, reclaimed in `destroy`.
    log_ptr: *const ValidationLog,
    pub log: Arc<ValidationLog>,
}

// SAFETY: the raw pointer is only an extra reference count of `log` (which is Send + Sync);
// ash handles are plain handles usable from any thread with external synchronization, which
// the owning `Gpu` provides.
unsafe impl Send for Instance {}
// SAFETY: as above; no interior state is mutated through `&Instance`.
unsafe impl Sync for Instance {}

fn messenger_info(log: *const ValidationLog) -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(
            vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
                | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                | vk::DebugUtilsMessageSeverityFlagsEXT::INFO,
        )
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE
                | vk::DebugUtilsMessageTypeFlagsEXT::GENERAL,
        )
        .pfn_user_callback(Some(debug_callback))
        .user_data(log as *mut c_void)
}

impl Instance {
    pub fn new(mode: ValidationMode) -> Result<Instance, VkError> {
        // `AMBIT_VULKAN_LIBRARY` names another loader library (default: the system's).
        let custom = std::env::var_os("AMBIT_VULKAN_LIBRARY").filter(|p| !p.is_empty());
        // SAFETY: loading the loader runs its initialisation code; ash requires the library
        // to be a genuine Vulkan loader, which libvulkan.so.1 is and a user-named one must be.
        let entry = unsafe {
            match &custom {
                Some(path) => ash::Entry::load_from(path),
                None => ash::Entry::load(),
            }
        }
        .map_err(|e| VkError::LoaderMissing {
            reason: e.to_string(),
        })?;
        // SAFETY: plain enumeration calls on a loaded entry.
        let layers = unsafe { entry.enumerate_instance_layer_properties() }
            .check("vkEnumerateInstanceLayerProperties")?;
        let has_layer = layers
            .iter()
            .any(|l| l.layer_name_as_c_str().is_ok_and(|n| n == VALIDATION_LAYER));
        // SAFETY: as above.
        let extensions = unsafe { entry.enumerate_instance_extension_properties(None) }
            .check("vkEnumerateInstanceExtensionProperties")?;
        let has_debug_utils = extensions.iter().any(|e| {
            e.extension_name_as_c_str()
                .is_ok_and(|n| n == ash::ext::debug_utils::NAME)
        });
        let validation = match mode {
            ValidationMode::Disable => false,
            ValidationMode::Auto => has_layer,
            ValidationMode::Require if !has_layer => return Err(VkError::ValidationLayerMissing),
            ValidationMode::Require => true,
        };
        let use_debug = has_debug_utils;

        let log = Arc::new(ValidationLog::default());
        let log_ptr = Arc::into_raw(log.clone());
        let app = vk::ApplicationInfo::default()
            .application_name(c"ambit")
            .engine_name(c"ambit")
            .api_version(vk::API_VERSION_1_3);
        let layer_names = if validation {
            vec![VALIDATION_LAYER.as_ptr()]
        } else {
            vec![]
        };
        let ext_names = if use_debug {
            vec![ash::ext::debug_utils::NAME.as_ptr()]
        } else {
            vec![]
        };
        let mut early_messenger = messenger_info(log_ptr);
        let mut info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layer_names)
            .enabled_extension_names(&ext_names);
        if use_debug {
            info = info.push_next(&mut early_messenger);
        }
        // SAFETY: `info` and everything it points to live until the call returns.
        let created = unsafe { entry.create_instance(&info, None) };
        let raw = match created {
            Ok(raw) => raw,
            Err(e) => {
                // SAFETY: reclaims the reference made by `into_raw` above; nothing else holds it.
                drop(unsafe { Arc::from_raw(log_ptr) });
                return Err(VkError::from_result("vkCreateInstance", e));
            }
        };
        let debug = if use_debug {
            let loader = ash::ext::debug_utils::Instance::new(&entry, &raw);
            // SAFETY: valid instance with the extension enabled; `log_ptr` outlives the
            // messenger (reclaimed in `destroy` after the messenger is destroyed).
            let messenger =
                unsafe { loader.create_debug_utils_messenger(&messenger_info(log_ptr), None) }
                    .check("vkCreateDebugUtilsMessengerEXT")?;
            Some((loader, messenger))
        } else {
            None
        };
        Ok(Instance {
            entry,
            raw,
            naming: debug.is_some(),
            debug,
            validation,
            owned: true,
            log_ptr,
            log,
        })
    }

    /// A caller's instance: no messenger is created (the caller's own receives the layer's
    /// messages, so [`ValidationLog`] stays empty) and [`Instance::destroy`] leaves it alive.
    pub fn borrowed(
        entry: ash::Entry,
        raw: ash::Instance,
        debug_utils: bool,
        validation: bool,
    ) -> Instance {
        let log = Arc::new(ValidationLog::default());
        Instance {
            entry,
            raw,
            debug: None,
            validation,
            owned: false,
            naming: debug_utils,
            log_ptr: Arc::into_raw(log.clone()),
            log,
        }
    }

    /// Destroys the messenger and the instance (an owned one; a borrowed one is left alone).
    ///
    /// # Safety
    /// Every object created from this instance (the device included) must be destroyed first,
    /// and the instance must not be used afterwards.
    pub unsafe fn destroy(&mut self) {
        if !self.owned {
            // SAFETY: reclaims the reference made by `into_raw` in `borrowed`, once.
            drop(unsafe { Arc::from_raw(self.log_ptr) });
            return;
        }
        // SAFETY: the caller guarantees no child object remains; the messenger goes first so
        // the instance's own destruction messages reach the callback of `early_messenger`
        // chained at creation, which still uses `log_ptr`, freed only after that.
        unsafe {
            if let Some((loader, messenger)) = self.debug.take() {
                loader.destroy_debug_utils_messenger(messenger, None);
            }
            self.raw.destroy_instance(None);
            drop(Arc::from_raw(self.log_ptr));
        }
    }

    /// Sends a message through the messenger as if a layer had reported it (test support:
    /// proves that the counter sees what the layer reports). Returns false without debug-utils.
    #[cfg(feature = "test-support")]
    pub fn inject_message(
        &self,
        severity: vk::DebugUtilsMessageSeverityFlagsEXT,
        text: &CStr,
    ) -> bool {
        let Some((loader, _)) = &self.debug else {
            return false;
        };
        let data = vk::DebugUtilsMessengerCallbackDataEXT::default().message(text);
        // SAFETY: valid instance with debug-utils enabled; `data` lives through the call.
        unsafe {
            loader.submit_debug_utils_message(
                severity,
                vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION,
                &data,
            )
        };
        true
    }
}
