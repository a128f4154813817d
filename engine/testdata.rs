//! Test support: the shared test data (`../shared/data`, or `$AMBIT_TEST_DATA`) and scratch
//! folders.
//!
//! Tests that need the data call [`dir`]: where it is absent they are skipped with a message,
//! except when `CI=true`, where a missing data folder is a failure. Tests that write files
//! write them into a [`Scratch`] folder, which is removed when the test ends.
#![forbid(unsafe_code)]

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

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

/// A fresh, empty folder `ambit-NAME-PID` in the system's temporary folder, removed with
/// everything in it when dropped. A failing test (its thread panicking) keeps the folder for
/// a look and prints where it is.
#[derive(Debug)]
pub struct Scratch(PathBuf);

impl Scratch {
    /// Makes the folder, first removing what an earlier process of the same id left there.
    ///
    /// # Panics
    /// When the folder cannot be made.
    pub fn new(name: &str) -> Scratch {
        let path = std::env::temp_dir().join(format!("ambit-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path)
            .unwrap_or_else(|e| panic!("cannot make {}: {e}", path.display()));
        Scratch(path)
    }

    /// `path` (inside this folder) holding the folder alive: what a helper returns when its
    /// caller needs one file it made, not the folder.
    pub fn holding(self, path: PathBuf) -> ScratchPath {
        ScratchPath {
            path,
            _folder: self,
        }
    }
}

impl std::ops::Deref for Scratch {
    type Target = PathBuf;
    fn deref(&self) -> &PathBuf {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<OsStr> for Scratch {
    fn as_ref(&self) -> &OsStr {
        self.0.as_os_str()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("kept for a look: {}", self.0.display());
        } else {
            // Best effort: a test may have left a read-only folder inside (its faults).
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// A path that keeps its [`Scratch`] folder alive ([`Scratch::holding`]).
#[derive(Debug)]
pub struct ScratchPath {
    path: PathBuf,
    _folder: Scratch,
}

impl std::ops::Deref for ScratchPath {
    type Target = PathBuf;
    fn deref(&self) -> &PathBuf {
        &self.path
    }
}

impl AsRef<Path> for ScratchPath {
    fn as_ref(&self) -> &Path {
        &self.path
    }
}

impl AsRef<OsStr> for ScratchPath {
    fn as_ref(&self) -> &OsStr {
        self.path.as_os_str()
    }
}

#[cfg(test)]
mod tests {
    use super::Scratch;

    #[test]
    fn a_scratch_folder_is_fresh_and_gone_after_its_test() {
        let path = {
            let s = Scratch::new("testdata-self");
            assert!(s.is_dir());
            assert_eq!(
                std::fs::read_dir(&*s).unwrap().count(),
                0,
                "fresh and empty"
            );
            std::fs::create_dir_all(s.join("a/b")).unwrap();
            std::fs::write(s.join("a/b/c.txt"), b"x").unwrap();
            s.to_path_buf()
        };
        assert!(!path.exists(), "{} left behind", path.display());
        // A second one of the same name starts empty even over leftovers.
        std::fs::create_dir_all(path.join("stale")).unwrap();
        let again = Scratch::new("testdata-self");
        assert_eq!(std::fs::read_dir(&*again).unwrap().count(), 0);
        // A path it holds keeps it until the path goes.
        let file = again.join("f.txt");
        std::fs::write(&file, b"y").unwrap();
        let held = again.holding(file.clone());
        assert_eq!(std::fs::read(&*held).unwrap(), b"y");
        drop(held);
        assert!(!path.exists(), "{} left behind", path.display());
    }
}
