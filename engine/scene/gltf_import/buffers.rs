//! Buffers: the GLB BIN chunk, base64 data URIs and external files (relative or `file:`
//! URIs, percent-decoded), each checked against its `byteLength`.
//!
//! Invariant: a buffer that cannot be loaded is kept as its error, not reported here, so a
//! file may declare buffers it never uses; the accessor that reads one reports it.

use std::path::{Path, PathBuf};

use gltf::json::Root;

use crate::scene::SceneError;

/// Loads every buffer: the GLB BIN chunk, a data URI, or a file relative to the glTF.
/// A buffer that cannot be loaded (no uri in a `.gltf`, a missing file, …) is kept as its
/// error, reported only when something the scene draws reads it: a file may declare buffers
/// it never uses.
pub(super) fn load_buffers(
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_decoding_keeps_malformed_escapes() {
        assert_eq!(percent_decode("a%20b%zz%4"), "a b%zz%4");
    }
}
