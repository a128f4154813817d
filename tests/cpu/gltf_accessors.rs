//! glTF accessor forms, each written by hand here and checked value by value: interleaved
//! vertex data (`byteStride`) with u8 indices, normalized integer positions and normals with
//! u32 indices, sparse accessors (with and without a base buffer view), and a mirrored node
//! (negative determinant), whose front faces glTF defines as clockwise; the roots of a file
//! without scenes, and the message of a sparse index past the end.

use crate::common;

use ambit::scene::gltf_import::{load_gltf, GltfScene};
use glam::Vec3;

/// A glTF of one mesh node (`node` is extra node JSON, e.g. a scale) whose primitive has the
/// given attribute and index accessors, over one data-URI buffer.
fn gltf(buffer: &[u8], views: &str, accessors: &str, attributes: &str, node: &str) -> String {
    format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "scene": 0,
  "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"mesh": 0{node}}}],
  "meshes": [{{"primitives": [{{"attributes": {{{attributes}}}, "indices": 9}}]}}],
  "buffers": [{{"byteLength": {len}, "uri": "data:application/octet-stream;base64,{data}"}}],
  "bufferViews": [{views}],
  "accessors": [{accessors}]
}}"#,
        len = buffer.len(),
        data = common::base64(buffer),
    )
}

/// Writes `json` and loads it; panics with the loader's message on error.
fn load(name: &str, json: &str) -> GltfScene {
    let dir = ambit::testdata::Scratch::new(&format!("gltf-acc-{name}"));
    let path = dir.join(format!("{name}.gltf"));
    std::fs::write(&path, json).unwrap();
    load_gltf(&path).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|f| f.to_le_bytes()).collect()
}

fn pad4(b: &mut Vec<u8>) {
    while b.len() % 4 != 0 {
        b.push(0);
    }
}

