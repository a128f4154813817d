//! Image metrics between a GPU frame and its reference, and difference images.
//!
//! # What is compared
//! Colours are compared **as the PNG shows them**: each linear channel is clamped, encoded with
//! the sRGB transfer function and quantized to 8 bits exactly as [`Frame::save_png`] does
//! ([`linear_to_srgb`], [`quantize_u8`]), then expressed in encoded units `code / 255` ∈ [0, 1].
//! The unclamped linear values are reported too (`linear_*` fields); they do not decide
//! `passed`. The float-domain policy is a second comparison, [`compare_linear`] under
//! [`LinearTolerance`], which GPU-vs-reference tests apply as well. Only R, G, B are compared (alpha is coverage, which shows up in the
//! colours of the pixels it changes).
//!
//! # The policy ([`Tolerance`]) and where its numbers come from
//! - The Vulkan CTS accepts about 1–2 bits per channel of error for lit colour output.
//! - Filament's `renderdiff` accepts up to 5/255 on at most 0.1 % of the pixels.
//! - **Ours**: every *interior* pixel within **2/255** per channel (no exceptions:
//!   `max_fraction_over = 0`), **PSNR ≥ 45 dB** over the interior (an average bound: a uniform
//!   2/255 error everywhere would be 42.1 dB and fail), and *ignored* pixels (the reference's
//!   silhouette `edge_mask`, where coverage may legitimately differ) unconstrained by default
//!   (`max_ignored_fraction_over = 1`). A non-finite (NaN/±Inf) channel in either image, in any
//!   pixel, always fails.
//!
//! # Conventions of the report
//! - Interior pixels are those not set in the `ignore` mask (all pixels without a mask).
//!   `max_abs_error`, `rmse`, `psnr_db`, the `linear_*` metrics, `pixels_over`,
//!   `fraction_over` and `worst` are over interior pixels; `ignored_over` counts ignored
//!   pixels over the tolerance.
//! - A pixel is *over* when any channel's encoded difference exceeds `max_channel_error`
//!   (with a 1e-3-code slack, so `2.0 / 255.0` means exactly "2 codes"), or when it is
//!   non-finite in either image.
//! - `psnr_db = 10·log10(1 / MSE)`, peak 1.0, MSE over the three channels of the interior
//!   pixels. Identical images have `psnr_db = +∞`, which is written as JSON `null`.
//! - Linear metrics skip pixels that are non-finite in either image (they are counted in
//!   `nonfinite_*` instead).
//!
//! # Difference image
//! [`diff_heatmap`] maps each pixel's largest encoded channel error `e` (in codes) to a ramp
//! black (0) → blue (2) → green (4) → yellow (6) → red (≥ 8), linear between those stops;
//! pixels that are non-finite in either image (or outside one of two differently sized
//! images) are magenta.
#![forbid(unsafe_code)]

use std::path::Path;

use glam::Vec4;
use serde::Serialize;

use crate::color::{linear_to_srgb, quantize_u8};
use crate::frame::{Frame, FrameError};

/// Slack, in codes, when comparing an error in whole codes against a float tolerance.
const CODE_SLACK: f64 = 1e-3;

/// What a comparison accepts (see the module docs for the anchors of the defaults).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Tolerance {
    /// Largest per-channel encoded error (in [0, 1] units, `codes / 255`) a pixel may have
    /// without counting as over. Default `2/255`.
    pub max_channel_error: f32,
    /// Largest fraction of interior pixels allowed over. Default 0.
    pub max_fraction_over: f32,
    /// Smallest PSNR over the interior, dB. Default 45.
    pub min_psnr_db: f32,
    /// Largest fraction of ignored (edge) pixels allowed over. Default 1 (unconstrained).
    pub max_ignored_fraction_over: f32,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance {
            max_channel_error: 2.0 / 255.0,
            max_fraction_over: 0.0,
            min_psnr_db: 45.0,
            max_ignored_fraction_over: 1.0,
        }
    }
}

/// The pixel with the largest encoded error (non-finite pixels rank above all others; the
/// first in row-major order among equals).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Worst {
    pub x: u32,
    pub y: u32,
    /// Linear RGBA of the actual image (non-finite values are written as JSON `null`).
    pub actual: [f32; 4],
    /// Linear RGBA of the expected image.
    pub expected: [f32; 4],
}

