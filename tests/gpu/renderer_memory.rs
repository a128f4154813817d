//! A host that renders thousands of different scenes through one `Renderer` holds a bounded
//! amount of GPU memory: 1,000 scenes, each of its own size and sphere tessellation, with an
//! irradiance cube (uploaded or filtered) now and then and one scene with more objects than
//! the material buffer holds. After every scene the renderer's own counts, the device's live
//! Vulkan objects and the allocator's bytes are checked against bounds that do not depend
//! on how many scenes came before.
//!
//! Run with `AMBIT_VALIDATION=require` (as CI does); prints the figures after 10, 100 and
//! 1,000 scenes.

use crate::common;
use crate::samples::host;

use std::sync::Arc;

use ambit::lighting::image::cubemap::Cubemap;
use ambit::lighting::AmbientModel;
use ambit::lighting::Environment;
use ambit::render::{CacheLimits, RenderTarget, Renderer, ResourceStats, TargetImage};
use ambit::scene::{Ambient, Mesh, Scene};
use ambit::vk::raw as vk;
use ambit::vk::{ExternalCommandBuffer, ExternalImage, Gpu, LiveObjects, MemoryUsage};
use glam::Vec3;

/// Scene `k`: 8×8 to 40×30 pixels, the default scene's floor and balls with fresh meshes
/// (the balls' sphere tessellated `6..=34 × 4..=18`), an uploaded cubemap model every 25th
/// scene, a filtered environment every 40th, 70 balls in scene 500 (the material buffer
/// holds 64 at first).
fn scene(k: usize) -> Scene {
    let mut s = ambit::scene::default_scene();
    s.width = 8 + (k * 7 % 33) as u32;
    s.height = 8 + (k * 5 % 23) as u32;
    let sphere = Arc::new(Mesh::sphere(6 + (k % 29) as u32, 4 + (k * 3 % 15) as u32));
    let plane = Arc::new(Mesh::plane());
    for o in &mut s.objects {
        o.mesh = if o.two_sided {
            plane.clone()
        } else {
            sphere.clone()
        };
    }
    if k == 500 {
        let ball = s.objects[1].clone();
        s.objects.extend(std::iter::repeat_n(ball, 67));
    }
    let grey = Vec3::splat(0.1 + (k % 7) as f32 * 0.05);
    if k % 25 == 0 {
        let map = Cubemap::filled(2 + (k % 5) as u32, grey);
        s.ambient = Ambient::Model(AmbientModel::Cubemap(Arc::new(map)));
    } else if k % 40 == 0 {
        s.ambient = Ambient::FilteredCubemap {
            environment: Arc::new(Environment::from_cubemap(&Cubemap::filled(2, grey))),
            resolution: 3 + (k % 3) as u32,
        };
    }
    s
}

/// Bytes of the GPU copies of `scene`'s distinct meshes (24-byte vertices, 4-byte indices)
/// and of its irradiance cube (RGBA32F), counted from the scene itself.
fn gpu_bytes(scene: &Scene) -> u64 {
    let mut meshes: Vec<&Arc<Mesh>> = scene.objects.iter().map(|o| &o.mesh).collect();
    meshes.sort_by_key(|m| Arc::as_ptr(m));
    meshes.dedup_by_key(|m| Arc::as_ptr(m));
    let mesh_bytes: u64 = meshes
        .iter()
        .map(|m| m.positions.len() as u64 * 24 + m.indices.len() as u64 * 4)
        .sum();
    let cube = match &scene.ambient {
        Ambient::Model(AmbientModel::Cubemap(map)) => map.size as u64,
        Ambient::FilteredCubemap { resolution, .. } => *resolution as u64,
        Ambient::Model(_) | Ambient::Volume(_) | Ambient::Bake(_) => 0,
    };
    mesh_bytes + 6 * cube * cube * 16
}

/// Everything watched after a scene.
#[derive(Clone, Copy, Debug)]
struct Snapshot {
    stats: ResourceStats,
    live: LiveObjects,
    memory: MemoryUsage,
}

fn snapshot(renderer: &Renderer, gpu: &Gpu) -> Snapshot {
    Snapshot {
        stats: renderer.resource_stats(),
        live: gpu.live_objects(),
        memory: gpu.memory_usage(),
    }
}

