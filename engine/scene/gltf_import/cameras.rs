//! Cameras: glTF perspective and orthographic cameras → a [`Camera`], placed by its node's
//! world transform (it looks down local −Z with local +Y up).
//!
//! Invariants: a camera made here has `0 < znear < zfar` (`0 ≤ znear` for orthographic),
//! finite, a perspective `yfov` in (0, π), a finite nonzero orthographic `ymag`, and a
//! non-degenerate view frame.

use std::f32::consts::PI;

use glam::{Mat4, Vec3};
use gltf::json::validation::Checked;

use super::accessors::Asset;
use crate::scene::{Camera, Projection, SceneError};

/// `cameras[index]`, on node `node` with world transform `world`.
pub(super) fn camera(
    asset: &Asset,
    index: usize,
    node: usize,
    world: Mat4,
) -> Result<Camera, SceneError> {
    let field = format!("cameras[{index}]");
    let err = |f: &str, r: String| asset.err(format!("{field}{f}"), r);
    let cam = asset
        .root
        .cameras
        .get(index)
        .ok_or_else(|| err("", "camera does not exist".into()))?;
    let (projection, near, far) = match (&cam.type_, &cam.perspective, &cam.orthographic) {
        (Checked::Valid(gltf::json::camera::Type::Perspective), Some(p), _) => {
            if !(p.yfov > 0.0 && p.yfov < PI) {
                return Err(err(
                    ".perspective.yfov",
                    format!("must be in (0, pi) (got {})", p.yfov),
                ));
            }
            let far = p.zfar.unwrap_or(1000.0 * p.znear);
            (Projection::Perspective { fov_y: p.yfov }, p.znear, far)
        }
        (Checked::Valid(gltf::json::camera::Type::Orthographic), _, Some(o)) => {
            if !(o.ymag.is_finite() && o.ymag != 0.0) {
                return Err(err(
                    ".orthographic.ymag",
                    format!("must be finite and nonzero (got {})", o.ymag),
                ));
            }
            (
                Projection::Orthographic {
                    half_height: o.ymag.abs(),
                },
                o.znear,
                o.zfar,
            )
        }
        _ => {
            return Err(err(
                "",
                "type and projection parameters are missing or invalid".into(),
            ))
        }
    };
    let min_near = if matches!(projection, Projection::Perspective { .. }) {
        f32::MIN_POSITIVE
    } else {
        0.0
    };
    if !(near.is_finite() && near >= min_near && far.is_finite() && far > near) {
        return Err(err(
            "",
            format!("need 0 < znear < zfar, finite (got znear = {near}, zfar = {far})"),
        ));
    }
    let position = world.transform_point3(Vec3::ZERO);
    let forward = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
    let up = world.transform_vector3(Vec3::Y).normalize_or_zero();
    if forward == Vec3::ZERO || forward.cross(up).length() < 1e-6 {
        return Err(asset.err(
            format!("nodes[{node}]"),
            "the camera's node transform is degenerate",
        ));
    }
    Ok(Camera {
        position,
        target: position + forward,
        up,
        projection,
        near,
        far,
    })
}
