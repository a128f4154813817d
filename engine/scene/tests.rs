//! Tests across the scene modules: the builder and the TOML parser make equal
//! [`SceneDesc`]s (and equal errors), parsing reads no file, and resolving reads them with
//! the errors of before.
#![forbid(unsafe_code)]

use std::path::Path;

use glam::Vec3;

use super::builder::{CameraDesc, LightDesc, MaterialDesc, ObjectDesc, SceneBuilder};
use super::{parse_scene, AmbientDesc, SceneDesc, SceneError};
use crate::lighting::AmbientKind;

/// The TOML parser's desc of `text`, named `<code>`, relative to `dir`.
fn parsed(text: &str, dir: &Path) -> Result<SceneDesc, SceneError> {
    parse_scene(text, Path::new("<code>"), dir)
}

/// The builder and the file give the same description (every field: sizes, camera,
/// objects with their mesh sources, transforms and materials, lights, ambient), and the
/// same error for the same mistake (one implementation of the checks).
#[test]
fn builder_and_file_give_equal_descs_and_errors() {
    let toml = r#"
        [output]
        width = 64
        height = 48
        background = [0.1, 0.0, 0.2]
        [camera]
        projection = "orthographic"
        position = [0.0, 1.0, 5.0]
        target = [0.0, 0.0, 0.0]
        up = [0.0, 0.0, -1.0]
        half_height = 2.5
        near = 0.5
        far = 20.0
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
        [[objects]]
        name = "box"
        mesh = "cube"
        rotation_degrees = [10.0, 20.0, 30.0]
        scale = [1.0, -2.0, 3.0]
        [[objects]]
        mesh = "plane"
        two_sided = false
        [[objects]]
        name = "imported"
        mesh = "models/not_there.glb"
        scale = 2.0
        [[lights]]
        type = "spot"
        color = [1.0, 1.0, 1.0]
        position = [0.0, 3.0, 0.0]
        direction = [0.0, -1.0, 0.0]
        cone_inner = 10.0
        cone_outer = 20.0
        [[lights]]
        type = "point"
        color = [2.0, 1.0, 0.5]
        position = [1.0, 2.0, 3.0]
        distance = 2.0
        decay = 1.0
        [[lights]]
        type = "directional"
        color = [0.5, 0.5, 0.5]
        direction = [0.0, 3.0, 4.0]
        [ambient]
        model = "constant"
        color = [0.1, 0.2, 0.3]
    "#;
    let dir = Path::new("some/dir");
    let file = parsed(toml, dir).unwrap();
    let built = SceneBuilder::new()
        .base_dir(dir)
        .size(64, 48)
        .background([0.1, 0.0, 0.2])
        .camera(
            CameraDesc::orthographic([0.0, 1.0, 5.0], [0.0; 3], 2.5)
                .up([0.0, 0.0, -1.0])
                .near(0.5)
                .far(20.0),
        )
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
        .object(
            ObjectDesc::cube()
                .name("box")
                .rotation_degrees([10.0, 20.0, 30.0])
                .scale_xyz([1.0, -2.0, 3.0]),
        )
        .object(ObjectDesc::plane().two_sided(false))
        .object(
            ObjectDesc::gltf("models/not_there.glb")
                .name("imported")
                .scale(2.0),
        )
        .light(LightDesc::spot(
            [1.0; 3],
            [0.0, 3.0, 0.0],
            [0.0, -1.0, 0.0],
            10.0,
            20.0,
        ))
        .light(
            LightDesc::point([2.0, 1.0, 0.5], [1.0, 2.0, 3.0])
                .distance(2.0)
                .decay(1.0),
        )
        .light(LightDesc::directional([0.5; 3], [0.0, 3.0, 4.0]))
        .ambient(AmbientDesc::constant([0.1, 0.2, 0.3]))
        .desc()
        .unwrap();
    assert_eq!(built, file);
    // Independent expectations for a few of the values both agree on.
    assert_eq!(built.base_dir, dir);
    assert_eq!(built.objects.len(), 4);
    assert_eq!(
        built.objects[3].mesh,
        crate::scene::MeshSource::Gltf("models/not_there.glb".into())
    );
    assert_eq!(built.objects[2].two_sided, Some(false));
    assert_eq!(
        built.lights[2],
        crate::scene::Light::Directional {
            color: Vec3::splat(0.5),
            direction: Vec3::new(0.0, 0.6, 0.8)
        }
    );

    let bad_toml = toml.replace("cone_outer = 20.0", "cone_outer = 5.0");
    let file_err = parsed(&bad_toml, dir).unwrap_err();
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
        .desc()
        .unwrap_err();
    assert_eq!(built_err, file_err);
    assert_eq!(built_err.field, "lights[0].cone_inner");

    let no_camera = SceneBuilder::new().named("my scene").desc().unwrap_err();
    assert_eq!(no_camera.file, Path::new("my scene"));
    assert_eq!(no_camera.field, "camera");
}

