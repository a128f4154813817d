//! The scene's triangles in world space, in a BVH ([`obvhs`]' compressed wide BVH8, built by
//! PLOC), and the closest-hit query the truth traces with.
//!
//! What a ray sees follows the rasterizer's face rules (conventions.md, "Faces"), so that a
//! path vertex sees what a probe capture sees: the back face of a one-sided object is culled
//! (the ray passes through it), a two-sided object is hit on both sides with its normal
//! turned toward the ray's origin. A triangle's front face winds counter-clockwise seen from
//! the ray's origin, in world space (the rasterizer's counter-clockwise in the framebuffer).
//!
//! Traversal is in `f32` (the BVH's own); the hit is then recomputed in `f64` against the one
//! triangle found, for the position, barycentrics and interpolated normal.
#![forbid(unsafe_code)]

use std::time::Duration;

use glam::{DVec3, Vec3A};
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::cwbvh::CwBvh;
use obvhs::ray::{Ray, RayHit};
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;

use crate::reference::normal_matrix;
use crate::scene::Scene;

/// One world-space triangle with what shading needs.
#[derive(Clone, Copy, Debug)]
struct WorldTriangle {
    /// Corners, world space, in the index buffer's order.
    corners: [DVec3; 3],
    /// Unit world normals of the corners (the reference vertex stage's transform).
    normals: [DVec3; 3],
    /// Index into `scene.objects`.
    object: u32,
    /// Whether back faces are hit too (normal turned toward the origin) instead of culled.
    two_sided: bool,
}

/// What a ray hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// The triangle's id in this BVH (pass it as `skip` when leaving the hit point).
    pub triangle: u32,
    /// Index into `scene.objects`.
    pub object: u32,
    /// Distance along the (unit) ray direction.
    pub t: f64,
    /// World position.
    pub position: DVec3,
    /// Unit shading normal (interpolated vertex normals), turned toward the ray's origin on
    /// the back face of a two-sided object.
    pub normal: DVec3,
}

/// The scene's triangles in a BVH.
pub struct SceneBvh {
    bvh: Option<CwBvh>,
    /// Triangles in the BVH's primitive order (`bvh.primitive_indices` applied).
    triangles: Vec<WorldTriangle>,
    /// Triangle id of `(object, index-buffer triangle)`: `first[object] + triangle`.
    first: Vec<u32>,
    /// Position of each id in `triangles`.
    slot_of: Vec<u32>,
}

impl SceneBvh {
    /// Builds the BVH of every object of `scene`. Objects and indices are assumed valid (the
    /// reference raster checks them first: [`crate::reference::surfaces`]); out-of-range
    /// indices are skipped.
    pub fn new(scene: &Scene) -> SceneBvh {
        let mut tris = Vec::new();
        let mut first = Vec::with_capacity(scene.objects.len());
        for (index, object) in scene.objects.iter().enumerate() {
            first.push(tris.len() as u32);
            let model = object.transform.as_dmat4();
            let nm = normal_matrix(&model);
            let mesh = &object.mesh;
            for t in mesh.indices.chunks_exact(3) {
                let ok = t
                    .iter()
                    .all(|&i| (i as usize) < mesh.positions.len().min(mesh.normals.len()));
                // Keep the id numbering of the index buffer even for a skipped triangle.
                let k = |c: usize| if ok { t[c] as usize } else { 0 };
                let corner = |c: usize| {
                    mesh.positions
                        .get(k(c))
                        .map_or(DVec3::NAN, |p| model.transform_point3(p.as_dvec3()))
                };
                let normal = |c: usize| {
                    mesh.normals
                        .get(k(c))
                        .map_or(DVec3::NAN, |n| (nm * n.as_dvec3()).normalize())
                };
                tris.push(WorldTriangle {
                    corners: [corner(0), corner(1), corner(2)],
                    normals: [normal(0), normal(1), normal(2)],
                    object: index as u32,
                    two_sided: object.two_sided,
                });
            }
        }
        let prims: Vec<Triangle> = tris
            .iter()
            .map(|t| {
                let v = |c: usize| {
                    let p = t.corners[c];
                    if p.is_finite() {
                        Vec3A::new(p.x as f32, p.y as f32, p.z as f32)
                    } else {
                        Vec3A::ZERO
                    }
                };
                Triangle {
                    v0: v(0),
                    v1: v(1),
                    v2: v(2),
                }
            })
            .collect();
        if prims.is_empty() {
            return SceneBvh {
                bvh: None,
                triangles: Vec::new(),
                first,
                slot_of: Vec::new(),
            };
        }
        let bvh = build_cwbvh_from_tris(
            &prims,
            BvhBuildParams::medium_build(),
            &mut Duration::default(),
        );
        let mut slot_of = vec![0u32; tris.len()];
        let ordered: Vec<WorldTriangle> = bvh
            .primitive_indices
            .iter()
            .enumerate()
            .map(|(slot, &id)| {
                slot_of[id as usize] = slot as u32;
                tris[id as usize]
            })
            .collect();
        SceneBvh {
            bvh: Some(bvh),
            triangles: ordered,
            first,
            slot_of,
        }
    }

    /// The id of triangle `triangle` (of the index buffer) of object `object`.
    pub fn triangle_id(&self, object: u32, triangle: u32) -> u32 {
        self.first[object as usize] + triangle
    }

