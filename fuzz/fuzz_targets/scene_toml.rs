//! Scene files: any text parses to a scene or a one-line error naming the file.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let file = Path::new("fuzz.toml");
    // Relative mesh/environment paths resolve into an empty folder: nothing is read.
    if let Err(e) = ambit::scene::parse_scene(text, file, Path::new("/nonexistent-fuzz-dir"))
        .and_then(|d| d.resolve())
    {
        let msg = e.to_string();
        assert!(msg.starts_with("fuzz.toml"), "{msg}");
        assert!(!msg.contains('\n'), "{msg}");
    }
});