/// Each kind of `AmbientDesc` given to the builder makes the desc of its `[ambient]`
/// table; a bad value gives the table's message.
#[test]
fn ambient_descs_equal_their_toml_tables() {
    let camera = "[camera]\nprojection = \"perspective\"\nposition = [0.0, 1.0, 5.0]\ntarget = [0.0, 0.0, 0.0]\nfov_y_degrees = 50.0\n";
    let sh4 = [
        [0.5, 0.4, 0.3],
        [0.1, 0.0, -0.1],
        [0.2, 0.1, 0.0],
        [-0.05, 0.0, 0.05],
    ];
    let mut sh9 = [[0.01, 0.02, 0.03]; 9];
    sh9[..4].copy_from_slice(&sh4);
    let six = [
        [0.1, 0.0, 0.0],
        [0.2, 0.0, 0.0],
        [0.0, 0.3, 0.0],
        [0.0, 0.4, 0.0],
        [0.0, 0.0, 0.5],
        [0.0, 0.0, 0.6],
    ];
    let v = Vec3::from_array;
    let cases = [
        (AmbientDesc::None, "model = \"none\"".to_string()),
        (
            AmbientDesc::Hemispheric {
                sky: v([0.6, 0.7, 0.8]),
                ground: v([0.2, 0.1, 0.0]),
                direction: Vec3::Z,
            },
            "model = \"hemispheric\"\nsky = [0.6, 0.7, 0.8]\nground = [0.2, 0.1, 0.0]\ndirection = [0.0, 0.0, 1.0]".into(),
        ),
        (
            AmbientDesc::hemispheric([0.6, 0.7, 0.8], [0.2, 0.1, 0.0]),
            "model = \"hemispheric\"\nsky = [0.6, 0.7, 0.8]\nground = [0.2, 0.1, 0.0]".into(),
        ),
        (
            AmbientDesc::Sh4(sh4.map(v)),
            format!("model = \"sh4\"\ncoefficients = {sh4:?}"),
        ),
        (
            AmbientDesc::Sh9(sh9.map(v)),
            format!("model = \"sh9\"\ncoefficients = {sh9:?}"),
        ),
        (
            AmbientDesc::SixDirection(six.map(v)),
            format!(
                "model = \"six_direction\"\npositive_x = {:?}\nnegative_x = {:?}\npositive_y = {:?}\nnegative_y = {:?}\npositive_z = {:?}\nnegative_z = {:?}",
                six[0], six[1], six[2], six[3], six[4], six[5]
            ),
        ),
        (
            AmbientDesc::lecture_six_direction(),
            "model = \"six_direction\"\npreset = \"lecture\"".into(),
        ),
        (
            AmbientDesc::Cubemap {
                environment: "sky.hdr".into(),
                resolution: 8,
            },
            "model = \"cubemap\"\nenvironment = \"sky.hdr\"\nresolution = 8".into(),
        ),
        (
            AmbientDesc::cubemap("sky.hdr"),
            "model = \"cubemap\"\nenvironment = \"sky.hdr\"".into(),
        ),
        (
            AmbientDesc::fitted(AmbientKind::Sh9, "env/sky.hdr"),
            "model = \"sh9\"\nenvironment = \"env/sky.hdr\"".into(),
        ),
        (
            AmbientDesc::auto("sky.hdr"),
            "model = \"auto\"\nenvironment = \"sky.hdr\"".into(),
        ),
        (
            AmbientDesc::Auto {
                environment: "sky.hdr".into(),
                max_error: 0.125,
                costs: Some("study.json".into()),
            },
            "model = \"auto\"\nenvironment = \"sky.hdr\"\nmax_error = 0.125\ncosts = \"study.json\"".into(),
        ),
    ];
    for (ambient, table) in cases {
        let text = format!("{camera}[ambient]\n{table}\n");
        let file = parsed(&text, Path::new("")).unwrap_or_else(|e| panic!("{text}: {e}"));
        let built = SceneBuilder::new()
            .camera(CameraDesc::perspective([0.0, 1.0, 5.0], [0.0; 3], 50.0))
            .ambient(ambient.clone())
            .desc()
            .unwrap_or_else(|e| panic!("{table}: {e}"));
        assert_eq!(built.ambient, file.ambient, "{table}");
        assert_eq!(built.ambient, ambient, "{table}: the desc as given");
    }

    // The builder's values are checked as the table's: same field, same message.
    let bad = [
        (
            AmbientDesc::constant([0.1, -1.0, 0.0]),
            "model = \"constant\"\ncolor = [0.1, -1.0, 0.0]",
            "ambient.color[1]: must be >= 0 (got -1)",
        ),
        (
            AmbientDesc::Cubemap {
                environment: "sky.hdr".into(),
                resolution: 300,
            },
            "model = \"cubemap\"\nenvironment = \"sky.hdr\"\nresolution = 300",
            "ambient.resolution: must be in 1..=256 (got 300)",
        ),
        (
            AmbientDesc::fitted(AmbientKind::None, "sky.hdr"),
            "model = \"none\"\nenvironment = \"sky.hdr\"",
            "ambient.environment: not used by the \"none\" ambient model",
        ),
        (
            AmbientDesc::Auto {
                environment: "sky.hdr".into(),
                max_error: f64::NAN,
                costs: None,
            },
            "model = \"auto\"\nenvironment = \"sky.hdr\"\nmax_error = nan",
            "ambient.max_error: must be a positive number (got NaN)",
        ),
    ];
    for (ambient, table, message) in bad {
        let text = format!("{camera}[ambient]\n{table}\n");
        let file = parsed(&text, Path::new("")).unwrap_err();
        let built = SceneBuilder::new()
            .camera(CameraDesc::perspective([0.0, 1.0, 5.0], [0.0; 3], 50.0))
            .ambient(ambient)
            .desc()
            .unwrap_err();
        assert_eq!(built, file, "{table}");
        assert_eq!(built.to_string(), format!("<code>: {message}"));
    }
}

