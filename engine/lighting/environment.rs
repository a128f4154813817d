//! Environments: distant radiance as a set of samples `(direction, solid angle, radiance)`,
//! the form every projection, fit and exact-irradiance routine works on; loading them from
//! files (equirect `.hdr`/`.exr`, six face images, KTX 1/2 cubemaps); procedural ones.
//!
//! Radiance is linear RGB (conventions.md); solid angles are exact per texel (cubemap:
//! area-element formula; equirect: `(cos(θ−Δθ/2) − cos(θ+Δθ/2))·Δφ`) and sum to 4π.
//! Conversions:
//! - equirect → cubemap ([`crate::lighting::equirect::Equirect::to_cubemap`]): each cube texel
//!   is the solid-angle-weighted mean of `k × k` bilinear samples of the equirect at sub-texel
//!   centres ([`box_filtered_cubemap`]).
//! - equirect → environment ([`Environment::from_equirect`]): the equirect pixels themselves,
//!   no resampling. Prefer this for projections and fits.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use glam::{DVec3, Vec3};

use crate::lighting::cubemap::{self, Cubemap};
use crate::lighting::equirect::{self, Equirect};
use crate::lighting::ktx;
use crate::lighting::rgbe;

/// Loading an environment failed. Every message names the file and the reason.
#[derive(Debug, thiserror::Error)]
pub enum EnvironmentError {
    /// The file cannot be read.
    #[error("{path}: cannot read environment: {reason}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// The file's contents are not a valid environment.
    #[error("{path}: invalid environment: {reason}")]
    Format {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// A texel is NaN or infinite.
    #[error("{path}: non-finite radiance {value} at {location} (environments must be finite)")]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// Which texel.
        location: String,
        /// Its value.
        value: String,
    },
    /// Not `.hdr`, `.exr`, `.ktx` or `.ktx2`.
    #[error("{path}: unsupported environment extension (use .hdr, .exr, .ktx or .ktx2)")]
    Extension {
        /// The file.
        path: PathBuf,
    },
    #[error(
        "{path}: environment too large: {what} is {samples} samples, which would need about \
         {need_gib:.1} GiB; the limit is {limit} samples ({budget} GiB at {per_sample} bytes \
         per sample, e.g. a 20480x10240 equirect): downsample it"
    )]
    /// The environment would need more memory than ambit allows.
    TooLarge {
        /// The file.
        path: PathBuf,
        /// What is too large (e.g. the image size).
        what: String,
        /// Its samples.
        samples: u64,
        /// Memory it would need, GiB.
        need_gib: f64,
        /// The most samples allowed.
        limit: u64,
        /// The memory budget, GiB.
        budget: u64,
        /// Bytes per sample.
        per_sample: u64,
    },
}

/// The memory an environment may take while it is loaded, fitted and filtered: 24 GiB.
pub const MEMORY_BUDGET: u64 = 24 << 30;

/// Bytes per environment sample budgeted over the load → fit/filter pipeline, an upper bound
/// counted from the data structures (README, "Bounded memory"): an equirect holds its float
/// pixels (12; 24 while a general decoder's buffer is converted, or 12 + ~4 of `.hdr` file
/// bytes) and the pyramid's sample indices (4 + 4 while sorting); a cube also holds [`Sample`]s
/// (56) and its file's texels (up to 16).
pub const PEAK_BYTES_PER_SAMPLE: u64 = 112;

/// The most samples an environment may have: [`MEMORY_BUDGET`] / [`PEAK_BYTES_PER_SAMPLE`]
/// (230 M: a 2:1 equirect up to 21 450 × 10 725, a cube up to 6 × 6 192²).
pub const MAX_SAMPLES: u64 = MEMORY_BUDGET / PEAK_BYTES_PER_SAMPLE;

