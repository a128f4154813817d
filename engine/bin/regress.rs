//! `ambit regress SUITE`: renders every scene of a suite on one device (one [`Renderer`], so
//! pipelines, meshes and filtered cubes are built once and reused), judges each frame
//! against its golden, and writes the report, JUnit XML and JSON asked for.
//!
//! Work is a three-stage pipeline: `--jobs` threads load scene files (meshes and
//! environments are interned so equal ones are uploaded once), the main thread renders on the
//! GPU, and `--jobs` threads read goldens, compare, render the CPU reference (`--reference`)
//! and write images. Exit status: 0 all pass, 1 any fails, 2 the suite itself is broken
//! (unreadable suite, a scene that does not load or render), 130 interrupted.
//!
//! SIGINT (Ctrl-C) stops the run between files: no new scene starts, the file being written
//! is finished (each write is a temporary file renamed into place), and no report is
//! written, so the suite is left exactly as it was, or with some goldens fully updated.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{channel, sync_channel};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use ambit::frame::Frame;
use ambit::reference::ReferenceOptions;
use ambit::regress::intern::Interner;
use ambit::regress::report::{self, image_path, Run};
use ambit::regress::suite::{self, Entry, Suite};
use ambit::regress::{self as rg, SceneResult, Status};
use ambit::render::Renderer;
use ambit::scene::Scene;
use ambit::vk::{Gpu, GpuOptions};

/// Arguments of `ambit regress`.
#[derive(Args)]
pub struct RegressArgs {
    /// A folder of scene files (goldens NAME.png beside them), or a suite.toml.
    suite: PathBuf,
    /// Write the goldens that are missing or fail (atomically), and print what changed.
    #[arg(long)]
    update: bool,
    /// Worker threads for loading, comparing and writing (default: the number of cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Run only shard I of N (1-based, e.g. 2/4): scenes sorted by name, dealt round-robin.
    #[arg(long)]
    shard: Option<String>,
    /// Write an HTML report (DIR/index.html and DIR/images/), created if missing.
    #[arg(long)]
    report: Option<PathBuf>,
    /// Write JUnit XML for CI systems.
    #[arg(long)]
    junit: Option<PathBuf>,
    /// Write the metrics of every scene as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Only scenes whose name matches: a glob with * and ?, otherwise a substring.
    #[arg(long)]
    filter: Option<String>,
    /// Also compare every frame with the CPU reference renderer (silhouettes excluded).
    #[arg(long)]
    reference: bool,
}

/// Exit status when the suite itself is broken.
const BROKEN: u8 = 2;
/// Exit status after SIGINT (128 + 2, as shells report it).
const INTERRUPTED: u8 = 130;

/// Runs `ambit regress`; errors that stop the run before it starts are "suite broken" (2).
pub fn run(args: &RegressArgs, options: &GpuOptions) -> ExitCode {
    match run_suite(args, options) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", crate::one_line(&e));
            ExitCode::from(BROKEN)
        }
    }
}

/// A file the run will write must be creatable: its folder exists.
pub fn check_parent(path: &Path, flag: &str) -> Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        bail!(
            "{flag} {}: folder {} does not exist (create it first)",
            path.display(),
            dir.display()
        );
    }
    if path.is_dir() {
        bail!(
            "{flag} {}: is a folder, expected a file name",
            path.display()
        );
    }
    Ok(())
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
    interrupted: &'a AtomicBool,
    progress: &'a ProgressBar,
}

