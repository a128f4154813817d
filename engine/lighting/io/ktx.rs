//! Minimal readers for float cubemaps in KTX containers (mip level 0 only).
//!
//! - KTX 2.0 (<https://registry.khronos.org/KTX/specs/2.0/ktxspec.v2.html>): `faceCount = 6`,
//!   no supercompression, `vkFormat` one of `R16G16B16A16_SFLOAT` (97), `R16G16B16_SFLOAT` (90),
//!   `R32G32B32A32_SFLOAT` (109), `R32G32B32_SFLOAT` (106), `B10G11R11_UFLOAT_PACK32` (122).
//!   The DFD and key/value data are ignored; rows are tightly packed, row 0 first.
//! - KTX 1.1 (<https://registry.khronos.org/KTX/specs/1.0/ktxspec.v1.html>): cubemaps with
//!   `glInternalFormat = GL_R11F_G11F_B10F` (0x8C3A), as Filament's `cmgen` writes them. Faces
//!   `+X..−Z`, top row first, each face and row padded to 4 bytes.
//!
//! Parsers take the file's bytes and return the reason of a failure as a [`KtxError`]; the
//! caller adds the file name ([`crate::lighting::io::EnvironmentError::Ktx`]). Alpha is
//! dropped.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use glam::Vec3;

use crate::lighting::image::cubemap::Cubemap;

/// Why a KTX file cannot be read as a cubemap.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum KtxError {
    /// The file does not start with the identifier of `expected` (`"KTX 1"`, `"KTX 2"`, or
    /// `"KTX"` for either).
    #[error("not a {expected} file (bad identifier)")]
    BadIdentifier {
        /// The container looked for.
        expected: &'static str,
    },
    /// The file ends before a field or the data it needs.
    #[error("truncated: needs bytes {start}..{end} of {len}")]
    Truncated {
        /// First byte needed.
        start: usize,
        /// One past the last byte needed.
        end: usize,
        /// The file's length.
        len: usize,
    },
    /// A KTX 1 endianness field that is neither order.
    #[error("bad endianness field {0:#010x}")]
    Endianness(u32),
    /// A KTX 1 `glInternalFormat` other than `GL_R11F_G11F_B10F`.
    #[error("unsupported glInternalFormat {0:#06x} (only GL_R11F_G11F_B10F, 0x8C3A)")]
    GlFormat(u32),
    /// A KTX 2 `vkFormat` outside the module's list.
    #[error(
        "unsupported vkFormat {0} (use R16G16B16A16_SFLOAT, R32G32B32A32_SFLOAT, \
         B10G11R11_UFLOAT_PACK32 or their RGB variants)"
    )]
    VkFormat(u32),
    /// A KTX 2 supercompression scheme other than none.
    #[error("supercompression scheme {0} is not supported (only none)")]
    Supercompression(u32),
    /// The header does not describe one square cubemap.
    #[error("not a square cubemap ({width}x{height}x{depth}, {faces} faces, {layers} layers)")]
    NotSquareCube {
        /// `pixelWidth`.
        width: u32,
        /// `pixelHeight`.
        height: u32,
        /// `pixelDepth`.
        depth: u32,
        /// `faceCount` (`numberOfFaces`).
        faces: u32,
        /// `layerCount` (`numberOfArrayElements`).
        layers: u32,
    },
    /// A face larger than [`MAX_FACE_SIZE`].
    #[error("face size {0} is larger than the {MAX_FACE_SIZE} texels supported")]
    FaceTooLarge(u32),
    /// Six faces of this size do not fit in memory's address space.
    #[error("{0}x{0} faces are too large")]
    FacesTooLarge(usize),
    /// A KTX 1 mip 0 `imageSize` that is neither one face's size nor six faces'.
    #[error("mip 0 imageSize {image_size} does not match {size}x{size} faces of 4-byte texels")]
    ImageSize {
        /// The `imageSize` field.
        image_size: usize,
        /// The face size.
        size: usize,
    },
    /// A KTX 2 level 0 shorter than six faces.
    #[error("level 0 holds {have} bytes, a {size}x{size} cube needs {need}")]
    LevelTooShort {
        /// `byteLength` of level 0.
        have: u64,
        /// The face size.
        size: usize,
        /// The bytes six faces need.
        need: usize,
    },
    /// A KTX 2 level offset beyond the address space.
    #[error("level offset {0} too large")]
    LevelOffset(u64),
}

