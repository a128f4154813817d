//! Probe volumes without a device: the `[ambient.probes]` table (file and builder alike, every
//! bad value named), the CPU reference's bake against closed forms (the white furnace for
//! every model and bounce, one emissive wall against the fit of the environment computed by
//! ray–box intersection, one probe = the global model fitted to its capture), and volume
//! files read back bit-exact through `file =`.

use std::path::Path;
use std::sync::Arc;

use ambit::lighting::volume::linear_slots;
use ambit::lighting::volume_file::{self, BakedVolume, VolumeFormat};
use ambit::lighting::{AmbientKind, AmbientModel};
use ambit::probes::bake::reduce;
use ambit::reference::ReferenceOptions;
use ambit::scene::builder::{CameraDesc, ObjectDesc, SceneBuilder};
use ambit::scene::{parse_scene, Ambient, AmbientDesc, ProbesDesc, Scene, SceneError};
use glam::Vec3;

use crate::common;

const FILE: &str = "scenes/p.toml";

const CAMERA: &str = "[camera]\nprojection = \"perspective\"\nposition = [0.0, 0.0, 0.5]\ntarget = [0.0, 0.0, 0.0]\nfov_y_degrees = 60.0\n";

fn parse(text: &str) -> Result<Scene, SceneError> {
    parse_scene(text, Path::new(FILE), &std::env::temp_dir()).and_then(|d| d.resolve())
}

fn probes_table(model: &str, table: &str) -> String {
    format!("{CAMERA}[[objects]]\nmesh = \"cube\"\n[ambient]\nmodel = \"{model}\"\n[ambient.probes]\n{table}")
}

const GOOD: &str = "min = [-1.0, 0.0, -1.0]\nmax = [1.0, 2.0, 1.0]\ncounts = [4, 2, 3]\nresolution = 8\nbounces = 2\n";

#[test]
fn the_probes_table_parses_and_the_builder_makes_the_same_desc() {
    let text = probes_table("sh9", GOOD);
    let desc = parse_scene(&text, Path::new(FILE), Path::new(".")).unwrap();
    let AmbientDesc::Probes { kind, probes } = &desc.ambient else {
        panic!("{:?}", desc.ambient)
    };
    assert_eq!(*kind, AmbientKind::Sh9);
    assert_eq!(probes.grid.counts, [4, 2, 3]);
    assert_eq!((probes.resolution, probes.bounces), (8, 2));
    assert_eq!(probes.file, None);
    // Probe positions at the cell centres, x fastest.
    let p = probes.grid.positions();
    assert_eq!(p.len(), 24);
    let near = |a: Vec3, b: [f32; 3]| a.abs_diff_eq(Vec3::from(b), 1e-6);
    assert!(near(p[0], [-0.75, 0.5, -2.0 / 3.0]), "{}", p[0]);
    assert!(near(p[1], [-0.25, 0.5, -2.0 / 3.0]), "{}", p[1]);
    assert!(near(p[4], [-0.75, 1.5, -2.0 / 3.0]), "{}", p[4]);
    assert!(near(p[8], [-0.75, 0.5, 0.0]), "{}", p[8]);

    let mut expected = ProbesDesc::new([-1.0, 0.0, -1.0], [1.0, 2.0, 1.0], [4, 2, 3]);
    expected.resolution = 8;
    expected.bounces = 2;
    let built = SceneBuilder::new()
        .camera(CameraDesc::perspective([0.0, 0.0, 0.5], [0.0; 3], 60.0))
        .object(ObjectDesc::cube())
        .ambient(AmbientDesc::probes(AmbientKind::Sh9, expected.clone()))
        .desc()
        .unwrap();
    assert_eq!(built.ambient, desc.ambient);
    // Defaults: resolution 32, one bounce; the resolved scene has a bake to do.
    let scene = parse(&probes_table(
        "six_direction",
        "min = [0.0, 0.0, 0.0]\nmax = [1.0, 1.0, 1.0]\ncounts = [1, 1, 1]\n",
    ))
    .unwrap();
    let Ambient::Bake(b) = &scene.ambient else {
        panic!("{:?}", scene.ambient)
    };
    assert_eq!(
        (b.resolution, b.bounces, b.kind),
        (32, 1, AmbientKind::SixDirection)
    );
    // The builder checks as the file does.
    let mut bad = expected;
    bad.grid.counts[1] = 0;
    let err = SceneBuilder::new()
        .camera(CameraDesc::perspective([0.0, 0.0, 0.5], [0.0; 3], 60.0))
        .ambient(AmbientDesc::probes(AmbientKind::Sh9, bad))
        .desc()
        .unwrap_err();
    assert_eq!(
        err.to_string(),
        "<code>: ambient.probes.counts[1]: must be in 1..=65535 (got 0)"
    );
}

