//! What every command-line test file needs: the `ambit` executable with the validation layer
//! required, and a fresh temporary folder per test.

use std::path::Path;
use std::process::Command;

pub use ambit::testdata::Scratch;

/// `ambit`, built for these tests, requiring the validation layer, on the default device.
pub fn ambit() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_ambit"));
    c.env_remove("AMBIT_DEVICE")
        .env("AMBIT_VALIDATION", "require");
    c
}

/// A fresh, empty folder `ambit-FILE-NAME-PID` in the temporary folder, `FILE` being the
/// calling test file's name (so that two files' tests of the same name never share one),
/// removed when the test ends.
#[track_caller]
pub fn temp_dir(name: &str) -> Scratch {
    let file = Path::new(std::panic::Location::caller().file())
        .file_stem()
        .map_or_else(|| "cli".into(), |s| s.to_string_lossy().into_owned());
    Scratch::new(&format!("{file}-{name}"))
}
