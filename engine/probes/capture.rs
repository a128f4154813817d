//! A probe's cube capture as six camera views (conventions.md, "Ambient from the scene"):
//! the scene seen from the probe through six 90° perspective cameras, one per cube face in
//! Vulkan order `+X, −X, +Y, −Y, +Z, −Z`, each `resolution²` pixels whose centres are the cube
//! texel centres of the Vulkan face table. The cameras look down each face's major axis with
//! "down" along the face's `t` axis; a right-handed camera then has the face's `s` axis
//! pointing left (cube faces are seen from inside), so texel `(i, j)` is pixel
//! `(resolution − 1 − i, j)` ([`faces_to_cubemap`]).
//!
//! Where a face sees no surface it shows the background colour (alpha 0); a scene
//! environment goes there afterwards ([`composite_environment`]), on the CPU, for the GPU
//! and the reference captures alike.
//!
//! The back-face fraction of a probe ([`back_face_fraction`]) is counted by casting rays on the
//! CPU through the texel centres of a cube of at most [`BACK_FACE_RESOLUTION`]² per face.
#![forbid(unsafe_code)]

use glam::{DVec3, Vec3};

use crate::frame::Frame;
use crate::lighting::image::cubemap::{face_dir, texel_dir, Cubemap};
use crate::scene::{Ambient, Camera, Projection, Scene};

/// Near plane of a capture camera, metres: geometry closer to a probe than this is not seen.
pub const CAPTURE_NEAR: f32 = 1e-3;
/// Far plane of a capture camera, metres.
pub const CAPTURE_FAR: f32 = 1e5;
/// The largest face size of the back-face ray cast.
pub const BACK_FACE_RESOLUTION: u32 = 16;

/// The camera of face `face` (Vulkan order) of a capture at `position`.
pub fn face_camera(position: Vec3, face: usize) -> Camera {
    let forward = face_dir(face, 0.0, 0.0).as_vec3();
    // The face's t axis (image down) is d(dir)/d(tc); up is its opposite.
    let down = (face_dir(face, 0.0, 1.0) - face_dir(face, 0.0, 0.0)).as_vec3();
    Camera {
        position,
        target: position + forward,
        up: -down,
        projection: Projection::Perspective {
            fov_y: std::f32::consts::FRAC_PI_2,
        },
        near: CAPTURE_NEAR,
        far: CAPTURE_FAR,
    }
}

/// The scene that face `face` of a capture at `position` renders: `scene`'s objects, lights
/// and background seen by [`face_camera`], `resolution²` pixels, with ambient `ambient` (none
/// for the first bounce, the previous bounce's volume after it).
pub fn face_scene(
    scene: &Scene,
    position: Vec3,
    face: usize,
    resolution: u32,
    ambient: Ambient,
) -> Scene {
    Scene {
        width: resolution,
        height: resolution,
        camera: face_camera(position, face),
        objects: scene.objects.clone(),
        lights: scene.lights.clone(),
        ambient,
        background: scene.background,
        ambient_auto: None,
    }
}

/// The cubemap of six face frames (Vulkan order), each `size²`: texel `(i, j)` of face `f` is
/// pixel `(size − 1 − i, j)` of frame `f` (module docs); alpha is dropped.
pub fn faces_to_cubemap(frames: &[Frame; 6]) -> Cubemap {
    let size = frames[0].width;
    let mut cube = Cubemap::filled(size, Vec3::ZERO);
    for (face, frame) in frames.iter().enumerate() {
        debug_assert_eq!((frame.width, frame.height), (size, size));
        for j in 0..size {
            for i in 0..size {
                let p = frame.pixels[(j * size + (size - 1 - i)) as usize];
                cube.faces[face][(j * size + i) as usize] = p.truncate();
            }
        }
    }
    cube
}

/// Puts `environment` (a cube of the capture's face size) behind the surfaces of `capture`,
/// whose faces were rendered over `background` with alpha = coverage: each texel becomes
/// `rgb + (1 − alpha)·(environment − background)`, the environment where nothing is hit.
/// `alphas` holds each texel's coverage in the cube's texel order.
pub fn composite_environment(
    capture: &mut Cubemap,
    alphas: &[Vec<f32>; 6],
    background: Vec3,
    environment: &Cubemap,
) {
    debug_assert_eq!(capture.size, environment.size);
    for ((texels, alpha), env) in capture.faces.iter_mut().zip(alphas).zip(&environment.faces) {
        for ((texel, a), e) in texels.iter_mut().zip(alpha).zip(env) {
            *texel += (*e - background) * (1.0 - a.clamp(0.0, 1.0));
        }
    }
}

/// The coverage (alpha) of six face frames in the texel order of [`faces_to_cubemap`].
pub fn faces_coverage(frames: &[Frame; 6]) -> [Vec<f32>; 6] {
    std::array::from_fn(|face| {
        let frame = &frames[face];
        let size = frame.width;
        (0..size * size)
            .map(|k| {
                let (i, j) = (k % size, k / size);
                frame.pixels[(j * size + (size - 1 - i)) as usize].w
            })
            .collect()
    })
}

