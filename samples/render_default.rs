//! Embedding ambit in a few lines: open the GPU, render the built-in default scene, check it
//! against the CPU reference, and time repeated frames.
//!
//! `cargo run --release --example render_default -- [WIDTH HEIGHT FRAMES]`

use std::time::Instant;

use ambit::compare::{compare, Tolerance};
use ambit::reference::{render as reference_render, ReferenceOptions};
use ambit::render::Renderer;
use ambit::vk::Gpu;

fn main() -> anyhow::Result<()> {
    env_logger::init();
    let args: Vec<u32> = std::env::args()
        .skip(1)
        .map(|a| a.parse())
        .collect::<Result<_, _>>()?;
    let (width, height, frames) = match args[..] {
        [w, h, n] => (w, h, n.max(1)),
        [] => (1920, 1080, 5),
        _ => anyhow::bail!("usage: render_default [WIDTH HEIGHT FRAMES]"),
    };
    let mut scene = ambit::scene::default_scene();
    scene.width = width;
    scene.height = height;

    let gpu = Gpu::from_env()?;
    println!("device: {} ({})", gpu.info().name, gpu.info().driver);
    let mut renderer = Renderer::new(&gpu)?;
    // The first frame JIT-compiles the pipeline on lavapipe: a warm-up, not timed.
    let frame = renderer.render(&scene)?;
    let mut times = Vec::new();
    let mut forward = Vec::new();
    for _ in 0..frames {
        let t = Instant::now();
        renderer.render(&scene)?;
        times.push(t.elapsed().as_secs_f64() * 1e3);
        if let Some((_, ms)) = renderer.last_pass_times().passes.first() {
            forward.push(*ms);
        }
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
    };
    println!(
        "{width}x{height}: frame (render + readback) median {:.1} ms, forward pass (GPU timestamps) median {:.1} ms, over {frames} frames",
        median(&mut times),
        median(&mut forward)
    );

    let t = Instant::now();
    let reference = reference_render(&scene, &ReferenceOptions::default())?;
    println!("CPU reference: {:.1} ms", t.elapsed().as_secs_f64() * 1e3);
    let report = compare(
        &frame,
        &reference.frame,
        &Tolerance::default(),
        Some(&reference.edge_mask),
    )?;
    print!("{report}");
    Ok(())
}
