//! glTF 2.0 import (`.gltf`, embedded data URIs, `.glb`) → objects, lights and a camera.
//!
//! What is read:
//! - The default scene (else scene 0, else every root node), with node transforms (`matrix`
//!   or `T·R·S`). A node that is its own ancestor is an error, not a stack overflow; the
//!   traversal is iterative.
//! - Triangle primitives (`TRIANGLES`; strips and fans are converted to lists); points and
//!   lines are skipped with a `log::warn`. Indexed and non-indexed, sparse accessors included.
//!   Each primitive becomes one [`Object`]. Missing normals → flat normals
//!   ([`Mesh::with_flat_normals`]). Normals that are present but zero-length or non-finite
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
//! accessors, indices, every cross-reference) is read by this module with every offset and
//! index checked, so malformed input gives a [`SceneError`]. As a last resort,
//! [`load_gltf`] also catches a panic from the `gltf` crate (`catch_unwind`) and turns it
//! into an error naming the file.
#![forbid(unsafe_code)]

use std::collections::HashMap;
use std::f32::consts::{FRAC_PI_4, PI};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Mat4, Quat, Vec3};
use gltf::json::accessor::{ComponentType, GenericComponentType, IndexComponentType, Type};
use gltf::json::extensions::scene::khr_lights_punctual as khr_lights;
use gltf::json::mesh::{Mode, Semantic};
use gltf::json::validation::Checked;
use gltf::json::Root;

use super::error::SceneError;
use super::{Camera, Light, Material, Mesh, Object, Projection};

/// What a glTF file contributes to a scene. Transforms and positions are in the glTF's
/// world space (its scene root), metres.
#[derive(Clone, Debug)]
pub struct GltfScene {
    /// One object per triangle primitive of every mesh node.
    pub objects: Vec<Object>,
    /// `KHR_lights_punctual` lights, placed by their nodes.
    pub lights: Vec<Light>,
    /// The first camera in traversal order, if any.
    pub camera: Option<Camera>,
}

/// Loads `path` (`.gltf` with external or data-URI buffers, or `.glb`).
pub fn load_gltf(path: &Path) -> Result<GltfScene, SceneError> {
    std::panic::catch_unwind(|| load_unguarded(path)).unwrap_or_else(|_| {
        Err(SceneError::file_level(
            path,
            "internal error: the glTF library panicked on this input (please report it)",
        ))
    })
}

/// The material mapping documented at the top of this module.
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

/// Largest number of accessor components read (guards allocations on hostile input).
const MAX_COMPONENTS: usize = 1 << 25;
/// Largest number of node instances visited (guards DAGs that explode combinatorially).
const MAX_NODE_VISITS: usize = 1 << 20;

fn load_unguarded(path: &Path) -> Result<GltfScene, SceneError> {
    let bytes = std::fs::read(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => SceneError::file_level(path, "file not found"),
        _ => SceneError::file_level(path, format!("cannot read: {e}")),
    })?;
    let (json, bin) = split_container(path, &bytes)?;
    let root = parse_json(path, json)?;
    let base_dir = path.parent().unwrap_or(Path::new(""));
    let glb = bytes.starts_with(GLB_MAGIC);
    let buffers = load_buffers(path, base_dir, &root, bin, glb);
    let asset = Asset {
        file: path,
        root,
        buffers,
    };
    Importer::new(&asset).run()
}

// ---------------------------------------------------------------------------------------------
// Container, JSON and buffers.

const GLB_MAGIC: &[u8; 4] = b"glTF";
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

