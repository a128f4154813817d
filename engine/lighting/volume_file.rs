//! Probe-volume files, as `ambit bake` writes them and `[ambient.probes] file` reads them back
//! bit-exact. Two containers ([`VolumeFormat`]):
//!
//! - **ambit's own** (any file name but `.ktx2`), every model; little-endian:
//!
//!   | bytes | field |
//!   |---|---|
//!   | 8 | magic `AMBITVOL` |
//!   | u32 | version (1) |
//!   | u32 | model id (`AmbientKind`: 1 constant, 2 hemispheric, 3 sh4, 4 sh9, 5 cubemap, 6 six-direction) |
//!   | 3 × u32 | counts `Nx, Ny, Nz` |
//!   | 3 × f32, 3 × f32 | box `min`, `max` |
//!   | u32, u32 | capture `resolution`, `bounces` |
//!   | u32 | `S`: colours per probe (constant 1; hemispheric 3 = `l_U, l_D, d`; sh4 4; sh9 9; six-direction 6 = `+x, −x, +y, −y, +z, −z`; cubemap `6·n²`, faces `+X..−Z`, rows top first) |
//!   | u32 | cubemap face size `n` (0 for the other models) |
//!   | probes × S × 3 × f32 | the colours, probes x fastest |
//!
//! - **KTX 2 in Bevy's `IrradianceVolume` layout** (`.ktx2`, six-direction only): a 3D
//!   texture of `(Nx, 2·Ny, 3·Nz)` texels, `R32G32B32A32_SFLOAT` (alpha 1), one level, with a
//!   basic data format descriptor; probe `(i, j, k)` keeps `+X` at `(i, j, k)`, `−X` at
//!   `(i, j + Ny, k)`, `+Y` at `(i, j, k + Nz)`, `−Y` at `(i, j + Ny, k + Nz)`, `+Z` at
//!   `(i, j, k + 2Nz)`, `−Z` at `(i, j + Ny, k + 2Nz)` (conventions.md). ambit's box,
//!   resolution and bounces travel in the key/value entry `ambit.volume` (the bits of every
//!   float in hex), which Bevy ignores.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::path::Path;
use std::sync::Arc;

use glam::Vec3;

use crate::lighting::image::cubemap::Cubemap;
use crate::lighting::volume::ProbeVolume;
use crate::lighting::{AmbientKind, AmbientModel, ProbeGrid};

/// ambit's own container's first bytes.
pub const MAGIC: &[u8; 8] = b"AMBITVOL";
const VERSION: u32 = 1;
const KTX2_ID: [u8; 12] = [
    0xAB, 0x4B, 0x54, 0x58, 0x20, 0x32, 0x30, 0xBB, 0x0D, 0x0A, 0x1A, 0x0A,
];
/// `VK_FORMAT_R32G32B32A32_SFLOAT`.
const RGBA32F: u32 = 109;
/// The KTX 2 key of ambit's metadata.
const KTX_KEY: &str = "ambit.volume";

/// A baked volume with how it was captured.
#[derive(Clone, Debug, PartialEq)]
pub struct BakedVolume {
    /// The probes.
    pub volume: ProbeVolume,
    /// Capture face size, texels.
    pub resolution: u32,
    /// Bounces baked.
    pub bounces: u32,
}

/// The two containers (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VolumeFormat {
    /// ambit's own, every model.
    Ambit,
    /// KTX 2 in Bevy's irradiance-volume layout, six-direction only.
    BevyKtx2,
}

impl VolumeFormat {
    /// The format a file name asks for: `.ktx2` → [`VolumeFormat::BevyKtx2`], else ambit's.
    pub fn for_path(path: &Path) -> VolumeFormat {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("ktx2") => VolumeFormat::BevyKtx2,
            _ => VolumeFormat::Ambit,
        }
    }
}

/// A volume file that cannot be written or read.
#[derive(Debug, thiserror::Error)]
pub enum VolumeFileError {
    /// The file could not be read.
    #[error("cannot read: {0}")]
    Io(#[from] std::io::Error),
    /// The bytes are not a volume of either container.
    #[error("not a probe volume: {0}")]
    Format(String),
    /// A `.ktx2` volume of another model than six-direction.
    #[error(
        "a .ktx2 volume is Bevy's irradiance-volume layout, six-direction only (this volume is \
         \"{0}\"); choose another file name for ambit's own format"
    )]
    KtxNeedsSixDirection(AmbientKind),
}

fn bad(reason: impl Into<String>) -> VolumeFileError {
    VolumeFileError::Format(reason.into())
}

