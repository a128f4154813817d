//! `ambit study --scene SCENE --probes`: what probe volumes buy, graded against the truth.
//!
//! For a scene with `[ambient.probes]` (its box and bounce count), on one device:
//! - **the truth** ([`crate::truth`]) of the scene's frame at [`ProbeStudyConfig::width`]
//!   (the scene's aspect), the reference for every row;
//! - **probe rows**: every grid-capable model × a ladder of probe counts (1, 2³, 4³, 8³ and the
//!   scene's own) × capture resolution (and the cubemap model with one probe), each baked
//!   on the GPU (the renderer's forward pass, as `ambit bake`; with one bounce the captures
//!   are shared by the models and only the fits differ); `bake_ms` = capture + fit;
//! - **global rows**: every study setting fitted to the capture taken at the camera (what a
//!   user without probes would do), `bake_ms` = that capture + the fit;
//! - **error**: the ambient term `l_A(x, n)·m_A` at every covered pixel of the frame (the
//!   reference raster's points, the volume or model evaluated on the CPU exactly as the
//!   reference shades) against the truth's `(E_ind/π)·m_A`: relative RMSE over the pixels'
//!   channels and the largest absolute error;
//! - **cost**: the forward pass's GPU time at the frame's size (RGBA16F), every row and the
//!   floor variant in the bench's interleaved rounds ([`crate::bench::run`]), with the
//!   medians of the per-round ratios to the floor and to the global constant row; `bytes`
//!   of the parameters on the GPU (a `vec4` per slot per probe, or the cube's texels).
#![forbid(unsafe_code)]

use std::time::Instant;

use glam::Vec3;
use serde::Serialize;

use super::{ms_since, Progress};
use crate::bench::{self, BenchCase, BenchConfig};
use crate::frame::{Frame, PngCompression};
use crate::lighting::auto::{Setting, CUBE_TEXEL_BYTES};
use crate::lighting::pyramid::Pyramid;
use crate::lighting::util::parallel_map;
use crate::lighting::volume::{grid_capable, slot_count};
use crate::lighting::{sh, AmbientKind, AmbientModel, Environment, ProbeGrid, ProbeVolume};
use crate::probes::bake::{ambient_of, reduce};
use crate::reference::{surfaces, ReferenceOptions, SurfacePoint};
use crate::render::{FrameOptions, RenderError, Renderer, ShaderSelection, TargetFormat};
use crate::scene::{Ambient, ProbeBake, Scene};
use crate::stats::{median, Summary};
use crate::truth::{self, TruthOptions};

/// What the probe study measures and how long.
#[derive(Clone, Debug)]
pub struct ProbeStudyConfig {
    /// The ladder of probe counts (the scene's own is added).
    pub counts: Vec<[u32; 3]>,
    /// Capture face sizes.
    pub resolutions: Vec<u32>,
    /// The grid models.
    pub models: Vec<AmbientKind>,
    /// The global settings fitted to the capture at the camera.
    pub globals: Vec<Setting>,
    /// Frame width (the height keeps the scene's aspect).
    pub width: u32,
    /// Samples per pixel of the truth.
    pub samples: u32,
    /// Interleaved measured rounds and warm-up frames per case.
    pub rounds: usize,
    /// Warm-up frames per case.
    pub warmup: usize,
    /// Whether this is the `--quick` configuration (reported).
    pub quick: bool,
}

impl ProbeStudyConfig {
    /// The full probe study: captures of 8² and 32², a 320-pixel-wide frame, 256 samples,
    /// 15 rounds.
    pub fn full() -> ProbeStudyConfig {
        ProbeStudyConfig {
            counts: vec![[1, 1, 1], [2, 2, 2], [4, 4, 4], [8, 8, 8]],
            resolutions: vec![8, 32],
            models: vec![
                AmbientKind::Constant,
                AmbientKind::Hemispheric,
                AmbientKind::Sh4,
                AmbientKind::Sh9,
                AmbientKind::SixDirection,
            ],
            globals: Setting::study(),
            width: 320,
            samples: 256,
            rounds: 15,
            warmup: 2,
            quick: false,
        }
    }

