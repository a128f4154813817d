//! The lecture's ambient models `l_A(n)` as plain parameters, with their CPU evaluation, and
//! the one mapping between the models and their scene-file spelling: the `model` names
//! ([`AmbientKind`]'s [`Display`](std::fmt::Display) and [`FromStr`]) and the keys of their
//! colours ([`SIX_DIRECTION_KEYS`], [`SH_KEYS`]).
//!
//! `l_A(n)` has units of radiance (irradiance `E(n)/π`, conventions.md). Every model evaluates
//! to a colour that the engine clamps at zero (an SH fit can ring below zero; see
//! [`AmbientModel::eval`]). The same numbers are packed for the GPU by `gpu_layout`.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::str::FromStr;

use glam::Vec3;

use crate::lighting::image::cubemap::Cubemap;
use crate::lighting::sh::{self, ShCoeffs};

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
    /// The scene-file name of the model (also its [`Display`](std::fmt::Display); parsed back
    /// by [`FromStr`]).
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
}

impl std::fmt::Display for AmbientKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A model name that is none of [`AmbientKind::ALL`]'s.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown ambient model `{0}` (use none, constant, hemispheric, sh4, sh9, cubemap or \
     six_direction)"
)]
pub struct UnknownAmbientKind(pub String);

impl FromStr for AmbientKind {
    type Err = UnknownAmbientKind;

    /// Parses a scene-file model name ([`AmbientKind::name`]).
    fn from_str(name: &str) -> Result<AmbientKind, UnknownAmbientKind> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == name)
            .ok_or_else(|| UnknownAmbientKind(name.to_owned()))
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

    /// `Sh9` of radiance SH coefficients `l` ([`sh::project`]): the lecture's nine
    /// coefficients of `E/π` ([`sh::lecture_coefficients`]).
    pub fn sh9_from_radiance(l: &ShCoeffs) -> AmbientModel {
        AmbientModel::Sh9(sh::lecture_coefficients(l).map(|c| c.as_vec3()))
    }

    /// `Sh4` (bands 0 and 1) of radiance SH coefficients `l`.
    pub fn sh4_from_radiance(l: &ShCoeffs) -> AmbientModel {
        let c = sh::lecture_coefficients(l);
        AmbientModel::Sh4([c[0], c[1], c[2], c[3]].map(|c| c.as_vec3()))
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

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;

    #[test]
    fn lecture_polynomial_equals_band_sum() {
        let l: ShCoeffs = std::array::from_fn(|k| DVec3::new(k as f64 + 1.0, -(k as f64), 0.5));
        let model = AmbientModel::sh9_from_radiance(&l);
        for n in [DVec3::X, DVec3::new(0.3, -0.5, 0.8).normalize(), -DVec3::Z] {
            let a = sh::irradiance_over_pi(&l, n);
            let b = model.eval_unclamped(n.as_vec3()).as_dvec3();
            assert!((a - b).abs().max_element() < 1e-5, "{a} {b}");
        }
        // SH4 keeps bands 0 and 1: the band sum with the l = 2 coefficients zeroed.
        let mut low = l;
        low[4..].fill(DVec3::ZERO);
        let model = AmbientModel::sh4_from_radiance(&l);
        for n in [DVec3::Y, DVec3::new(-0.6, 0.0, 0.8)] {
            let a = sh::irradiance_over_pi(&low, n);
            let b = model.eval_unclamped(n.as_vec3()).as_dvec3();
            assert!((a - b).abs().max_element() < 1e-5, "{a} {b}");
        }
    }

    #[test]
    fn model_names_round_trip_and_unknown_names_are_refused() {
        let names: Vec<String> = AmbientKind::ALL.iter().map(|k| k.to_string()).collect();
        assert_eq!(
            names,
            [
                "none",
                "constant",
                "hemispheric",
                "sh4",
                "sh9",
                "cubemap",
                "six_direction"
            ]
        );
        for kind in AmbientKind::ALL {
            assert_eq!(kind.to_string().parse::<AmbientKind>(), Ok(kind));
            assert_eq!(
                kind as u32,
                AmbientKind::ALL.iter().position(|k| *k == kind).unwrap() as u32
            );
        }
        let err = "SH9".parse::<AmbientKind>().unwrap_err();
        assert_eq!(err, UnknownAmbientKind("SH9".into()));
        assert!(err
            .to_string()
            .starts_with("unknown ambient model `SH9` (use none,"));
    }
}
