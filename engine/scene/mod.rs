//! Scenes as plain data: camera, meshes, materials, lights and the ambient model.
//!
//! Conventions (conventions.md): right-handed, +Y up, metres; linear RGB; the camera looks down
//! its local −Z; Vulkan clip space (y down in the framebuffer, depth in [0, 1]).
//!
//! A scene is first described, then resolved:
//! - [`SceneDesc`] (`desc.rs`): the typed description (output, camera, [`PlacedObject`]s with
//!   their [`MeshSource`], lights, [`AmbientDesc`]), every value checked, no file read. Made
//!   by [`parse_scene`] / [`read_scene`] from a scene file (`schema.rs` the TOML as written,
//!   `ambient_table.rs` the `[ambient]` table, `validate.rs` and `check.rs` the checks,
//!   `parse.rs` the TOML reading), or by the [`builder`] in code, which fills in the same
//!   structures and runs the same checks.
//! - [`SceneDesc::resolve`] (`resolve.rs`): reads the glTF files ([`gltf_import`]) and
//!   environments, fits ambient models, runs the `auto` search, places glTF content
//!   (`placement.rs`) → [`Scene`], ready to render. [`load_scene`] reads, parses and resolves.
//! - [`default_scene`] (`default.rs`): the built-in scene, described with the builder.
//! - The data: [`Scene`], [`Object`], [`Material`], [`Light`], [`Ambient`] (here),
//!   [`Camera`] / [`Projection`] (`camera.rs`), [`Mesh`] (`mesh.rs`), [`SceneError`]
//!   (`error.rs`, the one error type, naming file, field and reason).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod ambient_table;
pub mod builder;
mod camera;
mod check;
mod default;
mod desc;
mod error;
mod exact;
pub mod gltf_import;
mod mesh;
mod parse;
mod placement;
mod resolve;
mod schema;
#[cfg(test)]
mod tests;
mod validate;

use std::sync::Arc;

use glam::{Mat4, Vec3};

pub use camera::{Camera, Projection};
pub use default::default_scene;
pub use desc::{AmbientDesc, MeshSource, PlacedObject, ProbesDesc, SceneDesc, Shape};
pub use error::SceneError;
pub use mesh::Mesh;
pub(crate) use parse::deserialize_toml;
pub use parse::{parse_scene, read_scene};
pub use resolve::load_scene;

use crate::lighting::AmbientModel;

/// The most lights of all types together that one scene may hold (the uniform block's array).
pub const MAX_LIGHTS: usize = 32;

/// The largest accepted output width or height, in pixels.
pub const MAX_IMAGE_SIZE: i64 = 16384;

/// Surface parameters of the lecture's equation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// `m_D`, Lambert diffuse colour.
    pub diffuse: Vec3,
    /// `m_S`, Phong specular colour.
    pub specular: Vec3,
    /// `γ`, the Phong exponent (≥ 0; 0 makes the lobe the indicator of `ω_r·r > 0`).
    pub shininess: f32,
    /// `m_E`, emitted radiance.
    pub emission: Vec3,
    /// `m_A`; `None` means "use `m_D`".
    pub ambient: Option<Vec3>,
}

impl Material {
    /// `m_A` with the default applied.
    pub fn ambient_color(&self) -> Vec3 {
        self.ambient.unwrap_or(self.diffuse)
    }
}

impl Default for Material {
    fn default() -> Self {
        Material {
            diffuse: Vec3::splat(0.8),
            specular: Vec3::ZERO,
            shininess: 32.0,
            emission: Vec3::ZERO,
            ambient: None,
        }
    }
}

/// A light of the course's models (conventions.md, "Lights").
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Light {
    /// A directional light.
    Directional {
        /// Radiance `l`.
        color: Vec3,
        /// Unit vector from the surface toward the light.
        direction: Vec3,
    },
    /// `l(x) = color · (distance / |p − x|)^decay`.
    Point {
        /// Radiance `l` at the reference distance.
        color: Vec3,
        /// Position `p` (world).
        position: Vec3,
        /// Reference distance `g`.
        distance: f32,
        /// Decay exponent `β`.
        decay: f32,
    },
    /// As point, times `clamp((dot(−d, direction) − cos_outer) / (cos_inner − cos_outer))`;
    /// `direction` is the unit axis from the light into the scene; `cos_outer < cos_inner`.
    Spot {
        /// Radiance `l` at the reference distance, on the axis.
        color: Vec3,
        /// Position `p` (world).
        position: Vec3,
        /// Unit axis from the light into the scene.
        direction: Vec3,
        /// Reference distance `g`.
        distance: f32,
        /// Decay exponent `β`.
        decay: f32,
        /// Cosine of the inner cone angle `c_in` (full intensity inside).
        cos_inner: f32,
        /// Cosine of the outer cone angle `c_out` (dark outside).
        cos_outer: f32,
    },
}

