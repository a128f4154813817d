//! # ambit
//!
//! An explicit Vulkan engine (on `ash`) for rendering and measuring approximate ambient
//! lighting, with an independent CPU reference renderer that every frame is checked against.
//!
//! Layers, from the bottom:
//! - [`vk`]: the only `unsafe` code: instance, device, memory, resources, commands, sync.
//! - [`scene`], [`lighting`]: pure data and math (no `ash`, no `unsafe`).
//! - [`render`]: passes and the renderer that turn a [`scene::Scene`] into images on the GPU.
//! - [`mod@reference`]: the CPU rasterizer and shader, the oracle for the GPU path.
//! - [`probes`]: ambient from the scene itself: probe captures and the bake, over a capture
//!   function (the renderer's forward pass, or the reference's raster).
//! - [`truth`]: the true indirect light `E_ind/π`, traced on the CPU through a BVH, and the
//!   frame with it in place of the ambient term (what probes are graded against).
//! - [`compare`], [`frame`], [`color`]: metrics, difference images, PNG/EXR output, sRGB;
//!   [`atomic`]: the one way files are written (temporary sibling, flushed, renamed).
//! - [`mod@bench`], [`stats`]: interleaved frame benchmarks and their statistics.
//! - [`regress`]: regression suites, their goldens, policy and reports, and
//!   [`regress::run_suite`], the whole `ambit regress` run for embedders.
//! - [`mod@study`]: accuracy against cost of every ambient setting (the chart needs the
//!   `study` feature).
//! - [`cli`]: what every command of the `ambit` command line shares: exit statuses, the
//!   guard against writing over an input, writes that stop quietly on a closed pipe.
//! - [`timings`]: phase timings (`AMBIT_TIMINGS=1`); [`mod@trace`]: the same phases and the
//!   GPU time of every pass as a Chrome trace (`--trace FILE`).
//!
//! Cargo features: `cli` (default) builds the `ambit` command line and pulls its
//! dependencies (clap, indicatif, ctrlc, env_logger, anyhow); `study` (default) draws the
//! study's chart and the probe strips with plotters; `test-support` exposes test hooks
//! (`testdata`, `Gpu::inject_validation_message`, `Gpu::provoke_validation_error`), on in
//! `cargo test` through the crate's dev-dependency on itself. The library alone is
//! `cargo build --lib --no-default-features`.
//!
//! Conventions (axes, units, mappings) follow `conventions.md` and are restated in the README.
#![deny(unsafe_op_in_unsafe_fn)]

pub mod atomic;
pub mod bench;
pub mod cli;
pub mod color;
pub mod compare;
pub mod frame;
pub mod lighting;
pub mod probes;
pub mod reference;
pub mod regress;
pub mod render;
pub mod scene;
pub mod stats;
pub mod study;
#[cfg(feature = "test-support")]
pub mod testdata;
pub mod timings;
pub mod trace;
pub mod truth;
pub mod vk;