/// Refuses sizes over [`MAX_SAMPLES`] before anything is decoded or allocated.
pub fn check_size(path: &Path, what: String, samples: u64) -> Result<(), EnvironmentError> {
    if samples == 0 {
        return Err(format_err(path, format!("{what} has no pixels")));
    }
    if samples > MAX_SAMPLES {
        return Err(EnvironmentError::TooLarge {
            path: path.to_owned(),
            what,
            samples,
            need_gib: samples as f64 * PEAK_BYTES_PER_SAMPLE as f64 / (1u64 << 30) as f64,
            limit: MAX_SAMPLES,
            budget: MEMORY_BUDGET >> 30,
            per_sample: PEAK_BYTES_PER_SAMPLE,
        });
    }
    Ok(())
}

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
/// of [`Procedural::Sun`] is added on top of the sky as `sun − sky`).
///
/// An equirect keeps only its pixels (12 bytes each) and per-row and per-column tables; its
/// samples are made on the fly ([`Environment::sample`], [`Environment::iter`]), identical to
/// materialised ones, so real sizes cost no 56-byte [`Sample`] per pixel.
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

/// Samples per part of [`Environment::par_map_parts`].
pub const PART: usize = 1 << 16;

impl Environment {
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

    /// Maps `f` over consecutive index ranges of [`PART`] samples, in parallel, in order.
    pub fn par_map_parts<R: Send>(&self, f: impl Fn(std::ops::Range<usize>) -> R + Sync) -> Vec<R> {
        let parts: Vec<std::ops::Range<usize>> = (0..self.len().div_ceil(PART))
            .map(|p| p * PART..((p + 1) * PART).min(self.len()))
            .collect();
        crate::lighting::irradiance::parallel_map(&parts, |r| f(r.clone()))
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

/// An environment image as loaded from a file.
#[derive(Clone, Debug, PartialEq)]
pub enum EnvironmentImage {
    /// An equirectangular image (`.hdr`, `.exr`).
    Equirect(Equirect),
    /// A cubemap (`.ktx`, `.ktx2`).
    Cubemap(Cubemap),
}

impl EnvironmentImage {
    /// The image's pixels or texels as an environment.
    pub fn environment(&self) -> Environment {
        match self {
            EnvironmentImage::Equirect(e) => Environment::from_equirect(e),
            EnvironmentImage::Cubemap(c) => Environment::from_cubemap(c),
        }
    }

    /// [`EnvironmentImage::environment`], keeping an equirect's pixels rather than copying.
    pub fn into_environment(self) -> Environment {
        match self {
            EnvironmentImage::Equirect(e) => Environment::from_equirect_owned(e),
            EnvironmentImage::Cubemap(c) => Environment::from_cubemap(&c),
        }
    }

    /// As a cubemap of face size `size`: an equirect is resampled (box filter of 4 × 4
    /// bilinear samples per texel), a cubemap of another size is resampled the same way.
    pub fn to_cubemap(&self, size: u32) -> Cubemap {
        match self {
            EnvironmentImage::Equirect(e) => e.to_cubemap(size, 4),
            EnvironmentImage::Cubemap(c) if c.size == size => c.clone(),
            EnvironmentImage::Cubemap(c) => box_filtered_cubemap(size, 4, |d| c.sample_f64(d)),
        }
    }
}

/// A cubemap of face size `size` whose texels are the solid-angle-weighted mean of
/// `radiance` at the centres of a `k × k` grid of sub-texels (`k = supersample.max(1)`),
/// each weighted by its exact solid angle.
pub fn box_filtered_cubemap(
    size: u32,
    supersample: u32,
    radiance: impl Fn(DVec3) -> DVec3,
) -> Cubemap {
    let k = supersample.max(1);
    let sub = (size * k) as f64;
    let mut cube = Cubemap::filled(size, Vec3::ZERO);
    for (face, texels) in cube.faces.iter_mut().enumerate() {
        for j in 0..size {
            for i in 0..size {
                let (mut acc, mut w) = (DVec3::ZERO, 0.0);
                for b in 0..k {
                    for a in 0..k {
                        let x0 = 2.0 * (i * k + a) as f64 / sub - 1.0;
                        let y0 = 2.0 * (j * k + b) as f64 / sub - 1.0;
                        let h = 2.0 / sub;
                        let sa = cubemap::rect_solid_angle(x0, y0, x0 + h, y0 + h);
                        let d = cubemap::face_dir(face, x0 + h / 2.0, y0 + h / 2.0).normalize();
                        acc += radiance(d) * sa;
                        w += sa;
                    }
                }
                texels[(j * size + i) as usize] = (acc / w).as_vec3();
            }
        }
    }
    cube
}

fn read_err(path: &Path, reason: impl ToString) -> EnvironmentError {
    EnvironmentError::Read {
        path: path.to_owned(),
        reason: reason.to_string(),
    }
}

fn format_err(path: &Path, reason: impl ToString) -> EnvironmentError {
    EnvironmentError::Format {
        path: path.to_owned(),
        reason: reason.to_string(),
    }
}

fn non_finite(path: &Path, location: String, value: Vec3) -> EnvironmentError {
    EnvironmentError::NonFinite {
        path: path.to_owned(),
        location,
        value: format!("({}, {}, {})", value.x, value.y, value.z),
    }
}

fn extension(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default()
}

/// Face file stems of a folder of six face images, in face order `+X, −X, +Y, −Y, +Z, −Z`.
pub const FACE_STEMS: [&str; 6] = ["px", "nx", "py", "ny", "pz", "nz"];

/// Loads the six faces of a folder: `px, nx, py, ny, pz, nz` each with the extension
/// `.hdr`, `.exr` or `.png` (see [`load_faces`]).
pub fn load_face_folder(dir: &Path) -> Result<Cubemap, EnvironmentError> {
    let mut paths = Vec::with_capacity(6);
    for stem in FACE_STEMS {
        let found = ["hdr", "exr", "png"]
            .iter()
            .map(|ext| dir.join(format!("{stem}.{ext}")))
            .find(|p| p.is_file())
            .ok_or_else(|| {
                format_err(
                    dir,
                    format!("face folder has no {stem}.hdr, {stem}.exr or {stem}.png"),
                )
            })?;
        paths.push(found);
    }
    let refs: [&Path; 6] = std::array::from_fn(|i| paths[i].as_path());
    load_faces(refs)
}

/// Loads an environment: a folder as six face images ([`load_face_folder`]), otherwise by
/// extension: `.hdr`/`.exr` as equirect, `.ktx`/`.ktx2` as cubemap.
pub fn load(path: &Path) -> Result<EnvironmentImage, EnvironmentError> {
    if path.is_dir() {
        return load_face_folder(path).map(EnvironmentImage::Cubemap);
    }
    match extension(path).as_str() {
        "hdr" | "exr" => load_equirect(path).map(EnvironmentImage::Equirect),
        "ktx" | "ktx2" => load_ktx(path).map(EnvironmentImage::Cubemap),
        _ => Err(EnvironmentError::Extension {
            path: path.to_owned(),
        }),
    }
}

/// Reads any image `image` can decode as linear RGB: float formats (`.hdr`, `.exr`) as stored,
/// 8/16-bit formats decoded from sRGB.
fn read_rgb(path: &Path, faces: u64) -> Result<(u32, u32, Vec<Vec3>), EnvironmentError> {
    let what = |w: u32, h: u32| {
        if faces == 1 {
            format!("a {w}x{h} image")
        } else {
            format!("{faces} faces of {w}x{h}")
        }
    };
    // Radiance files in the common layout: our own decoder (rgbe.rs), much faster.
    if extension(path) == "hdr" {
        let t = crate::timings::phase("read file");
        let bytes = std::fs::read(path).map_err(|e| read_err(path, e))?;
        t.end();
        if let rgbe::Layout::Rle {
            width,
            height,
            data,
        } = rgbe::layout(&bytes).map_err(|e| read_err(path, e))?
        {
            check_size(
                path,
                what(width, height),
                (width as u64 * height as u64).saturating_mul(faces),
            )?;
            let _t = crate::timings::phase("decode RGBE");
            if let Some(pixels) =
                rgbe::decode(&bytes, width, height, data).map_err(|e| read_err(path, e))?
            {
                return Ok((width, height, pixels));
            }
        }
    }
    let open = || {
        image::ImageReader::open(path)
            .map_err(|e| read_err(path, e))?
            .with_guessed_format()
            .map_err(|e| read_err(path, e))
    };
    // The header first: refuse absurd sizes before the decoder allocates anything.
    let (w, h) = open()?.into_dimensions().map_err(|e| read_err(path, e))?;
    check_size(
        path,
        what(w, h),
        (w as u64).saturating_mul(h as u64).saturating_mul(faces),
    )?;
    let mut reader = open()?;
    // Our own bound replaces the decoder's default 512 MiB allocation limit.
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(MEMORY_BUDGET);
    reader.limits(limits);
    let decode = crate::timings::phase("read + decode image");
    let img = reader.decode().map_err(|e| read_err(path, e))?;
    decode.end();
    let _convert = crate::timings::phase("convert pixels");
    let float = matches!(
        img.color(),
        image::ColorType::Rgb32F | image::ColorType::Rgba32F
    ) || matches!(extension(path).as_str(), "hdr" | "exr");
    let (w, h) = (img.width(), img.height());
    let rgb = img.into_rgb32f();
    let pixels = rgb
        .pixels()
        .map(|p| {
            let v = Vec3::from_array(p.0);
            if float {
                v
            } else {
                v.map(crate::frame::srgb_to_linear)
            }
        })
        .collect();
    Ok((w, h, pixels))
}

/// Loads an equirect `.hdr`/`.exr` (width = 2 × height is not required, any size ≥ 1).
pub fn load_equirect(path: &Path) -> Result<Equirect, EnvironmentError> {
    let (width, height, pixels) = read_rgb(path, 1)?;
    let _check = crate::timings::phase("check finite");
    if width == 0 || height == 0 {
        return Err(format_err(path, "empty image"));
    }
    let img = Equirect {
        width,
        height,
        pixels,
    };
    if let Some((i, j)) = img.first_non_finite() {
        return Err(non_finite(
            path,
            format!("pixel ({i}, {j})"),
            img.pixel(i, j),
        ));
    }
    Ok(img)
}

/// Loads six square face images of equal size, in the order `+X, −X, +Y, −Y, +Z, −Z`,
/// each with row 0 = `t = 0`.
pub fn load_faces(paths: [&Path; 6]) -> Result<Cubemap, EnvironmentError> {
    let mut size = None;
    let mut cube = Cubemap::filled(0, Vec3::ZERO);
    for (face, path) in paths.into_iter().enumerate() {
        let (w, h, pixels) = read_rgb(path, 6)?;
        if w != h || w == 0 {
            return Err(format_err(path, format!("face is {w}x{h}, must be square")));
        }
        match size {
            None => size = Some(w),
            Some(s) if s != w => {
                return Err(format_err(
                    path,
                    format!("face is {w}x{w}, the +X face is {s}x{s}"),
                ))
            }
            _ => {}
        }
        if let Some(k) = pixels.iter().position(|v| !v.is_finite()) {
            let loc = format!(
                "face {} pixel ({}, {})",
                cubemap::FACE_NAMES[face],
                k as u32 % w,
                k as u32 / w
            );
            return Err(non_finite(path, loc, pixels[k]));
        }
        cube.size = w;
        cube.faces[face] = pixels;
    }
    Ok(cube)
}

/// Loads mip 0 of a KTX 1 (`GL_R11F_G11F_B10F`) or KTX 2 (float formats) cubemap,
/// recognised by its identifier.
pub fn load_ktx(path: &Path) -> Result<Cubemap, EnvironmentError> {
    let bytes = std::fs::read(path).map_err(|e| read_err(path, e))?;
    if let Some(size) = ktx::face_size(&bytes) {
        check_size(
            path,
            format!("a cube of 6 faces of {size}x{size}"),
            (size as u64).saturating_mul(size as u64).saturating_mul(6),
        )?;
    }
    let cube = if ktx::is_ktx1(&bytes) {
        ktx::read_ktx1(&bytes)
    } else if ktx::is_ktx2(&bytes) {
        ktx::read_ktx2(&bytes)
    } else {
        Err("not a KTX file (bad identifier)".to_string())
    }
    .map_err(|e| format_err(path, e))?;
    if let Some((f, i, j)) = cube.first_non_finite() {
        let loc = format!("face {} texel ({i}, {j})", cubemap::FACE_NAMES[f]);
        return Err(non_finite(path, loc, cube.texel(f, i, j)));
    }
    Ok(cube)
}

/// Procedural environments with closed-form irradiance, for tests and defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Procedural {
    /// The same radiance in every direction.
    Constant {
        /// The radiance.
        radiance: Vec3,
    },
    /// `sky` where `dir·up > 0`, `ground` below (`up` need not be unit).
    SkyGround {
        /// Radiance above the horizon.
        sky: Vec3,
        /// Radiance below it.
        ground: Vec3,
        /// The up direction.
        up: Vec3,
    },
    /// A disc of radiance `sun` and angular radius `angular_radius` (radians) about
    /// `direction`, on a constant `sky`.
    Sun {
        /// Radiance of the sky.
        sky: Vec3,
        /// Radiance of the disc.
        sun: Vec3,
        /// The disc's centre direction.
        direction: Vec3,
        /// The disc's angular radius, radians.
        angular_radius: f64,
    },
}

impl Procedural {
    /// Radiance seen in direction `dir` (need not be unit).
    pub fn radiance(&self, dir: DVec3) -> DVec3 {
        let d = dir.normalize_or_zero();
        match *self {
            Procedural::Constant { radiance } => radiance.as_dvec3(),
            Procedural::SkyGround { sky, ground, up } => {
                if d.dot(up.as_dvec3()) > 0.0 {
                    sky.as_dvec3()
                } else {
                    ground.as_dvec3()
                }
            }
            Procedural::Sun {
                sky,
                sun,
                direction,
                angular_radius,
            } => {
                if d.dot(direction.as_dvec3().normalize()) >= angular_radius.cos() {
                    sun.as_dvec3()
                } else {
                    sky.as_dvec3()
                }
            }
        }
    }

