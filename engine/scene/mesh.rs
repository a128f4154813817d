//! Indexed triangle meshes and the built-in shapes.
#![forbid(unsafe_code)]

use glam::Vec3;

/// An indexed triangle list with one normal per vertex.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// Vertex positions (model space).
    pub positions: Vec<Vec3>,
    /// Unit vertex normals, one per position.
    pub normals: Vec<Vec3>,
    /// Three indices per triangle, counter-clockwise seen from the front.
    pub indices: Vec<u32>,
}

impl Mesh {
    /// UV sphere of radius 1 at the origin, poles on ±Y; `segments` around (≥ 3),
    /// `rings` from pole to pole (≥ 2). Normals are the exact unit positions.
    ///
    /// Vertex `(i, j)` (ring `i` from the +Y pole, segment `j`) sits at `θ = πi/rings`,
    /// `φ = 2πj/segments`, `(sin θ cos φ, cos θ, −sin θ sin φ)`; each quad splits along the
    /// `(i, j)–(i+1, j+1)` diagonal and the degenerate pole triangles are skipped. This is the
    /// tessellation of the wgpu peer's sphere-grid scene, vertex for vertex and in the same
    /// triangle order, so both programs rasterize identical triangles.
    pub fn sphere(segments: u32, rings: u32) -> Mesh {
        let segments = segments.max(3);
        let rings = rings.max(2);
        let mut positions = Vec::new();
        for r in 0..=rings {
            let theta = std::f32::consts::PI * r as f32 / rings as f32;
            let (st, ct) = theta.sin_cos();
            for s in 0..=segments {
                let phi = std::f32::consts::TAU * s as f32 / segments as f32;
                let (sp, cp) = phi.sin_cos();
                positions.push(Vec3::new(st * cp, ct, -st * sp));
            }
        }
        let row = segments + 1;
        let mut indices = Vec::new();
        for r in 0..rings {
            for s in 0..segments {
                let a = r * row + s;
                let b = a + row;
                // Counter-clockwise seen from outside.
                if r != rings - 1 {
                    indices.extend_from_slice(&[a, b, b + 1]);
                }
                if r != 0 {
                    indices.extend_from_slice(&[a, b + 1, a + 1]);
                }
            }
        }
        let normals = positions.clone();
        Mesh {
            positions,
            normals,
            indices,
        }
    }

    /// Cube spanning [−1, 1]³ with flat face normals (24 vertices).
    pub fn cube() -> Mesh {
        let mut m = Mesh {
            positions: Vec::new(),
            normals: Vec::new(),
            indices: Vec::new(),
        };
        for axis in 0..3 {
            for sign in [1.0f32, -1.0] {
                let mut n = Vec3::ZERO;
                n[axis] = sign;
                let u = Vec3::from_array({
                    let mut a = [0.0; 3];
                    a[(axis + 1) % 3] = 1.0;
                    a
                });
                let v = n.cross(u);
                let base = m.positions.len() as u32;
                for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                    m.positions.push(n + u * a + v * b);
                    m.normals.push(n);
                }
                m.indices
                    .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
            }
        }
        m
    }

    /// 2×2 square in the XZ plane at y = 0, facing +Y.
    pub fn plane() -> Mesh {
        Mesh {
            positions: vec![
                Vec3::new(-1.0, 0.0, -1.0),
                Vec3::new(-1.0, 0.0, 1.0),
                Vec3::new(1.0, 0.0, 1.0),
                Vec3::new(1.0, 0.0, -1.0),
            ],
            normals: vec![Vec3::Y; 4],
            indices: vec![0, 1, 2, 0, 2, 3],
        }
    }

    /// Replaces the normals with per-face (flat) normals, un-indexing the mesh.
    pub fn with_flat_normals(positions: &[Vec3], indices: &[u32]) -> Mesh {
        let mut m = Mesh {
            positions: Vec::with_capacity(indices.len()),
            normals: Vec::with_capacity(indices.len()),
            indices: Vec::with_capacity(indices.len()),
        };
        for tri in indices.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|k| positions[tri[k] as usize]);
            let n = (b - a).cross(c - a).normalize_or_zero();
            for p in [a, b, c] {
                m.indices.push(m.positions.len() as u32);
                m.positions.push(p);
                m.normals.push(n);
            }
        }
        m
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_vertices_are_on_the_unit_sphere_and_indices_in_range() {
        let m = Mesh::sphere(16, 8);
        assert!(m.positions.iter().all(|p| (p.length() - 1.0).abs() < 1e-6));
        assert!(m.indices.iter().all(|&i| (i as usize) < m.positions.len()));
        // Poles contribute one triangle per segment, other rings two.
        assert_eq!(m.triangle_count(), 16 * (2 * 8 - 2));
    }

    #[test]
    fn sphere_and_cube_are_closed_and_enclose_their_volume() {
        // Closed and consistently wound: every directed edge, by position (the sphere's seam
        // repeats vertices), is used once and its reverse once. The divergence theorem then
        // gives the volume: exactly 8 for the cube, under 4π/3 (inscribed) for the sphere.
        for (m, volume) in [(Mesh::sphere(12, 6), None), (Mesh::cube(), Some(8.0))] {
            let key = |p: Vec3| (p * 1e4).round().as_ivec3().to_array();
            let mut edges = std::collections::HashMap::new();
            let mut enclosed = 0.0f64;
            for t in m.indices.chunks_exact(3) {
                let [a, b, c] = [0, 1, 2].map(|k| m.positions[t[k] as usize]);
                enclosed += a.as_dvec3().dot(b.as_dvec3().cross(c.as_dvec3())) / 6.0;
                for (p, q) in [(a, b), (b, c), (c, a)] {
                    assert_ne!(key(p), key(q), "triangle {t:?} is degenerate");
                    *edges.entry((key(p), key(q))).or_insert(0) += 1;
                }
            }
            for (&(p, q), &n) in &edges {
                assert_eq!(n, 1, "edge {p:?}→{q:?} used {n} times");
                assert_eq!(edges.get(&(q, p)), Some(&1), "edge {p:?}→{q:?} has no twin");
            }
            match volume {
                Some(v) => assert!((enclosed - v).abs() < 1e-9, "{enclosed}"),
                None => assert!(enclosed > 3.0 && enclosed < 4.0 * std::f64::consts::PI / 3.0),
            }
        }
    }

    #[test]
    fn triangles_wind_counter_clockwise_seen_from_outside() {
        for m in [Mesh::sphere(12, 6), Mesh::cube(), Mesh::plane()] {
            for t in m.indices.chunks_exact(3) {
                let [a, b, c] = [0, 1, 2].map(|k| m.positions[t[k] as usize]);
                let face_n = (b - a).cross(c - a);
                let n = m.normals[t[0] as usize];
                assert!(face_n.dot(n) > 0.0, "triangle {t:?} winds clockwise");
            }
        }
    }
}
