//! Scenes as typed descriptions: what a scene file or the builder says, checked, before any
//! file it names is read.
//!
//! A [`SceneDesc`] made by [`crate::scene::parse_scene`] or
//! [`crate::scene::builder::SceneBuilder::desc`] holds checked values (finite numbers in their
//! ranges, unit directions, spot cones as cosines, object transforms as matrices) and names
//! the files it refers to (glTF meshes, environment images, cost tables) as written, relative
//! to [`SceneDesc::base_dir`]. [`SceneDesc::resolve`] reads them, fits the ambient models and
//! runs the `auto` search. The same scene gives the same desc from a file and from the
//! builder (both go through one set of checks).
#![forbid(unsafe_code)]

use std::path::PathBuf;

use glam::{Mat4, Vec3};

use super::{Camera, Light, Material, Mesh};
use crate::lighting::{AmbientKind, AmbientModel, ProbeGrid};

/// A scene described, not yet loaded: its own values checked, its files not yet read.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneDesc {
    /// The scene file (or the builder's name), named in errors.
    pub file: PathBuf,
    /// The folder the relative paths of meshes, environments and cost tables resolve against.
    pub base_dir: PathBuf,
    /// Output width in pixels.
    pub width: u32,
    /// Output height in pixels.
    pub height: u32,
    /// Linear colour of pixels no object covers.
    pub background: Vec3,
    /// `[camera]`; `None`: the first camera of a glTF object (an error on resolving when there
    /// is none).
    pub camera: Option<Camera>,
    /// `[[objects]]`, in order.
    pub objects: Vec<PlacedObject>,
    /// `[[lights]]`, in order (glTF lights are added after them on resolving).
    pub lights: Vec<Light>,
    /// `[ambient]`.
    pub ambient: AmbientDesc,
}

/// One `[[objects]]` entry: a mesh source placed by a transform, with an optional material.
#[derive(Clone, Debug, PartialEq)]
pub struct PlacedObject {
    /// `name`; `None`: the built-in shape's name (`sphere`), or each glTF object's own (with a
    /// name, glTF objects are called `NAME/OBJECT`).
    pub name: Option<String>,
    /// What is drawn.
    pub mesh: MeshSource,
    /// Model → world, `T · R · S`; a glTF file's objects are placed by it (pre-multiplied).
    pub transform: Mat4,
    /// `[objects.material]`; `None`: [`Material::default`] for a built-in shape, the glTF
    /// file's own materials otherwise (a given material replaces all of them).
    pub material: Option<Material>,
    /// `two_sided`; `None`: two-sided for the plane, one-sided for the sphere and the cube, the
    /// glTF material's `doubleSided` otherwise.
    pub two_sided: Option<bool>,
}

/// Where an object's mesh comes from.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum MeshSource {
    /// A built-in shape.
    Builtin(Shape),
    /// A `.gltf` / `.glb` file, as written (relative to [`SceneDesc::base_dir`]).
    Gltf(PathBuf),
}

/// The built-in shapes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Shape {
    /// The unit sphere ([`Mesh::sphere`]).
    Sphere {
        /// Segments around the axis (3..=4096).
        segments: u32,
        /// Rings from pole to pole (2..=4096).
        rings: u32,
    },
    /// The cube, edges of 2 ([`Mesh::cube`]).
    Cube,
    /// The 2 × 2 plane in XZ facing +Y ([`Mesh::plane`]); two-sided by default.
    Plane,
}

impl Shape {
    /// The shape's scene-file name (`mesh = "sphere"`), the default name of its objects.
    pub fn name(self) -> &'static str {
        match self {
            Shape::Sphere { .. } => "sphere",
            Shape::Cube => "cube",
            Shape::Plane => "plane",
        }
    }

    /// Builds the shape's mesh.
    pub fn mesh(self) -> Mesh {
        match self {
            Shape::Sphere { segments, rings } => Mesh::sphere(segments, rings),
            Shape::Cube => Mesh::cube(),
            Shape::Plane => Mesh::plane(),
        }
    }
}

