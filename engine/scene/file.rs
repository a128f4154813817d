//! Scene files (TOML) → [`Scene`], and the built-in [`default_scene`].
//!
//! The format (field names are a public contract; see `samples/scenes/*.toml`):
//! - `[output]` (optional): `width`, `height` (pixels, 1..=16384, default 1280×720),
//!   `background` (linear RGB, default black).
//! - `[camera]` (required unless a glTF object supplies one): `projection` =
//!   `"perspective"` (with `fov_y_degrees`, 0 < fov < 180) or `"orthographic"` (with
//!   `half_height` > 0, world units); `position`, `target`, `up` (default +Y; must not be
//!   parallel to the view direction); `near` > 0 (default 0.1), `far` > `near` (default 100).
//!   Distances in metres.
//! - `[[objects]]`: `name`, `mesh` (`"sphere"`, `"cube"`, `"plane"` or a `.gltf`/`.glb` path
//!   relative to the scene file), `segments`/`rings` (sphere only), `translation` (metres),
//!   `rotation_degrees` (XYZ Euler angles in degrees: `R = Rz · Ry · Rx`, so the X rotation is
//!   applied first), `scale` (a number or `[sx, sy, sz]`, nonzero; a negative scale mirrors
//!   the object and so reverses its triangle winding). The transform is `T · R · S`.
//!   `[objects.material]`: `diffuse`, `specular`, `shininess` (≥ 0), `emission`, `ambient`
//!   (default: `diffuse`); unspecified fields take [`Material::default`]. For a glTF mesh the
//!   material, when given, replaces every glTF material; the glTF's objects are placed by
//!   this object's transform (pre-multiplied), its lights are added after the `[[lights]]`,
//!   and its first camera is used when the file has no `[camera]`.
//! - Colours: `color`, `diffuse`, `specular`, `emission`, `ambient`, `background` are linear
//!   RGB, finite and ≥ 0; a scene holds at most [`MAX_LIGHTS`] lights, glTF lights included.
//! - `[[lights]]`: `type` = `"directional"` (`color`, `direction` toward the light),
//!   `"point"` (`color`, `position`, `distance` g > 0 default 1, `decay` β ≥ 0 default 2) or
//!   `"spot"` (as point plus `direction` = axis into the scene and `cone_inner`/`cone_outer`,
//!   half-angles in degrees, `0 ≤ inner < outer < 90`). Directions are normalized on load.
//! - `[ambient]` (optional, default `"none"`): see [`AmbientSpec`].
//!
//! Every error is a [`SceneError`] naming the file, the field path and the reason. Unknown
//! fields, fields that the chosen variant does not use, and non-finite numbers (TOML accepts
//! `nan` and `inf`) are errors.
#![forbid(unsafe_code)]

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Mat4, Vec3};
use serde::Deserialize;

use super::error::SceneError;
use super::gltf_import::{self, GltfScene};
use super::{Ambient, Camera, Light, Material, Mesh, Object, Projection, Scene, MAX_LIGHTS};
use crate::lighting::fit;
use crate::lighting::{auto, AmbientKind, AmbientModel};

// The typed scene API builds the same specs in code and runs the same checks (a child module,
// so it reaches the private specs without widening them).
#[path = "builder.rs"]
pub mod builder;

/// The largest accepted output width or height, in pixels.
pub const MAX_IMAGE_SIZE: i64 = 16384;

/// Reads and parses the scene file at `path`; relative mesh paths resolve against its folder.
pub fn load_scene(path: &Path) -> Result<Scene, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => SceneError::file_level(path, "file not found"),
        _ => SceneError::file_level(path, format!("cannot read: {e}")),
    })?;
    let base_dir = path.parent().unwrap_or(Path::new(""));
    parse_scene(&text, path, base_dir)
}

/// Parses scene-file `text`. `path_for_messages` names the file in errors; relative mesh paths
/// resolve against `base_dir`.
pub fn parse_scene(
    text: &str,
    path_for_messages: &Path,
    base_dir: &Path,
) -> Result<Scene, SceneError> {
    let ctx = Ctx {
        file: path_for_messages,
        base_dir,
    };
    let spec = deserialize(text, path_for_messages)?;
    build_scene(&ctx, &spec)
}

