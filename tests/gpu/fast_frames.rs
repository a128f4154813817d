//! The fast-frame paths against the uber variant and the CPU reference (validation on):
//! every specialized variant and target format on every sample scene, back-face culling and
//! two-sided shading seen from both sides, the floor variant's constant, and the sphere-grid
//! frame against the wgpu peer's PNG, and Phong's power on its two paths.

use crate::common;

use std::path::{Path, PathBuf};

use ambit::color::srgb8_to_linear;
use ambit::compare::{compare, write_failure_images, Tolerance};
use ambit::frame::Frame;
use ambit::reference::ReferenceOptions;
use ambit::render::{FrameOptions, OutputNeeds, Renderer, ShaderSelection, TargetFormat};
use ambit::scene::Scene;
use ambit::scene::{load_scene, parse_scene};
use glam::{Vec3, Vec4};

fn failure_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/test-failures")
}

fn sample_scenes() -> Vec<(String, Scene)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("samples/scenes");
    let have_data = ambit::testdata::dir().is_some();
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    assert!(paths.len() >= 9, "sample scenes missing: {paths:?}");
    paths
        .into_iter()
        .filter(|p| have_data || !std::fs::read_to_string(p).unwrap().contains("shared/data"))
        .map(|p| {
            let mut scene = load_scene(&p).unwrap();
            let aspect = scene.width as f32 / scene.height as f32;
            scene.width = 160;
            scene.height = (160.0 / aspect).round() as u32;
            (p.file_stem().unwrap().to_string_lossy().into_owned(), scene)
        })
        .collect()
}

fn render(
    renderer: &mut Renderer,
    scene: &Scene,
    selection: ShaderSelection,
    format: TargetFormat,
) -> Frame {
    renderer
        .render_with(scene, &FrameOptions { selection, format })
        .unwrap();
    renderer.frame().unwrap()
}

/// The largest measure of how far the specialized frame `spec` is from the uber frame `uber`
/// of the same scene, in units of its bound (≤ 1 passes). The two run the same formula except
/// for Phong's power. A whole γ compiled in is raised to by squaring (relative error
/// ≤ (γ − 1)·2^-24); the uber variant takes the driver's `pow`, held to γ·2^-19 relative
/// (`whole_shininess_is_raised_by_squaring_to_within_its_rounding`). Every term of a pixel
/// is ≥ 0, so its lobe is at most the pixel itself. Per channel the bound is therefore
/// 2e-6·max(1, |b|) for f32 rounding, plus (γ·2^-19 + (γ − 1)·2^-24)·|b| for the power, with
/// γ the largest shininess of the scene's specular materials.
fn specialized_vs_uber(spec: &Frame, uber: &Frame, scene: &Scene) -> f32 {
    let gamma = scene
        .objects
        .iter()
        .filter(|o| o.material.specular.max_element() > 0.0)
        .map(|o| o.material.shininess)
        .fold(0.0, f32::max);
    let power = gamma * 2f32.powi(-19) + (gamma - 1.0).max(0.0) * 2f32.powi(-24);
    spec.pixels
        .iter()
        .zip(&uber.pixels)
        .flat_map(|(p, q)| {
            (0..4).map(move |c| {
                let bound = 2e-6 * q[c].abs().max(1.0) + power * q[c].abs();
                (p[c] - q[c]).abs() / bound
            })
        })
        .fold(0.0, f32::max)
}

/// Largest `|a − b| / max(1, |b|)` over every channel (alpha included).
fn max_rel(a: &Frame, b: &Frame) -> f32 {
    a.pixels
        .iter()
        .zip(&b.pixels)
        .flat_map(|(p, q)| (0..4).map(move |c| (p[c] - q[c]).abs() / q[c].abs().max(1.0)))
        .fold(0.0, f32::max)
}

