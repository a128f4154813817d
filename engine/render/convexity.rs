//! Whether a mesh is convex, as depth elision needs it ([`is_convex`], used by
//! `features::depth_needed` through the resident meshes): every vertex on or behind the
//! plane of every triangle.
//!
//! Testing every vertex against every triangle costs `triangles × vertices` (8 M plane tests,
//! ~30 ms of a 470 ms `ambit render` for the sphere grid's 64 × 32 sphere). A tree of
//! bounding balls over the vertices, sorted along a Morton curve so that each node holds
//! neighbours, lets a triangle skip every node that lies wholly behind its plane: about
//! `triangles × log(vertices)` tests. The answer is the same as testing every vertex: a node
//! is skipped only when its bound passes by more than both tests' rounding, so each of its
//! vertices would have passed the per-vertex test too (checked against that test in the
//! unit tests below).

use glam::Vec3;

use crate::scene::Mesh;

/// The largest mesh [`is_convex`] examines, in triangles.
pub const CONVEXITY_MAX_TRIANGLES: usize = 20_000;

/// Vertices per leaf of the ball tree.
const LEAF: usize = 8;

/// Whether `mesh` is convex and closed as far as culling needs: every vertex lies on or
/// behind the plane of every triangle (within a relative `1e-5`). Then, with back faces
/// culled, no two of its front faces cover the same pixel. Meshes of more than
/// [`CONVEXITY_MAX_TRIANGLES`] triangles are not examined (reported non-convex).
pub fn is_convex(mesh: &Mesh) -> bool {
    let tris = mesh.indices.len() / 3;
    if !(4..=CONVEXITY_MAX_TRIANGLES).contains(&tris) || mesh.indices.len() % 3 != 0 {
        return false;
    }
    let extent = mesh
        .positions
        .iter()
        .fold(0.0f32, |m, p| m.max(p.abs().max_element()));
    let tolerance = 1e-5 * extent.max(f32::MIN_POSITIVE);
    // Each plane test `n·(q − a)` (unit `n`, `|q|, |a| ≤ extent` per axis) rounds by at most
    // ~14 ε · extent ≈ 1.7e-6 · extent; a node is skipped only below the tolerance less
    // twice that and a unit's normalisation, so skipping never changes a verdict.
    let skip_below = tolerance - 8e-6 * extent;
    let tree = BallTree::new(&mesh.positions);
    mesh.indices.chunks_exact(3).all(|t| {
        let [a, b, c] = [0, 1, 2].map(|k| mesh.positions.get(t[k] as usize).copied());
        let (Some(a), Some(b), Some(c)) = (a, b, c) else {
            return false;
        };
        let n = (b - a).cross(c - a);
        let len = n.length();
        if len == 0.0 {
            // Degenerate triangles (the sphere's poles have none) cover nothing.
            return true;
        }
        tree.all_behind(n / len, a, tolerance, skip_below)
    })
}

/// Bounding balls over a point set: node 0 holds every point, each inner node's children
/// are the node after it (left) and `right`; leaves hold at most [`LEAF`] points.
struct BallTree {
    /// The finite points, in Morton order (each node's points are a contiguous range).
    points: Vec<Vec3>,
    nodes: Vec<Ball>,
    /// The points with a NaN or infinite coordinate, which no ball bounds: tested one by one.
    unbounded: Vec<Vec3>,
}

struct Ball {
    centre: Vec3,
    /// At least the largest distance from `centre` to the node's points.
    radius: f32,
    /// The node's points: `points[first..end]`.
    first: usize,
    end: usize,
    /// The right child (inner nodes; the left one is the next node); 0 for a leaf.
    right: usize,
}

impl BallTree {
    fn new(all: &[Vec3]) -> BallTree {
        let (points, unbounded): (Vec<Vec3>, Vec<Vec3>) = all.iter().partition(|p| p.is_finite());
        let (lo, hi) = bounds(&points);
        let scale = Vec3::splat(1023.0) / (hi - lo).max(Vec3::splat(f32::MIN_POSITIVE));
        let mut sorted: Vec<(u32, Vec3)> = points
            .iter()
            .map(|p| (morton(((*p - lo) * scale).to_array()), *p))
            .collect();
        sorted.sort_by_key(|(code, _)| *code);
        let mut tree = BallTree {
            points: sorted.into_iter().map(|(_, p)| p).collect(),
            nodes: Vec::with_capacity(2 * points.len() / LEAF + 1),
            unbounded,
        };
        if !tree.points.is_empty() {
            tree.build(0, tree.points.len());
        }
        tree
    }

