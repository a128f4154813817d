//! glTF import: real models (BoxTextured in three packagings, Cameras, the Asset Generator's
//! primitive modes), hand-written assets for exact checks (flat normals, KHR_lights_punctual,
//! cameras, bad data), and the broken-input corpora (never a panic, every error names the
//! file).

use crate::common;

use std::f32::consts::PI;
use std::path::{Path, PathBuf};

use ambit::scene::gltf_import::{load_gltf, GltfScene};
use ambit::scene::{Light, Mesh, Projection, SceneError};
use ambit::testdata::{Scratch, ScratchPath};
use glam::Vec3;

fn close(a: Vec3, b: Vec3) -> bool {
    a.abs_diff_eq(b, 1e-5)
}

fn temp_dir(name: &str) -> Scratch {
    Scratch::new(&format!("gltf-{name}"))
}

/// Writes `json` to `<scratch>/<name>.gltf` and loads it.
fn load_text(name: &str, json: &str) -> (ScratchPath, Result<GltfScene, SceneError>) {
    let dir = temp_dir(name);
    let path = dir.join(format!("{name}.gltf"));
    std::fs::write(&path, json).expect("write glTF");
    let r = load_gltf(&path);
    (dir.holding(path), r)
}

/// A one-mesh glTF with the given positions, u16 indices and optional normals, all in one
/// base64 buffer. `position_count` overrides the POSITION accessor's count.
fn mesh_gltf(
    positions: &[[f32; 3]],
    indices: &[u16],
    normals: Option<&[[f32; 3]]>,
    position_count: Option<usize>,
) -> String {
    let mut buf: Vec<u8> = positions
        .iter()
        .flatten()
        .flat_map(|f| f.to_le_bytes())
        .collect();
    let pos_len = buf.len();
    let nrm_len = normals.map_or(0, |n| n.len() * 12);
    if let Some(n) = normals {
        buf.extend(n.iter().flatten().flat_map(|f| f.to_le_bytes()));
    }
    let idx_off = buf.len();
    buf.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    while buf.len() % 4 != 0 {
        buf.push(0);
    }
    let normal_attr = if normals.is_some() {
        r#", "NORMAL": 2"#
    } else {
        ""
    };
    let normal_view = format!(
        r#"{{"buffer": 0, "byteOffset": {pos_len}, "byteLength": {}}}"#,
        nrm_len.max(4)
    );
    let normal_acc = format!(
        r#"{{"bufferView": 2, "componentType": 5126, "count": {}, "type": "VEC3"}}"#,
        normals.map_or(1, <[_]>::len)
    );
    format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "scene": 0,
  "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"mesh": 0, "name": "n"}}],
  "meshes": [{{"name": "m", "primitives": [{{"attributes": {{"POSITION": 0{normal_attr}}}, "indices": 1}}]}}],
  "buffers": [{{"byteLength": {len}, "uri": "data:application/octet-stream;base64,{data}"}}],
  "bufferViews": [
    {{"buffer": 0, "byteOffset": 0, "byteLength": {pos_len}}},
    {{"buffer": 0, "byteOffset": {idx_off}, "byteLength": {idx_len}}},
    {normal_view}
  ],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": {pcount}, "type": "VEC3", "min": [-1, -1, -1], "max": [1, 1, 1]}},
    {{"bufferView": 1, "componentType": 5123, "count": {icount}, "type": "SCALAR"}},
    {normal_acc}
  ]
}}"#,
        len = buf.len(),
        data = common::base64(&buf),
        idx_len = indices.len() * 2,
        pcount = position_count.unwrap_or(positions.len()),
        icount = indices.len(),
    )
}