#[test]
fn every_variant_and_format_agrees_with_the_uber_variant_and_the_reference() {
    common::with_gpu(|gpu| {
        let mut renderer = Renderer::new(gpu).unwrap();
        for (name, scene) in sample_scenes() {
            let uber = render(
                &mut renderer,
                &scene,
                ShaderSelection::Uber,
                TargetFormat::Rgba32F,
            );
            let spec32 = render(
                &mut renderer,
                &scene,
                ShaderSelection::Specialized,
                TargetFormat::Rgba32F,
            );
            let spec16 = render(
                &mut renderer,
                &scene,
                ShaderSelection::Specialized,
                TargetFormat::Rgba16F,
            );
            // Same math in another arrangement: f32 rounding and Phong's power.
            let e = specialized_vs_uber(&spec32, &uber, &scene);
            assert!(
                e <= 1.0,
                "{name}: specialized vs uber (rgba32f) differ by {e} of the bound"
            );
            // Half floats keep 11 significant bits; Vulkan lets the conversion round to nearest
            // or toward zero (llvmpipe truncates), so the error is under one unit in the last
            // place: relative ≤ 2^-10 (+ the subnormal spacing).
            for (h, f) in spec16.pixels.iter().zip(&spec32.pixels) {
                for c in 0..4 {
                    let bound = f[c].abs() * 2f32.powi(-10) + 2f32.powi(-24);
                    assert!(
                        (h[c] - f[c]).abs() <= bound,
                        "{name}: rgba16f {} vs {}",
                        h[c],
                        f[c]
                    );
                }
            }
            // The display images of every target and variant: within one code of the float
            // frame's own display encoding.
            let float_display = ambit::frame::DisplayImage::from_frame(&uber);
            for format in [TargetFormat::Rgba8Srgb, TargetFormat::Rgba16F] {
                for selection in [ShaderSelection::Specialized, ShaderSelection::Uber] {
                    renderer
                        .render_with(&scene, &FrameOptions { selection, format })
                        .unwrap();
                    let img = renderer.display_image().unwrap();
                    let worst = img
                        .rgb
                        .iter()
                        .zip(&float_display.rgb)
                        .map(|(a, b)| a.abs_diff(*b))
                        .max()
                        .unwrap();
                    assert!(
                        worst <= 1,
                        "{name}: {format:?} {selection:?} is {worst} codes off the float frame"
                    );
                }
            }
            // What `render` writes for a PNG, against the CPU reference under the policy.
            renderer
                .render_with(&scene, &FrameOptions::for_outputs(OutputNeeds::DISPLAY))
                .unwrap();
            let spec8 = renderer.display_image().unwrap();
            let reference = ambit::reference::render(&scene, &ReferenceOptions::default()).unwrap();
            let frame8 = Frame {
                width: spec8.width,
                height: spec8.height,
                pixels: spec8
                    .rgb
                    .chunks_exact(3)
                    .zip(&spec32.pixels)
                    .map(|(c, f)| {
                        Vec4::new(
                            srgb8_to_linear(c[0]),
                            srgb8_to_linear(c[1]),
                            srgb8_to_linear(c[2]),
                            f.w,
                        )
                    })
                    .collect(),
            };
            let report = compare(
                &frame8,
                &reference.frame,
                &Tolerance::default(),
                Some(&reference.edge_mask),
            )
            .unwrap();
            if !report.passed {
                let _ = write_failure_images(
                    &failure_dir(),
                    &format!("fast-{name}"),
                    &frame8,
                    &reference.frame,
                );
            }
            assert!(report.passed, "{name}: PNG frame vs reference:\n{report}");
            // The float frame against the reference in the float domain.
            common::assert_linear_match(&format!("fast-{name}"), &spec32, &reference);
        }
    });
}

