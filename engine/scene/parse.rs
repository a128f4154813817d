//! Scene files (TOML) → [`SceneDesc`]: pure and fast, nothing read but the scene file's own
//! text. TOML syntax errors carry line and column, type errors the field path.
#![forbid(unsafe_code)]

use std::path::Path;

use super::schema::SceneSpec;
use super::{validate, SceneDesc, SceneError};

/// Reads and parses the scene file at `path`; relative paths in it resolve against its folder.
/// Reads no other file (see [`SceneDesc::resolve`]).
pub fn read_scene(path: &Path) -> Result<SceneDesc, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => SceneError::file_level(path, "file not found"),
        std::io::ErrorKind::InvalidData => SceneError::file_level(
            path,
            "not a scene file: it is not text (a scene file is TOML, see samples/scenes/; an \
             environment image goes in a scene's [ambient] environment or `ambit ambient --env`)",
        ),
        _ => SceneError::file_level(path, format!("cannot read: {e}")),
    })?;
    let base_dir = path.parent().unwrap_or(Path::new(""));
    parse_scene(&text, path, base_dir)
}

/// Parses scene-file `text` and checks its values. `path_for_messages` names the file in
/// errors; relative paths (meshes, environments) are kept, to resolve against `base_dir`.
/// Reads no file.
pub fn parse_scene(
    text: &str,
    path_for_messages: &Path,
    base_dir: &Path,
) -> Result<SceneDesc, SceneError> {
    let spec: SceneSpec = deserialize_toml(text, path_for_messages).map_err(|e| {
        if is_suite_file(text) {
            SceneError::file_level(
                path_for_messages,
                "is a regression suite file ([defaults], [[scenes]]), not a scene: run it with \
                 `ambit regress FILE`",
            )
        } else {
            e
        }
    })?;
    validate::scene_desc(&spec, path_for_messages, base_dir)
}

/// TOML text → a spec (scene files, regression suite files), with field paths on serde errors
/// and line:column on syntax errors.
pub(crate) fn deserialize_toml<T: serde::de::DeserializeOwned>(
    text: &str,
    file: &Path,
) -> Result<T, SceneError> {
    let de = toml::Deserializer::parse(text).map_err(|e| {
        let err = SceneError::file_level(file, format!("TOML syntax: {}", e.message()));
        match e.span() {
            Some(span) => {
                let (line, col) = line_col(text, span.start);
                err.at(line, col)
            }
            None => err,
        }
    })?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let field = match e.path().to_string() {
            p if p == "." => String::new(),
            p => p,
        };
        let inner = e.inner();
        let err = SceneError::new(file, field, inner.message());
        match inner.span() {
            Some(span) => {
                let (line, col) = line_col(text, span.start);
                err.at(line, col)
            }
            None => err,
        }
    })
}

/// Whether `text` is a TOML table whose top level has a suite file's keys and no scene key.
fn is_suite_file(text: &str) -> bool {
    let Ok(table) = text.parse::<toml::Table>() else {
        return false;
    };
    let suite = table.contains_key("scenes") || table.contains_key("defaults");
    let scene = ["output", "camera", "objects", "lights", "ambient"]
        .iter()
        .any(|k| table.contains_key(*k));
    suite && !scene
}

/// 1-based line and column (in characters) of byte `offset` of `text`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_from_one() {
        assert_eq!(line_col("ab\ncd\nef", 4), (2, 2));
        assert_eq!(line_col("x", 0), (1, 1));
    }
}
