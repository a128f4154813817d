//! Offscreen regression rendering: suites of scenes with approved ("golden") images, the
//! policy that judges a new frame against its golden, and the reports people and CI read.
//!
//! [`run_suite`] (what the `ambit regress` command calls) drives these pieces: it loads a
//! [`suite::Suite`], renders each selected scene on one GPU renderer, calls [`judge`] with
//! the frame and the goldens, and writes what [`report`] makes. Everything but
//! [`run_suite`] is GPU-free, so it can be tested without a device.
//!
//! Invariants:
//! - Nothing in this module writes into a suite except [`write_goldens`] (for `--update`),
//!   and every file it writes goes through [`crate::atomic`] (temporary sibling, flushed, then
//!   renamed), so an interrupted run leaves each file either as it was or
//!   fully written.
//! - A missing golden is a failure, never a pass.
#![forbid(unsafe_code)]

pub mod intern;
pub mod report;
mod run;
pub mod suite;

pub use run::{run_suite, Observer, Outcome, RunError, RunOptions};

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::atomic::Folder;
use crate::compare::{compare, Report};
use crate::frame::{DisplayImage, Frame, FrameError, PngCompression};
use suite::{Entry, Suite};

/// How a scene came out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// The scene could not be loaded or rendered (the suite is broken).
    Error,
    /// A comparison failed or a golden is missing.
    Fail,
    Pass,
}

impl Status {
    pub fn label(self) -> &'static str {
        match self {
            Status::Error => "ERROR",
            Status::Fail => "FAIL",
            Status::Pass => "PASS",
        }
    }
}

/// How a scene's message starts when `--update` failed to write its goldens.
pub const UPDATE_FAILED: &str = "--update: ";

/// What `--update` did to a scene's goldens.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Update {
    /// The golden did not exist and was written.
    Added,
    /// The golden failed the policy and was rewritten.
    Updated,
}

/// The image files of one scene in a report folder, relative to it.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Images {
    pub golden: Option<String>,
    pub new: Option<String>,
    pub diff: Option<String>,
    pub reference: Option<String>,
    pub reference_diff: Option<String>,
}

/// The outcome of one scene; the `--json` file holds these (field names are stable).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SceneResult {
    pub name: String,
    pub scene: PathBuf,
    pub status: Status,
    /// One line per problem (missing golden, failed comparison, load error).
    pub messages: Vec<String>,
    pub width: u32,
    pub height: u32,
    /// Wall time of the GPU render and readback, milliseconds.
    pub render_ms: f64,
    pub policy: suite::Policy,
    /// New frame against `NAME.png`.
    pub golden: Option<Report>,
    /// New frame against `NAME.exr` (when the scene keeps an EXR golden).
    pub exr: Option<Report>,
    /// New frame against the CPU reference (with `--reference`).
    pub reference: Option<Report>,
    pub update: Option<Update>,
    pub images: Images,
}

impl SceneResult {
    /// A scene that could not be loaded or rendered.
    pub fn error(entry: &Entry, message: String) -> SceneResult {
        SceneResult {
            name: entry.name.clone(),
            scene: entry.scene.clone(),
            status: Status::Error,
            messages: vec![message],
            width: 0,
            height: 0,
            render_ms: 0.0,
            policy: entry.policy,
            golden: None,
            exr: None,
            reference: None,
            update: None,
            images: Images::default(),
        }
    }

    /// Why `--update` could not write this scene's goldens, if it could not (the message
    /// names the file and the cause).
    pub fn update_failure(&self) -> Option<&str> {
        self.messages
            .iter()
            .find_map(|m| m.strip_prefix(UPDATE_FAILED))
    }

    /// One line for the log: status, name and the first problem or the key metrics.
    pub fn summary_line(&self) -> String {
        let detail = match (&self.golden, self.messages.first()) {
            (_, Some(m)) => m.clone(),
            (Some(r), None) => metrics_line(r),
            (None, None) => String::new(),
        };
        let update = match self.update {
            Some(Update::Added) => " (golden added)",
            Some(Update::Updated) => " (golden updated)",
            None => "",
        };
        let sep = if detail.is_empty() { "" } else { ": " };
        format!(
            "{:5} {}{update}{sep}{detail}",
            self.status.label(),
            self.name
        )
    }
}

/// `max 1/255, PSNR 80.1 dB, 0 px over` (PSNR `inf` when identical).
pub fn metrics_line(r: &Report) -> String {
    let max = r.max_abs_error.iter().copied().fold(0.0, f64::max) * 255.0;
    let psnr = if r.psnr_db.is_finite() {
        format!("{:.1} dB", r.psnr_db)
    } else {
        "inf".to_string()
    };
    format!("max {max:.0}/255, PSNR {psnr}, {} px over", r.pixels_over)
}