/// Splits a GLB into its JSON and BIN chunks; any other input is taken as JSON text.
fn split_container<'a>(
    file: &Path,
    bytes: &'a [u8],
) -> Result<(&'a [u8], Option<&'a [u8]>), SceneError> {
    if !bytes.starts_with(GLB_MAGIC) {
        return Ok((bytes, None));
    }
    let glb_err = |reason: String| SceneError::file_level(file, format!("GLB: {reason}"));
    let word = |at: usize| -> Option<u32> {
        let b = bytes.get(at..at.checked_add(4)?)?;
        Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let (Some(version), Some(length)) = (word(4), word(8)) else {
        return Err(glb_err("truncated header".into()));
    };
    if version != 2 {
        return Err(glb_err(format!(
            "unsupported version {version} (expected 2)"
        )));
    }
    let length = length as usize;
    if length < 12 || length > bytes.len() {
        return Err(glb_err(format!(
            "header length {length} does not match the file size {}",
            bytes.len()
        )));
    }
    let mut at = 12;
    let mut json = None;
    let mut bin = None;
    while at < length {
        let (Some(chunk_len), Some(kind)) = (word(at), word(at + 4)) else {
            return Err(glb_err(format!("truncated chunk header at byte {at}")));
        };
        let start = at + 8;
        let end = start
            .checked_add(chunk_len as usize)
            .filter(|&e| e <= length)
            .ok_or_else(|| glb_err(format!("chunk at byte {at} runs past the end")))?;
        let data = &bytes[start..end];
        match kind {
            CHUNK_JSON if json.is_none() => json = Some(data),
            CHUNK_BIN if json.is_some() && bin.is_none() => bin = Some(data),
            _ => log::warn!(
                "{}: GLB: skipping chunk {kind:#x} at byte {at}",
                file.display()
            ),
        }
        at = end;
    }
    let json = json.ok_or_else(|| glb_err("no JSON chunk first".into()))?;
    Ok((json, bin))
}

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
fn parse_json(file: &Path, json: &[u8]) -> Result<Root, SceneError> {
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

/// Loads every buffer: the GLB BIN chunk, a data URI, or a file relative to the glTF.
/// A buffer that cannot be loaded (no uri in a `.gltf`, a missing file, …) is kept as its
/// error, reported only when something the scene draws reads it: a file may declare buffers
/// it never uses.
fn load_buffers(
    file: &Path,
    base_dir: &Path,
    root: &Root,
    bin: Option<&[u8]>,
    glb: bool,
) -> Vec<Result<Vec<u8>, SceneError>> {
    let mut bin = bin;
    root.buffers
        .iter()
        .enumerate()
        .map(|(i, buffer)| {
            let field = format!("buffers[{i}]");
            let data = match &buffer.uri {
                None => bin.take().map(<[u8]>::to_vec).ok_or_else(|| {
                    let why = if !glb {
                        "has no uri, so its data is missing (in a .gltf every buffer that \
                         is used needs a file or data: URI; only a .glb's first buffer may \
                         omit it)"
                    } else {
                        "has no uri and there is no GLB BIN chunk left for it (only the \
                         first buffer of a .glb may omit its uri)"
                    };
                    SceneError::new(file, &field, why)
                })?,
                Some(uri) if uri.starts_with("data:") => decode_data_uri(uri)
                    .map_err(|r| SceneError::new(file, format!("{field}.uri"), r))?,
                Some(uri) => read_external(file, base_dir, uri, &field)?,
            };
            let need = buffer.byte_length.0;
            if (data.len() as u64) < need {
                return Err(SceneError::new(
                    file,
                    format!("{field}.byteLength"),
                    format!("buffer holds {} bytes, byteLength is {need}", data.len()),
                ));
            }
            Ok(data)
        })
        .collect()
}

/// `data:[<media type>];base64,<data>` → bytes (decoded by the `gltf` crate).
fn decode_data_uri(uri: &str) -> Result<Vec<u8>, String> {
    if !uri.contains(";base64,") {
        return Err("only base64 data URIs are supported".into());
    }
    gltf::buffer::Data::from_source(gltf::buffer::Source::Uri(uri), None)
        .map(|d| d.0)
        .map_err(|e| format!("bad data URI: {e}"))
}

/// Reads a buffer file named by a relative (or `file:`) URI.
fn read_external(
    file: &Path,
    base_dir: &Path,
    uri: &str,
    field: &str,
) -> Result<Vec<u8>, SceneError> {
    let err = |reason: String| SceneError::new(file, format!("{field}.uri"), reason);
    let rel = if let Some(rest) = uri.strip_prefix("file://") {
        rest
    } else if let Some(rest) = uri.strip_prefix("file:") {
        rest
    } else if uri.contains(':') {
        return Err(err(format!("unsupported URI scheme in \"{uri}\"")));
    } else {
        uri
    };
    let path: PathBuf = base_dir.join(percent_decode(rel));
    std::fs::read(&path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => err(format!("{}: file not found", path.display())),
        _ => err(format!("{}: cannot read: {e}", path.display())),
    })
}

/// Decodes `%XX` escapes (lossy on invalid UTF-8; malformed escapes are kept as written).
fn percent_decode(s: &str) -> String {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = bytes
            .get(i + 1..i + 3)
            .and_then(|h| std::str::from_utf8(h).ok())
            .and_then(|h| u8::from_str_radix(h, 16).ok());
        match (bytes[i], hex) {
            (b'%', Some(v)) => {
                out.push(v);
                i += 3;
            }
            (b, _) => {
                out.push(b);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

// ---------------------------------------------------------------------------------------------
// Accessors.

/// A parsed, validated document with its buffers.
struct Asset<'a> {
    file: &'a Path,
    root: Root,
    buffers: Vec<Result<Vec<u8>, SceneError>>,
}

impl Asset<'_> {
    fn err(&self, field: impl Into<String>, reason: impl Into<String>) -> SceneError {
        SceneError::new(self.file, field, reason)
    }

    /// The bytes of buffer view `index` and its stride for elements of `elem` bytes.
    fn view(&self, index: usize, elem: usize, field: &str) -> Result<(&[u8], usize), SceneError> {
        let view = self
            .root
            .buffer_views
            .get(index)
            .ok_or_else(|| self.err(field, format!("bufferViews[{index}] does not exist")))?;
        let buffer = match self.buffers.get(view.buffer.value()) {
            Some(Ok(b)) => b,
            Some(Err(e)) => {
                let mut e = e.clone();
                e.reason = format!(
                    "{} (read by {field} through bufferViews[{index}])",
                    e.reason
                );
                return Err(e);
            }
            None => {
                return Err(self.err(
                    field,
                    format!("bufferViews[{index}]: buffer does not exist"),
                ))
            }
        };
        let start = view.byte_offset.map_or(0, |o| o.0);
        let bytes = usize::try_from(start)
            .ok()
            .zip(usize::try_from(view.byte_length.0).ok())
            .and_then(|(s, l)| buffer.get(s..s.checked_add(l)?))
            .ok_or_else(|| {
                self.err(
                    field,
                    format!(
                        "bufferViews[{index}] (offset {start}, length {}) runs past its buffer \
                         ({} bytes)",
                        view.byte_length.0,
                        buffer.len()
                    ),
                )
            })?;
        let stride = view.byte_stride.map_or(elem, |s| s.0);
        if stride < elem {
            return Err(self.err(
                field,
                format!(
                    "bufferViews[{index}].byteStride {stride} is less than the element size {elem}"
                ),
            ));
        }
        Ok((bytes, stride))
    }

    /// `count` elements of `elem` bytes at `offset` with `stride`, checked against `bytes`.
    fn elements<'b>(
        &self,
        bytes: &'b [u8],
        offset: usize,
        stride: usize,
        elem: usize,
        count: usize,
        field: &str,
    ) -> Result<impl Iterator<Item = &'b [u8]>, SceneError> {
        let end = match count {
            0 => Some(offset),
            n => (n - 1)
                .checked_mul(stride)
                .and_then(|x| x.checked_add(offset)?.checked_add(elem)),
        };
        if end.is_none_or(|e| e > bytes.len()) {
            return Err(self.err(
                field,
                format!(
                    "{count} elements of {elem} bytes (offset {offset}, stride {stride}) run \
                     past the buffer view ({} bytes)",
                    bytes.len()
                ),
            ));
        }
        Ok((0..count).map(move |i| &bytes[offset + i * stride..offset + i * stride + elem]))
    }

    /// Reads accessor `index` as numbers, `multiplicity` per element (sparse applied,
    /// normalized integers mapped to [0, 1] / [−1, 1]).
    fn read(&self, index: usize, field: &str) -> Result<(usize, Vec<f64>), SceneError> {
        let acc = self
            .root
            .accessors
            .get(index)
            .ok_or_else(|| self.err(field, format!("accessors[{index}] does not exist")))?;
        let field = format!("{field} (accessors[{index}])");
        let (Checked::Valid(GenericComponentType(ct)), Checked::Valid(ty)) =
            (&acc.component_type, &acc.type_)
        else {
            return Err(self.err(field, "invalid componentType or type"));
        };
        if matches!(ty, Type::Mat2 | Type::Mat3 | Type::Mat4) {
            return Err(self.err(field, "matrix accessors are not supported here"));
        }
        let n = ty.multiplicity();
        let elem = n * ct.size();
        let count = usize::try_from(acc.count.0)
            .ok()
            .filter(|c| c.checked_mul(n).is_some_and(|t| t <= MAX_COMPONENTS))
            .ok_or_else(|| self.err(&field, format!("count {} is too large", acc.count.0)))?;
        let mut out = vec![0.0f64; count * n];
        if let Some(bv) = acc.buffer_view {
            let (bytes, stride) = self.view(bv.value(), elem, &field)?;
            let offset = usize::try_from(acc.byte_offset.map_or(0, |o| o.0)).unwrap_or(usize::MAX);
            let items = self.elements(bytes, offset, stride, elem, count, &field)?;
            for (dst, src) in out.chunks_exact_mut(n).zip(items) {
                decode(src, *ct, acc.normalized, dst);
            }
        }
        if let Some(sparse) = &acc.sparse {
            self.apply_sparse(sparse, *ct, acc.normalized, n, &mut out, &field)?;
        }
        Ok((n, out))
    }

    fn apply_sparse(
        &self,
        sparse: &gltf::json::accessor::sparse::Sparse,
        ct: ComponentType,
        normalized: bool,
        n: usize,
        out: &mut [f64],
        field: &str,
    ) -> Result<(), SceneError> {
        let field = format!("{field}.sparse");
        let count = usize::try_from(sparse.count.0).unwrap_or(usize::MAX);
        let Checked::Valid(IndexComponentType(ict)) = &sparse.indices.component_type else {
            return Err(self.err(field, "invalid indices.componentType"));
        };
        let (ib, _) = self.view(sparse.indices.buffer_view.value(), ict.size(), &field)?;
        let ioff = usize::try_from(sparse.indices.byte_offset.0).unwrap_or(usize::MAX);
        let indices = self.elements(ib, ioff, ict.size(), ict.size(), count, &field)?;
        let elem = n * ct.size();
        let (vb, _) = self.view(sparse.values.buffer_view.value(), elem, &field)?;
        let voff = usize::try_from(sparse.values.byte_offset.0).unwrap_or(usize::MAX);
        let values = self.elements(vb, voff, elem, elem, count, &field)?;
        let total = out.len() / n.max(1);
        for (ibytes, vbytes) in indices.zip(values) {
            let mut k = [0.0];
            decode(ibytes, *ict, false, &mut k);
            let k = k[0] as usize;
            let dst = out.get_mut(k * n..(k + 1) * n).ok_or_else(|| {
                self.err(&field, format!("index {k} out of range ({total} elements)"))
            })?;
            decode(vbytes, ct, normalized, dst);
        }
        Ok(())
    }

    /// A VEC3 accessor as vectors (components may be non-finite; callers check).
    fn read_vec3(&self, index: usize, field: &str) -> Result<Vec<Vec3>, SceneError> {
        let (n, values) = self.read(index, field)?;
        if n != 3 {
            return Err(self.err(field, format!("must be VEC3 (got {n} components)")));
        }
        Ok(values
            .chunks_exact(3)
            .map(|c| Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32))
            .collect())
    }

    /// A SCALAR unsigned-integer accessor as indices.
    fn read_indices(&self, index: usize, field: &str) -> Result<Vec<u32>, SceneError> {
        let acc = self.root.accessors.get(index);
        let integer = acc.is_some_and(|a| {
            matches!(
                a.component_type,
                Checked::Valid(GenericComponentType(
                    ComponentType::U8 | ComponentType::U16 | ComponentType::U32
                ))
            )
        });
        if !integer {
            return Err(self.err(field, "indices must be unsigned integers"));
        }
        let (n, values) = self.read(index, field)?;
        if n != 1 {
            return Err(self.err(
                field,
                format!("indices must be SCALAR (got {n} components)"),
            ));
        }
        Ok(values.into_iter().map(|v| v as u32).collect())
    }
}

