//! [`run_suite`]: a whole regression run, as `ambit regress` does it and as an embedder can
//! call it. Every scene of a suite is rendered on one device (one [`Renderer`], so pipelines,
//! meshes and filtered cubes are built once and reused), judged against its golden, and the
//! report, JUnit XML and JSON asked for are written.
//!
//! Work is a three-stage pipeline: [`RunOptions::jobs`] threads load scene files (meshes and
//! environments are interned so equal ones are uploaded once), the calling thread renders on
//! the GPU, and as many threads read goldens, compare, render the CPU reference
//! ([`RunOptions::reference`]) and write images.
//!
//! A stop asked for through [`Observer::stop_requested`] (the command line's SIGINT) ends the
//! run between files: no new scene starts, the file being written is finished (every write is
//! atomic, [`crate::atomic`]), and no report is written, so the suite is left exactly as it
//! was, or with some goldens fully updated ([`Outcome::Interrupted`]).
//!
//! Errors that stop a run before it starts ([`RunError`]) name the option by its command-line
//! flag (`--jobs`, `--report`, ...), the field of [`RunOptions`] of the same name.
#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{channel, sync_channel};
use std::sync::Mutex;
use std::time::Instant;

use super::intern::Interner;
use super::report::{self, image_path, Run};
use super::suite::{self, Entry, Shard, Suite};
use super::{
    copy_atomically, judge, read_goldens, write_goldens, Goldens, SceneResult, Status,
    UPDATE_FAILED,
};
use crate::atomic::{check_destination, DestinationError, WriteError};
use crate::cli::{Clash, Guard};
use crate::frame::{Frame, FrameError};
use crate::reference::ReferenceOptions;
use crate::render::{RenderError, Renderer};
use crate::scene::{Scene, SceneError};
use crate::vk::{Gpu, GpuOptions, VkError};

/// What to run (the flags of `ambit regress`).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RunOptions {
    /// A folder of scene files (goldens `NAME.png` beside them), or a `suite.toml`.
    pub suite: PathBuf,
    /// Write the goldens that are missing or fail (atomically).
    pub update: bool,
    /// Worker threads for loading, comparing and writing (default: the number of cores).
    pub jobs: Option<usize>,
    /// Run only this shard of the selection.
    pub shard: Option<Shard>,
    /// Write an HTML report (`DIR/index.html` and `DIR/images/`), created if missing.
    pub report: Option<PathBuf>,
    /// Write JUnit XML here.
    pub junit: Option<PathBuf>,
    /// Write the metrics of every scene as JSON here.
    pub json: Option<PathBuf>,
    /// Only scenes whose name matches: a glob with `*` and `?`, otherwise a substring.
    pub filter: Option<String>,
    /// Also compare every frame with the CPU reference renderer (silhouettes excluded).
    pub reference: bool,
}

/// What a run tells its caller while it runs; every method has a default that does nothing.
/// Called from several threads at once.
pub trait Observer: Sync {
    /// The run starts: `scenes` will be rendered.
    fn started(&self, scenes: usize) {
        let _ = scenes;
    }
    /// Scene `name` goes to the GPU.
    fn rendering(&self, name: &str) {
        let _ = name;
    }
    /// One scene is done (judged, or failed to load or render).
    fn finished(&self, result: &SceneResult) {
        let _ = result;
    }
    /// Whether to stop between files (polled often).
    fn stop_requested(&self) -> bool {
        false
    }
}

/// An observer that sees nothing and never stops the run.
impl Observer for () {}

/// How a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Every selected scene was judged and the reports asked for are written.
    Finished(Run),
    /// Stopped by [`Observer::stop_requested`]; no report was written.
    Interrupted {
        /// Scenes done before the stop.
        done: usize,
        /// Scenes selected.
        total: usize,
        /// Goldens written in full (with [`RunOptions::update`]).
        goldens_written: usize,
    },
}

