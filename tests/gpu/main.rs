//! The GPU integration tests, one binary (the crate links once for all of them): each test
//! opens its own validated Vulkan device (lavapipe when there is no GPU) through
//! [`common::with_gpu`] or the embedding samples' host, and fails on any validation message.
//! Frames, filters, probes and the Vulkan core are checked against the CPU reference, closed
//! forms and a peer renderer.
//!
//! Adding a file: put it in this folder and declare it below (`mod name;`); it shares
//! [`common`] through `use crate::common;`.

#[path = "../common/mod.rs"]
mod common;

mod allocation_faults;
mod ambient_gpu;
mod environment_scale;
mod fast_frames;
mod gpu_vs_reference;
mod independent_checks;
mod irradiance_walk;
mod probe_volumes;
mod renderer_memory;
mod samples;
mod stress;
mod threads;
mod truth_study;
mod vulkan_core;
