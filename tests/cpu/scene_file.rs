//! Scene files: a valid scene parses to the expected numbers, the shipped samples load,
//! `default.toml` equals `default_scene()`, and each kind of bad input gives an error whose
//! field path and reason are checked.

use std::path::{Path, PathBuf};

use ambit::lighting::AmbientModel;
use ambit::scene::{default_scene, load_scene, parse_scene};
use ambit::scene::{Ambient, Light, Projection, Scene, SceneError, MAX_LIGHTS};
use glam::Vec3;

const FILE: &str = "scenes/a.toml";

const CAMERA: &str = r#"
[camera]
projection = "perspective"
position = [0.0, 1.0, 5.0]
target = [0.0, 0.0, 0.0]
fov_y_degrees = 45.0
"#;

fn samples_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/scenes")
}

fn parse(text: &str) -> Result<Scene, SceneError> {
    parse_scene(text, Path::new(FILE), &std::env::temp_dir()).and_then(|d| d.resolve())
}

fn parse_err(text: &str) -> SceneError {
    match parse(text) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e,
    }
}

fn close(a: Vec3, b: Vec3) -> bool {
    a.abs_diff_eq(b, 1e-5)
}

/// A fresh folder under the system temp dir for files a test writes.
fn temp_dir(name: &str) -> ambit::testdata::Scratch {
    ambit::testdata::Scratch::new(&format!("scene-file-{name}"))
}

