//! `model = "auto"` with `[ambient.probes]`: the bake that searches the cheapest volume within
//! the budget (the method: [`crate::lighting::auto::choose_volume`]'s module docs).
//!
//! 1. Every counts of [`counts_ladder`] (up to the table's, the densest allowed) is captured.
//!    With one bounce the captures of a grid are shared by the models (only the fits differ);
//!    with `n` bounces each model bakes its own chain of bounces, as the probe study does.
//! 2. The held-out points ([`held_out_points`]) are captured the same way: with one bounce the
//!    surfaces they see carry direct light and emission; with `n` bounces also the ambient of
//!    bounce `n − 1` of SH9 at the densest grid (the best estimate of the previous bounce the
//!    search has). Points whose captures see mostly back faces (inside geometry,
//!    [`BACK_FACE_WARNING`]) are left out.
//! 3. Every candidate is graded at the held-out points and the cheapest within budget is the
//!    bake's volume ([`BakeOutput::choice`] says why).
//!
//! The search costs the captures of every grid of the ladder plus the held-out points (for
//! the Cornell box's 4×4×4: 1 + 8 + 64 probes and 27 points, 100 captures against 64) and
//! five fits per probe.
#![forbid(unsafe_code)]

use std::sync::Arc;
use std::time::Instant;

use super::bake::{
    ambient_of, bake_model, capture_environment, capture_probe, reduce, BakeError, BakeOutput,
    BACK_FACE_WARNING,
};
use super::capture::back_face_fraction;
use crate::frame::Frame;
use crate::lighting::auto::{
    choose_volume, counts_ladder, held_out_points, AutoError, HeldOut, VOLUME_MODELS,
};
use crate::lighting::fit::{FitOptions, Reference};
use crate::lighting::util::parallel_map;
use crate::lighting::volume_file::BakedVolume;
use crate::lighting::{AmbientKind, AmbientModel, Environment, ProbeGrid, ProbeVolume};
use crate::scene::{Ambient, ProbeBake, ProbeSearch, Scene};

/// Bakes `bake` for `scene`: each probe's six faces rendered by `capture` (a scene of
/// `bake.resolution²` pixels, float frame back, alpha = coverage), reduced by [`reduce`]. With
/// a search (`model = "auto"`, [`ProbeBake::search`]) the candidates are baked and graded
/// first and the chosen volume is returned ([`search`]).
pub fn bake<E: std::error::Error + 'static>(
    scene: &Scene,
    bake: &ProbeBake,
    mut capture: impl FnMut(&Scene) -> Result<Frame, E>,
) -> Result<BakeOutput, BakeError<E>> {
    match &bake.search {
        Some(s) => search(scene, bake, s, &mut capture),
        None => bake_model(scene, bake, &mut capture),
    }
}

/// Runs the search of `bake` (module docs); `bake.kind` is not read, `bake.grid` is the
/// densest grid allowed.
pub fn search<E: std::error::Error + 'static>(
    scene: &Scene,
    bake: &ProbeBake,
    search: &ProbeSearch,
    capture: &mut dyn FnMut(&Scene) -> Result<Frame, E>,
) -> Result<BakeOutput, BakeError<E>> {
    let failed = |source: AutoError| BakeError::Search {
        file: search.file.clone(),
        source,
    };
    let fixed = |kind: AmbientKind, counts: [u32; 3], bounces: u32| ProbeBake {
        kind,
        grid: ProbeGrid {
            counts,
            ..bake.grid
        },
        bounces,
        search: None,
        ..bake.clone()
    };
    let (mut capture_ms, mut fit_ms) = (0.0, 0.0);
    // Per candidate (candidate order): its volume and the bake it comes from.
    let mut volumes: Vec<ProbeVolume> = Vec::new();
    let mut sources: Vec<Arc<BakeOutput>> = Vec::new();
    for counts in counts_ladder(bake.grid.counts) {
        if bake.bounces == 1 {
            let out = Arc::new(bake_model(
                scene,
                &fixed(AmbientKind::Constant, counts, 1),
                capture,
            )?);
            capture_ms += out.capture_ms;
            fit_ms += out.fit_ms;
            for kind in VOLUME_MODELS {
                let probes = if kind == AmbientKind::Constant {
                    out.baked.volume.probes.clone()
                } else {
                    let start = Instant::now();
                    let fitted = parallel_map(&out.captures, |c| reduce(c, kind))
                        .into_iter()
                        .enumerate()
                        .map(|(probe, m)| m.map_err(|source| BakeError::Fit { probe, source }))
                        .collect::<Result<Vec<AmbientModel>, _>>()?;
                    fit_ms += start.elapsed().as_secs_f64() * 1e3;
                    fitted
                };
                volumes.push(ProbeVolume {
                    grid: out.baked.volume.grid,
                    probes,
                });
                sources.push(out.clone());
            }
        } else {
            for kind in VOLUME_MODELS {
                let out = bake_model(scene, &fixed(kind, counts, bake.bounces), capture)?;
                capture_ms += out.capture_ms;
                fit_ms += out.fit_ms;
                volumes.push(out.baked.volume.clone());
                sources.push(Arc::new(out));
            }
        }
    }

    let (held_positions, inside): (Vec<_>, Vec<_>) = held_out_points(&bake.grid)
        .into_iter()
        .partition(|p| back_face_fraction(scene, *p, bake.resolution) <= BACK_FACE_WARNING);
    let ambient = if bake.bounces == 1 {
        Ambient::Model(AmbientModel::None)
    } else {
        let previous = bake_model(
            scene,
            &fixed(AmbientKind::Sh9, bake.grid.counts, bake.bounces - 1),
            capture,
        )?;
        capture_ms += previous.capture_ms;
        fit_ms += previous.fit_ms;
        ambient_of(&previous.baked.volume)
    };
    let environment = capture_environment(bake);
    let start = Instant::now();
    let mut held_captures = Vec::with_capacity(held_positions.len());
    for (probe, p) in held_positions.iter().enumerate() {
        let cube = capture_probe(
            scene,
            *p,
            bake.resolution,
            &ambient,
            environment.as_deref(),
            capture,
        )
        .map_err(|source| BakeError::Capture {
            probe,
            bounce: bake.bounces,
            source,
        })?;
        held_captures.push(cube);
    }
    capture_ms += start.elapsed().as_secs_f64() * 1e3;
    let start = Instant::now();
    let normals = FitOptions::default().report_normals;
    // Exact (brute force over the capture's texels): the pyramid's bounded walk is within
    // about 1e-3, as large as the budgets worth asking for.
    let references = parallel_map(&held_captures, |c| {
        Reference::new(&Environment::from_cubemap(c), normals)
    });
    let held: Vec<HeldOut> = held_positions
        .into_iter()
        .zip(references)
        .map(|(position, reference)| HeldOut {
            position,
            reference,
        })
        .collect();
    let choice = choose_volume(volumes, &held, inside.len(), search.max_error).map_err(failed)?;
    fit_ms += start.elapsed().as_secs_f64() * 1e3;
    let winner = choice
        .candidates
        .iter()
        .position(|c| c.model == choice.chosen && c.counts == choice.counts)
        .expect("the chosen volume is a candidate");
    let source = &sources[winner];
    Ok(BakeOutput {
        baked: BakedVolume {
            volume: choice.candidates[winner].volume.clone(),
            resolution: bake.resolution,
            bounces: bake.bounces,
        },
        back_faces: source.back_faces.clone(),
        captures: source.captures.clone(),
        moments: Vec::new(),
        capture_ms,
        fit_ms,
        choice: Some(Arc::new(choice)),
    })
}
