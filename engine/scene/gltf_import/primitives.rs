//! Primitives → triangle meshes: the primitive's mode (strips and fans become lists, points
//! and lines are skipped), its positions, indices and normals, assembled into a [`Mesh`];
//! and the reversed winding a mirrored node draws.
//!
//! Invariants: a mesh made here has finite positions, indices in range, a whole number of
//! counter-clockwise triangles, and unit normals (flat normals where the file has none, or
//! has a zero-length or non-finite one).

use glam::Vec3;
use gltf::json::mesh::{Mode, Semantic};
use gltf::json::validation::Checked;

use super::accessors::Asset;
use crate::scene::{Mesh, SceneError};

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
pub(super) fn primitive_mesh(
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
pub(super) fn reversed_winding(m: &Mesh) -> Mesh {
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