    /// Appends the node of `points[first..end]` and its subtree; returns its index.
    fn build(&mut self, first: usize, end: usize) -> usize {
        let pts = &self.points[first..end];
        let (lo, hi) = bounds(pts);
        let centre = 0.5 * (lo + hi);
        let farthest = pts.iter().fold(0.0f32, |m, p| m.max(p.distance(centre)));
        // The distances round by a few ulps: widen the ball past them.
        let radius = farthest * (1.0 + 1e-6) + f32::MIN_POSITIVE;
        let index = self.nodes.len();
        self.nodes.push(Ball {
            centre,
            radius,
            first,
            end,
            right: 0,
        });
        if end - first > LEAF {
            let mid = first + (end - first) / 2;
            self.build(first, mid);
            self.nodes[index].right = self.build(mid, end);
        }
        index
    }

    /// Whether every point `q` has `n·(q − a) ≤ tolerance` (`n` unit), skipping the nodes
    /// whose ball lies behind the plane by `skip_below`.
    fn all_behind(&self, n: Vec3, a: Vec3, tolerance: f32, skip_below: f32) -> bool {
        if !self.unbounded.iter().all(|q| n.dot(*q - a) <= tolerance) {
            return false;
        }
        if self.nodes.is_empty() {
            return true;
        }
        // The tree is balanced: depth ≤ log2(points / LEAF) + 1, far below 64.
        let mut stack = [0usize; 64];
        let mut len = 1;
        while len > 0 {
            len -= 1;
            let index = stack[len];
            let node = &self.nodes[index];
            if n.dot(node.centre - a) + node.radius <= skip_below {
                continue;
            }
            if node.right == 0 {
                if !self.points[node.first..node.end]
                    .iter()
                    .all(|q| n.dot(*q - a) <= tolerance)
                {
                    return false;
                }
            } else {
                stack[len] = node.right;
                stack[len + 1] = index + 1;
                len += 2;
            }
        }
        true
    }
}

/// The corners of the axis-aligned box around `points`.
fn bounds(points: &[Vec3]) -> (Vec3, Vec3) {
    points.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    )
}

