//! The CPU reference renderer against closed-form expectations: analytic spheres and planes,
//! exact pixel coverage, depth order, orientation, light falloff and near-plane clipping.
//!
//! Expectations are computed here from the formulas of conventions.md in `f64`, never through
//! the renderer's own code paths.

use std::sync::Arc;

use ambit::lighting::AmbientModel;
use ambit::reference::{render, ReferenceFrame, ReferenceOptions, BACKGROUND, MAX_SUBPIXEL_BITS};
use ambit::scene::{Ambient, Camera, Light, Material, Mesh, Object, Projection, Scene};
use glam::{DVec3, Mat4, Vec3};

/// A pixel sees the flat facet, whose interpolated normal differs from the analytic normal at
/// the same (x, y) by O(h²) with the angular step h = 2π/256 (h²/8 ≈ 7.5e-5 rad); with the
/// specular exponent used here the shaded value then moves by less than 2e-4 (measured).
/// The tolerance leaves a margin of 2.5 over that.
const TESSELLATION_TOLERANCE: f64 = 5e-4;

fn ortho_camera(position: Vec3, up: Vec3, half_height: f32) -> Camera {
    Camera {
        position,
        target: Vec3::ZERO,
        up,
        projection: Projection::Orthographic { half_height },
        near: 0.1,
        far: 20.0,
    }
}

fn object(name: &str, mesh: Mesh, transform: Mat4, material: Material) -> Object {
    Object {
        name: name.into(),
        mesh: Arc::new(mesh),
        transform,
        material,
        // Drawn from both sides, as every closed form here assumes.
        two_sided: true,
    }
}

fn scene(size: (u32, u32), camera: Camera, objects: Vec<Object>, ambient: AmbientModel) -> Scene {
    Scene {
        width: size.0,
        height: size.1,
        camera,
        objects,
        lights: Vec::new(),
        ambient: Ambient::Model(ambient),
        background: Vec3::new(0.0, 0.0, 0.25),
        ambient_auto: None,
    }
}

fn draw(scene: &Scene) -> ReferenceFrame {
    render(scene, &ReferenceOptions::default()).expect("scene renders")
}

fn rgb(f: &ReferenceFrame, x: u32, y: u32) -> DVec3 {
    f.frame.at(x, y).truncate().as_dvec3()
}

fn assert_close(got: DVec3, expected: DVec3, tol: f64, what: &str) {
    assert!(
        (got - expected).abs().max_element() <= tol,
        "{what}: got {got}, expected {expected} (tolerance {tol})"
    );
}

/// World (x, y) of the centre of pixel (i, j) for an orthographic camera on +Z looking at the
/// origin with +Y up, `half_height` world units above the centre, square pixels.
fn ortho_xy(i: u32, j: u32, w: u32, h: u32, half_height: f64) -> (f64, f64) {
    let px = 2.0 * half_height / h as f64;
    (
        (i as f64 + 0.5 - w as f64 / 2.0) * px,
        (h as f64 / 2.0 - j as f64 - 0.5) * px,
    )
}

/// The lecture's equation for one directional light, in f64.
fn lecture(m: &Material, l: DVec3, d: DVec3, n: DVec3, eye: DVec3, ambient: DVec3) -> DVec3 {
    let dn = d.dot(n);
    let s = eye.dot(n * (2.0 * dn) - d).clamp(0.0, 1.0);
    let spec = if s > 0.0 {
        s.powf(m.shininess as f64)
    } else {
        0.0
    };
    l * (m.diffuse.as_dvec3() * dn.clamp(0.0, 1.0) + m.specular.as_dvec3() * spec)
        + ambient * m.ambient_color().as_dvec3()
        + m.emission.as_dvec3()
}

