//! The layer rule of `lighting` (module docs of [`super`], "Layers"), checked on the source:
//! every `crate::lighting::…` and `super::…` path of a file (comments and everything from its
//! first `#[cfg(test)]` on left out) must lead to a file of a lower layer, and paths out of
//! `lighting` only to the few crate modules the docs name.
//!
//! Files are keyed by their path under `engine/lighting/` without `.rs` (`pyramid/build`); a
//! folder's `mod.rs` is keyed by the folder (`pyramid`, the root by `""`) and is a *facade*: it
//! only declares and re-exports its files, so a path through it leads to the file the item is
//! re-exported from (or, for the folder itself, to its highest file).

use std::collections::BTreeMap;
use std::path::Path;

/// Crate modules outside `lighting` that its files may use.
const OUTSIDE: [&str; 3] = ["color", "timings", "stats"];

/// The layer of each file, from the "Layers" list of the module docs of `mod.rs`
/// (`//! - layer N: `a`, `b``).
fn layers_of(root_doc: &str) -> BTreeMap<String, usize> {
    let mut layers = BTreeMap::new();
    for line in root_doc.lines() {
        let Some(rest) = line.trim().strip_prefix("//! - layer ") else {
            continue;
        };
        let Some((n, files)) = rest.split_once(':') else {
            continue;
        };
        let n: usize = n.trim().parse().expect("a layer number");
        for f in files.split(',') {
            layers.insert(f.trim().trim_matches('`').to_string(), n);
        }
    }
    layers
}

