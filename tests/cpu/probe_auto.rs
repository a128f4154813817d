//! `model = "auto"` with `[ambient.probes]` without a device: the table (file and builder, every
//! bad value named), and the search on the CPU reference's bake against what is derivable: in
//! a white furnace every candidate is exact and the cheapest (constant, one probe) wins; beside
//! one emissive wall the candidates' held-out errors equal those computed from the
//! environments seen there by ray–box intersection, one probe misses a tight budget, the
//! cheapest candidate within it wins, and an impossible budget names the best.

use std::path::Path;

use ambit::lighting::auto::{held_out_error, held_out_points, HeldOut, VolumeChoice};
use ambit::lighting::fit::{FitOptions, Reference};
use ambit::lighting::Environment;
use ambit::reference::ReferenceOptions;
use ambit::scene::builder::{CameraDesc, ObjectDesc, SceneBuilder};
use ambit::scene::{parse_scene, Ambient, AmbientDesc, ProbesDesc, Scene, SceneError};

use crate::common;

const FILE: &str = "scenes/auto.toml";

const CAMERA: &str = "[camera]\nprojection = \"perspective\"\nposition = [0.0, 0.0, 0.5]\ntarget = [0.0, 0.0, 0.0]\nfov_y_degrees = 60.0\n";

const TABLE: &str = "[ambient.probes]\nmin = [-1.0, -1.0, -1.0]\nmax = [1.0, 1.0, 1.0]\ncounts = [2, 2, 2]\nresolution = 6\n";

fn parse(text: &str) -> Result<Scene, SceneError> {
    parse_scene(text, Path::new(FILE), &std::env::temp_dir()).and_then(|d| d.resolve())
}

fn auto_scene(ambient_keys: &str, table: &str) -> String {
    format!(
        "{CAMERA}[[objects]]\nmesh = \"cube\"\n[ambient]\nmodel = \"auto\"\n{ambient_keys}{table}"
    )
}

#[test]
fn auto_with_probes_parses_to_a_search_and_bad_tables_name_the_field() {
    let text = auto_scene("max_error = 0.2\n", TABLE);
    let desc = parse_scene(&text, Path::new(FILE), Path::new(".")).unwrap();
    let mut probes = ProbesDesc::new([-1.0; 3], [1.0; 3], [2, 2, 2]);
    probes.resolution = 6;
    let want = AmbientDesc::AutoProbes {
        probes,
        max_error: 0.2,
    };
    assert_eq!(desc.ambient, want);
    let built = SceneBuilder::new()
        .camera(CameraDesc::perspective([0.0, 0.0, 0.5], [0.0; 3], 60.0))
        .object(ObjectDesc::cube())
        .ambient(want)
        .desc()
        .unwrap();
    assert_eq!(built.ambient, desc.ambient);
    let scene = desc.resolve().unwrap();
    let Ambient::Bake(b) = &scene.ambient else {
        panic!("{:?}", scene.ambient)
    };
    let search = b.search.as_ref().expect("a search");
    assert_eq!(
        (search.max_error, search.file.as_path()),
        (0.2, Path::new(FILE))
    );

    let cases: [(&str, &str, &str, &str); 5] = [
        ("", TABLE, "ambient.max_error", "required by model = \"auto\" with [ambient.probes]"),
        ("max_error = 0.0\n", TABLE, "ambient.max_error", "must be a positive number (got 0)"),
        ("max_error = 0.1\ncosts = \"study.json\"\n", TABLE, "ambient.costs", ""),
        (
            "max_error = 0.1\n",
            "[ambient.probes]\nmin = [0.0, 0.0, 0.0]\nmax = [1.0, 1.0, 1.0]\ncounts = [1, 1, 1]\nfile = \"v.probes\"\n",
            "ambient.probes.file",
            "cannot read one",
        ),
        (
            "max_error = 0.1\n",
            "[ambient.probes]\nmin = [0.0, 0.0, 0.0]\nmax = [1.0, 1.0, 1.0]\ncounts = [0, 1, 1]\n",
            "ambient.probes.counts[0]",
            "must be in 1..=65535 (got 0)",
        ),
    ];
    for (keys, table, field, reason) in cases {
        let err = parse(&auto_scene(keys, table)).map(|_| ()).unwrap_err();
        let text = err.to_string();
        assert!(text.starts_with(FILE), "{text}");
        assert_eq!(err.field, field, "{text}");
        assert!(text.contains(reason), "{reason}: {text}");
        assert!(!text.contains('\n'), "{text}");
    }
}

fn search(scene: &Scene) -> Result<VolumeChoice, String> {
    let out = ambit::reference::bake(scene, &ReferenceOptions::default())
        .map_err(|e| e.to_string())?
        .expect("a bake");
    let choice = out.choice.expect("a search reports its choice");
    // The bake's volume is the winner's.
    assert_eq!(out.baked.volume, choice.winner().volume);
    Ok((*choice).clone())
}

