//! `ambit regress SUITE`: parses the flags, runs [`ambit::regress::run_suite`] with a
//! progress bar and SIGINT (Ctrl-C) as its stop, and prints the outcome. Exit status: 0 all
//! pass, 1 any fails, 2 the suite itself is broken (unreadable suite, a scene that does not
//! load or render), 130 interrupted.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use anyhow::Result;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use ambit::cli::Exit;
use ambit::regress::report::Run;
use ambit::regress::suite::Shard;
use ambit::regress::{run_suite, Observer, Outcome, RunOptions, SceneResult};
use ambit::vk::GpuOptions;

/// Arguments of `ambit regress`.
#[derive(Args)]
pub struct RegressArgs {
    /// A folder of scene files (goldens NAME.png beside them), or a suite.toml.
    suite: PathBuf,
    /// Write the goldens that are missing or fail (atomically), and print what changed.
    #[arg(long)]
    update: bool,
    /// Worker threads for loading, comparing and writing (default: the number of cores).
    #[arg(long, allow_negative_numbers = true, value_parser = crate::args::whole_usize)]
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
const BROKEN: u8 = Exit::CouldNotAnswer.code();
/// Exit status after SIGINT (128 + 2, as shells report it).
const INTERRUPTED: u8 = Exit::Interrupted.code();

/// Runs `ambit regress`; errors that stop the run before it starts are "suite broken" (2).
pub fn run(args: &RegressArgs, options: &GpuOptions) -> ExitCode {
    match run_and_print(args, options) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", crate::one_line(&e));
            ExitCode::from(BROKEN)
        }
    }
}

/// The progress bar, the log lines of finished scenes, and SIGINT as the stop. The lines go
/// to the bar as scenes finish (a terminal only) and to stdout at the end, sorted by name,
/// so the output is the same run after run whatever the threads did.
struct Terminal {
    progress: ProgressBar,
    interrupted: Arc<AtomicBool>,
    lines: Mutex<Vec<(String, String)>>,
}

impl Terminal {
    /// Prints the finished scenes' lines, sorted by name.
    fn print_lines(&self) {
        let mut lines = std::mem::take(&mut *self.lines.lock().unwrap_or_else(|p| p.into_inner()));
        lines.sort();
        for (_, line) in lines {
            println!("{line}");
        }
    }
}

impl Observer for Terminal {
    fn started(&self, scenes: usize) {
        self.progress.set_length(scenes as u64);
    }

    fn rendering(&self, name: &str) {
        self.progress.set_message(name.to_string());
    }

    fn finished(&self, result: &SceneResult) {
        let line = result.summary_line();
        if !self.progress.is_hidden() {
            self.progress.println(&line);
        }
        self.lines
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .push((result.name.clone(), line));
        self.progress.inc(1);
    }

    fn stop_requested(&self) -> bool {
        self.interrupted.load(Ordering::SeqCst)
    }
}

fn run_and_print(args: &RegressArgs, gpu: &GpuOptions) -> Result<ExitCode> {
    let interrupted = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupted.clone();
        // Fails only when a handler is already installed (not in this program).
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    }
    let shard = args
        .shard
        .as_deref()
        .map(str::parse::<Shard>)
        .transpose()
        .map_err(|e| anyhow::anyhow!("--shard {e}"))?;
    let options = RunOptions {
        suite: args.suite.clone(),
        update: args.update,
        jobs: args.jobs,
        shard,
        report: args.report.clone(),
        junit: args.junit.clone(),
        json: args.json.clone(),
        filter: args.filter.clone(),
        reference: args.reference,
    };
    let progress = ProgressBar::new(0);
    progress.set_style(
        ProgressStyle::with_template("{bar:32.cyan/blue} {pos}/{len} scenes [{elapsed}] {msg}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    let terminal = Terminal {
        progress,
        interrupted,
        lines: Mutex::new(Vec::new()),
    };
    let outcome = run_suite(&options, gpu, &terminal);
    terminal.progress.finish_and_clear();
    terminal.print_lines();
    match outcome? {
        Outcome::Interrupted {
            done,
            total,
            goldens_written,
        } => {
            eprintln!(
                "interrupted after {done} of {}: {} written in full, the rest of the suite is as it was; no report written",
                ambit::cli::plural(total, "scene"),
                ambit::cli::plural(goldens_written, "golden")
            );
            Ok(ExitCode::from(INTERRUPTED))
        }
        Outcome::Finished(run) => Ok(print_finished(args, &run)),
    }
}

/// What `--update` changed, the counts, where the report is; the exit status.
fn print_finished(args: &RegressArgs, run: &Run) -> ExitCode {
    let s = run.summary;
    if args.update {
        let changed: Vec<&str> = run
            .scenes
            .iter()
            .filter(|r| r.update.is_some())
            .map(|r| r.name.as_str())
            .collect();
        let failed: Vec<(&str, &str)> = run
            .scenes
            .iter()
            .filter_map(|r| Some((r.name.as_str(), r.update_failure()?)))
            .collect();
        if let Some((name, why)) = failed.first() {
            // The one line a full disk or a read-only suite gives; the goldens stay as they were.
            let more = match failed.len() {
                1 => String::new(),
                n => format!(" (and {} more)", ambit::cli::plural(n - 1, "scene")),
            };
            eprintln!("error: --update could not write the goldens of {name}{more}: {why}");
        }
        if changed.is_empty() && failed.is_empty() {
            println!("--update: every golden is within the policy; nothing written");
        } else if !changed.is_empty() {
            println!(
                "--update: {} added, {} updated: {}",
                s.added,
                s.updated,
                changed.join(", ")
            );
        }
    }
    println!(
        "{}: {} passed, {} failed, {} in {:.1} s",
        ambit::cli::plural(s.total, "scene"),
        s.passed,
        s.failed,
        ambit::cli::plural(s.errors, "error"),
        run.seconds
    );
    if let Some(dir) = &args.report {
        println!("report: {}", dir.join("index.html").display());
    }
    ExitCode::from(if s.errors > 0 {
        BROKEN
    } else if s.failed > 0 {
        1
    } else {
        0
    })
}