/// Decodes one element's components (little-endian) into `dst`.
fn decode(src: &[u8], ct: ComponentType, normalized: bool, dst: &mut [f64]) {
    let size = ct.size();
    for (d, b) in dst.iter_mut().zip(src.chunks_exact(size)) {
        *d = match ct {
            ComponentType::I8 => norm(f64::from(b[0] as i8), 127.0, normalized),
            ComponentType::U8 => norm(f64::from(b[0]), 255.0, normalized),
            ComponentType::I16 => norm(
                f64::from(i16::from_le_bytes([b[0], b[1]])),
                32767.0,
                normalized,
            ),
            ComponentType::U16 => norm(
                f64::from(u16::from_le_bytes([b[0], b[1]])),
                65535.0,
                normalized,
            ),
            ComponentType::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            ComponentType::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        };
    }
}

/// glTF's normalized-integer mapping: `max(v / max, −1)`.
fn norm(v: f64, max: f64, normalized: bool) -> f64 {
    if normalized {
        (v / max).max(-1.0)
    } else {
        v
    }
}

// ---------------------------------------------------------------------------------------------
// Meshes.

/// Converts strip and fan index sequences to a triangle list (glTF 2.0 §3.7.2.1).
fn triangle_list(mode: Mode, idx: &[u32]) -> Vec<u32> {
    let n = idx.len();
    match mode {
        Mode::Triangles => idx[..n - n % 3].to_vec(),
        Mode::TriangleStrip => (0..n.saturating_sub(2))
            .flat_map(|i| {
                if i % 2 == 0 {
                    [idx[i], idx[i + 1], idx[i + 2]]
                } else {
                    [idx[i], idx[i + 2], idx[i + 1]]
                }
            })
            .collect(),
        Mode::TriangleFan => (0..n.saturating_sub(2))
            .flat_map(|i| [idx[i + 1], idx[i + 2], idx[0]])
            .collect(),
        _ => Vec::new(),
    }
}

