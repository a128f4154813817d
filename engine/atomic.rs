//! Atomic file writes: every file ambit writes (images, reports, goldens, JSON, charts) goes
//! through [`write_with`] or [`write()`].
//!
//! The bytes go to a temporary file in the destination's own folder (so the final rename
//! never crosses a file system), which is flushed to disk (`fsync`) and then renamed over the
//! destination. A reader, an interrupted run or a failed encoder therefore sees the old file
//! or the whole new one, never a part; on failure the temporary file is removed and the
//! destination is left as it was.
//!
//! Missing folders on the way to the destination are created (every output flag of the
//! command line creates the folders it needs); [`check_destination`] tells before long work
//! whether a destination can be written at all.
//!
//! The temporary file is `.ambit-PID-N.NAME` beside `NAME`: hidden, unique per process and
//! call, and ending in the destination's own extension, for writers that pick the format
//! from the file name (plotters, `image::save`).
#![forbid(unsafe_code)]

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// The temporary files being written now, for [`remove_temporaries`].
static IN_FLIGHT: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Removes the temporary files of writes in progress (the command line calls this on SIGINT
/// before it exits): their destinations stay as they were.
pub fn remove_temporaries() {
    let list = IN_FLIGHT.lock().unwrap_or_else(|p| p.into_inner());
    for tmp in list.iter() {
        let _ = std::fs::remove_file(tmp);
    }
}

fn track(tmp: &Path, on: bool) {
    let mut list = IN_FLIGHT.lock().unwrap_or_else(|p| p.into_inner());
    if on {
        list.push(tmp.to_owned());
    } else {
        list.retain(|t| t != tmp);
    }
}

/// Writing a file failed; nothing was written to [`WriteError::path`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}: cannot write: {cause} ({})", path.display(), remedy(cause))]
pub struct WriteError {
    /// The destination.
    pub path: PathBuf,
    /// What failed: the operating system's or the encoder's message.
    pub cause: String,
}

/// What to do about a failed write, read from the operating system's message in `cause`
/// (the encoders pass on only its text): a full disk, a read-only file system, a missing
/// permission and a folder gone are each named; anything else gets the general advice.
pub fn remedy(cause: &str) -> &'static str {
    // Linux's error numbers, as `std::io::Error` prints them: ENOSPC, EDQUOT, EROFS, EACCES,
    // EPERM, ENOENT.
    const REMEDIES: [(&[&str], &str); 4] = [
        (
            &["(os error 28)", "(os error 122)"],
            "the disk is full: free space or write elsewhere",
        ),
        (
            &["(os error 30)"],
            "the file system is read-only: write elsewhere",
        ),
        (
            &["(os error 13)", "(os error 1)"],
            "no permission to write in that folder",
        ),
        (
            &["(os error 2)"],
            "the folder was removed while writing: run again",
        ),
    ];
    REMEDIES
        .iter()
        .find(|(codes, _)| codes.iter().any(|c| cause.contains(c)))
        .map_or("check that the folder exists and is writable", |(_, r)| r)
}

/// Why a file cannot be written where asked: checked before long work starts, so that a run
/// does not fail at its end.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DestinationError {
    /// A file stands where a folder on the way to the destination must be.
    #[error("{}: {} is a file, not a folder (remove it or choose another path)", path.display(), folder.display())]
    NotAFolder {
        /// The destination.
        path: PathBuf,
        /// The file in the way.
        folder: PathBuf,
    },
    /// The destination is a folder.
    #[error("{}: is a folder, expected a file name", path.display())]
    IsFolder {
        /// The destination.
        path: PathBuf,
    },
}

