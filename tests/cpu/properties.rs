//! Property tests (proptest) of the loaders of untrusted input: scene files, suite files,
//! glTF import, environments. Each property: any input loads or fails with one line naming
//! the file, never a panic; what loads is well-formed.
//!
//! Brief by default (`PROPTEST_CASES`, default 24 per property here) so CI stays quick; run
//! longer with e.g. `PROPTEST_CASES=5000 cargo test --test properties`.

use std::path::Path;

use proptest::prelude::*;

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(24)
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: cases(),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

fn temp_dir(name: &str) -> ambit::testdata::Scratch {
    ambit::testdata::Scratch::new(&format!("prop-{name}"))
}

fn one_line_naming(msg: &str, file: &str) -> Result<(), TestCaseError> {
    prop_assert!(msg.starts_with(file), "does not name {file}: {msg}");
    prop_assert!(!msg.contains('\n'), "not one line: {msg}");
    prop_assert!(!msg.contains("panicked"), "{msg}");
    Ok(())
}

/// TOML-ish values, including the ones TOML accepts and scenes must reject.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:?}")),
        Just("nan".to_string()),
        Just("-inf".to_string()),
        (-1e6f64..1e6).prop_map(|v| format!("{v:?}")),
        (-5i64..5000).prop_map(|v| v.to_string()),
        prop::collection::vec(-10.0f64..10.0, 0..5).prop_map(|v| format!(
            "[{}]",
            v.iter()
                .map(|x| format!("{x:?}"))
                .collect::<Vec<_>>()
                .join(", ")
        )),
        "[a-z_]{0,10}".prop_map(|s| format!("\"{s}\"")),
        Just("\"sphere\"".to_string()),
        Just("\"directional\"".to_string()),
        Just("\"sh9\"".to_string()),
        Just("true".to_string()),
    ]
}

fn key() -> impl Strategy<Value = &'static str> {
    prop::sample::select(vec![
        "width",
        "height",
        "background",
        "projection",
        "position",
        "target",
        "up",
        "fov_y_degrees",
        "half_height",
        "near",
        "far",
        "mesh",
        "segments",
        "rings",
        "translation",
        "rotation_degrees",
        "scale",
        "diffuse",
        "specular",
        "shininess",
        "emission",
        "ambient",
        "type",
        "color",
        "direction",
        "distance",
        "decay",
        "cone_inner",
        "cone_outer",
        "model",
        "sky",
        "ground",
        "coefficients",
        "preset",
        "resolution",
        "name",
        "bogus",
    ])
}

fn table() -> impl Strategy<Value = &'static str> {
    prop::sample::select(vec![
        "[output]",
        "[camera]",
        "[[objects]]",
        "[objects.material]",
        "[[lights]]",
        "[ambient]",
        "",
    ])
}