/// The `[ambient]` table, one variant per way of writing it (the scene-file keys are in the
/// docs of `engine/scene/ambient_table.rs`). Environment and cost-table paths are as written,
/// relative to [`SceneDesc::base_dir`].
#[derive(Clone, Debug, Default, PartialEq)]
pub enum AmbientDesc {
    /// `model = "none"` (the default): no ambient term.
    #[default]
    None,
    /// `model = "constant"`: `l_A = color`.
    Constant {
        /// `l_A`.
        color: Vec3,
    },
    /// `model = "hemispheric"`.
    Hemispheric {
        /// `l_U`, for normals along `direction`.
        sky: Vec3,
        /// `l_D`, for normals against it.
        ground: Vec3,
        /// The unit up direction `d`.
        direction: Vec3,
    },
    /// `model = "sh4"`: coefficients `c00, c11, c1-1, c10`.
    Sh4([Vec3; 4]),
    /// `model = "sh9"`: coefficients `c00, c11, c1-1, c10, c2-2, c2-1, c21, c22, c20`.
    Sh9([Vec3; 9]),
    /// `model = "six_direction"`: colours `+x, −x, +y, −y, +z, −z` (`preset = "lecture"` is
    /// [`AmbientDesc::lecture_six_direction`]).
    SixDirection([Vec3; 6]),
    /// `model = "cubemap"`: the irradiance cube of an environment, filtered by the renderer.
    Cubemap {
        /// The environment image.
        environment: PathBuf,
        /// Face size of the irradiance cube in texels (1..=256).
        resolution: u32,
    },
    /// Any other model with `environment`: fitted to the environment on resolving
    /// ([`crate::lighting::fit::fit_model`], default options).
    Fitted {
        /// The model to fit (not `None` or `Cubemap`).
        kind: AmbientKind,
        /// The environment image.
        environment: PathBuf,
    },
    /// `model = KIND` with `[ambient.probes]`: `l_A(x)` baked from the scene itself into a
    /// probe volume (or read from the volume file of an earlier bake).
    Probes {
        /// The probes' model: a grid model ([`crate::lighting::volume::grid_capable`]), or
        /// `Cubemap` for a single probe.
        kind: AmbientKind,
        /// The `[ambient.probes]` table.
        probes: ProbesDesc,
    },
    /// `model = "auto"` with `[ambient.probes]`: the cheapest probe volume (grid model ×
    /// counts up to the table's) whose error at held-out points is within the budget
    /// ([`crate::lighting::auto::choose_volume`]), searched when the volume is baked.
    AutoProbes {
        /// The `[ambient.probes]` table (`counts`: the densest grid allowed; no `file`).
        probes: ProbesDesc,
        /// Largest relative RMSE of `l_A` at the held-out points (> 0; required).
        max_error: f64,
    },
    /// `model = "auto"`: the cheapest setting within an error budget
    /// ([`crate::lighting::auto::choose`]).
    Auto {
        /// The environment image.
        environment: PathBuf,
        /// Largest relative RMSE of `l_A` against the exact `E/π` (> 0).
        max_error: f64,
        /// A `study.json` whose measured frame times rank the candidates; `None`: static cost.
        costs: Option<PathBuf>,
    },
}

/// The `[ambient.probes]` table: where the probes are, how they are captured, or the volume
/// file to read instead of baking.
#[derive(Clone, Debug, PartialEq)]
pub struct ProbesDesc {
    /// The volume's box and probe counts (probes at the cell centres, x fastest).
    pub grid: ProbeGrid,
    /// Face size of each probe's cube capture, texels (≥ 1).
    pub resolution: u32,
    /// `1`: the captures see direct light, emission and the background; `n`: `n − 1` ambient
    /// bounces more (≥ 1).
    pub bounces: u32,
    /// A volume baked before (`ambit bake`), relative to [`SceneDesc::base_dir`]: read instead
    /// of baking.
    pub file: Option<PathBuf>,
    /// `[ambient] environment` beside `[ambient.probes]`: the environment image the probes
    /// see where no surface is hit (instead of the background colour), relative to
    /// [`SceneDesc::base_dir`]. Frames still show the background colour there.
    pub environment: Option<PathBuf>,
}

