//! Putting GPU timestamps on the host clock (what a trace's GPU track needs).
//!
//! With `VK_EXT_calibrated_timestamps` (enabled at device creation when the device offers
//! it with both the `DEVICE` and the `CLOCK_MONOTONIC` time domains; lavapipe does) the
//! device's timestamp clock and `CLOCK_MONOTONIC` are read at the same moment
//! (`vkGetCalibratedTimestampsEXT`, within the driver's maximum deviation). [`Instant`] is
//! `CLOCK_MONOTONIC` on Linux, but opaque: the offset between the two is found from the
//! reads of [`Instant`] that bracket each calibration (the monotonic value lies between
//! them), the intersection of every bracket so far, so one thread preempted inside a bracket
//! widens nothing (a single bracket's midpoint was off by 1.5 ms on a loaded machine). A
//! device timestamp is then `CLOCK_MONOTONIC` of the same calibration plus its distance to
//! the calibrated device value, and that minus the offset. Without it (or on a caller's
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
    /// The reference instant of `offset`.
    origin: Instant,
    /// Bounds (ns) on `CLOCK_MONOTONIC − (Instant − origin)`, narrowed by every calibration.
    offset: std::sync::Mutex<Option<(i128, i128)>>,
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
            origin: Instant::now(),
            offset: std::sync::Mutex::new(None),
        }
    }

    /// Narrows the offset by a monotonic reading `mono` taken between `before` and `after`;
    /// the offset's best value and half its width. A reading that contradicts the bounds
    /// (an empty intersection: the clocks are not the same after all) restarts them.
    fn narrow(&self, mono: u64, before: Instant, after: Instant) -> (i128, i128) {
        let ns = |at: Instant| at.saturating_duration_since(self.origin).as_nanos() as i128;
        let (lo, hi) = (mono as i128 - ns(after), mono as i128 - ns(before));
        let mut bounds = self.offset.lock().unwrap_or_else(|p| p.into_inner());
        intersect(&mut bounds, (lo, hi))
    }
}

/// Intersects `bounds` with `[lo, hi]` (restarting at `[lo, hi]` when they are disjoint);
/// the middle and half the width of the result.
fn intersect(bounds: &mut Option<(i128, i128)>, (lo, hi): (i128, i128)) -> (i128, i128) {
    let (lo, hi) = match *bounds {
        Some((l, h)) if l.max(lo) <= h.min(hi) => (l.max(lo), h.min(hi)),
        _ => (lo, hi),
    };
    *bounds = Some((lo, hi));
    ((lo + hi) / 2, (hi - lo) / 2)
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
    /// deviation plus half the narrowest bracket of the host clock's offset; fence: 0, the
    /// placement is an upper bound).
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
        let (offset, half_width) = calibrator.narrow(ticks[1], before, after);
        // The instant of `ticks[1]` (and so of `ticks[0]`): origin + (mono − offset).
        let since_origin = (ticks[1] as i128 - offset).max(0) as u64;
        let period = shared.info.timestamp_period_ns.unwrap_or(1.0) as f64;
        Ok(TimestampPlacement {
            gpu_ns: ticks[0] as f64 * period,
            at: calibrator.origin + Duration::from_nanos(since_origin),
            anchor: Anchor::Calibrated,
            uncertainty_ns: deviation as f64 + half_width as f64,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::intersect;

    #[test]
    fn a_wide_bracket_after_a_narrow_one_keeps_the_narrow_offset() {
        let mut b = None;
        // A preempted calibration: the bracket is 3 ms wide.
        assert_eq!(
            intersect(&mut b, (1_000, 3_001_000)),
            (1_501_000, 1_500_000)
        );
        // A quick one pins the offset to 100 ns; a later wide one changes nothing.
        assert_eq!(intersect(&mut b, (2_000_000, 2_000_100)), (2_000_050, 50));
        assert_eq!(intersect(&mut b, (0, 5_000_000)), (2_000_050, 50));
        // A contradicting bracket restarts the bounds.
        assert_eq!(intersect(&mut b, (10, 30)), (20, 10));
    }
}
