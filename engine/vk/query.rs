//! Timestamp queries.

use std::sync::Arc;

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