/// The result of [`compare`]; field names are stable (they are the `--json` keys).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    pub width: u32,
    pub height: u32,
    /// Per-channel max |encoded difference|, [0, 1] units.
    pub max_abs_error: [f64; 3],
    /// Per-channel RMSE of the encoded difference.
    pub rmse: [f64; 3],
    /// PSNR over RGB, dB, peak 1.0; `+∞` (JSON `null`) for identical images.
    #[serde(serialize_with = "finite_or_null")]
    pub psnr_db: f64,
    /// Per-channel max |linear difference| (unclamped values).
    pub linear_max_abs_error: [f64; 3],
    /// Per-channel RMSE of the linear difference.
    pub linear_rmse: [f64; 3],
    /// Interior pixels (not ignored).
    pub interior_pixels: u64,
    /// Interior pixels over the tolerance.
    pub pixels_over: u64,
    /// `pixels_over / interior_pixels` (0 when there is no interior pixel).
    pub fraction_over: f64,
    /// Pixels with a NaN or infinite RGB channel, in each image.
    pub nonfinite_actual: u64,
    pub nonfinite_expected: u64,
    /// The interior pixel with the largest error, `None` when there is no interior pixel.
    pub worst: Option<Worst>,
    /// Pixels excluded by the mask.
    pub ignored_pixels: u64,
    /// Ignored pixels over the tolerance.
    pub ignored_over: u64,
    /// Whether the comparison meets the tolerance it was run with.
    pub passed: bool,
}

/// Formats `[r, g, b]` encoded errors in 8-bit codes.
fn codes(v: [f64; 3]) -> String {
    format!(
        "[{:.2}, {:.2}, {:.2}]",
        v[0] * 255.0,
        v[1] * 255.0,
        v[2] * 255.0
    )
}

/// A human-readable summary, one quantity per line, ending in a newline.
impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let verdict = if self.passed { "PASSED" } else { "FAILED" };
        writeln!(f, "{verdict}: {}x{} pixels", self.width, self.height)?;
        writeln!(
            f,
            "  max abs error (codes/255): {}",
            codes(self.max_abs_error)
        )?;
        writeln!(f, "  rmse (codes/255):          {}", codes(self.rmse))?;
        if self.psnr_db.is_finite() {
            writeln!(f, "  psnr:                      {:.2} dB", self.psnr_db)?;
        } else {
            writeln!(f, "  psnr:                      inf (identical)")?;
        }
        let l = self.linear_max_abs_error;
        writeln!(
            f,
            "  linear max abs error:      [{:.3e}, {:.3e}, {:.3e}]",
            l[0], l[1], l[2]
        )?;
        writeln!(
            f,
            "  pixels over tolerance:     {} of {} ({:.4} %)",
            self.pixels_over,
            self.interior_pixels,
            self.fraction_over * 100.0
        )?;
        if self.ignored_pixels > 0 {
            writeln!(
                f,
                "  ignored (edge) pixels:     {} ({} over)",
                self.ignored_pixels, self.ignored_over
            )?;
        }
        if self.nonfinite_actual + self.nonfinite_expected > 0 {
            writeln!(
                f,
                "  non-finite pixels:         {} actual, {} expected",
                self.nonfinite_actual, self.nonfinite_expected
            )?;
        }
        if let Some(w) = &self.worst {
            writeln!(
                f,
                "  worst pixel ({}, {}):       actual {:?}, expected {:?}",
                w.x, w.y, w.actual, w.expected
            )?;
        }
        Ok(())
    }
}

/// Why two images cannot be compared.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CompareError {
    #[error("image sizes differ: actual {actual_width}x{actual_height}, expected {expected_width}x{expected_height}")]
    SizeMismatch {
        actual_width: u32,
        actual_height: u32,
        expected_width: u32,
        expected_height: u32,
    },
    #[error("{which} frame holds {len} pixels but is {width}x{height}")]
    PixelCount {
        which: &'static str,
        len: usize,
        width: u32,
        height: u32,
    },
    #[error("ignore mask has {len} entries for {pixels} pixels")]
    MaskSize { len: usize, pixels: usize },
}