/// A frame read in place (on a CPU device the colour target is a host-readable linear image,
/// read without a copy) equals the frame read through a copy into a buffer, bit for bit, as
/// float frames and display images, in every target format, at sizes whose rows are padded
/// in both (odd widths) and at the size of the one before (targets kept).
#[test]
fn frames_read_in_place_equal_frames_read_through_a_copy() {
    common::with_gpu(|gpu| {
        let cpu_device = gpu.info().device_type == ambit::vk::DeviceType::Cpu;
        let mut in_place = Renderer::new(gpu).unwrap();
        let mut copied = Renderer::new(gpu).unwrap();
        copied.set_read_in_place(false);
        let scenes = sample_scenes();
        let mut compared = 0;
        for (name, base) in scenes.iter().filter(|(n, _)| {
            ["sphere_grid", "environment_sh9", "orthographic_cubes"].contains(&n.as_str())
        }) {
            for (width, height) in [(67, 41), (67, 41), (160, 90)] {
                let mut scene = base.clone();
                (scene.width, scene.height) = (width, height);
                for format in TargetFormat::ALL {
                    let a = render(&mut in_place, &scene, ShaderSelection::Specialized, format);
                    // Where the device reads in place, this renderer did (else the test would
                    // compare a copy with a copy).
                    let expected =
                        cpu_device && gpu.info().reads_in_place(format.vk(), width, height);
                    assert_eq!(in_place.reads_in_place(), expected, "{name} {format:?}");
                    let b = render(&mut copied, &scene, ShaderSelection::Specialized, format);
                    assert!(
                        !copied.reads_in_place(),
                        "{name}: the copy was read in place"
                    );
                    assert_eq!(a.pixels.len(), (width * height) as usize);
                    assert!(
                        a.pixels
                            .iter()
                            .zip(&b.pixels)
                            .all(|(p, q)| p.to_array().map(f32::to_bits)
                                == q.to_array().map(f32::to_bits)),
                        "{name} {format:?} {width}x{height}: float frames differ"
                    );
                    assert_eq!(
                        in_place.display_image().unwrap(),
                        copied.display_image().unwrap(),
                        "{name} {format:?} {width}x{height}: display images differ"
                    );
                    compared += 1;
                }
            }
        }
        assert_eq!(compared, 3 * 3 * 3);
        // lavapipe reads every target format in place.
        if gpu.info().name.contains("llvmpipe") {
            for format in TargetFormat::ALL {
                assert!(
                    gpu.info().reads_in_place(format.vk(), 1920, 1080),
                    "{format:?}"
                );
            }
        }
    });
}

#[test]
fn the_floor_variant_writes_the_diffuse_colour_where_covered() {
    common::with_gpu(|gpu| {
        let mut renderer = Renderer::new(gpu).unwrap();
        let scene = ambit::scene::default_scene();
        let mut small = scene.clone();
        small.width = 96;
        small.height = 54;
        let floor = render(
            &mut renderer,
            &small,
            ShaderSelection::Floor,
            TargetFormat::Rgba32F,
        );
        let reference = ambit::reference::render(&small, &ReferenceOptions::default()).unwrap();
        let mut covered = 0;
        for (i, p) in floor.pixels.iter().enumerate() {
            let id = reference.object_id[i];
            if reference.edge_mask[i] {
                continue;
            }
            let expected = if id == ambit::reference::BACKGROUND {
                small.background.extend(0.0)
            } else {
                covered += 1;
                small.objects[id as usize].material.diffuse.extend(1.0)
            };
            assert_eq!(*p, expected, "pixel {i}");
        }
        assert!(covered > 1000, "{covered}");
    });
}

/// A unit sphere (one-sided) and a plane (two-sided) at the origin seen from `eye`, lit by
/// a directional light toward `toward_light`.
fn facing_scene(eye: Vec3, toward_light: Vec3, mesh: &str, two_sided: Option<bool>) -> Scene {
    let two = two_sided.map_or(String::new(), |b| format!("two_sided = {b}\n"));
    let text = format!(
        r#"
[output]
width = 64
height = 64
background = [0.1, 0.2, 0.3]
[camera]
projection = "perspective"
position = [{}, {}, {}]
target = [0.0, 0.0, 0.0]
up = [0.0, 0.0, -1.0]
fov_y_degrees = 60.0
near = 0.05
[[lights]]
type = "directional"
color = [1.0, 1.0, 1.0]
direction = [{}, {}, {}]
[[objects]]
mesh = "{mesh}"
{two}[objects.material]
diffuse = [0.8, 0.6, 0.4]
"#,
        eye.x, eye.y, eye.z, toward_light.x, toward_light.y, toward_light.z
    );
    parse_scene(&text, Path::new("facing.toml"), Path::new("."))
        .and_then(|d| d.resolve())
        .unwrap()
}

