//! glTF 2.0 import (`.gltf`, embedded data URIs, `.glb`) → objects, lights and a camera.
//!
//! What is read:
//! - The default scene (else scene 0, else every root node), with node transforms (`matrix`
//!   or `T·R·S`). A node that is its own ancestor is an error, not a stack overflow; the
//!   traversal is iterative.
//! - Triangle primitives (`TRIANGLES`; strips and fans are converted to lists); points and
//!   lines are skipped with a `log::warn`. Indexed and non-indexed, sparse accessors included.
//!   Each primitive becomes one [`Object`](super::Object). Missing normals → flat normals
//!   ([`Mesh::with_flat_normals`](super::Mesh::with_flat_normals)). Normals that are present but zero-length or non-finite
//!   are **replaced** by flat normals for that primitive, with a warning; other normals are
//!   renormalized. Out-of-range indices, non-finite positions, accessors that run past their
//!   buffer view and missing buffers are errors naming the file and the field
//!   (`meshes[0].primitives[0].attributes.POSITION`).
//! - Textures, skins, morph targets and animations are ignored (textures are not sampled).
//!
//! Material mapping (metallic-roughness → the lecture's Phong terms), with `base` =
//! `baseColorFactor.rgb`, `metallic`, `roughness` the factors (clamped to [0, 1]):
//! ```text
//! m_D = base · (1 − metallic)
//! m_S = lerp(0.04, base, metallic)            (0.04 = the dielectric F0)
//! α   = roughness²
//! γ   = clamp( max(1, (2/α² − 2) / 4), ≤ 10000 )
//! m_E = emissiveFactor · KHR_materials_emissive_strength.emissiveStrength
//! m_A = m_D (the default)
//! ```
//! `2/α² − 2` is the Blinn-Phong exponent equivalent to a Beckmann lobe of roughness α; the
//! division by 4 converts a half-vector (Blinn) exponent to a reflection-vector (Phong) one.
//! A primitive without a material gets the glTF default material (base 1, metallic 1,
//! roughness 1 → m_D = 0, m_S = 1, γ = 1).
//!
//! `KHR_lights_punctual` (glTF lights shine down their node's local −Z):
//! - directional (intensity in lux): `l = color · intensity / π`, direction toward the light =
//!   the node's +Z in world space;
//! - point and spot (intensity in candela): `l = color · intensity / π`, reference distance
//!   `g = 1` m and decay `β = 2` (glTF's inverse-square law); `range` is ignored with a
//!   warning; spot `innerConeAngle`/`outerConeAngle` (radians, defaults 0 and π/4) →
//!   `cos_inner`/`cos_outer`; the spot axis is the node's −Z.
//!
//! Cameras: perspective `yfov`, `znear`, `zfar` (absent → `1000 · znear`); orthographic
//! `ymag` → `half_height`. Placed by the node's world transform: it looks down local −Z with
//! local +Y up. The first camera met in traversal order is returned.
//!
//! Robustness: the JSON is parsed by `gltf-json` (its validation pass is not used: it
//! rejects valid files and can panic); everything after that (GLB container, buffers,
//! accessors, indices, every cross-reference) is read by this importer with every offset and
//! index checked, so malformed input gives a [`SceneError`]. As a last resort,
//! [`load_gltf`] also catches a panic from the `gltf` crate (`catch_unwind`) and turns it
//! into an error naming the file.
//!
//! Map: [`load_gltf`] (here) reads the file and runs the stages in order; each module uses
//! only modules listed after it.
//! - `container.rs`: GLB → its JSON chunk and BIN chunk (other input is JSON text).
//! - `document.rs`: the JSON → `gltf-json`'s `Root`, relaxed where `gltf-json` is stricter
//!   than the spec; version and required extensions checked.
//! - `buffers.rs`: every buffer's bytes (BIN chunk, data URI, external file), or its error.
//! - `nodes.rs`: the node walk → [`GltfScene`], with `hierarchy.rs` (the forest check),
//!   `primitives.rs` (primitive → [`Mesh`](super::Mesh)), `materials.rs`
//!   ([`material_from_pbr`]), `lights.rs` and `cameras.rs`.
//! - `accessors.rs`: `Asset`, the document with its buffers, reading accessors.
//!
//! Invariants: malformed input never reaches the caller as a panic (every offset and index is
//! checked where it is used; `catch_unwind` is the last resort); accessor reads and node
//! visits are capped against hostile sizes; every error is a [`SceneError`] naming the file
//! and, where there is one, the glTF field (`meshes[0].primitives[0].indices`).
#![forbid(unsafe_code)]

mod accessors;
mod buffers;
mod cameras;
mod container;
mod document;
mod hierarchy;
mod lights;
mod materials;
mod nodes;
mod primitives;

use std::path::Path;

use accessors::Asset;
use nodes::Importer;

pub use materials::material_from_pbr;
pub use nodes::GltfScene;

use crate::scene::SceneError;

/// Loads `path` (`.gltf` with external or data-URI buffers, or `.glb`).
pub fn load_gltf(path: &Path) -> Result<GltfScene, SceneError> {
    std::panic::catch_unwind(|| load_unguarded(path)).unwrap_or_else(|_| {
        Err(SceneError::file_level(
            path,
            "internal error: the glTF library panicked on this input (please report it)",
        ))
    })
}

/// [`load_gltf`] without the panic guard.
fn load_unguarded(path: &Path) -> Result<GltfScene, SceneError> {
    let bytes = std::fs::read(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => SceneError::file_level(path, "file not found"),
        _ => SceneError::file_level(path, format!("cannot read: {e}")),
    })?;
    let (json, bin) = container::split_container(path, &bytes)?;
    let root = document::parse_json(path, json)?;
    let base_dir = path.parent().unwrap_or(Path::new(""));
    let glb = bytes.starts_with(container::GLB_MAGIC);
    let buffers = buffers::load_buffers(path, base_dir, &root, bin, glb);
    let asset = Asset {
        file: path,
        root,
        buffers,
    };
    Importer::new(&asset).run()
}