/// What stops a run before it starts, or its reports from being written.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// `jobs` is 0.
    #[error("--jobs must be at least 1")]
    NoJobs,
    /// An output file cannot be created.
    #[error("{flag} {error}")]
    Destination {
        /// The option: `--junit` or `--json`.
        flag: &'static str,
        /// Why.
        error: DestinationError,
    },
    /// The suite does not load.
    #[error(transparent)]
    Suite(#[from] SceneError),
    /// The filter keeps no scene.
    #[error("{}: no scene matches --filter {filter}", suite.display())]
    NoMatch {
        /// The suite.
        suite: PathBuf,
        /// The filter.
        filter: String,
    },
    /// The report folder cannot be created.
    #[error("--report {}: cannot create the folder: {cause}", dir.display())]
    ReportFolder {
        /// The folder.
        dir: PathBuf,
        /// The operating system's message.
        cause: String,
    },
    /// An output would write over an input or into the suite.
    #[error(transparent)]
    Clash(#[from] Clash),
    /// The device does not open.
    #[error(transparent)]
    Gpu(#[from] VkError),
    /// The renderer cannot be built.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// A report cannot be written.
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// Runs the suite of `options` on a device opened with `gpu` (after every check of the
/// options and the suite has passed), telling `observer` as it goes.
pub fn run_suite(
    options: &RunOptions,
    gpu: &GpuOptions,
    observer: &dyn Observer,
) -> Result<Outcome, RunError> {
    let start = Instant::now();
    if options.jobs == Some(0) {
        return Err(RunError::NoJobs);
    }
    for (path, flag) in [(&options.junit, "--junit"), (&options.json, "--json")] {
        if let Some(p) = path {
            check_destination(p).map_err(|error| RunError::Destination { flag, error })?;
        }
    }
    let suite = suite::load_suite(&options.suite)?;
    guard(options, &suite)?;
    let entries = suite::select(&suite.entries, options.filter.as_deref(), options.shard);
    if entries.is_empty() && options.shard.is_none() {
        return Err(RunError::NoMatch {
            suite: options.suite.clone(),
            filter: options.filter.clone().unwrap_or_default(),
        });
    }
    // The report's images go to a hidden staging folder inside DIR, which replaces
    // DIR/images only once the run has finished: an interrupted run leaves DIR as it was.
    let staging = match &options.report {
        Some(dir) => {
            let staging = dir.join(format!(".ambit-report-{}", std::process::id()));
            std::fs::create_dir_all(staging.join("images")).map_err(|e| {
                RunError::ReportFolder {
                    dir: dir.clone(),
                    cause: e.to_string(),
                }
            })?;
            Some(staging)
        }
        None => None,
    };
    let outcome = run_staged(
        options,
        gpu,
        observer,
        &suite,
        &entries,
        staging.as_deref(),
        start,
    );
    if let Some(s) = &staging {
        let _ = std::fs::remove_dir_all(s);
    }
    outcome
}

/// [`run_suite`] once the suite is loaded and the report's staging folder made.
fn run_staged(
    options: &RunOptions,
    gpu: &GpuOptions,
    observer: &dyn Observer,
    suite: &Suite,
    entries: &[&Entry],
    staging: Option<&Path>,
    start: Instant,
) -> Result<Outcome, RunError> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = options.jobs.unwrap_or(cores).min(entries.len().max(1));
    let gpu = Gpu::new(gpu)?;
    let device = gpu.info().name.clone();
    let limit = gpu.info().max_image_dimension_2d;
    let mut renderer = Renderer::new(&gpu)?;
    observer.started(entries.len());
    let judging = Judging {
        suite,
        entries,
        update: options.update,
        reference: options.reference.then(|| ReferenceOptions {
            threads: (cores / jobs).max(1),
            ..ReferenceOptions::default()
        }),
        report_dir: staging,
        observer,
    };
    let results = render_all(&judging, &mut renderer, limit, jobs);
    if observer.stop_requested() {
        return Ok(Outcome::Interrupted {
            done: results.len(),
            total: entries.len(),
            goldens_written: results.iter().filter(|r| r.update.is_some()).count(),
        });
    }
    let run = Run::new(
        options.suite.clone(),
        device,
        options.filter.clone(),
        options.shard.map(|s| s.to_string()),
        options.update,
        options.reference,
        start.elapsed().as_secs_f64(),
        results,
    );
    if let (Some(dir), Some(staging)) = (&options.report, staging) {
        let images = dir.join("images");
        let moved = std::fs::remove_dir_all(&images)
            .or_else(|e| match e.kind() {
                std::io::ErrorKind::NotFound => Ok(()),
                _ => Err(e),
            })
            .and_then(|()| std::fs::rename(staging.join("images"), &images));
        moved.map_err(|e| WriteError {
            path: images,
            cause: e.to_string(),
        })?;
        report::write_html(dir, &run)?;
    }
    if let Some(path) = &options.junit {
        crate::atomic::write(path, report::junit(&run).as_bytes())?;
    }
    if let Some(path) = &options.json {
        crate::atomic::write(path, run.to_json().as_bytes())?;
    }
    Ok(Outcome::Finished(run))
}

/// Refuses outputs that would write over a scene file or into the suite (goldens, the suite
/// file): nothing but `--update` writes there.
fn guard(options: &RunOptions, suite: &Suite) -> Result<(), Clash> {
    let mut g = Guard::new().suite("SUITE", &suite.dir);
    if let Some(f) = &suite.file {
        g = g.input("SUITE", f);
    }
    for e in &suite.entries {
        g = g.input(&format!("the scene file of {}", e.name), &e.scene);
    }
    g.output_opt("--junit", options.junit.as_deref())
        .output_opt("--json", options.json.as_deref())
        .output_folder_opt("--report", options.report.as_deref())
        .check()
}

/// One rendered scene on its way to the judges.
struct Rendered {
    entry: usize,
    scene: Scene,
    frame: Frame,
    render_ms: f64,
}

/// What every judge thread shares.
struct Judging<'a> {
    suite: &'a Suite,
    entries: &'a [&'a Entry],
    update: bool,
    reference: Option<ReferenceOptions>,
    report_dir: Option<&'a Path>,
    observer: &'a dyn Observer,
}

