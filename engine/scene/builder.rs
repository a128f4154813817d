//! The typed scene API: build a [`Scene`] in code with the fields and defaults of a scene
//! file, checked by the same code with the same messages (the builders fill in the file's
//! own specs and [`SceneBuilder::build`] runs the loader's checks on them). Errors name the
//! scene (default `<code>`) where a file would be named, and the same field paths:
//!
//! ```
//! use ambit::scene::builder::{CameraDesc, LightDesc, MaterialDesc, ObjectDesc, SceneBuilder};
//! use ambit::scene::file::AmbientSpec;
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
//!     .ambient(AmbientSpec::hemispheric([0.2, 0.25, 0.3], [0.1, 0.08, 0.05]))
//!     .build()
//!     .unwrap();
//! assert_eq!(scene.objects.len(), 2);
//!
//! // The loader's checks, the loader's messages.
//! let err = SceneBuilder::new()
//!     .camera(CameraDesc::perspective([0.0, 0.0, 5.0], [0.0; 3], 45.0))
//!     .object(ObjectDesc::cube().scale(0.0))
//!     .build()
//!     .unwrap_err();
//! assert_eq!(err.to_string(), "<code>: objects[0].scale: must be nonzero in every axis (got [0, 0, 0])");
//! ```
#![warn(missing_docs)]

use std::path::{Path, PathBuf};

