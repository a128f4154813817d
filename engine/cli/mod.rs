//! What every command of the `ambit` command line shares, kept in the library so that the
//! binary stays thin and the contract is tested once: the exit statuses ([`Exit`]), the guard
//! that refuses an output over an input ([`guard`]), and writes to stdout/stderr that stop
//! quietly when a pipe closes ([`say`]).
#![forbid(unsafe_code)]

mod exit;
pub mod guard;
pub mod say;

pub use exit::Exit;
pub use guard::{Clash, Guard};
