//! A fast decoder for the common layout of Radiance RGBE (`.hdr`) files: header `#?RADIANCE`
//! or `#?RGBE`, `FORMAT=32-bit_rle_rgbe` (or none), dimensions `-Y H +X W`, every scanline in
//! the per-component run-length encoding that Radiance writes for widths 8..=32767. The file is
//! decoded from memory, scanlines in parallel (one cheap sequential pass finds where each
//! starts). Values are bit-identical to the `image` crate's decoder, which [`decode`]'s caller
//! uses for every other layout ([`Layout::Other`]).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use glam::Vec3;

/// Why a Radiance file in the common layout cannot be decoded (scanlines count from 0 at the
/// top).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RgbeError {
    /// The header never ends.
    #[error("header has no end (no empty line before the dimensions)")]
    UnterminatedHeader,
    /// The file ends before scanline `row` starts.
    #[error("pixel data ends at scanline {row} of {height}")]
    EndsAtScanline {
        /// The scanline.
        row: usize,
        /// The image height.
        height: usize,
    },
    /// The file ends inside scanline `row`.
    #[error("pixel data ends inside scanline {row} of {height}")]
    EndsInsideScanline {
        /// The scanline.
        row: usize,
        /// The image height.
        height: usize,
    },
    /// A scanline's marker states another width than the header's.
    #[error("scanline {row} of {height} says it has {len} pixels, the image is {width} wide")]
    ScanlineWidth {
        /// The scanline.
        row: usize,
        /// The image height.
        height: usize,
        /// The width the scanline states.
        len: usize,
        /// The header's width.
        width: usize,
    },
    /// A run of length 0 or one past the end of the scanline.
    #[error("scanline {row} of {height}: bad run length {run} at pixel {x}")]
    BadRun {
        /// The scanline.
        row: usize,
        /// The image height.
        height: usize,
        /// The run byte.
        run: u8,
        /// The pixel the run starts at.
        x: usize,
    },
}

/// What the header says about the pixel data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    /// The common layout: `width × height` pixels from byte `data` on.
    Rle {
        /// Pixels per scanline.
        width: u32,
        /// Scanlines.
        height: u32,
        /// Offset of the first scanline in the file.
        data: usize,
    },
    /// Anything else (other orientations, XYZE, flat or old-RLE scanlines): not handled here.
    Other,
}

/// Reads the header of `bytes` (module docs). Errors only for a header that cannot be valid.
pub fn layout(bytes: &[u8]) -> Result<Layout, RgbeError> {
    let mut pos = 0;
    let line = |pos: &mut usize| -> Option<&[u8]> {
        let rest = bytes.get(*pos..)?;
        let end = rest.iter().position(|&b| b == b'\n')?;
        *pos += end + 1;
        Some(&rest[..end])
    };
    let Some(first) = line(&mut pos) else {
        return Ok(Layout::Other);
    };
    if first != b"#?RADIANCE" && first != b"#?RGBE" {
        return Ok(Layout::Other);
    }
    loop {
        let Some(l) = line(&mut pos) else {
            return Err(RgbeError::UnterminatedHeader);
        };
        if l.is_empty() {
            break;
        }
        if let Some(format) = l.strip_prefix(b"FORMAT=") {
            if format.trim_ascii() != b"32-bit_rle_rgbe" {
                return Ok(Layout::Other);
            }
        }
    }
    let Some(dims) = line(&mut pos) else {
        return Ok(Layout::Other);
    };
    let text = String::from_utf8_lossy(dims);
    let parts: Vec<&str> = text.split_whitespace().collect();
    let (height, width) = match parts[..] {
        ["-Y", h, "+X", w] => match (h.parse::<u32>(), w.parse::<u32>()) {
            (Ok(h), Ok(w)) => (h, w),
            _ => return Ok(Layout::Other),
        },
        _ => return Ok(Layout::Other),
    };
    if !(8..=0x7fff).contains(&width) || height == 0 {
        return Ok(Layout::Other);
    }
    Ok(Layout::Rle {
        width,
        height,
        data: pos,
    })
}

