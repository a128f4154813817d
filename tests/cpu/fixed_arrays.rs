//! Every fixed-length array of a scene file is exactly as long as it must be: one element
//! too many is refused like one too few, naming the field and the expected length. (Suite
//! files have no fixed-length arrays: `outputs` is a list of any length.)

use std::path::Path;

use ambit::scene::parse_scene;

/// A scene that sets every fixed-length array once, each marked `@NAME@` for substitution.
const SCENE: &str = r#"
[output]
background = @background@
[camera]
projection = "perspective"
position = @position@
target = [0.0, 0.0, 0.0]
up = @up@
fov_y_degrees = 40.0
[[objects]]
mesh = "sphere"
translation = @translation@
rotation_degrees = @rotation@
scale = @scale@
[objects.material]
diffuse = @diffuse@
specular = @specular@
emission = @emission@
ambient = @m_ambient@
[[lights]]
type = "spot"
color = @color@
position = @light_position@
direction = @direction@
cone_inner = 10.0
cone_outer = 20.0
"#;

const KEYS: [(&str, &str, &str); 13] = [
    ("background", "output.background", "[0.1, 0.1, 0.1]"),
    ("position", "camera.position", "[0.0, 0.0, 5.0]"),
    ("up", "camera.up", "[0.0, 1.0, 0.0]"),
    ("translation", "objects[0].translation", "[0.0, 0.0, 0.0]"),
    ("rotation", "objects[0].rotation_degrees", "[0.0, 0.0, 0.0]"),
    ("scale", "objects[0].scale", "[1.0, 1.0, 1.0]"),
    ("diffuse", "objects[0].material.diffuse", "[0.5, 0.5, 0.5]"),
    (
        "specular",
        "objects[0].material.specular",
        "[0.5, 0.5, 0.5]",
    ),
    (
        "emission",
        "objects[0].material.emission",
        "[0.0, 0.0, 0.0]",
    ),
    (
        "m_ambient",
        "objects[0].material.ambient",
        "[0.5, 0.5, 0.5]",
    ),
    ("color", "lights[0].color", "[1.0, 1.0, 1.0]"),
    ("light_position", "lights[0].position", "[0.0, 3.0, 0.0]"),
    ("direction", "lights[0].direction", "[0.0, -1.0, 0.0]"),
];

fn scene_with(bad: Option<(&str, &str)>) -> String {
    let mut s = SCENE.to_string();
    for (mark, _, good) in KEYS {
        let v = match bad {
            Some((m, v)) if m == mark => v,
            _ => good,
        };
        s = s.replace(&format!("@{mark}@"), v);
    }
    s
}

fn error(text: &str) -> String {
    match parse_scene(text, Path::new("arrays.toml"), Path::new(".")) {
        Ok(_) => String::new(),
        Err(e) => e.to_string(),
    }
}

#[test]
fn every_fixed_length_array_refuses_too_many_and_too_few() {
    assert_eq!(error(&scene_with(None)), "", "the good scene loads");
    for (mark, field, _) in KEYS {
        for (bad, len) in [("[0.1, 0.2, 0.3, 7.0]", 4), ("[0.1, 0.2]", 2)] {
            let e = error(&scene_with(Some((mark, bad))));
            assert!(e.starts_with("arrays.toml"), "{mark}: {e}");
            assert!(e.contains(field), "{mark} {bad}: field not named: {e}");
            if mark == "scale" {
                // A number or a 3-vector: the untagged form says what it expects.
                assert!(e.contains("an array of 3 numbers"), "{e}");
            } else {
                assert!(
                    e.contains(&format!(
                        "invalid length {len}, expected an array of length 3"
                    )),
                    "{mark} {bad}: {e}"
                );
            }
        }
    }
    // The [ambient] table's triples and lists of triples.
    let base = scene_with(None);
    for (table, field) in [
        ("model = \"constant\"\ncolor = [0.1, 0.1, 0.1, 0.1]", "ambient.color"),
        ("model = \"hemispheric\"\nsky = [0.1, 0.1, 0.1, 0.1]\nground = [0.1, 0.1, 0.1]", "ambient.sky"),
        ("model = \"hemispheric\"\nsky = [0.1, 0.1, 0.1]\nground = [0.1, 0.1, 0.1]\ndirection = [0.0, 1.0, 0.0, 0.0]", "ambient.direction"),
        ("model = \"sh4\"\ncoefficients = [[0.1, 0.1, 0.1], [0.0, 0.0, 0.0, 9.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]", "ambient.coefficients[1]"),
        ("model = \"six_direction\"\npositive_x = [1.0, 1.0, 1.0, 1.0]\nnegative_x = [1.0, 1.0, 1.0]\npositive_y = [1.0, 1.0, 1.0]\nnegative_y = [1.0, 1.0, 1.0]\npositive_z = [1.0, 1.0, 1.0]\nnegative_z = [1.0, 1.0, 1.0]", "ambient.positive_x"),
    ] {
        let e = error(&format!("{base}[ambient]\n{table}\n"));
        assert!(e.contains(field), "{field}: {e}");
        assert!(e.contains("invalid length 4, expected an array of length 3"), "{field}: {e}");
    }
    // Too many coefficients is refused as too few is (their count is the model's).
    let e = error(&format!(
        "{base}[ambient]\nmodel = \"sh4\"\ncoefficients = [[0.1, 0.1, 0.1], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]\n"
    ));
    assert!(e.contains("ambient.coefficients") && e.contains('4'), "{e}");
}