    /// `--quick`: 8² captures only, a 160-pixel-wide frame, 64 samples, 4 rounds.
    pub fn quick() -> ProbeStudyConfig {
        ProbeStudyConfig {
            resolutions: vec![8],
            globals: vec![
                Setting::Constant,
                Setting::Hemispheric,
                Setting::Sh4,
                Setting::Sh9,
                Setting::SixDirection,
                Setting::Cubemap(16),
            ],
            width: 160,
            samples: 64,
            rounds: 4,
            warmup: 1,
            quick: true,
            ..ProbeStudyConfig::full()
        }
    }
}

/// One row: a probe volume or a global model, its error against the truth and its cost.
#[derive(Clone, Debug, Serialize)]
pub struct ProbeRow {
    /// `"probes"` or `"global"`.
    pub kind: &'static str,
    /// The model (`sh9`, ...) or, for a global row, the study setting (`cubemap_16`, ...).
    pub model: String,
    /// Probes per axis (`None` for a global row).
    pub counts: Option<[u32; 3]>,
    /// Capture face size.
    pub resolution: u32,
    /// Relative RMSE of the ambient term against the truth over the covered pixels.
    pub rel_rmse: f64,
    /// The same net of the truth's Monte Carlo noise ([`Grade::rel_rmse_net`]).
    pub rel_rmse_net: f64,
    /// Largest absolute error of the ambient term (linear radiance).
    pub max_error: f64,
    /// Relative mean absolute error (`Σ|error| / Σ|truth|` over the pixels' channels): less
    /// ruled by a few extreme pixels than the RMSE.
    pub rel_mae: f64,
    /// Forward-pass GPU time, ms (median, percentiles, 95% interval of the median).
    pub frame_ms: Summary,
    /// Median of the per-round ratios to the floor variant.
    pub ratio_to_floor: f64,
    /// Median of the per-round ratios to the global constant row.
    pub ratio_to_constant: f64,
    /// Capture + fit wall time, ms.
    pub bake_ms: f64,
    /// Of which the fit, ms.
    pub fit_ms: f64,
    /// Bytes of the parameters on the GPU.
    pub bytes: u64,
}

/// Everything a probe study measured.
#[derive(Clone, Debug, Serialize)]
pub struct ProbeStudyResult {
    /// Device name.
    pub device: String,
    /// Driver.
    pub driver: String,
    /// `YYYY-MM-DD`.
    pub date: String,
    /// `--quick`.
    pub quick: bool,
    /// Frame size of the errors and timings.
    pub width: u32,
    /// Frame height.
    pub height: u32,
    /// The scene's bounce count (the truth's and every bake's).
    pub bounces: u32,
    /// Truth samples per pixel.
    pub samples: u32,
    /// The truth's relative standard error of the ambient term's mean.
    pub truth_relative_std_error: f64,
    /// The relative RMSE the truth's per-pixel noise alone gives a perfect row
    /// ([`Sums::noise_floor`]).
    pub truth_noise_floor: f64,
    /// Wall time of the truth, ms.
    pub truth_ms: f64,
    /// Measured rounds.
    pub rounds: usize,
    /// The floor variant's forward time.
    pub floor: Summary,
    /// The rows, probes first.
    pub rows: Vec<ProbeRow>,
}

/// A row before its timing.
struct Pending {
    kind: &'static str,
    model: String,
    counts: Option<[u32; 3]>,
    resolution: u32,
    grade: Grade,
    bake_ms: f64,
    fit_ms: f64,
    bytes: u64,
    ambient: Ambient,
}

/// Sums of a row's error over the covered pixels' channels, [`Sums::grade`] turns them into
/// the row's figures.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sums {
    /// `Σ (got − truth)²`.
    pub err: f64,
    /// `Σ truth²`.
    pub norm: f64,
    /// `Σ σ²`, the truth's estimated variance (its per-pixel standard errors squared).
    pub noise: f64,
    /// `max |got − truth|`.
    pub max: f64,
    /// `Σ |got − truth|`.
    pub abs: f64,
    /// `Σ |truth|`.
    pub total: f64,
}

