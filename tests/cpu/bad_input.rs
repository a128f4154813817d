//! Bad input at scale: the Khronos glTF-Validator corpus, malformed environments (HDR, EXR,
//! KTX 1/2), mutated scene files. Every input either loads or is rejected with one line that
//! names the file and the reason; nothing panics, hangs or writes anything.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use ambit::lighting::io;
use ambit::scene::gltf_import::load_gltf;

fn temp_dir(name: &str) -> ambit::testdata::Scratch {
    ambit::testdata::Scratch::new(&format!("bad-{name}"))
}

/// Runs `f` on another thread; fails the test when it takes longer than `limit` (a hang).
fn within<T: Send + 'static>(
    what: &str,
    limit: Duration,
    f: impl FnOnce() -> T + Send + 'static,
) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(limit)
        .unwrap_or_else(|_| panic!("{what}: no answer within {limit:?} (hang?)"))
}

fn gltf_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let p = entry.path();
        if p.is_dir() {
            gltf_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "gltf" || e == "glb") {
            out.push(p);
        }
    }
}

/// A short class for an error reason: its first words (digits masked as `N`) up to the
/// first quoted name or path, so that counts group alike rejections.
fn reason_class(reason: &str) -> String {
    let mut words = Vec::new();
    for w in reason.split_whitespace() {
        if w.chars().any(|c| c == '"' || c == '/' || c == '`') || words.len() == 4 {
            break;
        }
        let masked = w.replace(|c: char| c.is_ascii_digit(), "N");
        words.push(masked.trim_end_matches([':', ',', '(']).to_owned());
        if w.ends_with(':') || w.ends_with(',') {
            break;
        }
    }
    words.join(" ")
}

/// Files the validator reports error-free whose scene draws a mesh that reads `buffers[0]`,
/// a buffer with no `uri` in a `.gltf`: its bytes exist nowhere (the validator checks the
/// JSON's structure, not that data is supplied), so no loader can draw them. They must be
/// rejected for exactly that reason, naming the buffer; every other valid file must load.
const VALID_BUT_DATA_MISSING: [&str; 2] = ["root/named_objects.gltf", "root/unused_objects.gltf"];

