//! Frame benchmarks: every case (scene × shader variant × target format) prepared on one
//! renderer, warmed up, then measured **interleaved round by round** so that the machine's
//! drift hits all cases alike. Each measured frame is one forward pass, submitted and waited
//! for (no readback), timed on the CPU and by GPU timestamps; readback and PNG encoding are
//! timed separately afterwards. [`report`] turns the results into the table and the JSON
//! document of `ambit bench`.
#![forbid(unsafe_code)]

pub mod report;

use std::time::Instant;

use crate::frame::PngCompression;
use crate::render::{FrameOptions, RenderError, Renderer};
use crate::scene::Scene;
use crate::stats::{median, Summary};

/// One thing to measure.
#[derive(Clone, Debug)]
pub struct BenchCase {
    /// The scene's name in reports (e.g. its file name).
    pub scene_name: String,
    pub scene: Scene,
    pub options: FrameOptions,
}

/// How long to measure.
#[derive(Clone, Copy, Debug)]
pub struct BenchConfig {
    /// Measured frames per case (one per round).
    pub frames: usize,
    /// Frames per case rendered and discarded first (after the first frame, always discarded).
    pub warmup: usize,
    /// Repetitions of the readback and encode timings (their median is reported).
    pub io_repeats: usize,
    pub png: PngCompression,
}

impl Default for BenchConfig {
    fn default() -> Self {
        BenchConfig {
            frames: 30,
            warmup: 5,
            io_repeats: 3,
            png: PngCompression::Fast,
        }
    }
}

/// What was measured for one case.
#[derive(Clone, Debug)]
pub struct CaseResult {
    pub scene_name: String,
    pub options: FrameOptions,
    pub width: u32,
    pub height: u32,
    /// The fragment shader variant that ran (`file` variant name).
    pub fragment_variant: &'static str,
    /// CPU wall time of each measured frame (record, submit, wait), in round order.
    pub frame_ms: Vec<f64>,
    /// GPU time of each pass in each measured frame.
    pub pass_ms: Vec<(&'static str, Vec<f64>)>,
    /// The first frame of the case: pipeline creation, uploads and the driver's lazy shader
    /// compilation included.
    pub first_frame_ms: f64,
    /// Median time to copy the target to the host and convert it to the PNG's pixels.
    pub readback_ms: f64,
    /// Median time to encode the PNG in memory.
    pub encode_ms: f64,
}

impl CaseResult {
    /// Summary of the CPU frame times.
    pub fn frame(&self) -> Summary {
        Summary::of(&self.frame_ms)
    }

    /// Summary of one pass's GPU times.
    pub fn pass(&self, name: &str) -> Option<Summary> {
        self.pass_ms
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| Summary::of(v))
    }
}

/// Progress of a run: `(frames done, frames in all)`.
pub type Progress<'p> = &'p mut dyn FnMut(usize, usize);

fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Runs `cases` on `renderer`: each case's first frame, `warmup` more, then `frames` rounds in
/// which every case renders once (in forward order on even rounds, reversed on odd ones, so
/// no case always follows the same neighbour), then the readback and encode timings.
pub fn run(
    renderer: &mut Renderer,
    cases: &[BenchCase],
    config: &BenchConfig,
    progress: Progress<'_>,
) -> Result<Vec<CaseResult>, RenderError> {
    let total = cases.len() * (1 + config.warmup + config.frames + config.io_repeats);
    let mut done = 0;
    let mut results = Vec::with_capacity(cases.len());
    for case in cases {
        let t = Instant::now();
        let plan = renderer.draw(&case.scene, &case.options)?;
        let first_frame_ms = ms_since(t);
        for _ in 0..config.warmup {
            renderer.draw(&case.scene, &case.options)?;
        }
        done += 1 + config.warmup;
        progress(done, total);
        results.push(CaseResult {
            scene_name: case.scene_name.clone(),
            options: case.options,
            width: case.scene.width,
            height: case.scene.height,
            fragment_variant: plan.variant.module.variant,
            frame_ms: Vec::with_capacity(config.frames),
            pass_ms: Vec::new(),
            first_frame_ms,
            readback_ms: f64::NAN,
            encode_ms: f64::NAN,
        });
    }
    for round in 0..config.frames {
        let order: Vec<usize> = if round % 2 == 0 {
            (0..cases.len()).collect()
        } else {
            (0..cases.len()).rev().collect()
        };
        for i in order {
            let t = Instant::now();
            renderer.draw(&cases[i].scene, &cases[i].options)?;
            let ms = ms_since(t);
            let r = &mut results[i];
            r.frame_ms.push(ms);
            for (name, pass) in &renderer.last_pass_times().passes {
                match r.pass_ms.iter_mut().find(|(n, _)| n == name) {
                    Some((_, v)) => v.push(*pass),
                    None => r.pass_ms.push((name, vec![*pass])),
                }
            }
            done += 1;
        }
        progress(done, total);
    }
    for (case, r) in cases.iter().zip(&mut results) {
        let (mut read, mut encode) = (Vec::new(), Vec::new());
        for _ in 0..config.io_repeats {
            renderer.draw(&case.scene, &case.options)?;
            let t = Instant::now();
            renderer.read_back()?;
            let image = renderer.display_image()?;
            read.push(ms_since(t));
            let t = Instant::now();
            let png = image
                .encode_png(config.png)
                .map_err(RenderError::Unsupported)?;
            encode.push(ms_since(t));
            std::hint::black_box(png);
            done += 1;
            progress(done, total);
        }
        r.readback_ms = median(&read);
        r.encode_ms = median(&encode);
    }
    Ok(results)
}

/// The per-round ratios `a[k] / b[k]` of two cases' frame times (same rounds, so drift
/// cancels in each ratio).
pub fn paired_ratios(a: &CaseResult, b: &CaseResult) -> Vec<f64> {
    a.frame_ms
        .iter()
        .zip(&b.frame_ms)
        .map(|(x, y)| x / y)
        .collect()
}
