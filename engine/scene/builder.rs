//! The typed scene API: describe a scene in code with the fields and defaults of a scene
//! file. The builders fill in the file's own structures and [`SceneBuilder::desc`] runs the
//! parser's checks on them, so the builder and the file make the same [`SceneDesc`] with the
//! same messages; [`SceneBuilder::build`] resolves it too. Errors name the scene (default
//! `<code>`) where a file would be named, and the same field paths:
//!
//! ```
//! use ambit::scene::builder::{CameraDesc, LightDesc, MaterialDesc, ObjectDesc, SceneBuilder};
//! use ambit::scene::AmbientDesc;
//!
//! let scene = SceneBuilder::new()
//!     .size(320, 240)
//!     .camera(CameraDesc::perspective([0.0, 1.0, 5.0], [0.0, 0.5, 0.0], 45.0))
//!     .object(
//!         ObjectDesc::sphere()
//!             .name("ball")
//!             .translation([0.0, 1.0, 0.0])
//!             .material(MaterialDesc::new().diffuse([0.8, 0.2, 0.2])),
//!     )
//!     .object(ObjectDesc::plane().scale(5.0))
//!     .light(LightDesc::directional([1.0, 1.0, 1.0], [0.3, 1.0, 0.2]))
//!     .ambient(AmbientDesc::hemispheric([0.2, 0.25, 0.3], [0.1, 0.08, 0.05]))
//!     .build()
//!     .unwrap();
//! assert_eq!(scene.objects.len(), 2);
//!
//! // The parser's checks, the parser's messages.
//! let err = SceneBuilder::new()
//!     .camera(CameraDesc::perspective([0.0, 0.0, 5.0], [0.0; 3], 45.0))
//!     .object(ObjectDesc::cube().scale(0.0))
//!     .desc()
//!     .unwrap_err();
//! assert_eq!(err.to_string(), "<code>: objects[0].scale: must be nonzero in every axis (got [0, 0, 0])");
//! ```
#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};

use super::ambient_table::AmbientTable;
use super::schema::{
    CameraSpec, LightSpec, MaterialSpec, ObjectSpec, OutputSpec, ScaleSpec, SceneSpec,
};
use super::{validate, AmbientDesc, Scene, SceneDesc, SceneError};

/// A scene under construction (see the module docs).
pub struct SceneBuilder {
    spec: SceneSpec,
    name: PathBuf,
    base_dir: PathBuf,
}

impl Default for SceneBuilder {
    fn default() -> Self {
        SceneBuilder::new()
    }
}

impl SceneBuilder {
    /// An empty scene named `<code>` in errors; relative paths (glTF meshes, environments)
    /// resolve against the current directory.
    pub fn new() -> SceneBuilder {
        SceneBuilder {
            spec: SceneSpec::default(),
            name: PathBuf::from("<code>"),
            base_dir: PathBuf::new(),
        }
    }

    /// The name errors give the scene (where a scene file's path would be).
    pub fn named(mut self, name: impl Into<PathBuf>) -> SceneBuilder {
        self.name = name.into();
        self
    }

    /// The folder relative paths resolve against.
    pub fn base_dir(mut self, dir: impl AsRef<Path>) -> SceneBuilder {
        self.base_dir = dir.as_ref().to_path_buf();
        self
    }

    fn output(&mut self) -> &mut OutputSpec {
        self.spec.output.get_or_insert_with(OutputSpec::default)
    }

    /// `output.width`, `output.height` in pixels (1..=16384; default 1280 × 720).
    pub fn size(mut self, width: u32, height: u32) -> SceneBuilder {
        let o = self.output();
        o.width = Some(width as i64);
        o.height = Some(height as i64);
        self
    }

    /// `output.background`: linear RGB of uncovered pixels (default black).
    pub fn background(mut self, rgb: impl Into<[f32; 3]>) -> SceneBuilder {
        self.output().background = Some(rgb.into());
        self
    }

    /// `[camera]`.
    pub fn camera(mut self, camera: CameraDesc) -> SceneBuilder {
        self.spec.camera = Some(camera.0);
        self
    }

    /// One `[[objects]]` entry (appended).
    pub fn object(mut self, object: ObjectDesc) -> SceneBuilder {
        self.spec.objects.push(object.0);
        self
    }

    /// One `[[lights]]` entry (appended).
    pub fn light(mut self, light: LightDesc) -> SceneBuilder {
        self.spec.lights.push(light.0);
        self
    }