/// A closed two-sided box of uniform emission: every capture is uniform, every candidate
/// exact, so the cheapest (constant, one probe: no volume variant, 16 bytes) must win.
#[test]
fn in_a_white_furnace_one_constant_probe_wins() {
    let text = format!(
        "{CAMERA}[[objects]]\nmesh = \"cube\"\nscale = 2.0\ntwo_sided = true\n\
         [objects.material]\ndiffuse = [0.5, 0.5, 0.5]\nemission = [0.8, 0.8, 0.8]\n\
         [ambient]\nmodel = \"auto\"\nmax_error = 0.01\n{TABLE}"
    );
    let choice = search(&parse(&text).unwrap()).unwrap();
    assert_eq!((choice.chosen, choice.counts), ("constant", [1, 1, 1]));
    // 5 models at counts 1 and 2x2x2; 2 held-out points per axis.
    assert_eq!(choice.candidates.len(), 10);
    assert_eq!((choice.held_out, choice.held_out_inside_geometry), (8, 0));
    // Every candidate is exact up to the 6² captures (measured: 1.6e-3 for the constant
    // probe; the budget is well above it).
    for c in &choice.candidates {
        assert!(c.rel_rmse < 5e-3, "{}: {}", c.name(), c.rel_rmse);
    }
}

/// The one-wall room (`+X` wall emitting) with `auto`, densest counts 4×1×1.
fn one_wall_auto(max_error: f64) -> Scene {
    let text = crate::probe_volumes::one_wall_room("auto", [4, 1, 1], 8, 2.0).replace(
        "model = \"auto\"\n",
        &format!("model = \"auto\"\nmax_error = {max_error}\n"),
    );
    parse(&text).unwrap()
}

#[test]
fn beside_an_emissive_wall_one_probe_misses_a_tight_budget() {
    let loose = one_wall_auto(10.0);
    let all = search(&loose).unwrap();
    // Independently: the held-out points' environments by ray–box intersection.
    let Ambient::Bake(b) = &loose.ambient else {
        panic!()
    };
    let points = held_out_points(&b.grid);
    assert_eq!(points.len(), 4);
    let held: Vec<HeldOut> = points
        .iter()
        .map(|p| HeldOut {
            position: *p,
            reference: Reference::new(
                &Environment::from_cubemap(&common::one_wall_environment(*p, 2.0, 8)),
                FitOptions::default().report_normals,
            ),
        })
        .collect();
    for c in &all.candidates {
        let (want, _) = held_out_error(&c.volume, &held);
        assert!(
            (c.rel_rmse - want).abs() < 1e-3 * want.max(1e-3),
            "{}: {} vs {want}",
            c.name(),
            c.rel_rmse
        );
    }
    // Every candidate within a budget of 10: the cheapest, one constant probe.
    assert_eq!((all.chosen, all.counts), ("constant", [1, 1, 1]));
    let one_probe_best = all
        .candidates
        .iter()
        .filter(|c| c.counts == [1, 1, 1])
        .map(|c| c.rel_rmse)
        .fold(f64::INFINITY, f64::min);
    let best = all
        .candidates
        .iter()
        .map(|c| c.rel_rmse)
        .fold(f64::INFINITY, f64::min);
    assert!(
        best < 0.5 * one_probe_best,
        "more probes follow the wall's falloff: {best} vs {one_probe_best}"
    );

    // A budget between them: no single probe meets it; the winner is the cheapest (then
    // fewest bytes, then lowest error) of those that do.
    let budget = 0.5 * (best + one_probe_best);
    let tight = search(&one_wall_auto(budget)).unwrap();
    let w = tight.winner();
    assert_ne!(w.counts, [1, 1, 1]);
    assert!(w.rel_rmse <= budget);
    let expected = tight
        .candidates
        .iter()
        .filter(|c| c.rel_rmse <= budget)
        .min_by(|a, b| {
            a.cost
                .total_cmp(&b.cost)
                .then(a.bytes.cmp(&b.bytes))
                .then(a.rel_rmse.total_cmp(&b.rel_rmse))
        })
        .unwrap();
    assert_eq!(w.name(), expected.name());
    assert!(tight
        .explain()
        .starts_with(&format!("auto chose {} probes", w.name())));

    // Below the best: one line naming the file, the field and the best candidate.
    let err = search(&one_wall_auto(0.5 * best)).unwrap_err();
    let best_name = all
        .candidates
        .iter()
        .min_by(|a, b| a.rel_rmse.total_cmp(&b.rel_rmse))
        .unwrap()
        .name();
    assert!(
        err.contains(&format!(
            "{FILE}: ambient.max_error: no model reaches relative RMSE"
        )) && err.contains(&format!("the best is {best_name} probes")),
        "{err}"
    );
    assert!(!err.contains('\n'), "{err}");
}