/// Goldens as found on disk for one entry.
#[derive(Clone, Debug, Default)]
pub struct Goldens {
    pub png: Option<Frame>,
    pub exr: Option<Frame>,
    /// Problems reading them (unreadable, not an image).
    pub problems: Vec<String>,
}

/// Reads the goldens of `entry` (absent files are `None`, unreadable ones a problem).
pub fn read_goldens(suite: &Suite, entry: &Entry) -> Goldens {
    let mut g = Goldens::default();
    let mut read = |path: PathBuf| -> Option<Frame> {
        if !path.is_file() {
            return None;
        }
        match Frame::load(&path) {
            Ok(f) => Some(f),
            Err(e) => {
                g.problems.push(e.to_string());
                None
            }
        }
    };
    let png = read(suite.golden_png(entry));
    let exr = if entry.exr {
        read(suite.golden_exr(entry))
    } else {
        None
    };
    g.png = png;
    g.exr = exr;
    g
}

/// Judges `frame` (rendered from `entry`) against its goldens and, when given, the CPU
/// reference with its silhouette mask. Missing goldens fail with a message that says how to
/// create them.
pub fn judge(
    suite: &Suite,
    entry: &Entry,
    frame: &Frame,
    goldens: &Goldens,
    reference: Option<(&Frame, &[bool])>,
    render_ms: f64,
) -> SceneResult {
    let tolerance = entry.policy.tolerance();
    let mut messages = goldens.problems.clone();
    let mut check = |what: &str, path: &Path, golden: Option<&Frame>, mask: Option<&[bool]>| {
        let Some(golden) = golden else {
            messages.push(format!(
                "{}: no golden {what} (run `ambit regress --update` to create it)",
                path.display()
            ));
            return None;
        };
        match compare(frame, golden, &tolerance, mask) {
            Ok(r) => {
                if !r.passed {
                    messages.push(format!(
                        "{}: {what} differs: {}",
                        path.display(),
                        metrics_line(&r)
                    ));
                }
                Some(r)
            }
            Err(e) => {
                messages.push(format!("{}: {e}", path.display()));
                None
            }
        }
    };
    let png_path = suite.golden_png(entry);
    let golden = check("PNG", &png_path, goldens.png.as_ref(), None);
    let exr = if entry.exr {
        check("EXR", &suite.golden_exr(entry), goldens.exr.as_ref(), None)
    } else {
        None
    };
    let reference =
        reference.and_then(|(r, mask)| check("CPU reference", &entry.scene, Some(r), Some(mask)));
    SceneResult {
        name: entry.name.clone(),
        scene: entry.scene.clone(),
        status: if messages.is_empty() {
            Status::Pass
        } else {
            Status::Fail
        },
        messages,
        width: frame.width,
        height: frame.height,
        render_ms,
        policy: entry.policy,
        golden,
        exr,
        reference,
        update: None,
        images: Images::default(),
    }
}

/// `--update`: writes the goldens of a scene whose golden is missing or fails, atomically,
/// and marks the result (it then passes). Goldens within the policy are left untouched, so a
/// refresh does not churn files for sub-tolerance noise.
pub fn write_goldens(
    suite: &Suite,
    entry: &Entry,
    frame: &Frame,
    result: &mut SceneResult,
) -> Result<(), FrameError> {
    if result.status == Status::Pass {
        return Ok(());
    }
    // The goldens live in the suite's own folder: one that vanished during the run is not
    // made again (that would leave some goldens without their suite).
    let existed = suite.golden_png(entry).is_file();
    DisplayImage::from_frame(frame).save_png_in(
        &suite.golden_png(entry),
        PngCompression::Fast,
        Folder::MustExist,
    )?;
    if entry.exr {
        frame.save_exr_in(&suite.golden_exr(entry), Folder::MustExist)?;
    }
    result.update = Some(if existed {
        Update::Updated
    } else {
        Update::Added
    });
    // The frame is now its own golden; a reference comparison still counts.
    let reference_failed = result.reference.as_ref().is_some_and(|r| !r.passed);
    result.messages.retain(|m| m.contains("CPU reference"));
    result.status = if reference_failed {
        Status::Fail
    } else {
        Status::Pass
    };
    Ok(())
}

/// Copies `src` to `dst` atomically (a golden into a report folder, bytes unchanged).
pub fn copy_atomically(src: &Path, dst: &Path) -> Result<(), FrameError> {
    Ok(crate::atomic::write_with(dst, |tmp| {
        std::fs::copy(src, tmp)
            .map(|_| ())
            .map_err(|e| format!("copying {}: {e}", src.display()))
    })?)
}