const KTX1_ID: [u8; 12] = [
    0xAB, 0x4B, 0x54, 0x58, 0x20, 0x31, 0x31, 0xBB, 0x0D, 0x0A, 0x1A, 0x0A,
];
const KTX2_ID: [u8; 12] = [
    0xAB, 0x4B, 0x54, 0x58, 0x20, 0x32, 0x30, 0xBB, 0x0D, 0x0A, 0x1A, 0x0A,
];
const GL_R11F_G11F_B10F: u32 = 0x8C3A;

/// Whether `bytes` start with the KTX 1 identifier.
pub fn is_ktx1(bytes: &[u8]) -> bool {
    bytes.starts_with(&KTX1_ID)
}

/// Whether `bytes` start with the KTX 2 identifier.
pub fn is_ktx2(bytes: &[u8]) -> bool {
    bytes.starts_with(&KTX2_ID)
}

/// The face width a KTX 1 or 2 header claims (before anything else is checked), if the
/// header is there.
pub fn face_size(bytes: &[u8]) -> Option<u32> {
    let at = |k: usize| -> Option<u32> {
        let b: [u8; 4] = bytes.get(k..k + 4)?.try_into().ok()?;
        Some(u32::from_le_bytes(b))
    };
    if is_ktx1(bytes) {
        let w = at(16 + 4 * 5)?;
        Some(if at(12)? == 0x0403_0201 {
            w
        } else {
            w.swap_bytes()
        })
    } else if is_ktx2(bytes) {
        at(12 + 4 * 2)
    } else {
        None
    }
}

/// Reads mip 0 of a KTX 1 or KTX 2 cubemap, whichever the identifier says.
pub fn read(bytes: &[u8]) -> Result<Cubemap, KtxError> {
    if is_ktx1(bytes) {
        read_ktx1(bytes)
    } else if is_ktx2(bytes) {
        read_ktx2(bytes)
    } else {
        Err(KtxError::BadIdentifier { expected: "KTX" })
    }
}

/// Little-endian field reader with bounds checks.
struct Reader<'a> {
    bytes: &'a [u8],
    big_endian: bool,
}

impl Reader<'_> {
    fn slice(&self, at: usize, len: usize) -> Result<&[u8], KtxError> {
        at.checked_add(len)
            .and_then(|end| self.bytes.get(at..end))
            .ok_or(KtxError::Truncated {
                start: at,
                end: at.saturating_add(len),
                len: self.bytes.len(),
            })
    }
    fn u32(&self, at: usize) -> Result<u32, KtxError> {
        let s = self.slice(at, 4)?;
        let b = [s[0], s[1], s[2], s[3]];
        Ok(if self.big_endian {
            u32::from_be_bytes(b)
        } else {
            u32::from_le_bytes(b)
        })
    }
    fn u64(&self, at: usize) -> Result<u64, KtxError> {
        let s = self.slice(at, 8)?;
        let b = std::array::from_fn(|k| s[k]);
        Ok(u64::from_le_bytes(b))
    }
}

/// Decodes an IEEE binary16 value.
pub fn f16_to_f32(h: u16) -> f32 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exp = ((h >> 10) & 0x1F) as i32;
    let man = (h & 0x3FF) as f32;
    sign * match exp {
        0 => man * 2f32.powi(-24),
        31 if man == 0.0 => f32::INFINITY,
        31 => f32::NAN,
        _ => (1.0 + man / 1024.0) * 2f32.powi(exp - 15),
    }
}

/// Decodes an unsigned small float with 5 exponent bits and `mbits` mantissa bits
/// (the 11- and 10-bit components of `B10G11R11_UFLOAT`).
fn ufloat(bits: u32, mbits: u32) -> f32 {
    let exp = (bits >> mbits) as i32;
    let scale = (1u32 << mbits) as f32;
    let man = (bits & ((1 << mbits) - 1)) as f32;
    match exp {
        0 => man / scale * 2f32.powi(-14),
        31 if man == 0.0 => f32::INFINITY,
        31 => f32::NAN,
        _ => (1.0 + man / scale) * 2f32.powi(exp - 15),
    }
}