#[test]
fn back_faces_are_culled_or_shaded_from_behind_like_the_reference() {
    common::with_gpu(|gpu| {
        let mut renderer = Renderer::new(gpu).unwrap();
        let above = Vec3::new(0.0, 3.0, 0.0);
        let below = Vec3::new(0.0, -3.0, 0.0);
        let up = Vec3::Y;
        let down = Vec3::NEG_Y;
        let m_d = Vec3::new(0.8, 0.6, 0.4);
        // (scene, expected colour at the centre pixel: None = background)
        let cases = [
            // The plane is two-sided: from below, its normal turns to −Y and the light from
            // below lights it fully; the light from above leaves it black.
            (
                "plane from above, lit from above",
                facing_scene(above, up, "plane", None),
                Some(m_d),
            ),
            (
                "plane from below, lit from below",
                facing_scene(below, down, "plane", None),
                Some(m_d),
            ),
            (
                "plane from below, lit from above",
                facing_scene(below, up, "plane", None),
                Some(Vec3::ZERO),
            ),
            // Made one-sided, the plane vanishes from below.
            (
                "one-sided plane from below",
                facing_scene(below, down, "plane", Some(false)),
                None,
            ),
            (
                "one-sided plane from above",
                facing_scene(above, up, "plane", Some(false)),
                Some(m_d),
            ),
            // A closed sphere seen from inside shows nothing (its faces all face away).
            (
                "sphere from inside",
                facing_scene(Vec3::new(0.0, 0.2, 0.0), up, "sphere", None),
                None,
            ),
            // Made two-sided, its inside shows: the bottom's outward normal −Y turns to +Y,
            // toward the viewer and the light.
            (
                "two-sided sphere from inside",
                facing_scene(Vec3::new(0.0, 0.2, 0.0), up, "sphere", Some(true)),
                Some(m_d),
            ),
            (
                "sphere from outside",
                facing_scene(above, up, "sphere", None),
                Some(m_d),
            ),
        ];
        for (name, scene, expected) in cases {
            let gpu_frame = render(
                &mut renderer,
                &scene,
                ShaderSelection::Specialized,
                TargetFormat::Rgba32F,
            );
            let reference = ambit::reference::render(&scene, &ReferenceOptions::default()).unwrap();
            let centre = gpu_frame.at(32, 32);
            match expected {
                None => assert_eq!(centre, scene.background.extend(0.0), "{name}"),
                Some(c) => {
                    assert_eq!(centre.w, 1.0, "{name}: not covered");
                    assert!(
                        (centre.truncate() - c).abs().max_element() < 1e-3,
                        "{name}: {centre} vs {c}"
                    );
                }
            }
            let report = compare(
                &gpu_frame,
                &reference.frame,
                &Tolerance::default(),
                Some(&reference.edge_mask),
            )
            .unwrap();
            assert!(report.passed, "{name}: GPU vs reference:\n{report}");
            common::assert_linear_match(name, &gpu_frame, &reference);
            assert_eq!(
                reference.frame.at(32, 32).w,
                centre.w,
                "{name}: coverage differs"
            );
        }
    });
}

#[test]
fn sphere_grid_matches_the_wgpu_peer_within_one_code() {
    let peer = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/peers/wgpu-bench/sphere-grid-1080.png");
    if !peer.exists() {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "{} is missing",
            peer.display()
        );
        eprintln!("skipped: {} is missing", peer.display());
        return;
    }
    let expected = image::open(&peer).unwrap().to_rgb8();
    common::with_gpu(|gpu| {
        let mut renderer = Renderer::new(gpu).unwrap();
        let scene = load_scene(
            &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("samples/scenes/sphere_grid.toml"),
        )
        .unwrap();
        assert_eq!((scene.width, scene.height), expected.dimensions());
        renderer
            .render_with(&scene, &FrameOptions::for_outputs(OutputNeeds::DISPLAY))
            .unwrap();
        let ours = renderer.display_image().unwrap();
        let mut worst = 0;
        let mut differing = 0;
        for (a, b) in ours.rgb.iter().zip(expected.as_raw()) {
            let d = a.abs_diff(*b);
            worst = worst.max(d);
            differing += (d > 0) as usize;
        }
        assert!(
            worst <= 1,
            "sphere-grid differs from the peer by up to {worst}/255"
        );
        // Coverage and shading agree: most bytes are identical.
        assert!(differing * 20 < ours.rgb.len(), "{differing} bytes differ");
        // The peer's documented check pixel: (960, 540) is (178, 163, 143).
        let i = (540 * 1920 + 960) * 3;
        let centre = [ours.rgb[i], ours.rgb[i + 1], ours.rgb[i + 2]];
        assert!(
            centre
                .iter()
                .zip([178u8, 163, 143])
                .all(|(a, b)| a.abs_diff(b) <= 1),
            "{centre:?}"
        );
    });
}

