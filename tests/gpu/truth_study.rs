//! `ambit study --probes` through the library ([`ambit::study::probes::run`]) with a tiny
//! configuration: in a white furnace every row's ambient term equals the truth (a constant
//! environment is exact for every model; the cubemap's coarse quadrature within 3 %), the
//! ladder gets the scene's own counts, the bytes follow the slot counts, every row is timed,
//! and the reports carry the keys.

use std::path::Path;

use ambit::lighting::auto::Setting;
use ambit::lighting::AmbientKind;
use ambit::render::Renderer;
use ambit::scene::parse_scene;
use ambit::study::probes::{self, ProbeStudyConfig};

use crate::common;

/// A closed two-sided box of emission 0.8 and diffuse 0.5 seen from inside, no lights, a
/// volume of [2, 1, 1] probes of one bounce.
const FURNACE: &str = "[output]\nwidth = 40\nheight = 30\n[camera]\nprojection = \"perspective\"\n\
    position = [0.2, -0.1, 0.5]\ntarget = [0.0, 0.0, 0.0]\nfov_y_degrees = 100.0\n\
    [[objects]]\nmesh = \"cube\"\nscale = 2.0\ntwo_sided = true\n\
    [objects.material]\ndiffuse = [0.5, 0.5, 0.5]\nspecular = [0.0, 0.0, 0.0]\n\
    emission = [0.8, 0.8, 0.8]\n[ambient]\nmodel = \"sh9\"\n[ambient.probes]\n\
    min = [-1.0, -1.0, -1.0]\nmax = [1.0, 1.0, 1.0]\ncounts = [2, 1, 1]\nresolution = 4\n\
    bounces = 1\n";

#[test]
fn the_probe_study_of_a_white_furnace_grades_every_row_exact() {
    let scene = parse_scene(FURNACE, Path::new("furnace.toml"), Path::new("."))
        .and_then(|d| d.resolve())
        .unwrap();
    let config = ProbeStudyConfig {
        counts: vec![[1, 1, 1], [2, 2, 2]],
        resolutions: vec![4],
        models: vec![AmbientKind::Constant, AmbientKind::Sh9],
        globals: vec![Setting::Constant, Setting::Sh9, Setting::Cubemap(4)],
        width: 20,
        samples: 4,
        rounds: 2,
        warmup: 1,
        quick: true,
    };
    let result = common::with_gpu(|gpu| {
        let mut renderer = Renderer::new(gpu).unwrap();
        probes::run(
            &mut renderer,
            &scene,
            &config,
            "2026-01-01",
            &mut |_, _, _| {},
        )
        .unwrap()
    });
    assert_eq!((result.width, result.height), (20, 15));
    // [1,1,1]: constant, sh9, cubemap; [2,2,2] and the scene's own [2,1,1]: constant, sh9;
    // then the three global settings.
    let names: Vec<(String, Option<[u32; 3]>)> = result
        .rows
        .iter()
        .map(|r| (r.model.clone(), r.counts))
        .collect();
    let want: Vec<(String, Option<[u32; 3]>)> = [
        ("constant", Some([1, 1, 1])),
        ("sh9", Some([1, 1, 1])),
        ("cubemap", Some([1, 1, 1])),
        ("constant", Some([2, 2, 2])),
        ("sh9", Some([2, 2, 2])),
        ("constant", Some([2, 1, 1])),
        ("sh9", Some([2, 1, 1])),
        ("constant", None),
        ("sh9", None),
        ("cubemap_4", None),
    ]
    .into_iter()
    .map(|(m, c)| (m.to_string(), c))
    .collect();
    assert_eq!(names, want);
    for r in &result.rows {
        // The cubemap convolves a 4² capture: the clamped cosine over coarse texels (1.7 %).
        let tolerance = if r.model.starts_with("cubemap") {
            3e-2
        } else {
            1e-4
        };
        assert!(
            r.rel_rmse < tolerance,
            "{} {:?}: {}",
            r.model,
            r.counts,
            r.rel_rmse
        );
        assert!(
            r.max_error < tolerance,
            "{} {:?}: {}",
            r.model,
            r.counts,
            r.max_error
        );
        assert!(
            r.rel_mae < tolerance,
            "{} {:?}: {}",
            r.model,
            r.counts,
            r.rel_mae
        );
        assert!(r.frame_ms.median > 0.0 && r.frame_ms.n == 2, "{r:?}");
        assert!(r.bake_ms > 0.0 && r.bake_ms >= r.fit_ms, "{r:?}");
        let probes = r.counts.map_or(1, |c| (c[0] * c[1] * c[2]) as u64);
        let slots = match r.model.as_str() {
            "constant" => Some(1),
            "sh9" => Some(9),
            _ => None,
        };
        if let (Some(slots), Some(_)) = (slots, r.counts) {
            assert_eq!(r.bytes, probes * slots * 16, "{r:?}");
        }
    }
    assert!(
        result.truth_relative_std_error < 1e-9,
        "the furnace has no variance"
    );
    let json = probes::json(&result);
    for key in [
        "model",
        "counts",
        "resolution",
        "rel_rmse",
        "max_error",
        "rel_mae",
        "frame_ms_median",
        "frame_ms_ci95",
        "ratio_to_floor",
        "bake_ms",
        "bytes",
    ] {
        assert!(json["rows"][0].get(key).is_some(), "{key}: {json}");
    }
    let md = probes::markdown(&result);
    assert!(md.contains("| sh9 | 2x2x2 | 4² |"), "{md}");
    assert_eq!(md.lines().filter(|l| l.starts_with("| ")).count(), 1 + 10);
}