/// Decodes a packed `B10G11R11_UFLOAT` texel (R in bits 0..11, G 11..22, B 22..32).
pub fn r11g11b10_to_rgb(p: u32) -> Vec3 {
    Vec3::new(
        ufloat(p & 0x7FF, 6),
        ufloat((p >> 11) & 0x7FF, 6),
        ufloat(p >> 22, 5),
    )
}

/// Largest accepted face size (texels): bigger headers are rejected before any arithmetic or
/// allocation depends on them.
pub const MAX_FACE_SIZE: u32 = 16384;

/// Refuses a header that is not one square cube face set of at most [`MAX_FACE_SIZE`].
fn check_cube(
    width: u32,
    height: u32,
    depth: u32,
    faces: u32,
    layers: u32,
) -> Result<(), KtxError> {
    if faces != 6 || layers > 1 || depth > 1 || width != height || width == 0 {
        return Err(KtxError::NotSquareCube {
            width,
            height,
            depth,
            faces,
            layers,
        });
    }
    if width > MAX_FACE_SIZE {
        return Err(KtxError::FaceTooLarge(width));
    }
    Ok(())
}

/// Reads mip 0 of a KTX 1.1 `GL_R11F_G11F_B10F` cubemap.
pub fn read_ktx1(bytes: &[u8]) -> Result<Cubemap, KtxError> {
    if !is_ktx1(bytes) {
        return Err(KtxError::BadIdentifier { expected: "KTX 1" });
    }
    let mut r = Reader {
        bytes,
        big_endian: false,
    };
    match r.u32(12)? {
        0x0403_0201 => {}
        0x0102_0304 => r.big_endian = true,
        e => return Err(KtxError::Endianness(e)),
    }
    let field = |k: usize| r.u32(16 + 4 * k);
    let internal = field(3)?;
    let (width, height, depth) = (field(5)?, field(6)?, field(7)?);
    let (layers, faces, kv_bytes) = (field(8)?, field(9)?, field(11)?);
    if internal != GL_R11F_G11F_B10F {
        return Err(KtxError::GlFormat(internal));
    }
    check_cube(width, height, depth, faces, layers)?;
    let mut at = 64 + kv_bytes as usize;
    let image_size = r.u32(at)? as usize;
    at += 4;
    let n = width as usize;
    let face_bytes = n
        .checked_mul(n)
        .and_then(|t| t.checked_mul(4))
        .filter(|b| b.checked_mul(6).is_some())
        .ok_or(KtxError::FacesTooLarge(n))?;
    // For a non-array cubemap `imageSize` is one face's size (some writers put all six).
    if image_size != face_bytes && image_size != 6 * face_bytes {
        return Err(KtxError::ImageSize {
            image_size,
            size: n,
        });
    }
    // Check that all six faces are there before allocating for them (the header's size is
    // untrusted: a 16384² cube would need 19 GB).
    r.slice(at, 6 * face_bytes)?;
    let mut cube = Cubemap::filled(width, Vec3::ZERO);
    for face in 0..6 {
        let data = r.slice(at, face_bytes)?;
        for (k, px) in data.chunks_exact(4).enumerate() {
            let b: [u8; 4] = [px[0], px[1], px[2], px[3]];
            let p = if r.big_endian {
                u32::from_be_bytes(b)
            } else {
                u32::from_le_bytes(b)
            };
            cube.faces[face][k] = r11g11b10_to_rgb(p);
        }
        at += face_bytes; // 4-byte texels: face and row padding are zero.
    }
    Ok(cube)
}

