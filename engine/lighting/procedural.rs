//! Procedural environments with closed-form irradiance, for tests and defaults: a constant
//! sky, a sky over a ground, a sun disc on a sky.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::f64::consts::PI;

use glam::{DVec3, Vec3};

use crate::lighting::environment::{Environment, Sample};
use crate::lighting::image::cubemap::Cubemap;
use crate::lighting::image::resample::box_filtered_cubemap;

/// Procedural environments with closed-form irradiance, for tests and defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Procedural {
    /// The same radiance in every direction.
    Constant {
        /// The radiance.
        radiance: Vec3,
    },
    /// `sky` where `dir·up > 0`, `ground` below (`up` need not be unit).
    SkyGround {
        /// Radiance above the horizon.
        sky: Vec3,
        /// Radiance below it.
        ground: Vec3,
        /// The up direction.
        up: Vec3,
    },
    /// A disc of radiance `sun` and angular radius `angular_radius` (radians) about
    /// `direction`, on a constant `sky`.
    Sun {
        /// Radiance of the sky.
        sky: Vec3,
        /// Radiance of the disc.
        sun: Vec3,
        /// The disc's centre direction.
        direction: Vec3,
        /// The disc's angular radius, radians.
        angular_radius: f64,
    },
}

impl Procedural {
    /// Radiance seen in direction `dir` (need not be unit).
    pub fn radiance(&self, dir: DVec3) -> DVec3 {
        let d = dir.normalize_or_zero();
        match *self {
            Procedural::Constant { radiance } => radiance.as_dvec3(),
            Procedural::SkyGround { sky, ground, up } => {
                if d.dot(up.as_dvec3()) > 0.0 {
                    sky.as_dvec3()
                } else {
                    ground.as_dvec3()
                }
            }
            Procedural::Sun {
                sky,
                sun,
                direction,
                angular_radius,
            } => {
                if d.dot(direction.as_dvec3().normalize()) >= angular_radius.cos() {
                    sun.as_dvec3()
                } else {
                    sky.as_dvec3()
                }
            }
        }
    }

    /// A box-filtered cubemap of face size `size` ([`box_filtered_cubemap`]).
    pub fn cubemap(&self, size: u32, supersample: u32) -> Cubemap {
        box_filtered_cubemap(size, supersample, |d| self.radiance(d))
    }

    /// Samples for projections and fits. Constant and sky/ground: the texels of a cube of face
    /// size `size`, box-filtered from 4 × 4 sub-texels ([`box_filtered_cubemap`]); when `up`
    /// is an axis and `size` is even the horizon falls on texel edges and the split is exact.
    /// Sun: the sky as a cube of face size `size` plus the disc itself as 8 rings × 32 sectors
    /// of exact solid angle carrying `sun − sky` (at each cell's `cos θ` centroid), so the
    /// disc's power is exact for any radius.
    pub fn environment(&self, size: u32) -> Environment {
        let cube = box_filtered_cubemap(size, 4, |d| self.radiance_outside_disc(d));
        let mut env = Environment::from_cubemap(&cube);
        if let Procedural::Sun {
            sky,
            sun,
            direction,
            angular_radius,
        } = *self
        {
            let excess = (sun - sky).as_dvec3();
            let axis = direction.as_dvec3().normalize();
            let (t1, t2) = axis.any_orthonormal_pair();
            let (rings, sectors) = (8, 32);
            for r in 0..rings {
                let a0 = angular_radius * r as f64 / rings as f64;
                let a1 = angular_radius * (r + 1) as f64 / rings as f64;
                let sa = (a0.cos() - a1.cos()) * 2.0 * PI / sectors as f64;
                // The ring's centroid in cos θ, so first moments are exact too.
                let theta = (0.5 * (a0.cos() + a1.cos())).acos();
                for s in 0..sectors {
                    let phi = 2.0 * PI * (s as f64 + 0.5) / sectors as f64;
                    let dir = axis * theta.cos() + (t1 * phi.cos() + t2 * phi.sin()) * theta.sin();
                    env.push(Sample {
                        dir,
                        solid_angle: sa,
                        radiance: excess,
                    });
                }
            }
        }
        env
    }

    fn radiance_outside_disc(&self, dir: DVec3) -> DVec3 {
        match *self {
            Procedural::Sun { sky, .. } => sky.as_dvec3(),
            _ => self.radiance(dir),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_horizon_itself_is_ground() {
        // `sky` where dir·up > 0 strictly.
        let env = Procedural::SkyGround {
            sky: Vec3::ONE,
            ground: Vec3::ZERO,
            up: Vec3::Y,
        };
        assert_eq!(env.radiance(DVec3::X), DVec3::ZERO);
        assert_eq!(env.radiance(DVec3::new(0.0, 1e-9, 1.0)), DVec3::ONE);
        assert_eq!(env.radiance(DVec3::new(0.0, -1e-9, 1.0)), DVec3::ZERO);
    }
}
