//! The GPU irradiance filter's walk through the pyramid (`shaders/irradiance_walk.comp`)
//! against its oracles: the GPU brute force (every sample at every texel), the CPU walk of the
//! same cut in f64 (`WalkTree::irradiance`, the cut's value and bound) and the brute-force
//! quadrature in f64, on a tiny bright sun and on radiance of both signs, at odd and even face
//! sizes, one texel, 4 × 2 and 4 × 4 texels per invocation, and split over many dispatches and
//! images. Every (block, sign) variant is checked.

use crate::common;

use ambit::lighting::irradiance::{brute_force_many, cube_texel_dirs};
use ambit::lighting::pyramid::{Pyramid, CUT_TOLERANCE};
use ambit::lighting::{Environment, Procedural};
use ambit::render::irradiance::{
    all_positive, read_cube, walk_parts, FilterMode, IrradianceFilter, WalkBlock, WalkOptions,
    WALK_NODES_PER_IMAGE, WALK_STEPS,
};
use glam::{DVec3, Vec3};

/// A sky with a tiny, very bright sun (0.01 rad, 2·10⁴ × the sky; 24,832 samples): the cut
/// splits the sun's cells down to single samples and keeps sky cells whole, which horizons
/// cut.
fn tiny_sun() -> Environment {
    Procedural::Sun {
        sky: Vec3::new(0.3, 0.4, 0.6),
        sun: Vec3::new(2.0e4, 1.8e4, 1.5e4),
        direction: Vec3::new(0.3, 0.9, -0.2),
        angular_radius: 0.01,
    }
    .environment(64)
}

/// Radiance of both signs in one channel (a procedural disc adds `sun − sky`).
fn signed() -> Environment {
    Procedural::Sun {
        sky: Vec3::new(2.0, 1.0, 0.5),
        sun: Vec3::new(0.5, 3.0, 0.0),
        direction: Vec3::new(0.1, -0.2, 1.0),
        angular_radius: 0.3,
    }
    .environment(20)
}

fn texels(gpu: &ambit::vk::Gpu, image: &ambit::vk::Image) -> Vec<DVec3> {
    read_cube(gpu, image)
        .unwrap()
        .faces
        .iter()
        .flat_map(|f| f.iter().map(|v| v.as_dvec3()))
        .collect()
}

#[test]
fn the_walk_is_the_cpu_cut_and_within_its_bound_of_the_brute_force() {
    for (name, env) in [("tiny sun", tiny_sun()), ("signed", signed())] {
        let pyramid = Pyramid::new(&env);
        let mean = pyramid.mean_abs_radiance();
        common::with_gpu(|gpu| {
            let filter = IrradianceFilter::new(gpu).unwrap();
            let mut largest_bound = 0.0f64;
            for resolution in [3u32, 8, 18] {
                let tree = pyramid.walk_tree(resolution);
                // The tiny sun takes the `positive` variants, the signed environment the
                // others: both are checked below.
                let positive = all_positive(&walk_parts(&tree, WALK_NODES_PER_IMAGE));
                assert_eq!(positive, name == "tiny sun", "{name}");
                let dirs = cube_texel_dirs(resolution);
                let exact = brute_force_many(&env, &dirs);
                // The GPU brute force, the oracle, where it is cheap.
                let brute = (resolution <= 8).then(|| {
                    texels(
                        gpu,
                        &filter
                            .run_mode(gpu, &env, resolution, FilterMode::Exact)
                            .unwrap(),
                    )
                });
                for block in [WalkBlock::Texel, WalkBlock::Wide, WalkBlock::Wider] {
                    let options = WalkOptions {
                        block,
                        ..WalkOptions::for_resolution(resolution)
                    };
                    let walk = texels(
                        gpu,
                        &filter.run_walk(gpu, &tree, resolution, options).unwrap(),
                    );
                    let mut worst = 0.0f64;
                    for (k, (&n, got)) in dirs.iter().zip(&walk).enumerate() {
                        let (cut, bound) = tree.irradiance(n);
                        largest_bound = largest_bound.max((bound / mean).max_element());
                        let who = format!("{name}, {resolution}², {block:?}, texel {k}");
                        // The same sum as the CPU walk of the cut, up to f32 rounding.
                        let off = (*got - cut).abs() / mean;
                        assert!(off.max_element() < 2e-5, "{who}: {got} vs the cut's {cut}");
                        // Within the cut's bound of the exact value (and the bound within
                        // the tolerance).
                        let err = (*got - exact[k]).abs();
                        let slack = 2e-5 * mean;
                        assert!(
                            (err - bound - slack).max_element() <= 0.0,
                            "{who}: {got} vs exact {} ± {bound}",
                            exact[k]
                        );
                        assert!((bound - CUT_TOLERANCE * mean).max_element() <= 1e-12);
                        if let Some(brute) = &brute {
                            let e = (*got - brute[k]).abs() - bound - slack;
                            assert!(e.max_element() <= 0.0, "{who}: vs GPU brute force");
                        }
                        worst = worst.max(((*got - exact[k]).abs() / mean).max_element());
                    }
                    eprintln!("{name} {resolution}² {block:?}: max error / mean {worst:.2e}");
                }
                if let Some(brute) = &brute {
                    // The oracle itself is the f64 quadrature up to f32 rounding.
                    for (b, e) in brute.iter().zip(&exact) {
                        assert!(((*b - *e).abs() / mean).max_element() < 2e-5);
                    }
                }
            }
            // The horizon cuts nodes the cut keeps whole: the walk is not the brute force.
            // (The small signed environment's cut is every sample.)
            assert!(largest_bound > 0.0 || name == "signed", "{name}");
        });
    }
}

#[test]
fn a_walk_resumed_over_dispatches_and_split_over_images_sums_the_same() {
    let env = tiny_sun();
    let pyramid = Pyramid::new(&env);
    let mean = pyramid.mean_abs_radiance();
    let resolution = 7;
    let tree = pyramid.walk_tree(resolution);
    common::with_gpu(|gpu| {
        let filter = IrradianceFilter::new(gpu).unwrap();
        for block in [WalkBlock::Texel, WalkBlock::Wide, WalkBlock::Wider] {
            let run = |steps, nodes_per_image| {
                let options = WalkOptions {
                    steps,
                    block,
                    nodes_per_image,
                };
                texels(
                    gpu,
                    &filter.run_walk(gpu, &tree, resolution, options).unwrap(),
                )
            };
            let whole = run(WALK_STEPS, WALK_NODES_PER_IMAGE);
            // 5 nodes per dispatch: hundreds of dispatches; 300 nodes per image: many
            // images, some subtrees left out for their children.
            for (steps, per_image) in [(5, WALK_NODES_PER_IMAGE), (WALK_STEPS, 300), (5, 300)] {
                let got = run(steps, per_image);
                for (a, b) in got.iter().zip(&whole) {
                    assert!(
                        ((*a - *b).abs() / mean).max_element() < 1e-5,
                        "{block:?}, steps {steps}, {per_image} per image: {a} vs {b}"
                    );
                }
            }
        }
    });
}