/// A row's error against the truth (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grade {
    /// `sqrt(Σ(got − truth)² / Σ truth²)`: against the truth as traced, noise included.
    pub rel_rmse: f64,
    /// The same net of the truth's Monte Carlo noise: `sqrt(max(0, Σ(got − truth)² − Σσ²) /
    /// (Σ truth² − Σσ²))`. The truth of a pixel is an estimate `t + ε` with `E[ε²] = σ²`, so
    /// `E[(got − t − ε)²] = (got − t)² + σ²` and `E[(t + ε)²] = t² + σ²`: subtracting `Σσ²`
    /// from both sums removes the noise's share. σ comes from the per-pixel sample variance,
    /// an over-estimate for stratified samples, so this errs low.
    pub rel_rmse_net: f64,
    /// Largest absolute error.
    pub max_error: f64,
    /// `Σ|got − truth| / Σ|truth|`.
    pub rel_mae: f64,
}

impl Sums {
    /// Adds one pixel: the row's term `got`, the truth's `want` and its standard error `std`.
    pub fn add(&mut self, got: glam::DVec3, want: glam::DVec3, std: glam::DVec3) {
        let d = got - want;
        self.err += d.length_squared();
        self.norm += want.length_squared();
        self.noise += std.length_squared();
        self.max = self.max.max(d.abs().max_element());
        self.abs += d.abs().element_sum();
        self.total += want.abs().element_sum();
    }

    /// The sums of two sets of pixels.
    pub fn merge(self, o: Sums) -> Sums {
        Sums {
            err: self.err + o.err,
            norm: self.norm + o.norm,
            noise: self.noise + o.noise,
            max: self.max.max(o.max),
            abs: self.abs + o.abs,
            total: self.total + o.total,
        }
    }

    /// The figures ([`Grade`]).
    pub fn grade(&self) -> Grade {
        let tiny = f64::MIN_POSITIVE;
        Grade {
            rel_rmse: (self.err / self.norm.max(tiny)).sqrt(),
            rel_rmse_net: ((self.err - self.noise).max(0.0) / (self.norm - self.noise).max(tiny))
                .sqrt(),
            max_error: self.max,
            rel_mae: self.abs / self.total.max(tiny),
        }
    }

    /// The relative RMSE that the truth's noise alone gives a perfect row:
    /// `sqrt(Σσ² / (Σ truth² − Σσ²))`.
    pub fn noise_floor(&self) -> f64 {
        (self.noise / (self.norm - self.noise).max(f64::MIN_POSITIVE)).sqrt()
    }
}

/// The ambient term's error against the truth over the covered pixels ([`Sums`]; `truth_std`
/// the truth's per-pixel standard errors of the term).
pub fn grade(
    points: &[Option<SurfacePoint>],
    scene: &Scene,
    truth_term: &[Vec3],
    truth_std: &[Vec3],
    l_a: impl Fn(&SurfacePoint) -> Vec3 + Sync,
) -> Sums {
    let rows: Vec<Sums> = parallel_map(&(0..points.len()).collect::<Vec<_>>(), |&p| {
        let mut sums = Sums::default();
        if let Some(s) = &points[p] {
            let m_a = scene.objects[s.object as usize]
                .material
                .ambient_color()
                .as_dvec3();
            sums.add(
                l_a(s).as_dvec3() * m_a,
                truth_term[p].as_dvec3(),
                truth_std[p].as_dvec3(),
            );
        }
        sums
    });
    rows.into_iter().fold(Sums::default(), Sums::merge)
}