fn print(label: &str, s: &Snapshot) {
    eprintln!(
        "{label:>12}: meshes {:3} cubes {} ({:6} B) sets {} pipelines {} retired {} | live buffers \
         {:3} images {} sets {} pipelines {} | allocated {:8} B in {:3} allocations, reserved {:9} B",
        s.stats.meshes,
        s.stats.cubes,
        s.stats.resident_bytes,
        s.stats.descriptor_sets,
        s.stats.pipelines,
        s.stats.retired,
        s.live.buffers,
        s.live.images,
        s.live.descriptor_sets,
        s.live.pipelines,
        s.memory.allocated_bytes,
        s.memory.allocations,
        s.memory.reserved_bytes,
    );
}

/// Renders scenes `range` through `renderer`, keeping each alive only while `keep` says,
/// and returns the snapshot after each.
fn run(
    renderer: &mut Renderer,
    gpu: &Gpu,
    range: std::ops::Range<usize>,
    kept: &mut Vec<Scene>,
    keep: bool,
) -> Vec<Snapshot> {
    range
        .map(|k| {
            let s = scene(k);
            let frame = renderer.render(&s).unwrap();
            assert_eq!(frame.pixels.len(), (s.width * s.height) as usize);
            if keep {
                kept.push(s);
            }
            snapshot(renderer, gpu)
        })
        .collect()
}

/// The largest value of `f` over `snaps`.
fn max_of(snaps: &[Snapshot], f: impl Fn(&Snapshot) -> u64) -> u64 {
    snaps.iter().map(f).max().unwrap_or(0)
}

#[test]
fn a_thousand_different_scenes_hold_bounded_memory() {
    common::with_gpu(|gpu| {
        let before = gpu.memory_usage();
        let mut renderer = Renderer::new(gpu).unwrap();
        let mut kept = Vec::new();

        // Phase 1: each scene dropped after its frame (what `ambit regress` does).
        let snaps = run(&mut renderer, gpu, 1..1001, &mut kept, false);
        for (label, k) in [
            ("10 scenes", 10),
            ("100 scenes", 100),
            ("1000 scenes", 1000),
        ] {
            print(label, &snaps[k - 1]);
        }
        // One scene's worth: what the first frame added to the allocator (its targets, its
        // meshes, the renderer's buffers).
        let one_scene = snaps[0].memory.allocated_bytes - before.allocated_bytes;
        let early = &snaps[..50];
        let bound = |f: &dyn Fn(&Snapshot) -> u64| max_of(early, f);
        let (buffers, images, sets) = (
            bound(&|s| s.live.buffers),
            bound(&|s| s.live.images),
            bound(&|s| s.live.descriptor_sets),
        );
        // Scene 500's 70 objects grow the material buffer once (its descriptor sets are
        // made again): one more set at most, ever.
        for (i, s) in snaps.iter().enumerate() {
            let k = i + 1;
            // A dropped scene's meshes and cube are gone after the next frame: the renderer
            // holds the latest scene's two meshes and at most its cube.
            assert_eq!(s.stats.meshes, 2, "scene {k}: {:?}", s.stats);
            assert!(s.stats.cubes <= 1, "scene {k}: {:?}", s.stats);
            assert_eq!(s.stats.resident_bytes, gpu_bytes(&scene(k)), "scene {k}");
            // Only ambit's own (waited-for) submissions ran: nothing waits for deletion.
            assert_eq!(s.stats.retired, 0, "scene {k}");
            assert_eq!(s.stats.frames, k as u64);
            // A pipeline per distinct material of the default scene, for each of its two
            // ambient models (hemispheric, cubemap), within the specialized pipelines kept.
            assert!(
                s.stats.pipelines <= ambit::render::SPECIALIZED_PIPELINES,
                "scene {k}: {:?}",
                s.stats
            );
            assert!(s.live.buffers <= buffers, "scene {k}: {:?}", s.live);
            assert!(s.live.images <= images, "scene {k}: {:?}", s.live);
            assert!(
                s.live.descriptor_sets <= sets + 1,
                "scene {k}: {:?}",
                s.live
            );
            assert!(
                s.memory.allocated_bytes <= bound(&|s| s.memory.allocated_bytes) + one_scene,
                "scene {k}: {} bytes allocated, {} after the first 50 scenes at most",
                s.memory.allocated_bytes,
                bound(&|s| s.memory.allocated_bytes)
            );
        }
        // The same kind of scene (plain ambient) after 50 and after 1,000 scenes holds the
        // same objects, and bytes within what one scene needs.
        let (at50, at1000) = (&snaps[49 - 1], &snaps[999 - 1]);
        assert_eq!(at50.live.buffers, at1000.live.buffers);
        assert_eq!(at50.live.images, at1000.live.images);
        assert!(
            at50.memory
                .allocated_bytes
                .abs_diff(at1000.memory.allocated_bytes)
                <= one_scene
        );

        // Phase 2: the host keeps every scene alive; the cache limits bound what stays.
        let limits = CacheLimits {
            meshes: 8,
            cubes: 2,
            ..CacheLimits::default()
        };
        renderer.set_cache_limits(limits);
        let snaps = run(&mut renderer, gpu, 1001..1201, &mut kept, true);
        print("200 kept", snaps.last().unwrap());
        for (i, s) in snaps.iter().enumerate() {
            // The limits, plus what the latest frame itself drew.
            assert!(
                s.stats.meshes <= limits.meshes + 2,
                "kept {i}: {:?}",
                s.stats
            );
            assert!(s.stats.cubes <= limits.cubes + 1, "kept {i}: {:?}", s.stats);
            assert!(s.stats.descriptor_sets <= s.stats.pipelines * (limits.cubes + 2));
        }
        let (a, b) = (&snaps[49], &snaps[199]);
        assert_eq!(a.stats.meshes, b.stats.meshes);
        assert!(b.live.buffers <= a.live.buffers + 2 && b.live.images <= a.live.images + 1);
        // Phase 3: a byte budget instead: what stays is within it, plus the latest scene.
        let budget = 64 << 10;
        renderer.set_cache_limits(CacheLimits {
            meshes: usize::MAX,
            cubes: usize::MAX,
            bytes: budget,
        });
        let snaps = run(&mut renderer, gpu, 1201..1301, &mut kept, true);
        print("100 budget", snaps.last().unwrap());
        for (s, k) in snaps.iter().zip(1201..) {
            let bytes = s.stats.resident_bytes;
            assert!(
                bytes <= budget + gpu_bytes(&scene(k)),
                "scene {k}: {bytes} bytes"
            );
        }
        // Kept scenes drawn again hit the cache: the latest ones are still resident.
        let again = snapshot(&renderer, gpu).live;
        renderer.render(kept.last().unwrap()).unwrap();
        assert_eq!(
            gpu.live_objects(),
            again,
            "a resident scene was uploaded again"
        );
        // Dropping them leaves only what the next frame draws.
        kept.clear();
        renderer.render(&scene(3)).unwrap();
        assert_eq!(renderer.resource_stats().meshes, 2);
        assert_eq!(renderer.resource_stats().cubes, 0);
        drop(renderer);
        assert_eq!(gpu.live_objects(), LiveObjects::default());
        assert_eq!(gpu.memory_usage().allocated_bytes, 0);
    });
}