/// The code of a file that the rule reads: up to its first `#[cfg(test)]`, without comments.
fn code(text: &str) -> String {
    let text = text.split("#[cfg(test)]").next().unwrap_or("");
    text.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Identifiers and the punctuation of paths (`::`, `{`, `}`, `,`, `*`); everything else is a
/// separator (`;`).
fn tokens(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut chars = code.chars().peekable();
    while let Some(c) = chars.next() {
        if c.is_alphanumeric() || c == '_' {
            let mut id = c.to_string();
            while let Some(&d) = chars.peek().filter(|d| d.is_alphanumeric() || **d == '_') {
                id.push(d);
                chars.next();
            }
            out.push(id);
        } else if c == ':' && chars.peek() == Some(&':') {
            chars.next();
            out.push("::".into());
        } else if "{},*".contains(c) {
            out.push(c.to_string());
        } else if !c.is_whitespace() {
            out.push(";".into());
        }
    }
    out
}

fn is_ident(t: &str) -> bool {
    t.chars().all(|c| c.is_alphanumeric() || c == '_') && !t.is_empty()
}

/// The paths of the tree that starts at `t[*at]` (`a::b::{c, d::{self, E as F}}`), each
/// prefixed by `prefix`; `*at` ends after the tree.
fn tree(t: &[String], at: &mut usize, prefix: Vec<String>) -> Vec<Vec<String>> {
    let mut path = prefix;
    loop {
        match t.get(*at).map(String::as_str) {
            Some("{") => {
                *at += 1;
                let mut all = Vec::new();
                while *at < t.len() && t[*at] != "}" {
                    if t[*at] == "," {
                        *at += 1;
                        continue;
                    }
                    all.extend(tree(t, at, path.clone()));
                }
                *at += 1;
                return all;
            }
            Some("*") | Some("self") => {
                *at += 1;
                return vec![path];
            }
            Some(id) if is_ident(id) => {
                path.push(id.to_string());
                *at += 1;
                if t.get(*at).map(String::as_str) == Some("as") {
                    *at += 2;
                }
                if t.get(*at).map(String::as_str) != Some("::") {
                    return vec![path];
                }
                *at += 1;
            }
            _ => return vec![path],
        }
    }
}

/// Every path of `code` that starts at `crate::` or `super::` (as written, brace groups
/// expanded).
fn paths(code: &str) -> Vec<Vec<String>> {
    let t = tokens(code);
    let mut out = Vec::new();
    let mut k = 0;
    while k < t.len() {
        let starts = (t[k] == "crate" || t[k] == "super")
            && t.get(k + 1).map(String::as_str) == Some("::")
            && (k == 0 || t[k - 1] != "::");
        if starts {
            let head = t[k].clone();
            k += 2;
            out.extend(tree(&t, &mut k, vec![head]));
        } else {
            k += 1;
        }
    }
    out
}

/// Checks the rule over `sources` (file key → text; facades keyed by their folder) and
/// `layers` (non-facade file key → layer); returns one line per broken rule.
fn violations(sources: &BTreeMap<String, String>, layers: &BTreeMap<String, usize>) -> Vec<String> {
    let mut bad = Vec::new();
    // Facades: the files not in the list that have files under them.
    let mut exports: BTreeMap<&str, BTreeMap<String, String>> = BTreeMap::new();
    for (key, text) in sources {
        if layers.contains_key(key) {
            continue;
        }
        let under = |k: &String| k != key && (key.is_empty() || k.starts_with(&format!("{key}/")));
        if !sources.keys().any(under) {
            bad.push(format!("{key}: not in the layer list"));
            continue;
        }
        if !paths(&code(text)).is_empty() {
            bad.push(format!(
                "{key}: a facade may only declare and re-export its files"
            ));
        }
        // What it re-exports: item name → the file it comes from.
        let t = tokens(&code(text));
        let mut names = BTreeMap::new();
        for k in 0..t.len() {
            if t[k] == "use" {
                let mut at = k + 1;
                for p in tree(&t, &mut at, Vec::new()) {
                    if let (Some(first), Some(name)) = (p.first(), p.last()) {
                        let file = if key.is_empty() {
                            first.clone()
                        } else {
                            format!("{key}/{first}")
                        };
                        names.insert(name.clone(), file);
                    }
                }
            }
        }
        exports.insert(key.as_str(), names);
    }
    for key in layers.keys() {
        if !sources.contains_key(key) {
            bad.push(format!("{key}: in the layer list but no such file"));
        }
    }
    // A path that stops at a facade leads to all its files: the highest counts.
    let facade_layer = |f: &str| {
        layers
            .iter()
            .filter(|(k, _)| f.is_empty() || k.starts_with(&format!("{f}/")))
            .map(|(_, &l)| l)
            .max()
            .unwrap_or(0)
    };
    for (key, text) in sources {
        let Some(&own) = layers.get(key) else {
            continue;
        };
        for p in paths(&code(text)) {
            // The module the path starts from, and the segments after it.
            let (mut module, rest): (Vec<String>, &[String]) = if p[0] == "crate" {
                match p.get(1).map(String::as_str) {
                    Some("lighting") => (Vec::new(), &p[2..]),
                    Some(m) if OUTSIDE.contains(&m) => continue,
                    other => {
                        bad.push(format!("{key}: uses crate::{}", other.unwrap_or("")));
                        continue;
                    }
                }
            } else {
                let mut module: Vec<String> = key.split('/').map(String::from).collect();
                let supers = p.iter().take_while(|s| *s == "super").count();
                if supers > module.len() {
                    bad.push(format!("{key}: {} leaves lighting", p.join("::")));
                    continue;
                }
                module.truncate(module.len() - supers);
                (module, &p[supers..])
            };
            // The longest prefix that names a file or a facade.
            let mut used = 0;
            while let Some(seg) = rest.get(used) {
                let longer = if module.is_empty() {
                    seg.clone()
                } else {
                    format!("{}/{seg}", module.join("/"))
                };
                if !sources.contains_key(&longer) {
                    break;
                }
                module.push(seg.clone());
                used += 1;
            }
            // Through facades to the file an item is re-exported from (a facade may re-export
            // another's re-export); a path that ends at a facade, or names no re-export of it,
            // leads to all its files.
            let mut target = module.join("/");
            let item = rest.get(used);
            while let Some(next) = exports
                .get(target.as_str())
                .and_then(|names| names.get(item?))
            {
                target = next.clone();
            }
            let (file, layer) = match layers.get(&target) {
                Some(&layer) => (target, layer),
                None => (format!("{target}/*"), facade_layer(&target)),
            };
            if file != *key && layer >= own {
                bad.push(format!(
                    "{key} (layer {own}) imports {file} (layer {layer}): {}",
                    p.join("::")
                ));
            }
        }
    }
    bad
}

/// The sources under `dir`, keyed as [`violations`] wants (this file left out).
fn read_sources(dir: &Path, prefix: &str, out: &mut BTreeMap<String, String>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .expect("engine/lighting is readable")
        .map(|e| e.expect("a directory entry").path())
        .collect();
    entries.sort();
    for path in entries {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let join = |n: &str| {
            if prefix.is_empty() {
                n.to_string()
            } else {
                format!("{prefix}/{n}")
            }
        };
        if path.is_dir() {
            read_sources(&path, &join(&name), out);
        } else if let Some(stem) = name.strip_suffix(".rs") {
            let key = if stem == "mod" {
                prefix.to_string()
            } else {
                join(stem)
            };
            if key != "layers" {
                out.insert(
                    key,
                    std::fs::read_to_string(&path).expect("a readable source file"),
                );
            }
        }
    }
}

#[test]
fn every_file_imports_only_files_of_lower_layers() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("engine/lighting");
    let mut sources = BTreeMap::new();
    read_sources(&dir, "", &mut sources);
    let layers = layers_of(&sources[""]);
    assert!(layers.len() >= 20, "{layers:?}");
    let bad = violations(&sources, &layers);
    assert!(
        bad.is_empty(),
        "the layer rule of lighting/mod.rs:\n{}",
        bad.join("\n")
    );
}