fn mode_name(mode: Mode) -> &'static str {
    match mode {
        Mode::Points => "POINTS",
        Mode::Lines => "LINES",
        Mode::LineLoop => "LINE_LOOP",
        Mode::LineStrip => "LINE_STRIP",
        Mode::Triangles => "TRIANGLES",
        Mode::TriangleStrip => "TRIANGLE_STRIP",
        Mode::TriangleFan => "TRIANGLE_FAN",
    }
}

/// One primitive → a triangle mesh, or `None` when it has nothing to draw (with a warning).
fn primitive_mesh(
    asset: &Asset,
    prim: &gltf::json::mesh::Primitive,
    field: &str,
) -> Result<Option<Mesh>, SceneError> {
    let warn = |what: String| log::warn!("{}: {field}: {what}", asset.file.display());
    let Checked::Valid(mode) = prim.mode else {
        return Err(asset.err(format!("{field}.mode"), "invalid primitive mode"));
    };
    if !matches!(
        mode,
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
    ) {
        warn(format!("skipped: mode {} is not rendered", mode_name(mode)));
        return Ok(None);
    }
    let Some(pos) = prim.attributes.get(&Checked::Valid(Semantic::Positions)) else {
        warn("skipped: no POSITION attribute".into());
        return Ok(None);
    };
    let pos_field = format!("{field}.attributes.POSITION");
    let positions = asset.read_vec3(pos.value(), &pos_field)?;
    if let Some((k, p)) = positions.iter().enumerate().find(|(_, p)| !p.is_finite()) {
        return Err(asset.err(pos_field, format!("vertex {k} is not finite ({p})")));
    }
    let raw = match prim.indices {
        Some(i) => asset.read_indices(i.value(), &format!("{field}.indices"))?,
        None => (0..positions.len() as u32).collect(),
    };
    if let Some((k, i)) = raw
        .iter()
        .enumerate()
        .find(|(_, &i)| i as usize >= positions.len())
    {
        return Err(asset.err(
            format!("{field}.indices"),
            format!(
                "index {i} at position {k} is out of range ({} vertices)",
                positions.len()
            ),
        ));
    }
    if mode == Mode::Triangles && raw.len() % 3 != 0 {
        warn(format!(
            "{} indices is not a multiple of 3: dropping the last {}",
            raw.len(),
            raw.len() % 3
        ));
    }
    let indices = triangle_list(mode, &raw);
    if indices.is_empty() {
        warn("skipped: no triangles".into());
        return Ok(None);
    }
    let normals = match prim.attributes.get(&Checked::Valid(Semantic::Normals)) {
        Some(n) => Some(asset.read_vec3(n.value(), &format!("{field}.attributes.NORMAL"))?),
        None => None,
    };
    Ok(Some(assemble_mesh(
        asset, field, positions, normals, indices,
    )?))
}