/// Colours per probe in ambit's container for `model`, and the cube face size.
fn colours(model: &AmbientModel) -> (Vec<Vec3>, u32) {
    match model {
        AmbientModel::None => (Vec::new(), 0),
        AmbientModel::Constant { color } => (vec![*color], 0),
        AmbientModel::Hemispheric {
            sky,
            ground,
            direction,
        } => (vec![*sky, *ground, *direction], 0),
        AmbientModel::Sh4(c) => (c.to_vec(), 0),
        AmbientModel::Sh9(c) => (c.to_vec(), 0),
        AmbientModel::SixDirection(c) => (c.to_vec(), 0),
        AmbientModel::Cubemap(map) => (map.faces.concat(), map.size),
    }
}

fn model_of(kind: AmbientKind, c: &[Vec3], cube: u32) -> AmbientModel {
    match kind {
        AmbientKind::None => AmbientModel::None,
        AmbientKind::Constant => AmbientModel::Constant { color: c[0] },
        AmbientKind::Hemispheric => AmbientModel::Hemispheric {
            sky: c[0],
            ground: c[1],
            direction: c[2],
        },
        AmbientKind::Sh4 => AmbientModel::Sh4(std::array::from_fn(|k| c[k])),
        AmbientKind::Sh9 => AmbientModel::Sh9(std::array::from_fn(|k| c[k])),
        AmbientKind::SixDirection => AmbientModel::SixDirection(std::array::from_fn(|k| c[k])),
        AmbientKind::Cubemap => {
            let face = (cube * cube) as usize;
            AmbientModel::Cubemap(Arc::new(Cubemap {
                size: cube,
                faces: std::array::from_fn(|f| c[f * face..(f + 1) * face].to_vec()),
            }))
        }
    }
}

/// Encodes `baked` in `format`.
pub fn encode(baked: &BakedVolume, format: VolumeFormat) -> Result<Vec<u8>, VolumeFileError> {
    match format {
        VolumeFormat::Ambit => Ok(encode_ambit(baked)),
        VolumeFormat::BevyKtx2 => encode_ktx2(baked),
    }
}

fn encode_ambit(baked: &BakedVolume) -> Vec<u8> {
    let v = &baked.volume;
    let g = v.grid;
    let first = v.probes.first().map(colours).unwrap_or_default();
    let mut b = MAGIC.to_vec();
    let u = |x: u32, b: &mut Vec<u8>| b.extend(x.to_le_bytes());
    u(VERSION, &mut b);
    u(v.kind() as u32, &mut b);
    for c in g.counts {
        u(c, &mut b);
    }
    for x in g.min.to_array().into_iter().chain(g.max.to_array()) {
        b.extend(x.to_le_bytes());
    }
    u(baked.resolution, &mut b);
    u(baked.bounces, &mut b);
    u(first.0.len() as u32, &mut b);
    u(first.1, &mut b);
    for p in &v.probes {
        for c in colours(p).0 {
            for x in c.to_array() {
                b.extend(x.to_le_bytes());
            }
        }
    }
    b
}

/// A little-endian cursor over a file's bytes.
struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Cursor<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], VolumeFileError> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err(bad(format!(
                "truncated: needs bytes {}..{} of {}",
                self.at,
                self.at.saturating_add(n),
                self.bytes.len()
            )));
        };
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u32(&mut self) -> Result<u32, VolumeFileError> {
        let s = self.take(4)?;
        Ok(u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
    }
    fn u64(&mut self) -> Result<u64, VolumeFileError> {
        let s = self.take(8)?;
        Ok(u64::from_le_bytes(s.try_into().expect("8 bytes")))
    }
    fn f32(&mut self) -> Result<f32, VolumeFileError> {
        self.u32().map(f32::from_bits)
    }
    fn vec3(&mut self) -> Result<Vec3, VolumeFileError> {
        Ok(Vec3::new(self.f32()?, self.f32()?, self.f32()?))
    }
}

/// Checks a grid read from a file as the scene file would.
fn check_grid(g: &ProbeGrid) -> Result<(), VolumeFileError> {
    if !(g.min.is_finite() && g.max.is_finite()) || g.min.cmpge(g.max).any() {
        return Err(bad(format!(
            "box min {:?} max {:?} is not finite with min < max",
            g.min.to_array(),
            g.max.to_array()
        )));
    }
    if g.counts.iter().any(|&c| c == 0 || c > u32::from(u16::MAX))
        || g.counts.iter().map(|&c| u64::from(c)).product::<u64>() > 1 << 16
    {
        return Err(bad(format!("counts {:?} out of range", g.counts)));
    }
    Ok(())
}

