//! The build script's shader compiler: includes resolve with a line map back to the original
//! files, `// @variant` lines make permutations with defines, and errors name file:line:column.

#[path = "../../build/shader_compiler.rs"]
#[allow(dead_code)]
mod compiler;

use ambit::testdata::Scratch;
use std::collections::BTreeSet;

use compiler::{compile, expand, variants};

fn tree(name: &str, files: &[(&str, &str)]) -> Scratch {
    let root = Scratch::new(&format!("shaders-{name}"));
    for (path, text) in files {
        let p = root.join(path);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }
    root
}

const COMMON: &str = "// shared\nfloat twice(float v) {\n    return 2.0 * v;\n}\n";

#[test]
fn includes_are_expanded_once_with_their_origins() {
    let root = tree(
        "expand",
        &[
            ("include/common.glsl", COMMON),
            (
                "a.frag",
                "#version 450\n#include \"common.glsl\"\n#include \"common.glsl\"\nlayout(location = 0) out vec4 o;\nvoid main() { o = vec4(twice(0.25)); }\n",
            ),
        ],
    );
    let unit = expand(&root.join("a.frag"), &root, &mut BTreeSet::new()).unwrap();
    assert_eq!(
        unit.text.matches("float twice").count(),
        1,
        "included twice"
    );
    // Line 3 of the unit is line 2 of common.glsl; the last line is a.frag line 5.
    assert_eq!(unit.origin[2], (root.join("include/common.glsl"), 2));
    assert_eq!(unit.origin.last().unwrap(), &(root.join("a.frag"), 5));
    let (_, words) = compile(&unit, naga::ShaderStage::Fragment, &[]).unwrap();
    assert_eq!(words[0], 0x0723_0203);
}

#[test]
fn errors_point_at_the_original_file_and_line() {
    let root = tree(
        "error",
        &[
            ("include/bad.glsl", "// line 1\nfloat broken() {\n    return undefined_name;\n}\n"),
            ("b.frag", "#version 450\n#include \"bad.glsl\"\nlayout(location = 0) out vec4 o;\nvoid main() { o = vec4(broken()); }\n"),
        ],
    );
    let unit = expand(&root.join("b.frag"), &root, &mut BTreeSet::new()).unwrap();
    let err = compile(&unit, naga::ShaderStage::Fragment, &[]).unwrap_err();
    let bad = root.join("include/bad.glsl");
    assert!(err.contains(&format!("{}:3:", bad.display())), "{err}");
    assert!(err.contains("undefined_name"), "{err}");
}

#[test]
fn a_missing_include_names_the_including_line() {
    let root = tree(
        "missing",
        &[("c.comp", "#version 450\n\n#include \"nowhere.glsl\"\n")],
    );
    let err = expand(&root.join("c.comp"), &root, &mut BTreeSet::new())
        .err()
        .unwrap();
    assert!(
        err.contains(&format!(
            "{}:3: cannot find include \"nowhere.glsl\"",
            root.join("c.comp").display()
        )),
        "{err}"
    );
}

#[test]
fn variants_compile_with_their_defines() {
    let text = "#version 450\n// @variant red COLOR=vec4(1.0,0.0,0.0,1.0)\n// @variant flag FLAG\nlayout(location = 0) out vec4 o;\nvoid main() {\n    o = COLOR;\n}\n";
    let v = variants(text);
    let names: Vec<&str> = v.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["default", "red", "flag"]);
    assert_eq!(
        v[1].1,
        vec![("COLOR".to_string(), "vec4(1.0,0.0,0.0,1.0)".to_string())]
    );
    assert_eq!(v[2].1, vec![("FLAG".to_string(), "1".to_string())]);
    let root = tree("variants", &[("d.frag", text)]);
    let unit = expand(&root.join("d.frag"), &root, &mut BTreeSet::new()).unwrap();
    // Only the variant that defines COLOR compiles: the define reached the preprocessor.
    assert!(compile(&unit, naga::ShaderStage::Fragment, &v[0].1).is_err());
    assert!(compile(&unit, naga::ShaderStage::Fragment, &v[2].1).is_err());
    compile(&unit, naga::ShaderStage::Fragment, &v[1].1).unwrap();
}

#[test]
fn variant_products_enumerate_every_combination_and_leave_dashes_undefined() {
    let text = "#version 450\n// @variants A=0|1 B=-|x|y\n// @variant solo S=2\n";
    let v = variants(text);
    let names: Vec<&str> = v.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        ["default", "A=0,B=-", "A=0,B=x", "A=0,B=y", "A=1,B=-", "A=1,B=x", "A=1,B=y", "solo"]
    );
    assert_eq!(v[1].1, vec![("A".to_string(), "0".to_string())]);
    assert_eq!(
        v[6].1,
        vec![
            ("A".to_string(), "1".to_string()),
            ("B".to_string(), "y".to_string())
        ]
    );
}