/// `m` with every triangle's winding reversed (vertices 1 and 2 swapped).
fn reversed_winding(m: &Mesh) -> Mesh {
    let mut m = m.clone();
    for t in m.indices.chunks_exact_mut(3) {
        t.swap(1, 2);
    }
    m
}

/// Positions, optional normals and a triangle list → a mesh; bad normals → flat normals.
fn assemble_mesh(
    asset: &Asset,
    field: &str,
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    indices: Vec<u32>,
) -> Result<Mesh, SceneError> {
    let Some(normals) = normals else {
        return Ok(Mesh::with_flat_normals(&positions, &indices));
    };
    if normals.len() != positions.len() {
        return Err(asset.err(
            format!("{field}.attributes.NORMAL"),
            format!(
                "{} normals for {} positions",
                normals.len(),
                positions.len()
            ),
        ));
    }
    let bad = normals
        .iter()
        .filter(|n| !n.is_finite() || n.length_squared() < 1e-12)
        .count();
    if bad > 0 {
        log::warn!(
            "{}: {field}.attributes.NORMAL: {bad} zero or non-finite normals; using flat normals",
            asset.file.display()
        );
        return Ok(Mesh::with_flat_normals(&positions, &indices));
    }
    Ok(Mesh {
        positions,
        normals: normals.iter().map(|n| n.normalize()).collect(),
        indices,
    })
}

// ---------------------------------------------------------------------------------------------
// Nodes, materials, lights, cameras.

struct Importer<'a> {
    asset: &'a Asset<'a>,
    meshes: HashMap<(usize, usize), Option<Arc<Mesh>>>,
    out: GltfScene,
}

impl<'a> Importer<'a> {
    fn new(asset: &'a Asset<'a>) -> Self {
        Importer {
            asset,
            meshes: HashMap::new(),
            out: GltfScene {
                objects: Vec::new(),
                lights: Vec::new(),
                camera: None,
            },
        }
    }

