//! The layout of `tests/` itself: the integration tests live in a few binaries (`tests/cpu/`,
//! `tests/gpu/`, `tests/cli/`, each a `main.rs` declaring its files), so the crate links a few
//! times, not once per file. A file placed at the top of `tests/` would become a binary of its
//! own, and a file in a binary's folder that its `main.rs` does not declare is never compiled:
//! both are caught here, naming the file and the fix.

use std::path::{Path, PathBuf};

/// The module names `main.rs` declares (`mod name;`, `pub mod name;`, `pub(crate) mod name;`).
fn declared_modules(main: &str) -> Vec<String> {
    main.lines()
        .filter_map(|line| {
            let line = line.trim();
            let rest = line
                .strip_prefix("pub(crate) mod ")
                .or_else(|| line.strip_prefix("pub mod "))
                .or_else(|| line.strip_prefix("mod "))?;
            Some(rest.strip_suffix(';')?.trim().to_string())
        })
        .collect()
}

fn entries(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v
}

fn is_rs(p: &Path) -> bool {
    p.extension().is_some_and(|e| e == "rs")
}

/// Problems of the tree under `tests`, one line each.
fn layout_problems(tests: &Path) -> Vec<String> {
    let mut problems = Vec::new();
    let mut binaries = 0;
    for entry in entries(tests) {
        let name = entry.file_name().unwrap().to_string_lossy().into_owned();
        if entry.is_file() && is_rs(&entry) {
            problems.push(format!(
                "tests/{name} is a test binary of its own: move it into tests/cpu/, tests/gpu/ or \
                 tests/cli/ (`git mv`) and declare it in that folder's main.rs"
            ));
            continue;
        }
        if !entry.is_dir() {
            continue;
        }
        let main = entry.join("main.rs");
        if !main.is_file() {
            // Data (tests/regress/) or the shared harness (tests/common/, declared with
            // `#[path]` by each binary); any other Rust file here is compiled by no one.
            if name != "common" {
                for f in entries(&entry).into_iter().filter(|f| is_rs(f)) {
                    problems.push(format!(
                        "{} is in no test binary: tests/{name}/ has no main.rs",
                        f.strip_prefix(tests.parent().unwrap()).unwrap().display()
                    ));
                }
            }
            continue;
        }
        binaries += 1;
        let declared = declared_modules(&std::fs::read_to_string(&main).unwrap());
        for f in entries(&entry) {
            let module = if f.is_dir() && f.join("mod.rs").is_file() {
                f.file_name().unwrap().to_string_lossy().into_owned()
            } else if f.is_file() && is_rs(&f) && f != main {
                f.file_stem().unwrap().to_string_lossy().into_owned()
            } else {
                continue;
            };
            if !declared.contains(&module) {
                problems.push(format!(
                    "tests/{name}/{} is never compiled: add `mod {module};` to tests/{name}/main.rs",
                    f.file_name().unwrap().to_string_lossy()
                ));
            }
        }
    }
    if binaries == 0 {
        problems.push(format!(
            "no test binary (a folder with main.rs) in {}",
            tests.display()
        ));
    }
    problems
}

#[test]
fn every_test_file_is_declared_by_one_of_the_few_binaries() {
    let tests = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests");
    let problems = layout_problems(&tests);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    // This binary is one of them, and declares this file.
    let cpu = declared_modules(&std::fs::read_to_string(tests.join("cpu/main.rs")).unwrap());
    assert!(cpu.iter().any(|m| m == "suite_layout"), "{cpu:?}");
}

/// The checker itself, on a tree with each kind of mistake.
#[test]
fn the_layout_check_names_each_misplaced_file() {
    let root = ambit::testdata::Scratch::new("suite-layout");
    let tests = root.join("tests");
    for dir in ["cpu/nested", "common", "regress", "loose"] {
        std::fs::create_dir_all(tests.join(dir)).unwrap();
    }
    let write = |p: &str, text: &str| std::fs::write(tests.join(p), text).unwrap();
    write(
        "cpu/main.rs",
        "//! x\n#[path = \"../common/mod.rs\"]\nmod common;\nmod kept;\npub mod also_kept;\n",
    );
    write("cpu/kept.rs", "");
    write("cpu/also_kept.rs", "");
    write("cpu/forgotten.rs", "");
    write("cpu/nested/mod.rs", "");
    write("cpu/notes.txt", "");
    write("common/mod.rs", "");
    write("regress/suite.toml", "");
    write("loose/orphan.rs", "");
    write("top_level.rs", "");
    let problems = layout_problems(&tests);
    assert_eq!(
        problems,
        [
            "tests/cpu/forgotten.rs is never compiled: add `mod forgotten;` to tests/cpu/main.rs",
            "tests/cpu/nested is never compiled: add `mod nested;` to tests/cpu/main.rs",
            "tests/loose/orphan.rs is in no test binary: tests/loose/ has no main.rs",
            "tests/top_level.rs is a test binary of its own: move it into tests/cpu/, tests/gpu/ \
             or tests/cli/ (`git mv`) and declare it in that folder's main.rs",
        ],
        "{problems:#?}"
    );
    assert_eq!(
        declared_modules("mod a;\n  pub mod b;\npub(crate) mod c;\nmod d { }\n// mod e;\n"),
        ["a", "b", "c"]
    );
}
