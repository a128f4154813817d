//! Placement: the object transform `T · R · S` of a scene-file object, and a glTF file's
//! objects, lights and camera moved by it. Pure math on loaded data.
#![forbid(unsafe_code)]

use glam::{Mat4, Vec3};

use super::gltf_import::GltfScene;
use super::{Camera, Light, Material, Object};

/// Model-to-world `T · R · S`, with `rotation_degrees` as XYZ Euler angles in degrees:
/// `R = Rz · Ry · Rx` (the X rotation is applied first).
pub(super) fn object_transform(translation: Vec3, rotation_degrees: Vec3, scale: Vec3) -> Mat4 {
    let r = Mat4::from_rotation_z(rotation_degrees.z.to_radians())
        * Mat4::from_rotation_y(rotation_degrees.y.to_radians())
        * Mat4::from_rotation_x(rotation_degrees.x.to_radians());
    Mat4::from_translation(translation) * r * Mat4::from_scale(scale)
}

/// A glTF file's content placed by one scene-file object.
pub(super) struct PlacedGltf {
    /// Its objects, each pre-multiplied by the object transform.
    pub(super) objects: Vec<Object>,
    /// Its lights, moved by the object transform.
    pub(super) lights: Vec<Light>,
    /// Its first camera, moved by the object transform.
    pub(super) camera: Option<Camera>,
}

/// Places `gltf` by the object transform `t`: objects named `NAME/OBJECT` when the scene
/// object has a `name`, `material` (when given) replacing every glTF material, `two_sided`
/// (when given) replacing every `doubleSided`.
pub(super) fn place_gltf(
    gltf: &GltfScene,
    name: Option<&str>,
    t: Mat4,
    material: Option<Material>,
    two_sided: Option<bool>,
) -> PlacedGltf {
    PlacedGltf {
        objects: gltf
            .objects
            .iter()
            .map(|g| Object {
                name: match name {
                    Some(n) => format!("{n}/{}", g.name),
                    None => g.name.clone(),
                },
                mesh: g.mesh.clone(),
                transform: t * g.transform,
                material: material.unwrap_or(g.material),
                two_sided: two_sided.unwrap_or(g.two_sided),
            })
            .collect(),
        lights: gltf.lights.iter().map(|l| transform_light(*l, t)).collect(),
        camera: gltf.camera.map(|c| transform_camera(c, t)),
    }
}

/// A glTF light moved by the object transform `t`: positions by `t`, directions by its linear
/// part (renormalized). Reference distances are not scaled.
fn transform_light(l: Light, t: Mat4) -> Light {
    let dir = |d: Vec3| t.transform_vector3(d).normalize_or(d);
    match l {
        Light::Directional { color, direction } => Light::Directional {
            color,
            direction: dir(direction),
        },
        Light::Point {
            color,
            position,
            distance,
            decay,
        } => Light::Point {
            color,
            position: t.transform_point3(position),
            distance,
            decay,
        },
        Light::Spot {
            color,
            position,
            direction,
            distance,
            decay,
            cos_inner,
            cos_outer,
        } => Light::Spot {
            color,
            position: t.transform_point3(position),
            direction: dir(direction),
            distance,
            decay,
            cos_inner,
            cos_outer,
        },
    }
}

/// A glTF camera moved by the object transform `t` (projection unchanged).
fn transform_camera(c: Camera, t: Mat4) -> Camera {
    let forward = t.transform_vector3(c.target - c.position);
    let position = t.transform_point3(c.position);
    Camera {
        position,
        target: position + forward.normalize_or(c.forward()),
        up: t.transform_vector3(c.up).normalize_or(c.up),
        ..c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_order_applies_x_first() {
        // Rx(90°) takes +Y to +Z, then Ry(90°) takes +Z to +X.
        let m = object_transform(Vec3::ZERO, Vec3::new(90.0, 90.0, 0.0), Vec3::ONE);
        assert!(m.transform_vector3(Vec3::Y).abs_diff_eq(Vec3::X, 1e-6));
    }
}
