//! The Vulkan core: exact pixels of a known frame, upload/readback round trips, the
//! validation counter, and the error paths users hit.

use crate::common;

use std::sync::Arc;

use ambit::frame::Frame;
use ambit::lighting::AmbientModel;
use ambit::render::test_support::{round_trip_buffer, round_trip_image};
use ambit::render::Renderer;
use ambit::scene::{Ambient, Camera, Material, Mesh, Object, Projection, Scene};
use glam::{Mat4, Vec3};

/// A quad in the plane z = `z` spanning `[x0, x1] × [y0, y1]`, facing +Z.
fn quad(x0: f32, x1: f32, y0: f32, y1: f32, z: f32) -> Arc<Mesh> {
    Arc::new(Mesh {
        positions: vec![
            Vec3::new(x0, y0, z),
            Vec3::new(x1, y0, z),
            Vec3::new(x1, y1, z),
            Vec3::new(x0, y1, z),
        ],
        normals: vec![Vec3::Z; 4],
        indices: vec![0, 1, 2, 0, 2, 3],
    })
}

fn flat(name: &str, mesh: Arc<Mesh>, color: Vec3) -> Object {
    Object {
        name: name.into(),
        mesh,
        transform: Mat4::IDENTITY,
        material: Material {
            diffuse: Vec3::ZERO,
            specular: Vec3::ZERO,
            shininess: 1.0,
            emission: color,
            ambient: None,
        },
        two_sided: true,
    }
}

/// 16×16 orthographic view of [−1, 1]² looking down −Z: pixel (i, j) has its centre at
/// world x = −1 + (i + ½)/8, y = 1 − (j + ½)/8.
fn flat_scene(objects: Vec<Object>) -> Scene {
    Scene {
        width: 16,
        height: 16,
        camera: Camera {
            position: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            projection: Projection::Orthographic { half_height: 1.0 },
            near: 1.0,
            far: 10.0,
        },
        objects,
        lights: vec![],
        ambient: Ambient::Model(AmbientModel::None),
        background: Vec3::new(0.25, 0.5, 0.75),
        ambient_auto: None,
    }
}

fn render(scene: &Scene) -> Frame {
    common::with_gpu(|gpu| Renderer::new(gpu).unwrap().render(scene).unwrap())
}

#[test]
fn known_quads_cover_exact_pixels_in_depth_order_and_upright() {
    let red = Vec3::new(1.0, 0.0, 0.0);
    let green = Vec3::new(0.0, 0.5, 0.0);
    // Red: x ∈ [−0.5, 0.5], y ∈ [0.25, 0.75] at z = 0 (upper half of the image).
    // Green: x ∈ [0, 0.75], y ∈ [0.5, 1] at z = 1, nearer, drawn first, so it must still win.
    let scene = flat_scene(vec![
        flat("green", quad(0.0, 0.75, 0.5, 1.0, 1.0), green),
        flat("red", quad(-0.5, 0.5, 0.25, 0.75, 0.0), red),
    ]);
    let frame = render(&scene);
    let bg = scene.background.extend(0.0);
    for j in 0..16u32 {
        for i in 0..16u32 {
            let (x, y) = (-1.0 + (i as f32 + 0.5) / 8.0, 1.0 - (j as f32 + 0.5) / 8.0);
            let in_green = x > 0.0 && x < 0.75 && y > 0.5 && y < 1.0;
            let in_red = x > -0.5 && x < 0.5 && y > 0.25 && y < 0.75;
            let expected = if in_green {
                green.extend(1.0)
            } else if in_red {
                red.extend(1.0)
            } else {
                bg
            };
            assert_eq!(frame.at(i, j), expected, "pixel ({i}, {j})");
        }
    }
    // Upright: the red quad (world y > 0) occupies rows 2..=5, the top of the image.
    let red_rows: Vec<u32> = (0..16)
        .filter(|&j| (0..16).any(|i| frame.at(i, j) == red.extend(1.0)))
        .collect();
    assert_eq!(red_rows, vec![2, 3, 4, 5]);
}

#[test]
fn hdr_values_survive_unclamped() {
    let bright = Vec3::new(4.0, 0.5, 1e-3);
    let scene = flat_scene(vec![flat("hdr", quad(-1.0, 1.0, -1.0, 1.0, 0.0), bright)]);
    let frame = render(&scene);
    assert!(frame.pixels.iter().all(|p| *p == bright.extend(1.0)));
}

#[test]
fn buffers_round_trip_bit_exactly() {
    common::with_gpu(|gpu| {
        for len in [1usize, 3, 4, 255, 4097] {
            let data: Vec<u8> = (0..len).map(|i| (i * 7 + 3) as u8).collect();
            assert_eq!(round_trip_buffer(gpu, &data).unwrap(), data, "length {len}");
        }
    });
}

#[test]
fn images_round_trip_bit_exactly_with_padded_rows() {
    common::with_gpu(|gpu| {
        for (w, h, cube) in [(1, 1, false), (37, 5, false), (64, 3, false), (3, 3, true)] {
            let layers = if cube { 6 } else { 1 };
            let texels: Vec<[f32; 4]> = (0..w * h * layers)
                .map(|i| {
                    let f = i as f32;
                    [
                        f,
                        -f * 0.5,
                        f32::from_bits(0x3f80_0001 + i),
                        1.0 / (f + 1.0),
                    ]
                })
                .collect();
            let back = round_trip_image(gpu, w, h, cube, &texels, 256).unwrap();
            let bits = |v: &[[f32; 4]]| v.iter().flatten().map(|f| f.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&back), bits(&texels), "{w}x{h} cube={cube}");
        }
    });
}

#[test]
fn validation_counter_counts_injected_and_real_messages() {
    let gpu = ambit::vk::Gpu::new(&common::options()).unwrap();
    let log = gpu.validation_log();
    assert_eq!((log.errors(), log.warnings()), (0, 0));
    assert!(gpu.inject_validation_message(false, c"ambit test: a warning"));
    assert_eq!(log.warnings(), 1);
    gpu.provoke_validation_error().unwrap();
    assert!(
        log.errors() >= 1,
        "the layer reported nothing for an invalid buffer"
    );
    assert!(
        log.messages()
            .iter()
            .any(|m| m.contains("VUID-VkBufferCreateInfo-usage-requiredbitmask")),
        "{:?}",
        log.messages()
    );
    drop(gpu);
}

#[test]
fn device_info_reports_a_vulkan_1_3_device_with_validation() {
    common::with_gpu(|gpu| {
        let info = gpu.info();
        assert!(info.api_version.starts_with("1.3") || info.api_version.starts_with("1.4"));
        assert!(info.max_push_constants_size >= 128);
        assert!(info.validation);
        assert!(info.sub_pixel_precision_bits >= 4);
    });
}

#[test]
fn zero_and_oversized_targets_are_errors() {
    common::with_gpu(|gpu| {
        let mut r = Renderer::new(gpu).unwrap();
        let mut scene = flat_scene(vec![]);
        scene.width = 0;
        let e = r.render(&scene).unwrap_err().to_string();
        assert!(e.contains("must be non-zero"), "{e}");
        scene.width = gpu.info().max_image_dimension_2d + 1;
        let e = r.render(&scene).unwrap_err().to_string();
        assert!(e.contains("exceeds the device limit"), "{e}");
    });
}