/// Bytes of a volume's parameters on the GPU: a `vec4` per slot per probe; a one-probe
/// cubemap its cube's texels.
pub fn volume_bytes(volume: &ProbeVolume) -> u64 {
    match volume.probes.first() {
        Some(AmbientModel::Cubemap(c)) => 6 * u64::from(c.size).pow(2) * CUBE_TEXEL_BYTES,
        _ => (volume.probes.len() * slot_count(volume.kind()) * 16) as u64,
    }
}

/// Runs the probe study (module docs) of `scene`, which must hold `[ambient.probes]`.
pub fn run(
    renderer: &mut Renderer,
    scene: &Scene,
    config: &ProbeStudyConfig,
    date: &str,
    progress: Progress<'_>,
) -> Result<ProbeStudyResult, RenderError> {
    let Ambient::Bake(own) = &scene.ambient else {
        return Err(RenderError::Unsupported(
            "study --probes needs a scene with [ambient.probes] to bake (its box and bounces)"
                .into(),
        ));
    };
    let own = own.clone();
    let mut frame_scene = scene.clone();
    frame_scene.width = config.width.max(1);
    frame_scene.height = ((f64::from(config.width) * f64::from(scene.height)
        / f64::from(scene.width))
    .round() as u32)
        .max(1);
    let mut ladder = config.counts.clone();
    if !ladder.contains(&own.grid.counts) {
        ladder.push(own.grid.counts);
    }
    let models: Vec<AmbientKind> = config
        .models
        .iter()
        .copied()
        .filter(|k| grid_capable(*k))
        .collect();
    let bakes = ladder.len() * config.resolutions.len();
    let cases = bakes * (models.len() + 1) + config.globals.len() + 1;
    let total = 2 + bakes + cases * (1 + config.warmup + config.rounds + 1);
    let mut done = 0;

    progress(done, total, "tracing the truth");
    let t = Instant::now();
    let truth = truth::render(
        &frame_scene,
        &TruthOptions::for_scene(&frame_scene, config.samples),
    )
    .map_err(|e| RenderError::Unsupported(format!("the truth: {e}")))?;
    let truth_ms = ms_since(t);
    let points = surfaces(&frame_scene, &ReferenceOptions::default())
        .map_err(|e| RenderError::Unsupported(e.to_string()))?;
    done += 1;

    let capture_options = FrameOptions {
        selection: ShaderSelection::Specialized,
        format: TargetFormat::Rgba32F,
    };
    let bake = |renderer: &mut Renderer, b: &ProbeBake| {
        crate::probes::bake(scene, b, |face| -> Result<Frame, RenderError> {
            renderer.render_with(face, &capture_options)?;
            renderer.frame()
        })
        .map_err(|e| RenderError::Bake(Box::new(e)))
    };
    let mut pending = Vec::new();
    for &counts in &ladder {
        for &resolution in &config.resolutions {
            progress(
                done,
                total,
                &format!(
                    "baking {}x{}x{} probes at {resolution}²",
                    counts[0], counts[1], counts[2]
                ),
            );
            let grid = ProbeGrid {
                min: own.grid.min,
                max: own.grid.max,
                counts,
            };
            let mut kinds = models.clone();
            if counts == [1, 1, 1] {
                kinds.push(AmbientKind::Cubemap);
            }
            // One bounce: every model sees the same captures; more: each its own bake.
            let shared = if own.bounces == 1 {
                let out = bake(
                    renderer,
                    &ProbeBake {
                        kind: kinds[0],
                        grid,
                        resolution,
                        bounces: 1,
                        environment: own.environment.clone(),
                        search: None,
                    },
                )?;
                Some((out.captures, out.capture_ms))
            } else {
                None
            };
            for &kind in &kinds {
                let (volume, capture_ms, fit_ms) = match &shared {
                    Some((captures, capture_ms)) => {
                        let t = Instant::now();
                        let probes = parallel_map(captures, |c| reduce(c, kind))
                            .into_iter()
                            .collect::<Result<Vec<_>, _>>()
                            .map_err(|e| RenderError::Unsupported(e.to_string()))?;
                        (ProbeVolume { grid, probes }, *capture_ms, ms_since(t))
                    }
                    None => {
                        let out = bake(
                            renderer,
                            &ProbeBake {
                                kind,
                                grid,
                                resolution,
                                bounces: own.bounces,
                                environment: own.environment.clone(),
                                search: None,
                            },
                        )?;
                        (out.baked.volume, out.capture_ms, out.fit_ms)
                    }
                };
                let g = grade(
                    &points,
                    &frame_scene,
                    &truth.term,
                    &truth.term_std_error,
                    |s| volume.eval(s.position.as_vec3(), s.normal.as_vec3()),
                )
                .grade();
                pending.push(Pending {
                    kind: "probes",
                    model: kind.name().to_string(),
                    counts: Some(counts),
                    resolution,
                    grade: g,
                    bake_ms: capture_ms + fit_ms,
                    fit_ms,
                    bytes: volume_bytes(&volume),
                    ambient: ambient_of(&volume),
                });
            }
            done += 1;
        }
    }

    progress(done, total, "the capture at the camera and the global fits");
    let camera = scene.camera.position;
    let at_camera = ProbeBake {
        kind: AmbientKind::Constant,
        grid: ProbeGrid {
            min: camera - Vec3::splat(1e-3),
            max: camera + Vec3::splat(1e-3),
            counts: [1, 1, 1],
        },
        resolution: own.resolution,
        bounces: own.bounces,
        environment: own.environment.clone(),
        search: None,
    };
    let out = bake(renderer, &at_camera)?;
    let env = Environment::from_cubemap(&out.captures[0]);
    let t = Instant::now();
    let pyramid = Pyramid::new(&env);
    let radiance_sh = sh::project(&env);
    let shared_ms = ms_since(t);
    for &setting in &config.globals {
        let t = Instant::now();
        let model = setting
            .fit(&env, &pyramid, &radiance_sh)
            .map_err(|e| RenderError::Unsupported(format!("{setting}: {e}")))?;
        let fit_ms = shared_ms + ms_since(t);
        let g = grade(
            &points,
            &frame_scene,
            &truth.term,
            &truth.term_std_error,
            |s| model.eval(s.normal.as_vec3()),
        )
        .grade();
        pending.push(Pending {
            kind: "global",
            model: setting.name(),
            counts: None,
            resolution: own.resolution,
            grade: g,
            bake_ms: out.capture_ms + fit_ms,
            fit_ms,
            bytes: setting.bytes(),
            ambient: Ambient::Model(model),
        });
    }
    done += 1;

    let mut cases: Vec<BenchCase> = pending
        .iter()
        .map(|p| {
            let mut s = frame_scene.clone();
            s.ambient = p.ambient.clone();
            BenchCase {
                scene_name: format!("{} {:?} {}", p.model, p.counts, p.resolution),
                scene: s,
                options: FrameOptions {
                    selection: ShaderSelection::Specialized,
                    format: TargetFormat::Rgba16F,
                },
            }
        })
        .collect();
    let mut floor_scene = frame_scene.clone();
    floor_scene.ambient = Ambient::Model(AmbientModel::None);
    cases.push(BenchCase {
        scene_name: "floor".into(),
        scene: floor_scene,
        options: FrameOptions {
            selection: ShaderSelection::Floor,
            format: TargetFormat::Rgba16F,
        },
    });
    let bench_config = BenchConfig {
        frames: config.rounds,
        warmup: config.warmup,
        io_repeats: 1,
        png: PngCompression::Fast,
    };
    let results = bench::run(renderer, &cases, &bench_config, &mut |d, _| {
        progress(done + d, total, "timing the forward pass")
    })?;
    let forward = |k: usize| -> Vec<f64> {
        results[k]
            .pass_ms
            .iter()
            .find(|(n, _)| *n == "forward")
            .map(|(_, v)| v.clone())
            .unwrap_or_default()
    };
    let ratio = |a: &[f64], b: &[f64]| -> f64 {
        let r: Vec<f64> = a.iter().zip(b).map(|(x, y)| x / y).collect();
        if r.is_empty() {
            f64::NAN
        } else {
            median(&r)
        }
    };
    let floor_times = forward(cases.len() - 1);
    let constant_times = pending
        .iter()
        .position(|p| p.kind == "global" && p.model == "constant")
        .map(forward)
        .unwrap_or_default();
    let rows = pending
        .into_iter()
        .enumerate()
        .map(|(k, p)| {
            let times = forward(k);
            ProbeRow {
                kind: p.kind,
                model: p.model,
                counts: p.counts,
                resolution: p.resolution,
                rel_rmse: p.grade.rel_rmse,
                rel_rmse_net: p.grade.rel_rmse_net,
                max_error: p.grade.max_error,
                rel_mae: p.grade.rel_mae,
                frame_ms: Summary::of(&times),
                ratio_to_floor: ratio(&times, &floor_times),
                ratio_to_constant: ratio(&times, &constant_times),
                bake_ms: p.bake_ms,
                fit_ms: p.fit_ms,
                bytes: p.bytes,
            }
        })
        .collect();
    progress(total, total, "done");
    let info = renderer.gpu().info();
    Ok(ProbeStudyResult {
        device: info.name.clone(),
        driver: info.driver.clone(),
        date: date.to_string(),
        quick: config.quick,
        width: frame_scene.width,
        height: frame_scene.height,
        bounces: own.bounces,
        samples: config.samples,
        truth_relative_std_error: truth.term_relative_std_error(),
        truth_noise_floor: grade(
            &points,
            &frame_scene,
            &truth.term,
            &truth.term_std_error,
            |_| Vec3::ZERO,
        )
        .noise_floor(),
        truth_ms,
        rounds: config.rounds,
        floor: Summary::of(&floor_times),
        rows,
    })
}