/// The built-in scene: three spheres (matte red, glossy blue with a visible Phong highlight,
/// slightly emissive gold) on a 12 m × 12 m plane, lit by a directional light from the
/// upper left front and a point light, with a hemispheric sky/ground ambient; 1280×720.
/// `samples/scenes/default.toml` describes the same scene.
pub fn default_scene() -> Scene {
    let sphere = Arc::new(Mesh::sphere(64, 32));
    let ball = |name: &str, x: f32, material: Material| Object {
        name: name.to_string(),
        mesh: sphere.clone(),
        transform: object_transform(Vec3::new(x, 1.0, 0.0), Vec3::ZERO, Vec3::ONE),
        material,
        two_sided: false,
    };
    let plane = Object {
        name: "floor".to_string(),
        mesh: Arc::new(Mesh::plane()),
        transform: object_transform(Vec3::ZERO, Vec3::ZERO, Vec3::splat(6.0)),
        material: Material {
            diffuse: Vec3::new(0.55, 0.55, 0.5),
            ..Material::default()
        },
        two_sided: true,
    };
    let objects = vec![
        plane,
        ball(
            "matte_red",
            -2.2,
            Material {
                diffuse: Vec3::new(0.8, 0.15, 0.1),
                specular: Vec3::splat(0.05),
                shininess: 8.0,
                ..Material::default()
            },
        ),
        ball(
            "glossy_blue",
            0.0,
            Material {
                diffuse: Vec3::new(0.1, 0.25, 0.8),
                specular: Vec3::splat(0.8),
                shininess: 64.0,
                ..Material::default()
            },
        ),
        ball(
            "emissive_gold",
            2.2,
            Material {
                diffuse: Vec3::new(0.7, 0.55, 0.2),
                specular: Vec3::splat(0.2),
                shininess: 16.0,
                emission: Vec3::new(0.15, 0.08, 0.0),
                ambient: None,
            },
        ),
    ];
    Scene {
        width: 1280,
        height: 720,
        camera: Camera {
            position: Vec3::new(0.0, 2.5, 7.5),
            target: Vec3::new(0.0, 0.8, 0.0),
            up: Vec3::Y,
            projection: Projection::Perspective {
                fov_y: 40.0f32.to_radians(),
            },
            near: 0.1,
            far: 100.0,
        },
        objects,
        lights: vec![
            Light::Directional {
                color: Vec3::new(0.9, 0.85, 0.8),
                // Normalized in f64, as scene files normalize directions.
                direction: Vec3::new(-0.5, 1.0, 0.6).as_dvec3().normalize().as_vec3(),
            },
            Light::Point {
                color: Vec3::new(0.5, 0.5, 0.6),
                position: Vec3::new(2.5, 3.0, 2.0),
                distance: 3.0,
                decay: 2.0,
            },
        ],
        ambient: Ambient::Model(AmbientModel::Hemispheric {
            sky: Vec3::new(0.15, 0.2, 0.3),
            ground: Vec3::new(0.12, 0.09, 0.06),
            direction: Vec3::Y,
        }),
        background: Vec3::ZERO,
        ambient_auto: None,
    }
}

/// Model-to-world `T · R · S`, with `rotation_degrees` as XYZ Euler angles in degrees:
/// `R = Rz · Ry · Rx` (the X rotation is applied first).
pub fn object_transform(translation: Vec3, rotation_degrees: Vec3, scale: Vec3) -> Mat4 {
    let r = Mat4::from_rotation_z(rotation_degrees.z.to_radians())
        * Mat4::from_rotation_y(rotation_degrees.y.to_radians())
        * Mat4::from_rotation_x(rotation_degrees.x.to_radians());
    Mat4::from_translation(translation) * r * Mat4::from_scale(scale)
}

