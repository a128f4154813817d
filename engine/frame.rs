//! Linear float RGBA frames and their output as PNG (8-bit sRGB, clamped) and OpenEXR
//! (32-bit float, linear, unclamped). Files are written atomically ([`crate::atomic`]), so a
//! failure never leaves a partial file behind.
#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};

use glam::Vec4;

/// A linear RGBA float image, row-major, row 0 at the top. Alpha is coverage:
/// 1 where geometry was drawn, 0 for background pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Vec4>,
}

/// Writing a frame failed.
#[derive(Debug, thiserror::Error)]
pub enum FrameError {
    #[error("{path}: cannot write: {reason} (check that the folder exists and is writable)")]
    Write { path: PathBuf, reason: String },
    #[error("{path}: cannot read image: {reason}")]
    Read { path: PathBuf, reason: String },
    #[error("{path}: unsupported output extension (use .png or .exr)")]
    Extension { path: PathBuf },
}

impl From<crate::atomic::WriteError> for FrameError {
    fn from(e: crate::atomic::WriteError) -> Self {
        FrameError::Write {
            path: e.path,
            reason: e.cause,
        }
    }
}

/// The sRGB transfer function (IEC 61966-2-1) of a linear value clamped to [0, 1].
pub fn linear_to_srgb(v: f32) -> f32 {
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// The inverse of [`linear_to_srgb`].
pub fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.040_45 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// Quantizes an encoded value in [0, 1] to 8 bits, rounding to nearest.
pub fn quantize_u8(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}

/// The linear value of an 8-bit sRGB code (a table of [`srgb_to_linear`]).
pub fn srgb8_to_linear(code: u8) -> f32 {
    static TABLE: std::sync::OnceLock<[f32; 256]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| std::array::from_fn(|i| srgb_to_linear(i as f32 / 255.0)))[code as usize]
}

/// `quantize_u8(linear_to_srgb(v))`, exactly, without a `powf` per value: the encoding is
/// monotonic in `v`, so it is the number of code thresholds at or below `v`, where threshold
/// `k` is the smallest `f32` that encodes to `k` or more (found once by bisection over the
/// `f32` bit patterns, which are ordered like the non-negative values they encode).
pub fn encode_srgb8(v: f32) -> u8 {
    static THRESHOLDS: std::sync::OnceLock<[f32; 255]> = std::sync::OnceLock::new();
    let t = THRESHOLDS.get_or_init(|| {
        std::array::from_fn(|k| {
            let code = k as u8 + 1;
            let (mut lo, mut hi) = (0u32, 1.0f32.to_bits());
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if quantize_u8(linear_to_srgb(f32::from_bits(mid))) >= code {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            f32::from_bits(lo)
        })
    });
    if v.is_nan() {
        return 0;
    }
    t.partition_point(|&th| th <= v) as u8
}

/// PNG compression effort.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PngCompression {
    /// Fastest encoding (fdeflate, the Avg filter), larger files: the default, for regression
    /// runs.
    #[default]
    Fast,
    /// zlib's default level.
    Default,
    /// Smallest files, slowest.
    Best,
}

impl PngCompression {
    /// Parses `fast`, `default` or `best`.
    pub fn parse(name: &str) -> Option<PngCompression> {
        match name {
            "fast" => Some(PngCompression::Fast),
            "default" => Some(PngCompression::Default),
            "best" => Some(PngCompression::Best),
            _ => None,
        }
    }
}

/// A display image: clamped, sRGB-encoded, 8-bit RGB, row-major, row 0 at the top.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DisplayImage {
    pub width: u32,
    pub height: u32,
    /// `3 × width × height` bytes.
    pub rgb: Vec<u8>,
}

impl DisplayImage {
    /// The display encoding of a linear frame (clamp, sRGB, 8-bit; alpha dropped).
    pub fn from_frame(frame: &Frame) -> DisplayImage {
        DisplayImage {
            width: frame.width,
            height: frame.height,
            rgb: frame
                .pixels
                .iter()
                .flat_map(|p| [p.x, p.y, p.z].map(encode_srgb8))
                .collect(),
        }
    }