    /// The node hierarchy must be a forest (glTF 2.0 §3.5.3: no node is its own ancestor, none
    /// has two parents), checked over every node, reachable from a scene or not, so a cycle is
    /// an error even where the traversal would never enter it.
    fn check_hierarchy(&self) -> Result<(), SceneError> {
        let nodes = &self.asset.root.nodes;
        let label = |n: usize| match nodes[n].name.as_deref() {
            Some(name) => format!("nodes[{n}] (\"{name}\")"),
            None => format!("nodes[{n}]"),
        };
        for (p, node) in nodes.iter().enumerate() {
            for (k, c) in node.children.iter().flatten().enumerate() {
                let c = c.value();
                let field = format!("nodes[{p}].children[{k}]");
                if c >= nodes.len() {
                    return Err(self.asset.err(field, format!("nodes[{c}] does not exist")));
                }
                if c == p {
                    return Err(self.asset.err(
                        field,
                        format!(
                            "the node hierarchy has a cycle: {} is its own child",
                            label(p)
                        ),
                    ));
                }
            }
        }
        // Cycles: depth-first over the child edges from every node; 0 = unseen, 1 = on the
        // current path, 2 = done.
        let children = |n: usize| -> Vec<usize> {
            nodes[n]
                .children
                .iter()
                .flatten()
                .map(|c| c.value())
                .collect()
        };
        let mut state = vec![0u8; nodes.len()];
        for start in 0..nodes.len() {
            if state[start] != 0 {
                continue;
            }
            state[start] = 1;
            let mut stack = vec![(start, children(start), 0usize)];
            while let Some((n, kids, next)) = stack.last_mut() {
                let Some(&c) = kids.get(*next) else {
                    state[*n] = 2;
                    stack.pop();
                    continue;
                };
                let (parent, k) = (*n, *next);
                *next += 1;
                match state[c] {
                    1 => {
                        return Err(self.asset.err(
                            format!("nodes[{parent}].children[{k}]"),
                            format!(
                                "the node hierarchy has a cycle: {} is its own ancestor",
                                label(c)
                            ),
                        ))
                    }
                    0 => {
                        state[c] = 1;
                        stack.push((c, children(c), 0));
                    }
                    _ => {}
                }
            }
        }
        // No node has two parents.
        let mut parent: Vec<Option<usize>> = vec![None; nodes.len()];
        for (p, node) in nodes.iter().enumerate() {
            for (k, c) in node.children.iter().flatten().enumerate() {
                let c = c.value();
                if let Some(q) = parent[c] {
                    return Err(self.asset.err(
                        format!("nodes[{p}].children[{k}]"),
                        format!(
                            "{} is a child of both nodes[{q}] and nodes[{p}] (the node hierarchy \
                             must be a tree)",
                            label(c)
                        ),
                    ));
                }
                parent[c] = Some(p);
            }
        }
        Ok(())
    }

    fn run(mut self) -> Result<GltfScene, SceneError> {
        self.check_hierarchy()?;
        enum Step {
            Enter(usize, Mat4),
            Exit(usize),
        }
        let root = &self.asset.root;
        let mut stack: Vec<Step> = self
            .root_nodes()?
            .into_iter()
            .rev()
            .map(|n| Step::Enter(n, Mat4::IDENTITY))
            .collect();
        let mut on_path = vec![false; root.nodes.len()];
        let mut visits = 0usize;
        while let Some(step) = stack.pop() {
            let (n, parent) = match step {
                Step::Exit(n) => {
                    on_path[n] = false;
                    continue;
                }
                Step::Enter(n, parent) => (n, parent),
            };
            let field = format!("nodes[{n}]");
            let node = root
                .nodes
                .get(n)
                .ok_or_else(|| self.asset.err(&field, "node does not exist"))?;
            if on_path[n] {
                return Err(self.asset.err(
                    format!("{field}.children"),
                    format!("the node hierarchy has a cycle: nodes[{n}] is its own ancestor"),
                ));
            }
            visits += 1;
            if visits > MAX_NODE_VISITS {
                return Err(self
                    .asset
                    .err("nodes", "too many node instances (over 2^20)"));
            }
            let world = parent * self.local_transform(node, &field)?;
            self.visit(n, node, world)?;
            on_path[n] = true;
            stack.push(Step::Exit(n));
            for child in node.children.iter().flatten().rev() {
                stack.push(Step::Enter(child.value(), world));
            }
        }
        Ok(self.out)
    }

    /// The scene's root nodes: the default scene, else scene 0, else every node that is
    /// nobody's child.
    fn root_nodes(&self) -> Result<Vec<usize>, SceneError> {
        let root = &self.asset.root;
        let scene = match root.scene {
            Some(s) => Some(root.scenes.get(s.value()).ok_or_else(|| {
                self.asset
                    .err("scene", format!("scenes[{}] does not exist", s.value()))
            })?),
            None => root.scenes.first(),
        };
        if let Some(scene) = scene {
            return Ok(scene.nodes.iter().map(|n| n.value()).collect());
        }
        let mut is_child = vec![false; root.nodes.len()];
        for c in root.nodes.iter().flat_map(|n| n.children.iter().flatten()) {
            if let Some(flag) = is_child.get_mut(c.value()) {
                *flag = true;
            }
        }
        Ok((0..root.nodes.len()).filter(|&i| !is_child[i]).collect())
    }

    fn local_transform(
        &self,
        node: &gltf::json::scene::Node,
        field: &str,
    ) -> Result<Mat4, SceneError> {
        let m = if let Some(m) = node.matrix {
            Mat4::from_cols_array(&m)
        } else {
            let t = Vec3::from_array(node.translation.unwrap_or([0.0; 3]));
            let s = Vec3::from_array(node.scale.unwrap_or([1.0; 3]));
            let q = node
                .rotation
                .map_or(Quat::IDENTITY, |r| Quat::from_array(r.0));
            if !q.is_finite() || q.length_squared() == 0.0 {
                return Err(self.asset.err(
                    format!("{field}.rotation"),
                    format!("invalid quaternion {q}"),
                ));
            }
            Mat4::from_scale_rotation_translation(s, q.normalize(), t)
        };
        if !m.is_finite() {
            return Err(self.asset.err(field, "transform is not finite"));
        }
        Ok(m)
    }

