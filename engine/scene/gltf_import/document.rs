//! The glTF JSON document: parsed by `gltf-json` into a [`Root`] after relaxing what it is
//! stricter about than the spec, then checked for `asset.version`, `asset.minVersion` and
//! `extensionsRequired`.
//!
//! Invariants: a [`Root`] returned here has a 2.x version and requires no extension outside
//! [`SUPPORTED_REQUIRED_EXTENSIONS`]; nothing else in it is trusted yet (every index and
//! offset is checked where it is used, by the other modules of the importer).

use std::path::Path;

use gltf::json::Root;

use crate::scene::SceneError;

/// Extensions this importer can honour when a file lists them in `extensionsRequired`
/// (texture extensions included: textures are never sampled).
const SUPPORTED_REQUIRED_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_mesh_quantization",
    "KHR_texture_transform",
    "KHR_texture_basisu",
    "EXT_texture_webp",
];

/// Parses the JSON with `gltf-json` and checks the asset version and required extensions.
///
/// `gltf-json`'s own validation pass is deliberately not run: it rejects valid files (it
/// requires `bufferView` on every accessor and `min`/`max` on every `POSITION`) and panics
/// on some invalid ones (an out-of-range `POSITION` accessor index). Instead every index
/// and offset is checked where it is used.
pub(super) fn parse_json(file: &Path, json: &[u8]) -> Result<Root, SceneError> {
    let mut value: serde_json::Value = serde_json::from_slice(json).map_err(|e| {
        SceneError::file_level(file, format!("invalid JSON: {e}")).at(e.line(), e.column())
    })?;
    relax_json(&mut value, None);
    let root: Root = serde_path_to_error::deserialize(value).map_err(|e| {
        let field = match e.path().to_string() {
            p if p == "." => String::new(),
            p => p,
        };
        SceneError::new(file, field, format!("invalid glTF: {}", e.inner()))
    })?;
    let version = &root.asset.version;
    let major = |v: &str| v.split('.').next().map(str::to_owned);
    if major(version).as_deref() != Some("2") {
        return Err(SceneError::new(
            file,
            "asset.version",
            format!("unsupported glTF version \"{version}\" (expected 2.x)"),
        ));
    }
    if let Some(min) = &root.asset.min_version {
        check_min_version(file, min, version)?;
    }
    if let Some((i, ext)) = root
        .extensions_required
        .iter()
        .enumerate()
        .find(|(_, e)| !SUPPORTED_REQUIRED_EXTENSIONS.contains(&e.as_str()))
    {
        return Err(SceneError::new(
            file,
            format!("extensionsRequired[{i}]"),
            format!("required extension \"{ext}\" is not supported"),
        ));
    }
    Ok(root)
}

/// `<major>.<minor>` as numbers.
fn parse_version(v: &str) -> Option<(u32, u32)> {
    let (major, minor) = v.split_once('.')?;
    Some((major.parse().ok()?, minor.parse().ok()?))
}

/// Checks `asset.minVersion` against `asset.version`: it must be `2.x` and not greater than
/// the version (the spec's rule). A 2.x minor version above 2.0 is accepted, as an unknown
/// minor `version` is: minor versions of glTF 2 add only optional properties, and this
/// importer checks every property it reads (so such an asset loads, as the validator
/// reports it valid).
fn check_min_version(file: &Path, min: &str, version: &str) -> Result<(), SceneError> {
    let err = |reason: String| Err(SceneError::new(file, "asset.minVersion", reason));
    let Some(m) = parse_version(min) else {
        return err(format!("\"{min}\" is not a <major>.<minor> version"));
    };
    if m.0 != 2 {
        return err(format!(
            "unsupported glTF minVersion \"{min}\" (expected 2.x)"
        ));
    }
    if parse_version(version).is_some_and(|v| m > v) {
        return err(format!(
            "minVersion \"{min}\" is greater than asset.version \"{version}\""
        ));
    }
    Ok(())
}

/// Rewrites what `gltf-json` is stricter about than the glTF spec, in parts this importer
/// does not use: every `extras` and the `animations` are removed, as are the `extensions`
/// of a `KHR_lights_punctual` light; a scene without `nodes` gets `"nodes": []` (optional
/// in the spec); integral floats such as `1.0` become integers (the spec's JSON number
/// model; float fields accept integers). `parent` is the key holding `v`.
fn relax_json(v: &mut serde_json::Value, parent: Option<&str>) {
    use serde_json::Value;
    match v {
        Value::Object(map) => {
            map.remove("extras");
            match parent {
                None => {
                    map.remove("animations");
                }
                Some("lights") => {
                    map.remove("extensions");
                }
                Some("scenes") => {
                    map.entry("nodes")
                        .or_insert_with(|| Value::Array(Vec::new()));
                }
                _ => {}
            }
            for (key, child) in map.iter_mut() {
                relax_json(child, Some(key));
            }
        }
        // Array elements keep the array's key as their parent (`scenes[i]`, `lights[i]`).
        Value::Array(items) => items.iter_mut().for_each(|c| relax_json(c, parent)),
        Value::Number(n) => {
            if let Some(f) = n
                .as_f64()
                .filter(|f| n.is_f64() && f.fract() == 0.0 && f.abs() < 9.0e15)
            {
                *n = if f >= 0.0 {
                    serde_json::Number::from(f as u64)
                } else {
                    serde_json::Number::from(f as i64)
                };
            }
        }
        _ => {}
    }
}