/// Frames recorded into the host's command buffers (three per submission, no wait between
/// them), each of a different scene, into host images of two sizes in turn (so ambit's own
/// depth image is replaced every batch): what a dropped scene's frame used waits while its
/// command buffer may run, and is destroyed once the host declares the recordings complete.
/// The host's validation layer would report an object destroyed while a submitted command
/// buffer still uses it (and any leak at `vkDestroyDevice`).
#[test]
fn recorded_frames_free_what_they_used_once_declared_complete() {
    let host = host::Host::new().unwrap();
    let format = vk::Format::R16G16B16A16_SFLOAT;
    let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT;
    let images = [(24, 16), (16, 24)].map(|(w, h)| host.image(w, h, format, usage).unwrap());
    {
        let gpu = Gpu::from_raw(host.raw_gpu()).unwrap();
        let mut renderer = Renderer::new(&gpu).unwrap();
        // SAFETY: the host's images and views, alive until after every submission completes.
        let targets = images
            .each_ref()
            .map(|i| unsafe { ExternalImage::new_2d(i.image, i.view, format, i.width, i.height) });
        let mut live = Vec::new();
        let mut k = 0;
        for batch in 0..60 {
            let image = &targets[batch % 2];
            let mut cbs = Vec::new();
            for j in 0..3 {
                k += 1;
                let s = scene(k);
                let cb = host.begin().unwrap();
                // SAFETY: a primary command buffer of the host's device and queue family,
                // recording; it completes (submit_and_wait) before the renderer is dropped
                // and before the recordings are declared complete.
                let mut cmd = unsafe { ExternalCommandBuffer::new(cb) };
                let target = RenderTarget {
                    color: TargetImage::new(
                        image,
                        vk::ImageLayout::UNDEFINED,
                        vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                    )
                    .unwrap(),
                    depth: None,
                };
                let plan = renderer.record(&s, &mut cmd, &target).unwrap();
                assert!(
                    plan.depth,
                    "the floor is two-sided: ambit's depth image is used"
                );
                cbs.push(cb);
                let retired = renderer.resource_stats().retired;
                if j == 0 {
                    // The previous batch completed and was declared so: nothing waits.
                    assert_eq!(retired, 0, "batch {batch}");
                } else {
                    // The meshes of this batch's earlier scenes (dropped, evicted) wait for
                    // the command buffers that drew them.
                    assert!(
                        retired >= 2 * j,
                        "batch {batch}, frame {j}: {retired} retired"
                    );
                }
            }
            host.submit_and_wait(&cbs).unwrap();
            // SAFETY: the host waited for the submission that carried every recording so far.
            unsafe { gpu.recordings_completed(gpu.recordings()) };
            live.push(gpu.live_objects());
        }
        // The first ten batches hold every kind of scene (one with a cube: scene 25).
        let early = &live[..10];
        for (batch, l) in live.iter().enumerate() {
            let max = |f: fn(&LiveObjects) -> u64| early.iter().map(f).max().unwrap();
            assert!(l.buffers <= max(|l| l.buffers), "batch {batch}: {l:?}");
            assert!(l.images <= max(|l| l.images), "batch {batch}: {l:?}");
            assert!(
                l.descriptor_sets <= max(|l| l.descriptor_sets),
                "batch {batch}: {l:?}"
            );
        }
        eprintln!("recorded: after 10 batches {:?}", live[9]);
        eprintln!("recorded: after 60 batches {:?}", live[59]);
    }
    for image in images {
        host.destroy_image(image);
    }
    host.finish().unwrap();
}

