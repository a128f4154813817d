//! The `[ambient.probes]` table (keys `min`, `max`, `counts`, `resolution`, `bounces`, `file`)
//! and its checks → [`ProbesDesc`].
//!
//! | key | meaning |
//! |---|---|
//! | `min`, `max` | the volume's box in world space (required, `min < max` on every axis) |
//! | `counts` | probes per axis (required, each ≥ 1), at the cell centres; `[1, 1, 1]` = one probe at the box centre |
//! | `resolution` | capture face size in texels (default 32, `1..=1024`) |
//! | `bounces` | `1`: captures see direct light, emission, background; `n`: `n − 1` ambient bounces more (default 1, `1..=64`) |
//! | `file` | a volume baked before (`ambit bake`) to read instead of baking |
//!
//! The model (`[ambient] model`) must be a grid model (constant, hemispheric, sh4, sh9,
//! six_direction); `cubemap` only with `counts = [1, 1, 1]`. `[ambient] environment` beside
//! the table is what the probes see where no surface is hit.
#![forbid(unsafe_code)]

use std::path::PathBuf;

use serde::Deserialize;

use super::super::check::{required, vec3, Ctx};
use super::super::{ProbesDesc, SceneError};
use crate::lighting::volume::grid_capable;
use crate::lighting::{AmbientKind, ProbeGrid};

/// The field path of a key of the table.
pub(super) fn field(key: &str) -> String {
    format!("ambient.probes.{key}")
}

/// The `[ambient.probes]` table as written.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub(in crate::scene) struct ProbesTable {
    pub(super) min: Option<[f32; 3]>,
    pub(super) max: Option<[f32; 3]>,
    pub(super) counts: Option<[i64; 3]>,
    pub(super) resolution: Option<i64>,
    pub(super) bounces: Option<i64>,
    pub(super) file: Option<String>,
}

impl ProbesTable {
    /// Checks the table for a volume of `kind`; reads no file.
    pub(super) fn desc(&self, ctx: &Ctx, kind: AmbientKind) -> Result<ProbesDesc, SceneError> {
        let min = vec3(ctx, &field("min"), required(ctx, &field("min"), self.min)?)?;
        let max = vec3(ctx, &field("max"), required(ctx, &field("max"), self.max)?)?;
        for a in 0..3 {
            if min[a] >= max[a] {
                return Err(ctx.err(
                    format!("{}[{a}]", field("max")),
                    format!(
                        "must be greater than ambient.probes.min[{a}] (got min {} and max {})",
                        min[a], max[a]
                    ),
                ));
            }
        }
        let counts_raw = required(ctx, &field("counts"), self.counts)?;
        let mut counts = [0u32; 3];
        for (a, c) in counts_raw.iter().enumerate() {
            if !(1..=i64::from(u16::MAX)).contains(c) {
                return Err(ctx.err(
                    format!("{}[{a}]", field("counts")),
                    format!("must be in 1..={} (got {c})", u16::MAX),
                ));
            }
            counts[a] = *c as u32;
        }
        let total: u64 = counts.iter().map(|&c| u64::from(c)).product();
        if total > ProbesDesc::MAX_PROBES {
            return Err(ctx.err(
                field("counts"),
                format!(
                    "at most {} probes per volume (got {total})",
                    ProbesDesc::MAX_PROBES
                ),
            ));
        }
        let ranged = |key: &str, v: Option<i64>, default: u32, max: u32| {
            let v = v.unwrap_or(default.into());
            if (1..=i64::from(max)).contains(&v) {
                Ok(v as u32)
            } else {
                Err(ctx.err(field(key), format!("must be in 1..={max} (got {v})")))
            }
        };
        let resolution = ranged(
            "resolution",
            self.resolution,
            ProbesDesc::DEFAULT_RESOLUTION,
            ProbesDesc::MAX_RESOLUTION,
        )?;
        let bounces = ranged("bounces", self.bounces, 1, ProbesDesc::MAX_BOUNCES)?;
        if kind == AmbientKind::Cubemap {
            if counts != [1, 1, 1] {
                return Err(ctx.err(
                    field("counts"),
                    format!(
                        "the \"cubemap\" model holds one probe: counts must be [1, 1, 1] (got {counts:?}); \
                         use a grid model (constant, hemispheric, sh4, sh9, six_direction) for a volume"
                    ),
                ));
            }
        } else if !grid_capable(kind) {
            return Err(ctx.err(
                "ambient.model",
                format!(
                    "the \"{}\" model cannot be baked into probes (use constant, hemispheric, sh4, \
                     sh9, six_direction, or cubemap with counts [1, 1, 1])",
                    kind.name()
                ),
            ));
        }
        if let Some(file) = &self.file {
            if file.is_empty() {
                return Err(ctx.err(field("file"), "must name a file (got \"\")"));
            }
        }
        Ok(ProbesDesc {
            grid: ProbeGrid { min, max, counts },
            resolution,
            bounces,
            file: self.file.as_ref().map(PathBuf::from),
            environment: None,
        })
    }
}

impl From<&ProbesDesc> for ProbesTable {
    fn from(p: &ProbesDesc) -> ProbesTable {
        ProbesTable {
            min: Some(p.grid.min.to_array()),
            max: Some(p.grid.max.to_array()),
            counts: Some(p.grid.counts.map(i64::from)),
            resolution: Some(p.resolution.into()),
            bounces: Some(p.bounces.into()),
            file: p.file.as_ref().map(|f| f.to_string_lossy().into_owned()),
        }
    }
}
