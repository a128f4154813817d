//! The built-in default scene, described with the builder (so it is checked as a scene file
//! is) and resolved; `samples/scenes/default.toml` describes the same scene.
#![forbid(unsafe_code)]

use super::builder::{CameraDesc, LightDesc, MaterialDesc, ObjectDesc, SceneBuilder};
use super::{AmbientDesc, Scene};

/// The built-in scene: three spheres (matte red, glossy blue with a visible Phong highlight,
/// slightly emissive gold) on a 12 m × 12 m plane, lit by a directional light from the
/// upper left front and a point light, with a hemispheric sky/ground ambient; 1280×720.
/// `samples/scenes/default.toml` describes the same scene.
pub fn default_scene() -> Scene {
    let ball = |name: &str, x: f32, material: MaterialDesc| {
        ObjectDesc::sphere()
            .name(name)
            .translation([x, 1.0, 0.0])
            .material(material)
    };
    SceneBuilder::new()
        .named("<default scene>")
        .size(1280, 720)
        .camera(CameraDesc::perspective(
            [0.0, 2.5, 7.5],
            [0.0, 0.8, 0.0],
            40.0,
        ))
        .object(
            ObjectDesc::plane()
                .name("floor")
                .scale(6.0)
                .material(MaterialDesc::new().diffuse([0.55, 0.55, 0.5])),
        )
        .object(ball(
            "matte_red",
            -2.2,
            MaterialDesc::new()
                .diffuse([0.8, 0.15, 0.1])
                .specular([0.05; 3])
                .shininess(8.0),
        ))
        .object(ball(
            "glossy_blue",
            0.0,
            MaterialDesc::new()
                .diffuse([0.1, 0.25, 0.8])
                .specular([0.8; 3])
                .shininess(64.0),
        ))
        .object(ball(
            "emissive_gold",
            2.2,
            MaterialDesc::new()
                .diffuse([0.7, 0.55, 0.2])
                .specular([0.2; 3])
                .shininess(16.0)
                .emission([0.15, 0.08, 0.0]),
        ))
        .light(LightDesc::directional([0.9, 0.85, 0.8], [-0.5, 1.0, 0.6]))
        .light(LightDesc::point([0.5, 0.5, 0.6], [2.5, 3.0, 2.0]).distance(3.0))
        .ambient(AmbientDesc::hemispheric(
            [0.15, 0.2, 0.3],
            [0.12, 0.09, 0.06],
        ))
        .build()
        .unwrap_or_else(|e| invalid_default(&e))
}

/// The default scene failed its own checks: a bug in this file.
#[cold]
fn invalid_default(e: &super::SceneError) -> ! {
    panic!("the built-in default scene is invalid: {e}")
}