const TETRA: [[f32; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
];
const TETRA_INDICES: [u16; 12] = [0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3];

fn assert_flat_normals(m: &Mesh) {
    assert_eq!(m.indices.len(), 12);
    assert_eq!(m.positions.len(), 12, "flat normals un-index the mesh");
    for t in m.indices.chunks_exact(3) {
        let [a, b, c] = [0, 1, 2].map(|k| m.positions[t[k] as usize]);
        let face = (b - a).cross(c - a);
        for &k in t {
            let n = m.normals[k as usize];
            assert!((n.length() - 1.0).abs() < 1e-6, "not unit: {n}");
            assert!(
                n.dot(b - a).abs() < 1e-6 && n.dot(c - a).abs() < 1e-6,
                "not perpendicular"
            );
            assert!(n.dot(face) > 0.0, "against the winding");
        }
    }
}

#[test]
fn missing_normals_become_unit_flat_normals() {
    let (_, r) = load_text("flat", &mesh_gltf(&TETRA, &TETRA_INDICES, None, None));
    let s = r.expect("tetrahedron loads");
    assert_eq!(s.objects.len(), 1);
    assert_eq!(s.objects[0].name, "n/m/0");
    assert_flat_normals(&s.objects[0].mesh);
    // No material: the glTF default (base 1, metallic 1, roughness 1).
    let m = s.objects[0].material;
    assert_eq!(
        (m.diffuse, m.specular, m.shininess),
        (Vec3::ZERO, Vec3::ONE, 1.0)
    );
}

#[test]
fn zero_normals_are_replaced_by_flat_normals() {
    let zeros = [[0.0; 3]; 4];
    let (_, r) = load_text(
        "zero_normals",
        &mesh_gltf(&TETRA, &TETRA_INDICES, Some(&zeros), None),
    );
    assert_flat_normals(&r.expect("loads with flat normals").objects[0].mesh);
    // Valid normals are kept (renormalized) and the mesh stays indexed.
    let given = [[0.0, 0.0, 2.0]; 4];
    let (_, r) = load_text(
        "given_normals",
        &mesh_gltf(&TETRA, &TETRA_INDICES, Some(&given), None),
    );
    let mesh = r.expect("loads").objects[0].mesh.clone();
    assert_eq!(mesh.positions.len(), 4);
    assert!(mesh.normals.iter().all(|n| *n == Vec3::Z));
}

#[test]
fn bad_mesh_data_names_the_file_and_field() {
    let (path, r) = load_text("oob", &mesh_gltf(&TETRA, &[0, 1, 7], None, None));
    let e = r.expect_err("index 7 of 4");
    assert_eq!(e.file, *path);
    assert_eq!(e.field, "meshes[0].primitives[0].indices");
    assert!(
        e.reason.contains("index 7") && e.reason.contains("4 vertices"),
        "{e}"
    );

    let mut inf = TETRA;
    inf[2][1] = f32::INFINITY;
    let (_, r) = load_text("inf", &mesh_gltf(&inf, &TETRA_INDICES, None, None));
    let e = r.expect_err("infinite position");
    assert_eq!(e.field, "meshes[0].primitives[0].attributes.POSITION");
    assert!(e.reason.contains("vertex 2 is not finite"), "{e}");

    let (_, r) = load_text(
        "overrun",
        &mesh_gltf(&TETRA, &TETRA_INDICES, None, Some(40)),
    );
    let e = r.expect_err("accessor past its view");
    assert!(
        e.field
            .starts_with("meshes[0].primitives[0].attributes.POSITION"),
        "{e}"
    );
    assert!(e.reason.contains("run past the buffer view"), "{e}");
}

/// `asset.minVersion`: any 2.x not above `asset.version` loads (the importer checks every
/// property it reads); above the version, another major or not a version is an error naming
/// the field.
#[test]
fn min_version_is_checked_against_the_version() {
    let with = |version: &str, min: &str| {
        mesh_gltf(&TETRA, &TETRA_INDICES, None, None).replacen(
            r#""asset": {"version": "2.0"}"#,
            &format!(r#""asset": {{"version": "{version}", "minVersion": "{min}"}}"#),
            1,
        )
    };
    for (version, min) in [("2.0", "2.0"), ("2.1", "2.1"), ("2.1", "2.0")] {
        let (_, r) = load_text("minv_ok", &with(version, min));
        let scene = r.unwrap_or_else(|e| panic!("{version}/{min}: {e}"));
        assert_eq!(scene.objects.len(), 1);
    }
    for (version, min, why) in [
        ("2.0", "2.1", "greater than asset.version"),
        ("2.0", "3.0", "expected 2.x"),
        ("2.0", "two", "not a <major>.<minor> version"),
    ] {
        let (path, r) = load_text("minv_bad", &with(version, min));
        let e = r.expect_err(min);
        assert_eq!(
            (e.file.as_path(), e.field.as_str()),
            (path.as_path(), "asset.minVersion")
        );
        assert!(e.reason.contains(why), "{min}: {e}");
    }
}

/// A buffer without `uri` in a `.gltf` is fine while nothing reads it; read by a drawn mesh
/// it is an error naming the buffer and who reads it.
#[test]
fn buffers_without_uri_fail_only_when_read() {
    let gltf = mesh_gltf(&TETRA, &TETRA_INDICES, None, None);
    let extra = gltf.replacen(
        "\"}],\n  \"bufferViews\"",
        "\"}, {\"byteLength\": 64}],\n  \"bufferViews\"",
        1,
    );
    assert_ne!(extra, gltf);
    let (_, r) = load_text("uri_unused", &extra);
    let scene = r.expect("an unread uri-less buffer is fine");
    assert_eq!(scene.objects.len(), 1);

    let read = extra.replacen(
        r#"{"buffer": 0, "byteOffset": 0,"#,
        r#"{"buffer": 1, "byteOffset": 0,"#,
        1,
    );
    assert_ne!(read, extra);
    let (path, r) = load_text("uri_read", &read);
    let e = r.expect_err("a read uri-less buffer has no data");
    assert_eq!(
        (e.file.as_path(), e.field.as_str()),
        (path.as_path(), "buffers[1]")
    );
    assert!(
        e.reason.starts_with("has no uri")
            && e.reason
                .contains("meshes[0].primitives[0].attributes.POSITION")
            && e.reason.contains("bufferViews[0]"),
        "{e}"
    );
}

const LIGHTS_GLTF: &str = r#"{
  "asset": {"version": "2.0"},
  "extensionsUsed": ["KHR_lights_punctual"],
  "extensions": {"KHR_lights_punctual": {"lights": [
    {"type": "directional", "color": [1.0, 0.5, 0.25], "intensity": 3.0},
    {"type": "point", "color": [1.0, 1.0, 1.0], "intensity": 10.0, "range": 5.0},
    {"type": "spot", "intensity": 2.0, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.6}},
    {"type": "spot", "spot": {}}
  ]}},
  "scene": 0,
  "scenes": [{"nodes": [0, 1, 2]}],
  "nodes": [
    {"rotation": [-0.70710678, 0.0, 0.0, 0.70710678], "extensions": {"KHR_lights_punctual": {"light": 0}}},
    {"translation": [1.0, 2.0, 3.0], "extensions": {"KHR_lights_punctual": {"light": 1}}},
    {"translation": [0.0, 4.0, 0.0], "rotation": [-0.70710678, 0.0, 0.0, 0.70710678],
     "extensions": {"KHR_lights_punctual": {"light": 2}},
     "children": [3]},
    {"translation": [0.0, 0.0, -1.0], "extensions": {"KHR_lights_punctual": {"light": 3}}}
  ]
}"#;

