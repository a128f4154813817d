//! Environments: distant radiance as a set of samples `(direction, solid angle, radiance)`,
//! the form every projection, fit and exact-irradiance routine works on, made from the images
//! of [`crate::lighting::image`] (files are read into them by [`crate::lighting::io`]).
//!
//! Radiance is linear RGB (conventions.md); solid angles are exact per texel (cubemap:
//! area-element formula; equirect: `(cos(θ−Δθ/2) − cos(θ+Δθ/2))·Δφ`) and sum to 4π.
//! An equirect becomes an environment of its pixels themselves ([`Environment::from_equirect`]),
//! no resampling: prefer this for projections and fits to a resampled cube
//! ([`crate::lighting::image::resample`]).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::f64::consts::PI;

use glam::{DVec3, Vec3};

use crate::lighting::image::cubemap::Cubemap;
use crate::lighting::image::equirect::{self, Equirect};
use crate::lighting::util::parallel_map;

/// One sample of distant radiance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Unit direction toward the radiance (from the scene outward).
    pub dir: DVec3,
    /// Solid angle the sample stands for, steradians.
    pub solid_angle: f64,
    /// Linear RGB radiance.
    pub radiance: DVec3,
}

/// Distant radiance as a set of samples whose solid angles partition the sphere (sum 4π).
/// A sample's radiance may be negative only where samples overlap on purpose (the sun disc
/// of [`crate::lighting::Procedural::Sun`] is added on top of the sky as `sun − sky`).
///
/// An equirect keeps only its pixels (12 bytes each) and per-row and per-column tables; its
/// samples are made on the fly ([`Environment::sample`], [`Environment::iter`]), identical to
/// materialized ones, so real sizes cost no 56-byte [`Sample`] per pixel.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Environment {
    repr: Repr,
}

#[derive(Clone, Debug, PartialEq)]
enum Repr {
    Samples(Vec<Sample>),
    Equirect(EquirectGrid),
}

impl Default for Repr {
    fn default() -> Self {
        Repr::Samples(Vec::new())
    }
}

/// An equirect's pixels and the separable parts of its mapping.
#[derive(Clone, Debug, PartialEq)]
struct EquirectGrid {
    width: usize,
    /// `1 / width`, for the row of a sample index (exact: see [`EquirectGrid::row_col`]).
    inv_width: f64,
    pixels: Vec<Vec3>,
    /// Per row: `sin θ`, `cos θ`, the pixel solid angle.
    rows: Vec<[f64; 3]>,
    /// Per column: `sin φ`, `cos φ`.
    cols: Vec<[f64; 2]>,
}

impl EquirectGrid {
    fn new(img: Equirect) -> EquirectGrid {
        let (w, h) = (img.width, img.height);
        EquirectGrid {
            width: w as usize,
            inv_width: 1.0 / w as f64,
            rows: (0..h)
                .map(|j| {
                    let (st, ct) = (PI * ((j as f64 + 0.5) / h as f64)).sin_cos();
                    [st, ct, equirect::row_solid_angle(w, h, j)]
                })
                .collect(),
            cols: (0..w)
                .map(|i| {
                    let (sp, cp) = (2.0 * PI * ((i as f64 + 0.5) / w as f64) - PI).sin_cos();
                    [sp, cp]
                })
                .collect(),
            pixels: img.pixels,
        }
    }

    /// Row and column of sample `k`. `(k + ½)/W` is at least `1/2W` from an integer, more than
    /// the f64 rounding of the product (`≈ H·2⁻⁵¹`) for any image under 10¹⁵ pixels, so the
    /// floor is exact.
    fn row_col(&self, k: usize) -> (usize, usize) {
        let j = ((k as f64 + 0.5) * self.inv_width) as usize;
        (j, k - j * self.width)
    }

    fn at(&self, k: usize, j: usize, i: usize) -> Sample {
        let [st, ct, sa] = self.rows[j];
        let [sp, cp] = self.cols[i];
        Sample {
            dir: DVec3::new(st * sp, ct, -st * cp),
            solid_angle: sa,
            radiance: self.pixels[k].as_dvec3(),
        }
    }
}

/// The samples of an [`Environment`] over an index range, in order.
pub struct SampleIter<'e> {
    env: &'e Environment,
    k: usize,
    end: usize,
    /// Row and column of `k` (equirect only).
    j: usize,
    i: usize,
}

impl Iterator for SampleIter<'_> {
    type Item = Sample;

    fn next(&mut self) -> Option<Sample> {
        if self.k >= self.end {
            return None;
        }
        let s = match &self.env.repr {
            Repr::Samples(v) => v[self.k],
            Repr::Equirect(g) => {
                let s = g.at(self.k, self.j, self.i);
                self.i += 1;
                if self.i == g.width {
                    self.i = 0;
                    self.j += 1;
                }
                s
            }
        };
        self.k += 1;
        Some(s)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.end - self.k;
        (n, Some(n))
    }
}