#[test]
fn steady_state_frames_create_no_vulkan_objects() {
    common::with_gpu(|gpu| {
        let mut renderer = Renderer::new(gpu).unwrap();
        let mut scene = ambit::scene::default_scene();
        scene.width = 64;
        scene.height = 36;
        let options = FrameOptions::for_outputs(OutputNeeds::DISPLAY);
        renderer.render_with(&scene, &options).unwrap();
        let first = gpu.object_counts();
        let pipelines = renderer.resource_stats().pipelines;
        assert!(first.pipelines >= 1 && first.buffers >= 3 && first.command_buffers >= 1);
        for _ in 0..3 {
            renderer.draw(&scene, &options).unwrap();
            renderer.render_with(&scene, &options).unwrap();
            renderer.read_back().unwrap();
        }
        assert_eq!(gpu.object_counts(), first, "steady-state frames allocated");
        // A moved camera is uniforms only (the scene's materials and lights are compiled in).
        scene.camera.position.x += 0.5;
        renderer.render_with(&scene, &options).unwrap();
        assert_eq!(gpu.object_counts(), first);
        // Another variant is one more pipeline (and its descriptor set), made once.
        let uber = FrameOptions {
            selection: ShaderSelection::Uber,
            ..options
        };
        renderer.render_with(&scene, &uber).unwrap();
        let with_uber = gpu.object_counts();
        assert_eq!(with_uber.pipelines, first.pipelines + 1);
        assert_eq!(with_uber.descriptor_sets, first.descriptor_sets + 1);
        renderer.render_with(&scene, &uber).unwrap();
        renderer.render_with(&scene, &options).unwrap();
        assert_eq!(gpu.object_counts(), with_uber);
        assert_eq!(renderer.resource_stats().pipelines, pipelines + 1);
    });
}

/// The specialized variants compile the scene's ambient into their pipeline (specialization
/// constants; the uber variant reads the uniform block). One renderer draws the default scene
/// under 12 ambients of every model with slots in turn, then the first again: each frame
/// equals the uber variant's to f32 rounding (so every slot reached its constant), the
/// ambients give different frames, at most `SPECIALIZED_PIPELINES` specialized pipelines stay,
/// and the first ambient's pipeline, evicted and made again, draws the same frame bit for bit.
#[test]
fn each_ambient_is_compiled_into_its_pipeline_and_old_pipelines_are_evicted() {
    use ambit::lighting::AmbientModel;
    use ambit::render::SPECIALIZED_PIPELINES;
    use ambit::scene::Ambient;
    let v = |k: usize, i: usize| {
        let t = (k * 9 + i) as f32;
        Vec3::new(
            0.3 + 0.1 * (t * 0.7).sin(),
            0.25 + 0.1 * (t * 1.3).cos(),
            0.2 + 0.02 * t,
        )
    };
    let ambient = |k: usize| match k % 6 {
        0 | 5 => AmbientModel::Sh9(std::array::from_fn(|i| v(k, i) * (1.0 / (1 + i) as f32))),
        1 => AmbientModel::Constant { color: v(k, 0) },
        2 => AmbientModel::Hemispheric {
            sky: v(k, 0),
            ground: v(k, 1) * 0.5,
            direction: v(k, 2).normalize(),
        },
        3 => AmbientModel::Sh4(std::array::from_fn(|i| v(k, i) * (1.0 / (1 + i) as f32))),
        _ => AmbientModel::SixDirection(std::array::from_fn(|i| v(k, i))),
    };
    common::with_gpu(|gpu| {
        let mut renderer = Renderer::new(gpu).unwrap();
        let mut scene = ambit::scene::default_scene();
        (scene.width, scene.height) = (48, 32);
        let mut first = None;
        let mut previous: Option<Frame> = None;
        for k in 0..12 {
            scene.ambient = Ambient::Model(ambient(k));
            let uber = render(
                &mut renderer,
                &scene,
                ShaderSelection::Uber,
                TargetFormat::Rgba32F,
            );
            let spec = render(
                &mut renderer,
                &scene,
                ShaderSelection::Specialized,
                TargetFormat::Rgba32F,
            );
            let e = specialized_vs_uber(&spec, &uber, &scene);
            assert!(
                e <= 1.0,
                "ambient {k}: specialized vs uber differ by {e} of the bound"
            );
            if let Some(p) = &previous {
                assert!(
                    max_rel(&spec, p) > 1e-3,
                    "ambient {k} drew the previous frame"
                );
            }
            // The uber variant's pipeline plus the specialized ones kept.
            let pipelines = renderer.resource_stats().pipelines;
            assert!(
                pipelines <= SPECIALIZED_PIPELINES + 1,
                "ambient {k}: {pipelines} pipelines"
            );
            first.get_or_insert_with(|| spec.clone());
            previous = Some(spec);
        }
        assert_eq!(
            renderer.resource_stats().pipelines,
            SPECIALIZED_PIPELINES + 1,
            "the specialized pipelines were not kept up to the limit"
        );
        scene.ambient = Ambient::Model(ambient(0));
        let again = render(
            &mut renderer,
            &scene,
            ShaderSelection::Specialized,
            TargetFormat::Rgba32F,
        );
        assert_eq!(again.pixels, first.unwrap().pixels);
    });
}