/// Whether a file can be created at `path`: `path` is not a folder, and its nearest existing
/// ancestor is a folder (the missing ones are created on writing).
pub fn check_destination(path: &Path) -> Result<(), DestinationError> {
    let mut folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    while !folder.exists() {
        match folder.parent() {
            Some(p) if !p.as_os_str().is_empty() => folder = p,
            _ => break,
        }
    }
    if folder.exists() && !folder.is_dir() {
        return Err(DestinationError::NotAFolder {
            path: path.to_owned(),
            folder: folder.to_owned(),
        });
    }
    if path.is_dir() {
        return Err(DestinationError::IsFolder {
            path: path.to_owned(),
        });
    }
    Ok(())
}

/// Whether a write may make the destination's folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Folder {
    /// Made (with its parents) when missing: outputs the caller names.
    Create,
    /// Must exist: a folder removed while a run writes into it (a suite's goldens) is an
    /// error naming the cause, not made again with part of its files.
    MustExist,
}

/// Writes `bytes` to `path` atomically.
pub fn write(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    write_in(path, Folder::Create, bytes)
}

/// [`write()`], with the folder rule given.
pub fn write_in(path: &Path, folder: Folder, bytes: &[u8]) -> Result<(), WriteError> {
    write_with_in(path, folder, |tmp| {
        std::fs::write(tmp, bytes).map_err(|e| e.to_string())
    })
}

/// Lets `write` fill a temporary sibling of `path` (it receives the temporary path, which
/// ends in `path`'s extension), then flushes it to disk and renames it into place.
pub fn write_with(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), WriteError> {
    write_with_in(path, Folder::Create, write)
}

/// [`write_with`], with the folder rule given.
pub fn write_with_in(
    path: &Path,
    folder: Folder,
    write: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), WriteError> {
    let _t = crate::timings::phase("write file");
    let fail = |cause: String| WriteError {
        path: path.to_owned(),
        cause,
    };
    let tmp = temporary_sibling(path).ok_or_else(|| fail("not a file name".into()))?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        match folder {
            Folder::Create => std::fs::create_dir_all(dir)
                .map_err(|e| fail(format!("creating the folder: {e}")))?,
            Folder::MustExist if !dir.is_dir() => {
                return Err(fail(format!(
                    "the folder is gone: {}",
                    std::io::Error::from_raw_os_error(2)
                )))
            }
            Folder::MustExist => {}
        }
    }
    // Probe writability first, so that the error names the real cause (a missing folder, a
    // read-only one) rather than whatever the encoder makes of it.
    track(&tmp, true);
    let result = std::fs::File::create(&tmp)
        .map_err(|e| e.to_string())
        .and_then(|_| write(&tmp))
        .and_then(|()| sync(&tmp).map_err(|e| format!("flushing to disk: {e}")))
        .and_then(|()| std::fs::rename(&tmp, path).map_err(|e| e.to_string()));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    track(&tmp, false);
    result.map_err(fail)?;
    // The rename itself is durable once the folder is flushed; a folder that cannot be
    // opened for that (some file systems) still holds the complete file.
    if let Some(dir) = path.parent() {
        let dir = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

/// `.ambit-PID-N.NAME` beside `path`, or `None` when `path` has no file name.
fn temporary_sibling(path: &Path) -> Option<PathBuf> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = path.file_name()?;
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut tmp = OsString::from(format!(".ambit-{}-{n}.", std::process::id()));
    tmp.push(name);
    Some(path.with_file_name(tmp))
}

