//! What every command of the `ambit` command line shares, kept in the library so that the
//! binary stays thin and the contract is tested once: the exit statuses ([`Exit`]), the guard
//! that refuses an output over an input ([`guard`]), and writes to stdout/stderr that stop
//! quietly when a pipe closes ([`say`]).
#![forbid(unsafe_code)]

mod exit;
pub mod guard;
pub mod say;

pub use exit::Exit;
pub use guard::{Clash, Guard};

/// The `[ambient]` table of a fitted model, to paste into a scene file: `model`, then the
/// model's scene-file keys from its JSON form `params` (its `model` and `error` skipped),
/// and `environment` (absolute, so the table works from any folder) when given.
pub fn ambient_block(
    model: &str,
    params: &serde_json::Value,
    environment: Option<&std::path::Path>,
) -> String {
    let mut s = format!("[ambient]\nmodel = \"{model}\"\n");
    if let Some(env) = environment {
        let path = guard::resolve(env).display().to_string();
        s.push_str(&format!(
            "environment = {}\n",
            serde_json::Value::String(path)
        ));
    }
    if let serde_json::Value::Object(map) = params {
        for (key, v) in map {
            if !matches!(key.as_str(), "error" | "model" | "environment") {
                s.push_str(&format!("{key} = {v}\n"));
            }
        }
    }
    s
}

/// `"1 scene"`, `"2 scenes"`: `count` and `noun`, with an `s` unless `count` is 1.
pub fn plural(count: usize, noun: &str) -> String {
    if count == 1 {
        format!("{count} {noun}")
    } else {
        format!("{count} {noun}s")
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_ambient_block_is_a_scene_file_table() {
        let params =
            serde_json::json!({"model": "constant", "color": [0.5, 0.25, 1e-7], "error": {}});
        let block = super::ambient_block("constant", &params, None);
        assert_eq!(
            block,
            "[ambient]\nmodel = \"constant\"\ncolor = [0.5,0.25,1e-7]\n"
        );
        let t: toml::Value = toml::from_str(&block).unwrap();
        assert_eq!(t["ambient"]["color"][2].as_float(), Some(1e-7));
    }

    #[test]
    fn plural_adds_an_s_unless_one() {
        assert_eq!(super::plural(1, "scene"), "1 scene");
        assert_eq!(super::plural(0, "error"), "0 errors");
        assert_eq!(super::plural(2, "golden"), "2 goldens");
    }
}