/// Reads mip 0 of a KTX 2.0 float cubemap (formats in the module docs).
pub fn read_ktx2(bytes: &[u8]) -> Result<Cubemap, KtxError> {
    if !is_ktx2(bytes) {
        return Err(KtxError::BadIdentifier { expected: "KTX 2" });
    }
    let r = Reader {
        bytes,
        big_endian: false,
    };
    let field = |k: usize| r.u32(12 + 4 * k);
    let vk_format = field(0)?;
    let (width, height, depth) = (field(2)?, field(3)?, field(4)?);
    let (layers, faces, supercompression) = (field(5)?, field(6)?, field(8)?);
    if supercompression != 0 {
        return Err(KtxError::Supercompression(supercompression));
    }
    check_cube(width, height, depth, faces, layers)?;
    // Level index starts after the 48-byte header and the 32-byte index.
    let level0_offset = r.u64(80)?;
    let level0_length = r.u64(88)?;
    let texel_bytes: usize = match vk_format {
        97 => 8,
        90 => 6,
        109 => 16,
        106 => 12,
        122 => 4,
        f => return Err(KtxError::VkFormat(f)),
    };
    let n = width as usize;
    let face_bytes = n
        .checked_mul(n)
        .and_then(|t| t.checked_mul(texel_bytes))
        .filter(|b| b.checked_mul(6).is_some())
        .ok_or(KtxError::FacesTooLarge(n))?;
    if level0_length < 6 * face_bytes as u64 {
        return Err(KtxError::LevelTooShort {
            have: level0_length,
            size: n,
            need: 6 * face_bytes,
        });
    }
    let base = usize::try_from(level0_offset).map_err(|_| KtxError::LevelOffset(level0_offset))?;
    let data = r.slice(base, 6 * face_bytes)?;
    let f32_at = |b: &[u8], k: usize| f32::from_le_bytes([b[k], b[k + 1], b[k + 2], b[k + 3]]);
    let f16_at = |b: &[u8], k: usize| f16_to_f32(u16::from_le_bytes([b[k], b[k + 1]]));
    let mut cube = Cubemap::filled(width, Vec3::ZERO);
    for face in 0..6 {
        let fd = &data[face * face_bytes..(face + 1) * face_bytes];
        for (k, t) in fd.chunks_exact(texel_bytes).enumerate() {
            cube.faces[face][k] = match vk_format {
                97 | 90 => Vec3::new(f16_at(t, 0), f16_at(t, 2), f16_at(t, 4)),
                109 | 106 => Vec3::new(f32_at(t, 0), f32_at(t, 4), f32_at(t, 8)),
                _ => r11g11b10_to_rgb(u32::from_le_bytes([t[0], t[1], t[2], t[3]])),
            };
        }
    }
    Ok(cube)
}

