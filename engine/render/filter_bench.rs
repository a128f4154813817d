//! Measuring the irradiance filter (`ambit ambient filter`): the wall time of
//! [`IrradianceFilter::run_mode`] (pyramid, tree and GPU work, what the renderer pays) per
//! cube size and mode, the first run (the driver's shader compilation) kept apart, and each
//! cube's largest error against the brute-force quadrature in f64.
#![forbid(unsafe_code)]

use std::time::Instant;

use glam::DVec3;

use super::irradiance::{read_cube, FilterMode, IrradianceFilter};
use crate::lighting::irradiance::{brute_force_many, cube_texel_dirs};
use crate::lighting::pyramid::Pyramid;
use crate::lighting::Environment;
use crate::vk::{Gpu, VkError};

/// Texels checked against the brute force per cube: every texel up to this many, else a
/// regular subset of this many.
pub const CHECKED_TEXELS: usize = 6 * 32 * 32;

/// One measured cube.
#[derive(Clone, Debug, serde::Serialize)]
pub struct FilterMeasure {
    /// Face size.
    pub resolution: u32,
    /// `walk`, `brute` (every sample at every texel) or `cut` (every node of the cut).
    pub mode: &'static str,
    /// Environment samples.
    pub samples: usize,
    /// The first run's wall time (ms), shader compilation included.
    pub first_ms: f64,
    /// Median wall time (ms) of the runs after the first.
    pub median_ms: f64,
    /// Every run after the first (ms).
    pub runs_ms: Vec<f64>,
    /// Median CPU time of the process (user + system, every thread: lavapipe's included) of
    /// the runs after the first (ms; Linux only, 10 ms ticks): the cost that does not depend on
    /// what else the machine runs.
    pub median_cpu_ms: Option<f64>,
    /// Texels compared with the brute force.
    pub checked_texels: usize,
    /// Largest `|cube − brute force|` of `E/π` over the checked texels and channels, divided
    /// by that channel's mean radiance (the unit of [`crate::lighting::pyramid::CUT_TOLERANCE`]).
    pub max_error_over_mean: f64,
}

/// The mode's name in [`FilterMeasure::mode`].
pub fn mode_name(mode: FilterMode) -> &'static str {
    match mode {
        FilterMode::Exact => "brute",
        FilterMode::Pyramid => "cut",
        FilterMode::Walk | FilterMode::Auto => "walk",
    }
}

/// Filters `env` at each resolution in each mode `1 + runs` times and checks the last cube
/// against the brute force (module docs). `progress` hears each case before it runs.
pub fn measure(
    gpu: &Gpu,
    env: &Environment,
    resolutions: &[u32],
    modes: &[FilterMode],
    runs: usize,
    mut progress: impl FnMut(u32, FilterMode),
) -> Result<Vec<FilterMeasure>, VkError> {
    let filter = IrradianceFilter::new(gpu)?;
    let mean = Pyramid::new(env).mean_abs_radiance();
    let mut out = Vec::new();
    for &resolution in resolutions {
        let dirs = cube_texel_dirs(resolution);
        let stride = dirs.len().div_ceil(CHECKED_TEXELS).max(1);
        let checked: Vec<usize> = (0..dirs.len()).step_by(stride).collect();
        let normals: Vec<DVec3> = checked.iter().map(|&k| dirs[k]).collect();
        let exact = brute_force_many(env, &normals);
        for &mode in modes {
            progress(resolution, mode);
            let mut times = Vec::new();
            let mut cpu = Vec::new();
            let mut cube = None;
            for _ in 0..=runs {
                let (start, cpu_start) = (Instant::now(), process_cpu_ms());
                let image = filter.run_mode(gpu, env, resolution, mode)?;
                times.push(start.elapsed().as_secs_f64() * 1e3);
                cpu.push(cpu_start.zip(process_cpu_ms()).map(|(a, b)| b - a));
                cube = Some(image);
            }
            let cpu: Option<Vec<f64>> = cpu[1..].iter().copied().collect();
            let map = read_cube(gpu, cube.as_ref().expect("at least one run"))?;
            let per_face = (resolution * resolution) as usize;
            let mut worst = 0.0f64;
            for (&k, want) in checked.iter().zip(&exact) {
                let got = map.faces[k / per_face][k % per_face].as_dvec3();
                let e = (got - *want).abs() / mean.max(DVec3::splat(f64::MIN_POSITIVE));
                worst = worst.max(e.max_element());
            }
            let runs_ms = times[1..].to_vec();
            out.push(FilterMeasure {
                resolution,
                mode: mode_name(mode),
                samples: env.len(),
                first_ms: times[0],
                median_ms: if runs_ms.is_empty() {
                    times[0]
                } else {
                    crate::stats::median(&runs_ms)
                },
                runs_ms,
                median_cpu_ms: cpu
                    .filter(|c| !c.is_empty())
                    .map(|c| crate::stats::median(&c)),
                checked_texels: checked.len(),
                max_error_over_mean: worst,
            });
        }
    }
    Ok(out)
}

/// User + system CPU time of this process so far (ms), from `/proc/self/stat` (fields 14 and
/// 15, in clock ticks of 10 ms); `None` where there is no such file.
fn process_cpu_ms() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The command name (field 2) may hold spaces: count fields after its closing parenthesis.
    let rest = &stat[stat.rfind(')')? + 1..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = fields.get(11)?.parse().ok()?;
    let stime: f64 = fields.get(12)?.parse().ok()?;
    Some((utime + stime) * 10.0)
}
