//! Polygon clipping of triangles in homogeneous clip space (Sutherland–Hodgman).
//!
//! Vulkan clips against `−w ≤ x, y ≤ w, 0 ≤ z ≤ w`. Clipping in x and y changes nothing a
//! sample can see (hardware uses a guard band instead), so we clip x and y only against a
//! *guard band* `|x|, |y| ≤ guard · w` far outside the viewport, which keeps the snapped
//! fixed-point coordinates small enough for exact `i64` edge functions. Depth is clipped
//! exactly (`z ≥ 0`, `z ≤ w`); together these planes also imply `w > 0`, so nothing behind the
//! eye wraps around.
//!
//! Every vertex carries its barycentric coordinates with respect to the *original* triangle;
//! homogeneous coordinates are linear along the clipped edges, so interpolating them there is
//! exact, and the rasterizer interpolates them perspective-correctly like any attribute.
//! Intersections are always computed from the inside vertex toward the outside one, so two
//! triangles sharing an edge get bit-identical new vertices (no cracks).
#![forbid(unsafe_code)]

use glam::{DVec3, DVec4};

/// A vertex of a (possibly clipped) polygon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ClipVertex {
    /// Homogeneous clip-space position.
    pub pos: DVec4,
    /// Barycentric coordinates with respect to the original triangle's vertices.
    pub bary: DVec3,
}

/// Signed distances to the six clip planes; a vertex is inside where all are `≥ 0`.
fn plane_distances(p: DVec4, guard: f64) -> [f64; 6] {
    [
        p.z,
        p.w - p.z,
        guard * p.w - p.x,
        guard * p.w + p.x,
        guard * p.w - p.y,
        guard * p.w + p.y,
    ]
}

/// The point where the edge from `inside` (distance `d_in > 0`) to `outside`
/// (`d_out < 0`) crosses the plane.
fn intersect(inside: ClipVertex, d_in: f64, outside: ClipVertex, d_out: f64) -> ClipVertex {
    let t = d_in / (d_in - d_out);
    ClipVertex {
        pos: inside.pos + (outside.pos - inside.pos) * t,
        bary: inside.bary + (outside.bary - inside.bary) * t,
    }
}

/// Clips `polygon` against one plane (index into [`plane_distances`]) into `out`.
fn clip_against(polygon: &[ClipVertex], plane: usize, guard: f64, out: &mut Vec<ClipVertex>) {
    out.clear();
    let dist = |v: &ClipVertex| plane_distances(v.pos, guard)[plane];
    for (i, &a) in polygon.iter().enumerate() {
        let b = polygon[(i + 1) % polygon.len()];
        let (da, db) = (dist(&a), dist(&b));
        if da >= 0.0 {
            out.push(a);
        }
        if da > 0.0 && db < 0.0 {
            out.push(intersect(a, da, b, db));
        } else if da < 0.0 && db > 0.0 {
            out.push(intersect(b, db, a, da));
        }
    }
}

/// Reusable scratch space for clipping.
#[derive(Default)]
pub(crate) struct Clipper {
    a: Vec<ClipVertex>,
    b: Vec<ClipVertex>,
}

impl Clipper {
    /// Clips the triangle `clip` (clip-space positions of the original vertices) and returns
    /// the clipped convex polygon (empty when nothing is left, the triangle itself when it
    /// is entirely inside). `guard` is the guard-band half-extent in NDC units (> 1).
    pub(crate) fn clip(&mut self, clip: [DVec4; 3], guard: f64) -> &[ClipVertex] {
        self.a.clear();
        for (k, pos) in clip.into_iter().enumerate() {
            let mut bary = DVec3::ZERO;
            bary[k] = 1.0;
            self.a.push(ClipVertex { pos, bary });
        }
        let all_inside = clip
            .iter()
            .all(|&p| plane_distances(p, guard).iter().all(|&d| d >= 0.0));
        if all_inside {
            return &self.a;
        }
        for plane in 0..6 {
            clip_against(&self.a, plane, guard, &mut self.b);
            std::mem::swap(&mut self.a, &mut self.b);
            if self.a.len() < 3 {
                self.a.clear();
                break;
            }
        }
        &self.a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inside_triangle_is_untouched() {
        let tri = [
            DVec4::new(0.0, 0.0, 0.5, 1.0),
            DVec4::new(0.5, 0.0, 0.5, 1.0),
            DVec4::new(0.0, 0.5, 0.5, 1.0),
        ];
        let mut c = Clipper::default();
        let out = c.clip(tri, 4.0);
        assert_eq!(out.len(), 3);
        assert_eq!(out[1].pos, tri[1]);
        assert_eq!(out[2].bary, DVec3::Z);
    }

    #[test]
    fn near_plane_cut_gives_a_quad_with_consistent_barycentrics() {
        // One vertex behind the near plane (z < 0).
        let tri = [
            DVec4::new(0.0, 0.0, -1.0, 1.0),
            DVec4::new(0.5, 0.0, 1.0, 2.0),
            DVec4::new(0.0, 0.5, 1.0, 2.0),
        ];
        let mut c = Clipper::default();
        let out = c.clip(tri, 4.0).to_vec();
        assert_eq!(out.len(), 4);
        for v in &out {
            assert!(v.pos.z >= -1e-12, "{v:?}");
            let rebuilt = tri[0] * v.bary.x + tri[1] * v.bary.y + tri[2] * v.bary.z;
            assert!((rebuilt - v.pos).length() < 1e-12);
            assert!((v.bary.element_sum() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn triangle_entirely_behind_the_eye_vanishes() {
        let tri = [
            DVec4::new(0.0, 0.0, -1.0, -0.5),
            DVec4::new(1.0, 0.0, -1.0, -0.5),
            DVec4::new(0.0, 1.0, -1.0, -0.5),
        ];
        assert!(Clipper::default().clip(tri, 4.0).is_empty());
        // Also when every vertex is outside every plane (`w < z < 0`, small x and y): no
        // distance is ≥ 0, so it must not pass for "all inside" either.
        let mirrored = [
            DVec4::new(0.0, 0.0, -0.5, -1.0),
            DVec4::new(0.5, 0.0, -0.5, -1.0),
            DVec4::new(0.0, 0.5, -0.5, -1.0),
        ];
        for v in mirrored {
            assert!(plane_distances(v, 4.0).iter().all(|&d| d < 0.0));
        }
        assert!(Clipper::default().clip(mirrored, 4.0).is_empty());
    }

    #[test]
    fn a_vertex_exactly_on_a_plane_is_kept_once() {
        // v0 on the near plane (z = 0), v1 behind it, v2 in front: the polygon is v0, the
        // crossing of v1 → v2, and v2 — no second copy of v0 from the edge v2 → v0.
        let tri = [
            DVec4::new(0.0, 0.0, 0.0, 1.0),
            DVec4::new(0.5, 0.0, -1.0, 1.0),
            DVec4::new(0.0, 0.5, 1.0, 1.0),
        ];
        let out = Clipper::default().clip(tri, 4.0).to_vec();
        let crossing = DVec4::new(0.25, 0.25, 0.0, 1.0);
        assert_eq!(out.len(), 3, "{out:?}");
        assert_eq!(out[0].pos, tri[0]);
        assert!((out[1].pos - crossing).length() < 1e-15, "{:?}", out[1]);
        assert!((out[1].bary - DVec3::new(0.0, 0.5, 0.5)).length() < 1e-15);
        assert_eq!(out[2].pos, tri[2]);
    }
}
