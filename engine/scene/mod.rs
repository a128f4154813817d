//! Scenes as plain data: camera, meshes, materials, lights and the ambient model.
//!
//! Conventions (conventions.md): right-handed, +Y up, metres; linear RGB; the camera looks down
//! its local −Z; Vulkan clip space (y down in the framebuffer, depth in [0, 1]).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod camera;
pub mod error;
pub mod file;
pub mod gltf_import;
pub mod mesh;

use std::sync::Arc;

use glam::{Mat4, Vec3};

pub use camera::{Camera, Projection};
pub use error::SceneError;
pub use file::builder;
pub use file::{default_scene, load_scene, parse_scene};
pub use mesh::Mesh;

use crate::lighting::AmbientModel;

/// The most lights of all types together that one scene may hold (the uniform block's array).
pub const MAX_LIGHTS: usize = 32;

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
