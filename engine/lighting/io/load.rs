//! Loading environment images from files: equirect `.hdr`/`.exr`, KTX 1/2 cubemaps, folders
//! of six face images; every loader refuses non-finite radiance and sizes over
//! [`super::MAX_SAMPLES`] ([`super::check_size`]) before anything large is allocated.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::path::Path;

use glam::Vec3;

use crate::color::srgb_to_linear;

use crate::lighting::environment::Environment;
use crate::lighting::image::cubemap::{self, Cubemap};
use crate::lighting::image::equirect::Equirect;
use crate::lighting::image::resample::{box_filtered_cubemap, equirect_to_cubemap};
use crate::lighting::io::error::{
    check_size, format_err, non_finite, read_err, EnvironmentError, MEMORY_BUDGET,
};
use crate::lighting::io::ktx;
use crate::lighting::io::rgbe::{self, RgbeError};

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
            EnvironmentImage::Equirect(e) => equirect_to_cubemap(e, size, 4),
            EnvironmentImage::Cubemap(c) if c.size == size => c.clone(),
            EnvironmentImage::Cubemap(c) => box_filtered_cubemap(size, 4, |d| c.sample_f64(d)),
        }
    }
}

fn rgbe_err(path: &Path, reason: RgbeError) -> EnvironmentError {
    EnvironmentError::Rgbe {
        path: path.to_owned(),
        reason,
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
        } = rgbe::layout(&bytes).map_err(|e| rgbe_err(path, e))?
        {
            check_size(
                path,
                what(width, height),
                (width as u64 * height as u64).saturating_mul(faces),
            )?;
            let _t = crate::timings::phase("decode RGBE");
            if let Some(pixels) =
                rgbe::decode(&bytes, width, height, data).map_err(|e| rgbe_err(path, e))?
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
                v.map(srgb_to_linear)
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
/// recognized by its identifier.
pub fn load_ktx(path: &Path) -> Result<Cubemap, EnvironmentError> {
    let bytes = std::fs::read(path).map_err(|e| read_err(path, e))?;
    if let Some(size) = ktx::face_size(&bytes) {
        check_size(
            path,
            format!("a cube of 6 faces of {size}x{size}"),
            (size as u64).saturating_mul(size as u64).saturating_mul(6),
        )?;
    }
    let cube = ktx::read(&bytes).map_err(|reason| EnvironmentError::Ktx {
        path: path.to_owned(),
        reason,
    })?;
    if let Some((f, i, j)) = cube.first_non_finite() {
        let loc = format!("face {} texel ({i}, {j})", cubemap::FACE_NAMES[f]);
        return Err(non_finite(path, loc, cube.texel(f, i, j)));
    }
    Ok(cube)
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