fn decode_ambit(bytes: &[u8]) -> Result<BakedVolume, VolumeFileError> {
    let mut r = Cursor { bytes, at: 8 };
    let version = r.u32()?;
    if version != VERSION {
        return Err(bad(format!(
            "version {version} (this build reads {VERSION})"
        )));
    }
    let id = r.u32()?;
    let kind = *AmbientKind::ALL
        .get(id as usize)
        .filter(|k| **k != AmbientKind::None)
        .ok_or_else(|| bad(format!("unknown model id {id}")))?;
    let counts = [r.u32()?, r.u32()?, r.u32()?];
    let (min, max) = (r.vec3()?, r.vec3()?);
    let grid = ProbeGrid { min, max, counts };
    check_grid(&grid)?;
    let (resolution, bounces) = (r.u32()?, r.u32()?);
    let (slots, cube) = (r.u32()? as usize, r.u32()?);
    let expected = match kind {
        AmbientKind::Constant => 1,
        AmbientKind::Hemispheric => 3,
        AmbientKind::Sh4 => 4,
        AmbientKind::Sh9 => 9,
        AmbientKind::SixDirection => 6,
        AmbientKind::Cubemap if (1..=4096).contains(&cube) && grid.len() == 1 => {
            6 * (cube as usize).pow(2)
        }
        _ => {
            return Err(bad(format!(
                "a {kind} volume of {} probes with face size {cube}",
                grid.len()
            )))
        }
    };
    if slots != expected {
        return Err(bad(format!(
            "{slots} colours per {kind} probe (expected {expected})"
        )));
    }
    let need = grid.len() * slots * 12;
    if bytes.len() - r.at != need {
        return Err(bad(format!(
            "{} bytes of probe data (expected {need})",
            bytes.len() - r.at
        )));
    }
    let mut probes = Vec::with_capacity(grid.len());
    for _ in 0..grid.len() {
        let c: Vec<Vec3> = (0..slots).map(|_| r.vec3()).collect::<Result<_, _>>()?;
        if let Some(bad_c) = c.iter().find(|c| !c.is_finite()) {
            return Err(bad(format!("non-finite colour {bad_c}")));
        }
        probes.push(model_of(kind, &c, cube));
    }
    Ok(BakedVolume {
        volume: ProbeVolume { grid, probes },
        resolution,
        bounces,
    })
}

/// The KTX 2 basic data format descriptor of `R32G32B32A32_SFLOAT` (KTX 2 spec §3.10,
/// Khronos Data Format 1.3): linear, BT.709 primaries, four 32-bit signed float samples.
fn dfd_rgba32f() -> Vec<u8> {
    let mut d = Vec::new();
    let block_size = 24 + 16 * 4;
    d.extend((4u32 + block_size).to_le_bytes()); // dfdTotalSize
    d.extend(0u32.to_le_bytes()); // vendorId 0, descriptorType 0
    d.extend((2u32 | (block_size << 16)).to_le_bytes()); // version 2, block size
    d.extend([1u8, 1, 1, 0]); // RGBSDA, BT709, linear, straight alpha
    d.extend([0u8; 4]); // texel block 1×1×1×1
    d.extend([16u8, 0, 0, 0, 0, 0, 0, 0]); // bytesPlane0 = 16
    for (k, channel) in [0u8, 1, 2, 15].into_iter().enumerate() {
        d.extend(((k as u32 * 32) | (31 << 16) | (u32::from(0xC0 | channel) << 24)).to_le_bytes());
        d.extend([0u8; 4]); // sample position
        d.extend(0xBF80_0000u32.to_le_bytes()); // sampleLower -1.0
        d.extend(0x3F80_0000u32.to_le_bytes()); // sampleUpper 1.0
    }
    d
}

fn ktx_metadata(baked: &BakedVolume) -> String {
    let g = baked.volume.grid;
    let hex = |v: Vec3| {
        v.to_array()
            .map(|x| format!("{:08x}", x.to_bits()))
            .join(",")
    };
    format!(
        "min={};max={};counts={},{},{};resolution={};bounces={}",
        hex(g.min),
        hex(g.max),
        g.counts[0],
        g.counts[1],
        g.counts[2],
        baked.resolution,
        baked.bounces
    )
}

