//! Locating the shared test data (`../shared/data`, or `$AMBIT_TEST_DATA`).
//!
//! Tests that need the data call [`dir`]: where it is absent they are skipped with a message,
//! except when `CI=true`, where a missing data folder is a failure.
#![forbid(unsafe_code)]

use std::path::PathBuf;

/// The shared data folder, or `None` (after printing why) when it is absent outside CI.
///
/// # Panics
/// When the folder is absent and the environment variable `CI` is `true`.
pub fn dir() -> Option<PathBuf> {
    let path = std::env::var_os("AMBIT_TEST_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data"));
    if path.join("README.md").is_file() {
        return Some(path);
    }
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!(
            "test data not found at {} (set AMBIT_TEST_DATA); required when CI=true",
            path.display()
        );
    }
    eprintln!(
        "skipped: test data not found at {} (set AMBIT_TEST_DATA)",
        path.display()
    );
    None
}
