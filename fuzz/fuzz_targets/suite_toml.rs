//! Suite files: any text parses to a suite or a one-line error naming the file.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let file = Path::new("/nonexistent-fuzz-dir/suite.toml");
    if let Err(e) = ambit::regress::suite::parse_suite(text, file) {
        let msg = e.to_string();
        assert!(msg.starts_with("/nonexistent-fuzz-dir/suite.toml"), "{msg}");
        assert!(!msg.contains('\n'), "{msg}");
    }
});