impl ExactSizeIterator for SampleIter<'_> {}

impl Environment {
    /// Samples per part of [`Environment::par_map_parts`].
    pub const PART: usize = 1 << 16;

    /// An environment of explicit samples.
    pub fn from_samples(samples: Vec<Sample>) -> Environment {
        Environment {
            repr: Repr::Samples(samples),
        }
    }

    /// The pixels of an equirect image, each with its exact solid angle (copies the pixels;
    /// [`Environment::from_equirect_owned`] does not).
    pub fn from_equirect(img: &Equirect) -> Environment {
        Environment::from_equirect_owned(img.clone())
    }

    /// [`Environment::from_equirect`], keeping the image's pixels.
    pub fn from_equirect_owned(img: Equirect) -> Environment {
        Environment {
            repr: Repr::Equirect(EquirectGrid::new(img)),
        }
    }

    /// The texels of a cubemap, each with its exact solid angle.
    pub fn from_cubemap(cube: &Cubemap) -> Environment {
        Environment::from_samples(
            cube.texels()
                .map(|t| Sample {
                    dir: t.dir,
                    solid_angle: t.solid_angle,
                    radiance: t.value.as_dvec3(),
                })
                .collect(),
        )
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        match &self.repr {
            Repr::Samples(v) => v.len(),
            Repr::Equirect(g) => g.pixels.len(),
        }
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Sample `k` (panics when `k >= len()`, like indexing).
    pub fn sample(&self, k: usize) -> Sample {
        match &self.repr {
            Repr::Samples(v) => v[k],
            Repr::Equirect(g) => {
                let (j, i) = g.row_col(k);
                g.at(k, j, i)
            }
        }
    }

    /// Every sample, in order.
    pub fn iter(&self) -> SampleIter<'_> {
        self.range(0..self.len())
    }

    /// The samples `range` (clamped to `len()`), in order.
    pub fn range(&self, range: std::ops::Range<usize>) -> SampleIter<'_> {
        let end = range.end.min(self.len());
        let k = range.start.min(end);
        let (j, i) = match &self.repr {
            Repr::Equirect(g) => g.row_col(k),
            Repr::Samples(_) => (0, 0),
        };
        SampleIter {
            env: self,
            k,
            end,
            j,
            i,
        }
    }

    /// Maps `f` over consecutive index ranges of [`Environment::PART`] samples, in parallel, in order.
    pub fn par_map_parts<R: Send>(&self, f: impl Fn(std::ops::Range<usize>) -> R + Sync) -> Vec<R> {
        let part = Environment::PART;
        let parts: Vec<std::ops::Range<usize>> = (0..self.len().div_ceil(part))
            .map(|p| p * part..((p + 1) * part).min(self.len()))
            .collect();
        parallel_map(&parts, |r| f(r.clone()))
    }

    /// Adds a sample (an equirect becomes explicit samples first).
    pub fn push(&mut self, sample: Sample) {
        if let Repr::Equirect(_) = self.repr {
            self.repr = Repr::Samples(self.iter().collect());
        }
        if let Repr::Samples(v) = &mut self.repr {
            v.push(sample);
        }
    }

    /// Every sample as an explicit list.
    pub fn to_samples(&self) -> Vec<Sample> {
        self.iter().collect()
    }

    /// Sum of the samples' solid angles (4π for a complete environment).
    pub fn total_solid_angle(&self) -> f64 {
        self.iter().map(|s| s.solid_angle).sum()
    }

    /// Mean radiance over the sphere, `Σ L dΩ / 4π`.
    pub fn mean_radiance(&self) -> DVec3 {
        self.iter()
            .map(|s| s.radiance * s.solid_angle)
            .sum::<DVec3>()
            / (4.0 * PI)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_iterators_know_their_exact_length() {
        let img = Equirect {
            width: 4,
            height: 2,
            pixels: (0..8).map(|k| Vec3::splat(k as f32)).collect(),
        };
        for env in [
            Environment::from_equirect(&img),
            Environment::from_samples(Environment::from_equirect(&img).to_samples()),
        ] {
            let mut it = env.range(2..7);
            assert_eq!(it.size_hint(), (5, Some(5)));
            it.next();
            assert_eq!((it.len(), it.size_hint()), (4, (4, Some(4))));
            assert_eq!(it.count(), 4);
            assert_eq!(env.iter().len(), 8);
        }
    }
}