/// Encodes mip 0 of `cube` as a KTX 2 file, `R32G32B32A32_SFLOAT` (alpha 1), no
/// supercompression, DFD and key/value data omitted (readers that need them, unlike
/// [`read_ktx2`], may refuse the file).
pub fn encode_ktx2_rgba32f(cube: &Cubemap) -> Vec<u8> {
    let mut b = KTX2_ID.to_vec();
    let n = cube.size;
    for v in [109u32, 4, n, n, 0, 0, 6, 1, 0] {
        b.extend(v.to_le_bytes());
    }
    b.extend([0u8; 32]); // dfd, kvd, sgd offsets/lengths
    let data_offset = 80u64 + 24;
    let len = 6 * (n as u64 * n as u64) * 16;
    for v in [data_offset, len, len] {
        b.extend(v.to_le_bytes());
    }
    b.reserve(len as usize);
    for f in &cube.faces {
        for t in f {
            for c in [t.x, t.y, t.z, 1.0] {
                b.extend(c.to_le_bytes());
            }
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ktx2_round_trips_and_rejects_bad_input() {
        let cube = Cubemap::from_fn(3, |d| d.as_vec3() * 2.0 + Vec3::ONE);
        let bytes = encode_ktx2_rgba32f(&cube);
        assert_eq!(read_ktx2(&bytes).unwrap(), cube);
        let len = bytes.len();
        assert_eq!(
            read_ktx2(&bytes[..len - 1]),
            Err(KtxError::Truncated {
                start: 104,
                end: len,
                len: len - 1
            })
        );
        let mut bad = bytes.clone();
        bad[12] = 37; // R8G8B8A8_UNORM
        assert_eq!(read_ktx2(&bad), Err(KtxError::VkFormat(37)));
        assert!(read_ktx2(&bad)
            .unwrap_err()
            .to_string()
            .starts_with("unsupported vkFormat 37 (use R16G16B16A16_SFLOAT"));
        assert_eq!(
            read_ktx1(&bytes),
            Err(KtxError::BadIdentifier { expected: "KTX 1" })
        );
        // Either container through `read`; anything else is neither.
        assert_eq!(read(&bytes).unwrap(), cube);
        assert_eq!(
            read(b"KTX 2.0 but not really").unwrap_err().to_string(),
            "not a KTX file (bad identifier)"
        );
    }

    #[test]
    fn small_floats_decode() {
        assert_eq!(f16_to_f32(0x3C00), 1.0);
        assert_eq!(f16_to_f32(0xC000), -2.0);
        assert_eq!(f16_to_f32(0x0001), 2f32.powi(-24));
        // 1.0 in the 11-bit float: exponent 15, mantissa 0.
        let one11 = 15u32 << 6;
        let one10 = 15u32 << 5;
        let p = one11 | (one11 << 11) | ((one10 + 16) << 22);
        assert_eq!(r11g11b10_to_rgb(p), Vec3::new(1.0, 1.0, 1.5));
    }

    /// A KTX 1.1 `GL_R11F_G11F_B10F` cube of face size `n` (every texel `texel`), with
    /// `layers` array elements and mip 0's `imageSize` field set to `image_size`.
    fn ktx1(n: u32, layers: u32, image_size: u32, texel: u32) -> Vec<u8> {
        let mut b = vec![
            0xAB, b'K', b'T', b'X', b' ', b'1', b'1', 0xBB, b'\r', b'\n', 0x1A, b'\n',
        ];
        for v in [
            0x0403_0201u32,
            0x8C3B,
            1,
            0x1907,
            GL_R11F_G11F_B10F,
            0x1907,
            n,
            n,
            0,
            layers,
            6,
            1,
            0,
        ] {
            b.extend(v.to_le_bytes());
        }
        b.extend(image_size.to_le_bytes());
        for _ in 0..6 * n * n {
            b.extend(texel.to_le_bytes());
        }
        b
    }

    #[test]
    fn ktx1_headers_at_their_limits() {
        let one = (15u32 << 6) | (15 << 17) | (15 << 27); // (1, 1, 1)
        let face = 3 * 3 * 4;
        // imageSize may be one face's size or all six faces'; 0 or 1 array elements.
        for (layers, image_size) in [(0, face), (0, 6 * face), (1, face)] {
            let cube = read_ktx1(&ktx1(3, layers, image_size, one))
                .unwrap_or_else(|e| panic!("layers {layers}, imageSize {image_size}: {e}"));
            assert_eq!(cube, Cubemap::filled(3, Vec3::ONE));
        }
        let e = read_ktx1(&ktx1(3, 2, face, one)).unwrap_err().to_string();
        assert!(
            e.contains("not a square cubemap") && e.contains("2 layers"),
            "{e}"
        );
        let e = read_ktx1(&ktx1(3, 0, 5 * face, one))
            .unwrap_err()
            .to_string();
        assert!(e.contains("imageSize 180"), "{e}");
        // Three of six faces: refused up front, naming the bytes all six need (68 + 6·36).
        let e = read_ktx1(&ktx1(3, 0, face, one)[..68 + 3 * face as usize])
            .unwrap_err()
            .to_string();
        assert!(e.contains("truncated: needs bytes 68..284 of 176"), "{e}");
        // MAX_FACE_SIZE itself passes the size check (then fails on the missing data).
        let mut header = ktx1(1, 0, 4, one);
        header[16 + 4 * 5..16 + 4 * 7].copy_from_slice(&[MAX_FACE_SIZE.to_le_bytes(); 2].concat());
        header[64..68].copy_from_slice(&(MAX_FACE_SIZE * MAX_FACE_SIZE * 4).to_le_bytes());
        let e = read_ktx1(&header).unwrap_err();
        assert!(matches!(e, KtxError::Truncated { .. }), "{e}");
        header[16 + 4 * 5..16 + 4 * 7]
            .copy_from_slice(&[(MAX_FACE_SIZE + 1).to_le_bytes(); 2].concat());
        let e = read_ktx1(&header).unwrap_err().to_string();
        assert!(
            e.contains("face size 16385 is larger than the 16384 texels supported"),
            "{e}"
        );
    }

    /// Binary16 of a normal f32 that half floats represent exactly.
    fn half(v: f32) -> u16 {
        let bits = v.to_bits();
        let exp = ((bits >> 23) & 0xFF) as i32 - 127 + 15;
        assert!(
            (1..31).contains(&exp) && bits & 0x1FFF == 0,
            "{v} is not an exact half"
        );
        (((bits >> 16) & 0x8000) | ((exp as u32) << 10) | ((bits >> 13) & 0x3FF)) as u16
    }

    #[test]
    fn ktx2_half_float_cubes_and_short_levels() {
        // R16G16B16A16_SFLOAT (97): the RGBA32F encoding with its level rewritten as halves.
        let cube = Cubemap::from_fn(2, |d| {
            let f = crate::lighting::image::cubemap::face_coords(d).0 as f32;
            Vec3::new(0.5 + f, -0.25 * (f + 1.0), 1024.0 / (f + 1.0).exp2())
        });
        let mut bytes = encode_ktx2_rgba32f(&cube);
        bytes.truncate(104);
        bytes[12..16].copy_from_slice(&97u32.to_le_bytes());
        let len = 6u64 * 4 * 8;
        bytes[88..96].copy_from_slice(&len.to_le_bytes());
        bytes[96..104].copy_from_slice(&len.to_le_bytes());
        for f in &cube.faces {
            for t in f {
                for c in [t.x, t.y, t.z, 1.0] {
                    bytes.extend(half(c).to_le_bytes());
                }
            }
        }
        assert_eq!(read_ktx2(&bytes).unwrap(), cube);
        // A level shorter than six faces is refused even when the bytes follow.
        bytes[88..96].copy_from_slice(&(len - 1).to_le_bytes());
        let e = read_ktx2(&bytes).unwrap_err().to_string();
        assert!(
            e.contains("level 0 holds 191 bytes, a 2x2 cube needs 192"),
            "{e}"
        );
    }

    /// Values from the IEEE 754 binary16 table and the Vulkan packed-float definitions.
    #[test]
    fn half_floats_decode_to_their_published_values() {
        let cases: [(u16, f32); 8] = [
            (0x3555, 0.333_251_95),            // 1 + 341/1024, times 2⁻²
            (0x3BFF, 0.999_511_7),             // 1 − 2⁻¹¹
            (0x7BFF, 65504.0),                 // largest normal
            (0x0400, 6.103_515_6e-5),          // smallest normal 2⁻¹⁴
            (0x03FF, 1023.0 * 2f32.powi(-24)), // largest subnormal
            (0x7C00, f32::INFINITY),
            (0xFC00, f32::NEG_INFINITY),
            (0x8000, -0.0),
        ];
        for (h, want) in cases {
            let got = f16_to_f32(h);
            assert!(
                got == want && got.is_sign_negative() == want.is_sign_negative(),
                "{h:#06x}: {got} vs {want}"
            );
        }
        assert!(f16_to_f32(0x7E00).is_nan() && f16_to_f32(0x7C01).is_nan());
    }

    #[test]
    fn packed_11_and_10_bit_floats_decode_to_their_definitions() {
        // 11-bit: 5 exponent, 6 mantissa bits; 10-bit: 5 and 5. No sign.
        assert_eq!(ufloat(1, 6), 2f32.powi(-20)); // smallest subnormal: 1/64 · 2⁻¹⁴
        assert_eq!(ufloat(0x3F, 6), 63.0 / 64.0 * 2f32.powi(-14));
        assert_eq!(ufloat(1, 5), 2f32.powi(-19)); // 1/32 · 2⁻¹⁴
        assert_eq!(ufloat((30 << 6) | 0x3F, 6), 65024.0); // largest finite
        assert_eq!(ufloat((30 << 5) | 0x1F, 5), 64512.0);
        assert_eq!(ufloat((16 << 6) | 0x20, 6), 3.0); // (1 + 32/64) · 2
        assert_eq!(ufloat(31 << 6, 6), f32::INFINITY);
        assert!(ufloat((31 << 6) | 1, 6).is_nan());
    }
}
