//! Environment loaders: KTX 1/2 from bytes, and .hdr/.exr through a file: a finite map or an
//! error, never a panic, never an allocation the input's size does not justify.
#![no_main]
use libfuzzer_sys::fuzz_target;

use ambit::lighting::io::ktx;

fuzz_target!(|data: &[u8]| {
    if let Ok(c) = ktx::read_ktx1(data) {
        assert!(c
            .faces
            .iter()
            .all(|f| f.len() == (c.size * c.size) as usize));
    }
    if let Ok(c) = ktx::read_ktx2(data) {
        assert!(c
            .faces
            .iter()
            .all(|f| f.len() == (c.size * c.size) as usize));
    }
    let dir = std::env::temp_dir().join(format!("ambit-fuzz-env-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let ext = match data.first() {
        Some(b'#') => "hdr",
        Some(0x76) => "exr",
        Some(0xAB) => "ktx",
        _ => return,
    };
    let path = dir.join(format!("input.{ext}"));
    std::fs::write(&path, data).expect("write the input");
    match ambit::lighting::io::load(&path) {
        Ok(img) => {
            let env = img.environment();
            assert!(env.iter().all(|s| s.radiance.is_finite()));
        }
        Err(e) => assert!(e.to_string().starts_with(&path.display().to_string())),
    }
});
