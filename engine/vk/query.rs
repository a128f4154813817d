//! Timestamp queries, and where their values lie on the host clock (with `calibrate`, or
//! at the fence).

use std::sync::Arc;
use std::time::{Duration, Instant};

use ash::vk;

use super::device::{Gpu, Shared};
use super::error::{Check, VkError};

/// A pool of timestamp queries.
pub struct TimestampPool {
    shared: Arc<Shared>,
    pub(crate) raw: vk::QueryPool,
    pub(crate) capacity: u32,
    period_ns: f64,
}

impl TimestampPool {
    /// A pool of `capacity` timestamps; `None` when the queue has no timestamp support.
    pub fn new(gpu: &Gpu, capacity: u32) -> Result<Option<TimestampPool>, VkError> {
        let Some(period) = gpu.info().timestamp_period_ns else {
            return Ok(None);
        };
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(capacity);
        let shared = gpu.shared.clone();
        // SAFETY: valid device and create info.
        let raw =
            unsafe { shared.device.create_query_pool(&info, None) }.check("vkCreateQueryPool")?;
        Ok(Some(TimestampPool {
            shared,
            raw,
            capacity,
            period_ns: period as f64,
        }))
    }

    /// Reads the first `count` timestamps, in nanoseconds (call after the submission).
    ///
    /// # Panics
    /// If `count` exceeds the capacity.
    pub fn read_ns(&self, count: u32) -> Result<Vec<f64>, VkError> {
        assert!(count <= self.capacity);
        let mut ticks = vec![0u64; count as usize];
        // SAFETY: the range is within the pool; WAIT makes the call block until available,
        // and the submission that wrote them has completed.
        unsafe {
            self.shared.device.get_query_pool_results(
                self.raw,
                0,
                &mut ticks,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        }
        .check("vkGetQueryPoolResults")?;
        Ok(ticks.iter().map(|t| *t as f64 * self.period_ns).collect())
    }
}

impl Drop for TimestampPool {
    fn drop(&mut self) {
        // SAFETY: no GPU work is pending (module invariant).
        unsafe { self.shared.device.destroy_query_pool(self.raw, None) };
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
        let period = shared.info.timestamp_period_ns.unwrap_or(1.0) as f64;
        let (gpu_ns, at, uncertainty_ns) = calibrator.read(period)?;
        Ok(TimestampPlacement {
            gpu_ns,
            at,
            anchor: Anchor::Calibrated,
            uncertainty_ns,
        })
    }
}