/// A camera for the scenes below.
const CAMERA: &str = "[camera]\nprojection = \"perspective\"\nposition = [0.0, 1.0, 5.0]\ntarget = [0.0, 0.0, 0.0]\nfov_y_degrees = 50.0\n";

/// A fresh folder under the system temp dir, removed when the test ends.
fn temp_dir(name: &str) -> crate::testdata::Scratch {
    crate::testdata::Scratch::new(&format!("scene-{name}"))
}

/// Parsing reads nothing but the text: a scene whose glTF file, environment and cost table do
/// not exist parses (into a folder that does not exist either); resolving it fails naming the
/// scene file and the field that names the missing file, as loading always did.
#[test]
fn parsing_reads_no_file_and_resolving_names_the_missing_one() {
    let dir = Path::new("/nonexistent-ambit-dir");
    let file = Path::new("scenes/a.toml");
    let resolve_err = |text: &str| {
        let desc = parse_scene(text, file, dir).unwrap_or_else(|e| panic!("{text}: {e}"));
        desc.resolve().map(|_| ()).unwrap_err()
    };

    // No [camera]: a glTF object may still supply one, so the desc has none.
    let gltf = "[[objects]]\nmesh = \"models/x.gltf\"\n";
    let desc = parse_scene(gltf, file, dir).unwrap();
    assert_eq!(desc.camera, None);
    let e = resolve_err(gltf);
    assert_eq!(e.file, file);
    assert_eq!(e.field, "objects[0].mesh");
    assert_eq!(
        e.reason,
        "/nonexistent-ambit-dir/models/x.gltf: file not found"
    );

    let cases = [
        (
            "model = \"sh9\"\nenvironment = \"sky.hdr\"",
            "ambient.environment",
        ),
        (
            "model = \"cubemap\"\nenvironment = \"sky.hdr\"",
            "ambient.environment",
        ),
        (
            "model = \"auto\"\nenvironment = \"sky.hdr\"",
            "ambient.environment",
        ),
        (
            "model = \"auto\"\nenvironment = \"sky.hdr\"\ncosts = \"study.json\"",
            "ambient.costs",
        ),
    ];
    for (table, field) in cases {
        let text = format!("{CAMERA}[ambient]\n{table}\n");
        let e = resolve_err(&text);
        assert_eq!((e.file.as_path(), e.field.as_str()), (file, field), "{e}");
        let missing = if field == "ambient.costs" {
            "/nonexistent-ambit-dir/study.json"
        } else {
            "/nonexistent-ambit-dir/sky.hdr: cannot read environment"
        };
        assert!(e.reason.starts_with(missing), "{table}: {e}");
        assert!(!e.to_string().contains('\n'));
    }
}

