//! The CPU integration tests, one binary (the crate links once for all of them): loaders of
//! scenes, glTF and environments with their bad inputs and properties, image-based lighting
//! and the reference renderer against closed forms and external implementations, image
//! metrics, the build script's shader compiler and the Rust/SPIR-V layouts. Nothing here
//! opens a Vulkan device.
//!
//! Adding a file: put it in this folder and declare it below (`mod name;`); it shares
//! [`common`] through `use crate::common;`. `suite_layout` fails on a test file that no
//! binary declares.

#[path = "../common/mod.rs"]
mod common;

mod bad_input;
mod compare_metrics;
mod filter_layout;
mod fixed_arrays;
mod gltf_accessors;
mod gltf_import;
mod gpu_layout;
mod lighting_closed_form;
mod lighting_external;
mod probe_auto;
mod probe_volumes;
mod properties;
mod reference_closed_form;
mod scene_file;
mod shader_compiler;
mod suite_layout;
mod truth_closed_form;