    /// A box-filtered cubemap of face size `size` ([`box_filtered_cubemap`]).
    pub fn cubemap(&self, size: u32, supersample: u32) -> Cubemap {
        box_filtered_cubemap(size, supersample, |d| self.radiance(d))
    }

    /// Samples for projections and fits. Constant and sky/ground: the texels of a cube of face
    /// size `size`, box-filtered from 4 × 4 sub-texels ([`box_filtered_cubemap`]); when `up`
    /// is an axis and `size` is even the horizon falls on texel edges and the split is exact.
    /// Sun: the sky as a cube of face size `size` plus the disc itself as 8 rings × 32 sectors
    /// of exact solid angle carrying `sun − sky` (at each cell's `cos θ` centroid), so the
    /// disc's power is exact for any radius.
    pub fn environment(&self, size: u32) -> Environment {
        let cube = box_filtered_cubemap(size, 4, |d| self.radiance_outside_disc(d));
        let mut env = Environment::from_cubemap(&cube);
        if let Procedural::Sun {
            sky,
            sun,
            direction,
            angular_radius,
        } = *self
        {
            let excess = (sun - sky).as_dvec3();
            let axis = direction.as_dvec3().normalize();
            let (t1, t2) = axis.any_orthonormal_pair();
            let (rings, sectors) = (8, 32);
            for r in 0..rings {
                let a0 = angular_radius * r as f64 / rings as f64;
                let a1 = angular_radius * (r + 1) as f64 / rings as f64;
                let sa = (a0.cos() - a1.cos()) * 2.0 * PI / sectors as f64;
                // The ring's centroid in cos θ, so first moments are exact too.
                let theta = (0.5 * (a0.cos() + a1.cos())).acos();
                for s in 0..sectors {
                    let phi = 2.0 * PI * (s as f64 + 0.5) / sectors as f64;
                    let dir = axis * theta.cos() + (t1 * phi.cos() + t2 * phi.sin()) * theta.sin();
                    env.push(Sample {
                        dir,
                        solid_angle: sa,
                        radiance: excess,
                    });
                }
            }
        }
        env
    }

