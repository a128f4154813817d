//! The one error type of scene loading (scene files and glTF import).
//!
//! Every error names the file, the field path inside it (`objects[1].material.shininess`,
//! `meshes[0].primitives[0].attributes.POSITION`) and the reason, and displays as one line:
//! `scenes/a.toml: objects[1].material.shininess: must be > 0 (got -3)`, or with a position
//! for syntax errors: `scenes/a.toml:4:7: TOML syntax: ...`.
#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};

/// A scene file or glTF asset could not be loaded.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}{}{}: {reason}", .file.display(), position_part(*.position), field_part(.field))]
pub struct SceneError {
    /// The file the problem is in (the scene file for a scene-file field, the glTF file for
    /// a problem found inside a glTF asset loaded directly).
    pub file: PathBuf,
    /// 1-based line and column, where the problem has a position (syntax errors).
    pub position: Option<(usize, usize)>,
    /// Field path inside the file (`lights[2].position[1]`); empty for whole-file problems.
    pub field: String,
    /// What is wrong, one line.
    pub reason: String,
}

impl SceneError {
    /// An error about `field` of `file`. Newlines in `reason` are folded so the message stays
    /// on one line.
    pub fn new(file: &Path, field: impl Into<String>, reason: impl Into<String>) -> SceneError {
        SceneError {
            file: file.to_path_buf(),
            position: None,
            field: field.into(),
            reason: one_line(&reason.into()),
        }
    }

    /// An error about the whole of `file` (no field).
    pub fn file_level(file: &Path, reason: impl Into<String>) -> SceneError {
        SceneError::new(file, "", reason)
    }

    /// Adds a 1-based line and column.
    pub fn at(mut self, line: usize, column: usize) -> SceneError {
        self.position = Some((line, column));
        self
    }

    /// Wraps an error from a file referenced by `field` of `file` (a glTF mesh of a scene
    /// file): the inner error's whole message becomes the reason, so both files are named.
    pub fn within(self, file: &Path, field: impl Into<String>) -> SceneError {
        SceneError::new(file, field, self.to_string())
    }
}

/// `:line:column`, or nothing.
fn position_part(position: Option<(usize, usize)>) -> String {
    position.map_or(String::new(), |(l, c)| format!(":{l}:{c}"))
}

/// `: field`, or nothing for a whole-file error.
fn field_part(field: &str) -> String {
    if field.is_empty() {
        String::new()
    } else {
        format!(": {field}")
    }
}

/// Folds a multi-line message into one line (`a; b`), dropping blank lines.
fn one_line(text: &str) -> String {
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_is_one_line_with_file_field_and_reason() {
        let e = SceneError::new(
            Path::new("scenes/a.toml"),
            "objects[1].material.shininess",
            "must be > 0\n(got -3)",
        );
        assert_eq!(
            e.to_string(),
            "scenes/a.toml: objects[1].material.shininess: must be > 0; (got -3)"
        );
        let s = SceneError::file_level(Path::new("a.toml"), "TOML syntax: x").at(4, 7);
        assert_eq!(s.to_string(), "a.toml:4:7: TOML syntax: x");
        let w = SceneError::file_level(Path::new("models/x.gltf"), "file not found")
            .within(Path::new("scenes/b.toml"), "objects[0].mesh");
        assert_eq!(
            w.to_string(),
            "scenes/b.toml: objects[0].mesh: models/x.gltf: file not found"
        );
    }
}