/// Decodes the pixels of a [`Layout::Rle`] file, row-major from the top row. `Ok(None)` when a
/// scanline is not in the per-component RLE (the caller falls back to a general decoder);
/// an error names the scanline and what is wrong with it.
pub fn decode(
    bytes: &[u8],
    width: u32,
    height: u32,
    data: usize,
) -> Result<Option<Vec<Vec3>>, RgbeError> {
    let (w, h) = (width as usize, height as usize);
    // Where each scanline starts: walk the runs without writing anything.
    let mut starts = Vec::with_capacity(h);
    let mut pos = data;
    for j in 0..h {
        starts.push(pos);
        let marker = bytes
            .get(pos..pos + 4)
            .ok_or(RgbeError::EndsAtScanline { row: j, height: h })?;
        if marker[0] != 2 || marker[1] != 2 || marker[2] & 0x80 != 0 {
            return Ok(None);
        }
        let len = ((marker[2] as usize) << 8) | marker[3] as usize;
        if len != w {
            return Err(RgbeError::ScanlineWidth {
                row: j,
                height: h,
                len,
                width: w,
            });
        }
        pos += 4;
        for _component in 0..4 {
            let mut x = 0;
            while x < w {
                let &run = bytes
                    .get(pos)
                    .ok_or(RgbeError::EndsInsideScanline { row: j, height: h })?;
                let (count, skip) = if run > 128 {
                    (run as usize - 128, 2)
                } else {
                    (run as usize, 1 + run as usize)
                };
                if count == 0 || x + count > w {
                    return Err(RgbeError::BadRun {
                        row: j,
                        height: h,
                        run,
                        x,
                    });
                }
                x += count;
                pos += skip;
            }
        }
        if pos > bytes.len() {
            return Err(RgbeError::EndsInsideScanline { row: j, height: h });
        }
    }
    let mut pixels = vec![Vec3::ZERO; w * h];
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(h);
    let rows_per = h.div_ceil(threads);
    std::thread::scope(|scope| {
        for (t, out) in pixels.chunks_mut(rows_per * w).enumerate() {
            let starts = &starts[t * rows_per..];
            scope.spawn(move || {
                let mut planes = vec![0u8; 4 * w];
                for (row, &start) in out.chunks_mut(w).zip(starts) {
                    decode_row(&bytes[start + 4..], w, &mut planes);
                    let (rgb, e) = planes.split_at(3 * w);
                    for (x, p) in row.iter_mut().enumerate() {
                        *p = to_float([rgb[x], rgb[w + x], rgb[2 * w + x]], e[x]);
                    }
                }
            });
        }
    });
    Ok(Some(pixels))
}

/// Decodes the four component planes of one scanline (already validated by the scan).
fn decode_row(mut src: &[u8], w: usize, planes: &mut [u8]) {
    for plane in planes.chunks_mut(w) {
        let mut x = 0;
        while x < w {
            let run = src[0];
            if run > 128 {
                let n = run as usize - 128;
                plane[x..x + n].fill(src[1]);
                x += n;
                src = &src[2..];
            } else {
                let n = run as usize;
                plane[x..x + n].copy_from_slice(&src[1..1 + n]);
                x += n;
                src = &src[1 + n..];
            }
        }
    }
}

