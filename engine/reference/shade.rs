//! The reference fragment stage: the lecture's shading equation (conventions.md), term by term.
//!
//! ```text
//! L = Σ_lights l_i(x) ⊙ (m_D·clamp(d_i·n) + m_S·clamp(ω_r·r_i)^γ) + l_A(n) ⊙ m_A + m_E
//! r_i = 2 n (d_i·n) − d_i
//! ```
//!
//! Everything is evaluated in `f64`: this is the oracle, and `f64` keeps its own rounding
//! (~1e-16 relative) many orders of magnitude below the 8-bit output step (~1/255 ≈ 4e-3
//! encoded) and below the GPU's `f32` error, so a reported difference is the GPU's, not ours.
//! The result is the *unclamped* linear value; the display clamp happens at PNG encoding.
//!
//! Literal choices, as the GPU shader makes them:
//! - `0^γ = 0`: the specular power is taken only where `clamp(ω_r·r) > 0`.
//! - The specular term is **not** gated by `d·n > 0` (the lecture's formula, taken literally),
//!   so a light just behind the surface can still leave a highlight near grazing angles.
//! - `n` is the renormalized interpolated world normal; `ω_r` points toward the camera
//!   position (perspective) or is `−forward` (orthographic), like [`Camera::to_eye`].
//! - `l_A(n)` is [`AmbientModel::eval`] (clamped at zero), evaluated at `n` rounded to `f32`.
//! - No guards beyond the shader's: a point or spot light exactly at the shaded point, or a
//!   zero interpolated normal, gives NaN, which the comparison reports as non-finite.
#![forbid(unsafe_code)]

use glam::DVec3;

use crate::lighting::{AmbientModel, ProbeVolume};
use crate::scene::{Camera, Light, Material, Projection};

/// The ambient term the reference shades with: one model, or a probe volume (`l_A(x, n)`).
pub(crate) enum ShadingAmbient<'a> {
    Model(&'a AmbientModel),
    Volume(&'a ProbeVolume),
}

/// The per-frame inputs of the shading equation.
pub(crate) struct Shading<'a> {
    pub camera: &'a Camera,
    pub lights: &'a [Light],
    pub ambient: ShadingAmbient<'a>,
}

/// `clamp(v)` to [0, 1].
fn saturate(v: f64) -> f64 {
    v.clamp(0.0, 1.0)
}

/// `ω_r` at world point `x`: the unit vector toward the eye.
pub(crate) fn to_eye(camera: &Camera, x: DVec3) -> DVec3 {
    let position = camera.position.as_dvec3();
    match camera.projection {
        Projection::Perspective { .. } => (position - x).normalize(),
        Projection::Orthographic { .. } => -(camera.target.as_dvec3() - position).normalize(),
    }
}

/// Distance attenuation `(g / dist)^β` of point and spot lights.
fn decay(reference_distance: f32, exponent: f32, dist: f64) -> f64 {
    (reference_distance as f64 / dist).powf(exponent as f64)
}

/// A light's incident colour `l_i(x)` and unit direction `d_i` toward it at world point `x`.
pub(crate) fn incident(light: &Light, x: DVec3) -> (DVec3, DVec3) {
    match *light {
        Light::Directional { color, direction } => (color.as_dvec3(), direction.as_dvec3()),
        Light::Point {
            color,
            position,
            distance,
            decay: beta,
        } => {
            let to_light = position.as_dvec3() - x;
            let dist = to_light.length();
            (
                color.as_dvec3() * decay(distance, beta, dist),
                to_light / dist,
            )
        }
        Light::Spot {
            color,
            position,
            direction,
            distance,
            decay: beta,
            cos_inner,
            cos_outer,
        } => {
            let to_light = position.as_dvec3() - x;
            let dist = to_light.length();
            let d = to_light / dist;
            let (c_in, c_out) = (cos_inner as f64, cos_outer as f64);
            let cone = saturate(((-d).dot(direction.as_dvec3()) - c_out) / (c_in - c_out));
            (color.as_dvec3() * (decay(distance, beta, dist) * cone), d)
        }
    }
}