/// Every file of the validator's test corpus loads (required when the validator reports no
/// error) or is rejected with one line naming the file; counts by reason are printed.
#[test]
fn khronos_validator_corpus_loads_or_is_rejected_by_reason() {
    let Some(data) = ambit::testdata::dir() else {
        return;
    };
    let mut files = Vec::new();
    gltf_files(&data.join("khronos-gltf-validator/test"), &mut files);
    files.sort();
    assert_eq!(files.len(), 372, "the corpus has 372 files");
    let mut by_reason: BTreeMap<String, usize> = BTreeMap::new();
    let (mut loaded, mut rejected, mut valid) = (0, 0, 0);
    let (mut valid_loaded, mut missing_data_rejected) = (0, 0);
    let mut failures = Vec::new();
    for path in files {
        let report: Option<serde_json::Value> =
            std::fs::read_to_string(format!("{}.report.json", path.display()))
                .ok()
                .and_then(|t| serde_json::from_str(&t).ok());
        let errors = report
            .as_ref()
            .and_then(|r| r["issues"]["numErrors"].as_u64())
            .expect("every corpus file has a report");
        valid += usize::from(errors == 0);
        let p = path.clone();
        let outcome = within(
            &path.display().to_string(),
            Duration::from_secs(20),
            move || load_gltf(&p),
        );
        match outcome {
            Ok(_) => {
                loaded += 1;
                valid_loaded += usize::from(errors == 0);
            }
            Err(e) => {
                rejected += 1;
                let text = e.to_string();
                *by_reason.entry(reason_class(&e.reason)).or_default() += 1;
                let data_missing = VALID_BUT_DATA_MISSING.iter().any(|k| path.ends_with(k));
                if data_missing {
                    missing_data_rejected += 1;
                    if e.field != "buffers[0]" || !e.reason.starts_with("has no uri") {
                        failures.push(format!("not rejected for its uri-less buffer: {text}"));
                    }
                } else if errors == 0 {
                    failures.push(format!("valid per the validator, not loaded: {text}"));
                }
                if e.file != path
                    || !text.starts_with(&path.display().to_string())
                    || text.contains('\n')
                    || text.contains("panicked")
                    || e.reason.is_empty()
                {
                    failures.push(format!("not a one-line error naming the file: {text}"));
                }
            }
        }
    }
    eprintln!(
        "khronos glTF-Validator corpus: {loaded} loaded, {rejected} rejected ({valid} valid per \
         the validator: all loaded but the {missing_data_rejected} whose drawn buffer has no data)"
    );
    for (reason, n) in &by_reason {
        eprintln!("  {n:4}  {reason}");
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert_eq!(loaded + rejected, 372);
    assert_eq!(missing_data_rejected, VALID_BUT_DATA_MISSING.len());
    assert_eq!(
        valid_loaded,
        valid - VALID_BUT_DATA_MISSING.len(),
        "every other valid file loads"
    );
}

// ---------------------------------------------------------------------------------------------
// Environments.

/// A flat (uncompressed) Radiance HDR of `w × h` grey texels with `header_w × header_h` in
/// its header.
fn hdr_bytes(w: u32, h: u32, header_w: u64, header_h: u64) -> Vec<u8> {
    let mut b =
        format!("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {header_h} +X {header_w}\n").into_bytes();
    for _ in 0..w * h {
        b.extend([128, 128, 128, 129]);
    }
    b
}

fn ktx1_bytes(n: u32, image_size: u32, texels: usize) -> Vec<u8> {
    let mut b = vec![
        0xAB, b'K', b'T', b'X', b' ', b'1', b'1', 0xBB, b'\r', b'\n', 0x1A, b'\n',
    ];
    // endianness, glType, glTypeSize, glFormat, glInternalFormat, glBaseInternalFormat,
    // width, height, depth, layers, faces, mips, kv bytes
    for v in [
        0x0403_0201u32,
        0x8C3B,
        4,
        0x1907,
        0x8C3A,
        0x1907,
        n,
        n,
        0,
        0,
        6,
        1,
        0,
    ] {
        b.extend(v.to_le_bytes());
    }
    b.extend(image_size.to_le_bytes());
    // 1.0 in each channel of R11G11B10F.
    let one = (15u32 << 6) | ((15u32 << 6) << 11) | ((15u32 << 5) << 22);
    for _ in 0..texels {
        b.extend(one.to_le_bytes());
    }
    b
}

fn ktx2_bytes(n: u32, texels: &[[f32; 4]], level_len: u64) -> Vec<u8> {
    let mut b = vec![
        0xAB, b'K', b'T', b'X', b' ', b'2', b'0', 0xBB, b'\r', b'\n', 0x1A, b'\n',
    ];
    for v in [109u32, 4, n, n, 0, 0, 6, 1, 0] {
        b.extend(v.to_le_bytes());
    }
    b.extend([0u8; 32]);
    for v in [104u64, level_len, level_len] {
        b.extend(v.to_le_bytes());
    }
    for t in texels {
        for c in t {
            b.extend(c.to_le_bytes());
        }
    }
    b
}

/// Checks that loading `path` fails with one line naming it and containing `needle`, fast.
fn rejects(path: &Path, needle: &str) {
    let p = path.to_path_buf();
    let r = within(
        &path.display().to_string(),
        Duration::from_secs(20),
        move || io::load(&p).map(|_| ()),
    );
    let e = r.expect_err(&format!("{} loaded", path.display()));
    let text = e.to_string();
    assert!(text.starts_with(&path.display().to_string()), "{text}");
    assert!(!text.contains('\n'), "{text}");
    assert!(
        text.contains(needle),
        "{}: missing {needle:?} in {text}",
        path.display()
    );
}

#[test]
fn malformed_environments_are_rejected_naming_file_and_reason() {
    let dir = temp_dir("env");
    let write = |name: &str, bytes: &[u8]| {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    };
    // The well-formed versions load, so the rejections below are about the damage.
    let good_hdr = hdr_bytes(8, 4, 8, 4);
    io::load(&write("good.hdr", &good_hdr)).expect("good HDR");
    let one_face = 4 * 4;
    let good_ktx1 = ktx1_bytes(4, 4 * one_face as u32, 6 * one_face);
    io::load(&write("good.ktx", &good_ktx1)).expect("good KTX1");
    let texels = vec![[0.5f32, 0.25, 1.0, 1.0]; 6 * 9];
    let good_ktx2 = ktx2_bytes(3, &texels, 6 * 9 * 16);
    io::load(&write("good.ktx2", &good_ktx2)).expect("good KTX2");
    let good_exr = dir.join("good.exr");
    ambit::frame::Frame::filled(8, 4, glam::Vec4::splat(0.5))
        .save_exr(&good_exr)
        .unwrap();
    io::load(&good_exr).expect("good EXR");
    let exr = std::fs::read(&good_exr).unwrap();

    // Truncations at many points of every format.
    let mut count = 0;
    for (ext, bytes) in [
        ("hdr", &good_hdr),
        ("ktx", &good_ktx1),
        ("ktx2", &good_ktx2),
        ("exr", &exr),
    ] {
        let step = (bytes.len() / 23).max(1);
        for n in (0..bytes.len()).step_by(step) {
            rejects(&write(&format!("cut{n}.{ext}"), &bytes[..n]), "");
            count += 1;
        }
    }
    eprintln!("{count} truncated environments rejected");

    // Wrong sizes: headers that promise more than the file holds.
    rejects(
        &write("short.hdr", &hdr_bytes(8, 2, 8, 4)),
        "cannot read environment",
    );
    rejects(
        &write(
            "short.ktx",
            &ktx1_bytes(4, 4 * one_face as u32, 5 * one_face),
        ),
        "truncated",
    );
    rejects(
        &write("size.ktx", &ktx1_bytes(4, 12, 6 * one_face)),
        "imageSize 12",
    );
    rejects(
        &write("short.ktx2", &ktx2_bytes(3, &texels[..40], 6 * 9 * 16)),
        "truncated",
    );
    rejects(
        &write("len.ktx2", &ktx2_bytes(3, &texels, 100)),
        "level 0 holds 100 bytes",
    );
    // Absurd dimensions: rejected before any allocation they would imply.
    rejects(
        &write("huge.hdr", &hdr_bytes(8, 4, 1 << 20, 1 << 20)),
        "environment too large",
    );
    // Also within the own decoder's width range (8..=32767): 30000 × 10000 = 3·10⁸ samples,
    // starting like a run-length scanline of that width so that the own decoder (not only the
    // `image` fallback) must refuse the size before it reads the truncated data.
    let mut wide = hdr_bytes(0, 0, 30_000, 10_000);
    wide.extend([2, 2, (30_000u32 >> 8) as u8, 30_000u32 as u8]);
    rejects(&write("wide.hdr", &wide), "environment too large");
    rejects(&write("zero.hdr", &hdr_bytes(0, 0, 0, 0)), "");
    rejects(
        &write("huge.ktx", &ktx1_bytes(16384, 1 << 30, 16)),
        "environment too large",
    );
    rejects(
        &write("vast.ktx", &ktx1_bytes(u32::MAX, 0, 16)),
        "environment too large",
    );
    rejects(
        &write("vast.ktx2", &ktx2_bytes(u32::MAX, &texels, u64::MAX)),
        "environment too large",
    );
    rejects(
        &write("huge.ktx2", &ktx2_bytes(16384, &texels, 6 << 32)),
        "environment too large",
    );
    // NaN and infinite texels name the texel.
    let mut nan = texels.clone();
    nan[9 * 2 + 4][1] = f32::NAN;
    rejects(
        &write("nan.ktx2", &ktx2_bytes(3, &nan, 6 * 9 * 16)),
        "face +Y texel (1, 1)",
    );
    let mut f = ambit::frame::Frame::filled(8, 4, glam::Vec4::splat(0.5));
    f.pixels[8 + 3].x = f32::INFINITY;
    let inf_exr = dir.join("inf.exr");
    f.save_exr(&inf_exr).unwrap();
    rejects(&inf_exr, "pixel (3, 1)");
    f.pixels[8 + 3].x = f32::NAN;
    f.save_exr(&inf_exr).unwrap();
    rejects(&inf_exr, "non-finite");
    // Not an environment at all.
    rejects(&write("text.hdr", b"hello"), "cannot read environment");
    rejects(&write("text.ktx", b"hello"), "not a KTX file");
    rejects(
        &write("env.tiff", b"II*\0"),
        "unsupported environment extension",
    );
}

/// A scene whose environment is broken fails naming the scene file, the field and the
/// environment's own error; the CLI does the same in one line with exit status 1.
#[test]
fn scenes_with_broken_environments_name_both_files() {
    let dir = temp_dir("scene-env");
    std::fs::write(dir.join("bad.ktx2"), b"\xABKTX 20\xBB\r\n\x1A\nxx").unwrap();
    let scene = dir.join("s.toml");
    std::fs::write(
        &scene,
        "[camera]\nprojection = \"perspective\"\nposition = [0.0, 0.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\nfov_y_degrees = 40.0\n[ambient]\nmodel = \"sh9\"\nenvironment = \"bad.ktx2\"\n",
    )
    .unwrap();
    let e = ambit::scene::load_scene(&scene).unwrap_err().to_string();
    assert!(e.starts_with(&scene.display().to_string()), "{e}");
    assert!(
        e.contains("ambient.environment") && e.contains("bad.ktx2"),
        "{e}"
    );
    assert!(!e.contains('\n'));
    let out = dir.join("f.png");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_ambit"))
        .env("AMBIT_VALIDATION", "off")
        .arg("render")
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("bad.ktx2"), "{err}");
    assert!(!out.exists());
}

