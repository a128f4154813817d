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
//! destroyed now. (The `Gpu` methods live in `device.rs`, over the [`Timeline`] here.)
//!
//! [`Gpu::submit`]: super::Gpu::submit
//! [`Gpu::record_into`]: super::Gpu::record_into
//! [`Gpu::recordings_completed`]: super::Gpu::recordings_completed
//! [`Gpu::is_complete`]: super::Gpu::is_complete

use std::sync::atomic::{AtomicU64, Ordering};

/// The latest submission and the latest recording into a caller's command buffer that used
/// something (`0`: none of that timeline): what deferred deletion waits for.
///
/// ambit numbers its own submissions ([`Gpu::submit`](super::Gpu::submit), complete once their fence signalled,
/// before `submit` returns) and its recordings into callers' command buffers
/// ([`Gpu::record_into`](super::Gpu::record_into), complete only once the caller declares so with
/// [`Gpu::recordings_completed`](super::Gpu::recordings_completed): ambit cannot see when the caller submits them).
/// [`super::Recorder::use_point`] gives the point of the recording in progress;
/// [`Gpu::is_complete`](super::Gpu::is_complete) whether the GPU is past a point.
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

    /// Whether `point`'s submission has completed and its recording was declared complete.
    pub fn is_complete(&self, point: UsePoint) -> bool {
        self.completed.load(Ordering::Acquire) >= point.submission
            && self.recordings_done.load(Ordering::Acquire) >= point.recording
    }

    /// Recordings numbered so far.
    pub fn recordings(&self) -> u64 {
        self.recorded.load(Ordering::Acquire)
    }

    /// Records the caller's declaration that recordings `1..=through` are complete (capped
    /// at the recordings numbered so far).
    pub fn declare_recordings_complete(&self, through: u64) {
        let through = through.min(self.recordings());
        self.recordings_done.fetch_max(through, Ordering::AcqRel);
    }
}