    fn visit(
        &mut self,
        n: usize,
        node: &gltf::json::scene::Node,
        world: Mat4,
    ) -> Result<(), SceneError> {
        let root = &self.asset.root;
        if let Some(mi) = node.mesh {
            let mi = mi.value();
            let mesh = root.meshes.get(mi).ok_or_else(|| {
                self.asset.err(
                    format!("nodes[{n}].mesh"),
                    format!("meshes[{mi}] does not exist"),
                )
            })?;
            let node_name = node.name.clone().unwrap_or_else(|| format!("nodes[{n}]"));
            let mesh_name = mesh.name.clone().unwrap_or_else(|| format!("meshes[{mi}]"));
            for (pj, prim) in mesh.primitives.iter().enumerate() {
                let Some(m) = self.mesh(mi, pj, prim)? else {
                    continue;
                };
                // glTF: a negative determinant makes the front faces clockwise; the engine's
                // are counter-clockwise, so a mirrored node draws its triangles reversed.
                let m = if world.determinant() < 0.0 {
                    Arc::new(reversed_winding(&m))
                } else {
                    m
                };
                let material_index = prim.material.map(|i| i.value());
                let material = self.material(material_index)?;
                // glTF: a primitive without a material uses the default one, single-sided.
                let two_sided = material_index
                    .and_then(|i| root.materials.get(i))
                    .is_some_and(|m| m.double_sided);
                self.out.objects.push(Object {
                    name: format!("{node_name}/{mesh_name}/{pj}"),
                    mesh: m,
                    transform: world,
                    material,
                    two_sided,
                });
            }
        }
        if let Some(ci) = node.camera {
            if self.out.camera.is_none() {
                self.out.camera = Some(self.camera(ci.value(), n, world)?);
            }
        }
        let light = node
            .extensions
            .as_ref()
            .and_then(|e| e.khr_lights_punctual.as_ref())
            .map(|l| l.light.value());
        if let Some(li) = light {
            let l = self.light(li, world)?;
            self.out.lights.push(l);
        }
        Ok(())
    }

    /// Primitive `pj` of mesh `mi`, converted once and shared between the nodes using it.
    fn mesh(
        &mut self,
        mi: usize,
        pj: usize,
        prim: &gltf::json::mesh::Primitive,
    ) -> Result<Option<Arc<Mesh>>, SceneError> {
        if let Some(m) = self.meshes.get(&(mi, pj)) {
            return Ok(m.clone());
        }
        let field = format!("meshes[{mi}].primitives[{pj}]");
        let m = primitive_mesh(self.asset, prim, &field)?.map(Arc::new);
        self.meshes.insert((mi, pj), m.clone());
        Ok(m)
    }

    /// glTF material `index` (or the default material) mapped per the module docs.
    fn material(&self, index: Option<usize>) -> Result<Material, SceneError> {
        let Some(i) = index else {
            return Ok(material_from_pbr(Vec3::ONE, 1.0, 1.0, Vec3::ZERO));
        };
        let field = format!("materials[{i}]");
        let m = self
            .asset
            .root
            .materials
            .get(i)
            .ok_or_else(|| self.asset.err(&field, "material does not exist"))?;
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
        if !(base.is_finite()
            && emission.is_finite()
            && metallic.is_finite()
            && roughness.is_finite())
        {
            return Err(self.asset.err(field, "material factors must be finite"));
        }
        Ok(material_from_pbr(
            base.max(Vec3::ZERO),
            metallic,
            roughness,
            emission.max(Vec3::ZERO),
        ))
    }