impl Judging<'_> {
    /// Compares one frame, writes its report images and (with `update`) its goldens.
    fn judge(&self, r: Rendered) -> SceneResult {
        let entry = self.entries[r.entry];
        let goldens = read_goldens(self.suite, entry);
        let reference = match &self.reference {
            None => None,
            Some(opts) => match crate::reference::render(&r.scene, opts) {
                Ok(f) => Some(f),
                Err(e) => {
                    return SceneResult::error(
                        entry,
                        format!("{}: CPU reference: {e}", entry.scene.display()),
                    )
                }
            },
        };
        let mut result = judge(
            self.suite,
            entry,
            &r.frame,
            &goldens,
            reference
                .as_ref()
                .map(|f| (&f.frame, f.edge_mask.as_slice())),
            r.render_ms,
        );
        if self.observer.stop_requested() {
            return result;
        }
        if let Some(dir) = self.report_dir {
            if let Err(e) = self.write_images(
                dir,
                entry,
                &r.frame,
                &goldens,
                reference.as_ref().map(|f| &f.frame),
                &mut result,
            ) {
                // First, so that the scene's line names what went wrong.
                result.messages.insert(0, format!("report: {e}"));
                result.status = Status::Error;
            }
        }
        if self.update && !self.observer.stop_requested() {
            if let Err(e) = write_goldens(self.suite, entry, &r.frame, &mut result) {
                result.messages.insert(0, format!("{UPDATE_FAILED}{e}"));
                result.status = Status::Error;
            }
        }
        result
    }

    fn write_images(
        &self,
        dir: &Path,
        entry: &Entry,
        frame: &Frame,
        goldens: &Goldens,
        reference: Option<&Frame>,
        result: &mut SceneResult,
    ) -> Result<(), FrameError> {
        let name = &entry.name;
        let new = image_path(name, "new");
        frame.save_png(&dir.join(&new))?;
        result.images.new = Some(new);
        if let Some(g) = &goldens.png {
            let golden = image_path(name, "golden");
            copy_atomically(&self.suite.golden_png(entry), &dir.join(&golden))?;
            let diff = image_path(name, "diff");
            crate::compare::write_diff_png(&dir.join(&diff), frame, g)?;
            result.images.golden = Some(golden);
            result.images.diff = Some(diff);
        }
        if let Some(rf) = reference {
            let (rp, rd) = (
                image_path(name, "reference"),
                image_path(name, "reference-diff"),
            );
            rf.save_png(&dir.join(&rp))?;
            crate::compare::write_diff_png(&dir.join(&rd), frame, rf)?;
            result.images.reference = Some(rp);
            result.images.reference_diff = Some(rd);
        }
        Ok(())
    }
}