/// `+∞`, `−∞` and NaN as `null`, finite values as numbers (format-independent).
fn finite_or_null<S: serde::Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    if v.is_finite() {
        s.serialize_f64(*v)
    } else {
        s.serialize_none()
    }
}

/// A pixel's RGB as the 8-bit sRGB codes of the PNG.
fn encode(p: Vec4) -> [u8; 3] {
    [p.x, p.y, p.z].map(|c| quantize_u8(linear_to_srgb(c)))
}

/// Whether any RGB channel is NaN or infinite.
fn nonfinite(p: Vec4) -> bool {
    !p.truncate().is_finite()
}

/// Checks that a frame's buffer matches its size.
fn check_frame(which: &'static str, f: &Frame) -> Result<(), CompareError> {
    let pixels = f.width as usize * f.height as usize;
    if f.pixels.len() != pixels {
        return Err(CompareError::PixelCount {
            which,
            len: f.pixels.len(),
            width: f.width,
            height: f.height,
        });
    }
    Ok(())
}

/// Checks that both frames can be compared pixel by pixel.
fn check_sizes(actual: &Frame, expected: &Frame) -> Result<(), CompareError> {
    if (actual.width, actual.height) != (expected.width, expected.height) {
        return Err(CompareError::SizeMismatch {
            actual_width: actual.width,
            actual_height: actual.height,
            expected_width: expected.width,
            expected_height: expected.height,
        });
    }
    check_frame("actual", actual)?;
    check_frame("expected", expected)
}

/// [`check_sizes`], and an `ignore` mask (if any) of one entry per pixel.
fn check_inputs(
    actual: &Frame,
    expected: &Frame,
    ignore: Option<&[bool]>,
) -> Result<(), CompareError> {
    check_sizes(actual, expected)?;
    let pixels = actual.pixels.len();
    match ignore {
        Some(mask) if mask.len() != pixels => Err(CompareError::MaskSize {
            len: mask.len(),
            pixels,
        }),
        _ => Ok(()),
    }
}

/// Running sums over the interior pixels.
#[derive(Default)]
struct Accumulator {
    max_abs: [f64; 3],
    sum_sq: [f64; 3],
    linear_max_abs: [f64; 3],
    linear_sum_sq: [f64; 3],
    linear_count: u64,
    count: u64,
    over: u64,
    /// (score, index) of the worst pixel; non-finite pixels score +∞.
    worst: Option<(f64, usize)>,
}

impl Accumulator {
    /// Adds one interior pixel whose encoded differences are `codes`.
    fn add(&mut self, index: usize, a: Vec4, e: Vec4, codes: [f64; 3], over: bool) {
        self.count += 1;
        self.over += u64::from(over);
        for (c, &d) in codes.iter().enumerate() {
            let d = d / 255.0;
            self.max_abs[c] = self.max_abs[c].max(d);
            self.sum_sq[c] += d * d;
        }
        let finite = !nonfinite(a) && !nonfinite(e);
        if finite {
            self.linear_count += 1;
            for c in 0..3 {
                let d = (a[c] as f64 - e[c] as f64).abs();
                self.linear_max_abs[c] = self.linear_max_abs[c].max(d);
                self.linear_sum_sq[c] += d * d;
            }
        }
        let score = if finite {
            codes.iter().copied().fold(0.0, f64::max)
        } else {
            f64::INFINITY
        };
        if self.worst.is_none_or(|(s, _)| score > s) {
            self.worst = Some((score, index));
        }
    }
}

/// Per-channel RMSE from sums of squares.
fn rmse(sum_sq: [f64; 3], count: u64) -> [f64; 3] {
    sum_sq.map(|s| {
        if count == 0 {
            0.0
        } else {
            (s / count as f64).sqrt()
        }
    })
}

/// PSNR (dB, peak 1) of the mean of the per-channel sums of squares; `+∞` when exact.
fn psnr(sum_sq: [f64; 3], count: u64) -> f64 {
    let mse = sum_sq.iter().sum::<f64>() / (3 * count.max(1)) as f64;
    if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (1.0 / mse).log10()
    }
}

/// `num / den`, 0 when `den` is 0.
fn fraction(num: u64, den: u64) -> f64 {
    if den == 0 {
        0.0
    } else {
        num as f64 / den as f64
    }
}

