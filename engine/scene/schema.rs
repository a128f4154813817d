//! The scene file as written: serde structures with every field optional where the format
//! allows it, checked afterwards (`validate.rs`). The builder fills in the same structures.
//!
//! The format (field names are a public contract; see `samples/scenes/*.toml`):
//! - `[output]` (optional): `width`, `height` (pixels, 1..=[`MAX_IMAGE_SIZE`], default
//!   1280×720), `background` (linear RGB, default black).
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
//! - `[ambient]` (optional, default `"none"`): see `ambient_table.rs`.
//!
//! Every error is a [`SceneError`](super::SceneError) naming the file, the field path and the
//! reason. Unknown fields, fields that the chosen variant does not use, and non-finite numbers
//! (TOML accepts `nan` and `inf`) are errors.
//!
//! [`MAX_IMAGE_SIZE`]: super::MAX_IMAGE_SIZE
//! [`MAX_LIGHTS`]: super::MAX_LIGHTS
//! [`Material::default`]: super::Material
#![forbid(unsafe_code)]

use serde::Deserialize;

use super::ambient_table::AmbientTable;
use super::exact;

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SceneSpec {
    pub(super) output: Option<OutputSpec>,
    pub(super) camera: Option<CameraSpec>,
    #[serde(default)]
    pub(super) objects: Vec<ObjectSpec>,
    #[serde(default)]
    pub(super) lights: Vec<LightSpec>,
    pub(super) ambient: Option<AmbientTable>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct OutputSpec {
    pub(super) width: Option<i64>,
    pub(super) height: Option<i64>,
    #[serde(default, deserialize_with = "exact::option")]
    pub(super) background: Option<[f32; 3]>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct CameraSpec {
    pub(super) projection: String,
    #[serde(deserialize_with = "exact::array")]
    pub(super) position: [f32; 3],
    #[serde(deserialize_with = "exact::array")]
    pub(super) target: [f32; 3],
    #[serde(default, deserialize_with = "exact::option")]
    pub(super) up: Option<[f32; 3]>,
    pub(super) fov_y_degrees: Option<f32>,
    pub(super) half_height: Option<f32>,
    pub(super) near: Option<f32>,
    pub(super) far: Option<f32>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ObjectSpec {
    pub(super) name: Option<String>,
    pub(super) mesh: String,
    pub(super) segments: Option<i64>,
    pub(super) rings: Option<i64>,
    #[serde(default, deserialize_with = "exact::option")]
    pub(super) translation: Option<[f32; 3]>,
    #[serde(default, deserialize_with = "exact::option")]
    pub(super) rotation_degrees: Option<[f32; 3]>,
    pub(super) scale: Option<ScaleSpec>,
    pub(super) two_sided: Option<bool>,
    pub(super) material: Option<MaterialSpec>,
}

#[derive(Clone, Copy, Deserialize)]
#[serde(untagged, expecting = "a number or an array of 3 numbers")]
pub(super) enum ScaleSpec {
    Uniform(f32),
    Vector(#[serde(deserialize_with = "exact::array")] [f32; 3]),
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct MaterialSpec {
    #[serde(default, deserialize_with = "exact::option")]
    pub(super) diffuse: Option<[f32; 3]>,
    #[serde(default, deserialize_with = "exact::option")]
    pub(super) specular: Option<[f32; 3]>,
    pub(super) shininess: Option<f32>,
    #[serde(default, deserialize_with = "exact::option")]
    pub(super) emission: Option<[f32; 3]>,
    #[serde(default, deserialize_with = "exact::option")]
    pub(super) ambient: Option<[f32; 3]>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct LightSpec {
    #[serde(rename = "type")]
    pub(super) kind: String,
    #[serde(default, deserialize_with = "exact::option")]
    pub(super) color: Option<[f32; 3]>,
    #[serde(default, deserialize_with = "exact::option")]
    pub(super) direction: Option<[f32; 3]>,
    #[serde(default, deserialize_with = "exact::option")]
    pub(super) position: Option<[f32; 3]>,
    pub(super) distance: Option<f32>,
    pub(super) decay: Option<f32>,
    pub(super) cone_inner: Option<f32>,
    pub(super) cone_outer: Option<f32>,
}
