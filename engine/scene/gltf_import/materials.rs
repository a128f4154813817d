//! Materials: glTF metallic-roughness factors → the lecture's Phong terms
//! ([`material_from_pbr`], the mapping documented in the [module docs](super)).
//!
//! Invariant: every factor is finite before it is mapped (an error otherwise); colours are
//! clamped to ≥ 0, metallic and roughness to [0, 1], the exponent to [1, 10000].

use glam::Vec3;

use super::accessors::Asset;
use crate::scene::{Material, SceneError};

/// The material mapping documented at the top of the [`gltf_import`](super) module.
pub fn material_from_pbr(base: Vec3, metallic: f32, roughness: f32, emission: Vec3) -> Material {
    let metallic = metallic.clamp(0.0, 1.0);
    let alpha = roughness.clamp(0.0, 1.0).powi(2);
    let gamma = if alpha > 0.0 {
        ((2.0 / (alpha * alpha) - 2.0) / 4.0).max(1.0)
    } else {
        f32::INFINITY
    };
    Material {
        diffuse: base * (1.0 - metallic),
        specular: Vec3::splat(0.04).lerp(base, metallic),
        shininess: gamma.min(10000.0),
        emission,
        ambient: None,
    }
}

/// glTF material `index` (or the default material) mapped per the module docs.
pub(super) fn material(asset: &Asset, index: Option<usize>) -> Result<Material, SceneError> {
    let Some(i) = index else {
        return Ok(material_from_pbr(Vec3::ONE, 1.0, 1.0, Vec3::ZERO));
    };
    let field = format!("materials[{i}]");
    let m = asset
        .root
        .materials
        .get(i)
        .ok_or_else(|| asset.err(&field, "material does not exist"))?;
    let pbr = &m.pbr_metallic_roughness;
    let [r, g, b, _] = pbr.base_color_factor.0;
    let strength = m
        .extensions
        .as_ref()
        .and_then(|e| e.emissive_strength.as_ref())
        .map_or(1.0, |s| s.emissive_strength.0);
    let base = Vec3::new(r, g, b);
    let emission = Vec3::from_array(m.emissive_factor.0) * strength;
    let (metallic, roughness) = (pbr.metallic_factor.0, pbr.roughness_factor.0);
    if !(base.is_finite() && emission.is_finite() && metallic.is_finite() && roughness.is_finite())
    {
        return Err(asset.err(field, "material factors must be finite"));
    }
    Ok(material_from_pbr(
        base.max(Vec3::ZERO),
        metallic,
        roughness,
        emission.max(Vec3::ZERO),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pbr_mapping_matches_the_documented_formulas() {
        let m = material_from_pbr(Vec3::new(1.0, 0.5, 0.0), 0.5, 0.5, Vec3::ZERO);
        assert!(m.diffuse.abs_diff_eq(Vec3::new(0.5, 0.25, 0.0), 1e-6));
        assert!(m.specular.abs_diff_eq(Vec3::new(0.52, 0.27, 0.02), 1e-6));
        // α = 0.25, 2/α² − 2 = 30, /4 = 7.5.
        assert!((m.shininess - 7.5).abs() < 1e-4);
        assert_eq!(
            material_from_pbr(Vec3::ONE, 0.0, 0.0, Vec3::ZERO).shininess,
            10000.0
        );
        assert_eq!(
            material_from_pbr(Vec3::ONE, 0.0, 1.0, Vec3::ZERO).shininess,
            1.0
        );
    }
}
