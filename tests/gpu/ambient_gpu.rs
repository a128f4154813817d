//! Image-based ambient on the GPU: every model's shader evaluation (the probe pass, which runs
//! the forward pass's `ambient.glsl`) against its CPU evaluation; the compute-filtered
//! irradiance cubemap against its CPU reference; a frame lit by a filtered cubemap against
//! the CPU reference renderer.

use crate::common;

use std::sync::Arc;

use ambit::lighting::fit::{fit, FitOptions};
use ambit::lighting::irradiance::irradiance_cubemap;
use ambit::lighting::{AmbientKind, AmbientModel};
use ambit::lighting::{Environment, Procedural};
use ambit::render::irradiance::{read_cube, IrradianceFilter};
use ambit::render::probe::AmbientProbe;
use glam::{Vec3, Vec4Swizzles};

/// A sky with a warm sun disc: every model has structure to reproduce.
fn sunny_sky() -> Environment {
    Procedural::Sun {
        sky: Vec3::new(0.2, 0.3, 0.5),
        sun: Vec3::new(40.0, 36.0, 30.0),
        direction: Vec3::new(0.4, 0.8, -0.3),
        angular_radius: 0.1,
    }
    .environment(16)
}

/// Unit normal of equirect pixel (i, j) of a `w × h` probe (conventions.md mapping).
fn probe_dir(i: u32, j: u32, w: u32, h: u32) -> Vec3 {
    ambit::lighting::image::equirect::Equirect::pixel_dir_of(w, h, i, j).as_vec3()
}

#[test]
fn every_model_evaluates_on_the_gpu_as_on_the_cpu() {
    let env = sunny_sky();
    let options = FitOptions {
        cubemap_resolution: 8,
        report_normals: 200,
        ..Default::default()
    };
    let mut models: Vec<AmbientModel> = [
        AmbientKind::Constant,
        AmbientKind::Hemispheric,
        AmbientKind::Sh4,
        AmbientKind::Sh9,
        AmbientKind::SixDirection,
        AmbientKind::Cubemap,
    ]
    .into_iter()
    .map(|k| fit(&env, k, &options).unwrap().model)
    .collect();
    models.push(AmbientModel::lecture_six_direction());
    common::with_gpu(|gpu| {
        let probe = AmbientProbe::new(gpu).unwrap();
        for model in &models {
            let (w, h) = (64, 32);
            let frame = probe.render(gpu, model, w).unwrap();
            assert_eq!((frame.width, frame.height), (w, h));
            let scale = (0..h)
                .flat_map(|j| (0..w).map(move |i| (i, j)))
                .map(|(i, j)| model.eval(probe_dir(i, j, w, h)).max_element())
                .fold(0.0f32, f32::max);
            let mut worst = 0.0f32;
            for j in 0..h {
                for i in 0..w {
                    let cpu = model.eval(probe_dir(i, j, w, h));
                    let got = frame.at(i, j).xyz();
                    worst = worst.max((got - cpu).abs().max_element() / scale);
                }
            }
            // f32 parameters: the formulas agree to rounding (measured ≤ 2.3e-7 on lavapipe).
            // The cubemap also depends on the driver's bilinear weights: lavapipe filters in
            // f32 (measured 1.5e-7), but Vulkan only guarantees 4 sub-texel bits, so the bound
            // leaves room for real GPUs.
            let tolerance = if model.kind() == AmbientKind::Cubemap {
                5e-3
            } else {
                1e-5
            };
            eprintln!("{:14} max relative error {worst:.2e}", model.kind().name());
            assert!(
                worst <= tolerance,
                "{}: {worst:e} > {tolerance:e}",
                model.kind().name()
            );
        }
    });
}

