//! `KHR_lights_punctual` lights → the engine's [`Light`]s, placed by their node's world
//! transform (glTF lights shine down their node's local −Z).
//!
//! Invariants: a light made here has a finite colour ≥ 0 and a unit axis; a spot's cone
//! angles satisfy `0 ≤ inner < outer ≤ π/2`.

use std::f32::consts::{FRAC_PI_4, PI};

use glam::{Mat4, Vec3};
use gltf::json::extensions::scene::khr_lights_punctual as khr_lights;
use gltf::json::validation::Checked;

use super::accessors::Asset;
use crate::scene::{Light, SceneError};

/// `extensions.KHR_lights_punctual.lights[index]`, placed by its node's `world` transform.
pub(super) fn light(asset: &Asset, index: usize, world: Mat4) -> Result<Light, SceneError> {
    let field = format!("extensions.KHR_lights_punctual.lights[{index}]");
    let light = asset
        .root
        .extensions
        .as_ref()
        .and_then(|e| e.khr_lights_punctual.as_ref())
        .and_then(|k| k.lights.get(index))
        .ok_or_else(|| asset.err(&field, "light does not exist"))?;
    let color = Vec3::from_array(light.color) * light.intensity / PI;
    if !color.is_finite() || color.min_element() < 0.0 {
        return Err(asset.err(
            &field,
            format!("color·intensity must be finite and >= 0 (got {color})"),
        ));
    }
    let position = world.transform_point3(Vec3::ZERO);
    let axis = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
    if axis == Vec3::ZERO {
        return Err(asset.err(&field, "the light's node transform is degenerate"));
    }
    if light.range.is_some() {
        log::warn!(
            "{}: {field}.range is ignored (lights fall off as inverse square)",
            asset.file.display()
        );
    }
    let Checked::Valid(kind) = &light.type_ else {
        return Err(asset.err(format!("{field}.type"), "invalid light type"));
    };
    Ok(match kind {
        khr_lights::Type::Directional => Light::Directional {
            color,
            direction: -axis,
        },
        khr_lights::Type::Point => Light::Point {
            color,
            position,
            distance: 1.0,
            decay: 2.0,
        },
        khr_lights::Type::Spot => {
            let (inner, outer) = light.spot.as_ref().map_or((0.0, FRAC_PI_4), |s| {
                (s.inner_cone_angle, s.outer_cone_angle)
            });
            if !(inner >= 0.0 && inner < outer && outer <= PI / 2.0) {
                return Err(asset.err(
                    format!("{field}.spot"),
                    format!(
                        "need 0 <= innerConeAngle < outerConeAngle <= pi/2 (got {inner}, {outer})"
                    ),
                ));
            }
            Light::Spot {
                color,
                position,
                direction: axis,
                distance: 1.0,
                decay: 2.0,
                cos_inner: inner.cos(),
                cos_outer: outer.cos(),
            }
        }
    })
}