#[test]
fn khr_lights_punctual_map_to_the_course_lights() {
    let (path, r) = load_text("lights", LIGHTS_GLTF);
    let s = r.expect("lights load");
    assert!(s.objects.is_empty() && s.camera.is_none());
    assert_eq!(s.lights.len(), 4);
    // Directional: l = color·intensity/π; the node is turned so local −Z points down (−Y):
    // the direction toward the light is +Y.
    match s.lights[0] {
        Light::Directional { color, direction } => {
            assert!(close(color, Vec3::new(3.0, 1.5, 0.75) / PI), "{color}");
            assert!(close(direction, Vec3::Y), "{direction}");
        }
        other => panic!("{other:?}"),
    }
    match s.lights[1] {
        Light::Point {
            color,
            position,
            distance,
            decay,
        } => {
            assert!(close(color, Vec3::splat(10.0 / PI)));
            assert_eq!(
                (position, distance, decay),
                (Vec3::new(1.0, 2.0, 3.0), 1.0, 2.0)
            );
        }
        other => panic!("{other:?}"),
    }
    match s.lights[2] {
        Light::Spot {
            color,
            position,
            direction,
            cos_inner,
            cos_outer,
            ..
        } => {
            assert!(close(color, Vec3::splat(2.0 / PI)));
            assert!(close(position, Vec3::new(0.0, 4.0, 0.0)));
            assert!(close(direction, Vec3::NEG_Y), "{direction}");
            assert!(
                (cos_inner - 0.2f32.cos()).abs() < 1e-6 && (cos_outer - 0.6f32.cos()).abs() < 1e-6
            );
        }
        other => panic!("{other:?}"),
    }
    // A child of the spot node: its local −Z offset is rotated to −Y; default cone 0..π/4.
    match s.lights[3] {
        Light::Spot {
            color,
            position,
            cos_inner,
            cos_outer,
            ..
        } => {
            assert!(close(color, Vec3::splat(1.0 / PI)));
            assert!(close(position, Vec3::new(0.0, 3.0, 0.0)), "{position}");
            assert_eq!(cos_inner, 1.0);
            assert!((cos_outer - std::f32::consts::FRAC_1_SQRT_2).abs() < 1e-6);
        }
        other => panic!("{other:?}"),
    }

    // Through a scene file: the object transform moves the lights too.
    let dir = path.parent().expect("temp dir");
    let scene = "[camera]\nprojection = \"perspective\"\nposition = [0.0, 0.0, 5.0]\ntarget = [0.0, 0.0, 0.0]\nfov_y_degrees = 45.0\n\
         [[lights]]\ntype = \"directional\"\ncolor = [1.0, 1.0, 1.0]\ndirection = [1.0, 0.0, 0.0]\n\
         [[objects]]\nmesh = \"lights.gltf\"\ntranslation = [10.0, 0.0, 0.0]\n";
    let s = ambit::scene::parse_scene(scene, Path::new("s.toml"), dir)
        .and_then(|d| d.resolve())
        .expect("scene with glTF lights");
    assert_eq!(
        s.lights.len(),
        5,
        "scene-file lights first, then the glTF's"
    );
    match s.lights[2] {
        Light::Point { position, .. } => assert_eq!(position, Vec3::new(11.0, 2.0, 3.0)),
        other => panic!("{other:?}"),
    }
}

