//! `ambit study`: what accuracy costs in time. For each environment and each
//! [`Setting`], in one run on one device:
//! - **accuracy** of `l_A` against the exact `E/π` on the fit report's normals (the same
//!   [`Reference`] and [`FitReport`] as `ambient fit` and the tests: one implementation);
//! - **image error** of a frame of the standard scene against the same frame lit by the exact
//!   irradiance: the reference frame samples an exact irradiance cube of face
//!   [`StudyConfig::reference_resolution`], whose own error against `E/π` is reported
//!   beside it ([`EnvironmentResult::reference_error`]);
//! - **cost**: GPU time of the forward pass (timestamps) per size and colour target, measured
//!   by the bench's interleaved rounds ([`crate::bench::run`]), with its ratio to the floor
//!   variant and to constant ambient per round; the static cost of the model's term; the
//!   preparation time (fit on the CPU; for cubemaps also the GPU filter); the bytes of its
//!   parameters or texture.
//!
//! Shading cost does not depend on the environment's values (the same shader and texture
//! size), so frame times are measured once per setting, on the first environment's fits, and
//! shared by every environment's rows.
//!
//! Drawing (`chart::draw`, `strips`) needs the `study` feature (plotters); measuring and
//! the reports do not.
#![forbid(unsafe_code)]

pub mod chart;
pub mod environments;
pub mod probes;
pub mod report;
#[cfg(feature = "study")]
pub mod strips;

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use serde::Serialize;

use crate::bench::{self, BenchCase, BenchConfig};
use crate::frame::{DisplayImage, PngCompression};
use crate::lighting::auto::Setting;
use crate::lighting::fit::{FitOptions, FitReport, Reference};
use crate::lighting::pyramid::Pyramid;
use crate::lighting::{irradiance, sh, AmbientModel};
use crate::render::irradiance::IrradianceFilter;
use crate::render::{FrameOptions, RenderError, Renderer, ShaderSelection, TargetFormat};
use crate::scene::{Ambient, Scene};
use crate::stats::{median, Summary};

pub use environments::StudyEnvironment;

/// The standard scene: five matte spheres on a floor, one directional light.
pub const STANDARD_SCENE: &str = include_str!("../../samples/scenes/study.toml");

/// The standard scene, parsed ([`STANDARD_SCENE`]).
pub fn standard_scene() -> Scene {
    crate::scene::parse_scene(
        STANDARD_SCENE,
        Path::new("samples/scenes/study.toml"),
        Path::new("."),
    )
    .and_then(|desc| desc.resolve())
    .expect("the built-in study scene parses")
}

/// What to measure and how long.
#[derive(Clone, Debug)]
pub struct StudyConfig {
    pub settings: Vec<Setting>,
    pub formats: Vec<TargetFormat>,
    /// Frame sizes of the timings (the first is the chart's).
    pub sizes: Vec<(u32, u32)>,
    /// Interleaved measured rounds and warm-up frames per case.
    pub rounds: usize,
    pub warmup: usize,
    /// Size of the image-error frames.
    pub image_size: (u32, u32),
    /// Face size of the exact irradiance cube the reference frame samples.
    pub reference_resolution: u32,
}

impl StudyConfig {
    /// The full study: 1920×1080 and 512×512, 15 rounds, 640×360 image-error frames.
    pub fn full() -> StudyConfig {
        StudyConfig {
            settings: Setting::study(),
            formats: vec![
                TargetFormat::Rgba8Srgb,
                TargetFormat::Rgba16F,
                TargetFormat::Rgba32F,
            ],
            sizes: vec![(1920, 1080), (512, 512)],
            rounds: 15,
            warmup: 2,
            image_size: (640, 360),
            reference_resolution: 256,
        }
    }

    /// `--quick`: small frames, few rounds (for CI).
    pub fn quick() -> StudyConfig {
        StudyConfig {
            sizes: vec![(320, 180), (128, 128)],
            rounds: 4,
            warmup: 1,
            image_size: (160, 90),
            reference_resolution: 64,
            ..StudyConfig::full()
        }
    }
}

