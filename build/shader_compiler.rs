//! The shader compiler used by `build.rs` (and tested by `tests/shader_compiler.rs`):
//! `#include` resolution with a line map, `// @variant` permutations, naga parsing,
//! validation and SPIR-V output.

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use naga::front::glsl;
use naga::valid::{Capabilities, ValidationFlags, Validator};

/// A shader with its includes expanded, and where each output line came from.
pub struct Unit {
    /// The expanded source.
    pub text: String,
    /// `(file, line)` of each line of `text`.
    pub origin: Vec<(PathBuf, usize)>,
}

/// Reads `path` and resolves its `#include`s: relative to the including file, then
/// `root/include/`; each file at most once per unit.
pub fn expand(path: &Path, root: &Path, seen: &mut BTreeSet<PathBuf>) -> Result<Unit, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut unit = Unit {
        text: String::new(),
        origin: Vec::new(),
    };
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim_start();
        if let Some(rest) = trimmed.strip_prefix("#include") {
            let name = rest
                .trim()
                .trim_matches(|c| c == '"' || c == '<' || c == '>');
            let local = path.parent().unwrap().join(name);
            let target = if local.is_file() {
                local
            } else {
                root.join("include").join(name)
            };
            if !target.is_file() {
                return Err(format!(
                    "{}:{}: cannot find include \"{name}\"",
                    path.display(),
                    i + 1
                ));
            }
            let canonical = target.canonicalize().unwrap();
            if seen.insert(canonical) {
                let inner = expand(&target, root, seen)?;
                unit.text.push_str(&inner.text);
                unit.origin.extend(inner.origin);
            }
            continue;
        }
        unit.text.push_str(line);
        unit.text.push('\n');
        unit.origin.push((path.to_owned(), i + 1));
    }
    Ok(unit)
}

/// `(variant name, defines)` pairs declared in the source, `default` (no defines) first:
/// - `// @variant NAME K=V K2=V2 ...`: one named variant (`K` alone means `K=1`);
/// - `// @variants K=a|b|c K2=x|y ...`: the cartesian product of the listed values, in
///   line order with the last key varying fastest. The value `-` leaves that key undefined.
///   Each variant is named by its pairs, `K=a,K2=x` (undefined keys as `K=-`).
pub fn variants(text: &str) -> Vec<(String, Vec<(String, String)>)> {
    let mut out = vec![("default".to_string(), Vec::new())];
    for line in text.lines() {
        let line = line.trim();
        if let Some(rest) = line.strip_prefix("// @variant ") {
            let mut words = rest.split_whitespace();
            let name = words.next().expect("@variant needs a name").to_string();
            let defines = words
                .map(|kv| {
                    let (k, v) = kv.split_once('=').unwrap_or((kv, "1"));
                    (k.to_string(), v.to_string())
                })
                .collect();
            out.push((name, defines));
        } else if let Some(rest) = line.strip_prefix("// @variants ") {
            let axes: Vec<(String, Vec<String>)> = rest
                .split_whitespace()
                .map(|kv| {
                    let (k, vs) = kv
                        .split_once('=')
                        .unwrap_or_else(|| panic!("@variants: `{kv}` needs KEY=v1|v2"));
                    (k.to_string(), vs.split('|').map(str::to_string).collect())
                })
                .collect();
            let mut combos: Vec<Vec<(String, String)>> = vec![Vec::new()];
            for (key, values) in &axes {
                combos = combos
                    .into_iter()
                    .flat_map(|c| {
                        values.iter().map(move |v| {
                            let mut c = c.clone();
                            c.push((key.clone(), v.clone()));
                            c
                        })
                    })
                    .collect();
            }
            for combo in combos {
                let name = combo
                    .iter()
                    .map(|(k, v)| format!("{k}={v}"))
                    .collect::<Vec<_>>()
                    .join(",");
                let defines = combo.into_iter().filter(|(_, v)| v != "-").collect();
                out.push((name, defines));
            }
        }
    }
    out
}

/// `file:line:column` of a span of the expanded unit, in the original sources.
pub fn locate(unit: &Unit, span: naga::Span) -> String {
    match span.location(&unit.text) {
        loc if loc.line_number > 0 => {
            let (file, line) =
                &unit.origin[(loc.line_number as usize - 1).min(unit.origin.len() - 1)];
            format!("{}:{}:{}", file.display(), line, loc.line_position)
        }
        _ => "?".into(),
    }
}

/// Parses, validates and writes SPIR-V 1.3 (Vulkan conventions: no y flip; bindings exactly
/// as declared). Errors name `file:line:column` of the original source.
pub fn compile(
    unit: &Unit,
    stage: naga::ShaderStage,
    defines: &[(String, String)],
) -> Result<(naga::Module, Vec<u32>), String> {
    let mut options = glsl::Options::from(stage);
    for (k, v) in defines {
        options.defines.insert(k.clone(), v.clone());
    }
    let module = glsl::Frontend::default()
        .parse(&options, &unit.text)
        .map_err(|errors| {
            errors
                .errors
                .iter()
                .map(|e| format!("{}: {}", locate(unit, e.meta), e.kind))
                .collect::<Vec<_>>()
                .join("\n")
        })?;
    let caps = Capabilities::IMMEDIATES | Capabilities::SUBGROUP | Capabilities::SUBGROUP_BARRIER;
    let info = Validator::new(ValidationFlags::all(), caps)
        .validate(&module)
        .map_err(|e| {
            let spans: Vec<String> = e.spans().map(|(s, _)| locate(unit, *s)).collect();
            format!("{}: validation: {}", spans.join(", "), error_chain(&e))
        })?;
    // Descriptor sets and bindings are taken exactly as the GLSL declares them; a resource
    // without an explicit binding has no entry and fails (`fake_missing_bindings: false`).
    let binding_map = module
        .global_variables
        .iter()
        .filter_map(|(_, v)| v.binding)
        .map(|b| {
            let info = naga::back::spv::BindingInfo {
                descriptor_set: b.group,
                binding: b.binding,
                ..Default::default()
            };
            (b, info)
        })
        .collect();
    let mut spv = naga::back::spv::Options {
        lang_version: (1, 3),
        fake_missing_bindings: false,
        binding_map,
        ..Default::default()
    };
    spv.flags
        .remove(naga::back::spv::WriterFlags::ADJUST_COORDINATE_SPACE);
    let words = naga::back::spv::write_vec(&module, &info, &spv, None)
        .map_err(|e| format!("SPIR-V output: {e}"))?;
    Ok((module, words))
}

fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cur = e.source();
    while let Some(inner) = cur {
        write!(s, ": {inner}").unwrap();
        cur = inner.source();
    }
    s
}
