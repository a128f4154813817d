//! Phase timings for profiling whole processes: with `AMBIT_TIMINGS=1` every [`phase`] prints
//! its name and wall time to stderr when it ends (and `ambit` prints the whole process's time
//! at exit). Each phase is also a `tracing` span (named `phase`, its `label` field the
//! phase's name) on the current thread, which [`crate::trace`] turns into a timeline. Off
//! (no variable, no subscriber), a phase costs one check of a cached flag and of the
//! span's callsite.
#![forbid(unsafe_code)]

use std::sync::OnceLock;
use std::time::Instant;

fn enabled() -> bool {
    static ON: OnceLock<bool> = OnceLock::new();
    *ON.get_or_init(|| std::env::var_os("AMBIT_TIMINGS").is_some_and(|v| !v.is_empty() && v != "0"))
}

/// A running phase; prints `ambit: NAME  T ms` to stderr when dropped (if enabled).
#[must_use = "a phase is timed until it is dropped"]
pub struct Phase {
    name: &'static str,
    start: Option<Instant>,
    _span: tracing::span::EnteredSpan,
}

/// Starts timing phase `name`.
pub fn phase(name: &'static str) -> Phase {
    Phase {
        name,
        start: enabled().then(Instant::now),
        _span: tracing::info_span!("phase", label = name).entered(),
    }
}

impl Phase {
    /// Ends the phase now (same as dropping it).
    pub fn end(self) {}
}

impl Drop for Phase {
    fn drop(&mut self) {
        if let Some(start) = self.start {
            eprintln!(
                "ambit: {:<28} {:8.1} ms",
                self.name,
                start.elapsed().as_secs_f64() * 1e3
            );
        }
    }
}