fn encode_ktx2(baked: &BakedVolume) -> Result<Vec<u8>, VolumeFileError> {
    let v = &baked.volume;
    if v.kind() != AmbientKind::SixDirection {
        return Err(VolumeFileError::KtxNeedsSixDirection(v.kind()));
    }
    let [nx, ny, nz] = v.grid.counts;
    let (w, h, d) = (nx, 2 * ny, 3 * nz);
    let dfd = dfd_rgba32f();
    let mut kvd = Vec::new();
    let entry = format!("{KTX_KEY}\0{}\0", ktx_metadata(baked));
    kvd.extend((entry.len() as u32).to_le_bytes());
    kvd.extend(entry.as_bytes());
    while kvd.len() % 4 != 0 {
        kvd.push(0);
    }
    let dfd_offset = 80 + 24;
    let kvd_offset = dfd_offset + dfd.len();
    let mut data_offset = kvd_offset + kvd.len();
    data_offset = data_offset.div_ceil(16) * 16;
    let texels = w as usize * h as usize * d as usize;
    let len = (texels * 16) as u64;
    let mut b = KTX2_ID.to_vec();
    // vkFormat, typeSize, width, height, depth, layers, faces, levels, supercompression
    for x in [RGBA32F, 4, w, h, d, 0, 1, 1, 0] {
        b.extend(x.to_le_bytes());
    }
    for x in [dfd_offset, dfd.len(), kvd_offset, kvd.len()] {
        b.extend((x as u32).to_le_bytes());
    }
    b.extend([0u8; 16]); // no supercompression global data
    for x in [data_offset as u64, len, len] {
        b.extend(x.to_le_bytes());
    }
    b.extend(&dfd);
    b.extend(&kvd);
    b.resize(data_offset, 0);
    let mut texel = vec![[0.0f32, 0.0, 0.0, 1.0]; texels];
    let at = |x: u32, y: u32, z: u32| (x + w * (y + h * z)) as usize;
    for (p, model) in v.probes.iter().enumerate() {
        let AmbientModel::SixDirection(c) = model else {
            return Err(VolumeFileError::KtxNeedsSixDirection(model.kind()));
        };
        let [i, j, k] = v.grid.cell(p);
        for (axis, pair) in c.chunks_exact(2).enumerate() {
            let z = k + axis as u32 * nz;
            texel[at(i, j, z)] = [pair[0].x, pair[0].y, pair[0].z, 1.0];
            texel[at(i, j + ny, z)] = [pair[1].x, pair[1].y, pair[1].z, 1.0];
        }
    }
    for t in texel {
        for x in t {
            b.extend(x.to_le_bytes());
        }
    }
    Ok(b)
}

