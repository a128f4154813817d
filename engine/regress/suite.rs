//! Regression suites: a folder of scene files, or a `suite.toml` listing scenes with
//! per-scene overrides; selection by `--filter` and `--shard`.
//!
//! # Layout
//! A suite is a folder. Goldens live in that folder, named after each scene: `NAME.png`
//! (8-bit sRGB) and optionally `NAME.exr` (32-bit float, linear).
//! - Without `suite.toml`, every `*.toml` of the folder is a scene, named by its file stem,
//!   rendered at its own size with the default [`Policy`]; `NAME.exr` is compared when it
//!   exists.
//! - With `suite.toml` (the `SUITE` argument may name it or its folder):
//!
//! ```toml
//! [defaults]                 # optional; every key also per scene
//! tolerance = 2.0            # 8-bit sRGB codes per channel, interior pixels
//! max_fraction = 0.0         # fraction of pixels allowed over the tolerance
//! min_psnr = 45.0            # dB
//! width = 160                # override the scene file's [output] size
//! height = 120
//! outputs = ["png"]          # "png" always; add "exr" to keep and compare NAME.exr
//!
//! [[scenes]]
//! file = "../../samples/scenes/default.toml"   # relative to the suite folder
//! name = "default"           # optional: the file stem; [A-Za-z0-9_.-], unique
//! tolerance = 3.0            # any [defaults] key overrides here
//! ```
//!
//! Every problem is a [`SceneError`] naming `suite.toml`, the field path
//! (`scenes[2].tolerance`) and the reason; unknown keys are errors.
//!
//! # Selection
//! [`select`] keeps the scenes whose name matches `--filter` (a glob with `*` and `?` when it
//! has either, otherwise a substring), then the shard: with `--shard I/N` (1-based) the
//! scenes sorted by name are dealt round-robin, so each scene is in exactly one shard and
//! the union of the shards is the whole suite.
#![forbid(unsafe_code)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::compare::Tolerance;
use crate::scene::SceneError;
use crate::scene::MAX_IMAGE_SIZE;

/// The name of the suite file inside a suite folder.
pub const SUITE_FILE: &str = "suite.toml";

/// What a scene's new frame must meet against its golden (the README's comparison policy by
/// default: 2/255 per channel, no pixel over, PSNR ≥ 45 dB).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Policy {
    /// Largest per-channel error, 8-bit sRGB codes.
    pub tolerance: f32,
    /// Largest fraction of pixels over the tolerance.
    pub max_fraction: f32,
    /// Smallest PSNR, dB.
    pub min_psnr: f32,
}

impl Default for Policy {
    fn default() -> Self {
        Policy {
            tolerance: 2.0,
            max_fraction: 0.0,
            min_psnr: 45.0,
        }
    }
}

impl Policy {
    /// The accepted range of each policy key: one rule for `suite.toml` and for the flags of
    /// `ambit compare` (`--tolerance`, `--max-fraction`, `--min-psnr`).
    pub const RANGES: [(&'static str, f64, f64); 3] = [
        ("tolerance", 0.0, 255.0),
        ("max_fraction", 0.0, 1.0),
        ("min_psnr", 0.0, 1000.0),
    ];

    /// Checks one value of policy key `key` ([`Policy::RANGES`]): finite and in range.
    pub fn check_value(key: &str, v: f64) -> Result<f32, String> {
        let (_, lo, hi) = Self::RANGES
            .iter()
            .find(|(k, _, _)| *k == key)
            .copied()
            .unwrap_or((key, f64::NEG_INFINITY, f64::INFINITY));
        if !v.is_finite() {
            Err(format!("must be finite (got {v})"))
        } else if v < lo || v > hi {
            Err(format!("must be in {lo}..={hi} (got {v})"))
        } else {
            Ok(v as f32)
        }
    }

    /// The policy as the comparison's [`Tolerance`].
    pub fn tolerance(&self) -> Tolerance {
        Tolerance {
            max_channel_error: self.tolerance / 255.0,
            max_fraction_over: self.max_fraction,
            min_psnr_db: self.min_psnr,
            ..Tolerance::default()
        }
    }
}

/// One scene of a suite.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    /// Unique name: the golden's file stem, the report's row id.
    pub name: String,
    /// The scene file.
    pub scene: PathBuf,
    /// Output size overrides.
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub policy: Policy,
    /// Whether `NAME.exr` is kept and compared too.
    pub exr: bool,
}

