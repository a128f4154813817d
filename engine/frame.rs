//! Linear float RGBA frames and their output as PNG (8-bit sRGB, clamped) and OpenEXR
//! (32-bit float, linear, unclamped). Files are written atomically ([`crate::atomic`]), so a
//! failure never leaves a partial file behind.
#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};

use glam::Vec4;

use crate::atomic::Folder;
use crate::color::{encode_srgb8, srgb_to_linear};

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
    #[error("{path}: cannot write: {reason} ({})", crate::atomic::remedy(reason))]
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
        let _t = crate::timings::phase("encode PNG");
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

    /// Starts encoding the PNG on a thread of its own (`png encoder`), so that the caller's
    /// next work overlaps it: `ambit render` tears its device down meanwhile (~25 ms of a
    /// 1080p frame's ~30 ms encoding). [`PngEncoding::save`] waits and writes.
    pub fn encode_png_in_background(self, compression: PngCompression) -> PngEncoding {
        let image = std::sync::Arc::new(self);
        let shared = std::sync::Arc::clone(&image);
        match std::thread::Builder::new()
            .name("png encoder".into())
            .spawn(move || shared.encode_png(compression))
        {
            Ok(handle) => PngEncoding(Encoding::Thread(handle)),
            // No thread to be had: encode here, now.
            Err(_) => PngEncoding(Encoding::Done(image.encode_png(compression))),
        }
    }

    /// Writes the PNG atomically.
    pub fn save_png(&self, path: &Path, compression: PngCompression) -> Result<(), FrameError> {
        self.save_png_in(path, compression, Folder::Create)
    }

    /// [`DisplayImage::save_png`], with the folder rule given.
    pub fn save_png_in(
        &self,
        path: &Path,
        compression: PngCompression,
        folder: Folder,
    ) -> Result<(), FrameError> {
        let bytes = self
            .encode_png(compression)
            .map_err(|reason| FrameError::Write {
                path: path.to_owned(),
                reason,
            })?;
        Ok(crate::atomic::write_in(path, folder, &bytes)?)
    }
}

/// A PNG being encoded ([`DisplayImage::encode_png_in_background`]).
pub struct PngEncoding(Encoding);

enum Encoding {
    Thread(std::thread::JoinHandle<Result<Vec<u8>, String>>),
    Done(Result<Vec<u8>, String>),
}

impl PngEncoding {
    /// Waits for the encoding and writes the PNG atomically, as [`DisplayImage::save_png`]
    /// does (an encoding error is reported for `path`, and nothing is written).
    pub fn save(self, path: &Path) -> Result<(), FrameError> {
        let encoded = match self.0 {
            Encoding::Thread(handle) => match handle.join() {
                Ok(result) => result,
                Err(panic) => std::panic::resume_unwind(panic),
            },
            Encoding::Done(result) => result,
        };
        let bytes = encoded.map_err(|reason| FrameError::Write {
            path: path.to_owned(),
            reason,
        })?;
        Ok(crate::atomic::write_in(path, Folder::Create, &bytes)?)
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
        self.save_exr_in(path, Folder::Create)
    }

    /// [`Frame::save_exr`], with the folder rule given.
    pub fn save_exr_in(&self, path: &Path, folder: Folder) -> Result<(), FrameError> {
        let _t = crate::timings::phase("encode EXR");
        let data: Vec<f32> = self.pixels.iter().flat_map(|p| p.to_array()).collect();
        let img = image::Rgba32FImage::from_raw(self.width, self.height, data)
            .expect("buffer size matches the frame");
        Ok(crate::atomic::write_with_in(path, folder, |tmp| {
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
        let dir = crate::testdata::Scratch::new("frame");
        // Missing folders are created; a file standing where a folder must be is not.
        std::fs::write(dir.join("blocker"), b"").unwrap();
        let f = Frame::filled(3, 2, Vec4::ONE);
        let blocked = dir.join("blocker/folder/x.png");
        assert!(matches!(f.save(&blocked), Err(FrameError::Write { .. })));
        assert!(!blocked.exists());
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            1,
            "nothing left beside it"
        );
    }

    #[test]
    fn exr_round_trips_unclamped_values() {
        let dir = crate::testdata::Scratch::new("frame-exr");
        let path = dir.join("f.exr");
        let mut f = Frame::filled(5, 3, Vec4::new(2.5, -0.25, 1e-3, 1.0));
        f.pixels[7] = Vec4::new(100.0, 0.5, 0.0, 0.0);
        f.save(&path).unwrap();
        let g = Frame::load(&path).unwrap();
        assert_eq!(f, g);
    }

    #[test]
    fn a_png_encoded_in_the_background_is_the_same_file_and_fails_the_same_way() {
        let dir = crate::testdata::Scratch::new("frame-bg");
        let f = Frame {
            width: 9,
            height: 4,
            pixels: (0..36)
                .map(|i| Vec4::new(i as f32 / 35.0, 0.25, 1.0, 1.0))
                .collect(),
        };
        let d = DisplayImage::from_frame(&f);
        let (here, there) = (dir.join("here.png"), dir.join("sub/there.png"));
        d.save_png(&here, PngCompression::Fast).unwrap();
        d.clone()
            .encode_png_in_background(PngCompression::Fast)
            .save(&there)
            .unwrap();
        assert_eq!(
            std::fs::read(&here).unwrap(),
            std::fs::read(&there).unwrap()
        );
        // An image the encoder refuses (no pixels) is reported for its path; nothing written.
        let empty = DisplayImage {
            width: 0,
            height: 0,
            rgb: Vec::new(),
        };
        let refused = dir.join("refused.png");
        let err = empty
            .encode_png_in_background(PngCompression::Fast)
            .save(&refused)
            .unwrap_err();
        assert!(
            matches!(&err, FrameError::Write { path, .. } if path == &refused),
            "{err}"
        );
        assert!(!refused.exists());
    }

    #[test]
    fn srgb8_codes_are_the_transfer_function_of_each_channel() {
        // Published points of the sRGB encoding (IEC 61966-2-1), clamped outside [0, 1].
        let f = Frame {
            width: 3,
            height: 2,
            pixels: vec![
                Vec4::new(0.0, 1.0, 0.6, 1.0),
                Vec4::new(0.0031308, 0.2140, 0.0, 0.0),
                Vec4::new(-1.0, 2.0, 0.01, 1.0),
                Vec4::new(0.18, 0.9, 0.05, 1.0),
                Vec4::new(1.0, 0.0, 1.0, 1.0),
                Vec4::new(0.001, 0.7, 0.3, 1.0),
            ],
        };
        let codes = f.to_srgb8();
        assert_eq!(codes[0], [0, 255, 203]);
        assert_eq!(codes[1], [10, 127, 0]);
        assert_eq!(codes[2], [0, 255, 25]);
        assert_eq!(codes[4], [255, 0, 255]);
        let display = DisplayImage::from_frame(&f);
        let flat: Vec<u8> = codes.iter().flatten().copied().collect();
        assert_eq!(flat, display.rgb);
    }
}