// ---------------------------------------------------------------------------------------------
// Scene files.

/// Truncations and byte flips of every sample scene: each parses or fails with one line
/// naming the file; none panics.
#[test]
fn mutated_sample_scenes_load_or_fail_in_one_line() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("samples/scenes");
    let mut entries: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    entries.sort();
    let file = Path::new("mutated.toml");
    let (mut ok, mut failed) = (0, 0);
    for path in entries {
        let text = std::fs::read_to_string(&path).unwrap();
        if text.contains("shared/data") {
            // The referenced files load slowly; the structure is what is mutated here.
            continue;
        }
        let bytes = text.as_bytes();
        // A scene that loads an image reads and resamples it at every resolve: those are cut
        // at every 4th position only (the image loaders have their own corpus above).
        let stride = if text.contains("environment =") { 4 } else { 1 };
        let mut variants: Vec<Vec<u8>> = (0..bytes.len())
            .step_by(17 * stride)
            .map(|n| bytes[..n].to_vec())
            .collect();
        for at in (0..bytes.len()).step_by(13 * stride) {
            for flip in [b'=', b'[', b'"', b'-', b'9', b'\n', b'x'] {
                let mut v = bytes.to_vec();
                v[at] = flip;
                variants.push(v);
            }
        }
        for v in variants {
            let Ok(t) = String::from_utf8(v) else {
                continue;
            };
            match ambit::scene::parse_scene(&t, file, &dir).and_then(|d| d.resolve()) {
                Ok(_) => ok += 1,
                Err(e) => {
                    failed += 1;
                    let m = e.to_string();
                    assert!(m.starts_with("mutated.toml"), "{m}");
                    assert!(!m.contains('\n'), "{m}");
                    assert!(!e.reason.is_empty(), "{m}");
                }
            }
        }
    }
    eprintln!("mutated scene files: {ok} loaded, {failed} rejected");
    assert!(failed > ok, "{failed} rejected, {ok} loaded");
}