/// `study.json` of a probe study: the result as it is, rows with `frame_ms_median` and
/// `frame_ms_ci95` spelled out.
pub fn json(study: &ProbeStudyResult) -> serde_json::Value {
    let rows: Vec<serde_json::Value> = study
        .rows
        .iter()
        .map(|r| {
            serde_json::json!({
                "kind": r.kind,
                "model": r.model,
                "counts": r.counts,
                "resolution": r.resolution,
                "rel_rmse": r.rel_rmse,
                "rel_rmse_net": r.rel_rmse_net,
                "max_error": r.max_error,
                "rel_mae": r.rel_mae,
                "frame_ms_median": r.frame_ms.median,
                "frame_ms_p10": r.frame_ms.p10,
                "frame_ms_p90": r.frame_ms.p90,
                "frame_ms_ci95": [r.frame_ms.ci95.0, r.frame_ms.ci95.1],
                "ratio_to_floor": r.ratio_to_floor,
                "ratio_to_constant": r.ratio_to_constant,
                "bake_ms": r.bake_ms,
                "fit_ms": r.fit_ms,
                "bytes": r.bytes,
            })
        })
        .collect();
    serde_json::json!({
        "study": "probes",
        "device": study.device,
        "driver": study.driver,
        "date": study.date,
        "quick": study.quick,
        "width": study.width,
        "height": study.height,
        "bounces": study.bounces,
        "truth": {
            "samples": study.samples,
            "relative_std_error": study.truth_relative_std_error,
            "noise_floor": study.truth_noise_floor,
            "ms": study.truth_ms,
        },
        "rounds": study.rounds,
        "floor_ms_median": study.floor.median,
        "rows": rows,
    })
}