/// The scene's ambient term: a model with explicit parameters, or an irradiance cubemap still
/// to be filtered from an environment (the GPU renderer filters it with a compute shader, the
/// CPU reference with its own implementation of the same filter).
#[derive(Clone, Debug, PartialEq)]
pub enum Ambient {
    /// A model with its parameters (a cubemap model carries its map).
    Model(AmbientModel),
    /// An irradiance cube to filter from an environment.
    FilteredCubemap {
        /// Environment radiance (samples with exact solid angles).
        environment: Arc<crate::lighting::Environment>,
        /// Face size of the irradiance cubemap, in texels.
        resolution: u32,
    },
    /// A probe volume, baked: `l_A(x, n)` interpolated between its probes.
    Volume(Arc<crate::lighting::ProbeVolume>),
    /// A probe volume still to bake from the scene itself (`[ambient.probes]` without
    /// `file`): the GPU renderer bakes it with its own forward pass on preparing the scene,
    /// the CPU reference with its own raster.
    Bake(Arc<ProbeBake>),
}

/// What a probe volume to bake is ([`Ambient::Bake`]; conventions.md, "Ambient from the
/// scene").
#[derive(Clone, Debug, PartialEq)]
pub struct ProbeBake {
    /// The probes' model (a grid model, or cubemap for one probe).
    pub kind: crate::lighting::AmbientKind,
    /// Where the probes are.
    pub grid: crate::lighting::ProbeGrid,
    /// Face size of each probe's cube capture, texels.
    pub resolution: u32,
    /// Bounces: `1` the captures see direct light, emission and the background; `n` the
    /// surfaces they see carry the ambient of bounce `n − 1`.
    pub bounces: u32,
    /// What the captures see where no surface is hit: the scene's environment resampled to
    /// the capture's face size (`EnvironmentImage::to_cubemap`: a box filter of 4 × 4
    /// bilinear samples per texel; a cube of another size is box-filtered to it by the bake);
    /// `None`: the background colour.
    pub environment: Option<Arc<crate::lighting::image::cubemap::Cubemap>>,
    /// `model = "auto"`: the bake searches the cheapest volume within a budget
    /// ([`crate::lighting::auto::choose_volume`], run by [`crate::probes::bake()`]). Until it
    /// is baked, `kind` and `grid` are then the most any candidate needs (SH9 at the densest
    /// counts allowed); the baked volume has the chosen model and counts.
    pub search: Option<ProbeSearch>,
}

/// `model = "auto"` with `[ambient.probes]` ([`ProbeBake::search`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ProbeSearch {
    /// The largest relative RMSE of `l_A` at the held-out points (> 0).
    pub max_error: f64,
    /// The scene file, named in the search's errors (`FILE: ambient.max_error: ...`).
    pub file: std::path::PathBuf,
}

/// One drawable: a mesh, its model-to-world transform and its material.
#[derive(Clone, Debug)]
pub struct Object {
    /// Name (in error messages and debug labels).
    pub name: String,
    /// The mesh, shared between objects.
    pub mesh: Arc<Mesh>,
    /// Model → world.
    pub transform: Mat4,
    /// Its material.
    pub material: Material,
    /// Shaded on both sides, the normal turned toward the viewer on back faces (the built-in
    /// plane, glTF `doubleSided`); otherwise one-sided: back faces are culled (the built-in
    /// sphere and cube, single-sided glTF). conventions.md, "Faces".
    pub two_sided: bool,
}

/// A complete scene, ready to render.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Output width in pixels.
    pub width: u32,
    /// Output height in pixels.
    pub height: u32,
    /// The camera.
    pub camera: Camera,
    /// What is drawn, in order.
    pub objects: Vec<Object>,
    /// The lights (at most `MAX_LIGHTS`).
    pub lights: Vec<Light>,
    /// The ambient term.
    pub ambient: Ambient,
    /// Linear colour of pixels no object covers.
    pub background: Vec3,
    /// How `model = "auto"` chose [`Scene::ambient`], when it did.
    pub ambient_auto: Option<std::sync::Arc<crate::lighting::auto::AutoChoice>>,
}
