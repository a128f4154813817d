//! When the GPU is past a use of a resource: the points that deferred deletion is keyed by.
//!
//! ambit's work runs on two timelines, each numbered from 1 in the order it is recorded:
//! - **submissions**: [`Gpu::submit`] numbers each submission when it begins and marks it
//!   complete once its fence has signalled (before `submit` returns; also after a failure,
//!   once nothing of it can still run). The fence's signal covers every command submitted
//!   to the queue before it as well (Vulkan spec, "Fence signal operation"), so a
//!   completed submission means the queue is past everything ambit submitted earlier.
//! - **recordings** into a caller's command buffers ([`Gpu::record_into`]): ambit cannot see
//!   when the caller submits them, nor when they complete. A recording counts as complete
//!   only once the caller says so with [`Gpu::recordings_completed`] (an `unsafe` promise,
//!   like the one of [`super::ExternalCommandBuffer::new`]).
//!
//! A [`UsePoint`] is the latest submission and the latest recording that used a resource
//! ([`super::Recorder::use_point`] inside the recording, [`UsePoint::merge`] over several);
//! [`Gpu::is_complete`] says whether both are complete, i.e. whether the resource may be
//! destroyed now.

use std::sync::atomic::{AtomicU64, Ordering};

use super::device::Gpu;

/// The latest submission and the latest recording into a caller's command buffer that used
/// something (`0`: none of that timeline). Ordered per timeline; see the module docs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct UsePoint {
    submission: u64,
    recording: u64,
}

impl UsePoint {
    /// No use at all: complete from the start.
    pub const NONE: UsePoint = UsePoint {
        submission: 0,
        recording: 0,
    };

    /// The later of two points on each timeline (a resource used by both).
    pub fn merge(self, other: UsePoint) -> UsePoint {
        UsePoint {
            submission: self.submission.max(other.submission),
            recording: self.recording.max(other.recording),
        }
    }

    /// The number of the latest submission of ambit's own (`0`: none).
    pub fn submission(self) -> u64 {
        self.submission
    }

    /// The number of the latest recording into a caller's command buffer (`0`: none).
    pub fn recording(self) -> u64 {
        self.recording
    }

    pub(crate) fn of_submission(serial: u64) -> UsePoint {
        UsePoint {
            submission: serial,
            recording: 0,
        }
    }

    pub(crate) fn of_recording(serial: u64) -> UsePoint {
        UsePoint {
            submission: 0,
            recording: serial,
        }
    }
}

/// The counters of both timelines (in the device core).
#[derive(Debug, Default)]
pub(crate) struct Timeline {
    submitted: AtomicU64,
    completed: AtomicU64,
    recorded: AtomicU64,
    recordings_done: AtomicU64,
}

impl Timeline {
    /// Numbers a new submission (call with the command pool's lock held, so that numbers
    /// follow submission order).
    pub fn begin_submission(&self) -> u64 {
        self.submitted.fetch_add(1, Ordering::AcqRel) + 1
    }

    /// Marks submission `serial` (and so every earlier one) complete.
    pub fn complete_submission(&self, serial: u64) {
        self.completed.fetch_max(serial, Ordering::AcqRel);
    }

    /// Numbers a new recording into a caller's command buffer.
    pub fn begin_recording(&self) -> u64 {
        self.recorded.fetch_add(1, Ordering::AcqRel) + 1
    }
}

impl Gpu {
    fn timeline(&self) -> &Timeline {
        &self.shared.timeline
    }

    /// Whether the GPU is past `point`: its submission has completed and the caller has
    /// declared its recording complete ([`Gpu::recordings_completed`]).
    pub fn is_complete(&self, point: UsePoint) -> bool {
        let t = self.timeline();
        t.completed.load(Ordering::Acquire) >= point.submission
            && t.recordings_done.load(Ordering::Acquire) >= point.recording
    }

    /// How many recordings into callers' command buffers were made on this device so far:
    /// the number of the latest one (what to pass to [`Gpu::recordings_completed`] once the
    /// command buffers recorded up to now have completed).
    pub fn recordings(&self) -> u64 {
        self.timeline().recorded.load(Ordering::Acquire)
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
        let t = self.timeline();
        let through = through.min(t.recorded.load(Ordering::Acquire));
        t.recordings_done.fetch_max(through, Ordering::AcqRel);
    }
}