/// The 30-bit Morton code of a point quantised to 10 bits per axis (`[0, 1023]`).
fn morton(q: [f32; 3]) -> u32 {
    let spread = |v: f32| {
        let mut x = (v as u32).min(1023);
        x = (x | (x << 16)) & 0x0300_00ff;
        x = (x | (x << 8)) & 0x0300_f00f;
        x = (x | (x << 4)) & 0x030c_30c3;
        (x | (x << 2)) & 0x0924_9249
    };
    spread(q[0]) | (spread(q[1]) << 1) | (spread(q[2]) << 2)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The definition, vertex by vertex: the oracle the tree must equal.
    fn every_vertex_behind_every_plane(mesh: &Mesh) -> bool {
        let tris = mesh.indices.len() / 3;
        if !(4..=CONVEXITY_MAX_TRIANGLES).contains(&tris) || mesh.indices.len() % 3 != 0 {
            return false;
        }
        let extent = mesh
            .positions
            .iter()
            .fold(0.0f32, |m, p| m.max(p.abs().max_element()));
        let tolerance = 1e-5 * extent.max(f32::MIN_POSITIVE);
        mesh.indices.chunks_exact(3).all(|t| {
            let [a, b, c] = [0, 1, 2].map(|k| mesh.positions.get(t[k] as usize).copied());
            let (Some(a), Some(b), Some(c)) = (a, b, c) else {
                return false;
            };
            let n = (b - a).cross(c - a);
            let len = n.length();
            len == 0.0 || {
                let n = n / len;
                mesh.positions.iter().all(|p| n.dot(*p - a) <= tolerance)
            }
        })
    }

    /// A small deterministic generator (xorshift), uniform in [0, 1).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    #[test]
    fn convexity_of_the_built_in_and_a_dented_mesh() {
        use crate::scene::Mesh;
        assert!(is_convex(&Mesh::sphere(64, 32)));
        assert!(is_convex(&Mesh::sphere(5, 3)));
        assert!(is_convex(&Mesh::cube()));
        assert!(
            !is_convex(&Mesh::plane()),
            "too few triangles to enclose anything"
        );
        let mut dented = Mesh::cube();
        // Push one corner of the +X face inward: the faces around it now see it in front.
        let corner = dented.positions[0];
        for p in dented.positions.iter_mut().filter(|p| **p == corner) {
            *p *= 0.5;
        }
        assert!(!is_convex(&dented));
    }

    #[test]
    fn convexity_examines_meshes_of_4_to_20000_whole_triangles() {
        use crate::scene::Mesh;
        use glam::Vec3;
        // The corner tetrahedron of side 100, faces wound outward.
        let tetra = |extra: Option<Vec3>| {
            let mut positions = vec![
                Vec3::ZERO,
                Vec3::new(100.0, 0.0, 0.0),
                Vec3::new(0.0, 100.0, 0.0),
                Vec3::new(0.0, 0.0, 100.0),
            ];
            positions.extend(extra);
            Mesh {
                normals: vec![Vec3::Y; positions.len()],
                positions,
                indices: vec![0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3],
            }
        };
        assert!(is_convex(&tetra(None)));
        // Three of its faces enclose nothing.
        let mut open = tetra(None);
        open.indices.truncate(9);
        assert!(!is_convex(&open));
        // A stray index (not a whole triangle), or one past the vertices.
        let mut stray = tetra(None);
        stray.indices.push(0);
        assert!(!is_convex(&stray));
        let mut past = tetra(None);
        past.indices[11] = 4;
        assert!(!is_convex(&past));
        // A zero-area triangle covers nothing and is ignored.
        let mut degenerate = tetra(None);
        degenerate.indices.extend([0, 1, 1]);
        assert!(is_convex(&degenerate));
        // The tolerance is 1e-5 of the extent (100): a vertex 5e-4 in front of the z = 0 face
        // is on it, 2e-3 in front is not.
        assert!(is_convex(&tetra(Some(Vec3::new(10.0, 10.0, -5e-4)))));
        assert!(!is_convex(&tetra(Some(Vec3::new(10.0, 10.0, -2e-3)))));
        // 20 000 triangles are examined, 20 001 are not (the faces repeated).
        let mut big = tetra(None);
        big.indices = big.indices.repeat(CONVEXITY_MAX_TRIANGLES / 4);
        assert_eq!(big.indices.len(), 3 * CONVEXITY_MAX_TRIANGLES);
        assert!(is_convex(&big));
        big.indices.extend([0, 2, 1]);
        assert!(!is_convex(&big));
    }

    #[test]
    fn the_tree_equals_the_vertex_by_vertex_test_at_the_tolerance() {
        // One vertex of a sphere moved along its normal by k tolerances (1e-5 of the extent
        // 3): in front of its neighbours' planes by about that much, so both verdicts
        // change near k = 1; the tree must give the oracle's verdict at every k, with the
        // sphere scaled, shifted and rotated so the ball bounds are not axis-aligned.
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let mut disagreements = Vec::new();
        let mut verdicts = [0usize; 2];
        for trial in 0..240 {
            let mut m = Mesh::sphere(24, 12);
            let rotation = glam::Quat::from_euler(
                glam::EulerRot::XYZ,
                6.0 * rng.next(),
                6.0 * rng.next(),
                6.0 * rng.next(),
            );
            let shift = Vec3::new(rng.next(), rng.next(), rng.next()) * 2.0 - 1.0;
            for p in &mut m.positions {
                *p = rotation * (*p * 2.0) + shift;
            }
            let extent = m
                .positions
                .iter()
                .fold(0.0f32, |e, p| e.max(p.abs().max_element()));
            let v = 1 + (rng.next() * (m.positions.len() - 2) as f32) as usize;
            let k = [-10.0, 0.0, 0.5, 1.0, 2.0, 5.0, 50.0, 1e4][trial % 8];
            let outward = (m.positions[v] - shift).normalize();
            // Every copy of the vertex (the seam repeats some) moves together.
            let at = m.positions[v];
            for p in m.positions.iter_mut().filter(|p| **p == at) {
                *p += outward * (k * 1e-5 * extent);
            }
            let (tree, oracle) = (is_convex(&m), every_vertex_behind_every_plane(&m));
            verdicts[usize::from(oracle)] += 1;
            if tree != oracle {
                disagreements.push((trial, k, tree, oracle));
            }
        }
        assert!(disagreements.is_empty(), "{disagreements:?}");
        // Both verdicts occur, so the comparison tested something either way.
        assert!(verdicts[0] >= 40 && verdicts[1] >= 40, "{verdicts:?}");
    }

    #[test]
    fn the_tree_equals_the_vertex_by_vertex_test_on_random_meshes() {
        // Random triangles over random points (never convex), random points on a sphere
        // joined as the UV sphere's triangles (convex only by chance), and meshes with a NaN
        // or an infinite vertex, which no ball bounds.
        let mut rng = Rng(12345);
        for trial in 0..200 {
            let mut m = Mesh::sphere(8, 5);
            match trial % 4 {
                0 => {
                    for p in &mut m.positions {
                        *p = Vec3::new(rng.next(), rng.next(), rng.next()) * 4.0 - 2.0;
                    }
                }
                1 => {
                    for p in &mut m.positions {
                        *p *= 1.0 + 0.02 * rng.next();
                    }
                }
                2 => {
                    let v = (rng.next() * m.positions.len() as f32) as usize;
                    m.positions[v].y = f32::NAN;
                }
                _ => {
                    let v = (rng.next() * m.positions.len() as f32) as usize;
                    m.positions[v].x = f32::INFINITY;
                }
            }
            assert_eq!(
                is_convex(&m),
                every_vertex_behind_every_plane(&m),
                "trial {trial}"
            );
        }
        // An unused vertex counts too: the cube with one stray point outside is not convex.
        let mut stray = Mesh::cube();
        stray.positions.push(Vec3::splat(3.0));
        stray.normals.push(Vec3::Y);
        assert!(!is_convex(&stray) && !every_vertex_behind_every_plane(&stray));
        stray.positions.pop();
        stray.positions.push(Vec3::splat(0.5));
        assert!(is_convex(&stray) && every_vertex_behind_every_plane(&stray));
    }

    #[test]
    fn morton_codes_interleave_the_axes_bits() {
        assert_eq!(morton([1.0, 0.0, 0.0]), 0b001);
        assert_eq!(morton([0.0, 1.0, 0.0]), 0b010);
        assert_eq!(morton([0.0, 0.0, 1.0]), 0b100);
        assert_eq!(morton([2.0, 2.0, 2.0]), 0b111_000);
        assert_eq!(morton([1023.0, 1023.0, 1023.0]), (1 << 30) - 1);
        // Beyond the grid: clamped.
        assert_eq!(morton([5000.0, 0.0, 0.0]), morton([1023.0, 0.0, 0.0]));
    }

    #[test]
    fn every_leaf_ball_holds_its_points_and_every_point_one_leaf() {
        let mut m = Mesh::sphere(64, 32);
        for (i, p) in m.positions.iter_mut().enumerate() {
            *p = *p * 3.0 + Vec3::new(i as f32 * 1e-3, 0.5, -7.0);
        }
        let tree = BallTree::new(&m.positions);
        let mut covered = vec![0u32; tree.points.len()];
        for (i, node) in tree.nodes.iter().enumerate() {
            for q in &tree.points[node.first..node.end] {
                assert!(q.distance(node.centre) <= node.radius, "node {i}");
            }
            if node.right == 0 {
                assert!(node.end - node.first <= LEAF);
                covered[node.first..node.end]
                    .iter_mut()
                    .for_each(|c| *c += 1);
            } else {
                // The children split the node's range at the left child's end.
                let left = &tree.nodes[i + 1];
                let right = &tree.nodes[node.right];
                assert_eq!(
                    (left.first, left.end, right.end),
                    (node.first, right.first, node.end)
                );
            }
        }
        assert!(covered.iter().all(|&c| c == 1));
        assert_eq!(tree.points.len(), m.positions.len());
    }
}
