//! Putting GPU timestamps on the host clock (what a trace's GPU track needs).
//!
//! With `VK_EXT_calibrated_timestamps` (enabled at device creation when the device offers
//! it with both the `DEVICE` and the `CLOCK_MONOTONIC` time domains; lavapipe does) the
//! device's timestamp clock and the host's are read at the same moment
//! (`vkGetCalibratedTimestampsEXT`), bracketed by two reads of [`Instant`] (the same
//! monotonic clock on Linux): the pair maps any timestamp of the device to an [`Instant`],
//! within the driver's maximum deviation plus half the bracket. Without it (or on a caller's
//! device, whose extensions ambit does not know), a submission's last timestamp is placed at
//! the moment its fence wait returned: the GPU finished no later, so its passes lie inside
//! the submission on the host clock, shifted late by at most the wake-up latency.

use std::time::{Duration, Instant};

use ash::vk;

use super::device::Gpu;
use super::error::{Check, VkError};
use super::instance::Instance;

/// The extension's device functions (in the device core when enabled).
pub(crate) struct Calibrator {
    loader: ash::ext::calibrated_timestamps::Device,
}

/// Whether `physical` offers calibrated timestamps of its own clock against
/// `CLOCK_MONOTONIC`: the extension name to enable, if so.
pub(crate) fn extension(
    instance: &Instance,
    physical: vk::PhysicalDevice,
) -> Option<&'static std::ffi::CStr> {
    let name = ash::ext::calibrated_timestamps::NAME;
    // SAFETY: `physical` belongs to `instance`.
    let extensions =
        unsafe { instance.raw.enumerate_device_extension_properties(physical) }.ok()?;
    if !extensions
        .iter()
        .any(|e| e.extension_name_as_c_str() == Ok(name))
    {
        return None;
    }
    let loader = ash::ext::calibrated_timestamps::Instance::new(&instance.entry, &instance.raw);
    // SAFETY: the extension is offered by `physical`, which belongs to `instance`.
    let domains =
        unsafe { loader.get_physical_device_calibrateable_time_domains(physical) }.ok()?;
    (domains.contains(&vk::TimeDomainKHR::DEVICE)
        && domains.contains(&vk::TimeDomainKHR::CLOCK_MONOTONIC))
    .then_some(name)
}

impl Calibrator {
    /// The functions of `device`, created with the extension enabled.
    pub(crate) fn new(instance: &Instance, device: &ash::Device) -> Calibrator {
        Calibrator {
            loader: ash::ext::calibrated_timestamps::Device::new(&instance.raw, device),
        }
    }
}

/// How [`TimestampPlacement`] was anchored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// The device's clock and the host's read at one moment (`VK_EXT_calibrated_timestamps`).
    Calibrated,
    /// The last timestamp placed where the last fence wait returned.
    Fence,
}

/// Maps timestamps of the device (in nanoseconds, as [`super::TimestampPool::read_ns`]
/// gives them) to host [`Instant`]s: one timestamp value and the instant it corresponds to.
#[derive(Clone, Copy, Debug)]
pub struct TimestampPlacement {
    gpu_ns: f64,
    at: Instant,
    /// How the pair was found.
    pub anchor: Anchor,
    /// The uncertainty of the pair in nanoseconds (calibrated: the driver's maximum
    /// deviation plus half the host bracket; fence: 0, the placement is an upper bound).
    pub uncertainty_ns: f64,
}

impl TimestampPlacement {
    /// The host instant of device timestamp `gpu_ns`.
    pub fn instant(&self, gpu_ns: f64) -> Instant {
        let d = gpu_ns - self.gpu_ns;
        if d >= 0.0 {
            self.at + Duration::from_nanos(d as u64)
        } else {
            self.at
                .checked_sub(Duration::from_nanos((-d) as u64))
                .unwrap_or(self.at)
        }
    }
}

impl Gpu {
    /// Whether this device reads its clock against the host's (`VK_EXT_calibrated_timestamps`).
    pub fn has_calibrated_timestamps(&self) -> bool {
        self.shared.calibrator.get().is_some()
    }

    /// Where the timestamps of the last submission lie on the host clock: calibrated now when
    /// the device can, else with `last_ns`, the submission's last timestamp, at the return of
    /// the last fence wait ([`Gpu::submit`]). Call right after that submission.
    pub fn place_timestamps(&self, last_ns: f64) -> Result<TimestampPlacement, VkError> {
        let shared = &*self.shared;
        let Some(calibrator) = shared.calibrator.get() else {
            let at = shared
                .last_fence
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .unwrap_or_else(Instant::now);
            return Ok(TimestampPlacement {
                gpu_ns: last_ns,
                at,
                anchor: Anchor::Fence,
                uncertainty_ns: 0.0,
            });
        };
        let infos = [
            vk::CalibratedTimestampInfoKHR::default().time_domain(vk::TimeDomainKHR::DEVICE),
            vk::CalibratedTimestampInfoKHR::default()
                .time_domain(vk::TimeDomainKHR::CLOCK_MONOTONIC),
        ];
        let before = Instant::now();
        // SAFETY: the extension is enabled on this device (the calibrator exists only then)
        // and both domains were reported calibrateable by its physical device.
        let (ticks, deviation) = unsafe { calibrator.loader.get_calibrated_timestamps(&infos) }
            .check("vkGetCalibratedTimestampsEXT")?;
        let after = Instant::now();
        let half = (after - before) / 2;
        let period = shared.info.timestamp_period_ns.unwrap_or(1.0) as f64;
        Ok(TimestampPlacement {
            gpu_ns: ticks[0] as f64 * period,
            at: before + half,
            anchor: Anchor::Calibrated,
            uncertainty_ns: deviation as f64 + half.as_nanos() as f64,
        })
    }
}