/// Materials and lights compiled in (specialization constants, one pipeline per distinct
/// material): the default scene (4 materials, a directional and a point light) draws as the
/// uber variant does while its point light moves, compiled in (new pipelines per position,
/// the same frame again for a position seen before) or, with `set_compile_in_scene(false)`,
/// read from the uniform block by one pipeline that every position shares; a scene with more
/// than `BAKED_MATERIALS` materials reads them all from one pipeline.
#[test]
fn materials_and_lights_are_compiled_in_unless_turned_off() {
    use ambit::render::gpu_layout::GpuMaterial;
    use ambit::render::{BAKED_MATERIALS, SPECIALIZED_PIPELINES};
    use ambit::scene::Light;
    common::with_gpu(|gpu| {
        let mut reference = Renderer::new(gpu).unwrap();
        let mut scene = ambit::scene::default_scene();
        (scene.width, scene.height) = (48, 32);
        let distinct = |scene: &Scene| {
            let mut seen: Vec<GpuMaterial> = Vec::new();
            for o in &scene.objects {
                let m = GpuMaterial::new(&o.material);
                if !seen.contains(&m) {
                    seen.push(m);
                }
            }
            seen.len()
        };
        let d = distinct(&scene);
        assert!((2..=BAKED_MATERIALS).contains(&d), "{d} materials");
        let mut frame = |renderer: &mut Renderer, scene: &Scene, what: &str| {
            let uber = render(
                &mut reference,
                scene,
                ShaderSelection::Uber,
                TargetFormat::Rgba32F,
            );
            let spec = render(
                renderer,
                scene,
                ShaderSelection::Specialized,
                TargetFormat::Rgba32F,
            );
            let e = specialized_vs_uber(&spec, &uber, scene);
            assert!(
                e <= 1.0,
                "{what}: specialized vs uber differ by {e} of the bound"
            );
            (spec, renderer.resource_stats().pipelines)
        };
        let move_point = |scene: &mut Scene, k: usize| {
            for l in &mut scene.lights {
                if let Light::Point { position, .. } = l {
                    *position = Vec3::new(2.5 - 0.5 * k as f32, 3.0, 2.0);
                }
            }
        };
        // Compiled in: a pipeline per material and light position, the least recently used
        // beyond the limit evicted; a position seen before draws the same frame bit for bit.
        let mut renderer = Renderer::new(gpu).unwrap();
        let (first, pipelines) = frame(&mut renderer, &scene, "compiled in, frame 0");
        assert_eq!(pipelines, d);
        for k in 1..4 {
            move_point(&mut scene, k);
            let (_, pipelines) = frame(&mut renderer, &scene, &format!("compiled in, frame {k}"));
            assert_eq!(pipelines, ((k + 1) * d).min(SPECIALIZED_PIPELINES));
        }
        move_point(&mut scene, 0);
        let (again, _) = frame(&mut renderer, &scene, "compiled in, frame 0 again");
        assert_eq!(again.pixels, first.pixels);

        // Read from uniforms: one pipeline for every position.
        let mut reading = Renderer::new(gpu).unwrap();
        reading.set_compile_in_scene(false);
        for k in 0..4 {
            move_point(&mut scene, k);
            let (_, pipelines) = frame(&mut reading, &scene, &format!("read, frame {k}"));
            assert_eq!(pipelines, 1);
        }

        // More distinct materials than compiled in: one pipeline reads them all.
        let mut many = Renderer::new(gpu).unwrap();
        let mut crowd = scene.clone();
        let ball = crowd.objects[1].clone();
        for k in 0..BAKED_MATERIALS + 2 {
            let mut o = ball.clone();
            o.material.diffuse = Vec3::new(0.1 * k as f32, 0.5, 0.3);
            crowd.objects.push(o);
        }
        assert!(distinct(&crowd) > BAKED_MATERIALS);
        assert_eq!(frame(&mut many, &crowd, "crowd").1, 1);
    });
}