#[test]
fn sphere_under_a_head_on_directional_light_matches_the_lecture_formula() {
    let material = Material {
        diffuse: Vec3::new(0.5, 0.4, 0.3),
        specular: Vec3::new(0.2, 0.25, 0.3),
        shininess: 20.0,
        emission: Vec3::new(0.05, 0.02, 0.01),
        ambient: Some(Vec3::new(0.3, 0.2, 0.1)),
    };
    let (light, l_a) = (Vec3::new(0.6, 0.7, 0.8), Vec3::new(0.1, 0.15, 0.2));
    let (w, h, half) = (241, 241, 1.2);
    let mut s = scene(
        (w, h),
        ortho_camera(Vec3::new(0.0, 0.0, 5.0), Vec3::Y, half as f32),
        vec![object(
            "sphere",
            Mesh::sphere(256, 128),
            Mat4::IDENTITY,
            material,
        )],
        AmbientModel::Constant { color: l_a },
    );
    s.lights.push(Light::Directional {
        color: light,
        direction: Vec3::Z,
    });
    let f = draw(&s);
    let (l, l_a) = (light.as_dvec3(), l_a.as_dvec3());
    // Centre: n = d = ω_r = +Z, so d·n = 1 and ω_r·r = 1.
    let centre = l * material.diffuse.as_dvec3()
        + l * material.specular.as_dvec3()
        + material.emission.as_dvec3()
        + l_a * material.ambient_color().as_dvec3();
    assert_close(rgb(&f, w / 2, h / 2), centre, 1e-6, "centre pixel");
    assert_eq!(f.frame.at(w / 2, h / 2).w, 1.0);
    let mut checked = 0;
    for j in (0..h).step_by(7) {
        for i in (0..w).step_by(7) {
            let (x, y) = ortho_xy(i, j, w, h, half);
            if x * x + y * y > 0.85 {
                continue;
            }
            let n = DVec3::new(x, y, (1.0 - x * x - y * y).sqrt());
            let expected = lecture(&material, l, DVec3::Z, n, DVec3::Z, l_a);
            assert_close(
                rgb(&f, i, j),
                expected,
                TESSELLATION_TOLERANCE,
                &format!("({i},{j})"),
            );
            checked += 1;
        }
    }
    assert!(checked > 500, "{checked}");
    // Corners are background: (background, alpha 0).
    assert_eq!(f.frame.at(0, 0), s.background.extend(0.0));
    assert_eq!(f.object_id[0], BACKGROUND);
}

#[test]
fn hemispheric_ambient_alone_matches_at_analytic_normals() {
    let material = Material {
        diffuse: Vec3::ONE,
        specular: Vec3::ZERO,
        ..Material::default()
    };
    let (sky, ground) = (Vec3::new(0.8, 0.6, 0.4), Vec3::new(0.1, 0.2, 0.3));
    let up = Vec3::new(0.3, 1.0, 0.2).normalize();
    let (w, h, half) = (161, 161, 1.1);
    let s = scene(
        (w, h),
        ortho_camera(Vec3::new(0.0, 0.0, 5.0), Vec3::Y, half as f32),
        vec![object(
            "sphere",
            Mesh::sphere(256, 128),
            Mat4::IDENTITY,
            material,
        )],
        AmbientModel::Hemispheric {
            sky,
            ground,
            direction: up,
        },
    );
    let f = draw(&s);
    let mut checked = 0;
    for j in (0..h).step_by(5) {
        for i in (0..w).step_by(5) {
            let (x, y) = ortho_xy(i, j, w, h, half);
            if x * x + y * y > 0.9 {
                continue;
            }
            let n = DVec3::new(x, y, (1.0 - x * x - y * y).sqrt());
            let c = n.dot(up.as_dvec3());
            let expected =
                sky.as_dvec3() * ((c + 1.0) / 2.0) + ground.as_dvec3() * ((1.0 - c) / 2.0);
            assert_close(
                rgb(&f, i, j),
                expected,
                TESSELLATION_TOLERANCE,
                &format!("({i},{j})"),
            );
            checked += 1;
        }
    }
    assert!(checked > 500, "{checked}");
}

/// A flat mesh facing +Z from corners given in pixel coordinates of the 16×16 test view
/// (world x = x_f − 8, y = 8 − y_f, see [`pixel_view`]) at height `z`.
fn pixel_mesh(corners: &[(f32, f32)], indices: Vec<u32>, z: f32) -> Mesh {
    Mesh {
        positions: corners
            .iter()
            .map(|&(x, y)| Vec3::new(x - 8.0, 8.0 - y, z))
            .collect(),
        normals: vec![Vec3::Z; corners.len()],
        indices,
    }
}

/// 16×16 pixels, one world unit per pixel, looking down −Z.
fn pixel_view(objects: Vec<Object>) -> Scene {
    scene(
        (16, 16),
        ortho_camera(Vec3::new(0.0, 0.0, 5.0), Vec3::Y, 8.0),
        objects,
        AmbientModel::Constant { color: Vec3::ONE },
    )
}

