//! Sample 4, profiling: a frame loop through the library API with the GPU time of each pass
//! (timestamp queries around the forward pass and the readback, `Renderer::last_pass_times`),
//! and the CPU time of each frame. Prints the medians; fails when a pass is missing, a time
//! is not a positive finite number, or the passes of a frame add up to more than its wall
//! time (the work is submitted and waited for inside the frame).
//!
//! The measured frames are recorded as a timeline too (`ambit::trace::TraceRecorder`, the
//! subscriber behind `ambit --trace`): every phase's CPU span and every pass on the GPU's
//! own track, written as a Chrome trace (open it in Perfetto or `chrome://tracing`).
//!
//! `AMBIT_VALIDATION=require cargo run --release --example profile -- [SCENE.toml] [FRAMES] [TRACE.json]`

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use ambit::render::{FrameOptions, OutputNeeds, Renderer};
use ambit::scene::Scene;
use ambit::trace::TraceRecorder;
use ambit::vk::{Gpu, GpuOptions};
use anyhow::{ensure, Context};

/// Median GPU milliseconds per pass and the median CPU frame time.
pub struct Profile {
    pub passes: BTreeMap<&'static str, f64>,
    pub frame_ms: f64,
    pub frames: usize,
    /// The timeline of the measured frames.
    pub trace: TraceRecorder,
    /// Each measured frame's pass times, as `last_pass_times` gave them.
    pub pass_times: Vec<Vec<(&'static str, f64)>>,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Renders `frames` frames of `scene` (after one warm-up frame) and profiles them.
pub fn run(scene: &Scene, frames: usize) -> anyhow::Result<Profile> {
    let gpu = Gpu::new(&GpuOptions::from_env())?;
    ensure!(
        gpu.info().timestamp_period_ns.is_some(),
        "the queue has no timestamps"
    );
    let log = gpu.validation_log();
    let mut renderer = Renderer::new(&gpu)?;
    let options = FrameOptions::for_outputs(OutputNeeds::DISPLAY);
    // The first frame builds the pipeline (and lavapipe compiles the shaders): not profiled.
    renderer.render_with(scene, &options)?;
    let mut per_pass: BTreeMap<&'static str, Vec<f64>> = BTreeMap::new();
    let mut wall = Vec::new();
    let mut pass_times = Vec::new();
    // The measured frames on a timeline: this thread's spans and the GPU's passes.
    let trace = TraceRecorder::new("profile sample");
    let recording = trace.scoped();
    for _ in 0..frames.max(1) {
        let start = Instant::now();
        renderer.render_with(scene, &options)?;
        let ms = start.elapsed().as_secs_f64() * 1e3;
        let times = renderer.last_pass_times().clone();
        for name in ["forward", "readback"] {
            let t = times.get(name).with_context(|| format!("no {name} time"))?;
            ensure!(t.is_finite() && t > 0.0, "{name} took {t} ms");
            per_pass.entry(name).or_default().push(t);
        }
        let gpu_ms: f64 = times.passes.iter().map(|(_, t)| t).sum();
        ensure!(
            gpu_ms <= ms,
            "the passes took {gpu_ms:.3} ms of GPU time in a frame of {ms:.3} ms"
        );
        wall.push(ms);
        pass_times.push(times.passes.clone());
    }
    drop(recording);
    drop(renderer);
    drop(gpu);
    ensure!(
        log.errors() + log.warnings() == 0,
        "validation reported:\n{}",
        log.messages().join("\n")
    );
    Ok(Profile {
        passes: per_pass
            .into_iter()
            .map(|(k, mut v)| (k, median(&mut v)))
            .collect(),
        frame_ms: median(&mut wall),
        frames: frames.max(1),
        trace,
        pass_times,
    })
}

#[allow(dead_code)]
fn main() -> anyhow::Result<()> {
    env_logger::init();
    // A frame loop: on lavapipe, keep llvmpipe's per-frame memory mapped between frames
    // instead of faulting it back in each frame (a process-wide setting; false off glibc).
    ambit::vk::retain_freed_host_memory();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene = match args.first() {
        Some(path) => ambit::scene::load_scene(Path::new(path))?,
        None => {
            let mut s = ambit::scene::default_scene();
            s.width = 640;
            s.height = 360;
            s
        }
    };
    let frames = args.get(1).map(|f| f.parse()).transpose()?.unwrap_or(20);
    let p = run(&scene, frames)?;
    println!(
        "{}x{}, {} frames: CPU frame median {:.2} ms",
        scene.width, scene.height, p.frames, p.frame_ms
    );
    for (name, ms) in &p.passes {
        println!("  GPU {name:<9} median {ms:.3} ms");
    }
    let path = args.get(2).map_or("profile.trace.json", String::as_str);
    p.trace.write(Path::new(path))?;
    println!("wrote {path} (open it in https://ui.perfetto.dev or chrome://tracing)");
    Ok(())
}