/// Accuracy and preparation of one setting on one environment.
#[derive(Clone, Debug, Serialize)]
pub struct SettingResult {
    #[serde(serialize_with = "setting_name")]
    pub setting: Setting,
    pub report: FitReport,
    /// CPU time of the fit (with the shared pyramid and SH projection already built).
    pub prepare_cpu_ms: f64,
    /// Wall time of the GPU irradiance filter (exact cubemap settings only).
    pub prepare_gpu_ms: Option<f64>,
    /// Image error per colour target, in the order of [`StudyConfig::formats`].
    pub image: Vec<ImageError>,
}

/// A frame against the exact-irradiance frame, in 8-bit sRGB codes.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ImageError {
    #[serde(serialize_with = "format_name")]
    pub format: TargetFormat,
    pub max_code_error: u8,
    pub mean_code_error: f64,
    /// PSNR over the RGB codes, dB; `None` when the frames are identical.
    pub psnr_db: Option<f64>,
}

/// One environment's results.
#[derive(Clone, Debug, Serialize)]
pub struct EnvironmentResult {
    pub name: String,
    pub source: String,
    pub samples: usize,
    /// Time to build the pyramid, project SH and evaluate the exact `E/π` on the report normals.
    pub reference_ms: f64,
    /// Error of the reference frame's irradiance cube against the exact `E/π`.
    pub reference_error: FitReport,
    pub settings: Vec<SettingResult>,
}

/// GPU time of one setting at one size and target.
#[derive(Clone, Debug, Serialize)]
pub struct Timing {
    #[serde(serialize_with = "setting_name")]
    pub setting: Setting,
    #[serde(serialize_with = "format_name")]
    pub format: TargetFormat,
    pub width: u32,
    pub height: u32,
    /// The fragment variant that ran.
    pub variant: &'static str,
    /// Forward-pass GPU time, ms.
    pub forward: Summary,
    /// Medians of the per-round ratios to the floor variant and to constant ambient.
    pub ratio_to_floor: f64,
    pub ratio_to_constant: f64,
    /// Static cost of the whole fragment shader and of the model's term (weighted SPIR-V
    /// instructions, `vk::spirv_cost`).
    pub shader_static_cost: u32,
    pub static_cost: u32,
    /// Settings at the same size and target whose intervals overlap this one's.
    pub indistinguishable_from: Vec<String>,
}

/// Everything a study measured.
#[derive(Clone, Debug, Serialize)]
pub struct StudyResult {
    pub device: String,
    pub driver: String,
    pub date: String,
    pub quick: bool,
    pub rounds: usize,
    pub image_size: (u32, u32),
    pub reference_resolution: u32,
    pub environments: Vec<EnvironmentResult>,
    pub timings: Vec<Timing>,
    /// Floor-variant forward time per (format, width, height).
    pub floor: Vec<(String, u32, u32, Summary)>,
}

fn setting_name<S: serde::Serializer>(s: &Setting, ser: S) -> Result<S::Ok, S::Error> {
    ser.serialize_str(&s.name())
}

fn format_name<S: serde::Serializer>(f: &TargetFormat, ser: S) -> Result<S::Ok, S::Error> {
    ser.serialize_str(f.name())
}

/// Progress: `(step done, steps in all, what is running)`.
pub type Progress<'p> = &'p mut dyn FnMut(usize, usize, &str);

fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Runs the study (module docs) on `renderer`.
pub fn run(
    renderer: &mut Renderer,
    scene: &Scene,
    environments: &[StudyEnvironment],
    config: &StudyConfig,
    date: &str,
    progress: Progress<'_>,
) -> Result<StudyResult, RenderError> {
    assert!(!environments.is_empty(), "a study needs an environment");
    let per_env = config.settings.len() * (1 + config.formats.len()) + 1;
    let timing_cases = config.sizes.len() * config.formats.len() * (config.settings.len() + 1);
    let total =
        environments.len() * per_env + timing_cases * (1 + config.warmup + config.rounds + 1);
    let mut done = 0;
    let filter = IrradianceFilter::new(renderer.gpu())?;
    let mut env_results = Vec::new();
    let mut first_models: Vec<(Setting, AmbientModel)> = Vec::new();
    for study_env in environments {
        let env = &study_env.environment;
        progress(done, total, &format!("{}: exact E/π", study_env.name));
        let t = Instant::now();
        let pyramid = Pyramid::new(env);
        let reference = Reference::from_pyramid(&pyramid, FitOptions::default().report_normals);
        let radiance_sh = sh::project(env);
        let reference_ms = ms_since(t);
        let exact_cube = irradiance::irradiance_cubemap_of(&pyramid, config.reference_resolution);
        let exact_model = AmbientModel::Cubemap(Arc::new(exact_cube));
        let reference_error = reference.report(&exact_model);
        let exact_frame = image_of(renderer, scene, config, &exact_model, TargetFormat::Rgba32F)?;
        done += 1;
        let mut settings = Vec::new();
        for &setting in &config.settings {
            progress(done, total, &format!("{}: {setting}", study_env.name));
            let t = Instant::now();
            let model = setting
                .fit(env, &pyramid, &radiance_sh)
                .map_err(|e| RenderError::Unsupported(format!("{}: {e}", study_env.name)))?;
            let prepare_cpu_ms = ms_since(t);
            let prepare_gpu_ms = match setting {
                Setting::Cubemap(r) => {
                    let t = Instant::now();
                    let cube = filter.run(renderer.gpu(), env, r)?;
                    let ms = ms_since(t);
                    drop(cube);
                    Some(ms)
                }
                _ => None,
            };
            let report = reference.report(&model);
            done += 1;
            let mut image = Vec::new();
            for &format in &config.formats {
                let frame = image_of(renderer, scene, config, &model, format)?;
                image.push(image_error(&frame, &exact_frame, format));
                done += 1;
            }
            if env_results.is_empty() {
                first_models.push((setting, model));
            }
            settings.push(SettingResult {
                setting,
                report,
                prepare_cpu_ms,
                prepare_gpu_ms,
                image,
            });
        }
        env_results.push(EnvironmentResult {
            name: study_env.name.clone(),
            source: study_env.source.clone(),
            samples: env.len(),
            reference_ms,
            reference_error,
            settings,
        });
    }
    let (timings, floor) = measure(renderer, scene, config, &first_models, &mut |d, msg| {
        progress(done + d, total, msg)
    })?;
    progress(total, total, "done");
    let info = renderer.gpu().info();
    Ok(StudyResult {
        device: info.name.clone(),
        driver: info.driver.clone(),
        date: date.to_string(),
        quick: config.sizes[0] != (1920, 1080),
        rounds: config.rounds,
        image_size: config.image_size,
        reference_resolution: config.reference_resolution,
        environments: env_results,
        timings,
        floor,
    })
}

/// `scene` at the image-error size lit by `model`, rendered into `format`, as display codes.
fn image_of(
    renderer: &mut Renderer,
    scene: &Scene,
    config: &StudyConfig,
    model: &AmbientModel,
    format: TargetFormat,
) -> Result<DisplayImage, RenderError> {
    let mut s = scene.clone();
    (s.width, s.height) = config.image_size;
    s.ambient = Ambient::Model(model.clone());
    renderer.render_with(
        &s,
        &FrameOptions {
            selection: ShaderSelection::Specialized,
            format,
        },
    )?;
    renderer.display_image()
}

/// 8-bit code differences of `a` against `exact`.
pub fn image_error(a: &DisplayImage, exact: &DisplayImage, format: TargetFormat) -> ImageError {
    let (mut max, mut sum, mut sq) = (0u8, 0.0f64, 0.0f64);
    for (x, y) in a.rgb.iter().zip(&exact.rgb) {
        let d = x.abs_diff(*y);
        max = max.max(d);
        sum += f64::from(d);
        sq += f64::from(d) * f64::from(d);
    }
    let n = a.rgb.len().max(1) as f64;
    let mse = sq / n;
    ImageError {
        format,
        max_code_error: max,
        mean_code_error: sum / n,
        psnr_db: (mse > 0.0).then(|| 10.0 * (255.0f64 * 255.0 / mse).log10()),
    }
}

