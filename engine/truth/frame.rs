//! The frame with the truth: the reference's raster tells what each pixel sees, the tracer
//! estimates `E_ind/π` there, the reference's shading equation shades the pixel with it in
//! place of `l_A(x, n)` ([`crate::reference::shade_surface`]), so the frame differs from the
//! `--reference` frame in the ambient term only.
//!
//! Rows are spread over threads by [`parallel_map`] in a scrambled order (so that each
//! thread's share is spread over the image), each pixel with its own random stream: the
//! frame is a function of the scene, the sample count and the seed alone.
#![forbid(unsafe_code)]

use std::time::Instant;

use glam::{DVec3, Vec3, Vec4};

use super::bvh::SceneBvh;
use super::trace::{Pcg32, Tracer};
use super::{TruthError, TruthOptions};
use crate::frame::Frame;
use crate::lighting::util::parallel_map;
use crate::reference::{shade_surface, surfaces, SurfacePoint};
use crate::scene::Scene;

/// A frame rendered with the truth in place of the ambient term, with its statistics.
#[derive(Clone, Debug)]
pub struct TruthFrame {
    /// The frame: unclamped linear radiance, alpha = coverage (as the reference's).
    pub frame: Frame,
    /// Per pixel, the estimate of `E_ind(x, n)/π` (the truth in `l_A`'s units; zero where
    /// nothing is covered).
    pub ambient: Vec<Vec3>,
    /// Per pixel, the ambient term `(E_ind/π)·m_A` the frame holds (zero where uncovered).
    pub term: Vec<Vec3>,
    /// Per pixel, the estimated standard error of [`TruthFrame::term`] (from the samples'
    /// variance; conservative for stratified samples).
    pub term_std_error: Vec<Vec3>,
    /// Per pixel, whether an object covers it.
    pub covered: Vec<bool>,
    /// Mean of the frame's RGB over every pixel.
    pub mean: DVec3,
    /// Estimated standard error of [`TruthFrame::mean`] (only the ambient term is random).
    pub mean_std_error: DVec3,
    /// Mean of the ambient term over every pixel.
    pub term_mean: DVec3,
    /// Samples per pixel.
    pub samples: u32,
    /// Bounces traced.
    pub bounces: u32,
    /// Wall time of the BVH build, milliseconds.
    pub build_ms: f64,
    /// Wall time of the tracing, milliseconds.
    pub trace_ms: f64,
}

impl TruthFrame {
    /// The largest over the channels of `std_error / mean` of the frame's mean (0 for a
    /// frame whose mean is 0).
    pub fn relative_std_error(&self) -> f64 {
        relative(self.mean_std_error, self.mean)
    }

    /// The same relative to the mean of the ambient term alone (the stricter figure).
    pub fn term_relative_std_error(&self) -> f64 {
        relative(self.mean_std_error, self.term_mean)
    }
}

fn relative(se: DVec3, mean: DVec3) -> f64 {
    (0..3)
        .map(|c| if mean[c] > 0.0 { se[c] / mean[c] } else { 0.0 })
        .fold(0.0, f64::max)
}

/// One pixel's result: its colour, truth, term and the term's standard error.
type PixelOut = (Vec4, Vec3, Vec3, Vec3);