/// Resolving builds each distinct built-in shape once and loads each glTF file once: the
/// objects share their meshes; a glTF's objects are placed by each scene object.
#[test]
fn resolving_shares_built_in_meshes_and_loads_each_gltf_once() {
    let dir = temp_dir("resolve_share");
    // One triangle: positions then u16 indices (padded to 4 bytes), in tri.bin.
    let positions = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let mut bin: Vec<u8> = positions
        .iter()
        .flatten()
        .flat_map(|f| f.to_le_bytes())
        .collect();
    bin.extend([0u16, 1, 2].iter().flat_map(|i| i.to_le_bytes()));
    bin.extend([0, 0]);
    std::fs::write(dir.join("tri.bin"), &bin).unwrap();
    let gltf = r#"{
  "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
  "nodes": [{"mesh": 0, "name": "n"}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
  "buffers": [{"byteLength": 44, "uri": "tri.bin"}],
  "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36},
                  {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
  "accessors": [
    {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
    {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]
}"#;
    std::fs::write(dir.join("tri.gltf"), gltf).unwrap();
    let text = format!(
        "{CAMERA}\
         [[objects]]\nmesh = \"sphere\"\n\
         [[objects]]\nmesh = \"sphere\"\ntranslation = [2.0, 0.0, 0.0]\n\
         [[objects]]\nmesh = \"sphere\"\nsegments = 8\n\
         [[objects]]\nname = \"a\"\nmesh = \"tri.gltf\"\n\
         [[objects]]\nname = \"b\"\nmesh = \"tri.gltf\"\ntranslation = [0.0, 0.0, 3.0]\n"
    );
    let scene = parse_scene(&text, Path::new("s.toml"), &dir)
        .unwrap()
        .resolve()
        .unwrap_or_else(|e| panic!("{e}"));
    drop(dir);
    let o = &scene.objects;
    assert_eq!(o.len(), 5);
    assert!(std::sync::Arc::ptr_eq(&o[0].mesh, &o[1].mesh));
    assert!(!std::sync::Arc::ptr_eq(&o[0].mesh, &o[2].mesh));
    assert_eq!(o[2].mesh.triangle_count(), 8 * (2 * 32 - 2));
    assert!(std::sync::Arc::ptr_eq(&o[3].mesh, &o[4].mesh));
    // Named after the scene object, then the glTF node (and its primitive).
    assert!(o[3].name.starts_with("a/n"), "{}", o[3].name);
    assert_eq!(o[3].name.strip_prefix("a/"), o[4].name.strip_prefix("b/"));
    assert_eq!(o[3].mesh.triangle_count(), 1);
    assert_eq!(
        o[4].transform.transform_point3(Vec3::X),
        Vec3::new(1.0, 0.0, 3.0)
    );
}