/// The interleaved timings of every setting (with the first environment's models) and the
/// floor variant, per size and target.
#[allow(clippy::type_complexity)]
fn measure(
    renderer: &mut Renderer,
    scene: &Scene,
    config: &StudyConfig,
    models: &[(Setting, AmbientModel)],
    progress: &mut dyn FnMut(usize, &str),
) -> Result<(Vec<Timing>, Vec<(String, u32, u32, Summary)>), RenderError> {
    // Case k: (size, format, Some(setting) or None for the floor).
    let mut keys = Vec::new();
    let mut cases = Vec::new();
    for &(w, h) in &config.sizes {
        for &format in &config.formats {
            for entry in models.iter().map(Some).chain([None]) {
                let mut s = scene.clone();
                (s.width, s.height) = (w, h);
                let selection = match entry {
                    Some((_, model)) => {
                        s.ambient = Ambient::Model(model.clone());
                        ShaderSelection::Specialized
                    }
                    None => ShaderSelection::Floor,
                };
                keys.push(((w, h), format, entry.map(|(s, _)| *s)));
                cases.push(BenchCase {
                    scene_name: "study".into(),
                    scene: s,
                    options: FrameOptions { selection, format },
                });
            }
        }
    }
    let bench_config = BenchConfig {
        frames: config.rounds,
        warmup: config.warmup,
        io_repeats: 1,
        png: PngCompression::Fast,
    };
    let results = bench::run(renderer, &cases, &bench_config, &mut |d, _| {
        progress(d, "timing the forward pass")
    })?;
    let forward = |k: usize| -> Vec<f64> {
        results[k]
            .pass_ms
            .iter()
            .find(|(n, _)| *n == "forward")
            .map(|(_, v)| v.clone())
            .unwrap_or_default()
    };
    let find = |size, format, setting: Option<Setting>| {
        keys.iter()
            .position(|k| k.0 == size && k.1 == format && k.2 == setting)
    };
    let ratio = |a: &[f64], b: &[f64]| -> f64 {
        let r: Vec<f64> = a.iter().zip(b).map(|(x, y)| x / y).collect();
        if r.is_empty() {
            f64::NAN
        } else {
            median(&r)
        }
    };
    let mut timings: Vec<Timing> = Vec::new();
    let mut floor = Vec::new();
    for (k, &(size, format, setting)) in keys.iter().enumerate() {
        let times = forward(k);
        let Some(setting) = setting else {
            floor.push((
                format.name().to_string(),
                size.0,
                size.1,
                Summary::of(&times),
            ));
            continue;
        };
        let floor_times = find(size, format, None).map(forward).unwrap_or_default();
        let constant_times = find(size, format, Some(Setting::Constant))
            .map(forward)
            .unwrap_or_default();
        let plan = Renderer::plan(&cases[k].scene, &cases[k].options);
        let whole = crate::vk::spirv_cost::static_cost(plan.variant.module.words())
            .map_or(0, |c| c.weighted());
        timings.push(Timing {
            setting,
            format,
            width: size.0,
            height: size.1,
            variant: plan.variant.module.variant,
            forward: Summary::of(&times),
            ratio_to_floor: ratio(&times, &floor_times),
            ratio_to_constant: ratio(&times, &constant_times),
            shader_static_cost: whole,
            static_cost: setting.static_cost(),
            indistinguishable_from: Vec::new(),
        });
    }
    for i in 0..timings.len() {
        let same: Vec<String> = (0..timings.len())
            .filter(|&j| {
                j != i
                    && (timings[j].width, timings[j].height, timings[j].format)
                        == (timings[i].width, timings[i].height, timings[i].format)
                    && timings[j].forward.overlaps(&timings[i].forward)
            })
            .map(|j| timings[j].setting.name())
            .collect();
        timings[i].indistinguishable_from = same;
    }
    Ok((timings, floor))
}
