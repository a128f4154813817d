//! The GLB container: a binary glTF split into its JSON chunk and its BIN chunk.
//!
//! Invariants: every header and chunk length is checked against the bytes before it is used;
//! the JSON chunk is the first JSON chunk, the BIN chunk the first BIN chunk after it; any
//! other chunk is skipped with a warning. Input that does not start with the GLB magic is
//! passed through as JSON text.

use std::path::Path;

use crate::scene::SceneError;

pub(super) const GLB_MAGIC: &[u8; 4] = b"glTF";
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

/// Splits a GLB into its JSON and BIN chunks; any other input is taken as JSON text.
pub(super) fn split_container<'a>(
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
}