fn covered(f: &ReferenceFrame) -> Vec<(u32, u32)> {
    (0..f.frame.height)
        .flat_map(|y| (0..f.frame.width).map(move |x| (x, y)))
        .filter(|&(x, y)| f.object_id[(y * f.frame.width + x) as usize] != BACKGROUND)
        .collect()
}

#[test]
fn square_with_edges_through_pixel_centres_follows_the_top_left_rule() {
    // Edges on pixel centres 2.5 and 6.5: top and left edges own their centres, the
    // bottom and right edges do not, so exactly columns/rows 2..=5 are covered.
    let corners = [(2.5, 2.5), (6.5, 2.5), (6.5, 6.5), (2.5, 6.5)];
    let mesh = pixel_mesh(&corners, vec![0, 3, 2, 0, 2, 1], 0.0);
    let f = draw(&pixel_view(vec![object(
        "quad",
        mesh,
        Mat4::IDENTITY,
        Material::default(),
    )]));
    let expected: Vec<(u32, u32)> = (2..6).flat_map(|y| (2..6).map(move |x| (x, y))).collect();
    assert_eq!(covered(&f), expected);
}

#[test]
fn triangles_sharing_a_diagonal_through_pixel_centres_cover_each_pixel_once() {
    // The diagonal (2,2)–(10,10) passes through every centre (k+½, k+½).
    let corners = [(2.0, 2.0), (10.0, 2.0), (10.0, 10.0), (2.0, 10.0)];
    let halves = [vec![0, 1, 2], vec![0, 2, 3]];
    let sets: Vec<Vec<(u32, u32)>> = halves
        .iter()
        .map(|tri| {
            let mesh = pixel_mesh(&corners, tri.clone(), 0.0);
            covered(&draw(&pixel_view(vec![object(
                "half",
                mesh,
                Mat4::IDENTITY,
                Material::default(),
            )])))
        })
        .collect();
    let (a, b) = (&sets[0], &sets[1]);
    assert!(a.iter().all(|p| !b.contains(p)), "double coverage");
    let mut union: Vec<(u32, u32)> = a.iter().chain(b).copied().collect();
    union.sort_by_key(|&(x, y)| (y, x));
    let expected: Vec<(u32, u32)> = (2..10).flat_map(|y| (2..10).map(move |x| (x, y))).collect();
    assert_eq!(union, expected, "gaps");
    // The 8 diagonal centres go to exactly one side; each half holds its 28 strict-interior
    // centres.
    assert_eq!(a.len() + b.len(), 64);
    assert!(a.len() >= 28 && b.len() >= 28);
}

#[test]
fn right_triangle_covers_the_closed_form_pixel_count() {
    // Legs on pixel borders, hypotenuse x + y = 8 through the centres with i + j = 7: those
    // lie on a right edge and are not covered. Covered: i + j ≤ 6 → 7·8/2 = 28 centres.
    let mesh = pixel_mesh(&[(0.0, 0.0), (8.0, 0.0), (0.0, 8.0)], vec![0, 1, 2], 0.0);
    let f = draw(&pixel_view(vec![object(
        "tri",
        mesh,
        Mat4::IDENTITY,
        Material::default(),
    )]));
    let c = covered(&f);
    assert_eq!(c.len(), 28);
    assert!(c.iter().all(|&(x, y)| x + y <= 6));
}

fn emissive(color: Vec3) -> Material {
    Material {
        diffuse: Vec3::ZERO,
        specular: Vec3::ZERO,
        emission: color,
        ambient: Some(Vec3::ZERO),
        ..Material::default()
    }
}

#[test]
fn the_nearer_plane_wins_in_either_draw_order() {
    let square = [(1.0, 1.0), (12.0, 1.0), (12.0, 12.0), (1.0, 12.0)];
    let shifted = [(4.0, 4.0), (15.0, 4.0), (15.0, 15.0), (4.0, 15.0)];
    let near = object(
        "near",
        pixel_mesh(&square, vec![0, 3, 2, 0, 2, 1], 1.0),
        Mat4::IDENTITY,
        emissive(Vec3::X),
    );
    let far = object(
        "far",
        pixel_mesh(&shifted, vec![0, 3, 2, 0, 2, 1], -1.0),
        Mat4::IDENTITY,
        emissive(Vec3::Y),
    );
    for (objects, near_index) in [(vec![near.clone(), far.clone()], 0), (vec![far, near], 1)] {
        let f = draw(&pixel_view(objects));
        // (8, 8) is in both squares; (14, 14) only in the far one.
        assert_eq!(f.object_id[8 * 16 + 8], near_index);
        assert_eq!(rgb(&f, 8, 8), DVec3::X);
        assert_eq!(rgb(&f, 14, 14), DVec3::Y);
    }
}