/// Compares `actual` against `expected` under `policy`; `ignore[p] = true` excludes pixel
/// `p` from the interior metrics (typically the reference's `edge_mask`).
pub fn compare(
    actual: &Frame,
    expected: &Frame,
    policy: &Tolerance,
    ignore: Option<&[bool]>,
) -> Result<Report, CompareError> {
    check_inputs(actual, expected, ignore)?;
    let limit = policy.max_channel_error as f64 * 255.0 + CODE_SLACK;
    let mut acc = Accumulator::default();
    let (mut nonfinite_actual, mut nonfinite_expected) = (0u64, 0u64);
    let (mut ignored_pixels, mut ignored_over) = (0u64, 0u64);
    for (i, (&a, &e)) in actual.pixels.iter().zip(&expected.pixels).enumerate() {
        nonfinite_actual += u64::from(nonfinite(a));
        nonfinite_expected += u64::from(nonfinite(e));
        let (ca, ce) = (encode(a), encode(e));
        let codes = [0, 1, 2].map(|c| (ca[c] as f64 - ce[c] as f64).abs());
        let over = nonfinite(a) || nonfinite(e) || codes.iter().any(|&d| d > limit);
        if ignore.is_some_and(|m| m[i]) {
            ignored_pixels += 1;
            ignored_over += u64::from(over);
        } else {
            acc.add(i, a, e, codes, over);
        }
    }
    let fraction_over = fraction(acc.over, acc.count);
    let psnr_db = psnr(acc.sum_sq, acc.count);
    let passed = nonfinite_actual == 0
        && nonfinite_expected == 0
        && fraction_over <= policy.max_fraction_over as f64
        && psnr_db >= policy.min_psnr_db as f64
        && fraction(ignored_over, ignored_pixels) <= policy.max_ignored_fraction_over as f64;
    let width = actual.width as usize;
    let worst = acc.worst.map(|(_, i)| Worst {
        x: (i % width) as u32,
        y: (i / width) as u32,
        actual: actual.pixels[i].to_array(),
        expected: expected.pixels[i].to_array(),
    });
    Ok(Report {
        width: actual.width,
        height: actual.height,
        max_abs_error: acc.max_abs,
        rmse: rmse(acc.sum_sq, acc.count),
        psnr_db,
        linear_max_abs_error: acc.linear_max_abs,
        linear_rmse: rmse(acc.linear_sum_sq, acc.linear_count),
        interior_pixels: acc.count,
        pixels_over: acc.over,
        fraction_over,
        nonfinite_actual,
        nonfinite_expected,
        worst,
        ignored_pixels,
        ignored_over,
        passed,
    })
}

/// The float-domain policy of [`compare_linear`]: every interior pixel's linear, unclamped
/// R, G, B within `relative · max(|expected|, floor)` of the expected value.
///
/// # Where the default numbers come from
/// The GPU shades in `f32` at the rasterizer's interpolated attributes; the reference shades
/// in `f64` at attributes it interpolates itself from the same snapped vertices (8 sub-pixel
/// bits, same pixel centres). What separates them in an interior pixel:
/// - **`f32` arithmetic** of the shading: ~10 roundings per light, each within
///   2⁻²⁴ ≈ 6·10⁻⁸, with `pow(s, γ)` amplifying the relative error of `s` by `γ` (≤ 64 in
///   the tests' scenes): ≲ `70 · 2⁻²⁴ ≈ 4·10⁻⁶` relative. Negligible.
/// - **interpolation**: the two rasterizers evaluate the attributes at the same centre but
///   by different arithmetic (llvmpipe: `f32` plane equations from one vertex; the
///   reference: `f64` barycentrics), so the interpolated position and normal differ by a small
///   fraction of a texel's worth of attribute, which the shading passes on scaled by its
///   gradient: largest in specular lobes (×γ) and across a spot's cone edge, where the value
///   changes by its whole size within a few pixels. Measured on lavapipe over every scene the
///   8-bit policy judges: ≤ 2·10⁻⁴ absolute at values ≤ 0.12, i.e. ≤ 3.3·10⁻³ of
///   `max(|expected|, 0.1)` (the spot_and_point sample), typically ≤ 2·10⁻³.
///
/// Relative error grows without bound where the value goes to zero (a light's terminator,
/// a spot's cone edge, the tail of a specular lobe), so the bound is relative to
/// `max(|expected|, floor)`: below the floor it is absolute, `relative · floor`.
///
/// Defaults: `relative = 5·10⁻³` (1.5× the largest measured) and `floor = 0.1` (absolute
/// 5·10⁻⁴ in the dark, a fifth of an 8-bit sRGB step at 0.1). So an ambient term 1 % off fails
/// (10⁻² relative wherever ambient is half the pixel or more, and in every pixel of an
/// ambient-only scene), and so does an HDR value above 1 that is off by more than 0.5 %,
/// which the 8-bit comparison cannot see once both sides clamp.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LinearTolerance {
    /// Largest relative error of a channel (relative to `max(|expected|, floor)`).
    pub relative: f32,
    /// Magnitude below which the error is judged against `relative · floor` instead.
    pub floor: f32,
}