/// The resident set size of this process, from `/proc/self/status` (bytes).
fn rss_bytes() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap();
    let kib: u64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .expect("VmRSS in /proc/self/status");
    kib * 1024
}

/// One scene rendered again and again in one process holds flat: after 100 frames of
/// warm-up the Vulkan objects alive, the allocator's bytes and the renderer's counts are the
/// same at every 100th frame, and the resident set grows by at most 4 MiB (allocator and
/// driver pools settling). 500 frames in CI; `AMBIT_SOAK_FRAMES=10000` (`scripts/soak.sh`)
/// for the full soak. Prints the figures.
#[test]
fn frames_of_one_scene_hold_flat() {
    let frames: usize = std::env::var("AMBIT_SOAK_FRAMES")
        .ok()
        .map(|v| v.parse().expect("AMBIT_SOAK_FRAMES: a whole number"))
        .unwrap_or(500);
    common::with_gpu(|gpu| {
        let mut s = scene(7);
        s.width = 32;
        s.height = 24;
        let mut renderer = Renderer::new(gpu).unwrap();
        let first = renderer.render(&s).unwrap();
        let mut warm = None;
        let mut rss_max = 0;
        for i in 1..frames {
            let frame = renderer.render(&s).unwrap();
            if i % 100 != 0 {
                continue;
            }
            assert!(frame == first, "frame {i} differs from the first");
            let (snap, rss) = (snapshot(&renderer, gpu), rss_bytes());
            let Some((w, w_rss)) = warm else {
                warm = Some((snap, rss));
                continue;
            };
            let w: Snapshot = w;
            assert_eq!(snap.live.buffers, w.live.buffers, "frame {i}");
            assert_eq!(snap.live.images, w.live.images, "frame {i}");
            assert_eq!(
                snap.live.descriptor_sets, w.live.descriptor_sets,
                "frame {i}"
            );
            assert_eq!(snap.live.pipelines, w.live.pipelines, "frame {i}");
            assert_eq!(
                snap.memory.allocated_bytes, w.memory.allocated_bytes,
                "frame {i}"
            );
            assert_eq!(
                snap.memory.reserved_bytes, w.memory.reserved_bytes,
                "frame {i}"
            );
            assert_eq!(snap.stats.meshes, w.stats.meshes, "frame {i}");
            assert_eq!(snap.stats.retired, 0, "frame {i}");
            rss_max = rss_max.max(rss);
            assert!(
                rss <= w_rss + (4 << 20),
                "frame {i}: resident set {rss} B, {w_rss} B after warm-up"
            );
        }
        let (_, w_rss) = warm.expect("at least 200 frames");
        print(&format!("{frames} frames"), &snapshot(&renderer, gpu));
        eprintln!(
            "resident set after warm-up {:.1} MiB, largest after {:.1} MiB (drift {:+.2} MiB)",
            w_rss as f64 / 1048576.0,
            rss_max as f64 / 1048576.0,
            (rss_max as f64 - w_rss as f64) / 1048576.0
        );
    });
}

