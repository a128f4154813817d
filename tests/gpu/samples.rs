//! The embedding samples (`samples/`), run from one test binary so CI links once: each
//! sample's logic is included as a module and called with small sizes. Every Vulkan use is
//! validated (the host's own messenger, or ambit's when ambit owns the device) and fails on
//! any error or warning, leaks at device destruction included. Plus the embedding API's own
//! failure paths: a missing device feature, a wrong declared image state.

// The samples that use the host declare it themselves (each is also an example of its own),
// so this binary holds one copy per sample: separate modules, no shared state.
#![allow(clippy::duplicate_mod)]

#[path = "../../samples/host/mod.rs"]
pub(crate) mod host;

#[path = "../../samples/ambient_only.rs"]
#[allow(dead_code)]
mod ambient_only;
#[path = "../../samples/embed.rs"]
#[allow(dead_code)]
mod embed;
#[path = "../../samples/profile.rs"]
#[allow(dead_code)]
mod profile;
#[path = "../../samples/regression.rs"]
#[allow(dead_code)]
mod regression;
#[path = "../../samples/scene_in_code.rs"]
#[allow(dead_code)]
mod scene_in_code;

use crate::common;

use ambit::render::upload_cubemap;
use ambit::vk::sync::ImageState;
use ambit::vk::{EnabledFeatures, Gpu};

fn require_validation() {
    assert!(
        matches!(std::env::var("AMBIT_VALIDATION").as_deref(), Ok("require")),
        "run the sample tests with AMBIT_VALIDATION=require (scripts/test.sh does)"
    );
}

#[test]
fn sample_1_embed_renders_into_the_hosts_image() {
    require_validation();
    let frame = embed::run(96, 72).unwrap();
    assert_eq!((frame.width, frame.height), (96, 72));
}

#[test]
fn sample_2_ambient_only_shades_with_the_hosts_pipeline() {
    require_validation();
    ambient_only::run(64).unwrap();
}

#[test]
fn sample_4_profile_reports_every_pass() {
    require_validation();
    let mut scene = ambit::scene::default_scene();
    scene.width = 160;
    scene.height = 90;
    let p = profile::run(&scene, 5).unwrap();
    assert_eq!(p.passes.len(), 2);
    assert!(p.passes["forward"] > 0.0 && p.passes["readback"] > 0.0);
    // The trace: per frame, the GPU passes of `last_pass_times` (same names, same durations
    // to the nanosecond the trace keeps), each inside the CPU span of its submission.
    let events = p.trace.events();
    let gpu: Vec<_> = events
        .iter()
        .filter(|e| matches!(e.track, ambit::trace::Track::Gpu(_)))
        .collect();
    let want: Vec<(&str, f64)> = p.pass_times.iter().flatten().copied().collect();
    assert_eq!(gpu.len(), want.len());
    for (g, (name, ms)) in gpu.iter().zip(&want) {
        assert_eq!(g.name, *name);
        assert!(
            (g.dur_ns as f64 / 1e6 - ms).abs() < 2e-6,
            "{} {} vs {ms}",
            g.name,
            g.dur_ns
        );
        let sub = events
            .iter()
            .find(|e| {
                matches!(e.track, ambit::trace::Track::Thread(_))
                    && e.args.get("submission") == g.args.get("submission")
            })
            .expect("the submission's CPU span");
        assert_eq!(sub.name, "forward frame");
        assert!(sub.start_ns <= g.start_ns && g.start_ns + g.dur_ns <= sub.start_ns + sub.dur_ns);
    }
    let json = p.trace.to_json();
    assert!(json["traceEvents"]
        .as_array()
        .unwrap()
        .iter()
        .any(|e| e["name"] == "process_name" && e["args"]["name"] == "profile sample"));
}

#[test]
fn sample_5_scene_in_code_writes_png_and_exr() {
    require_validation();
    let dir = ambit::testdata::Scratch::new("samples");
    let (png, exr) = scene_in_code::run(&dir).unwrap();
    assert!(png.is_file() && exr.is_file());
}

