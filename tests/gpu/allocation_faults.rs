//! A device that refuses memory. The `k`-th device-memory allocation of a cold frame fails,
//! for every `k` the frame makes (through the test hook `Gpu::fail_allocation`, which fails
//! an allocation as gpu-allocator does when the device is out of memory): the error names the
//! resource, and the same `Renderer` then renders the scene exactly as a fresh one does,
//! with the validation layer silent and nothing leaked (checked when the device is destroyed).

use crate::common;

use std::sync::Arc;

use ambit::lighting::image::cubemap::Cubemap;
use ambit::lighting::Environment;
use ambit::render::Renderer;
use ambit::scene::{Ambient, Scene};
use glam::Vec3;

/// The default scene, small, with an environment filtered on the device (so the frame
/// allocates its target, meshes, uniforms, the environment's buffers and the cube).
fn scene() -> Scene {
    let mut s = ambit::scene::default_scene();
    s.width = 32;
    s.height = 24;
    let env = Cubemap::from_fn(4, |d| Vec3::new(0.3, 0.2 + 0.2 * d.y.max(0.0) as f32, 0.1));
    s.ambient = Ambient::FilteredCubemap {
        environment: Arc::new(Environment::from_cubemap(&env)),
        resolution: 3,
    };
    s
}

#[test]
fn each_allocation_of_a_frame_can_fail_and_the_renderer_recovers() {
    common::with_gpu(|gpu| {
        let scene = scene();
        let expected = Renderer::new(gpu).unwrap().render(&scene).unwrap();
        let mut failures = Vec::new();
        for k in 1..=200 {
            let mut r = Renderer::new(gpu).unwrap();
            gpu.fail_allocation(k);
            let first = r.render(&scene);
            let pending = gpu.fail_allocation(0);
            match first {
                Ok(frame) => {
                    // Every allocation of the frame came before the k-th: all points tried.
                    assert!(pending > 0, "allocation {k} failed and the frame hid it");
                    assert!(frame == expected);
                    break;
                }
                Err(e) => {
                    assert_eq!(pending, 0);
                    let text = e.to_string();
                    assert!(
                        text.contains("GPU memory allocation for ") && text.contains("memory"),
                        "allocation {k}: {text}"
                    );
                    assert!(!text.contains('\n'), "{text}");
                    failures.push(text);
                }
            }
            // The same renderer goes on: this scene, then another, as a fresh one draws them.
            let again = r.render(&scene).unwrap();
            assert!(
                again == expected,
                "after failing allocation {k}, the frame differs"
            );
            let mut small = ambit::scene::default_scene();
            small.width = 20;
            small.height = 12;
            let fresh = Renderer::new(gpu).unwrap().render(&small).unwrap();
            assert!(r.render(&small).unwrap() == fresh);
        }
        eprintln!(
            "{} allocation points of a cold frame failed and recovered; first: {}",
            failures.len(),
            failures.first().map_or("-", String::as_str)
        );
        assert!(failures.len() >= 3, "{failures:?}");
    });
}