impl Default for LinearTolerance {
    fn default() -> Self {
        LinearTolerance {
            relative: 5e-3,
            floor: 0.1,
        }
    }
}

/// The result of [`compare_linear`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LinearReport {
    /// Largest `|actual − expected| / max(|expected|, floor)` over interior channels.
    pub max_relative_error: f64,
    /// Interior pixels (not ignored).
    pub interior_pixels: u64,
    /// Interior pixels with a channel over the tolerance, or non-finite in either image.
    pub pixels_over: u64,
    /// The interior pixel with the largest relative error (non-finite ranks first; the first
    /// in row-major order among equals).
    pub worst: Option<Worst>,
    /// No interior pixel over and no non-finite channel anywhere.
    pub passed: bool,
}

impl std::fmt::Display for LinearReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let verdict = if self.passed { "PASSED" } else { "FAILED" };
        writeln!(
            f,
            "{verdict} (linear): max relative error {:.3e}, {} of {} interior pixels over",
            self.max_relative_error, self.pixels_over, self.interior_pixels
        )?;
        if let Some(w) = &self.worst {
            writeln!(
                f,
                "  worst pixel ({}, {}): actual {:?}, expected {:?}",
                w.x, w.y, w.actual, w.expected
            )?;
        }
        Ok(())
    }
}

/// Compares the linear, unclamped RGB of `actual` against `expected` under `policy`
/// ([`LinearTolerance`]); `ignore` as in [`compare`]. A non-finite channel in either image,
/// in any pixel, fails.
pub fn compare_linear(
    actual: &Frame,
    expected: &Frame,
    policy: &LinearTolerance,
    ignore: Option<&[bool]>,
) -> Result<LinearReport, CompareError> {
    check_inputs(actual, expected, ignore)?;
    let floor = policy.floor as f64;
    let limit = policy.relative as f64;
    let (mut max_rel, mut interior, mut over) = (0.0f64, 0u64, 0u64);
    let mut any_nonfinite = false;
    let mut worst: Option<(f64, usize)> = None;
    for (i, (&a, &e)) in actual.pixels.iter().zip(&expected.pixels).enumerate() {
        let bad = nonfinite(a) || nonfinite(e);
        any_nonfinite |= bad;
        if ignore.is_some_and(|m| m[i]) {
            continue;
        }
        interior += 1;
        let score = if bad {
            f64::INFINITY
        } else {
            (0..3)
                .map(|c| (a[c] as f64 - e[c] as f64).abs() / (e[c] as f64).abs().max(floor))
                .fold(0.0, f64::max)
        };
        if score.is_finite() {
            max_rel = max_rel.max(score);
        }
        over += u64::from(score > limit);
        if worst.is_none_or(|(s, _)| score > s) {
            worst = Some((score, i));
        }
    }
    let width = actual.width as usize;
    Ok(LinearReport {
        max_relative_error: max_rel,
        interior_pixels: interior,
        pixels_over: over,
        worst: worst.map(|(_, i)| Worst {
            x: (i % width) as u32,
            y: (i / width) as u32,
            actual: actual.pixels[i].to_array(),
            expected: expected.pixels[i].to_array(),
        }),
        passed: over == 0 && !any_nonfinite,
    })
}

/// Colour for non-finite or missing pixels in the difference image.
pub const HEATMAP_INVALID: [u8; 3] = [255, 0, 255];