/// Loads one entry's scene with the suite's size overrides, its meshes interned.
fn load(entry: &Entry, interner: &Interner) -> Result<Scene, String> {
    let mut desc = crate::scene::read_scene(&entry.scene).map_err(|e| e.to_string())?;
    desc.width = entry.width.unwrap_or(desc.width);
    desc.height = entry.height.unwrap_or(desc.height);
    let mut scene = desc.resolve().map_err(|e| e.to_string())?;
    interner.intern(&mut scene);
    Ok(scene)
}

/// The pipeline of the module docs: loaders, the GPU on this thread, judges. Returns every
/// result, in the order finished. Scenes larger than `limit` (the device's largest image) fail without rendering.
fn render_all(
    judging: &Judging<'_>,
    renderer: &mut Renderer,
    limit: u32,
    jobs: usize,
) -> Vec<SceneResult> {
    let (entries, observer) = (judging.entries, judging.observer);
    let interner = Interner::default();
    let (done_tx, done_rx) = channel::<SceneResult>();
    let next = AtomicUsize::new(0);
    let (work_tx, work_rx) = sync_channel::<Rendered>(jobs);
    let work_rx = Mutex::new(work_rx);
    std::thread::scope(|s| {
        let (load_tx, load_rx) = sync_channel::<(usize, Result<Scene, String>)>(jobs);
        for _ in 0..jobs {
            let (tx, next, interner) = (load_tx.clone(), &next, &interner);
            s.spawn(move || loop {
                if observer.stop_requested() {
                    break;
                }
                let k = next.fetch_add(1, Ordering::SeqCst);
                let Some(entry) = entries.get(k) else { break };
                if tx.send((k, load(entry, interner))).is_err() {
                    break;
                }
            });
        }
        drop(load_tx);
        for _ in 0..jobs {
            let (rx, tx) = (&work_rx, done_tx.clone());
            s.spawn(move || loop {
                let next = rx.lock().unwrap_or_else(|p| p.into_inner()).recv();
                let Ok(work) = next else { break };
                let result = judging.judge(work);
                if observer.stop_requested() && result.update.is_none() {
                    // Cut short by the stop (its golden or images not written): not done.
                    continue;
                }
                observer.finished(&result);
                if tx.send(result).is_err() {
                    break;
                }
            });
        }
        let fail = |k: usize, message: String| {
            let result = SceneResult::error(entries[k], message);
            observer.finished(&result);
            let _ = done_tx.send(result);
        };
        while let Ok((k, loaded)) = load_rx.recv() {
            if observer.stop_requested() {
                break;
            }
            let scene = match loaded {
                Ok(scene) => scene,
                Err(e) => {
                    fail(k, e);
                    continue;
                }
            };
            if let Some(why) = crate::vk::frame_too_large(scene.width, scene.height, limit) {
                fail(k, format!("{}: {why}", entries[k].scene.display()));
                continue;
            }
            observer.rendering(&entries[k].name);
            let t = Instant::now();
            match renderer.render(&scene) {
                Ok(frame) => {
                    let work = Rendered {
                        entry: k,
                        scene,
                        frame,
                        render_ms: t.elapsed().as_secs_f64() * 1e3,
                    };
                    if work_tx.send(work).is_err() {
                        break;
                    }
                }
                Err(e) => fail(k, format!("{}: rendering: {e}", entries[k].scene.display())),
            }
        }
        drop(load_rx);
        drop(work_tx);
    });
    drop(done_tx);
    done_rx.into_iter().collect()
}