/// Renders `scene` with the truth (module docs).
pub fn render(scene: &Scene, options: &TruthOptions) -> Result<TruthFrame, TruthError> {
    if options.samples == 0 {
        return Err(TruthError::NoSamples);
    }
    if options.bounces == 0 {
        return Err(TruthError::NoBounces);
    }
    let points = surfaces(scene, &options.reference)?;
    let start = Instant::now();
    let bvh = SceneBvh::new(scene);
    let build_ms = start.elapsed().as_secs_f64() * 1e3;
    let tracer = Tracer {
        scene,
        bvh: &bvh,
        sky: &options.sky,
        bounces: options.bounces,
    };
    let (w, h) = (scene.width as usize, scene.height as usize);
    let order = scrambled_rows(h);
    let start = Instant::now();
    let rows = parallel_map(&order, |&row| {
        (0..w)
            .map(|col| {
                let index = row * w + col;
                pixel(scene, &tracer, points[index].as_ref(), index, options)
            })
            .collect::<Vec<PixelOut>>()
    });
    let trace_ms = start.elapsed().as_secs_f64() * 1e3;
    let mut out = vec![(Vec4::ZERO, Vec3::ZERO, Vec3::ZERO, Vec3::ZERO); w * h];
    for (row, values) in order.iter().zip(rows) {
        out[row * w..(row + 1) * w].copy_from_slice(&values);
    }
    let count = (w * h) as f64;
    let mean = out.iter().map(|p| p.0.truncate().as_dvec3()).sum::<DVec3>() / count;
    let term_mean = out.iter().map(|p| p.2.as_dvec3()).sum::<DVec3>() / count;
    let variance: DVec3 = out
        .iter()
        .map(|p| {
            let s = p.3.as_dvec3();
            s * s
        })
        .sum();
    Ok(TruthFrame {
        frame: Frame {
            width: scene.width,
            height: scene.height,
            pixels: out.iter().map(|p| p.0).collect(),
        },
        ambient: out.iter().map(|p| p.1).collect(),
        term: out.iter().map(|p| p.2).collect(),
        term_std_error: out.iter().map(|p| p.3).collect(),
        covered: points.iter().map(Option::is_some).collect(),
        mean,
        mean_std_error: DVec3::new(variance.x.sqrt(), variance.y.sqrt(), variance.z.sqrt()) / count,
        term_mean,
        samples: options.samples,
        bounces: options.bounces,
        build_ms,
        trace_ms,
    })
}

/// Rows `0..h` in the order `(k · φ⁻¹·h) mod h` visits them (a permutation when the step is
/// coprime to `h`): any contiguous share of the list spreads over the whole image.
fn scrambled_rows(h: usize) -> Vec<usize> {
    if h <= 2 {
        return (0..h).collect();
    }
    let mut step = ((h as f64) * 0.618_033_988_749_895) as usize;
    while gcd(step.max(1), h) != 1 {
        step += 1;
    }
    (0..h).map(|k| (k * step) % h).collect()
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// One pixel: the truth's samples at the surface it sees, and the pixel shaded with their
/// mean.
fn pixel(
    scene: &Scene,
    tracer: &Tracer<'_>,
    point: Option<&SurfacePoint>,
    index: usize,
    options: &TruthOptions,
) -> PixelOut {
    let Some(s) = point else {
        return (
            scene.background.extend(0.0),
            Vec3::ZERO,
            Vec3::ZERO,
            Vec3::ZERO,
        );
    };
    let mut rng = Pcg32::new(options.seed, index as u64);
    let skip = tracer.bvh.triangle_id(s.object, s.triangle);
    let values = tracer.estimates(s.position, s.normal, skip, options.samples, &mut rng);
    let n = values.len() as f64;
    let mean = values.iter().copied().sum::<DVec3>() / n;
    let spread = if values.len() > 1 {
        values
            .iter()
            .map(|v| (*v - mean) * (*v - mean))
            .sum::<DVec3>()
            / (n - 1.0)
    } else {
        DVec3::ZERO
    };
    let m_a = scene.objects[s.object as usize]
        .material
        .ambient_color()
        .as_dvec3();
    let se = DVec3::new(spread.x.sqrt(), spread.y.sqrt(), spread.z.sqrt()) / n.sqrt() * m_a;
    (
        shade_surface(scene, s, mean),
        mean.as_vec3(),
        (mean * m_a).as_vec3(),
        se.as_vec3(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scrambled_rows_are_a_permutation() {
        for h in [1, 2, 3, 10, 64, 240, 241] {
            let mut rows = scrambled_rows(h);
            rows.sort_unstable();
            assert_eq!(rows, (0..h).collect::<Vec<_>>(), "h = {h}");
        }
    }
}