    /// `[ambient]` (default: none), checked as its table would be (a hemispheric direction
    /// is normalized, a cubemap resolution must be in 1..=256, ...).
    pub fn ambient(mut self, ambient: AmbientDesc) -> SceneBuilder {
        self.spec.ambient = Some(AmbientTable::from(&ambient));
        self
    }

    /// Checks everything as the scene-file parser does: the description, no file read.
    pub fn desc(&self) -> Result<SceneDesc, SceneError> {
        validate::scene_desc(&self.spec, &self.name, &self.base_dir)
    }

    /// [`SceneBuilder::desc`], then [`SceneDesc::resolve`]: the scene, its files loaded.
    pub fn build(&self) -> Result<Scene, SceneError> {
        self.desc()?.resolve()
    }
}

/// `[camera]`: position, target, projection; `up` default +Y, `near` 0.1, `far` 100.
pub struct CameraDesc(CameraSpec);

impl CameraDesc {
    fn new(projection: &str, position: [f32; 3], target: [f32; 3]) -> CameraDesc {
        CameraDesc(CameraSpec {
            projection: projection.to_string(),
            position,
            target,
            ..CameraSpec::default()
        })
    }

    /// A perspective camera with a vertical field of view in degrees (0 < fov < 180).
    pub fn perspective(
        position: impl Into<[f32; 3]>,
        target: impl Into<[f32; 3]>,
        fov_y_degrees: f32,
    ) -> CameraDesc {
        let mut c = Self::new("perspective", position.into(), target.into());
        c.0.fov_y_degrees = Some(fov_y_degrees);
        c
    }

    /// An orthographic camera seeing `half_height` world units above and below its axis.
    pub fn orthographic(
        position: impl Into<[f32; 3]>,
        target: impl Into<[f32; 3]>,
        half_height: f32,
    ) -> CameraDesc {
        let mut c = Self::new("orthographic", position.into(), target.into());
        c.0.half_height = Some(half_height);
        c
    }

    /// `up` (not parallel to the view direction).
    pub fn up(mut self, up: impl Into<[f32; 3]>) -> CameraDesc {
        self.0.up = Some(up.into());
        self
    }

    /// `near` (> 0).
    pub fn near(mut self, near: f32) -> CameraDesc {
        self.0.near = Some(near);
        self
    }

    /// `far` (> near).
    pub fn far(mut self, far: f32) -> CameraDesc {
        self.0.far = Some(far);
        self
    }
}

/// One `[[objects]]` entry: a built-in mesh or a glTF file, its transform `T · R · S`, its
/// material.
pub struct ObjectDesc(ObjectSpec);

impl ObjectDesc {
    fn new(mesh: &str) -> ObjectDesc {
        ObjectDesc(ObjectSpec {
            mesh: mesh.to_string(),
            ..ObjectSpec::default()
        })
    }

    /// The built-in unit sphere (closed: one-sided).
    pub fn sphere() -> ObjectDesc {
        Self::new("sphere")
    }

    /// The built-in cube, edges of 2 (closed: one-sided).
    pub fn cube() -> ObjectDesc {
        Self::new("cube")
    }

    /// The built-in 2 × 2 plane in XZ facing +Y (two-sided by default).
    pub fn plane() -> ObjectDesc {
        Self::new("plane")
    }

    /// A `.gltf` / `.glb` file (relative to [`SceneBuilder::base_dir`]).
    pub fn gltf(path: impl Into<String>) -> ObjectDesc {
        Self::new(&path.into())
    }

    /// `name`.
    pub fn name(mut self, name: impl Into<String>) -> ObjectDesc {
        self.0.name = Some(name.into());
        self
    }

    /// `segments` (sphere only; 3..=4096, default 64).
    pub fn segments(mut self, segments: u32) -> ObjectDesc {
        self.0.segments = Some(segments as i64);
        self
    }

    /// `rings` (sphere only; 2..=4096, default 32).
    pub fn rings(mut self, rings: u32) -> ObjectDesc {
        self.0.rings = Some(rings as i64);
        self
    }

    /// `translation` in metres.
    pub fn translation(mut self, t: impl Into<[f32; 3]>) -> ObjectDesc {
        self.0.translation = Some(t.into());
        self
    }