use super::{
    build_scene, AmbientSpec, CameraSpec, Ctx, LightSpec, MaterialSpec, ObjectSpec, OutputSpec,
    ScaleSpec, SceneSpec,
};
use crate::scene::{Scene, SceneError};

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
            spec: SceneSpec {
                output: None,
                camera: None,
                objects: Vec::new(),
                lights: Vec::new(),
                ambient: None,
            },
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
        self.spec.output.get_or_insert(OutputSpec {
            width: None,
            height: None,
            background: None,
        })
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

    /// `[ambient]` (default: none).
    pub fn ambient(mut self, ambient: AmbientSpec) -> SceneBuilder {
        self.spec.ambient = Some(ambient);
        self
    }

    /// Checks everything as the scene-file loader does and builds the scene.
    pub fn build(&self) -> Result<Scene, SceneError> {
        let ctx = Ctx {
            file: &self.name,
            base_dir: &self.base_dir,
        };
        build_scene(&ctx, &self.spec)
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
            up: None,
            fov_y_degrees: None,
            half_height: None,
            near: None,
            far: None,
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
            name: None,
            mesh: mesh.to_string(),
            segments: None,
            rings: None,
            translation: None,
            rotation_degrees: None,
            scale: None,
            two_sided: None,
            material: None,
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
        MaterialDesc(MaterialSpec {
            diffuse: None,
            specular: None,
            shininess: None,
            emission: None,
            ambient: None,
        })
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
            direction: None,
            position: None,
            distance: None,
            decay: None,
            cone_inner: None,
            cone_outer: None,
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

/// Constructors of the `[ambient]` table for code.
impl AmbientSpec {
    fn model(model: &str) -> AmbientSpec {
        AmbientSpec {
            model: model.to_string(),
            ..AmbientSpec::default()
        }
    }

    /// `model = "none"`.
    pub fn none() -> AmbientSpec {
        Self::model("none")
    }

    /// `model = "constant"`, `color`.
    pub fn constant(color: impl Into<[f32; 3]>) -> AmbientSpec {
        AmbientSpec {
            color: Some(color.into()),
            ..Self::model("constant")
        }
    }

    /// `model = "hemispheric"`, `sky`, `ground` (direction default +Y).
    pub fn hemispheric(sky: impl Into<[f32; 3]>, ground: impl Into<[f32; 3]>) -> AmbientSpec {
        AmbientSpec {
            sky: Some(sky.into()),
            ground: Some(ground.into()),
            ..Self::model("hemispheric")
        }
    }

    /// `direction` of a hemispheric model.
    pub fn with_direction(mut self, d: impl Into<[f32; 3]>) -> AmbientSpec {
        self.direction = Some(d.into());
        self
    }

    /// `model = "sh4"` or `"sh9"` by the number of coefficients (lecture order).
    pub fn sh(coefficients: &[[f32; 3]]) -> AmbientSpec {
        let model = if coefficients.len() == 4 {
            "sh4"
        } else {
            "sh9"
        };
        AmbientSpec {
            coefficients: Some(coefficients.to_vec()),
            ..Self::model(model)
        }
    }

    /// `model = "six_direction"` with colours `+x, −x, +y, −y, +z, −z`.
    pub fn six_direction(c: [[f32; 3]; 6]) -> AmbientSpec {
        AmbientSpec {
            positive_x: Some(c[0]),
            negative_x: Some(c[1]),
            positive_y: Some(c[2]),
            negative_y: Some(c[3]),
            positive_z: Some(c[4]),
            negative_z: Some(c[5]),
            ..Self::model("six_direction")
        }
    }

    /// `model = MODEL`, fitted to `environment` on build (any model but `cubemap`).
    pub fn fitted(model: &str, environment: impl Into<String>) -> AmbientSpec {
        AmbientSpec {
            environment: Some(environment.into()),
            ..Self::model(model)
        }
    }

    /// `model = "cubemap"`: the irradiance cube of `environment`, `resolution`² per face,
    /// filtered on the GPU.
    pub fn cubemap(environment: impl Into<String>, resolution: u32) -> AmbientSpec {
        AmbientSpec {
            environment: Some(environment.into()),
            resolution: Some(resolution as i64),
            ..Self::model("cubemap")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::file::parse_scene;

    /// The builder and the file give the same scene, and the same error for the same
    /// mistake (one implementation of the checks).
    #[test]
    fn builder_and_file_agree_on_scenes_and_errors() {
        let toml = r#"
            [output]
            width = 64
            height = 48
            [camera]
            projection = "perspective"
            position = [0.0, 1.0, 5.0]
            target = [0.0, 0.0, 0.0]
            fov_y_degrees = 50.0
            [[objects]]
            mesh = "sphere"
            segments = 12
            rings = 6
            translation = [0.5, 0.0, 0.0]
            [objects.material]
            diffuse = [0.5, 0.4, 0.3]
            specular = [0.2, 0.25, 0.3]
            shininess = 3.0
            emission = [0.05, 0.0, 0.1]
            ambient = [0.3, 0.2, 0.1]
            [[lights]]
            type = "spot"
            color = [1.0, 1.0, 1.0]
            position = [0.0, 3.0, 0.0]
            direction = [0.0, -1.0, 0.0]
            cone_inner = 10.0
            cone_outer = 20.0
            [ambient]
            model = "constant"
            color = [0.1, 0.2, 0.3]
        "#;
        let file = parse_scene(toml, Path::new("<code>"), Path::new("")).unwrap();
        let built = SceneBuilder::new()
            .size(64, 48)
            .camera(CameraDesc::perspective([0.0, 1.0, 5.0], [0.0; 3], 50.0))
            .object(
                ObjectDesc::sphere()
                    .segments(12)
                    .rings(6)
                    .translation([0.5, 0.0, 0.0])
                    .material(
                        MaterialDesc::new()
                            .diffuse([0.5, 0.4, 0.3])
                            .specular([0.2, 0.25, 0.3])
                            .shininess(3.0)
                            .emission([0.05, 0.0, 0.1])
                            .ambient([0.3, 0.2, 0.1]),
                    ),
            )
            .light(LightDesc::spot(
                [1.0; 3],
                [0.0, 3.0, 0.0],
                [0.0, -1.0, 0.0],
                10.0,
                20.0,
            ))
            .ambient(AmbientSpec::constant([0.1, 0.2, 0.3]))
            .build()
            .unwrap();
        assert_eq!((built.width, built.height), (file.width, file.height));
        assert_eq!(built.camera, file.camera);
        assert_eq!(built.lights, file.lights);
        assert_eq!(built.ambient, file.ambient);
        assert_eq!(built.objects.len(), 1);
        assert_eq!(built.objects[0].transform, file.objects[0].transform);
        assert_eq!(built.objects[0].material, file.objects[0].material);
        assert_eq!(built.objects[0].mesh.indices, file.objects[0].mesh.indices);

        let bad_toml = toml.replace("cone_outer = 20.0", "cone_outer = 5.0");
        let file_err = parse_scene(&bad_toml, Path::new("<code>"), Path::new("")).unwrap_err();
        let built_err = SceneBuilder::new()
            .size(64, 48)
            .camera(CameraDesc::perspective([0.0, 1.0, 5.0], [0.0; 3], 50.0))
            .light(LightDesc::spot(
                [1.0; 3],
                [0.0, 3.0, 0.0],
                [0.0, -1.0, 0.0],
                10.0,
                5.0,
            ))
            .build()
            .unwrap_err();
        assert_eq!(built_err, file_err);
        assert_eq!(built_err.field, "lights[0].cone_inner");

        let no_camera = SceneBuilder::new().named("my scene").build().unwrap_err();
        assert_eq!(no_camera.file, Path::new("my scene"));
        assert_eq!(no_camera.field, "camera");
    }

    /// Each `AmbientSpec` constructor gives the ambient of its `[ambient]` table.
    #[test]
    fn ambient_constructors_equal_their_toml_tables() {
        let camera = "[camera]\nprojection = \"perspective\"\nposition = [0.0, 1.0, 5.0]\ntarget = [0.0, 0.0, 0.0]\nfov_y_degrees = 50.0\n";
        let sh4 = [
            [0.5, 0.4, 0.3],
            [0.1, 0.0, -0.1],
            [0.2, 0.1, 0.0],
            [-0.05, 0.0, 0.05],
        ];
        let mut sh9 = sh4.to_vec();
        sh9.extend([[0.01, 0.02, 0.03]; 5]);
        let six = [
            [0.1, 0.0, 0.0],
            [0.2, 0.0, 0.0],
            [0.0, 0.3, 0.0],
            [0.0, 0.4, 0.0],
            [0.0, 0.0, 0.5],
            [0.0, 0.0, 0.6],
        ];
        let cases = [
            (AmbientSpec::none(), "model = \"none\"".to_string()),
            (
                AmbientSpec::hemispheric([0.6, 0.7, 0.8], [0.2, 0.1, 0.0])
                    .with_direction([0.0, 0.0, 1.0]),
                "model = \"hemispheric\"\nsky = [0.6, 0.7, 0.8]\nground = [0.2, 0.1, 0.0]\ndirection = [0.0, 0.0, 1.0]".into(),
            ),
            (
                AmbientSpec::sh(&sh4),
                format!("model = \"sh4\"\ncoefficients = {sh4:?}"),
            ),
            (
                AmbientSpec::sh(&sh9),
                format!("model = \"sh9\"\ncoefficients = {sh9:?}"),
            ),
            (
                AmbientSpec::six_direction(six),
                format!(
                    "model = \"six_direction\"\npositive_x = {:?}\nnegative_x = {:?}\npositive_y = {:?}\nnegative_y = {:?}\npositive_z = {:?}\nnegative_z = {:?}",
                    six[0], six[1], six[2], six[3], six[4], six[5]
                ),
            ),
        ];
        // A 4×2 equirect for the cubemap and fitted models, beside the "scene file".
        let dir = std::env::temp_dir().join(format!("ambit_builder_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let pixels: Vec<image::Rgb<f32>> = (0..8)
            .map(|k| image::Rgb([0.25 * k as f32, 1.0, 0.5]))
            .collect();
        let file = std::fs::File::create(dir.join("sky.hdr")).unwrap();
        image::codecs::hdr::HdrEncoder::new(file)
            .encode(&pixels, 4, 2)
            .unwrap();
        let cases = cases.into_iter().chain([
            (
                AmbientSpec::cubemap("sky.hdr", 8),
                "model = \"cubemap\"\nenvironment = \"sky.hdr\"\nresolution = 8".to_string(),
            ),
            (
                AmbientSpec::fitted("sh9", "sky.hdr"),
                "model = \"sh9\"\nenvironment = \"sky.hdr\"".to_string(),
            ),
        ]);
        for (spec, table) in cases {
            let text = format!("{camera}[ambient]\n{table}\n");
            let file = parse_scene(&text, Path::new("<code>"), &dir)
                .unwrap_or_else(|e| panic!("{text}: {e}"));
            let built = SceneBuilder::new()
                .base_dir(&dir)
                .camera(CameraDesc::perspective([0.0, 1.0, 5.0], [0.0; 3], 50.0))
                .ambient(spec)
                .build()
                .unwrap_or_else(|e| panic!("{table}: {e}"));
            assert_eq!(built.ambient, file.ambient, "{table}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
