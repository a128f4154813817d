//! Putting GPU timestamps on the host clock (what a trace's GPU track needs).
//!
//! With `VK_EXT_calibrated_timestamps` (enabled at device creation when the device offers
//! it with both the `DEVICE` and the `CLOCK_MONOTONIC` time domains; lavapipe does) the
//! device's timestamp clock and `CLOCK_MONOTONIC` are read at the same moment
//! (`vkGetCalibratedTimestampsEXT`, within the driver's maximum deviation). [`Instant`] is
//! `CLOCK_MONOTONIC` on Linux, but opaque: the offset between the two is found from the
//! reads of [`Instant`] that bracket each calibration (the monotonic value lies between
//! them), the intersection of every bracket so far, so one thread preempted inside a bracket
//! widens nothing (a single bracket's midpoint was off by 1.5 ms on a loaded machine), and
//! each calibration reads again until the bounds are narrow ([`Calibrator::read`]). A
//! device timestamp is then `CLOCK_MONOTONIC` of the same calibration plus its distance to
//! the calibrated device value, and that minus the offset. Without it (or on a caller's
//! device, whose extensions ambit does not know), a submission's last timestamp is placed at
//! the moment its fence wait returned: the GPU finished no later, so its passes lie inside
//! the submission on the host clock, shifted late by at most the wake-up latency.

use std::time::{Duration, Instant};

use ash::vk;

use super::error::{Check, VkError};
use super::instance::Instance;

/// Half the width (ns) of the offset's bounds below which one calibration reading is enough.
const NARROW_ENOUGH_NS: i128 = 2_000;

/// The most readings one calibration takes to narrow the offset.
const MAX_READS: u32 = 8;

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

    /// Reads the device's clock and the host's together: the device's value in nanoseconds
    /// (`period` ns per tick), the host [`Instant`] of the same moment, and the uncertainty
    /// in nanoseconds. A reading whose bracket leaves the offset wider than
    /// [`NARROW_ENOUGH_NS`] is taken again, up to [`MAX_READS`] times: the first call through
    /// the validation layer, or one preempted, brackets tens to hundreds of microseconds
    /// (a 160 µs bracket once put a pass 78 µs before its submission began).
    pub(crate) fn read(&self, period: f64) -> Result<(f64, Instant, f64), VkError> {
        let infos = [
            vk::CalibratedTimestampInfoKHR::default().time_domain(vk::TimeDomainKHR::DEVICE),
            vk::CalibratedTimestampInfoKHR::default()
                .time_domain(vk::TimeDomainKHR::CLOCK_MONOTONIC),
        ];
        let mut reads = 0;
        loop {
            let before = Instant::now();
            // SAFETY: the extension is enabled on this device (a calibrator exists only
            // then) and both domains were reported calibrateable by its physical device.
            let (ticks, deviation) = unsafe { self.loader.get_calibrated_timestamps(&infos) }
                .check("vkGetCalibratedTimestampsEXT")?;
            let after = Instant::now();
            let (offset, half_width) = self.narrow(ticks[1], before, after);
            reads += 1;
            if half_width <= NARROW_ENOUGH_NS || reads == MAX_READS {
                // The instant of `ticks[1]` (and so of `ticks[0]`): origin + (mono − offset).
                let since_origin = (ticks[1] as i128 - offset).max(0) as u64;
                return Ok((
                    ticks[0] as f64 * period,
                    self.origin + Duration::from_nanos(since_origin),
                    deviation as f64 + half_width as f64,
                ));
            }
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
