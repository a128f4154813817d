//! The lecture's ambient models `l_A(n)` as plain parameters, with their CPU evaluation.
//!
//! `l_A(n)` has units of radiance (irradiance `E(n)/π`, conventions.md). Every model evaluates
//! to a colour that the engine clamps at zero (an SH fit can ring below zero; see
//! [`AmbientModel::eval`]). The same numbers are packed for the GPU by `gpu_layout`.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use glam::Vec3;

use crate::lighting::cubemap::Cubemap;

/// Names of the six-direction colours in their canonical order `+x, −x, +y, −y, +z, −z`.
pub const SIX_DIRECTION_KEYS: [&str; 6] = [
    "positive_x",
    "negative_x",
    "positive_y",
    "negative_y",
    "positive_z",
    "negative_z",
];

/// Names of the SH coefficients in the lecture's order.
pub const SH_KEYS: [&str; 9] = [
    "c00", "c11", "c1-1", "c10", "c2-2", "c2-1", "c21", "c22", "c20",
];

/// One ambient model with its parameters.
#[derive(Clone, Debug, PartialEq)]
pub enum AmbientModel {
    /// No ambient term.
    None,
    /// `l_A = color`.
    Constant {
        /// `l_A`.
        color: Vec3,
    },
    /// `((n·d+1)/2) sky + ((1−n·d)/2) ground`, `direction` unit.
    Hemispheric {
        /// `l_U`, for normals along `direction`.
        sky: Vec3,
        /// `l_D`, for normals against it.
        ground: Vec3,
        /// The unit up direction `d`.
        direction: Vec3,
    },
    /// SH l ≤ 1, lecture's coefficients `c00, c11, c1-1, c10`.
    Sh4([Vec3; 4]),
    /// SH l ≤ 2, lecture's coefficients `c00, c11, c1-1, c10, c2-2, c2-1, c21, c22, c20`.
    Sh9([Vec3; 9]),
    /// Irradiance cubemap (already `E/π`), sampled linearly and seamlessly.
    Cubemap(std::sync::Arc<Cubemap>),
    /// Six axis colours `+x, −x, +y, −y, +z, −z`, weighted by the squared normal components.
    SixDirection([Vec3; 6]),
}

/// The model identifiers shared with the shaders (`AMBIENT_*` in `shaders/include/ambient.glsl`).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AmbientKind {
    /// `AMBIENT_NONE`.
    None = 0,
    /// `AMBIENT_CONSTANT`.
    Constant = 1,
    /// `AMBIENT_HEMISPHERIC`.
    Hemispheric = 2,
    /// `AMBIENT_SH4`.
    Sh4 = 3,
    /// `AMBIENT_SH9`.
    Sh9 = 4,
    /// `AMBIENT_CUBEMAP`.
    Cubemap = 5,
    /// `AMBIENT_SIX_DIRECTION`.
    SixDirection = 6,
}

impl AmbientKind {
    /// The scene-file name of the model.
    pub fn name(self) -> &'static str {
        match self {
            AmbientKind::None => "none",
            AmbientKind::Constant => "constant",
            AmbientKind::Hemispheric => "hemispheric",
            AmbientKind::Sh4 => "sh4",
            AmbientKind::Sh9 => "sh9",
            AmbientKind::Cubemap => "cubemap",
            AmbientKind::SixDirection => "six_direction",
        }
    }

    /// Every kind, in id order.
    pub const ALL: [AmbientKind; 7] = [
        AmbientKind::None,
        AmbientKind::Constant,
        AmbientKind::Hemispheric,
        AmbientKind::Sh4,
        AmbientKind::Sh9,
        AmbientKind::Cubemap,
        AmbientKind::SixDirection,
    ];

    /// Parses a scene-file model name.
    pub fn from_name(name: &str) -> Option<AmbientKind> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}

impl AmbientModel {
    /// The model's identifier.
    pub fn kind(&self) -> AmbientKind {
        match self {
            AmbientModel::None => AmbientKind::None,
            AmbientModel::Constant { .. } => AmbientKind::Constant,
            AmbientModel::Hemispheric { .. } => AmbientKind::Hemispheric,
            AmbientModel::Sh4(_) => AmbientKind::Sh4,
            AmbientModel::Sh9(_) => AmbientKind::Sh9,
            AmbientModel::Cubemap(_) => AmbientKind::Cubemap,
            AmbientModel::SixDirection(_) => AmbientKind::SixDirection,
        }
    }

    /// The six-direction preset of the scene file (`preset = "lecture"`): the lecture's own
    /// six colours, its shader constants `cxp … czn` (conventions.md), in the order
    /// `+x, −x, +y, −y, +z, −z`.
    pub fn lecture_six_direction() -> AmbientModel {
        AmbientModel::SixDirection([
            Vec3::new(1.0, 0.5, 0.5),
            Vec3::new(0.9, 0.6, 0.4),
            Vec3::new(0.3, 1.0, 1.0),
            Vec3::new(0.5, 0.5, 0.5),
            Vec3::new(0.8, 0.2, 0.4),
            Vec3::new(0.3, 0.6, 0.7),
        ])
    }

    /// Evaluates the raw model formula at unit normal `n` (no clamp; SH can go negative).
    pub fn eval_unclamped(&self, n: Vec3) -> Vec3 {
        match self {
            AmbientModel::None => Vec3::ZERO,
            AmbientModel::Constant { color } => *color,
            AmbientModel::Hemispheric {
                sky,
                ground,
                direction,
            } => {
                let c = n.dot(*direction);
                *sky * ((c + 1.0) * 0.5) + *ground * ((1.0 - c) * 0.5)
            }
            AmbientModel::Sh4(c) => c[0] + c[1] * n.x + c[2] * n.y + c[3] * n.z,
            AmbientModel::Sh9(c) => {
                let (x, y, z) = (n.x, n.y, n.z);
                c[0] + c[1] * x
                    + c[2] * y
                    + c[3] * z
                    + c[4] * (x * y)
                    + c[5] * (y * z)
                    + c[6] * (z * x)
                    + c[7] * (x * x - y * y)
                    + c[8] * (3.0 * z * z - 1.0)
            }
            AmbientModel::Cubemap(map) => map.sample(n),
            AmbientModel::SixDirection(c) => {
                let pick = |v: f32, pos: Vec3, neg: Vec3| if v > 0.0 { pos } else { neg } * (v * v);
                pick(n.x, c[0], c[1]) + pick(n.y, c[2], c[3]) + pick(n.z, c[4], c[5])
            }
        }
    }

    /// `l_A(n)` as the engine uses it: the model formula clamped at zero per channel.
    pub fn eval(&self, n: Vec3) -> Vec3 {
        self.eval_unclamped(n).max(Vec3::ZERO)
    }
}