/// Scene-file text: random tables of random keys and values.
fn scene_text() -> impl Strategy<Value = String> {
    prop::collection::vec(
        (table(), prop::collection::vec((key(), value()), 0..6)),
        0..8,
    )
    .prop_map(|sections| {
        let mut t = String::new();
        for (table, kvs) in sections {
            t.push_str(table);
            t.push('\n');
            for (k, v) in kvs {
                t.push_str(&format!("{k} = {v}\n"));
            }
        }
        t
    })
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn scene_files_load_or_fail_in_one_line(text in scene_text()) {
        let file = Path::new("prop.toml");
        match ambit::scene::parse_scene(&text, file, Path::new("/nonexistent-prop-dir")).and_then(|d| d.resolve()) {
            Ok(s) => {
                prop_assert!(s.width >= 1 && s.height >= 1);
                prop_assert!(s.camera.position.is_finite());
                for o in &s.objects {
                    prop_assert!(o.transform.is_finite());
                    prop_assert!(o.material.shininess > 0.0);
                }
            }
            Err(e) => one_line_naming(&e.to_string(), "prop.toml")?,
        }
    }

    #[test]
    fn arbitrary_text_never_panics_the_scene_loader(text in "\\PC{0,200}") {
        if let Err(e) = ambit::scene::parse_scene(&text, Path::new("any.toml"), Path::new("/nonexistent-prop-dir")).and_then(|d| d.resolve()) {
            one_line_naming(&e.to_string(), "any.toml")?;
        }
    }

    #[test]
    fn suite_files_load_or_fail_in_one_line(
        defaults in prop::collection::vec((prop::sample::select(vec!["tolerance", "max_fraction", "min_psnr", "width", "height", "outputs", "x"]), value()), 0..4),
        scenes in prop::collection::vec(prop::collection::vec((prop::sample::select(vec!["file", "name", "tolerance", "width", "outputs", "min_psnr"]), value()), 0..4), 0..4),
    ) {
        let mut t = String::from("[defaults]\n");
        for (k, v) in defaults {
            t.push_str(&format!("{k} = {v}\n"));
        }
        for s in scenes {
            t.push_str("[[scenes]]\n");
            for (k, v) in s {
                t.push_str(&format!("{k} = {v}\n"));
            }
        }
        let file = Path::new("/nonexistent-prop-dir/suite.toml");
        match ambit::regress::suite::parse_suite(&t, file) {
            // The scene files do not exist, so no suite can load.
            Ok(s) => prop_assert!(false, "loaded {s:?}"),
            Err(e) => one_line_naming(&e.to_string(), "/nonexistent-prop-dir/suite.toml")?,
        }
    }

    #[test]
    fn ktx_readers_never_panic(kind in 0u8..2, header in prop::collection::vec(any::<u32>(), 24), tail in prop::collection::vec(any::<u8>(), 0..512), small in 1u32..5) {
        let mut b: Vec<u8> = if kind == 0 {
            vec![0xAB, b'K', b'T', b'X', b' ', b'1', b'1', 0xBB, b'\r', b'\n', 0x1A, b'\n']
        } else {
            vec![0xAB, b'K', b'T', b'X', b' ', b'2', b'0', 0xBB, b'\r', b'\n', 0x1A, b'\n']
        };
        for (i, v) in header.iter().enumerate() {
            // Half the time plausible sizes, so the readers get past their header checks.
            let v = match i {
                _ if v % 2 == 0 => *v,
                0 if kind == 0 => 0x0403_0201,
                4 if kind == 0 => 0x8C3A,
                0 => [109, 97, 122][(*v as usize / 2) % 3],
                6 | 7 if kind == 0 => small,
                2 | 3 => small,
                10 if kind == 0 => 6,
                6 => 6,
                _ => v % 4,
            };
            b.extend(v.to_le_bytes());
        }
        b.extend(tail);
        let r = if kind == 0 { ambit::lighting::io::ktx::read_ktx1(&b) } else { ambit::lighting::io::ktx::read_ktx2(&b) };
        match r {
            Ok(c) => {
                prop_assert!(c.size >= 1);
                for f in &c.faces {
                    prop_assert_eq!(f.len(), (c.size * c.size) as usize);
                }
            }
            Err(e) => {
                let e = e.to_string();
                prop_assert!(!e.contains('\n') && !e.is_empty())
            }
        }
    }

    #[test]
    fn hdr_and_exr_loaders_never_panic(
        w in 0u64..40, h in 0u64..40, big in any::<bool>(),
        data in prop::collection::vec(any::<u8>(), 0..2048),
        exr in any::<bool>(),
    ) {
        let dir = temp_dir("hdr");
        let path = if exr {
            // A real EXR, cut and overwritten at random places.
            let p = dir.join(format!("p{w}x{h}.exr"));
            let f = ambit::frame::Frame::filled(w.max(1) as u32, h.max(1) as u32, glam::Vec4::splat(0.25));
            f.save_exr(&p).unwrap();
            let mut bytes = std::fs::read(&p).unwrap();
            for (k, d) in data.iter().enumerate().take(8) {
                let at = (*d as usize * 31 + k * 97) % bytes.len();
                bytes[at] ^= d | 1;
            }
            bytes.truncate(bytes.len() * (w as usize + 1) / 41 + 1);
            std::fs::write(&p, bytes).unwrap();
            p
        } else {
            let (hw, hh) = if big { (w << 24, h << 24) } else { (w, h) };
            let mut bytes = format!("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {hh} +X {hw}\n").into_bytes();
            bytes.extend(&data);
            let p = dir.join(format!("p{hw}x{hh}.hdr"));
            std::fs::write(&p, bytes).unwrap();
            p
        };
        match ambit::lighting::io::load(&path) {
            Ok(img) => {
                let env = img.environment();
                prop_assert!(!env.is_empty());
                prop_assert!(env.iter().all(|s| s.radiance.is_finite()));
            }
            Err(e) => one_line_naming(&e.to_string(), &path.display().to_string())?,
        }
    }

    #[test]
    fn gltf_import_loads_or_fails_naming_the_file(
        cut in 0usize..2000,
        flips in prop::collection::vec((any::<usize>(), any::<u8>()), 0..6),
        glb in any::<bool>(),
    ) {
        let (name, bytes) = if glb { ("m.glb", glb_bytes()) } else { ("m.gltf", GLTF.as_bytes().to_vec()) };
        let mut bytes = bytes;
        for (at, v) in flips {
            let n = bytes.len();
            bytes[at % n] = v;
        }
        bytes.truncate(bytes.len().min(cut.max(1) * 4));
        let dir = temp_dir("gltf");
        let path = dir.join(name);
        std::fs::write(&path, &bytes).unwrap();
        match ambit::scene::gltf_import::load_gltf(&path) {
            Ok(g) => {
                for o in &g.objects {
                    prop_assert_eq!(o.mesh.positions.len(), o.mesh.normals.len());
                    prop_assert!(o.mesh.indices.iter().all(|&i| (i as usize) < o.mesh.positions.len()));
                }
            }
            Err(e) => one_line_naming(&e.to_string(), &path.display().to_string())?,
        }
    }
}