    fn radiance_outside_disc(&self, dir: DVec3) -> DVec3 {
        match *self {
            Procedural::Sun { sky, .. } => sky.as_dvec3(),
            _ => self.radiance(dir),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_size_accepts_up_to_max_samples_and_refuses_none_and_more() {
        let path = Path::new("env.hdr");
        assert!(check_size(path, "a".into(), 1).is_ok());
        assert!(check_size(path, "a".into(), MAX_SAMPLES).is_ok());
        match check_size(path, "a".into(), MAX_SAMPLES + 1) {
            Err(EnvironmentError::TooLarge { samples, limit, .. }) => {
                assert_eq!((samples, limit), (MAX_SAMPLES + 1, MAX_SAMPLES));
            }
            other => panic!("{other:?}"),
        }
        let none = check_size(path, "a 0x0 image".into(), 0).unwrap_err();
        assert!(
            none.to_string().contains("a 0x0 image has no pixels"),
            "{none}"
        );
    }

    #[test]
    fn a_cubemap_of_another_size_is_resampled_to_it() {
        let four = EnvironmentImage::Cubemap(Cubemap::filled(4, Vec3::new(0.5, 1.0, 2.0)));
        let two = four.to_cubemap(2);
        assert_eq!(two.size, 2);
        for t in two.texels() {
            assert!((t.value - Vec3::new(0.5, 1.0, 2.0)).abs().max_element() < 1e-6);
        }
        assert_eq!(four.to_cubemap(4).size, 4);
    }

    #[test]
    fn an_unsupersampled_box_filter_samples_each_texel_centre() {
        let cube = box_filtered_cubemap(3, 1, |d| d);
        for t in cube.texels() {
            let err = (t.value.as_dvec3() - t.dir).abs().max_element();
            assert!(
                err < 1e-6,
                "face {} ({}, {}): {} vs {}",
                t.face,
                t.i,
                t.j,
                t.value,
                t.dir
            );
        }
    }

    #[test]
    fn a_supersampled_box_filter_is_the_solid_angle_weighted_mean_of_the_finer_cube() {
        // Independently: the texels of a (size·k)² cube, each weighted by its own solid angle,
        // summed into the size² texel that holds them.
        let (size, k) = (2u32, 3u32);
        let radiance = |d: DVec3| DVec3::new((3.0 * d.x).exp(), d.y * d.y, 1.0 + d.z);
        let cube = box_filtered_cubemap(size, k, radiance);
        let mut acc = vec![(DVec3::ZERO, 0.0); 6 * (size * size) as usize];
        for t in Cubemap::filled(size * k, Vec3::ZERO).texels() {
            let slot =
                &mut acc[t.face * (size * size) as usize + ((t.j / k) * size + t.i / k) as usize];
            slot.0 += radiance(t.dir) * t.solid_angle;
            slot.1 += t.solid_angle;
        }
        for (t, (sum, w)) in cube.texels().zip(acc) {
            let expected = sum / w;
            let err = (t.value.as_dvec3() - expected).abs() / expected.abs().max(DVec3::ONE);
            assert!(
                err.max_element() < 1e-6,
                "face {} ({}, {}): {} vs {expected}",
                t.face,
                t.i,
                t.j,
                t.value
            );
        }
    }

    #[test]
    fn the_horizon_itself_is_ground() {
        // `sky` where dir·up > 0 strictly.
        let env = Procedural::SkyGround {
            sky: Vec3::ONE,
            ground: Vec3::ZERO,
            up: Vec3::Y,
        };
        assert_eq!(env.radiance(DVec3::X), DVec3::ZERO);
        assert_eq!(env.radiance(DVec3::new(0.0, 1e-9, 1.0)), DVec3::ONE);
        assert_eq!(env.radiance(DVec3::new(0.0, -1e-9, 1.0)), DVec3::ZERO);
    }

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