#[test]
fn valid_scene_parses_to_expected_values() {
    let text = format!(
        r#"
[output]
width = 320
height = 200
background = [0.1, 0.2, 0.3]
{CAMERA}
[[objects]]
name = "box"
mesh = "cube"
translation = [1.0, 2.0, 3.0]
rotation_degrees = [0.0, 90.0, 0.0]
scale = [2.0, 1.0, 1.0]
[objects.material]
diffuse = [0.8, 0.2, 0.2]
specular = [0.5, 0.5, 0.5]
shininess = 32.0

[[objects]]
mesh = "sphere"
segments = 8
rings = 4
scale = 0.5
[objects.material]
diffuse = [0.1, 0.2, 0.3]
ambient = [0.4, 0.5, 0.6]

[[lights]]
type = "directional"
color = [1.0, 1.0, 1.0]
direction = [0.0, 3.0, 4.0]

[[lights]]
type = "spot"
color = [2.0, 2.0, 2.0]
position = [0.0, 3.0, 0.0]
direction = [0.0, -2.0, 0.0]
cone_inner = 20.0
cone_outer = 30.0

[[lights]]
type = "point"
color = [0.5, 0.5, 0.5]
position = [1.0, 1.0, 1.0]

[ambient]
model = "hemispheric"
sky = [0.3, 0.4, 0.6]
ground = [0.2, 0.15, 0.1]
direction = [0.0, 0.0, 2.0]
"#
    );
    let s = parse(&text).expect("valid scene");
    assert_eq!((s.width, s.height), (320, 200));
    assert_eq!(s.background, Vec3::new(0.1, 0.2, 0.3));
    assert_eq!(
        s.camera.projection,
        Projection::Perspective {
            fov_y: 45f32.to_radians()
        }
    );
    assert_eq!(
        (s.camera.near, s.camera.far, s.camera.up),
        (0.1, 100.0, Vec3::Y)
    );

    // T·R·S with R = Rz·Ry·Rx: (1,0,0) → S (2,0,0) → Ry(90°) (0,0,−2) → T (1,2,1).
    let m = s.objects[0].transform;
    assert!(close(m.transform_point3(Vec3::X), Vec3::new(1.0, 2.0, 1.0)));
    assert!(close(m.transform_point3(Vec3::Y), Vec3::new(1.0, 3.0, 3.0)));
    assert!(close(m.transform_point3(Vec3::Z), Vec3::new(2.0, 2.0, 3.0)));
    assert_eq!(s.objects[0].name, "box");
    assert_eq!(
        s.objects[0].material.ambient_color(),
        Vec3::new(0.8, 0.2, 0.2)
    );
    assert_eq!(s.objects[0].material.shininess, 32.0);
    assert_eq!(s.objects[0].mesh.positions.len(), 24);

    let ball = &s.objects[1];
    assert_eq!(ball.mesh.triangle_count(), 8 * (2 * 4 - 2));
    assert!(close(
        ball.transform.transform_point3(Vec3::X),
        Vec3::new(0.5, 0.0, 0.0)
    ));
    assert_eq!(ball.material.ambient_color(), Vec3::new(0.4, 0.5, 0.6));
    assert_eq!(ball.material.specular, Vec3::ZERO);

    assert_eq!(s.lights.len(), 3);
    match s.lights[0] {
        Light::Directional { direction, .. } => {
            assert!(close(direction, Vec3::new(0.0, 0.6, 0.8)))
        }
        other => panic!("{other:?}"),
    }
    match s.lights[1] {
        Light::Spot {
            direction,
            cos_inner,
            cos_outer,
            distance,
            decay,
            ..
        } => {
            assert!(close(direction, Vec3::NEG_Y));
            assert!((cos_inner - 0.939_692_6).abs() < 1e-6, "{cos_inner}");
            assert!((cos_outer - 0.866_025_4).abs() < 1e-6, "{cos_outer}");
            assert_eq!((distance, decay), (1.0, 2.0));
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(
        s.lights[2],
        Light::Point {
            color: Vec3::splat(0.5),
            position: Vec3::ONE,
            distance: 1.0,
            decay: 2.0
        }
    );
    match &s.ambient {
        Ambient::Model(AmbientModel::Hemispheric { direction, sky, .. }) => {
            assert_eq!(*direction, Vec3::Z);
            assert_eq!(*sky, Vec3::new(0.3, 0.4, 0.6));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn defaults_apply_when_sections_are_omitted() {
    let s = parse(CAMERA).expect("camera only");
    assert_eq!((s.width, s.height, s.background), (1280, 720, Vec3::ZERO));
    assert!(s.objects.is_empty() && s.lights.is_empty());
    assert_eq!(s.ambient, Ambient::Model(AmbientModel::None));
    let o = parse(&format!("{CAMERA}\n[[objects]]\nmesh = \"plane\"\n")).expect("plane");
    assert_eq!(o.objects[0].material, ambit::scene::Material::default());
    assert_eq!(o.objects[0].name, "plane");
}

#[test]
fn default_toml_equals_default_scene() {
    let file = load_scene(&samples_dir().join("default.toml")).expect("default.toml loads");
    let builtin = default_scene();
    assert_eq!((file.width, file.height), (builtin.width, builtin.height));
    assert_eq!(file.camera, builtin.camera);
    assert_eq!(file.lights, builtin.lights);
    assert_eq!(file.ambient, builtin.ambient);
    assert_eq!(file.background, builtin.background);
    assert_eq!(file.objects.len(), builtin.objects.len());
    for (a, b) in file.objects.iter().zip(&builtin.objects) {
        assert_eq!(a.name, b.name);
        assert_eq!(*a.mesh, *b.mesh, "mesh of {}", a.name);
        assert_eq!(a.transform, b.transform, "transform of {}", a.name);
        assert_eq!(a.material, b.material, "material of {}", a.name);
    }
    // The brief: three spheres on a plane scaled 6, one glossy, one emissive.
    assert_eq!(builtin.objects.len(), 4);
    assert!(builtin
        .objects
        .iter()
        .any(|o| o.material.shininess >= 32.0 && o.material.specular.min_element() > 0.5));
    assert!(builtin
        .objects
        .iter()
        .any(|o| o.material.emission.max_element() > 0.0));
}

#[test]
fn every_sample_scene_loads() {
    let mut n = 0;
    for entry in std::fs::read_dir(samples_dir()).expect("samples/scenes") {
        let path = entry.expect("dir entry").path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let needs_data = std::fs::read_to_string(&path)
            .expect("read sample")
            .contains("shared/data");
        if needs_data && ambit::testdata::dir().is_none() {
            continue;
        }
        let s = load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
        assert!(!s.objects.is_empty(), "{}", path.display());
        n += 1;
    }
    assert!(n >= 4, "only {n} sample scenes loaded");
}

#[test]
fn sh_and_six_direction_ambients_parse_in_lecture_order() {
    let coeffs: Vec<String> = (0..9).map(|k| format!("[{k}.0, 0.5, -1.0]")).collect();
    let sh9 = parse(&format!(
        "{CAMERA}\n[ambient]\nmodel = \"sh9\"\ncoefficients = [{}]\n",
        coeffs.join(", ")
    ))
    .expect("sh9");
    match sh9.ambient {
        Ambient::Model(AmbientModel::Sh9(c)) => {
            for (k, v) in c.iter().enumerate() {
                assert_eq!(*v, Vec3::new(k as f32, 0.5, -1.0));
            }
        }
        other => panic!("{other:?}"),
    }
    let preset = parse(&format!(
        "{CAMERA}\n[ambient]\nmodel = \"six_direction\"\npreset = \"lecture\"\n"
    ))
    .expect("preset");
    // The lecture's shader constants cxp, cxn, cyp, cyn, czp, czn (conventions.md), typed
    // here independently of the engine's table.
    let lecture = [
        [1.0, 0.5, 0.5],
        [0.9, 0.6, 0.4],
        [0.3, 1.0, 1.0],
        [0.5, 0.5, 0.5],
        [0.8, 0.2, 0.4],
        [0.3, 0.6, 0.7],
    ]
    .map(Vec3::from_array);
    assert_eq!(
        preset.ambient,
        Ambient::Model(AmbientModel::SixDirection(lecture))
    );
    // l_A at +y is c+y exactly; at (1, 1, 0)/√2 half of c+x plus half of c+y.
    let model = AmbientModel::SixDirection(lecture);
    assert_eq!(model.eval(Vec3::Y), Vec3::new(0.3, 1.0, 1.0));
    let diag = model.eval(Vec3::new(1.0, 1.0, 0.0).normalize());
    assert!(
        (diag - Vec3::new(0.65, 0.75, 0.75)).abs().max_element() < 1e-6,
        "{diag}"
    );
    let keys = ambit::lighting::SIX_DIRECTION_KEYS;
    let six: String = keys
        .iter()
        .enumerate()
        .map(|(k, name)| format!("{name} = [{k}.0, 0.0, 0.0]\n"))
        .collect();
    let explicit = parse(&format!(
        "{CAMERA}\n[ambient]\nmodel = \"six_direction\"\n{six}"
    ))
    .expect("six");
    match explicit.ambient {
        Ambient::Model(AmbientModel::SixDirection(c)) => {
            assert_eq!(c[3], Vec3::new(3.0, 0.0, 0.0));
        }
        other => panic!("{other:?}"),
    }
    let constant = parse(&format!(
        "{CAMERA}\n[ambient]\nmodel = \"constant\"\ncolor = [0.1, 0.2, 0.3]\n"
    ))
    .expect("constant");
    assert_eq!(
        constant.ambient,
        Ambient::Model(AmbientModel::Constant {
            color: Vec3::new(0.1, 0.2, 0.3)
        })
    );
}

/// One bad input: the text appended to a valid camera (or replacing it), the expected field
/// path and a fragment of the reason.
struct Case {
    name: &'static str,
    text: String,
    field: &'static str,
    reason: &'static str,
}

fn case(name: &'static str, body: &str, field: &'static str, reason: &'static str) -> Case {
    Case {
        name,
        text: format!("{CAMERA}\n{body}"),
        field,
        reason,
    }
}

fn camera_case(name: &'static str, extra: &str, field: &'static str, reason: &'static str) -> Case {
    Case {
        name,
        text: format!("{CAMERA}{extra}\n"),
        field,
        reason,
    }
}

#[test]
fn bad_inputs_name_the_field_and_reason() {
    let light = |extra: &str| {
        format!("[[lights]]\ntype = \"spot\"\ncolor = [1.0, 1.0, 1.0]\nposition = [0.0, 3.0, 0.0]\ndirection = [0.0, -1.0, 0.0]\n{extra}")
    };
    let cases = vec![
        case("unknown field", "[output]\nwidht = 3\n", "output.widht", "unknown field `widht`"),
        case("unknown top-level field", "[outptu]\nwidth = 3\n", "outptu", "unknown field"),
        case("wrong type", "[output]\nwidth = \"big\"\n", "output.width", "invalid type"),
        case("wrong array length", "[output]\nbackground = [0.0, 0.0]\n", "output.background", "invalid length 2"),
        case("negative size", "[output]\nwidth = -5\n", "output.width", "must be between 1 and 16384 pixels (got -5)"),
        case("zero size", "[output]\nheight = 0\n", "output.height", "(got 0)"),
        case("size too large", "[output]\nwidth = 20000\n", "output.width", "(got 20000)"),
        case("NaN", "[[lights]]\ntype = \"point\"\ncolor = [1.0, 1.0, 1.0]\nposition = [0.0, nan, 0.0]\n", "lights[0].position[1]", "finite"),
        case("Inf", "[[lights]]\ntype = \"point\"\ncolor = [1.0, 1.0, inf]\nposition = [0.0, 1.0, 0.0]\n", "lights[0].color[2]", "finite"),
        case("negative colour", "[[lights]]\ntype = \"directional\"\ncolor = [1.0, -1.0, 1.0]\ndirection = [0.0, 1.0, 0.0]\n", "lights[0].color[1]", ">= 0"),
        case("zero-length direction", "[[lights]]\ntype = \"directional\"\ncolor = [1.0, 1.0, 1.0]\ndirection = [0.0, 0.0, 0.0]\n", "lights[0].direction", "nonzero"),
        case("c_in < c_out", &light("cone_inner = 30.0\ncone_outer = 20.0\n"), "lights[0].cone_inner", "cone_outer = 20"),
        case("c_in = c_out", &light("cone_inner = 25.0\ncone_outer = 25.0\n"), "lights[0].cone_inner", "c_in > c_out"),
        case("cone over 90", &light("cone_inner = 25.0\ncone_outer = 95.0\n"), "lights[0].cone_outer", "(0, 90)"),
        case("unknown light type", "[[lights]]\ntype = \"area\"\ncolor = [1.0, 1.0, 1.0]\n", "lights[0].type", "unknown light type \"area\" (expected directional, point or spot)"),
        case("cone on a point light", "[[lights]]\ntype = \"point\"\ncolor = [1.0, 1.0, 1.0]\nposition = [0.0, 1.0, 0.0]\ncone_inner = 3.0\n", "lights[0].cone_inner", "not used by a point light"),
        case("missing position", "[[lights]]\ntype = \"point\"\ncolor = [1.0, 1.0, 1.0]\n", "lights[0].position", "missing"),
        case("negative decay", "[[lights]]\ntype = \"point\"\ncolor = [1.0, 1.0, 1.0]\nposition = [0.0, 1.0, 0.0]\ndecay = -1.0\n", "lights[0].decay", ">= 0"),
        case("shininess", "[[objects]]\nmesh = \"cube\"\n[[objects]]\nmesh = \"cube\"\n[objects.material]\nshininess = -3\n", "objects[1].material.shininess", "must be >= 0 (got -3)"),
        case("zero scale", "[[objects]]\nmesh = \"cube\"\nscale = [1.0, 0.0, 1.0]\n", "objects[0].scale", "nonzero"),
        case("scale of wrong type", "[[objects]]\nmesh = \"cube\"\nscale = \"big\"\n", "objects[0].scale", "a number or an array of 3 numbers"),
        case("segments on a cube", "[[objects]]\nmesh = \"cube\"\nsegments = 8\n", "objects[0].segments", "not used"),
        case("too few segments", "[[objects]]\nmesh = \"sphere\"\nsegments = 2\n", "objects[0].segments", "between 3 and"),
        case("unknown mesh", "[[objects]]\nmesh = \"teapot\"\n", "objects[0].mesh", "unknown mesh \"teapot\""),
        case("missing glTF file", "[[objects]]\nmesh = \"models/x.gltf\"\n", "objects[0].mesh", "x.gltf: file not found"),
        case("sky with constant", "[ambient]\nmodel = \"constant\"\ncolor = [0.1, 0.1, 0.1]\nsky = [0.1, 0.1, 0.1]\n", "ambient.sky", "not used by the \"constant\" ambient model"),
        case("unknown ambient", "[ambient]\nmodel = \"sh12\"\n", "ambient.model", "unknown ambient model \"sh12\""),
        case("sh4 count", "[ambient]\nmodel = \"sh4\"\ncoefficients = [[1.0, 1.0, 1.0]]\n", "ambient.coefficients", "needs 4 RGB triples"),
        case("six_direction incomplete", "[ambient]\nmodel = \"six_direction\"\npositive_x = [1.0, 1.0, 1.0]\n", "ambient.negative_x", "missing"),
        case("cubemap", "[ambient]\nmodel = \"cubemap\"\n", "ambient.environment", "needs an environment image to filter"),
        case("environment", "[ambient]\nmodel = \"sh9\"\nenvironment = \"probe.hdr\"\n", "ambient.environment", "probe.hdr: cannot read environment"),
        case("resolution on sh9", "[ambient]\nmodel = \"sh9\"\nenvironment = \"probe.hdr\"\nresolution = 8\n", "ambient.resolution", "not used by"),
        camera_case("half_height with perspective", "half_height = 2.0", "camera.half_height", "not used by a perspective camera"),
        Case { name: "fov 180", text: CAMERA.replace("45.0", "180.0"), field: "camera.fov_y_degrees", reason: "between 0 and 180" },
        camera_case("far <= near", "near = 5.0\nfar = 5.0", "camera.far", "must be > near (got far = 5, near = 5)"),
        camera_case("near 0", "near = 0.0", "camera.near", "must be > 0"),
        Case { name: "missing camera", text: "[[objects]]\nmesh = \"cube\"\n".into(), field: "camera", reason: "missing [camera]" },
        Case { name: "up parallel", text: CAMERA.replace("target = [0.0, 0.0, 0.0]", "target = [0.0, 5.0, 5.0]"), field: "camera.up", reason: "parallel" },
        Case { name: "fov 0", text: CAMERA.replace("45.0", "0.0"), field: "camera.fov_y_degrees", reason: "(got 0)" },
        Case { name: "unknown projection", text: CAMERA.replace("\"perspective\"", "\"fisheye\""), field: "camera.projection", reason: "unknown projection \"fisheye\"" },
    ];
    let mut failures = Vec::new();
    for c in &cases {
        match parse(&c.text) {
            Ok(_) => failures.push(format!("{}: parsed without error", c.name)),
            Err(e) => {
                eprintln!("{:>28}: {e}", c.name);
                let ok = e.file == Path::new(FILE)
                    && e.field == c.field
                    && e.reason.contains(c.reason)
                    && !e.to_string().contains('\n');
                if !ok {
                    failures.push(format!("{}: got field {:?}, error `{e}`", c.name, e.field));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn error_display_is_one_line_naming_file_field_and_reason() {
    let e = parse_err(&format!(
        "{CAMERA}\n[[objects]]\nmesh = \"cube\"\n[[objects]]\nmesh = \"cube\"\n[objects.material]\nshininess = -3\n"
    ));
    assert_eq!(
        e.to_string(),
        "scenes/a.toml: objects[1].material.shininess: must be >= 0 (got -3)"
    );
}

#[test]
fn toml_syntax_errors_have_line_and_column() {
    let e = parse_err("[output]\nwidth = 640\nheight = = 3\n");
    assert_eq!(e.field, "");
    assert!(e.reason.starts_with("TOML syntax: "), "{e}");
    let (line, col) = e.position.expect("position");
    assert_eq!(line, 3, "{e}");
    assert!((8..=10).contains(&col), "{e}");
    assert!(
        e.to_string()
            .starts_with(&format!("scenes/a.toml:3:{col}: TOML syntax: ")),
        "{e}"
    );
}

#[test]
fn missing_scene_file_is_reported() {
    let e = load_scene(Path::new("no/such/scene.toml")).expect_err("missing");
    assert_eq!(e.to_string(), "no/such/scene.toml: file not found");
}

#[test]
fn broken_gltf_is_reported_through_the_scene_file() {
    let dir = temp_dir("broken_gltf");
    std::fs::write(dir.join("bad.gltf"), "{ \"asset\": { \"version\": ").expect("write");
    let text = format!("{CAMERA}\n[[objects]]\nmesh = \"bad.gltf\"\n");
    let e = parse_scene(&text, Path::new(FILE), &dir)
        .and_then(|d| d.resolve())
        .expect_err("broken glTF");
    assert_eq!(e.field, "objects[0].mesh");
    assert!(
        e.reason.contains("bad.gltf") && e.reason.contains("invalid JSON"),
        "{e}"
    );
    assert!(!e.to_string().contains('\n'));
}

#[test]
fn gltf_objects_are_placed_by_the_scene_object_transform() {
    let Some(data) = ambit::testdata::dir() else {
        return;
    };
    let text = format!(
        "{CAMERA}\n[[objects]]\nname = \"b\"\nmesh = \"assimp-gltf2-tests/BoxTextured-glTF/BoxTextured.gltf\"\ntranslation = [10.0, 0.0, 0.0]\nscale = 2.0\n"
    );
    let s = parse_scene(&text, Path::new(FILE), &data)
        .and_then(|d| d.resolve())
        .expect("box scene");
    assert_eq!(s.objects.len(), 1);
    let o = &s.objects[0];
    assert!(o.name.starts_with("b/"), "{}", o.name);
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for p in &o.mesh.positions {
        let w = o.transform.transform_point3(*p);
        lo = lo.min(w);
        hi = hi.max(w);
    }
    assert!(
        close(lo, Vec3::new(9.0, -1.0, -1.0)) && close(hi, Vec3::new(11.0, 1.0, 1.0)),
        "{lo} {hi}"
    );
    // BoxTextured: metallicFactor 0, base colour 1, roughness 1 (default).
    assert_eq!(o.material.diffuse, Vec3::ONE);
    assert!(close(o.material.specular, Vec3::splat(0.04)));
    assert_eq!(o.material.shininess, 1.0);
}

#[test]
fn gltf_camera_is_used_when_the_scene_has_none() {
    let Some(data) = ambit::testdata::dir() else {
        return;
    };
    let text = "[[objects]]\nmesh = \"assimp-gltf2-tests/cameras/Cameras.gltf\"\ntranslation = [0.0, 1.0, 0.0]\n";
    let s = parse_scene(text, Path::new(FILE), &data)
        .and_then(|d| d.resolve())
        .expect("camera from glTF");
    assert_eq!(s.camera.position, Vec3::new(0.5, 1.5, 3.0));
    assert!(close(s.camera.forward(), Vec3::NEG_Z));
    assert_eq!(s.camera.projection, Projection::Perspective { fov_y: 0.7 });
    assert!(close(s.camera.up, Vec3::Y), "{}", s.camera.up);
    // The object's rotation (90° about z, then its translation) turns the camera's position
    // (0.5, 0.5, 3) → (−0.5, 0.5, 3) + (0, 1, 0), its view and its up vector.
    let turned = format!("{text}rotation_degrees = [0.0, 0.0, 90.0]\n");
    let s = parse_scene(&turned, Path::new(FILE), &data)
        .and_then(|d| d.resolve())
        .expect("turned camera from glTF");
    assert!(
        close(s.camera.position, Vec3::new(-0.5, 1.5, 3.0)),
        "{}",
        s.camera.position
    );
    assert!(
        close(s.camera.forward(), Vec3::NEG_Z),
        "{}",
        s.camera.forward()
    );
    assert!(close(s.camera.up, Vec3::NEG_X), "{}", s.camera.up);
    // An explicit [camera] wins.
    let s = parse_scene(&format!("{CAMERA}{text}"), Path::new(FILE), &data)
        .and_then(|d| d.resolve())
        .expect("explicit");
    assert_eq!(s.camera.position, Vec3::new(0.0, 1.0, 5.0));
}

#[test]
fn a_scene_holds_exactly_max_lights_and_no_more() {
    let light = "[[lights]]\ntype = \"directional\"\ncolor = [1.0, 1.0, 1.0]\ndirection = [0.0, 1.0, 0.0]\n";
    let scene = |n: usize| format!("{CAMERA}\n{}", light.repeat(n));
    assert_eq!(parse(&scene(MAX_LIGHTS)).unwrap().lights.len(), MAX_LIGHTS);
    let e = parse_err(&scene(MAX_LIGHTS + 1));
    assert_eq!(
        e.to_string(),
        format!(
            "scenes/a.toml: lights: at most {MAX_LIGHTS} lights are supported (got {}, glTF lights included)",
            MAX_LIGHTS + 1
        )
    );
}

/// Every sample scene works from a bare clone: every file it names (meshes, environments,
/// cost tables) lies inside the repository, and it loads (the environments fitted, the glTF
/// imported) without the shared data. The real-data versions live in tests/regress/scenes/.
#[test]
fn samples_need_nothing_outside_the_repository() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"))
        .canonicalize()
        .unwrap();
    let mut n = 0;
    for entry in std::fs::read_dir(samples_dir()).expect("samples/scenes") {
        let path = entry.expect("dir entry").path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let desc = ambit::scene::read_scene(&path).unwrap_or_else(|e| panic!("{e}"));
        let mut files = Vec::new();
        for o in &desc.objects {
            if let ambit::scene::MeshSource::Gltf(p) = &o.mesh {
                files.push(desc.base_dir.join(p));
            }
        }
        match &desc.ambient {
            ambit::scene::AmbientDesc::Cubemap { environment, .. }
            | ambit::scene::AmbientDesc::Fitted { environment, .. } => {
                files.push(desc.base_dir.join(environment))
            }
            ambit::scene::AmbientDesc::Auto {
                environment, costs, ..
            } => {
                files.push(desc.base_dir.join(environment));
                files.extend(costs.iter().map(|c| desc.base_dir.join(c)));
            }
            _ => {}
        }
        for f in &files {
            let c = f
                .canonicalize()
                .unwrap_or_else(|e| panic!("{}: {}: {e}", path.display(), f.display()));
            assert!(
                c.starts_with(&repo),
                "{} reads {}",
                path.display(),
                c.display()
            );
        }
        let scene = desc.resolve().unwrap_or_else(|e| panic!("{e}"));
        assert!(!scene.objects.is_empty());
        n += 1;
    }
    assert!(n >= 10, "{n} samples");
}