impl Judging<'_> {
    fn log(&self, line: String) {
        if self.progress.is_hidden() {
            println!("{line}");
        } else {
            self.progress.println(line);
        }
    }

    /// Compares one frame, writes its report images and (with `--update`) its goldens.
    fn judge(&self, r: Rendered) -> SceneResult {
        let entry = self.entries[r.entry];
        let goldens = rg::read_goldens(self.suite, entry);
        let reference = match &self.reference {
            None => None,
            Some(opts) => match ambit::reference::render(&r.scene, opts) {
                Ok(f) => Some(f),
                Err(e) => {
                    return SceneResult::error(
                        entry,
                        format!("{}: CPU reference: {e}", entry.scene.display()),
                    )
                }
            },
        };
        let mut result = rg::judge(
            self.suite,
            entry,
            &r.frame,
            &goldens,
            reference
                .as_ref()
                .map(|f| (&f.frame, f.edge_mask.as_slice())),
            r.render_ms,
        );
        if self.interrupted.load(Ordering::SeqCst) {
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
                result.messages.push(format!("report: {e}"));
                result.status = Status::Error;
            }
        }
        if self.update && !self.interrupted.load(Ordering::SeqCst) {
            if let Err(e) = rg::write_goldens(self.suite, entry, &r.frame, &mut result) {
                result.messages.push(format!("--update: {e}"));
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
        goldens: &rg::Goldens,
        reference: Option<&Frame>,
        result: &mut SceneResult,
    ) -> Result<(), ambit::frame::FrameError> {
        let name = &entry.name;
        let new = image_path(name, "new");
        frame.save_png(&dir.join(&new))?;
        result.images.new = Some(new);
        if let Some(g) = &goldens.png {
            let golden = image_path(name, "golden");
            rg::copy_atomically(&self.suite.golden_png(entry), &dir.join(&golden))?;
            let diff = image_path(name, "diff");
            ambit::compare::write_diff_png(&dir.join(&diff), frame, g)?;
            result.images.golden = Some(golden);
            result.images.diff = Some(diff);
        }
        if let Some(rf) = reference {
            let (rp, rd) = (
                image_path(name, "reference"),
                image_path(name, "reference-diff"),
            );
            rf.save_png(&dir.join(&rp))?;
            ambit::compare::write_diff_png(&dir.join(&rd), frame, rf)?;
            result.images.reference = Some(rp);
            result.images.reference_diff = Some(rd);
        }
        Ok(())
    }
}

/// Loads one entry's scene with the suite's size overrides, its meshes interned.
fn load(entry: &Entry, interner: &Interner) -> Result<Scene, String> {
    let mut desc = ambit::scene::read_scene(&entry.scene).map_err(|e| e.to_string())?;
    desc.width = entry.width.unwrap_or(desc.width);
    desc.height = entry.height.unwrap_or(desc.height);
    let mut scene = desc.resolve().map_err(|e| e.to_string())?;
    interner.intern(&mut scene);
    Ok(scene)
}