#[test]
fn bad_probe_tables_name_the_file_the_field_and_the_reason() {
    let cases: [(&str, &str, &str, &str); 12] = [
        ("sh9", "min = [0.0, 0.0, 0.0]\nmax = [1.0, 1.0, 1.0]\ncounts = [0, 1, 1]\n", "ambient.probes.counts[0]", "must be in 1..=65535 (got 0)"),
        ("sh9", "min = [0.0, 0.0, 0.0]\nmax = [1.0, 0.0, 1.0]\ncounts = [1, 1, 1]\n", "ambient.probes.max[1]", "must be greater than ambient.probes.min[1] (got min 0 and max 0)"),
        ("sh9", "min = [0.0, 0.0, 0.0]\nmax = [1.0, 1.0, 1.0]\ncounts = [1, 1, 1]\nresolution = 0\n", "ambient.probes.resolution", "must be in 1..=1024 (got 0)"),
        ("sh9", "min = [0.0, 0.0, 0.0]\nmax = [1.0, 1.0, 1.0]\ncounts = [1, 1, 1]\nbounces = 0\n", "ambient.probes.bounces", "must be in 1..=64 (got 0)"),
        ("sh9", "max = [1.0, 1.0, 1.0]\ncounts = [1, 1, 1]\n", "ambient.probes.min", "missing (required here)"),
        ("sh9", "min = [0.0, 0.0, 0.0]\nmax = [1.0, 1.0, 1.0]\n", "ambient.probes.counts", "missing (required here)"),
        ("cubemap", "min = [0.0, 0.0, 0.0]\nmax = [1.0, 1.0, 1.0]\ncounts = [2, 1, 1]\n", "ambient.probes.counts", "the \"cubemap\" model holds one probe"),
        ("none", "min = [0.0, 0.0, 0.0]\nmax = [1.0, 1.0, 1.0]\ncounts = [1, 1, 1]\n", "ambient.model", "cannot be baked into probes"),
        ("sh10", "min = [0.0, 0.0, 0.0]\nmax = [1.0, 1.0, 1.0]\ncounts = [1, 1, 1]\n", "ambient.model", "unknown ambient model \"sh10\""),
        ("sh9", "min = [0.0, 0.0, 0.0]\nmax = [1.0, 1.0, 1.0]\ncounts = [300, 300, 1]\n", "ambient.probes.counts", "at most 65536 probes"),
        ("sh9", "min = [0.0, 0.0, 0.0]\nmax = [1.0, 1.0, 1.0]\ncounts = [1, 1, 1]\nfile = \"missing.probes\"\n", "ambient.probes.file", "missing.probes: cannot read"),
        ("sh9", "min = [0.0, 0.0, 0.0]\nmax = [1.0, 1.0, 1.0]\ncounts = [1, 1, 1]\nspacing = 2\n", "ambient.probes", "unknown field `spacing`"),
    ];
    for (model, table, field, reason) in cases {
        let err = parse(&probes_table(model, table)).map(|_| ()).unwrap_err();
        let text = err.to_string();
        assert!(text.starts_with(FILE), "{text}");
        assert!(
            err.field.starts_with(field) || text.contains(field),
            "{field}: {text}"
        );
        assert!(text.contains(reason), "{reason}: {text}");
        assert!(!text.contains('\n'), "{text}");
    }
    // Another [ambient] key beside the probes table is refused by name.
    let text = format!(
        "{CAMERA}[ambient]\nmodel = \"constant\"\ncolor = [1.0, 1.0, 1.0]\n[ambient.probes]\n{GOOD}"
    );
    let err = parse(&text).map(|_| ()).unwrap_err();
    assert_eq!(err.field, "ambient.color", "{err}");
}

/// A closed, two-sided box of emission `e` and diffuse `rho` around the probes, no lights.
fn furnace(model: &str, counts: [u32; 3], bounces: u32, e: f32, rho: f32) -> Scene {
    parse(&format!(
        "{CAMERA}[[objects]]\nmesh = \"cube\"\nscale = 2.0\ntwo_sided = true\n\
         [objects.material]\ndiffuse = [{rho}, {rho}, {rho}]\nspecular = [0.0, 0.0, 0.0]\n\
         emission = [{e}, {e}, {e}]\n[ambient]\nmodel = \"{model}\"\n[ambient.probes]\n\
         min = [-1.5, -1.5, -1.5]\nmax = [1.5, 1.5, 1.5]\ncounts = {counts:?}\nresolution = 6\n\
         bounces = {bounces}\n"
    ))
    .unwrap()
}