/// Accessor JSON padding the array to index 9 (the primitive's `indices`).
fn accessors(list: &[String], indices: &str) -> String {
    let mut all: Vec<String> = list.to_vec();
    while all.len() < 9 {
        all.push(r#"{"componentType": 5126, "count": 1, "type": "SCALAR"}"#.into());
    }
    all.push(indices.into());
    all.join(",\n")
}

const QUAD: [[f32; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [1.0, 1.0, 0.0],
    [0.0, 1.0, 0.0],
];
const QUAD_NORMALS: [[f32; 3]; 4] = [
    [0.0, 0.0, 1.0],
    [0.6, 0.0, 0.8],
    [0.0, 0.6, 0.8],
    [-0.6, 0.0, 0.8],
];

#[test]
fn interleaved_positions_and_normals_with_u8_indices() {
    // Vertex k: position (12 bytes), normal (12 bytes), 8 bytes of other data: stride 32.
    let mut buf = Vec::new();
    for k in 0..4 {
        buf.extend(f32s(&QUAD[k]));
        buf.extend(f32s(&QUAD_NORMALS[k]));
        buf.extend([0xAB; 8]);
    }
    let idx_off = buf.len();
    buf.extend([0u8, 1, 2, 0, 2, 3]);
    pad4(&mut buf);
    let views = format!(
        r#"{{"buffer": 0, "byteOffset": 0, "byteLength": 128, "byteStride": 32}},
           {{"buffer": 0, "byteOffset": {idx_off}, "byteLength": 6}}"#
    );
    let acc = accessors(
        &[
            r#"{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}"#.into(),
            r#"{"bufferView": 0, "byteOffset": 12, "componentType": 5126, "count": 4, "type": "VEC3"}"#.into(),
        ],
        r#"{"bufferView": 1, "componentType": 5121, "count": 6, "type": "SCALAR"}"#,
    );
    let s = load(
        "interleaved",
        &gltf(&buf, &views, &acc, r#""POSITION": 0, "NORMAL": 1"#, ""),
    );
    let m = &s.objects[0].mesh;
    assert_eq!(m.indices, vec![0, 1, 2, 0, 2, 3]);
    assert_eq!(m.positions, QUAD.map(Vec3::from).to_vec());
    for (n, want) in m.normals.iter().zip(QUAD_NORMALS) {
        assert!(n.abs_diff_eq(Vec3::from(want), 1e-6), "{n} vs {want:?}");
    }
}

#[test]
fn normalized_integer_positions_and_normals_with_u32_indices() {
    // POSITION as normalized i16 (v / 32767), NORMAL as normalized i8 (v / 127, floored at −1).
    let pos: [[i16; 3]; 4] = [
        [0, 0, 0],
        [32767, 0, 0],
        [32767, 16384, -32768],
        [0, -16384, 0],
    ];
    let nrm: [[i8; 3]; 4] = [[0, 0, 127], [127, 0, 0], [0, -128, 0], [90, 0, 90]];
    let mut buf: Vec<u8> = Vec::new();
    for p in pos {
        buf.extend(p.iter().flat_map(|v| v.to_le_bytes()));
        buf.extend([0, 0]); // 4-byte aligned vertices: stride 8
    }
    let nrm_off = buf.len();
    for n in nrm {
        buf.extend(n.iter().map(|v| *v as u8));
        buf.push(0); // stride 4
    }
    let idx_off = buf.len();
    buf.extend([0u32, 1, 2, 0, 2, 3].iter().flat_map(|i| i.to_le_bytes()));
    let views = format!(
        r#"{{"buffer": 0, "byteOffset": 0, "byteLength": 32, "byteStride": 8}},
           {{"buffer": 0, "byteOffset": {nrm_off}, "byteLength": 16, "byteStride": 4}},
           {{"buffer": 0, "byteOffset": {idx_off}, "byteLength": 24}}"#
    );
    let acc = accessors(
        &[
            r#"{"bufferView": 0, "componentType": 5122, "normalized": true, "count": 4, "type": "VEC3", "min": [0, -16384, -32768], "max": [32767, 16384, 0]}"#.into(),
            r#"{"bufferView": 1, "componentType": 5120, "normalized": true, "count": 4, "type": "VEC3"}"#.into(),
        ],
        r#"{"bufferView": 2, "componentType": 5125, "count": 6, "type": "SCALAR"}"#,
    );
    let s = load(
        "normalized",
        &gltf(&buf, &views, &acc, r#""POSITION": 0, "NORMAL": 1"#, ""),
    );
    let m = &s.objects[0].mesh;
    assert_eq!(m.indices, vec![0, 1, 2, 0, 2, 3]);
    let want_pos = [
        Vec3::ZERO,
        Vec3::X,
        Vec3::new(1.0, 16384.0 / 32767.0, -1.0),
        Vec3::new(0.0, -16384.0 / 32767.0, 0.0),
    ];
    for (p, w) in m.positions.iter().zip(want_pos) {
        assert!(p.abs_diff_eq(w, 1e-6), "position {p} vs {w}");
    }
    let s2 = 0.5f32.sqrt();
    let want_nrm = [Vec3::Z, Vec3::X, -Vec3::Y, Vec3::new(s2, 0.0, s2)];
    for (n, w) in m.normals.iter().zip(want_nrm) {
        assert!(n.abs_diff_eq(w, 1e-6), "normal {n} vs {w}");
    }
}

#[test]
fn sparse_accessors_replace_the_listed_elements() {
    // Base positions: the quad; sparse: vertices 1 and 3 moved (u8 sparse indices). Normals:
    // a sparse accessor without a buffer view (zeros) whose four values are all given.
    let mut buf = f32s(&QUAD.concat());
    let sparse_idx_off = buf.len();
    buf.extend([1u8, 3]);
    pad4(&mut buf);
    let sparse_val_off = buf.len();
    buf.extend(f32s(&[2.0, 0.0, 0.5, -1.0, 3.0, 0.25]));
    let nrm_idx_off = buf.len();
    buf.extend([0u16, 1, 2, 3].iter().flat_map(|i| i.to_le_bytes()));
    let nrm_val_off = buf.len();
    buf.extend(f32s(&QUAD_NORMALS.concat()));
    let idx_off = buf.len();
    buf.extend([0u16, 1, 2, 0, 2, 3].iter().flat_map(|i| i.to_le_bytes()));
    pad4(&mut buf);
    let views = format!(
        r#"{{"buffer": 0, "byteOffset": 0, "byteLength": 48}},
           {{"buffer": 0, "byteOffset": {sparse_idx_off}, "byteLength": 2}},
           {{"buffer": 0, "byteOffset": {sparse_val_off}, "byteLength": 24}},
           {{"buffer": 0, "byteOffset": {nrm_idx_off}, "byteLength": 8}},
           {{"buffer": 0, "byteOffset": {nrm_val_off}, "byteLength": 48}},
           {{"buffer": 0, "byteOffset": {idx_off}, "byteLength": 12}}"#
    );
    let acc = accessors(
        &[
            r#"{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, 0, 0], "max": [2, 3, 0.5],
                "sparse": {"count": 2, "indices": {"bufferView": 1, "componentType": 5121},
                           "values": {"bufferView": 2}}}"#.into(),
            r#"{"componentType": 5126, "count": 4, "type": "VEC3",
                "sparse": {"count": 4, "indices": {"bufferView": 3, "componentType": 5123},
                           "values": {"bufferView": 4}}}"#.into(),
        ],
        r#"{"bufferView": 5, "componentType": 5123, "count": 6, "type": "SCALAR"}"#,
    );
    let s = load(
        "sparse",
        &gltf(&buf, &views, &acc, r#""POSITION": 0, "NORMAL": 1"#, ""),
    );
    let m = &s.objects[0].mesh;
    let want = [
        Vec3::ZERO,
        Vec3::new(2.0, 0.0, 0.5),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(-1.0, 3.0, 0.25),
    ];
    assert_eq!(m.positions, want.to_vec());
    for (n, w) in m.normals.iter().zip(QUAD_NORMALS) {
        assert!(n.abs_diff_eq(Vec3::from(w), 1e-6), "normal {n} vs {w:?}");
    }
    assert_eq!(m.indices, vec![0, 1, 2, 0, 2, 3]);
}

#[test]
fn a_mirrored_node_keeps_its_front_faces() {
    // A single-sided triangle facing +z (counter-clockwise seen from +z) under scale
    // (−1, 1, 1): glTF makes the winding clockwise when the determinant is negative, so the
    // face seen from +z is still the front one, its normal still +z.
    let (buf, views, acc) = triangle();
    let s = load(
        "mirrored",
        &gltf(
            &buf,
            &views,
            &acc,
            r#""POSITION": 0, "NORMAL": 1"#,
            r#", "scale": [-1, 1, 1]"#,
        ),
    );
    let o = &s.objects[0];
    assert!(!o.two_sided);
    assert!(o.transform.determinant() < 0.0);
    // In world space every triangle must wind counter-clockwise about its outward normal (the
    // engine's front-face rule), and that normal is +z.
    let m = &o.mesh;
    for t in m.indices.chunks_exact(3) {
        let [a, b, c] = [0, 1, 2].map(|k| o.transform.transform_point3(m.positions[t[k] as usize]));
        let face = (b - a).cross(c - a);
        assert!(
            face.z > 0.0,
            "mirrored triangle winds clockwise seen from +z: {face}"
        );
        for &k in t {
            let n = o
                .transform
                .inverse()
                .transpose()
                .transform_vector3(m.normals[k as usize]);
            assert!(n.normalize().abs_diff_eq(Vec3::Z, 1e-6), "normal {n}");
        }
    }
}

/// One triangle (positions, +z normals, u16 indices): buffer, views and accessors.
fn triangle() -> (Vec<u8>, String, String) {
    let mut buf = f32s(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    buf.extend(f32s(&[0.0, 0.0, 1.0].repeat(3)));
    let idx_off = buf.len();
    buf.extend([0u16, 1, 2].iter().flat_map(|i| i.to_le_bytes()));
    pad4(&mut buf);
    let views = format!(
        r#"{{"buffer": 0, "byteOffset": 0, "byteLength": 36}},
           {{"buffer": 0, "byteOffset": 36, "byteLength": 36}},
           {{"buffer": 0, "byteOffset": {idx_off}, "byteLength": 6}}"#
    );
    let acc = accessors(
        &[
            r#"{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}"#.into(),
            r#"{"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"}"#.into(),
        ],
        r#"{"bufferView": 2, "componentType": 5123, "count": 3, "type": "SCALAR"}"#,
    );
    (buf, views, acc)
}

#[test]
fn without_scenes_the_nodes_that_are_nobody_s_child_are_the_roots() {
    // No `scene`/`scenes`: node 0 (translation z = 5) is the root, node 1 (the mesh, x = 1)
    // its child, drawn once at the composed translation (1, 0, 5).
    let (buf, views, acc) = triangle();
    let json = gltf(&buf, &views, &acc, r#""POSITION": 0, "NORMAL": 1"#, "").replace(
        r#""scene": 0,
  "scenes": [{"nodes": [0]}],
  "nodes": [{"mesh": 0}],"#,
        r#""nodes": [{"children": [1], "translation": [0, 0, 5]}, {"mesh": 0, "translation": [1, 0, 0]}],"#,
    );
    assert!(!json.contains("scenes"), "{json}");
    let s = load("no_scenes", &json);
    assert_eq!(s.objects.len(), 1);
    let t = s.objects[0].transform;
    assert!(
        t.abs_diff_eq(glam::Mat4::from_translation(Vec3::new(1.0, 0.0, 5.0)), 0.0),
        "{t}"
    );
}

#[test]
fn a_sparse_index_past_the_end_names_the_accessor_and_its_element_count() {
    // Three base positions; the one sparse element claims index 7.
    let (mut buf, views, _) = triangle();
    let sparse_off = buf.len();
    buf.extend([7u8, 0, 0, 0]);
    buf.extend(f32s(&[5.0, 5.0, 5.0]));
    let views = format!(
        r#"{views},
           {{"buffer": 0, "byteOffset": {sparse_off}, "byteLength": 1}},
           {{"buffer": 0, "byteOffset": {}, "byteLength": 12}}"#,
        sparse_off + 4
    );
    let acc = accessors(
        &[
            r#"{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [5, 5, 5],
                "sparse": {"count": 1, "indices": {"bufferView": 3, "componentType": 5121},
                           "values": {"bufferView": 4}}}"#.into(),
            r#"{"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"}"#.into(),
        ],
        r#"{"bufferView": 2, "componentType": 5123, "count": 3, "type": "SCALAR"}"#,
    );
    let dir = ambit::testdata::Scratch::new("gltf-acc-sparse-past-end");
    let path = dir.join("sparse_past_end.gltf");
    std::fs::write(
        &path,
        gltf(&buf, &views, &acc, r#""POSITION": 0, "NORMAL": 1"#, ""),
    )
    .unwrap();
    let e = match load_gltf(&path) {
        Ok(_) => panic!("a sparse index past the end must fail"),
        Err(e) => e.to_string(),
    };
    std::fs::remove_file(&path).unwrap();
    assert!(e.contains("sparse_past_end.gltf"), "{e}");
    assert!(
        e.contains("attributes.POSITION (accessors[0]).sparse: index 7 out of range (3 elements)"),
        "{e}"
    );
}