fn run_suite(args: &RegressArgs, options: &GpuOptions) -> Result<ExitCode> {
    let start = Instant::now();
    let interrupted = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupted.clone();
        // Fails only when a handler is already installed (not in this program).
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    }
    let shard = args
        .shard
        .as_deref()
        .map(suite::parse_shard)
        .transpose()
        .map_err(anyhow::Error::msg)?;
    if args.jobs == Some(0) {
        bail!("--jobs must be at least 1");
    }
    for (path, flag) in [(&args.junit, "--junit"), (&args.json, "--json")] {
        if let Some(p) = path {
            check_parent(p, flag)?;
        }
    }
    let suite = suite::load_suite(&args.suite)?;
    let entries = suite::select(&suite.entries, args.filter.as_deref(), shard);
    if entries.is_empty() && shard.is_none() {
        bail!(
            "{}: no scene matches --filter {}",
            args.suite.display(),
            args.filter.as_deref().unwrap_or("")
        );
    }
    if let Some(dir) = &args.report {
        std::fs::create_dir_all(dir.join("images"))
            .with_context(|| format!("--report {}: cannot create the folder", dir.display()))?;
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = args.jobs.unwrap_or(cores).min(entries.len().max(1));
    let gpu = Gpu::new(options)?;
    let device = gpu.info().name.clone();
    let limit = gpu.info().max_image_dimension_2d;
    let mut renderer = Renderer::new(&gpu)?;

    let progress = ProgressBar::new(entries.len() as u64);
    progress.set_style(
        ProgressStyle::with_template("{bar:32.cyan/blue} {pos}/{len} scenes [{elapsed}] {msg}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    let interner = Interner::default();
    let judging = Judging {
        suite: &suite,
        entries: &entries,
        update: args.update,
        reference: args.reference.then(|| ReferenceOptions {
            threads: (cores / jobs).max(1),
            ..ReferenceOptions::default()
        }),
        report_dir: args.report.as_deref(),
        interrupted: &interrupted,
        progress: &progress,
    };
    let (done_tx, done_rx) = channel::<SceneResult>();
    let next = AtomicUsize::new(0);
    let (work_tx, work_rx) = sync_channel::<Rendered>(jobs);
    let work_rx = Mutex::new(work_rx);
    std::thread::scope(|s| {
        let (load_tx, load_rx) = sync_channel::<(usize, Result<Scene, String>)>(jobs);
        for _ in 0..jobs {
            let (tx, next, entries, interner, interrupted) =
                (load_tx.clone(), &next, &entries, &interner, &*interrupted);
            s.spawn(move || loop {
                if interrupted.load(Ordering::SeqCst) {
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
            let (rx, tx, judging) = (&work_rx, done_tx.clone(), &judging);
            s.spawn(move || loop {
                let next = rx.lock().unwrap_or_else(|p| p.into_inner()).recv();
                let Ok(work) = next else { break };
                let result = judging.judge(work);
                judging.log(result.summary_line());
                judging.progress.inc(1);
                if tx.send(result).is_err() {
                    break;
                }
            });
        }
        let fail = |k: usize, message: String| {
            let result = SceneResult::error(entries[k], message);
            judging.log(result.summary_line());
            progress.inc(1);
            let _ = done_tx.send(result);
        };
        while let Ok((k, loaded)) = load_rx.recv() {
            if interrupted.load(Ordering::SeqCst) {
                break;
            }
            let scene = match loaded {
                Ok(scene) => scene,
                Err(e) => {
                    fail(k, e);
                    continue;
                }
            };
            if scene.width > limit || scene.height > limit {
                fail(
                    k,
                    format!(
                        "{}: {}x{} exceeds the device's largest image ({limit}x{limit})",
                        entries[k].scene.display(),
                        scene.width,
                        scene.height
                    ),
                );
                continue;
            }
            progress.set_message(entries[k].name.clone());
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
    progress.finish_and_clear();
    let results: Vec<SceneResult> = done_rx.into_iter().collect();

    if interrupted.load(Ordering::SeqCst) {
        let written = results.iter().filter(|r| r.update.is_some()).count();
        eprintln!(
            "interrupted after {} of {} scenes: {written} goldens written in full, the rest of the suite is as it was; no report written",
            results.len(),
            entries.len()
        );
        return Ok(ExitCode::from(INTERRUPTED));
    }

    let run = Run::new(
        args.suite.clone(),
        device,
        args.filter.clone(),
        args.shard.clone(),
        args.update,
        args.reference,
        start.elapsed().as_secs_f64(),
        results,
    );
    if let Some(dir) = &args.report {
        report::write_html(dir, &run)?;
    }
    if let Some(path) = &args.junit {
        report::write_text(path, &report::junit(&run))?;
    }
    if let Some(path) = &args.json {
        report::write_text(path, &run.to_json())?;
    }
    let s = run.summary;
    if args.update {
        let changed: Vec<&str> = run
            .scenes
            .iter()
            .filter(|r| r.update.is_some())
            .map(|r| r.name.as_str())
            .collect();
        if changed.is_empty() {
            println!("--update: every golden is within the policy; nothing written");
        } else {
            println!(
                "--update: {} added, {} updated: {}",
                s.added,
                s.updated,
                changed.join(", ")
            );
        }
    }
    println!(
        "{} scenes: {} passed, {} failed, {} errors in {:.1} s",
        s.total, s.passed, s.failed, s.errors, run.seconds
    );
    if let Some(dir) = &args.report {
        println!("report: {}", dir.join("index.html").display());
    }
    Ok(ExitCode::from(if s.errors > 0 {
        BROKEN
    } else if s.failed > 0 {
        1
    } else {
        0
    }))
}
