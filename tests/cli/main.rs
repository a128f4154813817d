//! The command-line integration tests, one binary (the crate links once for all of them):
//! each test runs the `ambit` executable (`env!("CARGO_BIN_EXE_ambit")`) in its own temporary
//! folder and checks its exit status, output and files: `ambient`, `bench`, `render
//! --explain`, `regress`, `study` and the failure modes.
//!
//! Adding a file: put it in this folder and declare it below (`mod name;`); it shares
//! [`common`] through `use crate::common;`.

#[path = "../common/mod.rs"]
mod common;

// The command line's argument types, with their unit tests: compiled here rather than in a
// test harness of the `ambit` binary (`[[bin]] test = false`), which would build the whole
// command line a second time for five tests.
#[path = "../../engine/bin/args.rs"]
#[allow(dead_code)]
mod args;

mod cli_ambient;
mod cli_bake;
mod cli_bench;
mod cli_contract;
mod cli_errors;
mod cli_faults;
pub mod cli_trace;
mod cli_truth;
mod regress_suite;
mod study;
mod support;