/// A caller's target is checked before anything is recorded: each listed colour format
/// gives its target format, an unlisted one (same size and usage) is refused by name, and so
/// is an unlisted depth format or a depth image of another size.
#[test]
fn a_callers_target_of_an_unlisted_format_or_size_is_refused_by_name() {
    use ambit::render::{RenderError, TargetFormat};
    let host = host::Host::new().unwrap();
    let color = vk::ImageUsageFlags::COLOR_ATTACHMENT;
    let depth = vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT;
    let listed = [
        (vk::Format::R8G8B8A8_SRGB, TargetFormat::Rgba8Srgb),
        (vk::Format::B8G8R8A8_SRGB, TargetFormat::Rgba8Srgb),
        (vk::Format::R16G16B16A16_SFLOAT, TargetFormat::Rgba16F),
        (vk::Format::R32G32B32A32_SFLOAT, TargetFormat::Rgba32F),
    ];
    let unlisted = [
        vk::Format::R8G8B8A8_UNORM,
        vk::Format::B8G8R8A8_UNORM,
        vk::Format::R16G16B16A16_UNORM,
    ];
    let colors: Vec<host::HostImage> = listed
        .iter()
        .map(|(f, _)| *f)
        .chain(unlisted)
        .map(|f| host.image(8, 6, f, color).unwrap())
        .collect();
    let depths: Vec<host::HostImage> = [
        (8, vk::Format::D32_SFLOAT),
        (8, vk::Format::D32_SFLOAT_S8_UINT),
        (4, vk::Format::D32_SFLOAT),
    ]
    .into_iter()
    .map(|(w, f)| host.image(w, 6, f, depth).unwrap())
    .collect();
    {
        let gpu = Gpu::from_raw(host.raw_gpu()).unwrap();
        let mut renderer = Renderer::new(&gpu).unwrap();
        let s = scene(1);
        let mut attempt = |c: &host::HostImage, d: Option<&host::HostImage>| {
            // SAFETY: the host's images and views, alive until the end of this test; the
            // command buffer below completes before the renderer is dropped.
            let (ci, di) = unsafe {
                (
                    ExternalImage::new_2d(c.image, c.view, c.format, c.width, c.height),
                    d.map(|d| ExternalImage::new_2d(d.image, d.view, d.format, d.width, d.height)),
                )
            };
            let target = RenderTarget {
                color: TargetImage::new(
                    &ci,
                    vk::ImageLayout::UNDEFINED,
                    vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                )
                .unwrap(),
                depth: di.as_ref().map(|d| {
                    TargetImage::new(
                        d,
                        vk::ImageLayout::UNDEFINED,
                        vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
                    )
                    .unwrap()
                }),
            };
            let cb = host.begin().unwrap();
            // SAFETY: a primary command buffer of the host's queue family, recording.
            let mut cmd = unsafe { ExternalCommandBuffer::new(cb) };
            let result = renderer.record(&s, &mut cmd, &target).map(|p| p.format);
            host.submit_and_wait(&[cb]).unwrap();
            // SAFETY: the host waited for the submission.
            unsafe { gpu.recordings_completed(gpu.recordings()) };
            result
        };
        for (c, (format, want)) in colors.iter().zip(listed) {
            assert_eq!(attempt(c, None).unwrap(), want, "{format:?}");
        }
        for (c, format) in colors[listed.len()..].iter().zip(unlisted) {
            let err = attempt(c, None).unwrap_err();
            let says = format!("colour format {format:?} is not supported");
            assert!(
                matches!(&err, RenderError::Target(m) if m.contains(&says)),
                "{err}"
            );
        }
        let half = &colors[2];
        assert_eq!(
            attempt(half, Some(&depths[0])).unwrap(),
            TargetFormat::Rgba16F
        );
        let err = attempt(half, Some(&depths[1])).unwrap_err().to_string();
        assert!(
            err.contains("depth format D32_SFLOAT_S8_UINT is not supported"),
            "{err}"
        );
        let err = attempt(half, Some(&depths[2])).unwrap_err().to_string();
        assert!(err.contains("differs from the colour extent"), "{err}");
    }
    for image in colors.into_iter().chain(depths) {
        host.destroy_image(image);
    }
    host.finish().unwrap();
}
