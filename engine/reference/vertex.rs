//! The reference vertex stage: clip position, world position and world normal of every vertex
//! of one object, in `f64`.
//!
//! Mirrors the GPU's vertex shader semantics with independent code:
//! `clip = view_proj · model · p`, `world = model · p`,
//! `normal = normalize(cofactor(M) · n) · sign(det M)` with `M = mat3(model)`, where
//! `cofactor(M)` has the columns `(m1×m2, m2×m0, m0×m1)` (= `det M · M⁻ᵀ`), i.e. the
//! inverse-transpose normal transform that also stays correct for mirroring transforms.
#![forbid(unsafe_code)]

use glam::{DMat3, DMat4, DVec3, DVec4, Mat4};

use crate::scene::Mesh;

/// One transformed vertex.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct VertexOut {
    /// Homogeneous Vulkan clip-space position.
    pub clip: DVec4,
    /// World-space position, metres.
    pub world: DVec3,
    /// Unit world-space normal (zero-length input normals give NaN, as `normalize` does in GLSL).
    pub normal: DVec3,
}

/// The normal matrix `cofactor(M) · sign(det M)` of a model matrix's upper 3×3 `M`.
///
/// `sign(0) = 0` as in GLSL, so a singular model matrix yields zero (then NaN) normals.
pub(crate) fn normal_matrix(model: &DMat4) -> DMat3 {
    let m = DMat3::from_mat4(*model);
    let (m0, m1, m2) = (m.x_axis, m.y_axis, m.z_axis);
    let cofactor = DMat3::from_cols(m1.cross(m2), m2.cross(m0), m0.cross(m1));
    let det = m.determinant();
    let sign = if det > 0.0 {
        1.0
    } else if det < 0.0 {
        -1.0
    } else {
        0.0
    };
    cofactor * sign
}

/// Runs the vertex stage over all vertices of `mesh`.
///
/// `model` and `view_proj` are the `f32` matrices the GPU receives, widened to `f64`.
pub(crate) fn transform_vertices(mesh: &Mesh, model: &Mat4, view_proj: &Mat4) -> Vec<VertexOut> {
    let model = model.as_dmat4();
    let view_proj = view_proj.as_dmat4();
    let normal_m = normal_matrix(&model);
    mesh.positions
        .iter()
        .zip(&mesh.normals)
        .map(|(p, n)| {
            let world4 = model * p.as_dvec3().extend(1.0);
            VertexOut {
                clip: view_proj * world4,
                world: world4.truncate(),
                normal: (normal_m * n.as_dvec3()).normalize(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn normal_matrix_is_the_inverse_transpose_up_to_a_positive_scale() {
        let model = DMat4::from_scale_rotation_translation(
            DVec3::new(2.0, 0.5, 3.0),
            glam::DQuat::from_rotation_y(0.7),
            DVec3::new(1.0, 2.0, 3.0),
        );
        let n = DVec3::new(0.3, -0.4, 0.5).normalize();
        let expected = (DMat3::from_mat4(model).inverse().transpose() * n).normalize();
        let got = (normal_matrix(&model) * n).normalize();
        assert!((got - expected).length() < 1e-12, "{got} vs {expected}");
    }

    #[test]
    fn a_singular_model_matrix_gives_the_zero_normal_matrix() {
        // sign(det) = 0 as in GLSL: a flattened object has no normals (zero, then NaN).
        let flat = DMat4::from_scale(DVec3::new(2.0, 0.0, 1.0));
        assert_eq!(DMat3::from_mat4(flat).determinant(), 0.0);
        assert_eq!(normal_matrix(&flat), DMat3::ZERO);
    }

    #[test]
    fn mirroring_keeps_normals_pointing_outward() {
        // A mirror in x maps the +x face normal to −x: the outward normal of the mirrored face.
        let model = DMat4::from_scale(DVec3::new(-1.0, 1.0, 1.0));
        let got = normal_matrix(&model) * DVec3::X;
        assert!((got - DVec3::NEG_X).length() < 1e-12, "{got}");
    }

    #[test]
    fn vertices_are_transformed_to_world_and_clip() {
        let mesh = Mesh {
            positions: vec![Vec3::new(1.0, 0.0, 0.0)],
            normals: vec![Vec3::Y],
            indices: vec![],
        };
        let model = Mat4::from_translation(Vec3::new(0.0, 2.0, 0.0));
        let vp = Mat4::from_scale(Vec3::splat(2.0));
        let out = transform_vertices(&mesh, &model, &vp);
        assert_eq!(out[0].world, DVec3::new(1.0, 2.0, 0.0));
        assert_eq!(out[0].clip, DVec4::new(2.0, 4.0, 0.0, 1.0));
        assert_eq!(out[0].normal, DVec3::Y);
    }
}