/// The counts of a row as `4x4x4` (`global` for a global row).
pub fn counts_name(counts: Option<[u32; 3]>) -> String {
    counts.map_or("global".into(), |[x, y, z]| format!("{x}x{y}x{z}"))
}

/// `study.md` of a probe study: one table, rows by error.
pub fn markdown(study: &ProbeStudyResult) -> String {
    let mut rows: Vec<&ProbeRow> = study.rows.iter().collect();
    rows.sort_by(|a, b| a.rel_rmse.total_cmp(&b.rel_rmse));
    let mut s = format!(
        "# Probe study ({}, {})\n\nFrame {}x{}, {} bounce(s); truth {} samples per pixel \
         (standard error of the ambient mean {:.3} %, {:.0} ms; its per-pixel noise alone gives \
         a perfect row a relative RMSE of {:.4}); forward pass on {} ({}), \
         {} interleaved rounds; floor {:.3} ms.\n\n\
         | model | counts | capture | rel. RMSE vs truth | net of truth noise | rel. mean abs. error | max error | forward ms (95% CI) | × floor | × constant | bake ms | bytes |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
        study.date,
        if study.quick { "quick" } else { "full" },
        study.width,
        study.height,
        study.bounces,
        study.samples,
        100.0 * study.truth_relative_std_error,
        study.truth_ms,
        study.truth_noise_floor,
        study.device,
        study.driver,
        study.rounds,
        study.floor.median,
    );
    for r in rows {
        s += &format!(
            "| {} | {} | {}² | {:.4} | {:.4} | {:.4} | {:.4} | {:.3} ({:.3}–{:.3}) | {:.2} | {:.2} | {:.0} | {} |\n",
            r.model,
            counts_name(r.counts),
            r.resolution,
            r.rel_rmse,
            r.rel_rmse_net,
            r.rel_mae,
            r.max_error,
            r.frame_ms.median,
            r.frame_ms.ci95.0,
            r.frame_ms.ci95.1,
            r.ratio_to_floor,
            r.ratio_to_constant,
            r.bake_ms,
            r.bytes
        );
    }
    s
}