const NORMALS: [[f32; 3]; 6] = [
    [1.0, 0.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, 0.0, 1.0],
    [0.577, 0.577, -0.577],
    [-0.6, 0.0, 0.8],
    [0.3, 0.9, 0.3],
];

/// The white furnace on the reference: every probe's `l_A(n) = E·Σ_{k<bounces} ρ^k` for every
/// model and normal (converging to `E/(1−ρ)`).
#[test]
fn the_white_furnace_holds_for_every_model_on_the_reference() {
    let (e, rho) = (0.8f32, 0.5f32);
    let mut measured = Vec::new();
    for (model, counts) in [
        ("constant", [2, 1, 1]),
        ("hemispheric", [2, 1, 1]),
        ("sh4", [1, 2, 1]),
        ("sh9", [1, 1, 2]),
        ("six_direction", [2, 1, 1]),
        ("cubemap", [1, 1, 1]),
    ] {
        // The cubemap model convolves the 6² capture with the clamped cosine: a quadrature
        // of the cosine over coarse texels (0.5 % at this size); every other model is exact
        // for a constant environment up to rounding.
        let tolerance = if model == "cubemap" { 1e-2 } else { 1e-4 };
        let mut worst = 0.0f64;
        for bounces in [1, 3] {
            let scene = furnace(model, counts, bounces, e, rho);
            let out = ambit::reference::bake(&scene, &ReferenceOptions::default())
                .unwrap()
                .unwrap();
            let expected: f64 = (0..bounces)
                .map(|k| f64::from(e) * f64::from(rho).powi(k as i32))
                .sum();
            for (p, probe) in out.baked.volume.probes.iter().enumerate() {
                for n in NORMALS {
                    let got = probe.eval(Vec3::from(n).normalize());
                    for c in got.to_array() {
                        let rel = (f64::from(c) - expected).abs() / expected;
                        worst = worst.max(rel);
                        assert!(
                            rel < tolerance,
                            "{model} bounces {bounces} probe {p} n {n:?}: {c} vs {expected}"
                        );
                    }
                }
            }
            assert!(out.back_faces.iter().all(|&b| b == 0.0));
        }
        measured.push(format!("{model} {worst:.1e}"));
    }
    eprintln!(
        "white furnace on the reference, max relative error of l_A: {}",
        measured.join(", ")
    );
}

/// The one-wall room: six black two-sided walls of a `[-2, 2]³` box, the `+X` one emitting.
pub fn one_wall_room(model: &str, counts: [u32; 3], resolution: u32, e: f32) -> String {
    let wall = |name: &str, t: [f32; 3], r: [f32; 3], emission: f32| {
        format!(
            "[[objects]]\nname = \"{name}\"\nmesh = \"plane\"\ntranslation = {t:?}\n\
             rotation_degrees = {r:?}\nscale = 2.0\n[objects.material]\ndiffuse = [0.0, 0.0, 0.0]\n\
             emission = [{emission}, {emission}, {emission}]\n"
        )
    };
    format!(
        "{CAMERA}{}{}{}{}{}{}[ambient]\nmodel = \"{model}\"\n[ambient.probes]\n\
         min = [-1.7, -1.1, -0.9]\nmax = [1.3, 1.3, 1.7]\ncounts = {counts:?}\nresolution = {resolution}\n",
        wall("+x", [2.0, 0.0, 0.0], [0.0, 0.0, 90.0], e),
        wall("-x", [-2.0, 0.0, 0.0], [0.0, 0.0, -90.0], 0.0),
        wall("+y", [0.0, 2.0, 0.0], [180.0, 0.0, 0.0], 0.0),
        wall("-y", [0.0, -2.0, 0.0], [0.0, 0.0, 0.0], 0.0),
        wall("+z", [0.0, 0.0, 2.0], [-90.0, 0.0, 0.0], 0.0),
        wall("-z", [0.0, 0.0, -2.0], [90.0, 0.0, 0.0], 0.0),
    )
}

