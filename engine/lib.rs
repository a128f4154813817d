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
//! - [`compare`], [`frame`], [`color`]: metrics, difference images, PNG/EXR output, sRGB.
//! - [`mod@bench`], [`stats`]: interleaved frame benchmarks and their statistics.
//! - [`regress`]: regression suites, their goldens, policy and reports (no GPU code).
//! - [`testdata`]: where tests find the shared data; [`timings`]: phase timings
//!   (`AMBIT_TIMINGS=1`).
//!
//! Conventions (axes, units, mappings) follow `conventions.md` and are restated in the README.
#![deny(unsafe_op_in_unsafe_fn)]

pub mod bench;
pub mod color;
pub mod compare;
pub mod frame;
pub mod lighting;
pub mod reference;
pub mod regress;
pub mod render;
pub mod scene;
pub mod stats;
pub mod study;
pub mod testdata;
pub mod timings;
pub mod vk;