/// The indices of the rows no other row beats on both forward time and error.
pub fn pareto(study: &ProbeStudyResult) -> Vec<usize> {
    let r = &study.rows;
    let mut front: Vec<usize> = (0..r.len())
        .filter(|&i| {
            !r.iter().any(|q| {
                q.frame_ms.median <= r[i].frame_ms.median
                    && q.rel_rmse <= r[i].rel_rmse
                    && (q.frame_ms.median < r[i].frame_ms.median || q.rel_rmse < r[i].rel_rmse)
            })
        })
        .collect();
    front.sort_by(|&a, &b| r[a].frame_ms.median.total_cmp(&r[b].frame_ms.median));
    front
}

/// `pareto.png` of a probe study: error (log) against forward time, one colour per model,
/// circles for probe volumes (bigger for more probes), squares for global models, the
/// Pareto front in red.
#[cfg(feature = "study")]
pub fn draw(study: &ProbeStudyResult, path: &std::path::Path) -> Result<(), String> {
    use plotters::prelude::*;
    super::chart::font()?;
    let size = (900u32, 560u32);
    let err = |e: DrawingAreaErrorKind<_>| format!("{}: {e}", path.display());
    let mut names: Vec<String> = Vec::new();
    for r in &study.rows {
        if !names.contains(&r.model) {
            names.push(r.model.clone());
        }
    }
    let colour = |name: &str| {
        let i = names.iter().position(|n| n == name).unwrap_or(0);
        Palette99::pick(i).to_rgba()
    };
    let mut rgb = vec![0u8; 3 * size.0 as usize * size.1 as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (plot, legend) = root.split_horizontally(680);
        let rows = &study.rows;
        let finite = |v: f64| v.is_finite() && v > 0.0;
        let x_max = rows
            .iter()
            .map(|r| r.frame_ms.ci95.1)
            .filter(|v| finite(*v))
            .fold(0.0, f64::max)
            * 1.08;
        let x_min = rows
            .iter()
            .map(|r| r.frame_ms.ci95.0)
            .filter(|v| finite(*v))
            .fold(f64::INFINITY, f64::min)
            * 0.92;
        let (x_min, x_max) = if x_min < x_max {
            (x_min, x_max)
        } else {
            (0.0, 1.0)
        };
        let y = |v: f64| v.max(1e-4);
        let y_min = rows.iter().map(|r| y(r.rel_rmse)).fold(1.0, f64::min) / 2.0;
        let y_max = rows
            .iter()
            .map(|r| y(r.rel_rmse))
            .fold(0.0, f64::max)
            .max(y_min)
            * 2.0;
        let mut chart = ChartBuilder::on(&plot)
            .caption(
                format!(
                    "ambient term vs the truth ({}x{}, {} bounce(s))",
                    study.width, study.height, study.bounces
                ),
                ("sans-serif", 18),
            )
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(x_min..x_max, (y_min..y_max).log_scale())
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(format!(
                "forward pass GPU ms ({}x{}, rgba16f)",
                study.width, study.height
            ))
            .y_desc("relative RMSE of l_A·m_A vs the truth")
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(err)?;
        let front = pareto(study);
        chart
            .draw_series(LineSeries::new(
                front
                    .iter()
                    .map(|&i| (rows[i].frame_ms.median, y(rows[i].rel_rmse))),
                ShapeStyle::from(&RGBColor(200, 0, 0)).stroke_width(2),
            ))
            .map_err(err)?;
        for r in rows {
            let c = colour(&r.model);
            let p = (r.frame_ms.median, y(r.rel_rmse));
            match r.counts {
                Some(n) => {
                    let probes = n[0] * n[1] * n[2];
                    let radius = 3 + (probes as f64).log2().max(0.0) as i32 / 2;
                    chart
                        .draw_series(std::iter::once(Circle::new(p, radius, c.filled())))
                        .map_err(err)?;
                }
                None => {
                    chart
                        .draw_series(std::iter::once(Cross::new(p, 5, c.stroke_width(2))))
                        .map_err(err)?;
                }
            }
        }
        legend
            .draw(&Text::new(
                "circles: probes (size: count); crosses: global",
                (4, 16),
                ("sans-serif", 12),
            ))
            .map_err(err)?;
        for (i, name) in names.iter().enumerate() {
            let yy = 44 + 22 * i as i32;
            legend
                .draw(&Circle::new((14, yy), 5, colour(name).filled()))
                .map_err(err)?;
            legend
                .draw(&Text::new(name.clone(), (28, yy - 8), ("sans-serif", 14)))
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    let image = crate::frame::DisplayImage {
        width: size.0,
        height: size.1,
        rgb,
    };
    let png = image
        .encode_png(PngCompression::Default)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    std::fs::write(path, png).map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;

    /// A truth of known noise: `t + ε`, ε uniform in `[−a, a]` per channel (σ = a/√3, which
    /// is the standard error the truth reports). A perfect row grades at the noise floor
    /// raw and near 0 net of it; a row 10 % high grades near 0.1 net.
    #[test]
    fn the_grade_net_of_the_truth_s_noise_recovers_the_noiseless_error() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let (mut perfect, mut high) = (Sums::default(), Sums::default());
        let n = 40_000;
        for i in 0..n {
            let t = DVec3::splat(0.2 + 0.8 * (i as f64 / n as f64));
            let a = 0.5 * t;
            let noisy = t + DVec3::new(uniform(), uniform(), uniform()) * a;
            let std = a / 3f64.sqrt();
            perfect.add(t, noisy, std);
            high.add(1.1 * t, noisy, std);
        }
        let (p, h) = (perfect.grade(), high.grade());
        // σ² = t²/12, so the floor is sqrt(Σσ² / Σt²) = sqrt(1/12), and the perfect row's raw
        // error sqrt(Σε² / Σ(t + ε)²) = sqrt(1/13).
        let floor = (1.0f64 / 12.0).sqrt();
        assert!(
            (perfect.noise_floor() - floor).abs() < 0.01,
            "{}",
            perfect.noise_floor()
        );
        assert!((p.rel_rmse - (1.0f64 / 13.0).sqrt()).abs() < 0.01, "{p:?}");
        assert!(p.rel_rmse_net < 0.03, "{p:?}");
        assert!((h.rel_rmse_net - 0.1).abs() < 0.01, "{h:?}");
        assert!(h.rel_rmse > 0.25, "{h:?}");
    }
}