/// One triangle with an embedded buffer (positions, then u16 indices).
const GLTF: &str = r#"{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],
"nodes":[{"mesh":0,"translation":[0,0,-1]}],
"meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],
"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
{"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}],
"bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":6}],
"buffers":[{"byteLength":42,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIA"}]}"#;

/// The same triangle as a GLB with a BIN chunk.
fn glb_bytes() -> Vec<u8> {
    let json = GLTF
        .replace(r#","uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIA""#, "");
    let mut json = json.into_bytes();
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    let mut bin: Vec<u8> = Vec::new();
    for v in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        bin.extend(v.to_le_bytes());
    }
    for i in [0u16, 1, 2] {
        bin.extend(i.to_le_bytes());
    }
    bin.extend([0, 0]);
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut b = b"glTF".to_vec();
    b.extend(2u32.to_le_bytes());
    b.extend((total as u32).to_le_bytes());
    b.extend((json.len() as u32).to_le_bytes());
    b.extend(0x4E4F_534Au32.to_le_bytes());
    b.extend(&json);
    b.extend((bin.len() as u32).to_le_bytes());
    b.extend(0x004E_4942u32.to_le_bytes());
    b.extend(&bin);
    b
}

/// The unmutated inputs load (so the properties above exercise real parsing).
#[test]
fn the_seeds_load() {
    let dir = temp_dir("seeds");
    for (name, bytes) in [("t.gltf", GLTF.as_bytes().to_vec()), ("t.glb", glb_bytes())] {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        let g = ambit::scene::gltf_import::load_gltf(&p).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(g.objects.len(), 1);
        assert_eq!(g.objects[0].mesh.indices, vec![0, 1, 2]);
    }
}