/// RGBE to linear float, exactly as the `image` crate computes it (`(c / 256)·2^(e − 128)`
/// through the same f32 operations; `e = 0` is black).
fn to_float(c: [u8; 3], e: u8) -> Vec3 {
    let exp = f32::from_bits(if e > 1 {
        ((e - 1) as u32) << 23
    } else {
        (e as u32) << 22
    }) * 0.00390625;
    Vec3::new(exp * c[0] as f32, exp * c[1] as f32, exp * c[2] as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_exponent_decodes_to_c_over_256_times_two_to_the_e_minus_128() {
        // Exact in f32 for every 8-bit mantissa c and exponent e ≥ 1 (down to 2⁻¹³⁵).
        for e in 1..=255u8 {
            for c in [1u8, 7, 128, 255] {
                let want = (c as f64 / 256.0 * 2f64.powi(e as i32 - 128)) as f32;
                assert_eq!(to_float([c, c, c], e), Vec3::splat(want), "c {c}, e {e}");
            }
        }
        assert_eq!(to_float([255, 255, 255], 0), Vec3::ZERO);
    }

    fn encode(width: u32, height: u32, pixels: &[Vec3]) -> Vec<u8> {
        let rgb: Vec<image::Rgb<f32>> = pixels.iter().map(|p| image::Rgb(p.to_array())).collect();
        let mut bytes = Vec::new();
        image::codecs::hdr::HdrEncoder::new(&mut bytes)
            .encode(&rgb, width as usize, height as usize)
            .unwrap();
        bytes
    }

    fn image_decode(bytes: &[u8]) -> Vec<Vec3> {
        let img = image::load_from_memory_with_format(bytes, image::ImageFormat::Hdr).unwrap();
        img.into_rgb32f()
            .pixels()
            .map(|p| Vec3::from_array(p.0))
            .collect()
    }

    #[test]
    fn matches_the_image_crate_bit_for_bit() {
        // Runs (constant stretches), literals (noise), zeros and a wide exponent range.
        let (w, h) = (301u32, 7u32);
        let mut state = 12345u32;
        let pixels: Vec<Vec3> = (0..w * h)
            .map(|k| {
                state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                let r = (state >> 8) as f32 / (1u32 << 24) as f32;
                match (k / 40) % 3 {
                    0 => Vec3::splat(0.5),
                    1 => Vec3::new(r * 1e4, r * 1e-3, 0.0),
                    _ => Vec3::new(r, 2.0 * r, 3.0 * r),
                }
            })
            .collect();
        let bytes = encode(w, h, &pixels);
        let Layout::Rle {
            width,
            height,
            data,
        } = layout(&bytes).unwrap()
        else {
            panic!("not the common layout");
        };
        assert_eq!((width, height), (w, h));
        let ours = decode(&bytes, width, height, data).unwrap().unwrap();
        let theirs = image_decode(&bytes);
        assert_eq!(ours.len(), theirs.len());
        for (a, b) in ours.iter().zip(&theirs) {
            assert_eq!(
                a.to_array().map(f32::to_bits),
                b.to_array().map(f32::to_bits)
            );
        }
        // Not a copy of the input: RGBE rounds, to within 1/256 of the largest component.
        let k = 2 * 40 + 3;
        let rel = (ours[k] - pixels[k]).abs().max_element() / pixels[k].max_element();
        assert!(rel > 0.0 && rel < 1.0 / 128.0, "{rel}");
    }

    #[test]
    fn truncated_and_corrupt_data_name_the_scanline() {
        let pixels = vec![Vec3::new(0.3, 0.2, 0.1); 64 * 4];
        let bytes = encode(64, 4, &pixels);
        let Layout::Rle { data, .. } = layout(&bytes).unwrap() else {
            panic!("not the common layout");
        };
        let cut = &bytes[..bytes.len() - 3];
        let e = decode(cut, 64, 4, data).unwrap_err();
        assert!(e.to_string().contains("scanline 3 of 4"), "{e}");
        let mut bad = bytes.clone();
        bad[data + 4] = 128 + 65; // a run of 65 in a 64-pixel line
        let e = decode(&bad, 64, 4, data).unwrap_err();
        assert_eq!(
            e.to_string(),
            "scanline 0 of 4: bad run length 193 at pixel 0"
        );
        let e = decode(&bytes, 65, 4, data).unwrap_err();
        assert_eq!(
            e,
            RgbeError::ScanlineWidth {
                row: 0,
                height: 4,
                len: 64,
                width: 65
            }
        );
    }

    #[test]
    fn other_layouts_are_left_to_the_general_decoder() {
        assert_eq!(
            layout(b"#?RADIANCE\nFORMAT=32-bit_rle_xyze\n\n-Y 8 +X 8\n"),
            Ok(Layout::Other)
        );
        assert_eq!(layout(b"#?RADIANCE\n\n+X 8 -Y 8\n"), Ok(Layout::Other));
        assert_eq!(layout(b"#?RADIANCE\n\n-Y 8 +X 4\n"), Ok(Layout::Other));
        assert_eq!(
            layout(b"#?RGBE\nEXPOSURE=1\n\n-Y 2 +X 9\nrest"),
            Ok(Layout::Rle {
                width: 9,
                height: 2,
                data: 29
            })
        );
        assert_eq!(
            layout(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n"),
            Err(RgbeError::UnterminatedHeader)
        );
        // Flat scanlines (first bytes are not the 2, 2 marker).
        let flat = b"#?RADIANCE\n\n-Y 1 +X 8\n\x10\x10\x10\x80";
        let Layout::Rle {
            width,
            height,
            data,
        } = layout(flat).unwrap()
        else {
            panic!("not the common layout");
        };
        assert_eq!(decode(flat, width, height, data), Ok(None));
    }
}