    /// `rotation_degrees`: XYZ Euler angles, `R = Rz · Ry · Rx`.
    pub fn rotation_degrees(mut self, r: impl Into<[f32; 3]>) -> ObjectDesc {
        self.0.rotation_degrees = Some(r.into());
        self
    }

    /// `scale` as one number (nonzero).
    pub fn scale(mut self, s: f32) -> ObjectDesc {
        self.0.scale = Some(ScaleSpec::Uniform(s));
        self
    }

    /// `scale` per axis (each nonzero; negative mirrors).
    pub fn scale_xyz(mut self, s: impl Into<[f32; 3]>) -> ObjectDesc {
        self.0.scale = Some(ScaleSpec::Vector(s.into()));
        self
    }

    /// `two_sided` (default: true for the plane, false for the sphere and cube, the glTF
    /// material's `doubleSided` otherwise).
    pub fn two_sided(mut self, two_sided: bool) -> ObjectDesc {
        self.0.two_sided = Some(two_sided);
        self
    }

    /// `[objects.material]`.
    pub fn material(mut self, m: MaterialDesc) -> ObjectDesc {
        self.0.material = Some(m.0);
        self
    }
}

/// `[objects.material]`: unset fields take [`crate::scene::Material::default`].
pub struct MaterialDesc(MaterialSpec);

impl Default for MaterialDesc {
    fn default() -> Self {
        MaterialDesc::new()
    }
}

impl MaterialDesc {
    /// A material with every field at its default.
    pub fn new() -> MaterialDesc {
        MaterialDesc(MaterialSpec::default())
    }

    /// `diffuse` `m_D` (linear RGB ≥ 0).
    pub fn diffuse(mut self, c: impl Into<[f32; 3]>) -> MaterialDesc {
        self.0.diffuse = Some(c.into());
        self
    }

    /// `specular` `m_S`.
    pub fn specular(mut self, c: impl Into<[f32; 3]>) -> MaterialDesc {
        self.0.specular = Some(c.into());
        self
    }

    /// `shininess` `γ ≥ 0`.
    pub fn shininess(mut self, gamma: f32) -> MaterialDesc {
        self.0.shininess = Some(gamma);
        self
    }

    /// `emission` `m_E`.
    pub fn emission(mut self, c: impl Into<[f32; 3]>) -> MaterialDesc {
        self.0.emission = Some(c.into());
        self
    }

    /// `ambient` `m_A` (default: `m_D`).
    pub fn ambient(mut self, c: impl Into<[f32; 3]>) -> MaterialDesc {
        self.0.ambient = Some(c.into());
        self
    }
}

/// One `[[lights]]` entry.
pub struct LightDesc(LightSpec);

impl LightDesc {
    fn new(kind: &str, color: [f32; 3]) -> LightDesc {
        LightDesc(LightSpec {
            kind: kind.to_string(),
            color: Some(color),
            ..LightSpec::default()
        })
    }

    /// A directional light; `direction` points from the surface toward the light.
    pub fn directional(color: impl Into<[f32; 3]>, direction: impl Into<[f32; 3]>) -> LightDesc {
        let mut l = Self::new("directional", color.into());
        l.0.direction = Some(direction.into());
        l
    }

    /// A point light (`distance` g default 1, `decay` β default 2).
    pub fn point(color: impl Into<[f32; 3]>, position: impl Into<[f32; 3]>) -> LightDesc {
        let mut l = Self::new("point", color.into());
        l.0.position = Some(position.into());
        l
    }

    /// A spot light: `direction` is the axis into the scene, cone half-angles in degrees
    /// (`0 ≤ inner < outer < 90`).
    pub fn spot(
        color: impl Into<[f32; 3]>,
        position: impl Into<[f32; 3]>,
        direction: impl Into<[f32; 3]>,
        cone_inner_degrees: f32,
        cone_outer_degrees: f32,
    ) -> LightDesc {
        let mut l = Self::new("spot", color.into());
        l.0.position = Some(position.into());
        l.0.direction = Some(direction.into());
        l.0.cone_inner = Some(cone_inner_degrees);
        l.0.cone_outer = Some(cone_outer_degrees);
        l
    }

    /// `distance`: the reference distance g (> 0) of a point or spot light.
    pub fn distance(mut self, g: f32) -> LightDesc {
        self.0.distance = Some(g);
        self
    }

    /// `decay`: β ≥ 0 of a point or spot light.
    pub fn decay(mut self, beta: f32) -> LightDesc {
        self.0.decay = Some(beta);
        self
    }
}