    /// The closest hit of the ray `origin + t·dir` (`dir` unit, `t > 0`) that the face
    /// rules let it see, ignoring the triangle `skip` (the one the ray leaves; `u32::MAX`
    /// for none).
    pub fn closest_hit(&self, origin: DVec3, dir: DVec3, skip: u32) -> Option<Hit> {
        let bvh = self.bvh.as_ref()?;
        let skip_slot = self.slot_of.get(skip as usize).copied().unwrap_or(u32::MAX);
        let o = Vec3A::new(origin.x as f32, origin.y as f32, origin.z as f32);
        let d = Vec3A::new(dir.x as f32, dir.y as f32, dir.z as f32);
        let ray = Ray::new(o, d, 0.0, f32::INFINITY);
        let mut hit = RayHit::none();
        let found = bvh.ray_traverse(ray, &mut hit, |ray, slot| {
            if slot as u32 == skip_slot {
                return f32::INFINITY;
            }
            let tri = &self.triangles[slot];
            let [a, b, c] = tri
                .corners
                .map(|p| Vec3A::new(p.x as f32, p.y as f32, p.z as f32));
            match intersect_f32(ray.origin, ray.direction, a, b, c) {
                Some((t, front)) if front || tri.two_sided => t,
                _ => f32::INFINITY,
            }
        });
        if !found {
            return None;
        }
        let slot = hit.primitive_id as usize;
        let tri = &self.triangles[slot];
        let (t, u, v, front) = intersect_f64(origin, dir, &tri.corners)?;
        let [n0, n1, n2] = tri.normals;
        let mut normal = (n0 * (1.0 - u - v) + n1 * u + n2 * v).normalize();
        if !front {
            normal = -normal;
        }
        Some(Hit {
            triangle: self.bvh.as_ref()?.primitive_indices[slot],
            object: tri.object,
            t,
            position: origin + dir * t,
            normal,
        })
    }
}

/// Möller–Trumbore in `f32`: `(t, front)` for `t > 0`.
fn intersect_f32(o: Vec3A, d: Vec3A, a: Vec3A, b: Vec3A, c: Vec3A) -> Option<(f32, bool)> {
    let (e1, e2) = (b - a, c - a);
    let h = d.cross(e2);
    let det = e1.dot(h);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - a;
    let u = s.dot(h) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    // det = −d·(e1 × e2) > 0: the ray meets the side the counter-clockwise normal points to.
    (t > 0.0).then_some((t, det > 0.0))
}

/// Möller–Trumbore in `f64` without the range checks (the `f32` traversal chose the
/// triangle): `(t, u, v, front)` with `u, v` the barycentrics of corners 1 and 2 clamped to
/// the triangle.
fn intersect_f64(o: DVec3, d: DVec3, [a, b, c]: &[DVec3; 3]) -> Option<(f64, f64, f64, bool)> {
    let (e1, e2) = (*b - *a, *c - *a);
    let h = d.cross(e2);
    let det = e1.dot(h);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let s = o - *a;
    let q = s.cross(e1);
    let u = (s.dot(h) / det).clamp(0.0, 1.0);
    let v = (d.dot(q) / det).clamp(0.0, 1.0 - u);
    let t = e2.dot(q) / det;
    Some((t, u, v, det > 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Mesh, Object};
    use glam::{Mat4, Vec3};
    use std::sync::Arc;

    fn scene_of(objects: Vec<Object>) -> Scene {
        let mut s = crate::scene::default_scene();
        s.objects = objects;
        s
    }

    /// Rays against a one-sided cube: from outside the front face is hit at the right
    /// distance with the outward normal; from inside every face is a back face (culled);
    /// a two-sided cube is hit from inside with the normal turned inward.
    #[test]
    fn closest_hits_follow_the_face_rules() {
        let cube = Object {
            name: "cube".into(),
            mesh: Arc::new(Mesh::cube()),
            transform: Mat4::from_translation(Vec3::new(0.0, 0.0, -5.0)),
            material: Default::default(),
            two_sided: false,
        };
        let mut scene = scene_of(vec![cube.clone()]);
        let bvh = SceneBvh::new(&scene);
        let hit = bvh
            .closest_hit(DVec3::new(0.1, 0.2, 0.0), DVec3::NEG_Z, u32::MAX)
            .expect("hits the cube");
        assert!((hit.t - 4.0).abs() < 1e-9, "{hit:?}");
        assert!((hit.normal - DVec3::Z).length() < 1e-9, "{hit:?}");
        assert_eq!(hit.object, 0);
        let inside = DVec3::new(0.1, 0.2, -5.0);
        assert_eq!(bvh.closest_hit(inside, DVec3::X, u32::MAX), None);
        // Skipping the triangle hit lets the ray through it (one-sided: the far side culled).
        assert_eq!(
            bvh.closest_hit(DVec3::new(0.1, 0.2, 0.0), DVec3::NEG_Z, hit.triangle),
            None
        );
        scene.objects[0].two_sided = true;
        let bvh = SceneBvh::new(&scene);
        let hit = bvh
            .closest_hit(inside, DVec3::X, u32::MAX)
            .expect("two-sided");
        assert!((hit.t - 0.9).abs() < 1e-9 && (hit.normal - DVec3::NEG_X).length() < 1e-9);
        assert_eq!(
            SceneBvh::new(&scene_of(vec![])).closest_hit(inside, DVec3::X, 0),
            None
        );
    }
}