/// The unit sphere of [`facing_scene`] with only a Phong lobe (m_D = 0, m_S = 1, its white
/// directional light, no ambient, a black background): each covered pixel is clamp(w_r·r)^γ
/// itself.
fn lobe_scene(gamma: f32) -> Scene {
    let mut scene = facing_scene(
        Vec3::new(0.0, 3.0, 0.0),
        Vec3::new(0.3, 0.8, 0.4),
        "sphere",
        None,
    );
    let m = &mut scene.objects[0].material;
    (m.diffuse, m.specular, m.shininess) = (Vec3::ZERO, Vec3::ONE, gamma);
    scene.background = Vec3::ZERO;
    // Enough pixels in the highlight at γ = 255.
    (scene.width, scene.height) = (96, 96);
    scene
}

/// Phong's power: a whole shininess compiled into the pipeline is raised to by repeated
/// squaring, so each pixel of the lobe at γ is the lobe at γ = 1 (the clamped cosine s itself,
/// no power taken) raised to γ, to within the products' rounding: at most γ − 1 roundings
/// compound, relative (γ − 1)·2^-24 (plus the smallest normal, for products flushed to 0).
/// A fractional γ, and every γ read from the uniform block, go through the driver's pow
/// (exp2(γ·log2 s)), held to a looser bound; γ = 0 is the indicator of s > 0 on both paths.
#[test]
fn whole_shininess_is_raised_by_squaring_to_within_its_rounding() {
    common::with_gpu(|gpu| {
        for compiled_in in [true, false] {
            let mut renderer = Renderer::new(gpu).unwrap();
            renderer.set_compile_in_scene(compiled_in);
            let mut lobe = |gamma: f32| {
                let f = render(
                    &mut renderer,
                    &lobe_scene(gamma),
                    ShaderSelection::Specialized,
                    TargetFormat::Rgba32F,
                );
                f.pixels
            };
            let s = lobe(1.0);
            let covered: Vec<usize> = (0..s.len()).filter(|&i| s[i].w == 1.0).collect();
            let lit = covered.iter().filter(|&&i| s[i].x > 0.0).count();
            assert!(
                lit > 300 && covered.len() > lit + 300,
                "{lit} of {}",
                covered.len()
            );
            for (i, p) in s.iter().enumerate() {
                assert!(
                    p.x >= 0.0 && p.x <= 1.0 && p.x == p.y && p.x == p.z,
                    "pixel {i}: {p}"
                );
            }
            for gamma in [0.0f32, 2.0, 3.0, 32.0, 255.0, 7.5] {
                let f = lobe(gamma);
                let whole = compiled_in && gamma >= 1.0 && gamma.fract() == 0.0;
                // The driver's pow: exp2 of an approximate log2 scaled by γ.
                let rel = if whole {
                    (gamma as f64 - 1.0) * 2f64.powi(-24)
                } else {
                    gamma as f64 * 2f64.powi(-19)
                };
                let mut strong = 0;
                for &i in &covered {
                    let base = s[i].x as f64;
                    let got = f[i].x as f64;
                    if gamma == 0.0 {
                        let want = if base > 0.0 { 1.0 } else { 0.0 };
                        assert_eq!(got, want, "γ = 0, pixel {i}: s = {base}");
                        continue;
                    }
                    let want = base.powf(gamma as f64);
                    let bound = rel * want + f32::MIN_POSITIVE as f64;
                    assert!(
                        (got - want).abs() <= bound,
                        "γ = {gamma} (compiled in: {compiled_in}), pixel {i}: s = {base}, \
                         got {got:e}, want {want:e}, off by {:e} of it",
                        (got - want).abs() / want
                    );
                    strong += (want > 1e-3) as usize;
                }
                assert!(
                    gamma == 0.0 || strong > 20,
                    "γ = {gamma}: {strong} pixels above 1e-3"
                );
            }
        }
    });
}