/// On a caller's device (whose extensions ambit does not know: no calibrated timestamps)
/// the trace places a frame's GPU passes by its fence: the last one ends where the wait
/// returned, both keep the durations of `last_pass_times` and lie inside their submission.
#[test]
fn a_callers_device_places_gpu_passes_at_the_fence() {
    require_validation();
    let host = host::Host::new().unwrap();
    let gpu = Gpu::from_raw(host.raw_gpu()).unwrap();
    assert!(!gpu.has_calibrated_timestamps());
    let mut renderer = ambit::render::Renderer::new(&gpu).unwrap();
    let mut scene = ambit::scene::default_scene();
    (scene.width, scene.height) = (32, 24);
    let options = ambit::render::FrameOptions::for_outputs(ambit::render::OutputNeeds::DISPLAY);
    let trace = ambit::trace::TraceRecorder::new("fence");
    {
        let _on = trace.scoped();
        renderer.render_with(&scene, &options).unwrap();
    }
    let times = renderer.last_pass_times().clone();
    drop(renderer);
    drop(gpu);
    host.check_validation().unwrap();
    host.finish().unwrap();
    let events = trace.events();
    let on_gpu: Vec<_> = events
        .iter()
        .filter(|e| matches!(e.track, ambit::trace::Track::Gpu(_)))
        .collect();
    assert_eq!(on_gpu.len(), times.passes.len());
    let sub = events
        .iter()
        .find(|e| e.name == "forward frame")
        .unwrap_or_else(|| panic!("the frame's submission: {events:?}"));
    let wait = events
        .iter()
        .filter(|e| e.name == "wait" && e.start_ns >= sub.start_ns)
        .find(|e| e.start_ns + e.dur_ns <= sub.start_ns + sub.dur_ns)
        .expect("its wait");
    for (g, (name, ms)) in on_gpu.iter().zip(&times.passes) {
        assert_eq!(g.name, *name);
        assert_eq!(g.args["clock"], "fence");
        assert_eq!(g.args["submission"], sub.args["submission"]);
        assert!((g.dur_ns as f64 / 1e6 - ms).abs() < 2e-6);
        assert!(sub.start_ns <= g.start_ns && g.start_ns + g.dur_ns <= sub.start_ns + sub.dur_ns);
    }
    let last = on_gpu.last().unwrap();
    assert!(last.start_ns + last.dur_ns <= wait.start_ns + wait.dur_ns);
    assert!(last.start_ns + last.dur_ns >= wait.start_ns);
}

/// `Gpu::from_raw` names the feature the caller did not enable, and wraps nothing.
#[test]
fn from_raw_names_a_missing_feature() {
    let host = host::Host::new().unwrap();
    let mut raw = host.raw_gpu();
    raw.enabled_features = EnabledFeatures {
        dynamic_rendering: true,
        synchronization2: false,
    };
    let err = Gpu::from_raw(raw)
        .err()
        .expect("must be refused")
        .to_string();
    assert!(err.contains("synchronization2"), "{err}");
    assert!(err.contains("VkDeviceCreateInfo"), "{err}");
    let mut raw = host.raw_gpu();
    raw.instance_api_version = ambit::vk::raw::API_VERSION_1_2;
    let err = Gpu::from_raw(raw)
        .err()
        .expect("must be refused")
        .to_string();
    assert!(err.contains("apiVersion 1.2"), "{err}");
    let mut raw = host.raw_gpu();
    raw.queue_family = 99;
    let err = Gpu::from_raw(raw)
        .err()
        .expect("must be refused")
        .to_string();
    assert!(err.contains("queue family 99"), "{err}");
    host.finish().unwrap();
}

/// The recorder knows each image's state: a barrier declaring another one is caught before
/// it reaches Vulkan, naming the image.
#[test]
fn a_wrong_declared_state_is_caught_by_the_recorder() {
    common::with_gpu(|gpu| {
        let black = ambit::lighting::image::cubemap::Cubemap {
            size: 1,
            faces: std::array::from_fn(|_| vec![glam::Vec3::ZERO]),
        };
        let cube = upload_cubemap(gpu, "tracked cube", &black).unwrap();
        assert_eq!(cube.state(), ImageState::ShaderRead);
        let err = gpu
            .submit("wrong state", |rec| {
                rec.try_barrier(
                    &[(&cube, ImageState::TransferDst, ImageState::TransferSrc)],
                    &[],
                )
            })
            .expect_err("the recorder must refuse the declared state");
        let message = err.to_string();
        assert!(message.contains("tracked cube"), "{message}");
        assert!(message.contains("ShaderRead"), "{message}");
        // The refused barrier recorded nothing: the cube is still sampled.
        assert_eq!(cube.state(), ImageState::ShaderRead);
        // A transition without a declared `from` uses the tracked state.
        gpu.submit("tracked", |rec| {
            rec.transition(&[(&cube, ImageState::TransferDst)], &[]);
            rec.transition(&[(&cube, ImageState::ShaderRead)], &[]);
            Ok(())
        })
        .unwrap();
        assert_eq!(cube.state(), ImageState::ShaderRead);
    });
}