/// One light's term `m_D·clamp(d·n) + m_S·clamp(ω_r·r)^γ` (before multiplying by `l_i`).
pub(crate) fn brdf(material: &Material, n: DVec3, d: DVec3, eye: DVec3) -> DVec3 {
    let dn = d.dot(n);
    let r = n * (2.0 * dn) - d;
    let s = saturate(eye.dot(r));
    let spec = if s > 0.0 {
        s.powf(material.shininess as f64)
    } else {
        0.0
    };
    material.diffuse.as_dvec3() * saturate(dn) + material.specular.as_dvec3() * spec
}

impl Shading<'_> {
    /// Outgoing linear radiance (unclamped) at world point `x` with interpolated normal
    /// `normal` (renormalized here).
    pub(crate) fn shade(&self, material: &Material, x: DVec3, normal: DVec3) -> DVec3 {
        let n = normal.normalize();
        let eye = to_eye(self.camera, x);
        let l_a = match self.ambient {
            ShadingAmbient::Model(m) => m.eval(n.as_vec3()),
            ShadingAmbient::Volume(v) => v.eval(x.as_vec3(), n.as_vec3()),
        };
        radiance(self.lights, material, x, n, eye, l_a.as_dvec3())
    }
}

/// The shading equation at world point `x` with unit normal `n`, seen from unit direction
/// `eye` (`ω_r`), with the ambient radiance `l_a` given: `Σ l_i ⊙ brdf + l_a ⊙ m_A + m_E`,
/// unclamped. The reference's pixels, the probes' captures and the truth's path vertices
/// (`crate::truth`) all shade through it, so they differ only in `eye` and `l_a`.
pub fn radiance(
    lights: &[Light],
    material: &Material,
    x: DVec3,
    n: DVec3,
    eye: DVec3,
    l_a: DVec3,
) -> DVec3 {
    let direct: DVec3 = lights
        .iter()
        .map(|light| {
            let (l, d) = incident(light, x);
            l * brdf(material, n, d, eye)
        })
        .sum();
    let ambient = l_a * material.ambient_color().as_dvec3();
    direct + ambient + material.emission.as_dvec3()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn mirror_direction_gives_full_specular_and_zero_power_is_zero() {
        let m = Material {
            diffuse: Vec3::ZERO,
            specular: Vec3::ONE,
            shininess: 10.0,
            ..Material::default()
        };
        let n = DVec3::Z;
        assert_eq!(brdf(&m, n, DVec3::Z, DVec3::Z), DVec3::ONE);
        // Eye opposite the reflection: ω_r·r = −1 → clamp 0 → 0 (not 0^γ = NaN or 1).
        assert_eq!(brdf(&m, n, DVec3::Z, DVec3::NEG_Z), DVec3::ZERO);
    }

    #[test]
    fn specular_is_not_gated_by_the_diffuse_cosine() {
        let m = Material {
            diffuse: Vec3::ONE,
            specular: Vec3::ONE,
            shininess: 1.0,
            ..Material::default()
        };
        // Light slightly below the horizon: d·n < 0, yet r points up-ish toward the eye.
        let d = DVec3::new(1.0, 0.0, -0.1).normalize();
        let eye = DVec3::new(-1.0, 0.0, -0.1).normalize();
        let got = brdf(&m, DVec3::Z, d, eye);
        let expected = eye.dot(DVec3::Z * (2.0 * d.z) - d);
        assert!(expected > 0.0 && (got.x - expected).abs() < 1e-15, "{got}");
    }

    #[test]
    fn spot_cone_ramps_linearly_between_the_cosines() {
        let spot = Light::Spot {
            color: Vec3::ONE,
            position: Vec3::new(0.0, 1.0, 0.0),
            direction: Vec3::NEG_Y,
            distance: 1.0,
            decay: 0.0,
            cos_inner: 0.9,
            cos_outer: 0.7,
        };
        // A point whose direction from the light has cos = 0.8 to the axis: halfway.
        let angle = 0.8f64.acos();
        let x = DVec3::new(angle.tan(), 0.0, 0.0);
        let (l, _) = incident(&spot, x);
        assert!((l.x - 0.5).abs() < 1e-6, "{l}");
    }
}