/// A loaded suite.
#[derive(Clone, Debug, PartialEq)]
pub struct Suite {
    /// The folder the goldens live in.
    pub dir: PathBuf,
    /// `suite.toml`, when the suite has one.
    pub file: Option<PathBuf>,
    /// The scenes, sorted by name.
    pub entries: Vec<Entry>,
}

impl Suite {
    /// `NAME.png` of an entry.
    pub fn golden_png(&self, entry: &Entry) -> PathBuf {
        self.dir.join(format!("{}.png", entry.name))
    }

    /// `NAME.exr` of an entry.
    pub fn golden_exr(&self, entry: &Entry) -> PathBuf {
        self.dir.join(format!("{}.exr", entry.name))
    }
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct Settings {
    tolerance: Option<f64>,
    max_fraction: Option<f64>,
    min_psnr: Option<f64>,
    width: Option<i64>,
    height: Option<i64>,
    outputs: Option<Vec<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneSpec {
    file: String,
    name: Option<String>,
    tolerance: Option<f64>,
    max_fraction: Option<f64>,
    min_psnr: Option<f64>,
    width: Option<i64>,
    height: Option<i64>,
    outputs: Option<Vec<String>>,
}

impl SceneSpec {
    fn settings(&self) -> Settings {
        Settings {
            tolerance: self.tolerance,
            max_fraction: self.max_fraction,
            min_psnr: self.min_psnr,
            width: self.width,
            height: self.height,
            outputs: self.outputs.clone(),
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SuiteSpec {
    #[serde(default)]
    defaults: Settings,
    #[serde(default)]
    scenes: Vec<SceneSpec>,
}

/// Loads the suite at `path`: a folder (with or without `suite.toml`) or a `suite.toml`.
pub fn load_suite(path: &Path) -> Result<Suite, SceneError> {
    if path.is_dir() {
        let file = path.join(SUITE_FILE);
        if file.is_file() {
            return load_suite_file(&file);
        }
        return load_folder(path);
    }
    if path.is_file() {
        return load_suite_file(path);
    }
    Err(SceneError::file_level(
        path,
        "no such suite (give a folder of scene files or a suite.toml)",
    ))
}

fn read_dir_sorted(dir: &Path) -> Result<Vec<PathBuf>, SceneError> {
    let entries = std::fs::read_dir(dir)
        .map_err(|e| SceneError::file_level(dir, format!("cannot read the folder: {e}")))?;
    let mut paths = Vec::new();
    for e in entries {
        let e =
            e.map_err(|e| SceneError::file_level(dir, format!("cannot read the folder: {e}")))?;
        paths.push(e.path());
    }
    paths.sort();
    Ok(paths)
}

fn load_folder(dir: &Path) -> Result<Suite, SceneError> {
    let mut entries = Vec::new();
    for p in read_dir_sorted(dir)? {
        if !p.is_file() || p.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let stem = p
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or_default()
            .to_string();
        check_name(&stem).map_err(|r| SceneError::file_level(&p, format!("scene name: {r}")))?;
        let exr = dir.join(format!("{stem}.exr")).is_file();
        entries.push(Entry {
            name: stem,
            scene: p,
            width: None,
            height: None,
            policy: Policy::default(),
            exr,
        });
    }
    if entries.is_empty() {
        return Err(SceneError::file_level(
            dir,
            "the suite folder holds no scene files (*.toml)",
        ));
    }
    Ok(Suite {
        dir: dir.to_path_buf(),
        file: None,
        entries,
    })
}

/// A scene name must be usable as a file stem and an HTML id.
fn check_name(name: &str) -> Result<(), String> {
    if name.is_empty() {
        return Err("must not be empty".into());
    }
    if name.starts_with('.') {
        return Err(format!("{name:?} must not start with '.'"));
    }
    if let Some(c) = name
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.')))
    {
        return Err(format!(
            "{name:?} holds {c:?}; use letters, digits, '_', '-' and '.'"
        ));
    }
    Ok(())
}

/// Settings with every value checked; `None` = not given here.
#[derive(Clone, Copy, Default)]
struct Checked {
    tolerance: Option<f32>,
    max_fraction: Option<f32>,
    min_psnr: Option<f32>,
    width: Option<u32>,
    height: Option<u32>,
    exr: Option<bool>,
}

fn check_settings(file: &Path, at: &str, s: &Settings) -> Result<Checked, SceneError> {
    let err = |field: &str, reason: String| SceneError::new(file, format!("{at}{field}"), reason);
    let number = |field: &str, v: Option<f64>| -> Result<Option<f32>, SceneError> {
        v.map(|v| Policy::check_value(field, v).map_err(|reason| err(field, reason)))
            .transpose()
    };
    let size = |field: &str, v: Option<i64>| -> Result<Option<u32>, SceneError> {
        match v {
            None => Ok(None),
            Some(v) if !(1..=MAX_IMAGE_SIZE).contains(&v) => Err(err(
                field,
                format!("must be in 1..={MAX_IMAGE_SIZE} (got {v})"),
            )),
            Some(v) => Ok(Some(v as u32)),
        }
    };
    let exr = match &s.outputs {
        None => None,
        Some(list) => {
            let mut exr = false;
            for (i, o) in list.iter().enumerate() {
                match o.as_str() {
                    "png" => {}
                    "exr" => exr = true,
                    other => {
                        return Err(err(
                            &format!("outputs[{i}]"),
                            format!("unknown output {other:?} (use \"png\" and \"exr\")"),
                        ))
                    }
                }
            }
            Some(exr)
        }
    };
    Ok(Checked {
        tolerance: number("tolerance", s.tolerance)?,
        max_fraction: number("max_fraction", s.max_fraction)?,
        min_psnr: number("min_psnr", s.min_psnr)?,
        width: size("width", s.width)?,
        height: size("height", s.height)?,
        exr,
    })
}

/// Loads and checks `suite.toml`.
pub fn load_suite_file(file: &Path) -> Result<Suite, SceneError> {
    let text = std::fs::read_to_string(file).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => SceneError::file_level(file, "file not found"),
        _ => SceneError::file_level(file, format!("cannot read: {e}")),
    })?;
    parse_suite(&text, file)
}

/// Parses suite-file `text`; `file` names it in errors and its folder is the suite folder.
pub fn parse_suite(text: &str, file: &Path) -> Result<Suite, SceneError> {
    let dir = match file.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let spec: SuiteSpec = crate::scene::deserialize_toml(text, file)?;
    let defaults = check_settings(file, "defaults.", &spec.defaults)?;
    if spec.scenes.is_empty() {
        return Err(SceneError::new(
            file,
            "scenes",
            "the suite lists no scenes (add [[scenes]] with file = \"...\")",
        ));
    }
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    let mut entries = Vec::new();
    for (i, s) in spec.scenes.iter().enumerate() {
        let at = format!("scenes[{i}].");
        let c = check_settings(file, &at, &s.settings())?;
        if s.file.is_empty() {
            return Err(SceneError::new(
                file,
                format!("{at}file"),
                "must not be empty",
            ));
        }
        let scene = dir.join(&s.file);
        if !scene.is_file() {
            return Err(SceneError::new(
                file,
                format!("{at}file"),
                format!("scene file {} not found", scene.display()),
            ));
        }
        let name = match &s.name {
            Some(n) => n.clone(),
            None => Path::new(&s.file)
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or_default()
                .to_string(),
        };
        check_name(&name).map_err(|r| SceneError::new(file, format!("{at}name"), r))?;
        if name == "suite" {
            return Err(SceneError::new(
                file,
                format!("{at}name"),
                "\"suite\" is reserved (suite.toml); give the scene a name",
            ));
        }
        if let Some(first) = seen.insert(name.clone(), i) {
            return Err(SceneError::new(
                file,
                format!("{at}name"),
                format!("{name:?} is also the name of scenes[{first}]; names must be unique"),
            ));
        }
        let d = Policy::default();
        entries.push(Entry {
            name,
            scene,
            width: c.width.or(defaults.width),
            height: c.height.or(defaults.height),
            policy: Policy {
                tolerance: c.tolerance.or(defaults.tolerance).unwrap_or(d.tolerance),
                max_fraction: c
                    .max_fraction
                    .or(defaults.max_fraction)
                    .unwrap_or(d.max_fraction),
                min_psnr: c.min_psnr.or(defaults.min_psnr).unwrap_or(d.min_psnr),
            },
            exr: c.exr.or(defaults.exr).unwrap_or(false),
        });
    }
    entries.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(Suite {
        dir,
        file: Some(file.to_path_buf()),
        entries,
    })
}

/// One shard of a suite: `I/N` (1-based `I`, `1 ≤ I ≤ N`) on the command line, parsed with
/// [`std::str::FromStr`] and written back with [`std::fmt::Display`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 0-based index of the shard (`I − 1`).
    pub index: usize,
    /// How many shards the suite is dealt into (`N ≥ 1`).
    pub count: usize,
}

/// A shard that does not parse; the message names the text and the expected form.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{text}: expected I/N with 1 <= I <= N (e.g. 2/4)")]
pub struct ShardError {
    /// The text that did not parse.
    pub text: String,
}

impl std::str::FromStr for Shard {
    type Err = ShardError;

    fn from_str(text: &str) -> Result<Shard, ShardError> {
        let bad = || ShardError { text: text.into() };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let (i, n): (usize, usize) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if n == 0 || i == 0 || i > n {
            return Err(bad());
        }
        Ok(Shard {
            index: i - 1,
            count: n,
        })
    }
}

impl std::fmt::Display for Shard {
    /// `I/N`, 1-based, as [`Shard::from_str`](std::str::FromStr::from_str) reads it.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index + 1, self.count)
    }
}

/// Whether `name` matches `pattern`: a glob (`*` any run, `?` one character) when the
/// pattern holds either, otherwise a substring.
pub fn matches(pattern: &str, name: &str) -> bool {
    if !pattern.contains(['*', '?']) {
        return name.contains(pattern);
    }
    let (p, n): (Vec<char>, Vec<char>) = (pattern.chars().collect(), name.chars().collect());
    // Iterative glob match with backtracking to the last star.
    let (mut pi, mut ni) = (0, 0);
    let mut star: Option<(usize, usize)> = None;
    while ni < n.len() {
        if pi < p.len() && (p[pi] == '?' || p[pi] == n[ni]) {
            pi += 1;
            ni += 1;
        } else if pi < p.len() && p[pi] == '*' {
            star = Some((pi, ni));
            pi += 1;
        } else if let Some((sp, sn)) = star {
            pi = sp + 1;
            ni = sn + 1;
            star = Some((sp, sn + 1));
        } else {
            return false;
        }
    }
    p[pi..].iter().all(|&c| c == '*')
}

/// The entries a run covers: those matching `filter`, then `shard` of them, in name order.
pub fn select<'a>(
    entries: &'a [Entry],
    filter: Option<&str>,
    shard: Option<Shard>,
) -> Vec<&'a Entry> {
    let mut kept: Vec<&Entry> = entries
        .iter()
        .filter(|e| filter.is_none_or(|f| matches(f, &e.name)))
        .collect();
    kept.sort_by(|a, b| a.name.cmp(&b.name));
    match shard {
        None => kept,
        Some(Shard { index, count }) => kept
            .into_iter()
            .enumerate()
            .filter(|(k, _)| k % count == index)
            .map(|(_, e)| e)
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn policy_values_are_accepted_at_both_ends_of_their_range_and_refused_past_them() {
        for (key, lo, hi) in Policy::RANGES {
            assert_eq!(Policy::check_value(key, lo), Ok(lo as f32), "{key} at {lo}");
            assert_eq!(Policy::check_value(key, hi), Ok(hi as f32), "{key} at {hi}");
            let over = hi + hi.abs().max(1.0) * 1e-9;
            let under = lo - lo.abs().max(1.0) * 1e-9;
            for past in [over, under] {
                let err = Policy::check_value(key, past).unwrap_err();
                assert_eq!(err, format!("must be in {lo}..={hi} (got {past})"), "{key}");
            }
        }
        assert!(Policy::check_value("tolerance", f64::NAN)
            .unwrap_err()
            .starts_with("must be finite"));
    }

    #[test]
    fn globs_and_substrings() {
        assert!(matches("env", "environment_sh9"));
        assert!(!matches("xyz", "environment_sh9"));
        assert!(matches("env*", "environment_sh9"));
        assert!(matches("*sh?", "environment_sh9"));
        assert!(!matches("*sh", "environment_sh9"));
        assert!(matches("*", ""));
        assert!(matches("a*b*c", "a_x_b_y_c"));
        assert!(!matches("a*b*c", "a_x_b_y_d"));
    }

    /// The glob as defined, by recursion: `*` takes nothing or one more character.
    fn glob_by_definition(p: &[char], n: &[char]) -> bool {
        match (p.first(), n.first()) {
            (None, _) => n.is_empty(),
            (Some('*'), _) => {
                glob_by_definition(&p[1..], n) || (!n.is_empty() && glob_by_definition(p, &n[1..]))
            }
            (Some(&c), Some(&m)) => (c == '?' || c == m) && glob_by_definition(&p[1..], &n[1..]),
            (Some(_), None) => false,
        }
    }

    #[test]
    fn globs_equal_their_definition_for_every_short_pattern_and_name() {
        // Every pattern over {a, b, *, ?} up to 4 characters holding a wildcard, against every
        // name over {a, b} up to 6: 310 × 127 pairs, all the ways stars can backtrack here.
        fn words(alphabet: &[char], max: usize) -> Vec<Vec<char>> {
            let mut all = vec![vec![]];
            let mut last = vec![vec![]];
            for _ in 0..max {
                last = last
                    .iter()
                    .flat_map(|w| alphabet.iter().map(move |&c| [w.clone(), vec![c]].concat()))
                    .collect();
                all.extend(last.iter().cloned());
            }
            all
        }
        let names = words(&['a', 'b'], 6);
        let mut checked = 0;
        for p in words(&['a', 'b', '*', '?'], 4) {
            if !p.iter().any(|&c| c == '*' || c == '?') {
                continue;
            }
            let pattern: String = p.iter().collect();
            for n in &names {
                let name: String = n.iter().collect();
                let expected = glob_by_definition(&p, n);
                assert_eq!(
                    matches(&pattern, &name),
                    expected,
                    "{pattern:?} on {name:?}"
                );
                checked += 1;
            }
        }
        assert_eq!(checked, (341 - 31) * 127);
    }

    #[test]
    fn shards_partition_the_selection() {
        let entries: Vec<Entry> = (0..11)
            .map(|k| Entry {
                name: format!("s{k:02}"),
                scene: PathBuf::new(),
                width: None,
                height: None,
                policy: Policy::default(),
                exr: false,
            })
            .collect();
        for n in 1..5 {
            let mut all: Vec<&str> = (0..n)
                .flat_map(|index| select(&entries, None, Some(Shard { index, count: n })))
                .map(|e| e.name.as_str())
                .collect();
            all.sort();
            let whole: Vec<&str> = select(&entries, None, None)
                .iter()
                .map(|e| e.name.as_str())
                .collect();
            assert_eq!(all, whole);
        }
        let two_of_three = Shard { index: 1, count: 3 };
        assert_eq!("2/3".parse::<Shard>(), Ok(two_of_three));
        assert_eq!(" 2 / 3".parse::<Shard>(), Ok(two_of_three));
        assert_eq!(two_of_three.to_string(), "2/3");
        for bad in ["0/3", "4/3", "1/0", "x/2", "3", "-1/2"] {
            assert_eq!(
                bad.parse::<Shard>().unwrap_err().to_string(),
                format!("{bad}: expected I/N with 1 <= I <= N (e.g. 2/4)")
            );
        }
    }

    #[test]
    fn names_are_checked() {
        assert!(check_name("default").is_ok());
        assert!(check_name("a b").is_err());
        assert!(check_name(".hidden").is_err());
        assert!(check_name("../x").is_err());
    }
}