#[test]
fn inline_cameras_map_yfov_ymag_and_default_zfar() {
    let json = r#"{
      "asset": {"version": "2.0"},
      "scenes": [{"nodes": [0, 1]}],
      "nodes": [{"camera": 0, "translation": [0, 0, 2]}, {"camera": 1}],
      "cameras": [
        {"type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.25}},
        {"type": "orthographic", "orthographic": {"xmag": 3, "ymag": 2, "znear": 0, "zfar": 10}}
      ]
    }"#;
    let (_, r) = load_text("cam_persp", json);
    let c = r.expect("cameras").camera.expect("camera");
    assert_eq!(c.projection, Projection::Perspective { fov_y: 0.5 });
    assert_eq!((c.near, c.far), (0.25, 250.0));
    assert_eq!(
        (c.position, c.target, c.up),
        (Vec3::new(0.0, 0.0, 2.0), Vec3::new(0.0, 0.0, 1.0), Vec3::Y)
    );
    let (_, r) = load_text("cam_ortho", &json.replace("[0, 1]}]", "[1, 0]}]"));
    let c = r.expect("cameras").camera.expect("camera");
    assert_eq!(c.projection, Projection::Orthographic { half_height: 2.0 });
    assert_eq!((c.near, c.far), (0.0, 10.0));
}

