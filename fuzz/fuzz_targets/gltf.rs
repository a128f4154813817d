//! glTF import: any bytes (as .gltf JSON or .glb) give a scene or an error naming the file;
//! the importer's own panic guard must never be what catches it.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("ambit-fuzz-gltf-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let ext = if data.starts_with(b"glTF") {
        "glb"
    } else {
        "gltf"
    };
    let path = dir.join(format!("input.{ext}"));
    std::fs::write(&path, data).expect("write the input");
    if let Err(e) = ambit::scene::gltf_import::load_gltf(&path) {
        let msg = e.to_string();
        assert!(msg.starts_with(&path.display().to_string()), "{msg}");
        assert!(!msg.contains("panicked"), "{msg}");
        assert!(!msg.contains('\n'), "{msg}");
    }
});