fn decode_ktx2(bytes: &[u8]) -> Result<BakedVolume, VolumeFileError> {
    let mut r = Cursor { bytes, at: 12 };
    let header: Vec<u32> = (0..9).map(|_| r.u32()).collect::<Result<_, _>>()?;
    let [format, _, w, h, d, layers, faces, levels, sc] = header[..] else {
        unreachable!("nine fields read")
    };
    if format != RGBA32F || sc != 0 || layers != 0 || faces != 1 || levels == 0 {
        return Err(bad(format!(
            "a .ktx2 volume is one uncompressed R32G32B32A32_SFLOAT 3D texture (vkFormat \
             {format}, {layers} layers, {faces} faces, {levels} levels, supercompression {sc})"
        )));
    }
    let (_dfd_offset, _dfd_len) = (r.u32()?, r.u32()?);
    let (kvd_offset, kvd_len) = (r.u32()? as usize, r.u32()? as usize);
    let (_sgd_offset, _sgd_len) = (r.u64()?, r.u64()?);
    let (data_offset, data_len) = (r.u64()?, r.u64()?);
    let mut kv = Cursor {
        bytes,
        at: kvd_offset,
    };
    let kvd = kv.take(kvd_len)?;
    let meta = find_key(kvd, KTX_KEY).ok_or_else(|| {
        bad(format!(
            "no \"{KTX_KEY}\" key/value entry (the box and capture settings ambit wrote)"
        ))
    })?;
    let field = |name: &str| {
        meta.split(';')
            .find_map(|kv| kv.strip_prefix(name).and_then(|r| r.strip_prefix('=')))
            .ok_or_else(|| bad(format!("{KTX_KEY}: no {name}")))
    };
    let floats = |name: &str| -> Result<Vec3, VolumeFileError> {
        let parts: Vec<u32> = field(name)?
            .split(',')
            .map(|x| u32::from_str_radix(x, 16))
            .collect::<Result<_, _>>()
            .map_err(|e| bad(format!("{KTX_KEY}: {name}: {e}")))?;
        match parts[..] {
            [a, b, c] => Ok(Vec3::new(
                f32::from_bits(a),
                f32::from_bits(b),
                f32::from_bits(c),
            )),
            _ => Err(bad(format!("{KTX_KEY}: {name} needs three values"))),
        }
    };
    let int = |s: &str| {
        s.parse::<u32>()
            .map_err(|e| bad(format!("{KTX_KEY}: {s}: {e}")))
    };
    let counts: Vec<u32> = field("counts")?
        .split(',')
        .map(int)
        .collect::<Result<_, _>>()?;
    let [nx, ny, nz] = counts[..] else {
        return Err(bad(format!("{KTX_KEY}: counts needs three values")));
    };
    let grid = ProbeGrid {
        min: floats("min")?,
        max: floats("max")?,
        counts: [nx, ny, nz],
    };
    check_grid(&grid)?;
    if (w, h, d) != (nx, 2 * ny, 3 * nz) {
        return Err(bad(format!(
            "texture is {w}x{h}x{d}, counts {nx}x{ny}x{nz} need {nx}x{}x{}",
            2 * ny,
            3 * nz
        )));
    }
    let texels = w as usize * h as usize * d as usize;
    if data_len < (texels * 16) as u64 {
        return Err(bad(format!(
            "level 0 holds {data_len} bytes, needs {}",
            texels * 16
        )));
    }
    let mut data = Cursor {
        bytes,
        at: usize::try_from(data_offset).map_err(|_| bad("level offset out of range"))?,
    };
    let raw = data.take(texels * 16)?;
    let texel = |x: u32, y: u32, z: u32| {
        let o = (x + w * (y + h * z)) as usize * 16;
        let f = |k: usize| f32::from_le_bytes(raw[o + 4 * k..o + 4 * k + 4].try_into().unwrap());
        Vec3::new(f(0), f(1), f(2))
    };
    let probes = (0..grid.len())
        .map(|p| {
            let [i, j, k] = grid.cell(p);
            let c: [Vec3; 6] = std::array::from_fn(|s| {
                let z = k + (s / 2) as u32 * nz;
                texel(i, j + if s % 2 == 1 { ny } else { 0 }, z)
            });
            if let Some(c) = c.iter().find(|c| !c.is_finite()) {
                return Err(bad(format!("non-finite colour {c}")));
            }
            Ok(AmbientModel::SixDirection(c))
        })
        .collect::<Result<_, _>>()?;
    Ok(BakedVolume {
        volume: ProbeVolume { grid, probes },
        resolution: int(field("resolution")?)?,
        bounces: int(field("bounces")?)?,
    })
}

/// The value (up to its NUL) of `key` in KTX 2 key/value data.
fn find_key<'a>(mut kvd: &'a [u8], key: &str) -> Option<&'a str> {
    while kvd.len() >= 4 {
        let n = u32::from_le_bytes(kvd[..4].try_into().ok()?) as usize;
        let entry = kvd.get(4..4 + n)?;
        let nul = entry.iter().position(|&b| b == 0)?;
        if &entry[..nul] == key.as_bytes() {
            let value = &entry[nul + 1..];
            let end = value.iter().position(|&b| b == 0).unwrap_or(value.len());
            return std::str::from_utf8(&value[..end]).ok();
        }
        kvd = kvd.get((4 + n).div_ceil(4) * 4..)?;
    }
    None
}

/// Decodes a volume of either container (told apart by the first bytes).
pub fn decode(bytes: &[u8]) -> Result<BakedVolume, VolumeFileError> {
    if bytes.starts_with(MAGIC) {
        decode_ambit(bytes)
    } else if bytes.starts_with(&KTX2_ID) {
        decode_ktx2(bytes)
    } else {
        Err(bad(
            "neither ambit's volume format (AMBITVOL) nor KTX 2 (write one with `ambit bake`)",
        ))
    }
}