fn sync(path: &Path) -> std::io::Result<()> {
    std::fs::OpenOptions::new()
        .write(true)
        .open(path)?
        .sync_all()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> crate::testdata::Scratch {
        crate::testdata::Scratch::new(&format!("atomic-{name}"))
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn writes_replace_the_file_whole_and_leave_nothing_beside_it() {
        let dir = temp_dir("replace");
        let path = dir.join("out.json");
        write(&path, b"first").unwrap();
        write(&path, b"second, longer").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"second, longer");
        assert_eq!(names(&dir), ["out.json"]);
    }

    #[test]
    fn a_failed_writer_leaves_the_old_file_and_no_temporary() {
        let dir = temp_dir("fail");
        let path = dir.join("report.txt");
        write(&path, b"old").unwrap();
        let err = write_with(&path, |tmp| {
            std::fs::write(tmp, b"half").unwrap();
            Err("encoder gave up".into())
        })
        .unwrap_err();
        assert_eq!(err.path, path);
        assert_eq!(err.cause, "encoder gave up");
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        assert_eq!(names(&dir), ["report.txt"]);
    }

    #[test]
    fn the_temporary_keeps_the_extension_and_lives_in_the_same_folder() {
        let dir = temp_dir("ext");
        let path = dir.join("pareto.png");
        let mut seen = None;
        write_with(&path, |tmp| {
            seen = Some(tmp.to_owned());
            std::fs::write(tmp, b"x").map_err(|e| e.to_string())
        })
        .unwrap();
        let tmp = seen.unwrap();
        assert_eq!(tmp.parent(), Some(dir.as_path()));
        assert_eq!(tmp.extension().unwrap(), "png");
        assert!(tmp
            .file_name()
            .unwrap()
            .to_string_lossy()
            .starts_with(".ambit-"));
        assert!(!tmp.exists());
    }

    #[test]
    fn missing_folders_are_created_and_a_file_in_the_way_is_named() {
        let dir = temp_dir("missing");
        let path = dir.join("no/such/folder/f.png");
        write(&path, b"x").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"x");
        assert_eq!(names(path.parent().unwrap()), ["f.png"]);
        std::fs::write(dir.join("file"), b"").unwrap();
        let blocked = dir.join("file/sub/f.png");
        let text = write(&blocked, b"x").unwrap_err().to_string();
        assert!(
            text.starts_with(&format!("{}: cannot write: ", blocked.display())),
            "{text}"
        );
        assert_eq!(names(&dir), ["file", "no"]);
    }

    #[test]
    fn destinations_are_checked_before_writing() {
        let dir = temp_dir("dest");
        assert_eq!(check_destination(&dir.join("f.json")), Ok(()));
        assert_eq!(check_destination(Path::new("relative.json")), Ok(()));
        assert_eq!(
            check_destination(&dir.join("missing/deeper/f.json")),
            Ok(())
        );
        std::fs::write(dir.join("file"), b"").unwrap();
        let deep = dir.join("file/missing/f.json");
        let e = check_destination(&deep).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "{}: {} is a file, not a folder (remove it or choose another path)",
                deep.display(),
                dir.join("file").display()
            )
        );
        assert_eq!(
            check_destination(&dir),
            Err(DestinationError::IsFolder { path: dir.clone() })
        );
    }

    #[test]
    fn the_remedy_names_the_operating_systems_cause() {
        let os = |code| std::io::Error::from_raw_os_error(code).to_string();
        assert_eq!(
            remedy(&os(28)),
            "the disk is full: free space or write elsewhere"
        );
        assert_eq!(remedy(&format!("encoding: {}", os(122))), remedy(&os(28)));
        assert_eq!(
            remedy(&os(30)),
            "the file system is read-only: write elsewhere"
        );
        assert_eq!(remedy(&os(13)), "no permission to write in that folder");
        assert_eq!(remedy(&os(1)), remedy(&os(13)));
        assert_eq!(
            remedy(&os(2)),
            "the folder was removed while writing: run again"
        );
        // Neighbouring codes are not mistaken for these.
        for code in [12, 20, 21, 27, 29, 31] {
            assert_eq!(
                remedy(&os(code)),
                "check that the folder exists and is writable",
                "{}",
                os(code)
            );
        }
        let e = WriteError {
            path: PathBuf::from("/full/f.png"),
            cause: os(28),
        };
        assert_eq!(
            e.to_string(),
            "/full/f.png: cannot write: No space left on device (os error 28) \
             (the disk is full: free space or write elsewhere)"
        );
    }

    #[test]
    fn a_path_without_a_file_name_is_refused() {
        let err = write(Path::new("/"), b"x").unwrap_err();
        assert_eq!(err.cause, "not a file name");
    }
}
