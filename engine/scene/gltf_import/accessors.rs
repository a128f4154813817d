//! Accessors: the [`Asset`] (the parsed document with its buffers) reads accessors as
//! numbers through their buffer views, sparse substitution applied, and [`decode`]s
//! little-endian components, normalized integers mapped by [`norm`].
//!
//! Invariants: every buffer-view range, stride, element range and sparse index is checked
//! before it is read, so a malformed accessor gives a [`SceneError`] naming its field, never a
//! panic; at most [`MAX_COMPONENTS`] components are read per accessor.

use std::path::Path;

use glam::Vec3;
use gltf::json::accessor::{ComponentType, GenericComponentType, IndexComponentType, Type};
use gltf::json::validation::Checked;
use gltf::json::Root;

use crate::scene::SceneError;

/// Largest number of accessor components read (guards allocations on hostile input).
const MAX_COMPONENTS: usize = 1 << 25;

/// A parsed, validated document with its buffers.
pub(super) struct Asset<'a> {
    /// The glTF file (named in every error).
    pub(super) file: &'a Path,
    /// The parsed JSON.
    pub(super) root: Root,
    /// `buffers[i]`'s bytes, or why they could not be loaded.
    pub(super) buffers: Vec<Result<Vec<u8>, SceneError>>,
}

impl Asset<'_> {
    /// An error naming this file, `field` and `reason`.
    pub(super) fn err(&self, field: impl Into<String>, reason: impl Into<String>) -> SceneError {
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
    pub(super) fn read_vec3(&self, index: usize, field: &str) -> Result<Vec<Vec3>, SceneError> {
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
    pub(super) fn read_indices(&self, index: usize, field: &str) -> Result<Vec<u32>, SceneError> {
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