/// Each probe's parameters equal the fit of the environment it sees, computed by ray–box
/// intersection (not rendered), for every grid model; a one-probe volume is the global model
/// fitted to its capture.
#[test]
fn one_emissive_wall_gives_the_fit_of_the_environment_each_probe_sees() {
    let e = 2.0f32;
    let resolution = 12;
    let mut measured = Vec::new();
    for model in ["constant", "hemispheric", "sh4", "sh9", "six_direction"] {
        let mut worst = 0.0f32;
        let scene = parse(&one_wall_room(model, [2, 2, 1], resolution, e)).unwrap();
        let out = ambit::reference::bake(&scene, &ReferenceOptions::default())
            .unwrap()
            .unwrap();
        let kind: AmbientKind = model.parse().unwrap();
        let volume = &out.baked.volume;
        for (p, pos) in volume.grid.positions().iter().enumerate() {
            let expected =
                reduce(&common::one_wall_environment(*pos, e, resolution), kind).unwrap();
            let (a, b) = (linear_slots(&volume.probes[p]), linear_slots(&expected));
            let err = a
                .iter()
                .zip(&b)
                .map(|(x, y)| (*x - *y).abs().max_element())
                .fold(0.0, f32::max);
            worst = worst.max(err / e);
            assert!(err < 1e-4 * e, "{model} probe {p}: {a:?} vs {b:?}");
        }
        measured.push(format!("{model} {worst:.1e}"));
    }
    eprintln!(
        "one emissive wall on the reference, max parameter error / E: {}",
        measured.join(", ")
    );

    // One probe: the volume is the global model fitted to its capture, bit for bit.
    let scene = parse(&one_wall_room("sh9", [1, 1, 1], 8, e)).unwrap();
    let out = ambit::reference::bake(&scene, &ReferenceOptions::default())
        .unwrap()
        .unwrap();
    assert_eq!(
        out.baked.volume.probes[0],
        reduce(&out.captures[0], AmbientKind::Sh9).unwrap()
    );
}

/// A bake written in either container and named by `file =` loads back bit for bit.
#[test]
fn baked_volumes_load_back_bit_exact_through_file() {
    let dir = ambit::testdata::Scratch::new("probe-files");
    for (model, name) in [
        ("six_direction", "v.ktx2"),
        ("six_direction", "v.probes"),
        ("hemispheric", "h.probes"),
    ] {
        let scene = parse(&one_wall_room(model, [2, 1, 1], 6, 1.5)).unwrap();
        let out = ambit::reference::bake(&scene, &ReferenceOptions::default())
            .unwrap()
            .unwrap();
        let path = dir.join(name);
        let bytes = volume_file::encode(&out.baked, VolumeFormat::for_path(&path)).unwrap();
        std::fs::write(&path, bytes).unwrap();
        let text = one_wall_room(model, [2, 1, 1], 6, 1.5)
            + &format!("file = {:?}\n", path.display().to_string());
        let loaded = parse(&text).unwrap();
        let Ambient::Volume(v) = &loaded.ambient else {
            panic!("{:?}", loaded.ambient)
        };
        assert_eq!(**v, out.baked.volume, "{name}");
        assert_eq!(
            volume_file::read(&path).unwrap(),
            BakedVolume {
                volume: out.baked.volume.clone(),
                resolution: 6,
                bounces: 1
            }
        );
        // A file baked for another box or model is refused by name.
        let other = one_wall_room("sh9", [2, 1, 1], 6, 1.5)
            + &format!("file = {:?}\n", path.display().to_string());
        let err = parse(&other).map(|_| ()).unwrap_err();
        assert_eq!(err.field, "ambient.probes.file");
        assert!(
            err.to_string().contains("the scene asks for \"sh9\""),
            "{err}"
        );
    }
}

/// A probe volume's `l_A(x, n)` in the reference frame: halfway between two probes the frame
/// shows their average.
#[test]
fn the_reference_shades_the_midpoint_of_two_probes_with_their_average() {
    let text =
        "[camera]\nprojection = \"orthographic\"\nposition = [0.0, 5.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\n\
         up = [0.0, 0.0, -1.0]\nhalf_height = 1.0\n[output]\nwidth = 33\nheight = 17\n\
         [[objects]]\nmesh = \"plane\"\nscale = [2.0, 1.0, 1.0]\n[objects.material]\n\
         diffuse = [0.0, 0.0, 0.0]\nambient = [1.0, 1.0, 1.0]\n";
    let mut scene = parse(text).unwrap();
    let grid = ambit::lighting::ProbeGrid {
        min: Vec3::new(-2.0, -1.0, -1.0),
        max: Vec3::new(2.0, 1.0, 1.0),
        counts: [2, 1, 1],
    };
    let (a, b) = (Vec3::new(0.9, 0.1, 0.2), Vec3::new(0.1, 0.5, 0.7));
    scene.ambient = Ambient::Volume(Arc::new(ambit::lighting::ProbeVolume {
        grid,
        probes: vec![
            AmbientModel::Constant { color: a },
            AmbientModel::Constant { color: b },
        ],
    }));
    let r = ambit::reference::render(&scene, &ReferenceOptions::default()).unwrap();
    // Pixel column 16 of 33 is centred on x = 0, halfway between the probes at x = ±1.
    let mid = r.frame.pixels[(8 * 33 + 16) as usize].truncate();
    assert!((mid - (a + b) * 0.5).abs().max_element() < 1e-6, "{mid}");
}

