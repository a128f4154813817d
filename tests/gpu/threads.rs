//! An embedder that renders from several threads on one `Gpu`: four `Renderer`s, one per
//! thread, 200 frames each, with validation required. Every frame must equal, bit for bit,
//! the frame one `Renderer` on one thread makes of the same scene, and the validation layer
//! must report nothing (the queue and the command pool are shared; the `Gpu` serialises them).

use crate::common;

use std::sync::Arc;

use ambit::frame::Frame;
use ambit::lighting::image::cubemap::Cubemap;
use ambit::lighting::sh::{lecture_coefficients, project};
use ambit::lighting::{AmbientModel, Environment};
use ambit::render::Renderer;
use ambit::scene::{Ambient, Mesh, Scene};
use glam::Vec3;

/// Frames each thread renders.
const FRAMES: usize = 200;
/// Threads, each with its own `Renderer`.
const THREADS: usize = 4;

/// Scene `k` of the small set the threads cycle through: each its own size, tessellation and
/// ambient model (the default scene's, an uploaded cube, a filtered environment, SH9 fitted
/// from a cube), so that threads upload, filter and switch pipelines while the others draw.
fn scene(k: usize) -> Scene {
    let mut s = ambit::scene::default_scene();
    s.width = 24 + 8 * k as u32;
    s.height = 16 + 4 * k as u32;
    let sphere = Arc::new(Mesh::sphere(8 + 4 * k as u32, 6 + 2 * k as u32));
    for o in s.objects.iter_mut().filter(|o| !o.two_sided) {
        o.mesh = sphere.clone();
    }
    let cube = Cubemap::from_fn(4, |d| {
        Vec3::new(
            0.2 + 0.3 * d.y.max(0.0) as f32,
            0.25,
            0.1 + 0.2 * d.x.abs() as f32,
        )
    });
    match k % 4 {
        0 => {}
        1 => s.ambient = Ambient::Model(AmbientModel::Cubemap(Arc::new(cube))),
        2 => {
            s.ambient = Ambient::FilteredCubemap {
                environment: Arc::new(Environment::from_cubemap(&cube)),
                resolution: 3,
            }
        }
        _ => {
            let env = Environment::from_cubemap(&cube);
            let sh = lecture_coefficients(&project(&env));
            s.ambient = Ambient::Model(AmbientModel::Sh9(sh.map(|c| c.as_vec3())));
        }
    }
    s
}

#[test]
fn four_renderers_on_one_gpu_from_four_threads_match_one_thread_bit_for_bit() {
    common::with_gpu(|gpu| {
        let scenes: Vec<Scene> = (0..THREADS).map(scene).collect();
        let single: Vec<Frame> = {
            let mut r = Renderer::new(gpu).unwrap();
            scenes.iter().map(|s| r.render(s).unwrap()).collect()
        };
        // Thread t renders scene (t + i) % 4 at its i-th frame: at any moment the threads
        // draw different scenes, and each scene is drawn by every thread.
        let mismatches: Vec<(usize, usize)> = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..THREADS)
                .map(|t| {
                    let (scenes, single) = (&scenes, &single);
                    scope.spawn(move || {
                        let mut r = Renderer::new(gpu).unwrap();
                        let mut bad = Vec::new();
                        for i in 0..FRAMES {
                            let k = (t + i) % scenes.len();
                            let frame = r.render(&scenes[k]).unwrap();
                            if frame != single[k] {
                                bad.push((t, i));
                            }
                        }
                        bad
                    })
                })
                .collect();
            handles
                .into_iter()
                .flat_map(|h| h.join().expect("a render thread panicked"))
                .collect()
        });
        assert!(
            mismatches.is_empty(),
            "{} of {} frames differ from the single-threaded ones (thread, frame): {:?}",
            mismatches.len(),
            THREADS * FRAMES,
            &mismatches[..mismatches.len().min(10)]
        );
    });
}