#[test]
fn spot_cones_and_camera_planes_out_of_range_are_errors_naming_the_field() {
    // outerConeAngle must be ≤ π/2 (and above innerConeAngle ≥ 0): 1.6 and 3.0 are refused,
    // π/2 itself loads.
    for (spot, ok) in [
        (
            r#"{"innerConeAngle": 0.2, "outerConeAngle": 1.5707963}"#,
            true,
        ),
        (r#"{"innerConeAngle": 0.2, "outerConeAngle": 1.6}"#, false),
        (r#"{"innerConeAngle": 0.2, "outerConeAngle": 3.0}"#, false),
        (r#"{"innerConeAngle": 0.7, "outerConeAngle": 0.6}"#, false),
    ] {
        let json = format!(
            r#"{{"asset": {{"version": "2.0"}}, "extensionsUsed": ["KHR_lights_punctual"],
              "extensions": {{"KHR_lights_punctual": {{"lights": [{{"type": "spot", "spot": {spot}}}]}}}},
              "scenes": [{{"nodes": [0]}}],
              "nodes": [{{"extensions": {{"KHR_lights_punctual": {{"light": 0}}}}}}]}}"#
        );
        let (path, r) = load_text("spot_cone", &json);
        match (r, ok) {
            (Ok(s), true) => assert_eq!(s.lights.len(), 1),
            (Err(e), false) => {
                let text = e.to_string();
                assert!(text.starts_with(&path.display().to_string()), "{text}");
                assert!(
                    text.contains(".spot: need 0 <= innerConeAngle < outerConeAngle <= pi/2"),
                    "{text}"
                );
            }
            (r, _) => panic!(
                "spot {spot}: expected ok = {ok}, got {:?}",
                r.map(|s| s.lights)
            ),
        }
    }
    // A perspective camera needs 0 < znear < zfar (znear = −1, 0 and zfar ≤ znear are
    // refused) and 0 < yfov < π (π itself, 3.1415927 as f32, and 0 are refused).
    let planes = "need 0 < znear < zfar, finite";
    let yfov = "cameras[0].perspective.yfov: must be in (0, pi)";
    for (persp, refused) in [
        (r#"{"yfov": 0.5, "znear": 0.1, "zfar": 10}"#, None),
        (r#"{"yfov": 0.5, "znear": -1, "zfar": 10}"#, Some(planes)),
        (r#"{"yfov": 0.5, "znear": 0, "zfar": 10}"#, Some(planes)),
        (r#"{"yfov": 0.5, "znear": 2, "zfar": 1}"#, Some(planes)),
        (r#"{"yfov": 3.14159, "znear": 0.1}"#, None),
        (r#"{"yfov": 3.141592653589793, "znear": 0.1}"#, Some(yfov)),
        (r#"{"yfov": 0, "znear": 0.1}"#, Some(yfov)),
    ] {
        let json = format!(
            r#"{{"asset": {{"version": "2.0"}}, "scenes": [{{"nodes": [0]}}], "nodes": [{{"camera": 0}}],
              "cameras": [{{"type": "perspective", "perspective": {persp}}}]}}"#
        );
        let (_, r) = load_text("cam_planes", &json);
        match (r, refused) {
            (Ok(s), None) => assert!(s.camera.is_some()),
            (Err(e), Some(reason)) => {
                let text = e.to_string();
                assert!(text.contains("cameras[0]"), "{text}");
                assert!(text.contains(reason), "{text}");
            }
            (r, _) => panic!(
                "camera {persp}: expected refused = {refused:?}, got {:?}",
                r.map(|s| s.camera)
            ),
        }
    }
}

/// One node that scene 0 lists `times` times as a root: `times` node instances.
fn one_node_listed(times: usize) -> String {
    let roots = vec!["0"; times].join(",");
    format!(
        r#"{{"asset": {{"version": "2.0"}}, "nodes": [{{}}], "scenes": [{{"nodes": [{roots}]}}]}}"#
    )
}

#[test]
fn node_instances_are_limited_to_two_to_the_twentieth() {
    // Exactly 2^20 instances load; one more is refused by name.
    let (_, r) = load_text("instances_at_limit", &one_node_listed(1 << 20));
    r.expect("2^20 node instances load");
    let (path, r) = load_text("instances_over_limit", &one_node_listed((1 << 20) + 1));
    let e = r.expect_err("2^20 + 1 node instances");
    assert_eq!(e.file, *path);
    assert!(
        e.to_string()
            .contains("too many node instances (over 2^20)"),
        "{e}"
    );
}

#[test]
fn recursive_nodes_are_an_error_not_a_stack_overflow() {
    let json = r#"{"asset": {"version": "2.0"}, "nodes": [{"children": [1]}, {"children": [2]}, {"children": [1]}],
                   "scenes": [{"nodes": [0]}]}"#;
    let (path, r) = load_text("cycle", json);
    let e = r.expect_err("cycle");
    assert_eq!(e.file, *path);
    assert!(e.reason.contains("cycle"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// Real models from the shared test data.

fn assimp(rel: &str) -> Option<PathBuf> {
    ambit::testdata::dir().map(|d| d.join("assimp-gltf2-tests").join(rel))
}

#[test]
fn box_textured_is_the_same_in_all_three_packagings() {
    let Some(gltf) = assimp("BoxTextured-glTF/BoxTextured.gltf") else {
        return;
    };
    let embedded = assimp("BoxTextured-glTF-Embedded/BoxTextured.gltf").expect("data");
    let glb = assimp("BoxTextured-glTF-Binary/BoxTextured.glb").expect("data");
    let scenes: Vec<GltfScene> = [gltf, embedded, glb]
        .iter()
        .map(|p| load_gltf(p).unwrap_or_else(|e| panic!("{e}")))
        .collect();
    let first = &scenes[0].objects;
    assert_eq!(first.len(), 1);
    let mesh = &first[0].mesh;
    assert_eq!(mesh.positions.len(), 24);
    assert_eq!(mesh.triangle_count(), 12);
    let lo = mesh.positions.iter().fold(Vec3::MAX, |a, p| a.min(*p));
    let hi = mesh.positions.iter().fold(Vec3::MIN, |a, p| a.max(*p));
    assert_eq!((lo, hi), (Vec3::splat(-0.5), Vec3::splat(0.5)));
    assert!(mesh.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-6));
    // The root node's matrix turns +Y to −Z (a −90° rotation about X).
    assert!(close(
        first[0].transform.transform_vector3(Vec3::Y),
        Vec3::NEG_Z
    ));
    for s in &scenes[1..] {
        assert_eq!(s.objects.len(), 1);
        assert_eq!(*s.objects[0].mesh, **mesh);
        assert_eq!(s.objects[0].transform, first[0].transform);
        assert_eq!(s.objects[0].material, first[0].material);
    }
}

#[test]
fn cameras_model_gives_its_first_camera() {
    let Some(path) = assimp("cameras/Cameras.gltf") else {
        return;
    };
    let s = load_gltf(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.objects.len(), 1);
    let c = s.camera.expect("camera");
    assert_eq!(c.projection, Projection::Perspective { fov_y: 0.7 });
    assert_eq!((c.near, c.far), (0.01, 100.0));
    assert_eq!(c.position, Vec3::new(0.5, 0.5, 3.0));
    assert!(close(c.forward(), Vec3::NEG_Z) && close(c.up, Vec3::Y));
}

#[test]
fn primitive_modes_give_the_same_square_or_are_skipped() {
    let Some(dir) = assimp("glTF-Asset-Generator/Mesh_PrimitiveMode") else {
        return;
    };
    let mut reference: Option<(f32, Vec3)> = None;
    for k in 0..16 {
        let path = dir.join(format!("Mesh_PrimitiveMode_{k:02}.gltf"));
        let s = load_gltf(&path).unwrap_or_else(|e| panic!("{e}"));
        let is_triangles = matches!(k, 4 | 5 | 6 | 11..=15);
        if !is_triangles {
            assert!(s.objects.is_empty(), "{k:02}: points/lines must be skipped");
            continue;
        }
        assert_eq!(s.objects.len(), 1, "{k:02}");
        let o = &s.objects[0];
        assert_eq!(o.mesh.triangle_count(), 2, "{k:02}");
        let mut area = 0.0;
        let mut normal = Vec3::ZERO;
        for t in o.mesh.indices.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|i| {
                o.transform
                    .transform_point3(o.mesh.positions[t[i] as usize])
            });
            let n = (b - a).cross(c - a);
            area += n.length() / 2.0;
            normal += n.normalize();
        }
        let normal = normal.normalize();
        match reference {
            None => reference = Some((area, normal)),
            Some((a0, n0)) => {
                assert!((area - a0).abs() < 1e-5, "{k:02}: area {area} vs {a0}");
                assert!(
                    close(normal, n0),
                    "{k:02}: both triangles face {normal}, expected {n0}"
                );
            }
        }
    }
    assert!(reference.is_some());
}

/// Broken assimp files: each loads or fails naming its file; the ones with a known problem
/// fail with that problem.
#[test]
fn broken_assimp_files_fail_cleanly() {
    let Some(root) = ambit::testdata::dir() else {
        return;
    };
    let root = root.join("assimp-gltf2-tests");
    let cases: &[(&str, Option<&str>)] = &[
        ("BoxBadNormals-glTF-Binary/BoxBadNormals.glb", None),
        (
            "BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb",
            Some("not finite"),
        ),
        ("IndexOutOfRange/IndexOutOfRange.gltf", Some("out of range")),
        (
            "IndexOutOfRange/AllIndicesOutOfRange.gltf",
            Some("out of range"),
        ),
        (
            "MissingBin/BoxTextured.gltf",
            Some("BoxTextured0.bin: file not found"),
        ),
        ("RecursiveNodes/RecursiveNodes.gltf", Some("cycle")),
        ("IncorrectVertexArrays/Cube.gltf", None),
        ("SchemaFailures/sceneWrongType.gltf", Some("invalid glTF")),
        ("wrongTypes/badArray.gltf", Some("invalid glTF")),
        ("wrongTypes/badExtension.gltf", None),
        ("wrongTypes/badNumber.gltf", Some("invalid glTF")),
        ("wrongTypes/badObject.gltf", Some("invalid glTF")),
        ("wrongTypes/badString.gltf", Some("invalid glTF")),
        ("wrongTypes/badUint.gltf", Some("invalid glTF")),
        ("TestNoRootNode/NoScene.gltf", None),
        ("TestNoRootNode/SceneWithoutNodes.gltf", None),
    ];
    let mut failures = Vec::new();
    for (rel, expected) in cases {
        let path = root.join(rel);
        let outcome = load_gltf(&path);
        match (&outcome, expected) {
            (Ok(s), _) => eprintln!("{rel}: loaded, {} objects", s.objects.len()),
            (Err(e), _) => eprintln!("{rel}: {e}"),
        }
        match (outcome, expected) {
            (Ok(_), None) => {}
            (Ok(_), Some(want)) => failures.push(format!("{rel}: loaded, expected `{want}`")),
            (Err(e), want) => {
                let named =
                    e.file == path && e.to_string().starts_with(&path.display().to_string());
                let reason_ok = want.is_none_or(|w| e.to_string().contains(w));
                if !named || !reason_ok || e.to_string().contains("panicked") {
                    failures.push(format!("{rel}: {e} (expected {want:?})"));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

fn gltf_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let p = entry.path();
        if p.is_dir() {
            gltf_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "gltf" || e == "glb") {
            out.push(p);
        }
    }
}

/// The number of validator files reported error-free that this importer loads (measured,
/// pinned as a lower bound).
const VALID_VALIDATOR_FILES_LOADED: usize = 127;

#[test]
fn khronos_validator_corpus_never_panics_and_errors_name_the_file() {
    let Some(data) = ambit::testdata::dir() else {
        return;
    };
    let mut files = Vec::new();
    gltf_files(&data.join("khronos-gltf-validator/test"), &mut files);
    files.sort();
    assert!(files.len() >= 300, "found only {} files", files.len());
    let (mut valid, mut valid_loaded, mut errors) = (0, 0, 0);
    let mut failures = Vec::new();
    for path in &files {
        let report = std::fs::read_to_string(format!("{}.report.json", path.display()))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok());
        let report_ok = report
            .as_ref()
            .and_then(|r| r["issues"]["numErrors"].as_u64())
            .is_some_and(|n| n == 0);
        valid += usize::from(report_ok);
        match load_gltf(path) {
            Ok(_) => valid_loaded += usize::from(report_ok),
            Err(e) => {
                errors += 1;
                let text = e.to_string();
                if report_ok {
                    eprintln!("valid per validator, not loaded: {text}");
                }
                if e.file != *path
                    || !text.starts_with(&path.display().to_string())
                    || text.contains("panicked")
                    || text.contains('\n')
                {
                    failures.push(text);
                }
            }
        }
    }
    eprintln!("{} files, {valid} valid per the validator, {valid_loaded} of those loaded, {errors} errors", files.len());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(
        valid_loaded >= VALID_VALIDATOR_FILES_LOADED,
        "{valid_loaded} < {VALID_VALIDATOR_FILES_LOADED}"
    );
}

/// Truncated and bit-flipped copies of a real GLB: every outcome is a model or an error
/// naming the file, never a panic (which `load_gltf` would report as "panicked").
#[test]
fn corrupted_glb_never_panics() {
    let Some(src) = assimp("BoxTextured-glTF-Binary/BoxTextured.glb") else {
        return;
    };
    let bytes = std::fs::read(&src).expect("read GLB");
    let dir = temp_dir("corrupt");
    let mut variants: Vec<Vec<u8>> = (0..bytes.len())
        .step_by(37)
        .map(|n| bytes[..n].to_vec())
        .collect();
    for at in (0..bytes.len()).step_by(53) {
        let mut v = bytes.clone();
        v[at] ^= 0xA5;
        variants.push(v);
    }
    let (mut loaded, mut failed) = (0, 0);
    for (k, v) in variants.iter().enumerate() {
        let path = dir.join(format!("v{k}.glb"));
        std::fs::write(&path, v).expect("write variant");
        match load_gltf(&path) {
            Ok(_) => loaded += 1,
            Err(e) => {
                failed += 1;
                assert_eq!(e.file, *path);
                assert!(!e.to_string().contains("panicked"), "{e}");
            }
        }
    }
    eprintln!(
        "{} variants: {loaded} loaded, {failed} failed cleanly",
        variants.len()
    );
    assert!(failed > variants.len() / 2);
}

#[test]
fn materials_map_metallic_roughness_and_emissive_strength() {
    let json = mesh_gltf(&TETRA, &TETRA_INDICES, None, None)
        .replace(r#""indices": 1}"#, r#""indices": 1, "material": 0}"#)
        .replace(
            r#""asset": {"version": "2.0"},"#,
            r#""asset": {"version": "2.0"},
  "extensionsUsed": ["KHR_materials_emissive_strength"],
  "materials": [{
    "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.4, 0.2, 1.0], "metallicFactor": 0.25, "roughnessFactor": 0.5},
    "emissiveFactor": [1.0, 0.5, 0.0],
    "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4.0}}
  }],"#,
        );
    let (_, r) = load_text("material", &json);
    let m = r.expect("loads").objects[0].material;
    let base = Vec3::new(0.8, 0.4, 0.2);
    assert!(close(m.diffuse, base * 0.75), "{}", m.diffuse);
    assert!(
        close(m.specular, Vec3::splat(0.04) * 0.75 + base * 0.25),
        "{}",
        m.specular
    );
    // α = 0.25: (2/α² − 2)/4 = 7.5.
    assert!((m.shininess - 7.5).abs() < 1e-4, "{}", m.shininess);
    assert!(
        close(m.emission, Vec3::new(4.0, 2.0, 0.0)),
        "{}",
        m.emission
    );
    assert_eq!(m.ambient, None);
}

/// Node hierarchies that are not trees are rejected naming the file and the node, whether the
/// scene reaches the cycle or not; assimp's RecursiveNodes (0 → 1 → 0) among them.
#[test]
fn node_cycles_and_shared_children_are_rejected_naming_the_node() {
    let cases: &[(&str, &str, &str)] = &[
        (
            "cycle_unreachable",
            r#"{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],
               "nodes":[{"name":"root"},{"name":"a","children":[2]},{"name":"b","children":[1]}]}"#,
            "the node hierarchy has a cycle: nodes[1] (\"a\") is its own ancestor",
        ),
        (
            "cycle_no_scene",
            r#"{"asset":{"version":"2.0"},"nodes":[{"children":[1]},{"children":[0]}]}"#,
            "the node hierarchy has a cycle: nodes[0] is its own ancestor",
        ),
        (
            "self_child",
            r#"{"asset":{"version":"2.0"},"scenes":[{"nodes":[0]}],
               "nodes":[{"name":"loop","children":[0]}]}"#,
            "nodes[0].children[0]: the node hierarchy has a cycle: nodes[0] (\"loop\") is its own child",
        ),
        (
            "two_parents",
            r#"{"asset":{"version":"2.0"},"scenes":[{"nodes":[0,1]}],
               "nodes":[{"children":[2]},{"children":[2]},{"name":"leaf"}]}"#,
            "nodes[1].children[0]: nodes[2] (\"leaf\") is a child of both nodes[0] and nodes[1]",
        ),
    ];
    for (name, json, want) in cases {
        let (path, r) = load_text(name, json);
        let e = r.err().unwrap_or_else(|| panic!("{name}: loaded"));
        let text = e.to_string();
        assert!(
            text.starts_with(&path.display().to_string()) && text.contains(want),
            "{name}: {text}"
        );
        assert!(!text.contains('\n'), "{name}: one line: {text}");
    }
    let Some(root) = ambit::testdata::dir() else {
        return;
    };
    let path = root.join("assimp-gltf2-tests/RecursiveNodes/RecursiveNodes.gltf");
    let text = match load_gltf(&path) {
        Ok(_) => panic!("RecursiveNodes must be rejected"),
        Err(e) => e.to_string(),
    };
    assert!(
        text.starts_with(&path.display().to_string())
            && text.contains("cycle: nodes[0] is its own ancestor"),
        "{text}"
    );
}