#[test]
fn gpu_filtered_irradiance_cube_matches_the_cpu_filter() {
    let env = sunny_sky();
    for resolution in [4u32, 9] {
        let cpu = irradiance_cubemap(&env, resolution);
        let gpu_map = common::with_gpu(|gpu| {
            let filter = IrradianceFilter::new(gpu).unwrap();
            let cube = filter.run(gpu, &env, resolution).unwrap();
            read_cube(gpu, &cube).unwrap()
        });
        assert_eq!(gpu_map.size, resolution);
        let mut worst = 0.0f32;
        for f in 0..6 {
            for (a, b) in gpu_map.faces[f].iter().zip(&cpu.faces[f]) {
                worst = worst.max(((*a - *b).abs() / b.abs().max(Vec3::splat(1e-6))).max_element());
            }
        }
        eprintln!("resolution {resolution}: max relative error {worst:.2e}");
        // f32 accumulation over ~1.8k samples against f64.
        assert!(worst < 2e-5, "resolution {resolution}: {worst:e}");
    }
}

/// A constant environment filters to the constant, up to the discretization of the clamped
/// cosine at the horizon: Σ max(0, n·ω)ΔΩ over a cube's texel centres is π only within about
/// 1.5e-3 (measured 1.1e-3 at 8², 1.3e-3 at 16²: the kink of the clamped cosine makes the
/// midpoint rule's error first order in the texel size where the horizon cuts texels).
#[test]
fn constant_environment_filters_to_the_constant() {
    let l = Vec3::new(0.7, 0.5, 0.25);
    let env = Procedural::Constant { radiance: l }.environment(16);
    let map = common::with_gpu(|gpu| {
        let filter = IrradianceFilter::new(gpu).unwrap();
        read_cube(gpu, &filter.run(gpu, &env, 5).unwrap()).unwrap()
    });
    for face in &map.faces {
        for t in face {
            assert!(((*t - l).abs() / l).max_element() < 2e-3, "{t} vs {l}");
        }
    }
}

#[test]
fn frame_lit_by_a_gpu_filtered_cubemap_matches_the_reference() {
    let env = Arc::new(sunny_sky());
    let text = r#"
[output]
width = 96
height = 72
[camera]
projection = "perspective"
position = [0.0, 1.0, 4.0]
target = [0.0, 0.5, 0.0]
fov_y_degrees = 45.0
[[objects]]
mesh = "sphere"
translation = [0.0, 0.8, 0.0]
scale = 0.8
[objects.material]
diffuse = [0.8, 0.8, 0.8]
[[objects]]
mesh = "plane"
scale = 3.0
"#;
    let mut scene = ambit::scene::parse_scene(text, "t".as_ref(), ".".as_ref())
        .and_then(|d| d.resolve())
        .unwrap();
    scene.ambient = ambit::scene::Ambient::FilteredCubemap {
        environment: env,
        resolution: 8,
    };
    let gpu_frame = common::with_gpu(|gpu| {
        let mut renderer = ambit::render::Renderer::new(gpu).unwrap();
        let first = renderer.render(&scene).unwrap();
        // Re-rendering reuses the filtered cube and reproduces the frame exactly.
        let again = renderer.render(&scene).unwrap();
        assert_eq!(first, again);
        assert_eq!(renderer.resource_stats().cubes, 1);
        let mut coarser = scene.clone();
        if let ambit::scene::Ambient::FilteredCubemap { resolution, .. } = &mut coarser.ambient {
            *resolution = 4;
        }
        renderer.render(&coarser).unwrap();
        assert_eq!(
            renderer.resource_stats().cubes,
            2,
            "a new resolution is a new cube"
        );
        first
    });
    let reference = ambit::reference::render(&scene, &Default::default()).unwrap();
    let report = ambit::compare::compare(
        &gpu_frame,
        &reference.frame,
        &ambit::compare::Tolerance::default(),
        Some(&reference.edge_mask),
    )
    .unwrap();
    eprintln!("{report}");
    assert!(report.passed, "{report}");
    common::assert_linear_match("lit by a filtered cube", &gpu_frame, &reference);
}