#[test]
fn an_object_above_the_camera_axis_appears_in_the_top_rows() {
    let camera = Camera {
        position: Vec3::new(0.0, 0.0, 5.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        projection: Projection::Perspective { fov_y: 1.0 },
        near: 0.5,
        far: 50.0,
    };
    let ball = object(
        "ball",
        Mesh::sphere(32, 16),
        Mat4::from_translation(Vec3::new(1.2, 1.2, 0.0)) * Mat4::from_scale(Vec3::splat(0.4)),
        emissive(Vec3::ONE),
    );
    let f = draw(&scene((64, 48), camera, vec![ball], AmbientModel::None));
    let c = covered(&f);
    assert!(!c.is_empty());
    // +Y world → top rows; +X world → right columns.
    assert!(c.iter().all(|&(x, y)| y < 24 && x >= 32), "{c:?}");
}

/// An orthographic top view (camera on +Y, screen up = −Z) of a 10×10 plane at y = 0.
fn top_view(w: u32, h: u32, half: f32, material: Material, light: Light) -> Scene {
    let mut s = scene(
        (w, h),
        ortho_camera(Vec3::new(0.0, 10.0, 0.0), Vec3::NEG_Z, half),
        vec![object(
            "floor",
            Mesh::plane(),
            Mat4::from_scale(Vec3::splat(5.0)),
            material,
        )],
        AmbientModel::None,
    );
    s.lights.push(light);
    s
}

#[test]
fn point_light_falls_off_as_the_course_model() {
    let m_d = Vec3::new(0.9, 0.6, 0.3);
    let material = Material {
        diffuse: m_d,
        ..Material::default()
    };
    let (l, height, g, beta) = (Vec3::new(0.8, 0.8, 0.8), 2.0f32, 1.5f32, 2.0f32);
    let light = Light::Point {
        color: l,
        position: Vec3::new(0.0, height, 0.0),
        distance: g,
        decay: beta,
    };
    let (w, h) = (101, 101);
    let f = draw(&top_view(w, h, 4.0, material, light));
    // The centre pixel looks at the origin, straight below the light: d·n = 1.
    let expected = l.as_dvec3() * (g as f64 / height as f64).powf(beta as f64) * m_d.as_dvec3();
    assert_close(rgb(&f, w / 2, h / 2), expected, 1e-6, "below the light");
}

#[test]
fn spot_light_ramps_linearly_between_the_cone_cosines() {
    let material = Material {
        diffuse: Vec3::ONE,
        ..Material::default()
    };
    let (height, g, beta) = (2.0f64, 1.0f32, 1.0f32);
    let (cos_inner, cos_outer) = (20f32.to_radians().cos(), 40f32.to_radians().cos());
    let light = Light::Spot {
        color: Vec3::ONE,
        position: Vec3::new(0.0, height as f32, 0.0),
        direction: Vec3::NEG_Y,
        distance: g,
        decay: beta,
        cos_inner,
        cos_outer,
    };
    let (w, h, half) = (101u32, 101u32, 4.0f64);
    let f = draw(&top_view(w, h, half as f32, material, light));
    // Screen x = world +X, screen down = world +Z. A pixel ~30° off the axis along +X.
    let j = h / 2;
    let i = w / 2 + ((height * 30f64.to_radians().tan()) / (2.0 * half / h as f64)).round() as u32;
    let (x, z) = ortho_xy(i, j, w, h, half);
    let z = -z; // screen up is −Z
    let dist = (x * x + z * z + height * height).sqrt();
    let cos = height / dist;
    let cone = (cos - cos_outer as f64) / (cos_inner as f64 - cos_outer as f64);
    assert!(
        cone > 0.1 && cone < 0.9,
        "pixel not inside the ramp: {cone}"
    );
    let expected = (g as f64 / dist).powf(beta as f64) * cone * cos;
    assert_close(rgb(&f, i, j), DVec3::splat(expected), 1e-5, "spot ramp");
}

/// Möller–Trumbore: the ray parameter where `o + t·dir` hits triangle `p`, if it does.
fn ray_hit(o: DVec3, dir: DVec3, p: [DVec3; 3]) -> Option<f64> {
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let q = dir.cross(e2);
    let det = e1.dot(q);
    let s = o - p[0];
    let u = s.dot(q) / det;
    let r = s.cross(e1);
    let v = dir.dot(r) / det;
    let t = e2.dot(r) / det;
    (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 0.0).then_some(t)
}

#[test]
fn a_triangle_crossing_the_near_plane_is_clipped_not_wrapped() {
    let near = 0.5;
    let camera = Camera {
        position: Vec3::ZERO,
        target: Vec3::NEG_Z,
        up: Vec3::Y,
        projection: Projection::Perspective { fov_y: 1.2 },
        near,
        far: 100.0,
    };
    // Two vertices in front of the camera, one behind it (z = +1).
    let p = [
        Vec3::new(-1.0, -1.0, -2.0),
        Vec3::new(1.0, -1.0, -2.0),
        Vec3::new(0.0, 2.0, 1.0),
    ];
    let mesh = Mesh {
        positions: p.to_vec(),
        normals: vec![Vec3::Y; 3],
        indices: vec![0, 1, 2],
    };
    let (w, h) = (96u32, 64u32);
    let s = scene(
        (w, h),
        camera,
        vec![object(
            "crossing",
            mesh,
            Mat4::IDENTITY,
            emissive(Vec3::ONE),
        )],
        AmbientModel::None,
    );
    let f = draw(&s);
    let tan = (0.6f64).tan();
    let aspect = w as f64 / h as f64;
    let tri = p.map(|v| v.as_dvec3());
    let mut mismatches = Vec::new();
    let mut inside = 0;
    for y in 0..h {
        for x in 0..w {
            let sx = ((x as f64 + 0.5) / w as f64 * 2.0 - 1.0) * tan * aspect;
            let sy = (1.0 - (y as f64 + 0.5) / h as f64 * 2.0) * tan;
            let dir = DVec3::new(sx, sy, -1.0);
            // Visible: hit in front of the near plane (view z ≤ −near).
            let expected =
                ray_hit(DVec3::ZERO, dir, tri).is_some_and(|t| -t * dir.z >= near as f64);
            let index = (y * w + x) as usize;
            let got = f.object_id[index] != BACKGROUND;
            inside += usize::from(expected);
            if got != expected && !f.edge_mask[index] {
                mismatches.push((x, y, got));
            }
        }
    }
    assert!(inside > 500, "{inside}");
    assert!(mismatches.is_empty(), "{mismatches:?}");
}

#[test]
fn filtered_cubemap_of_no_environment_is_a_clear_error() {
    let mut s = pixel_view(Vec::new());
    s.ambient = Ambient::FilteredCubemap {
        environment: Arc::new(ambit::lighting::Environment::default()),
        resolution: 8,
    };
    let err = render(&s, &ReferenceOptions::default()).unwrap_err();
    assert_eq!(err, ambit::reference::ReferenceError::EmptyEnvironment);
}

#[test]
fn out_of_range_indices_are_an_error_not_a_panic() {
    let mesh = pixel_mesh(&[(0.0, 0.0), (8.0, 0.0), (0.0, 8.0)], vec![0, 1, 7], 0.0);
    let s = pixel_view(vec![object(
        "bad",
        mesh,
        Mat4::IDENTITY,
        Material::default(),
    )]);
    assert!(matches!(
        render(&s, &ReferenceOptions::default()),
        Err(ambit::reference::ReferenceError::InvalidMesh { index: 0, .. })
    ));
}

#[test]
fn thread_count_does_not_change_the_image() {
    let s = scene(
        (67, 45),
        ortho_camera(Vec3::new(0.0, 0.0, 5.0), Vec3::Y, 1.1),
        vec![object(
            "sphere",
            Mesh::sphere(48, 24),
            Mat4::IDENTITY,
            Material::default(),
        )],
        AmbientModel::Constant { color: Vec3::ONE },
    );
    let one = render(
        &s,
        &ReferenceOptions {
            threads: 1,
            ..Default::default()
        },
    )
    .unwrap();
    let many = render(
        &s,
        &ReferenceOptions {
            threads: 5,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(one, many);
}

#[test]
fn vertices_snap_to_the_subpixel_grid_before_the_edge_test() {
    // A vertical left edge at x_f = 2.55 px: with 8 bits it stays right of pixel 2's centre
    // (2.5), so column 2 is not covered; on a half-pixel grid (1 bit) it snaps onto 2.5 and
    // the left-edge rule covers the centre.
    let mesh = pixel_mesh(
        &[(2.55, 1.0), (2.55, 9.0), (9.0, 9.0), (9.0, 1.0)],
        vec![0, 1, 2, 0, 2, 3],
        0.0,
    );
    let s = pixel_view(vec![object(
        "quad",
        mesh,
        Mat4::IDENTITY,
        Material::default(),
    )]);
    let columns = |bits: u32| {
        let f = render(
            &s,
            &ReferenceOptions {
                subpixel_bits: bits,
                ..Default::default()
            },
        )
        .unwrap();
        let mut c: Vec<u32> = covered(&f).into_iter().map(|(x, _)| x).collect();
        c.dedup();
        c.sort_unstable();
        c.dedup();
        c
    };
    assert_eq!(columns(8), (3..9).collect::<Vec<u32>>());
    assert_eq!(columns(1), (2..9).collect::<Vec<u32>>());
    // The finest supported grid keeps 2.55 right of the centre too; one bit more is refused.
    assert_eq!(columns(MAX_SUBPIXEL_BITS), (3..9).collect::<Vec<u32>>());
    let options = ReferenceOptions {
        subpixel_bits: MAX_SUBPIXEL_BITS + 1,
        ..Default::default()
    };
    let err = render(&s, &options).unwrap_err();
    assert_eq!(
        err.to_string(),
        format!(
            "subpixel_bits = {} is out of range (at most {MAX_SUBPIXEL_BITS})",
            MAX_SUBPIXEL_BITS + 1
        )
    );
}

#[test]
fn attributes_are_interpolated_perspective_correctly() {
    // A floor seen at an angle: the shaded position of each pixel must be where the pixel's
    // ray meets the floor. Tolerance 1e-4: snapping moves the floor's image by at most
    // 1/512 px (the measured error is ~1e-6); affine (screen-linear) interpolation misses
    // by more than 1e-3 here.
    let (position, fov, (w, h)) = (DVec3::new(0.0, 2.0, 4.0), 1.0f64, (96u32, 64u32));
    let camera = Camera {
        position: position.as_vec3(),
        target: Vec3::ZERO,
        up: Vec3::Y,
        projection: Projection::Perspective { fov_y: fov as f32 },
        near: 0.1,
        far: 50.0,
    };
    let (lp, g, beta) = (DVec3::new(0.5, 1.5, 0.5), 1.0, 2.0);
    let material = Material {
        diffuse: Vec3::ONE,
        ..Material::default()
    };
    let mut s = scene(
        (w, h),
        camera,
        vec![object(
            "floor",
            Mesh::plane(),
            Mat4::from_scale(Vec3::splat(5.0)),
            material,
        )],
        AmbientModel::None,
    );
    s.lights.push(Light::Point {
        color: Vec3::ONE,
        position: lp.as_vec3(),
        distance: g as f32,
        decay: beta as f32,
    });
    let f = draw(&s);
    let forward = (-position).normalize();
    let side = forward.cross(DVec3::Y).normalize();
    let up = side.cross(forward);
    let (tan, aspect) = ((fov / 2.0).tan(), w as f64 / h as f64);
    let mut checked = 0;
    for j in 0..h {
        for i in 0..w {
            let index = (j * w + i) as usize;
            if f.object_id[index] == BACKGROUND || f.edge_mask[index] {
                continue;
            }
            let sx = ((i as f64 + 0.5) / w as f64 * 2.0 - 1.0) * tan * aspect;
            let sy = (1.0 - (j as f64 + 0.5) / h as f64 * 2.0) * tan;
            let dir = forward + side * sx + up * sy;
            let x = position + dir * (-position.y / dir.y);
            let to_light = lp - x;
            let dist = to_light.length();
            let expected = (g / dist).powf(beta) * (to_light.y / dist).clamp(0.0, 1.0);
            assert_close(
                rgb(&f, i, j),
                DVec3::splat(expected),
                1e-4,
                &format!("({i},{j})"),
            );
            checked += 1;
        }
    }
    assert!(checked > 1000, "{checked}");
}