/// `[ambient] environment` beside `[ambient.probes]`: a probe in an open scene (no geometry)
/// sees only the environment, so its parameters equal the global fit of that environment
/// (every grid model; the reference's bake). One of the shared HDR probes (skipped without
/// the shared data). Exactly (f32) the fit of the environment resampled to the 32² capture
/// cube (a box filter of 4 × 4 bilinear samples per texel); within the resampling's error
/// (1.6-2.8·10⁻² of the largest parameter on Grace, whose small bright windows a 32² cube
/// blurs) the global fit of the full-resolution image.
#[test]
fn a_probe_in_an_open_scene_sees_the_environment_as_the_global_fit() {
    let Some(data) = ambit::testdata::dir() else {
        return;
    };
    let path = data.join("probulator/probes/grace.hdr");
    let image = ambit::lighting::io::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let env = image.environment();
    let cube = ambit::lighting::Environment::from_cubemap(&image.to_cubemap(32));
    let mut worst = Vec::new();
    for kind in [
        AmbientKind::Constant,
        AmbientKind::Hemispheric,
        AmbientKind::Sh4,
        AmbientKind::Sh9,
        AmbientKind::SixDirection,
    ] {
        let text = format!(
            "{CAMERA}[ambient]\nmodel = \"{}\"\nenvironment = \"{}\"\n[ambient.probes]\n\
             min = [-1.0, -1.0, -1.0]\nmax = [1.0, 1.0, 1.0]\ncounts = [1, 1, 1]\nresolution = 32\n",
            kind.name(),
            path.display()
        );
        let scene = parse(&text).unwrap_or_else(|e| panic!("{e}"));
        let out = ambit::reference::bake(&scene, &ReferenceOptions::default())
            .unwrap()
            .unwrap();
        let fit = |e| ambit::lighting::fit::fit_model(e, kind, &Default::default()).unwrap();
        let probe = linear_slots(&out.baked.volume.probes[0]);
        let error = |b: [Vec3; 9]| {
            let scale = b.iter().fold(0.0f32, |m, c| m.max(c.abs().max_element()));
            probe
                .iter()
                .zip(&b)
                .fold(0.0f32, |m, (x, y)| m.max((*x - *y).abs().max_element()))
                / scale
        };
        let (exact, global) = (
            error(linear_slots(&fit(&cube))),
            error(linear_slots(&fit(&env))),
        );
        worst.push(format!("{kind} {exact:.1e} / {global:.1e}"));
        assert!(
            exact < 1e-5,
            "{kind}: {exact} against the fit of the capture-size cube"
        );
        assert!(global < 4e-2, "{kind}: {global} against the global fit");
        assert_eq!(out.back_faces, vec![0.0]);
    }
    eprintln!(
        "open-scene probe vs the fit of grace.hdr at 32² / at full size, max parameter error / largest: {}",
        worst.join(", ")
    );
}

/// Where a capture sees a surface, the environment does not show through: a probe inside a
/// closed box with an environment bakes what it does without one.
#[test]
fn the_environment_shows_only_where_nothing_is_hit() {
    let Some(data) = ambit::testdata::dir() else {
        return;
    };
    let path = data.join("probulator/probes/grace.hdr");
    let text = |env: bool| {
        format!(
            "{CAMERA}[[objects]]\nmesh = \"cube\"\nscale = 2.0\ntwo_sided = true\n\
             [objects.material]\ndiffuse = [0.5, 0.5, 0.5]\nemission = [0.3, 0.2, 0.1]\n\
             [ambient]\nmodel = \"sh9\"\n{}[ambient.probes]\nmin = [-0.5, -0.5, -0.5]\n\
             max = [0.5, 0.5, 0.5]\ncounts = [2, 1, 1]\nresolution = 8\n",
            if env {
                format!("environment = \"{}\"\n", path.display())
            } else {
                String::new()
            }
        )
    };
    let bake = |env| {
        ambit::reference::bake(&parse(&text(env)).unwrap(), &ReferenceOptions::default())
            .unwrap()
            .unwrap()
            .baked
            .volume
    };
    assert_eq!(bake(true), bake(false));
}