/// The ramp's stops: (error in codes, colour).
const HEATMAP_STOPS: [(f32, [f32; 3]); 5] = [
    (0.0, [0.0, 0.0, 0.0]),
    (2.0, [0.0, 0.0, 255.0]),
    (4.0, [0.0, 255.0, 0.0]),
    (6.0, [255.0, 255.0, 0.0]),
    (8.0, [255.0, 0.0, 0.0]),
];

/// The heat-map colour of an error of `codes` 8-bit codes (black 0 → blue 2 → green 4 →
/// yellow 6 → red ≥ 8, linear in between; NaN → magenta).
pub fn heatmap_color(codes: f32) -> [u8; 3] {
    if codes.is_nan() {
        return HEATMAP_INVALID;
    }
    let codes = codes.max(0.0);
    for pair in HEATMAP_STOPS.windows(2) {
        let ((e0, c0), (e1, c1)) = (pair[0], pair[1]);
        if codes <= e1 {
            let t = (codes - e0) / (e1 - e0);
            return [0, 1, 2].map(|k| (c0[k] + (c1[k] - c0[k]) * t).round() as u8);
        }
    }
    [255, 0, 0]
}

/// The colour of one pixel of the difference image.
fn diff_pixel(a: Option<Vec4>, e: Option<Vec4>) -> [u8; 3] {
    match (a, e) {
        (Some(a), Some(e)) if !nonfinite(a) && !nonfinite(e) => {
            let (ca, ce) = (encode(a), encode(e));
            let codes = (0..3).map(|c| ca[c].abs_diff(ce[c])).max().unwrap_or(0);
            heatmap_color(codes as f32)
        }
        _ => HEATMAP_INVALID,
    }
}

/// The difference image of two frames (see the module docs for the ramp). Frames of different
/// sizes give an image of the larger extent, magenta where either frame has no pixel.
pub fn diff_heatmap(actual: &Frame, expected: &Frame) -> image::RgbImage {
    let (w, h) = (
        actual.width.max(expected.width),
        actual.height.max(expected.height),
    );
    let get = |f: &Frame, x: u32, y: u32| {
        (x < f.width && y < f.height)
            .then(|| f.pixels.get((y * f.width + x) as usize).copied())
            .flatten()
    };
    image::RgbImage::from_fn(w, h, |x, y| {
        image::Rgb(diff_pixel(get(actual, x, y), get(expected, x, y)))
    })
}

/// Writes [`diff_heatmap`] as a PNG, atomically.
pub fn write_diff_png(path: &Path, actual: &Frame, expected: &Frame) -> Result<(), FrameError> {
    let img = diff_heatmap(actual, expected);
    Ok(crate::atomic::write_with(path, |tmp| {
        img.save_with_format(tmp, image::ImageFormat::Png)
            .map_err(|e| e.to_string())
    })?)
}

/// Writes `<name>.actual.png`, `<name>.expected.png` and `<name>.diff.png` into `dir`
/// (created if missing): what a failing image test leaves behind.
pub fn write_failure_images(
    dir: &Path,
    name: &str,
    actual: &Frame,
    expected: &Frame,
) -> Result<(), FrameError> {
    std::fs::create_dir_all(dir).map_err(|e| FrameError::Write {
        path: dir.to_owned(),
        reason: e.to_string(),
    })?;
    actual.save_png(&dir.join(format!("{name}.actual.png")))?;
    expected.save_png(&dir.join(format!("{name}.expected.png")))?;
    write_diff_png(&dir.join(format!("{name}.diff.png")), actual, expected)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_hits_its_stops() {
        assert_eq!(heatmap_color(0.0), [0, 0, 0]);
        assert_eq!(heatmap_color(2.0), [0, 0, 255]);
        assert_eq!(heatmap_color(4.0), [0, 255, 0]);
        assert_eq!(heatmap_color(6.0), [255, 255, 0]);
        assert_eq!(heatmap_color(8.0), [255, 0, 0]);
        assert_eq!(heatmap_color(200.0), [255, 0, 0]);
        assert_eq!(heatmap_color(f32::NAN), HEATMAP_INVALID);
    }

    #[test]
    fn psnr_of_a_known_mse() {
        assert!((psnr([0.01, 0.01, 0.01], 1) - 20.0).abs() < 1e-12);
        assert_eq!(psnr([0.0; 3], 10), f64::INFINITY);
    }
}