    fn light(&self, index: usize, world: Mat4) -> Result<Light, SceneError> {
        let field = format!("extensions.KHR_lights_punctual.lights[{index}]");
        let light = self
            .asset
            .root
            .extensions
            .as_ref()
            .and_then(|e| e.khr_lights_punctual.as_ref())
            .and_then(|k| k.lights.get(index))
            .ok_or_else(|| self.asset.err(&field, "light does not exist"))?;
        let color = Vec3::from_array(light.color) * light.intensity / PI;
        if !color.is_finite() || color.min_element() < 0.0 {
            return Err(self.asset.err(
                &field,
                format!("color·intensity must be finite and >= 0 (got {color})"),
            ));
        }
        let position = world.transform_point3(Vec3::ZERO);
        let axis = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
        if axis == Vec3::ZERO {
            return Err(self
                .asset
                .err(&field, "the light's node transform is degenerate"));
        }
        if light.range.is_some() {
            log::warn!(
                "{}: {field}.range is ignored (lights fall off as inverse square)",
                self.asset.file.display()
            );
        }
        let Checked::Valid(kind) = &light.type_ else {
            return Err(self
                .asset
                .err(format!("{field}.type"), "invalid light type"));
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
                    return Err(self.asset.err(
                        format!("{field}.spot"),
                        format!("need 0 <= innerConeAngle < outerConeAngle <= pi/2 (got {inner}, {outer})"),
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

    fn camera(&self, index: usize, node: usize, world: Mat4) -> Result<Camera, SceneError> {
        let field = format!("cameras[{index}]");
        let err = |f: &str, r: String| self.asset.err(format!("{field}{f}"), r);
        let cam = self
            .asset
            .root
            .cameras
            .get(index)
            .ok_or_else(|| err("", "camera does not exist".into()))?;
        let (projection, near, far) = match (&cam.type_, &cam.perspective, &cam.orthographic) {
            (Checked::Valid(gltf::json::camera::Type::Perspective), Some(p), _) => {
                if !(p.yfov > 0.0 && p.yfov < PI) {
                    return Err(err(
                        ".perspective.yfov",
                        format!("must be in (0, pi) (got {})", p.yfov),
                    ));
                }
                let far = p.zfar.unwrap_or(1000.0 * p.znear);
                (Projection::Perspective { fov_y: p.yfov }, p.znear, far)
            }
            (Checked::Valid(gltf::json::camera::Type::Orthographic), _, Some(o)) => {
                if !(o.ymag.is_finite() && o.ymag != 0.0) {
                    return Err(err(
                        ".orthographic.ymag",
                        format!("must be finite and nonzero (got {})", o.ymag),
                    ));
                }
                (
                    Projection::Orthographic {
                        half_height: o.ymag.abs(),
                    },
                    o.znear,
                    o.zfar,
                )
            }
            _ => {
                return Err(err(
                    "",
                    "type and projection parameters are missing or invalid".into(),
                ))
            }
        };
        let min_near = if matches!(projection, Projection::Perspective { .. }) {
            f32::MIN_POSITIVE
        } else {
            0.0
        };
        if !(near.is_finite() && near >= min_near && far.is_finite() && far > near) {
            return Err(err(
                "",
                format!("need 0 < znear < zfar, finite (got znear = {near}, zfar = {far})"),
            ));
        }
        let position = world.transform_point3(Vec3::ZERO);
        let forward = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
        let up = world.transform_vector3(Vec3::Y).normalize_or_zero();
        if forward == Vec3::ZERO || forward.cross(up).length() < 1e-6 {
            return Err(self.asset.err(
                format!("nodes[{node}]"),
                "the camera's node transform is degenerate",
            ));
        }
        Ok(Camera {
            position,
            target: position + forward,
            up,
            projection,
            near,
            far,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A GLB of `chunks` (kind, 4-byte-aligned data), lengths filled in.
    fn glb(chunks: &[(u32, &[u8])]) -> Vec<u8> {
        let mut b = GLB_MAGIC.to_vec();
        b.extend(2u32.to_le_bytes());
        b.extend(0u32.to_le_bytes());
        for (kind, data) in chunks {
            b.extend((data.len() as u32).to_le_bytes());
            b.extend(kind.to_le_bytes());
            b.extend(*data);
        }
        let length = b.len() as u32;
        b[8..12].copy_from_slice(&length.to_le_bytes());
        b
    }

    #[test]
    fn a_glb_keeps_its_first_json_chunk_and_the_bin_chunk_after_it() {
        let file = Path::new("x.glb");
        let two_json = glb(&[
            (CHUNK_JSON, b"{}  "),
            (CHUNK_JSON, b"[]  "),
            (CHUNK_BIN, b"abcd"),
        ]);
        let (json, bin) = split_container(file, &two_json).unwrap();
        assert_eq!((json, bin), (&b"{}  "[..], Some(&b"abcd"[..])));
        // A BIN chunk before the JSON one is not the GLB's buffer; only the first BIN counts.
        let bin_first = glb(&[
            (CHUNK_BIN, b"abcd"),
            (CHUNK_JSON, b"{}  "),
            (CHUNK_BIN, b"efgh"),
            (CHUNK_BIN, b"ijkl"),
        ]);
        let (json, bin) = split_container(file, &bin_first).unwrap();
        assert_eq!((json, bin), (&b"{}  "[..], Some(&b"efgh"[..])));
        let err = split_container(file, &glb(&[(CHUNK_BIN, b"abcd")])).unwrap_err();
        assert!(err.to_string().contains("no JSON chunk first"), "{err}");
    }

    #[test]
    fn strips_and_fans_become_counter_clockwise_lists() {
        assert_eq!(
            triangle_list(Mode::TriangleStrip, &[0, 1, 2, 3]),
            vec![0, 1, 2, 1, 3, 2]
        );
        assert_eq!(
            triangle_list(Mode::TriangleFan, &[0, 1, 2, 3]),
            vec![1, 2, 0, 2, 3, 0]
        );
        assert_eq!(triangle_list(Mode::Triangles, &[0, 1, 2, 3]), vec![0, 1, 2]);
    }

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

    #[test]
    fn percent_decoding_keeps_malformed_escapes() {
        assert_eq!(percent_decode("a%20b%zz%4"), "a b%zz%4");
    }
}
