//! GPU pass times for the trace ([`crate::trace`]): timestamps around a pass's commands,
//! placed on the host clock after its submission and emitted as GPU pass events.
//!
//! The forward frame keeps its own pool (its pass times also feed `ambit bench`); the
//! compute passes (the irradiance filter, the ambient probe, the bake's reduction) time
//! themselves with a [`PassTimer`], which records nothing unless a trace listens.

use ash::vk;

use crate::vk::{Anchor, Gpu, Recorder, TimestampPool, VkError};

/// Two timestamps around one pass of a submission, taken only while a trace listens.
pub struct PassTimer {
    pool: Option<TimestampPool>,
}

impl PassTimer {
    /// A timer: live when a trace listens
    /// ([`crate::trace::gpu_listening`]) and the queue has timestamps, else inert.
    pub fn for_trace(gpu: &Gpu) -> Result<PassTimer, VkError> {
        let pool = if crate::trace::gpu_listening() {
            TimestampPool::new(gpu, 2)?
        } else {
            None
        };
        Ok(PassTimer { pool })
    }

    /// Records the pass's first timestamp: call before the pass's commands.
    pub fn start<'a>(&'a self, rec: &mut Recorder<'a>) {
        if let Some(pool) = &self.pool {
            rec.reset_timestamps(pool);
            rec.write_timestamp(pool, 0, vk::PipelineStageFlags2::TOP_OF_PIPE);
        }
    }

    /// Records the pass's last timestamp: call after its commands, in the same submission.
    pub fn stop<'a>(&'a self, rec: &mut Recorder<'a>) {
        if let Some(pool) = &self.pool {
            rec.write_timestamp(pool, 1, vk::PipelineStageFlags2::ALL_COMMANDS);
        }
    }

    /// After the submission numbered `submission` returned: emits the pass's GPU time as
    /// pass `pass`.
    pub fn emit(&self, gpu: &Gpu, pass: &'static str, submission: u64) -> Result<(), VkError> {
        match &self.pool {
            Some(pool) => emit_passes(gpu, &[pass], &pool.read_ns(2)?, submission),
            None => Ok(()),
        }
    }
}

/// Emits passes `passes` of submission `submission` (pass `i` from timestamp `t[i]` to
/// `t[i + 1]`, in nanoseconds) on `gpu`'s track of the trace. Call right after the
/// submission: the timestamps are placed on the host clock now ([`Gpu::place_timestamps`]).
pub fn emit_passes(
    gpu: &Gpu,
    passes: &[&'static str],
    t: &[f64],
    submission: u64,
) -> Result<(), VkError> {
    let place = gpu.place_timestamps(t[passes.len()])?;
    let clock = match place.anchor {
        Anchor::Calibrated => crate::trace::GpuClock::Calibrated,
        Anchor::Fence => crate::trace::GpuClock::Fence,
    };
    let device = &gpu.info().name;
    for (i, name) in passes.iter().enumerate() {
        let span = (place.instant(t[i]), place.instant(t[i + 1]));
        crate::trace::gpu_pass(
            device,
            name,
            submission,
            span,
            clock,
            place.uncertainty_ns.ceil() as u64,
        );
    }
    Ok(())
}