#[test]
fn the_checker_finds_upward_imports_and_unlisted_files() {
    let sources = |files: &[(&str, &str)]| -> BTreeMap<String, String> {
        files
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect()
    };
    let layers = layers_of("//! - layer 0: `a`, `d/x`\n//! - layer 1: `b`, `d/y`\n");
    let ok = sources(&[
        ("", "pub mod a; pub mod b; pub use d::Thing;"),
        ("a", "use crate::timings;"),
        (
            "b",
            "use crate::lighting::{a::{self, X as Y}, d::Thing};\n// crate::lighting::b2",
        ),
        ("d", "mod x; mod y; pub use x::Thing;"),
        ("d/x", "pub struct Thing;"),
        (
            "d/y",
            "use super::x::Thing; fn f() { crate::lighting::a::g::<u8>(); }",
        ),
    ]);
    assert_eq!(violations(&ok, &layers), Vec::<String>::new());
    // Upward (through a facade's re-export too), sideways, out of lighting, a facade with code.
    let bad = sources(&[
        ("", "pub mod a; pub mod b; pub use d::Thing;"),
        ("a", "use crate::lighting::Thing; use crate::lighting::d;"),
        (
            "b",
            "use crate::render::Renderer;\n#[cfg(test)]\nuse crate::lighting::b;",
        ),
        (
            "d",
            "mod x; mod y; pub use x::Thing; use crate::lighting::a;",
        ),
        ("d/x", "use super::{y::Other};"),
        ("d/y", "pub struct Other;"),
        ("e", "pub fn unlisted() {}"),
    ]);
    let found = violations(&bad, &layers);
    let want = [
        "e: not in the layer list",
        "a (layer 0) imports d/x (layer 0): crate::lighting::Thing",
        "a (layer 0) imports d/* (layer 1): crate::lighting::d",
        "b: uses crate::render",
        "d: a facade may only declare and re-export its files",
        "d/x (layer 0) imports d/y (layer 1): super::y::Other",
    ];
    for w in want {
        assert!(found.iter().any(|f| f == w), "missing {w:?} in {found:#?}");
    }
    assert_eq!(found.len(), want.len(), "{found:#?}");
}