/// The fraction of directions from `position` (cube texel centres, at most
/// [`BACK_FACE_RESOLUTION`]² per face) whose nearest hit is the back face of a one-sided
/// object: a probe inside geometry sees mostly back faces.
pub fn back_face_fraction(scene: &Scene, position: Vec3, resolution: u32) -> f64 {
    let n = resolution.clamp(1, BACK_FACE_RESOLUTION);
    let p = position.as_dvec3();
    let tris: Vec<([DVec3; 3], bool)> = scene
        .objects
        .iter()
        .flat_map(|o| {
            let m = o.transform.as_dmat4();
            let flip = m.determinant() < 0.0;
            o.mesh.indices.chunks_exact(3).filter_map(move |t| {
                let v = |k: usize| {
                    o.mesh
                        .positions
                        .get(t[k] as usize)
                        .map(|q| m.transform_point3(q.as_dvec3()))
                };
                let (a, b, c) = (v(0)?, v(1)?, v(2)?);
                let tri = if flip { [a, c, b] } else { [a, b, c] };
                Some((tri, o.two_sided))
            })
        })
        .collect();
    let mut back = 0usize;
    for face in 0..6 {
        for j in 0..n {
            for i in 0..n {
                let d = texel_dir(n, face, i, j);
                let mut nearest = (f64::INFINITY, false);
                for (tri, two_sided) in &tris {
                    if let Some((t, front)) = intersect(p, d, tri) {
                        if t < nearest.0 {
                            nearest = (t, !front && !two_sided);
                        }
                    }
                }
                back += usize::from(nearest.1);
            }
        }
    }
    back as f64 / (6 * n * n) as f64
}

/// Ray `p + t·d` (t > 0) against triangle `tri` (Möller–Trumbore): `(t, hit the front face)`;
/// front faces wind counter-clockwise seen from the ray's origin.
fn intersect(p: DVec3, d: DVec3, [a, b, c]: &[DVec3; 3]) -> Option<(f64, bool)> {
    let (e1, e2) = (*b - *a, *c - *a);
    let h = d.cross(e2);
    let det = e1.dot(h);
    if det.abs() < 1e-14 {
        return None;
    }
    let s = p - *a;
    let u = s.dot(h) / det;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) / det;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) / det;
    // det = −d·(e1 × e2) > 0: the ray meets the side the counter-clockwise normal points to
    // (the front).
    (t > 1e-9).then_some((t, det > 0.0))
}

#[cfg(test)]
mod tests {
    use glam::Vec4;

    use super::*;

    /// Each face camera sends the cube texel centre direction of texel (i, j) through the
    /// centre of pixel (size − 1 − i, j).
    #[test]
    fn face_cameras_follow_the_vulkan_face_table() {
        let size = 8;
        let p = Vec3::new(0.3, -1.0, 2.0);
        for face in 0..6 {
            let vp = face_camera(p, face).view_projection(1.0);
            for (i, j) in [(0, 0), (7, 0), (3, 5), (7, 7)] {
                let d = texel_dir(size, face, i, j).as_vec3();
                let c = vp * (p + d * 2.0).extend(1.0);
                let ndc = c.truncate() / c.w;
                let px = (ndc.x * 0.5 + 0.5) * size as f32;
                let py = (ndc.y * 0.5 + 0.5) * size as f32;
                let want = ((size - 1 - i) as f32 + 0.5, j as f32 + 0.5);
                assert!(
                    (px - want.0).abs() < 1e-4 && (py - want.1).abs() < 1e-4,
                    "face {face} texel ({i}, {j}): pixel ({px}, {py}), want {want:?}"
                );
            }
        }
        let frames: [Frame; 6] = std::array::from_fn(|f| Frame {
            width: 2,
            height: 2,
            pixels: (0..4)
                .map(|k| Vec4::new(f as f32, k as f32, 0.0, 1.0))
                .collect(),
        });
        let cube = faces_to_cubemap(&frames);
        assert_eq!(cube.texel(3, 0, 1), Vec3::new(3.0, 3.0, 0.0));
        assert_eq!(cube.texel(3, 1, 0), Vec3::new(3.0, 0.0, 0.0));
    }

    /// Inside a closed cube (one-sided, faces outward) every ray meets a back face; outside
    /// it, none does; a two-sided cube has no back faces.
    #[test]
    fn back_faces_are_counted_inside_closed_meshes() {
        let mut scene = crate::scene::default_scene();
        let cube = std::sync::Arc::new(crate::scene::Mesh::cube());
        scene.objects = vec![crate::scene::Object {
            name: "box".into(),
            mesh: cube,
            transform: glam::Mat4::IDENTITY,
            material: Default::default(),
            two_sided: false,
        }];
        assert_eq!(
            back_face_fraction(&scene, Vec3::new(0.1, 0.2, -0.3), 4),
            1.0
        );
        let outside = back_face_fraction(&scene, Vec3::new(5.0, 0.0, 0.0), 8);
        assert_eq!(outside, 0.0);
        scene.objects[0].two_sided = true;
        assert_eq!(back_face_fraction(&scene, Vec3::ZERO, 4), 0.0);
    }
}