/// Reads the volume file at `path`.
pub fn read(path: &Path) -> Result<BakedVolume, VolumeFileError> {
    decode(&std::fs::read(path)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn baked(models: impl Fn(usize) -> AmbientModel, counts: [u32; 3]) -> BakedVolume {
        let grid = ProbeGrid {
            min: Vec3::new(-1.0, 0.1, -0.3),
            max: Vec3::new(1.0, 2.0, 0.7),
            counts,
        };
        BakedVolume {
            volume: ProbeVolume {
                grid,
                probes: (0..grid.len()).map(models).collect(),
            },
            resolution: 7,
            bounces: 2,
        }
    }

    fn c(p: usize, k: usize) -> Vec3 {
        Vec3::new(
            0.1 * p as f32 + 1e-7,
            1.0 / (k as f32 + 3.0),
            -(p as f32) / 7.0,
        )
    }

    /// Every model round-trips bit-exact through ambit's container; six-direction through
    /// the KTX 2 one too; bad bytes are refused with a reason.
    #[test]
    fn both_containers_round_trip_bit_exact() {
        let counts = [3, 2, 2];
        let all: [BakedVolume; 6] = [
            baked(|p| AmbientModel::Constant { color: c(p, 0) }, counts),
            baked(
                |p| AmbientModel::Hemispheric {
                    sky: c(p, 0),
                    ground: c(p, 1),
                    direction: c(p, 2).normalize(),
                },
                counts,
            ),
            baked(
                |p| AmbientModel::Sh4(std::array::from_fn(|k| c(p, k))),
                counts,
            ),
            baked(
                |p| AmbientModel::Sh9(std::array::from_fn(|k| c(p, k))),
                counts,
            ),
            baked(
                |p| AmbientModel::SixDirection(std::array::from_fn(|k| c(p, k).abs())),
                counts,
            ),
            baked(
                |p| {
                    AmbientModel::Cubemap(Arc::new(Cubemap::from_fn(3, |d| {
                        (d.as_vec3() + c(p, 1)).abs()
                    })))
                },
                [1, 1, 1],
            ),
        ];
        for b in &all {
            let bytes = encode(b, VolumeFormat::Ambit).unwrap();
            assert_eq!(&decode(&bytes).unwrap(), b, "{}", b.volume.kind());
            for cut in [9, 40, bytes.len() - 1] {
                assert!(decode(&bytes[..cut]).is_err());
            }
            let ktx = encode(b, VolumeFormat::BevyKtx2);
            if b.volume.kind() == AmbientKind::SixDirection {
                let ktx = ktx.unwrap();
                assert_eq!(&decode(&ktx).unwrap(), b);
                assert!(decode(&ktx[..ktx.len() - 4]).is_err());
            } else {
                assert!(matches!(ktx, Err(VolumeFileError::KtxNeedsSixDirection(_))));
            }
        }
        assert!(decode(b"PNG....").is_err());
    }

    /// The KTX 2 texels sit where Bevy's irradiance_volume.wgsl reads them (conventions.md):
    /// probe (i, j, k)'s +X at (i, j, k), −X at (i, j + Ny, k), +Y at (i, j, k + Nz), −Y at
    /// (i, j + Ny, k + Nz), +Z at (i, j, k + 2Nz), −Z at (i, j + Ny, k + 2Nz).
    #[test]
    fn the_ktx2_texels_are_in_bevy_s_layout() {
        let counts = [3, 2, 4];
        let b = baked(
            |p| {
                AmbientModel::SixDirection(std::array::from_fn(|k| {
                    Vec3::splat((p * 10 + k) as f32)
                }))
            },
            counts,
        );
        let bytes = encode(&b, VolumeFormat::BevyKtx2).unwrap();
        let field =
            |k: usize| u32::from_le_bytes(bytes[12 + 4 * k..16 + 4 * k].try_into().unwrap());
        let (w, h, d) = (field(2), field(3), field(4));
        assert_eq!((w, h, d), (3, 4, 12));
        assert_eq!(field(0), 109);
        let offset = u64::from_le_bytes(bytes[80..88].try_into().unwrap()) as usize;
        assert_eq!(offset % 16, 0);
        let red = |x: u32, y: u32, z: u32| {
            let o = offset + (x + w * (y + h * z)) as usize * 16;
            f32::from_le_bytes(bytes[o..o + 4].try_into().unwrap())
        };
        let (ny, nz) = (2, 4);
        for p in 0..b.volume.grid.len() {
            let [i, j, k] = b.volume.grid.cell(p);
            let want = |face: usize| (p * 10 + face) as f32;
            assert_eq!(red(i, j, k), want(0));
            assert_eq!(red(i, j + ny, k), want(1));
            assert_eq!(red(i, j, k + nz), want(2));
            assert_eq!(red(i, j + ny, k + nz), want(3));
            assert_eq!(red(i, j, k + 2 * nz), want(4));
            assert_eq!(red(i, j + ny, k + 2 * nz), want(5));
        }
    }
}
