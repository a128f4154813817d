//! The camera and its Vulkan-convention matrices.
#![forbid(unsafe_code)]

use glam::{Mat4, Vec3, Vec4};

/// How the camera projects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// A perspective projection.
    Perspective {
        /// Vertical field of view in radians.
        fov_y: f32,
    },
    /// An orthographic projection.
    Orthographic {
        /// Half the visible height in world units; the width follows the aspect ratio.
        half_height: f32,
    },
}

/// A look-at camera. Looks from `position` toward `target`; `up` need not be orthogonal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position (world).
    pub position: Vec3,
    /// The point looked at (world).
    pub target: Vec3,
    /// Up hint (world).
    pub up: Vec3,
    /// How it projects.
    pub projection: Projection,
    /// Near plane distance (> 0).
    pub near: f32,
    /// Far plane distance (> near).
    pub far: f32,
}

impl Camera {
    /// World → view (right-handed, looking down −Z).
    pub fn view(&self) -> Mat4 {
        let f = (self.target - self.position).normalize();
        let s = f.cross(self.up).normalize();
        let u = s.cross(f);
        let e = self.position;
        Mat4::from_cols(
            Vec4::new(s.x, u.x, -f.x, 0.0),
            Vec4::new(s.y, u.y, -f.y, 0.0),
            Vec4::new(s.z, u.z, -f.z, 0.0),
            Vec4::new(-s.dot(e), -u.dot(e), f.dot(e), 1.0),
        )
    }

    /// View → Vulkan clip space: x right, **y down**, depth 0 at `near` and 1 at `far`.
    pub fn projection(&self, aspect: f32) -> Mat4 {
        let (n, f) = (self.near, self.far);
        let depth = 1.0 / (n - f);
        match self.projection {
            Projection::Perspective { fov_y } => {
                let g = 1.0 / (fov_y * 0.5).tan();
                Mat4::from_cols(
                    Vec4::new(g / aspect, 0.0, 0.0, 0.0),
                    Vec4::new(0.0, -g, 0.0, 0.0),
                    Vec4::new(0.0, 0.0, f * depth, -1.0),
                    Vec4::new(0.0, 0.0, n * f * depth, 0.0),
                )
            }
            Projection::Orthographic { half_height } => {
                let hw = half_height * aspect;
                Mat4::from_cols(
                    Vec4::new(1.0 / hw, 0.0, 0.0, 0.0),
                    Vec4::new(0.0, -1.0 / half_height, 0.0, 0.0),
                    Vec4::new(0.0, 0.0, depth, 0.0),
                    Vec4::new(0.0, 0.0, n * depth, 1.0),
                )
            }
        }
    }

    /// World → clip.
    pub fn view_projection(&self, aspect: f32) -> Mat4 {
        self.projection(aspect) * self.view()
    }

    /// Unit vector the camera looks along.
    pub fn forward(&self) -> Vec3 {
        (self.target - self.position).normalize()
    }

    /// `ω_r`, the unit vector from a surface point toward the eye: toward `position` for a
    /// perspective camera, `−forward` everywhere for an orthographic one.
    pub fn to_eye(&self, x: Vec3) -> Vec3 {
        match self.projection {
            Projection::Perspective { .. } => (self.position - x).normalize(),
            Projection::Orthographic { .. } => -self.forward(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn clip_to_ndc(c: Vec4) -> Vec3 {
        c.truncate() / c.w
    }

    #[test]
    fn perspective_maps_near_far_to_0_1_and_up_to_the_top() {
        let cam = Camera {
            position: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            projection: Projection::Perspective { fov_y: 1.0 },
            near: 1.0,
            far: 9.0,
        };
        let vp = cam.view_projection(2.0);
        let near = clip_to_ndc(vp * Vec4::new(0.0, 0.0, 4.0, 1.0));
        let far = clip_to_ndc(vp * Vec4::new(0.0, 0.0, -4.0, 1.0));
        assert!((near.z - 0.0).abs() < 1e-6 && (far.z - 1.0).abs() < 1e-6);
        // A point above the axis lands in the upper half: negative NDC y (Vulkan: y down).
        let top = clip_to_ndc(vp * Vec4::new(0.0, (0.5f32).tan() * 5.0, 0.0, 1.0));
        assert!((top.y + 1.0).abs() < 1e-5, "{top}");
        // +X world is to the right.
        let right = clip_to_ndc(vp * Vec4::new((0.5f32).tan() * 10.0, 0.0, 0.0, 1.0));
        assert!((right.x - 1.0).abs() < 1e-5, "{right}");
    }

    #[test]
    fn orthographic_is_affine_with_depth_0_1() {
        let cam = Camera {
            position: Vec3::new(0.0, 10.0, 0.0),
            target: Vec3::ZERO,
            up: Vec3::NEG_Z,
            projection: Projection::Orthographic { half_height: 2.0 },
            near: 0.5,
            far: 20.5,
        };
        let vp = cam.view_projection(1.0);
        let p = vp * Vec4::new(2.0, 9.5, -2.0, 1.0);
        assert!((p.w - 1.0).abs() < 1e-6);
        assert!((p.x - 1.0).abs() < 1e-6 && (p.y + 1.0).abs() < 1e-6 && p.z.abs() < 1e-6);
        assert_eq!(cam.to_eye(Vec3::new(5.0, 0.0, 3.0)), Vec3::Y);
    }
}
