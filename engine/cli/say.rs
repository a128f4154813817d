//! Writes to stdout and stderr that stop quietly when the reader goes away.
//!
//! `println!` panics ("failed printing to stdout: Broken pipe") when stdout is a pipe whose
//! reader has closed (`ambit info | head -1`), which kills the command before it writes the
//! files it was asked for. [`out`] and [`err`] write the whole text or, on a closed stream,
//! nothing: the first failure mutes that stream for the rest of the process and the command
//! carries on (its files still land, its exit status is still its answer). The binary routes
//! every `print!`, `println!`, `eprint!` and `eprintln!` through these.

use std::fmt::Arguments;
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);
static STDERR_CLOSED: AtomicBool = AtomicBool::new(false);

/// Writes `text` to stdout (flushed); nothing once stdout has closed.
pub fn out(text: Arguments<'_>) {
    write_to(&mut std::io::stdout().lock(), &STDOUT_CLOSED, text);
}

/// Writes `text` to stderr; nothing once stderr has closed.
pub fn err(text: Arguments<'_>) {
    write_to(&mut std::io::stderr().lock(), &STDERR_CLOSED, text);
}

/// Whether a write to stdout has failed (the reader went away).
pub fn stdout_closed() -> bool {
    STDOUT_CLOSED.load(Ordering::Relaxed)
}

/// Writes to `w` unless `closed`; any failure sets `closed`.
fn write_to(w: &mut dyn Write, closed: &AtomicBool, text: Arguments<'_>) {
    if closed.load(Ordering::Relaxed) {
        return;
    }
    if w.write_fmt(text).and_then(|()| w.flush()).is_err() {
        closed.store(true, Ordering::Relaxed);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A writer whose reader has gone away.
    struct Closed(usize);

    impl Write for Closed {
        fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
            self.0 += 1;
            Err(std::io::ErrorKind::BrokenPipe.into())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_closed_stream_is_muted_after_the_first_failure() {
        let closed = AtomicBool::new(false);
        let mut w = Closed(0);
        write_to(&mut w, &closed, format_args!("one\n"));
        assert!(closed.load(Ordering::Relaxed));
        write_to(&mut w, &closed, format_args!("two\n"));
        assert_eq!(w.0, 1, "no write after the stream closed");
        let mut ok = Vec::new();
        write_to(&mut ok, &AtomicBool::new(false), format_args!("x {}\n", 1));
        assert_eq!(ok, b"x 1\n");
    }
}