    /// The PNG file's bytes.
    pub fn encode_png(&self, compression: PngCompression) -> Result<Vec<u8>, String> {
        use image::codecs::png::{CompressionType, FilterType, PngEncoder};
        use image::ImageEncoder;
        let (level, filter) = match compression {
            // Measured on a 1080p frame: Avg encodes in 14 ms to 765 KB, Adaptive in 26 ms to
            // 729 KB; zlib's default level takes 170-380 ms whatever the filter.
            PngCompression::Fast => (CompressionType::Fast, FilterType::Avg),
            PngCompression::Default => (CompressionType::Default, FilterType::Adaptive),
            PngCompression::Best => (CompressionType::Best, FilterType::Adaptive),
        };
        let mut out = Vec::with_capacity(self.rgb.len() / 4);
        PngEncoder::new_with_quality(&mut out, level, filter)
            .write_image(
                &self.rgb,
                self.width,
                self.height,
                image::ExtendedColorType::Rgb8,
            )
            .map_err(|e| e.to_string())?;
        Ok(out)
    }

    /// Writes the PNG atomically.
    pub fn save_png(&self, path: &Path, compression: PngCompression) -> Result<(), FrameError> {
        let bytes = self
            .encode_png(compression)
            .map_err(|reason| FrameError::Write {
                path: path.to_owned(),
                reason,
            })?;
        Ok(crate::atomic::write(path, &bytes)?)
    }
}

impl Frame {
    /// A frame filled with one value.
    pub fn filled(width: u32, height: u32, value: Vec4) -> Frame {
        Frame {
            width,
            height,
            pixels: vec![value; width as usize * height as usize],
        }
    }

    /// The pixel at column `x`, row `y` (row 0 at the top).
    pub fn at(&self, x: u32, y: u32) -> Vec4 {
        self.pixels[(y * self.width + x) as usize]
    }

    /// Display encoding: clamp to [0, 1], sRGB transfer, 8-bit, RGB.
    pub fn to_srgb8(&self) -> Vec<[u8; 3]> {
        self.pixels
            .iter()
            .map(|p| [p.x, p.y, p.z].map(encode_srgb8))
            .collect()
    }

    /// Writes a PNG (`.png`) or OpenEXR (`.exr`) file, chosen by extension.
    pub fn save(&self, path: &Path) -> Result<(), FrameError> {
        match extension(path).as_deref() {
            Some("png") => self.save_png(path),
            Some("exr") => self.save_exr(path),
            _ => Err(FrameError::Extension {
                path: path.to_owned(),
            }),
        }
    }

    /// 8-bit sRGB PNG, clamped, fast compression.
    pub fn save_png(&self, path: &Path) -> Result<(), FrameError> {
        DisplayImage::from_frame(self).save_png(path, PngCompression::Fast)
    }

    /// 32-bit float RGBA OpenEXR, linear, unclamped.
    pub fn save_exr(&self, path: &Path) -> Result<(), FrameError> {
        let data: Vec<f32> = self.pixels.iter().flat_map(|p| p.to_array()).collect();
        let img = image::Rgba32FImage::from_raw(self.width, self.height, data)
            .expect("buffer size matches the frame");
        Ok(crate::atomic::write_with(path, |tmp| {
            image::DynamicImage::ImageRgba32F(img)
                .save_with_format(tmp, image::ImageFormat::OpenExr)
                .map_err(|e| e.to_string())
        })?)
    }

    /// Reads a PNG (decoded from sRGB to linear) or an EXR (linear) back into a frame.
    pub fn load(path: &Path) -> Result<Frame, FrameError> {
        let err = |reason: String| FrameError::Read {
            path: path.to_owned(),
            reason,
        };
        let img = image::open(path).map_err(|e| err(e.to_string()))?;
        let (width, height) = (img.width(), img.height());
        let pixels = match extension(path).as_deref() {
            Some("exr") | Some("hdr") => img
                .to_rgba32f()
                .pixels()
                .map(|p| Vec4::from_array(p.0))
                .collect(),
            _ => img
                .to_rgba8()
                .pixels()
                .map(|p| {
                    let c = p.0.map(|v| v as f32 / 255.0);
                    Vec4::new(
                        srgb_to_linear(c[0]),
                        srgb_to_linear(c[1]),
                        srgb_to_linear(c[2]),
                        c[3],
                    )
                })
                .collect(),
        };
        Ok(Frame {
            width,
            height,
            pixels,
        })
    }
}

