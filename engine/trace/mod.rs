//! Timelines people can open: the CPU span of every phase and the GPU time of every pass, as
//! a Chrome trace (JSON trace event format) that Perfetto (<https://ui.perfetto.dev>) and
//! `chrome://tracing` open.
//!
//! The events travel through the [`tracing`] facade, so an embedder may listen with any
//! subscriber of its own:
//! - every phase of the work (load, decode, pyramid, fit, filter, upload, record, submit,
//!   wait, readback, encode, write; [`crate::timings::phase`]) is a span named `phase`
//!   whose `label` field names it; each of ambit's submissions ([`crate::vk::Gpu::submit`])
//!   is a span named `submission` with its `label` and its number (`submission`), around its
//!   `record`, `submit` and `wait` spans;
//! - the GPU time of each pass of a frame is an event of target [`GPU_TARGET`] with the
//!   fields `device`, `pass` (the names of `ambit bench`: `forward`, `readback`),
//!   `submission` (the number of the submission that ran it), `start_ns` and `end_ns` (on
//!   the host clock: nanoseconds since [`epoch`]) and `clock` (how the GPU's timestamps were
//!   placed there: [`GpuClock`]). They are emitted only while a subscriber listens
//!   ([`gpu_listening`]).
//!
//! [`TraceRecorder`] is ambit's own subscriber: it collects both and writes the trace file
//! (`ambit --trace FILE`, `samples/profile.rs`), one track per thread and one per GPU, named
//! by metadata events.
#![forbid(unsafe_code)]

mod recorder;

pub use recorder::{TraceError, TraceEvent, TraceRecorder, Track};

use std::sync::OnceLock;
use std::time::Instant;

/// The `tracing` target of GPU pass events.
pub const GPU_TARGET: &str = "ambit::gpu";

/// The host clock's origin for trace times: the first time anything asked for it.
pub fn epoch() -> Instant {
    static EPOCH: OnceLock<Instant> = OnceLock::new();
    *EPOCH.get_or_init(Instant::now)
}

/// `at` in nanoseconds since [`epoch`] (0 for an instant before it).
pub fn since_epoch_ns(at: Instant) -> u64 {
    u64::try_from(at.saturating_duration_since(epoch()).as_nanos()).unwrap_or(u64::MAX)
}

/// How a pass's GPU timestamps were put on the host clock.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GpuClock {
    /// Through `VK_EXT_calibrated_timestamps`: the device's and the host's clocks read at the
    /// same moment after the submission.
    Calibrated,
    /// Without it: the submission's last timestamp placed where its fence wait returned
    /// (an upper bound: the GPU finished no later).
    Fence,
}

impl GpuClock {
    /// `"calibrated"` or `"fence"`.
    pub fn name(self) -> &'static str {
        match self {
            GpuClock::Calibrated => "calibrated",
            GpuClock::Fence => "fence",
        }
    }
}

/// Whether a subscriber listens to GPU pass events (else the renderer skips placing them).
pub fn gpu_listening() -> bool {
    tracing::enabled!(target: "ambit::gpu", tracing::Level::INFO)
}

/// Emits the GPU time of pass `pass` of submission `submission` on `device`, from `start`
/// to `end` on the host clock, placed by `clock` to within `uncertainty_ns` either way.
pub fn gpu_pass(
    device: &str,
    pass: &'static str,
    submission: u64,
    (start, end): (Instant, Instant),
    clock: GpuClock,
    uncertainty_ns: u64,
) {
    tracing::info!(
        target: "ambit::gpu",
        device,
        pass,
        submission,
        start_ns = since_epoch_ns(start),
        end_ns = since_epoch_ns(end),
        clock = clock.name(),
        uncertainty_ns,
    );
}