// ---------------------------------------------------------------------------------------------
// Raw serde structures: every field optional where the format allows it, checked afterwards.

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneSpec {
    output: Option<OutputSpec>,
    camera: Option<CameraSpec>,
    #[serde(default)]
    objects: Vec<ObjectSpec>,
    #[serde(default)]
    lights: Vec<LightSpec>,
    ambient: Option<AmbientSpec>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct OutputSpec {
    width: Option<i64>,
    height: Option<i64>,
    background: Option<[f32; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraSpec {
    projection: String,
    position: [f32; 3],
    target: [f32; 3],
    up: Option<[f32; 3]>,
    fov_y_degrees: Option<f32>,
    half_height: Option<f32>,
    near: Option<f32>,
    far: Option<f32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectSpec {
    name: Option<String>,
    mesh: String,
    segments: Option<i64>,
    rings: Option<i64>,
    translation: Option<[f32; 3]>,
    rotation_degrees: Option<[f32; 3]>,
    scale: Option<ScaleSpec>,
    two_sided: Option<bool>,
    material: Option<MaterialSpec>,
}

#[derive(Deserialize)]
#[serde(untagged, expecting = "a number or an array of 3 numbers")]
enum ScaleSpec {
    Uniform(f32),
    Vector([f32; 3]),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MaterialSpec {
    diffuse: Option<[f32; 3]>,
    specular: Option<[f32; 3]>,
    shininess: Option<f32>,
    emission: Option<[f32; 3]>,
    ambient: Option<[f32; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LightSpec {
    #[serde(rename = "type")]
    kind: String,
    color: Option<[f32; 3]>,
    direction: Option<[f32; 3]>,
    position: Option<[f32; 3]>,
    distance: Option<f32>,
    decay: Option<f32>,
    cone_inner: Option<f32>,
    cone_outer: Option<f32>,
}

/// The `[ambient]` table as written: every field optional, validated per `model`.
///
/// | model | fields |
/// |---|---|
/// | `none` | — |
/// | `constant` | `color` (required) |
/// | `hemispheric` | `sky` = `l_U`, `ground` = `l_D` (required), `direction` (default +Y, normalized) |
/// | `sh4` / `sh9` | `coefficients`: 4 / 9 RGB triples in the lecture's order `c00, c11, c1-1, c10, c2-2, c2-1, c21, c22, c20` |
/// | `six_direction` | `positive_x` … `negative_z` (all six), or `preset = "lecture"` |
/// | `cubemap` | `environment` (required), `resolution` (face size of the irradiance cube filtered on the GPU, 1..=256, default 16) |
/// | any other model with `environment` | the model is fitted to the environment on load (`lighting::fit`); no other field |
/// | `auto` | `environment` (required), `max_error` (default 0.05), `costs` (optional `study.json`): the cheapest setting within the budget (`lighting::auto`) |
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AmbientSpec {
    /// The model's name (`none`, `constant`, `hemispheric`, `sh4`, `sh9`, `cubemap`, `six_direction`, `auto`).
    pub model: String,
    /// `constant`: `l_A`.
    pub color: Option<[f32; 3]>,
    /// `hemispheric`: `l_U`.
    pub sky: Option<[f32; 3]>,
    /// `hemispheric`: `l_D`.
    pub ground: Option<[f32; 3]>,
    /// `hemispheric`: the up direction `d` (default +Y).
    pub direction: Option<[f32; 3]>,
    /// `sh4` / `sh9`: the coefficients in the lecture's order.
    pub coefficients: Option<Vec<[f32; 3]>>,
    /// `six_direction`: `c+x`.
    pub positive_x: Option<[f32; 3]>,
    /// `six_direction`: `c−x`.
    pub negative_x: Option<[f32; 3]>,
    /// `six_direction`: `c+y`.
    pub positive_y: Option<[f32; 3]>,
    /// `six_direction`: `c−y`.
    pub negative_y: Option<[f32; 3]>,
    /// `six_direction`: `c+z`.
    pub positive_z: Option<[f32; 3]>,
    /// `six_direction`: `c−z`.
    pub negative_z: Option<[f32; 3]>,
    /// `six_direction`: `"lecture"`, the lecture's six colours.
    pub preset: Option<String>,
    /// An environment image path (relative to the scene file) to filter or fit.
    pub environment: Option<String>,
    /// Face size of the irradiance cubemap (`cubemap` model).
    pub resolution: Option<i64>,
    /// Largest relative RMSE of `l_A` against the exact `E/π` (`auto` model; default 0.05).
    pub max_error: Option<f64>,
    /// A `study.json` whose measured frame times rank the `auto` candidates (path relative to
    /// the scene file); without it they are ranked by static cost.
    pub costs: Option<String>,
}

impl AmbientSpec {
    /// The six-direction colours in the canonical order `+x, −x, +y, −y, +z, −z`.
    fn six(&self) -> [Option<[f32; 3]>; 6] {
        [
            self.positive_x,
            self.negative_x,
            self.positive_y,
            self.negative_y,
            self.positive_z,
            self.negative_z,
        ]
    }

    /// `(name, true)` for each field that is set, as [`only_fields`] takes them.
    fn present_flags(&self) -> Vec<(&'static str, bool)> {
        self.present_fields()
            .into_iter()
            .map(|n| (n, true))
            .collect()
    }

    /// Names of the fields that are set (besides `model`).
    fn present_fields(&self) -> Vec<&'static str> {
        let mut names = Vec::new();
        let mut add = |name, set: bool| {
            if set {
                names.push(name);
            }
        };
        add("color", self.color.is_some());
        add("sky", self.sky.is_some());
        add("ground", self.ground.is_some());
        add("direction", self.direction.is_some());
        add("coefficients", self.coefficients.is_some());
        for (name, c) in crate::lighting::SIX_DIRECTION_KEYS.iter().zip(self.six()) {
            add(name, c.is_some());
        }
        add("preset", self.preset.is_some());
        add("environment", self.environment.is_some());
        add("resolution", self.resolution.is_some());
        add("max_error", self.max_error.is_some());
        add("costs", self.costs.is_some());
        names
    }
}

// ---------------------------------------------------------------------------------------------
// Parsing and checking.

/// Where errors point: the scene file and the folder relative paths resolve against.
#[derive(Clone, Copy)]
pub(crate) struct Ctx<'a> {
    pub(crate) file: &'a Path,
    pub(crate) base_dir: &'a Path,
}

impl Ctx<'_> {
    fn err(&self, field: impl Into<String>, reason: impl Into<String>) -> SceneError {
        SceneError::new(self.file, field, reason)
    }
}

/// TOML text → a spec (scene files, regression suite files), with field paths on serde errors
/// and line:column on syntax errors.
pub(crate) fn deserialize<T: serde::de::DeserializeOwned>(
    text: &str,
    file: &Path,
) -> Result<T, SceneError> {
    let de = toml::Deserializer::parse(text).map_err(|e| {
        let err = SceneError::file_level(file, format!("TOML syntax: {}", e.message()));
        match e.span() {
            Some(span) => {
                let (line, col) = line_col(text, span.start);
                err.at(line, col)
            }
            None => err,
        }
    })?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let field = match e.path().to_string() {
            p if p == "." => String::new(),
            p => p,
        };
        let inner = e.inner();
        let err = SceneError::new(file, field, inner.message());
        match inner.span() {
            Some(span) => {
                let (line, col) = line_col(text, span.start);
                err.at(line, col)
            }
            None => err,
        }
    })
}

/// 1-based line and column (in characters) of byte `offset` of `text`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

fn build_scene(ctx: &Ctx, spec: &SceneSpec) -> Result<Scene, SceneError> {
    let (width, height, background) = output(ctx, spec.output.as_ref())?;
    let mut lights = spec
        .lights
        .iter()
        .enumerate()
        .map(|(i, l)| light(ctx, &format!("lights[{i}]"), l))
        .collect::<Result<Vec<_>, _>>()?;
    let mut objects = Vec::new();
    let mut gltf_camera = None;
    let mut gltf_cache: HashMap<PathBuf, Arc<GltfScene>> = HashMap::new();
    let mut builtin_cache: HashMap<MeshKey, Arc<Mesh>> = HashMap::new();
    for (i, o) in spec.objects.iter().enumerate() {
        let field = format!("objects[{i}]");
        match builtin_mesh(ctx, &field, o, &mut builtin_cache)? {
            Some(mesh) => objects.push(Object {
                name: o.name.clone().unwrap_or_else(|| o.mesh.clone()),
                mesh,
                transform: transform(ctx, &field, o)?,
                material: material(ctx, &format!("{field}.material"), o.material.as_ref())?,
                // The plane is an open surface: two-sided unless the file says otherwise.
                two_sided: o.two_sided.unwrap_or(o.mesh == "plane"),
            }),
            None => {
                let gltf = load_gltf_cached(ctx, &field, o, &mut gltf_cache)?;
                if gltf.objects.is_empty() {
                    log::warn!(
                        "{}: {field}.mesh: \"{}\" has no triangle geometry to draw",
                        ctx.file.display(),
                        o.mesh
                    );
                }
                let t = transform(ctx, &field, o)?;
                let mat = match &o.material {
                    Some(m) => Some(material(ctx, &format!("{field}.material"), Some(m))?),
                    None => None,
                };
                objects.extend(gltf.objects.iter().map(|g| Object {
                    name: match &o.name {
                        Some(n) => format!("{n}/{}", g.name),
                        None => g.name.clone(),
                    },
                    mesh: g.mesh.clone(),
                    transform: t * g.transform,
                    material: mat.unwrap_or(g.material),
                    two_sided: o.two_sided.unwrap_or(g.two_sided),
                }));
                lights.extend(gltf.lights.iter().map(|l| transform_light(*l, t)));
                if gltf_camera.is_none() {
                    gltf_camera = gltf.camera.map(|c| transform_camera(c, t));
                }
            }
        }
    }
    if lights.len() > MAX_LIGHTS {
        return Err(ctx.err(
            "lights",
            format!(
                "at most {MAX_LIGHTS} lights are supported (got {}, glTF lights included)",
                lights.len()
            ),
        ));
    }
    let camera = match (&spec.camera, gltf_camera) {
        (Some(c), _) => camera(ctx, c)?,
        (None, Some(c)) => c,
        (None, None) => {
            return Err(ctx.err(
                "camera",
                "missing [camera] (required unless a glTF object supplies a camera)",
            ))
        }
    };
    let (ambient, ambient_auto) = match &spec.ambient {
        Some(a) if a.model == "auto" => {
            let (ambient, choice) = ambient_auto(ctx, a)?;
            (ambient, Some(std::sync::Arc::new(choice)))
        }
        Some(a) => (ambient_from_spec(ctx, a)?, None),
        None => (Ambient::Model(AmbientModel::None), None),
    };
    Ok(Scene {
        width,
        height,
        camera,
        objects,
        lights,
        ambient,
        background,
        ambient_auto,
    })
}

fn output(ctx: &Ctx, spec: Option<&OutputSpec>) -> Result<(u32, u32, Vec3), SceneError> {
    let size = |name: &str, v: Option<i64>, default: u32| -> Result<u32, SceneError> {
        match v {
            None => Ok(default),
            Some(v) if (1..=MAX_IMAGE_SIZE).contains(&v) => Ok(v as u32),
            Some(v) => Err(ctx.err(
                format!("output.{name}"),
                format!("must be between 1 and {MAX_IMAGE_SIZE} pixels (got {v})"),
            )),
        }
    };
    let Some(spec) = spec else {
        return Ok((1280, 720, Vec3::ZERO));
    };
    let width = size("width", spec.width, 1280)?;
    let height = size("height", spec.height, 720)?;
    let background = match spec.background {
        Some(b) => color(ctx, "output.background", b)?,
        None => Vec3::ZERO,
    };
    Ok((width, height, background))
}

/// Rejects the fields in `present` that are not in `allowed`, naming the first.
fn only_fields(
    ctx: &Ctx,
    prefix: &str,
    present: &[(&'static str, bool)],
    allowed: &[&str],
    variant: &str,
) -> Result<(), SceneError> {
    match present
        .iter()
        .find(|(name, set)| *set && !allowed.contains(name))
    {
        Some((name, _)) if allowed.is_empty() => {
            Err(ctx.err(format!("{prefix}.{name}"), format!("not used by {variant}")))
        }
        Some((name, _)) => Err(ctx.err(
            format!("{prefix}.{name}"),
            format!("not used by {variant} (it takes: {})", allowed.join(", ")),
        )),
        None => Ok(()),
    }
}

fn camera(ctx: &Ctx, c: &CameraSpec) -> Result<Camera, SceneError> {
    let present = [
        ("fov_y_degrees", c.fov_y_degrees.is_some()),
        ("half_height", c.half_height.is_some()),
    ];
    let projection = match c.projection.as_str() {
        "perspective" => {
            only_fields(
                ctx,
                "camera",
                &present,
                &["fov_y_degrees"],
                "a perspective camera",
            )?;
            let fov = required(ctx, "camera.fov_y_degrees", c.fov_y_degrees)?;
            let fov = finite(ctx, "camera.fov_y_degrees", fov)?;
            if !(fov > 0.0 && fov < 180.0) {
                return Err(ctx.err(
                    "camera.fov_y_degrees",
                    format!("must be between 0 and 180 degrees, exclusive (got {fov})"),
                ));
            }
            Projection::Perspective {
                fov_y: fov.to_radians(),
            }
        }
        "orthographic" => {
            only_fields(
                ctx,
                "camera",
                &present,
                &["half_height"],
                "an orthographic camera",
            )?;
            let h = required(ctx, "camera.half_height", c.half_height)?;
            Projection::Orthographic {
                half_height: positive(ctx, "camera.half_height", h)?,
            }
        }
        other => {
            return Err(ctx.err(
                "camera.projection",
                format!("unknown projection \"{other}\" (expected perspective or orthographic)"),
            ))
        }
    };
    let near = positive(ctx, "camera.near", c.near.unwrap_or(0.1))?;
    let far = finite(ctx, "camera.far", c.far.unwrap_or(100.0))?;
    if far <= near {
        return Err(ctx.err(
            "camera.far",
            format!("must be > near (got far = {far}, near = {near})"),
        ));
    }
    let position = vec3(ctx, "camera.position", c.position)?;
    let target = vec3(ctx, "camera.target", c.target)?;
    let up = vec3(ctx, "camera.up", c.up.unwrap_or([0.0, 1.0, 0.0]))?;
    // In f64: tiny (1e-30) or huge (1e30) vectors are valid directions.
    let forward = target.as_dvec3() - position.as_dvec3();
    if forward == glam::DVec3::ZERO {
        return Err(ctx.err("camera.target", "must differ from camera.position"));
    }
    let up64 = up.as_dvec3().normalize_or_zero();
    if forward.normalize().cross(up64).length() < 1e-6 {
        return Err(ctx.err(
            "camera.up",
            "must be nonzero and not parallel to the view direction (target − position)",
        ));
    }
    Ok(Camera {
        position,
        target,
        up: up64.as_vec3(),
        projection,
        near,
        far,
    })
}

/// `Some(mesh)` for the built-in shapes, `None` for a glTF path; checks `segments`/`rings`.
/// A built-in mesh: its name and the sphere's segments and rings.
type MeshKey = (String, u32, u32);

/// The built-in mesh an object names (`None` for a glTF path). Identical built-in meshes are
/// shared through `cache`, so a scene of many spheres uploads one.
fn builtin_mesh(
    ctx: &Ctx,
    field: &str,
    o: &ObjectSpec,
    cache: &mut HashMap<MeshKey, Arc<Mesh>>,
) -> Result<Option<Arc<Mesh>>, SceneError> {
    let present = [
        ("segments", o.segments.is_some()),
        ("rings", o.rings.is_some()),
    ];
    let (key, make): (MeshKey, fn(u32, u32) -> Mesh) = match o.mesh.as_str() {
        "sphere" => {
            let segments = count(ctx, &format!("{field}.segments"), o.segments, 64, 3)?;
            let rings = count(ctx, &format!("{field}.rings"), o.rings, 32, 2)?;
            (("sphere".into(), segments, rings), Mesh::sphere)
        }
        "cube" | "plane" => {
            only_fields(
                ctx,
                field,
                &present,
                &[],
                "a cube or plane mesh (segments and rings are for spheres)",
            )?;
            let make: fn(u32, u32) -> Mesh = if o.mesh == "cube" {
                |_, _| Mesh::cube()
            } else {
                |_, _| Mesh::plane()
            };
            ((o.mesh.clone(), 0, 0), make)
        }
        path if is_gltf_path(path) => {
            only_fields(
                ctx,
                field,
                &present,
                &[],
                "a glTF mesh (segments and rings are for spheres)",
            )?;
            return Ok(None);
        }
        other => {
            return Err(ctx.err(
                format!("{field}.mesh"),
                format!(
                    "unknown mesh \"{other}\" (expected sphere, cube, plane or a .gltf/.glb path)"
                ),
            ))
        }
    };
    let (a, b) = (key.1, key.2);
    Ok(Some(
        cache
            .entry(key)
            .or_insert_with(|| Arc::new(make(a, b)))
            .clone(),
    ))
}

fn is_gltf_path(path: &str) -> bool {
    let lower = path.to_ascii_lowercase();
    lower.ends_with(".gltf") || lower.ends_with(".glb")
}

/// An optional integer count with a default and a minimum (sphere tessellation).
fn count(
    ctx: &Ctx,
    field: &str,
    v: Option<i64>,
    default: u32,
    min: i64,
) -> Result<u32, SceneError> {
    const MAX: i64 = 4096;
    match v {
        None => Ok(default),
        Some(v) if (min..=MAX).contains(&v) => Ok(v as u32),
        Some(v) => Err(ctx.err(field, format!("must be between {min} and {MAX} (got {v})"))),
    }
}

fn load_gltf_cached(
    ctx: &Ctx,
    field: &str,
    o: &ObjectSpec,
    cache: &mut HashMap<PathBuf, Arc<GltfScene>>,
) -> Result<Arc<GltfScene>, SceneError> {
    let path = ctx.base_dir.join(&o.mesh);
    if let Some(g) = cache.get(&path) {
        return Ok(g.clone());
    }
    let g = Arc::new(
        gltf_import::load_gltf(&path).map_err(|e| e.within(ctx.file, format!("{field}.mesh")))?,
    );
    cache.insert(path, g.clone());
    Ok(g)
}

fn transform(ctx: &Ctx, field: &str, o: &ObjectSpec) -> Result<Mat4, SceneError> {
    let translation = vec3(
        ctx,
        &format!("{field}.translation"),
        o.translation.unwrap_or([0.0; 3]),
    )?;
    let rotation = vec3(
        ctx,
        &format!("{field}.rotation_degrees"),
        o.rotation_degrees.unwrap_or([0.0; 3]),
    )?;
    let scale_field = format!("{field}.scale");
    let scale = match o.scale {
        None => Vec3::ONE,
        Some(ScaleSpec::Uniform(s)) => Vec3::splat(finite(ctx, &scale_field, s)?),
        Some(ScaleSpec::Vector(v)) => vec3(ctx, &scale_field, v)?,
    };
    if scale.cmpeq(Vec3::ZERO).any() {
        return Err(ctx.err(
            scale_field,
            format!("must be nonzero in every axis (got {scale})"),
        ));
    }
    Ok(object_transform(translation, rotation, scale))
}

fn material(ctx: &Ctx, field: &str, spec: Option<&MaterialSpec>) -> Result<Material, SceneError> {
    let d = Material::default();
    let Some(m) = spec else {
        return Ok(d);
    };
    let col = |name: &str, v: Option<[f32; 3]>, default: Vec3| match v {
        Some(v) => color(ctx, &format!("{field}.{name}"), v),
        None => Ok(default),
    };
    Ok(Material {
        diffuse: col("diffuse", m.diffuse, d.diffuse)?,
        specular: col("specular", m.specular, d.specular)?,
        // γ = 0 is allowed (conventions.md): the lobe is the indicator of ω_r·r > 0.
        shininess: non_negative(
            ctx,
            &format!("{field}.shininess"),
            m.shininess.unwrap_or(d.shininess),
        )?,
        emission: col("emission", m.emission, d.emission)?,
        ambient: match m.ambient {
            Some(a) => Some(color(ctx, &format!("{field}.ambient"), a)?),
            None => None,
        },
    })
}

fn light(ctx: &Ctx, field: &str, l: &LightSpec) -> Result<Light, SceneError> {
    let present = [
        ("direction", l.direction.is_some()),
        ("position", l.position.is_some()),
        ("distance", l.distance.is_some()),
        ("decay", l.decay.is_some()),
        ("cone_inner", l.cone_inner.is_some()),
        ("cone_outer", l.cone_outer.is_some()),
    ];
    let f = |name: &str| format!("{field}.{name}");
    let color = color(ctx, &f("color"), required(ctx, &f("color"), l.color)?)?;
    let unit_dir = || {
        unit(
            ctx,
            &f("direction"),
            required(ctx, &f("direction"), l.direction)?,
        )
    };
    let position = || {
        vec3(
            ctx,
            &f("position"),
            required(ctx, &f("position"), l.position)?,
        )
    };
    let distance = || positive(ctx, &f("distance"), l.distance.unwrap_or(1.0));
    let decay = || non_negative(ctx, &f("decay"), l.decay.unwrap_or(2.0));
    match l.kind.as_str() {
        "directional" => {
            only_fields(ctx, field, &present, &["direction"], "a directional light")?;
            Ok(Light::Directional {
                color,
                direction: unit_dir()?,
            })
        }
        "point" => {
            only_fields(
                ctx,
                field,
                &present,
                &["position", "distance", "decay"],
                "a point light",
            )?;
            Ok(Light::Point {
                color,
                position: position()?,
                distance: distance()?,
                decay: decay()?,
            })
        }
        "spot" => {
            let (cos_inner, cos_outer) = cone(ctx, field, l)?;
            Ok(Light::Spot {
                color,
                position: position()?,
                direction: unit_dir()?,
                distance: distance()?,
                decay: decay()?,
                cos_inner,
                cos_outer,
            })
        }
        other => Err(ctx.err(
            f("type"),
            format!("unknown light type \"{other}\" (expected directional, point or spot)"),
        )),
    }
}

/// Spot cone half-angles (degrees) → `(c_in, c_out)` = their cosines, requiring
/// `0 ≤ inner < outer < 90` so that `c_in > c_out`.
fn cone(ctx: &Ctx, field: &str, l: &LightSpec) -> Result<(f32, f32), SceneError> {
    let f = |name: &str| format!("{field}.{name}");
    let inner = finite(
        ctx,
        &f("cone_inner"),
        required(ctx, &f("cone_inner"), l.cone_inner)?,
    )?;
    let outer = finite(
        ctx,
        &f("cone_outer"),
        required(ctx, &f("cone_outer"), l.cone_outer)?,
    )?;
    if !(0.0..90.0).contains(&inner) {
        return Err(ctx.err(
            f("cone_inner"),
            format!("must be in [0, 90) degrees (got {inner})"),
        ));
    }
    if !(outer > 0.0 && outer < 90.0) {
        return Err(ctx.err(
            f("cone_outer"),
            format!("must be in (0, 90) degrees (got {outer})"),
        ));
    }
    // Cosines in f64; when the angles are so close (e.g. 1e-6° apart) that their f32 cosines
    // coincide, c_out is one f32 step below c_in: the cone's edge becomes a step, the limit
    // of inner → outer.
    let (c_in64, c_out64) = (
        (inner as f64).to_radians().cos(),
        (outer as f64).to_radians().cos(),
    );
    let c_in = c_in64 as f32;
    let mut c_out = c_out64 as f32;
    if c_in64 > c_out64 && c_out >= c_in {
        c_out = f32::from_bits(c_in.to_bits() - 1);
    }
    if c_in <= c_out {
        return Err(ctx.err(
            f("cone_inner"),
            format!(
                "cone_inner must be < cone_outer, i.e. c_in > c_out (got cone_inner = {inner}°, \
                 cone_outer = {outer}°: c_in = {c_in}, c_out = {c_out})"
            ),
        ));
    }
    Ok((c_in, c_out))
}

/// `[ambient]` → [`Ambient`]. Models that need an environment go to
/// [`ambient_from_environment`].
fn ambient_from_spec(ctx: &Ctx, spec: &AmbientSpec) -> Result<Ambient, SceneError> {
    if spec.environment.is_some() || spec.model == "cubemap" {
        return ambient_from_environment(ctx, spec);
    }
    let Some(kind) = spec.model.parse::<AmbientKind>().ok() else {
        let names: Vec<_> = AmbientKind::ALL.iter().map(|k| k.name()).collect();
        return Err(ctx.err(
            "ambient.model",
            format!(
                "unknown ambient model \"{}\" (expected {})",
                spec.model,
                names.join(", ")
            ),
        ));
    };
    let present = spec.present_flags();
    let allowed: &[&str] = match kind {
        AmbientKind::None | AmbientKind::Cubemap => &[],
        AmbientKind::Constant => &["color"],
        AmbientKind::Hemispheric => &["sky", "ground", "direction"],
        AmbientKind::Sh4 | AmbientKind::Sh9 => &["coefficients"],
        AmbientKind::SixDirection => &[
            "positive_x",
            "negative_x",
            "positive_y",
            "negative_y",
            "positive_z",
            "negative_z",
            "preset",
        ],
    };
    let variant = format!("the \"{}\" ambient model", kind.name());
    only_fields(ctx, "ambient", &present, allowed, &variant)?;
    let model = match kind {
        AmbientKind::None | AmbientKind::Cubemap => AmbientModel::None,
        AmbientKind::Constant => AmbientModel::Constant {
            color: color(
                ctx,
                "ambient.color",
                required(ctx, "ambient.color", spec.color)?,
            )?,
        },
        AmbientKind::Hemispheric => AmbientModel::Hemispheric {
            sky: color(ctx, "ambient.sky", required(ctx, "ambient.sky", spec.sky)?)?,
            ground: color(
                ctx,
                "ambient.ground",
                required(ctx, "ambient.ground", spec.ground)?,
            )?,
            direction: unit(
                ctx,
                "ambient.direction",
                spec.direction.unwrap_or([0.0, 1.0, 0.0]),
            )?,
        },
        AmbientKind::Sh4 => AmbientModel::Sh4(sh_coefficients::<4>(ctx, spec)?),
        AmbientKind::Sh9 => AmbientModel::Sh9(sh_coefficients::<9>(ctx, spec)?),
        AmbientKind::SixDirection => six_direction(ctx, spec)?,
    };
    Ok(Ambient::Model(model))
}

/// `coefficients` as exactly `N` RGB triples (lecture order). SH coefficients may be negative.
fn sh_coefficients<const N: usize>(ctx: &Ctx, spec: &AmbientSpec) -> Result<[Vec3; N], SceneError> {
    let list = required(ctx, "ambient.coefficients", spec.coefficients.as_ref())?;
    if list.len() != N {
        return Err(ctx.err(
            "ambient.coefficients",
            format!(
                "the \"{}\" model needs {N} RGB triples (c00, c11, c1-1, c10{}), got {}",
                spec.model,
                if N == 9 {
                    ", c2-2, c2-1, c21, c22, c20"
                } else {
                    ""
                },
                list.len()
            ),
        ));
    }
    let mut out = [Vec3::ZERO; N];
    for (k, (dst, src)) in out.iter_mut().zip(list).enumerate() {
        *dst = vec3(ctx, &format!("ambient.coefficients[{k}]"), *src)?;
    }
    Ok(out)
}

/// Six axis colours, or `preset = "lecture"` ([`AmbientModel::lecture_six_direction`]).
fn six_direction(ctx: &Ctx, spec: &AmbientSpec) -> Result<AmbientModel, SceneError> {
    let six = spec.six();
    let keys = crate::lighting::SIX_DIRECTION_KEYS;
    if let Some(preset) = &spec.preset {
        if preset != "lecture" {
            return Err(ctx.err(
                "ambient.preset",
                format!("unknown preset \"{preset}\" (expected lecture)"),
            ));
        }
        if let Some(k) = six.iter().position(Option::is_some) {
            return Err(ctx.err(
                format!("ambient.{}", keys[k]),
                "cannot be combined with preset (give the preset or all six colours)",
            ));
        }
        return Ok(AmbientModel::lecture_six_direction());
    }
    let mut out = [Vec3::ZERO; 6];
    for (k, c) in six.iter().enumerate() {
        let field = format!("ambient.{}", keys[k]);
        out[k] = color(ctx, &field, required(ctx, &field, *c)?)?;
    }
    Ok(AmbientModel::SixDirection(out))
}

/// `model = "auto"`: the cheapest setting of [`auto::choose`] within `max_error`. An exact
/// cubemap setting stays an environment for the renderer to filter (as `model = "cubemap"`);
/// every other setting is its fitted model.
fn ambient_auto(ctx: &Ctx, spec: &AmbientSpec) -> Result<(Ambient, auto::AutoChoice), SceneError> {
    let present = spec.present_flags();
    only_fields(
        ctx,
        "ambient",
        &present,
        &["environment", "max_error", "costs"],
        "the \"auto\" ambient model",
    )?;
    let file = required(ctx, "ambient.environment", spec.environment.as_ref())?;
    let max_error = spec.max_error.unwrap_or(0.05);
    if !(max_error.is_finite() && max_error > 0.0) {
        return Err(ctx.err(
            "ambient.max_error",
            format!("must be a positive number (got {max_error})"),
        ));
    }
    let costs = match &spec.costs {
        Some(c) => auto::CostTable::load(&ctx.base_dir.join(c))
            .map_err(|e| ctx.err("ambient.costs", e.to_string()))?,
        None => auto::CostTable::Static,
    };
    let path = ctx.base_dir.join(file);
    let env = crate::lighting::io::load(&path)
        .map_err(|e| ctx.err("ambient.environment", e.to_string()))?
        .into_environment();
    let choice = auto::choose(&env, max_error, &costs)
        .map_err(|e| ctx.err("ambient.max_error", format!("{}: {e}", path.display())))?;
    let ambient = match choice.setting {
        auto::Setting::Cubemap(resolution) => Ambient::FilteredCubemap {
            environment: std::sync::Arc::new(env),
            resolution,
        },
        _ => Ambient::Model(choice.winner().fitted.clone()),
    };
    Ok((ambient, choice))
}

/// Ambient terms computed from an environment image (`model = "cubemap"`, or any model with
/// `environment = "file"`): the cubemap model keeps the environment for the renderer to filter
/// (on the GPU; the CPU reference filters its own copy), every other model is fitted on load
/// with [`fit::fit_model`] and its default options. Relative paths resolve against
/// `ctx.base_dir`.
fn ambient_from_environment(ctx: &Ctx, spec: &AmbientSpec) -> Result<Ambient, SceneError> {
    let Some(kind) = spec.model.parse::<AmbientKind>().ok() else {
        return Err(ctx.err(
            "ambient.model",
            format!("unknown ambient model \"{}\"", spec.model),
        ));
    };
    let present = spec.present_flags();
    let allowed: &[&str] = match kind {
        AmbientKind::Cubemap => &["environment", "resolution"],
        _ => &["environment"],
    };
    let variant = format!("the \"{}\" ambient model with an environment", kind.name());
    only_fields(ctx, "ambient", &present, allowed, &variant)?;
    let Some(file) = &spec.environment else {
        return Err(ctx.err(
            "ambient.environment",
            "the \"cubemap\" model needs an environment image to filter (environment = \"sky.hdr\")",
        ));
    };
    if kind == AmbientKind::None {
        return Err(ctx.err(
            "ambient.environment",
            "not used by the \"none\" ambient model",
        ));
    }
    let path = ctx.base_dir.join(file);
    let env = crate::lighting::io::load(&path)
        .map_err(|e| ctx.err("ambient.environment", e.to_string()))?
        .into_environment();
    if kind == AmbientKind::Cubemap {
        let resolution = spec.resolution.unwrap_or(16);
        if !(1..=256).contains(&resolution) {
            return Err(ctx.err(
                "ambient.resolution",
                format!("must be in 1..=256 (got {resolution})"),
            ));
        }
        return Ok(Ambient::FilteredCubemap {
            environment: std::sync::Arc::new(env),
            resolution: resolution as u32,
        });
    }
    let model = fit::fit_model(&env, kind, &fit::FitOptions::default())
        .map_err(|e| ctx.err("ambient.environment", format!("{}: {e}", path.display())))?;
    Ok(Ambient::Model(model))
}

// ---------------------------------------------------------------------------------------------
// glTF content placed by a scene-file object transform.

/// A glTF light moved by the object transform `t`: positions by `t`, directions by its linear
/// part (renormalized). Reference distances are not scaled.
fn transform_light(l: Light, t: Mat4) -> Light {
    let dir = |d: Vec3| t.transform_vector3(d).normalize_or(d);
    match l {
        Light::Directional { color, direction } => Light::Directional {
            color,
            direction: dir(direction),
        },
        Light::Point {
            color,
            position,
            distance,
            decay,
        } => Light::Point {
            color,
            position: t.transform_point3(position),
            distance,
            decay,
        },
        Light::Spot {
            color,
            position,
            direction,
            distance,
            decay,
            cos_inner,
            cos_outer,
        } => Light::Spot {
            color,
            position: t.transform_point3(position),
            direction: dir(direction),
            distance,
            decay,
            cos_inner,
            cos_outer,
        },
    }
}

/// A glTF camera moved by the object transform `t` (projection unchanged).
fn transform_camera(c: Camera, t: Mat4) -> Camera {
    let forward = t.transform_vector3(c.target - c.position);
    let position = t.transform_point3(c.position);
    Camera {
        position,
        target: position + forward.normalize_or(c.forward()),
        up: t.transform_vector3(c.up).normalize_or(c.up),
        ..c
    }
}

// ---------------------------------------------------------------------------------------------
// Number checks; each names the field (and the component of a vector).

fn required<T>(ctx: &Ctx, field: &str, v: Option<T>) -> Result<T, SceneError> {
    v.ok_or_else(|| ctx.err(field, "missing (required here)"))
}

fn finite(ctx: &Ctx, field: &str, v: f32) -> Result<f32, SceneError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ctx.err(field, format!("must be a finite number (got {v})")))
    }
}

fn positive(ctx: &Ctx, field: &str, v: f32) -> Result<f32, SceneError> {
    let v = finite(ctx, field, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(ctx.err(field, format!("must be > 0 (got {v})")))
    }
}

fn non_negative(ctx: &Ctx, field: &str, v: f32) -> Result<f32, SceneError> {
    let v = finite(ctx, field, v)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(ctx.err(field, format!("must be >= 0 (got {v})")))
    }
}