impl ProbesDesc {
    /// Capture face size when the table gives none.
    pub const DEFAULT_RESOLUTION: u32 = 32;
    /// The most probes one volume may hold.
    pub const MAX_PROBES: u64 = 1 << 16;
    /// The largest capture face size.
    pub const MAX_RESOLUTION: u32 = 1024;
    /// The most bounces.
    pub const MAX_BOUNCES: u32 = 64;

    /// A volume over `[min, max]` with `counts` probes per axis, the default resolution and
    /// one bounce, baked on resolving.
    pub fn new(min: impl Into<Vec3>, max: impl Into<Vec3>, counts: [u32; 3]) -> ProbesDesc {
        ProbesDesc {
            grid: ProbeGrid {
                min: min.into(),
                max: max.into(),
                counts,
            },
            resolution: Self::DEFAULT_RESOLUTION,
            bounces: 1,
            file: None,
            environment: None,
        }
    }

    /// The same volume whose probes see `environment` where no surface is hit.
    pub fn with_environment(self, environment: impl Into<PathBuf>) -> ProbesDesc {
        ProbesDesc {
            environment: Some(environment.into()),
            ..self
        }
    }
}

impl AmbientDesc {
    /// `resolution` of `model = "cubemap"` when the table gives none.
    pub const DEFAULT_CUBEMAP_RESOLUTION: u32 = 16;
    /// `max_error` of `model = "auto"` when the table gives none.
    pub const DEFAULT_MAX_ERROR: f64 = 0.05;

    /// `model = "constant"`.
    pub fn constant(color: impl Into<Vec3>) -> AmbientDesc {
        AmbientDesc::Constant {
            color: color.into(),
        }
    }

    /// `model = "hemispheric"` with `direction` +Y (the table's default).
    pub fn hemispheric(sky: impl Into<Vec3>, ground: impl Into<Vec3>) -> AmbientDesc {
        AmbientDesc::Hemispheric {
            sky: sky.into(),
            ground: ground.into(),
            direction: Vec3::Y,
        }
    }

    /// `model = "six_direction"`, `preset = "lecture"`: the lecture's six colours
    /// ([`AmbientModel::lecture_six_direction`]).
    pub fn lecture_six_direction() -> AmbientDesc {
        match AmbientModel::lecture_six_direction() {
            AmbientModel::SixDirection(c) => AmbientDesc::SixDirection(c),
            other => unreachable!("the lecture preset is a six-direction model, not {other:?}"),
        }
    }

    /// `model = "cubemap"` with the default resolution.
    pub fn cubemap(environment: impl Into<PathBuf>) -> AmbientDesc {
        AmbientDesc::Cubemap {
            environment: environment.into(),
            resolution: Self::DEFAULT_CUBEMAP_RESOLUTION,
        }
    }

    /// `model = KIND`, `environment = ...`: `kind` fitted to the environment on resolving.
    pub fn fitted(kind: AmbientKind, environment: impl Into<PathBuf>) -> AmbientDesc {
        AmbientDesc::Fitted {
            kind,
            environment: environment.into(),
        }
    }

    /// `model = KIND` with `[ambient.probes]`: a probe volume of `kind`.
    pub fn probes(kind: AmbientKind, probes: ProbesDesc) -> AmbientDesc {
        AmbientDesc::Probes { kind, probes }
    }

    /// `model = "auto"` with the default budget, ranked by static cost.
    pub fn auto(environment: impl Into<PathBuf>) -> AmbientDesc {
        AmbientDesc::Auto {
            environment: environment.into(),
            max_error: Self::DEFAULT_MAX_ERROR,
            costs: None,
        }
    }
}