fn extension(path: &Path) -> Option<String> {
    path.extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trips_and_hits_the_standard_breakpoints() {
        assert_eq!(quantize_u8(linear_to_srgb(0.0)), 0);
        assert_eq!(quantize_u8(linear_to_srgb(1.0)), 255);
        assert_eq!(quantize_u8(linear_to_srgb(2.0)), 255);
        // 18% grey encodes to 118 (0.4613 · 255 = 117.6).
        assert_eq!(quantize_u8(linear_to_srgb(0.18)), 118);
        for i in 0..=255u8 {
            let v = i as f32 / 255.0;
            assert_eq!(quantize_u8(linear_to_srgb(srgb_to_linear(v))), i);
        }
    }

    #[test]
    fn the_threshold_encoder_equals_the_transfer_function_everywhere() {
        // Every code boundary, its neighbouring floats, and a dense sweep with out-of-range
        // values: the table lookup must agree with clamp + sRGB + rounding bit for bit.
        let mut values = vec![-1.0, -0.0, 0.0, 1.0, 1.5, f32::INFINITY, f32::MIN_POSITIVE];
        for i in 0..=200_000u32 {
            values.push(i as f32 / 200_000.0);
        }
        for k in 1..=255u8 {
            // The first linear value that reaches code k, by the reference function.
            let mut v = 0.0f32;
            while quantize_u8(linear_to_srgb(v)) < k {
                v = (v + 1e-4).min(1.0);
            }
            for b in -3i32..=3 {
                values.push(f32::from_bits((v.to_bits() as i32 + b) as u32));
            }
        }
        for v in values {
            assert_eq!(encode_srgb8(v), quantize_u8(linear_to_srgb(v)), "v = {v:e}");
        }
        assert_eq!(encode_srgb8(f32::NAN), 0);
    }

    #[test]
    fn srgb8_decoding_round_trips_every_code() {
        for c in 0..=255u8 {
            assert_eq!(encode_srgb8(srgb8_to_linear(c)), c);
        }
    }

    #[test]
    fn png_encodings_decode_to_the_same_pixels() {
        let f = Frame {
            width: 7,
            height: 3,
            pixels: (0..21)
                .map(|i| Vec4::new(i as f32 / 20.0, 0.5, 1.0 - i as f32 / 20.0, 1.0))
                .collect(),
        };
        let d = DisplayImage::from_frame(&f);
        for c in [
            PngCompression::Fast,
            PngCompression::Default,
            PngCompression::Best,
        ] {
            let png = d.encode_png(c).unwrap();
            let back = image::load_from_memory(&png).unwrap().to_rgb8();
            assert_eq!(back.as_raw(), &d.rgb, "{c:?}");
        }
    }

    #[test]
    fn unwritable_path_leaves_nothing_behind() {
        let dir = std::env::temp_dir().join(format!("ambit-frame-{}", std::process::id()));
        let f = Frame::filled(3, 2, Vec4::ONE);
        let missing = dir.join("no/such/folder/x.png");
        assert!(matches!(f.save(&missing), Err(FrameError::Write { .. })));
        assert!(!missing.exists());
    }

    #[test]
    fn exr_round_trips_unclamped_values() {
        let dir = std::env::temp_dir();
        let path = dir.join(format!("ambit-frame-{}.exr", std::process::id()));
        let mut f = Frame::filled(5, 3, Vec4::new(2.5, -0.25, 1e-3, 1.0));
        f.pixels[7] = Vec4::new(100.0, 0.5, 0.0, 0.0);
        f.save(&path).unwrap();
        let g = Frame::load(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(f, g);
    }
}