fn vec3(ctx: &Ctx, field: &str, v: [f32; 3]) -> Result<Vec3, SceneError> {
    for (k, c) in v.iter().enumerate() {
        finite(ctx, &format!("{field}[{k}]"), *c)?;
    }
    Ok(Vec3::from_array(v))
}

/// A linear RGB colour: finite, every channel ≥ 0.
fn color(ctx: &Ctx, field: &str, v: [f32; 3]) -> Result<Vec3, SceneError> {
    for (k, c) in v.iter().enumerate() {
        non_negative(ctx, &format!("{field}[{k}]"), *c)?;
    }
    Ok(Vec3::from_array(v))
}

/// A direction: finite and nonzero, returned normalized. Normalized in f64, so that any
/// nonzero finite f32 vector is a direction (`[0, 1e-30, 0]` squares to 1e-60, which f32 flushes
/// to 0, and `[1e30, 1e30, 0]` squares past f32's range).
fn unit(ctx: &Ctx, field: &str, v: [f32; 3]) -> Result<Vec3, SceneError> {
    let v = vec3(ctx, field, v)?;
    let n = v.as_dvec3().normalize_or_zero();
    if n == glam::DVec3::ZERO {
        return Err(ctx.err(field, format!("must be a nonzero direction (got {v})")));
    }
    Ok(n.as_vec3())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_from_one() {
        assert_eq!(line_col("ab\ncd\nef", 4), (2, 2));
        assert_eq!(line_col("x", 0), (1, 1));
    }

    #[test]
    fn euler_order_applies_x_first() {
        // Rx(90°) takes +Y to +Z, then Ry(90°) takes +Z to +X.
        let m = object_transform(Vec3::ZERO, Vec3::new(90.0, 90.0, 0.0), Vec3::ONE);
        assert!(m.transform_vector3(Vec3::Y).abs_diff_eq(Vec3::X, 1e-6));
    }
}
