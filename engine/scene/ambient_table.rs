//! The `[ambient]` table: its keys (named once, in [`Key::name`], the six colours by
//! [`SIX_DIRECTION_KEYS`]), how it is read, its checks per model (→ [`AmbientDesc`]), and the
//! table an [`AmbientDesc`] is written as, so that the builder runs the same checks.
//!
//! | model | fields |
//! |---|---|
//! | `none` | — |
//! | `constant` | `color` (required) |
//! | `hemispheric` | `sky` = `l_U`, `ground` = `l_D` (required), `direction` (default +Y, normalized) |
//! | `sh4` / `sh9` | `coefficients`: 4 / 9 RGB triples in the lecture's order `c00, c11, c1-1, c10, c2-2, c2-1, c21, c22, c20` |
//! | `six_direction` | `positive_x` … `negative_z` (all six), or `preset = "lecture"` |
//! | `cubemap` | `environment` (required), `resolution` (face size of the irradiance cube filtered on the GPU, 1..=256, default 16) |
//! | any other model with `environment` | the model is fitted to the environment on resolving (`lighting::fit`); no other field |
//! | a model with `[ambient.probes]` | `l_A(x)` baked from the scene into a probe volume (`probes.rs`); no other field |
//! | `auto` | `environment` (required), `max_error` (default 0.05), `costs` (optional `study.json`): the cheapest setting within the budget (`lighting::auto`) |
//! | `auto` with `[ambient.probes]` | `max_error` (required), `environment` (optional, what the probes see where nothing is hit): the cheapest probe volume within the budget at held-out points, `counts` the densest grid allowed, no `file` (`lighting::auto::choose_volume`) |
//!
//! Paths are relative to the scene file. Model names are [`AmbientKind`]'s (`FromStr` /
//! `name`), plus `auto`.
#![forbid(unsafe_code)]

use std::path::PathBuf;

use glam::Vec3;

use super::check::{color, only_fields, required, unit, vec3, Ctx};
use super::{AmbientDesc, ProbesDesc, SceneError};
use crate::lighting::AmbientKind;
use crate::lighting::{SH_KEYS, SIX_DIRECTION_KEYS};

mod probes;
mod read;

use probes::ProbesTable;

/// The model name of [`AmbientDesc::Auto`] (not an [`AmbientKind`]).
const AUTO: &str = "auto";
/// The one `preset` of `six_direction`.
const LECTURE_PRESET: &str = "lecture";

/// One key of the `[ambient]` table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Key {
    Model,
    Color,
    Sky,
    Ground,
    Direction,
    Coefficients,
    /// One of the six-direction colours, by its index in [`SIX_DIRECTION_KEYS`].
    Six(usize),
    Preset,
    Environment,
    Resolution,
    MaxError,
    Costs,
    Probes,
}

/// Every key, in the order the table's messages list them.
const KEYS: [Key; 18] = [
    Key::Model,
    Key::Color,
    Key::Sky,
    Key::Ground,
    Key::Direction,
    Key::Coefficients,
    Key::Six(0),
    Key::Six(1),
    Key::Six(2),
    Key::Six(3),
    Key::Six(4),
    Key::Six(5),
    Key::Preset,
    Key::Environment,
    Key::Resolution,
    Key::MaxError,
    Key::Costs,
    Key::Probes,
];

/// The names of [`KEYS`], as serde's messages take them.
static NAMES: [&str; KEYS.len()] = {
    let mut names = [""; KEYS.len()];
    let mut i = 0;
    while i < KEYS.len() {
        names[i] = KEYS[i].name();
        i += 1;
    }
    names
};

/// The six-direction keys and `preset`, the keys of `model = "six_direction"`.
const SIX_AND_PRESET: [Key; 7] = [
    Key::Six(0),
    Key::Six(1),
    Key::Six(2),
    Key::Six(3),
    Key::Six(4),
    Key::Six(5),
    Key::Preset,
];

impl Key {
    /// The key as written in the table.
    const fn name(self) -> &'static str {
        match self {
            Key::Model => "model",
            Key::Color => "color",
            Key::Sky => "sky",
            Key::Ground => "ground",
            Key::Direction => "direction",
            Key::Coefficients => "coefficients",
            Key::Six(i) => SIX_DIRECTION_KEYS[i],
            Key::Preset => "preset",
            Key::Environment => "environment",
            Key::Resolution => "resolution",
            Key::MaxError => "max_error",
            Key::Costs => "costs",
            Key::Probes => "probes",
        }
    }

    /// The key's field path in errors, `ambient.KEY`.
    pub(super) fn field(self) -> String {
        format!("ambient.{}", self.name())
    }
}

/// The `[ambient]` table as written: every field optional, checked per `model` by
/// [`AmbientTable::desc`].
#[derive(Debug, Default)]
pub(super) struct AmbientTable {
    model: String,
    color: Option<[f32; 3]>,
    sky: Option<[f32; 3]>,
    ground: Option<[f32; 3]>,
    direction: Option<[f32; 3]>,
    coefficients: Option<Vec<[f32; 3]>>,
    /// In the order of [`SIX_DIRECTION_KEYS`].
    six: [Option<[f32; 3]>; 6],
    preset: Option<String>,
    environment: Option<PathBuf>,
    resolution: Option<i64>,
    max_error: Option<f64>,
    costs: Option<PathBuf>,
    probes: Option<ProbesTable>,
}

impl AmbientTable {
    fn is_set(&self, key: Key) -> bool {
        match key {
            Key::Model => true,
            Key::Color => self.color.is_some(),
            Key::Sky => self.sky.is_some(),
            Key::Ground => self.ground.is_some(),
            Key::Direction => self.direction.is_some(),
            Key::Coefficients => self.coefficients.is_some(),
            Key::Six(i) => self.six[i].is_some(),
            Key::Preset => self.preset.is_some(),
            Key::Environment => self.environment.is_some(),
            Key::Resolution => self.resolution.is_some(),
            Key::MaxError => self.max_error.is_some(),
            Key::Costs => self.costs.is_some(),
            Key::Probes => self.probes.is_some(),
        }
    }

    /// Rejects every key but `model` and `allowed`, naming the first.
    fn only(&self, ctx: &Ctx, allowed: &[Key], variant: &str) -> Result<(), SceneError> {
        let present: Vec<_> = KEYS[1..]
            .iter()
            .map(|&k| (k.name(), self.is_set(k)))
            .collect();
        let allowed: Vec<_> = allowed.iter().map(|k| k.name()).collect();
        only_fields(ctx, "ambient", &present, &allowed, variant)
    }

    /// Checks the table as its model requires; reads no file.
    pub(super) fn desc(&self, ctx: &Ctx) -> Result<AmbientDesc, SceneError> {
        if self.probes.is_some() {
            return self.probes(ctx);
        }
        if self.model == AUTO {
            return self.auto(ctx);
        }
        if self.environment.is_some() || self.model == AmbientKind::Cubemap.name() {
            return self.with_environment(ctx);
        }
        let Some(kind) = self.model.parse::<AmbientKind>().ok() else {
            let names: Vec<_> = AmbientKind::ALL.iter().map(|k| k.name()).collect();
            return Err(ctx.err(
                Key::Model.field(),
                format!(
                    "unknown ambient model \"{}\" (expected {})",
                    self.model,
                    names.join(", ")
                ),
            ));
        };
        let allowed: &[Key] = match kind {
            AmbientKind::None | AmbientKind::Cubemap => &[],
            AmbientKind::Constant => &[Key::Color],
            AmbientKind::Hemispheric => &[Key::Sky, Key::Ground, Key::Direction],
            AmbientKind::Sh4 | AmbientKind::Sh9 => &[Key::Coefficients],
            AmbientKind::SixDirection => &SIX_AND_PRESET,
        };
        self.only(
            ctx,
            allowed,
            &format!("the \"{}\" ambient model", kind.name()),
        )?;
        let color_of = |key: Key, v: Option<[f32; 3]>| {
            color(ctx, &key.field(), required(ctx, &key.field(), v)?)
        };
        Ok(match kind {
            AmbientKind::None | AmbientKind::Cubemap => AmbientDesc::None,
            AmbientKind::Constant => AmbientDesc::Constant {
                color: color_of(Key::Color, self.color)?,
            },
            AmbientKind::Hemispheric => AmbientDesc::Hemispheric {
                sky: color_of(Key::Sky, self.sky)?,
                ground: color_of(Key::Ground, self.ground)?,
                direction: unit(
                    ctx,
                    &Key::Direction.field(),
                    self.direction.unwrap_or([0.0, 1.0, 0.0]),
                )?,
            },
            AmbientKind::Sh4 => AmbientDesc::Sh4(self.sh_coefficients::<4>(ctx)?),
            AmbientKind::Sh9 => AmbientDesc::Sh9(self.sh_coefficients::<9>(ctx)?),
            AmbientKind::SixDirection => self.six_direction(ctx)?,
        })
    }

    /// `coefficients` as exactly `N` RGB triples (lecture order). SH coefficients may be
    /// negative.
    fn sh_coefficients<const N: usize>(&self, ctx: &Ctx) -> Result<[Vec3; N], SceneError> {
        let field = Key::Coefficients.field();
        let list = required(ctx, &field, self.coefficients.as_ref())?;
        if list.len() != N {
            return Err(ctx.err(
                &field,
                format!(
                    "the \"{}\" model needs {N} RGB triples ({}), got {}",
                    self.model,
                    SH_KEYS[..N].join(", "),
                    list.len()
                ),
            ));
        }
        let mut out = [Vec3::ZERO; N];
        for (k, (dst, src)) in out.iter_mut().zip(list).enumerate() {
            *dst = vec3(ctx, &format!("{field}[{k}]"), *src)?;
        }
        Ok(out)
    }

    /// Six axis colours, or `preset = "lecture"`.
    fn six_direction(&self, ctx: &Ctx) -> Result<AmbientDesc, SceneError> {
        if let Some(preset) = &self.preset {
            if preset != LECTURE_PRESET {
                return Err(ctx.err(
                    Key::Preset.field(),
                    format!("unknown preset \"{preset}\" (expected {LECTURE_PRESET})"),
                ));
            }
            if let Some(k) = self.six.iter().position(Option::is_some) {
                return Err(ctx.err(
                    Key::Six(k).field(),
                    "cannot be combined with preset (give the preset or all six colours)",
                ));
            }
            return Ok(AmbientDesc::lecture_six_direction());
        }
        let mut out = [Vec3::ZERO; 6];
        for (k, c) in self.six.iter().enumerate() {
            let field = Key::Six(k).field();
            out[k] = color(ctx, &field, required(ctx, &field, *c)?)?;
        }
        Ok(AmbientDesc::SixDirection(out))
    }

    /// A model with `[ambient.probes]`: the volume checked; the bake runs later.
    fn probes(&self, ctx: &Ctx) -> Result<AmbientDesc, SceneError> {
        let table = self.probes.as_ref().expect("called with probes");
        if self.model == AUTO {
            return self.auto_probes(ctx);
        }
        let Some(kind) = self.model.parse::<AmbientKind>().ok() else {
            return Err(ctx.err(
                Key::Model.field(),
                format!(
                    "unknown ambient model \"{}\" for [ambient.probes] (expected constant, \
                     hemispheric, sh4, sh9, six_direction, or cubemap with one probe)",
                    self.model
                ),
            ));
        };
        self.only(
            ctx,
            &[Key::Probes, Key::Environment],
            &format!(
                "the \"{}\" ambient model with [ambient.probes]",
                kind.name()
            ),
        )?;
        Ok(AmbientDesc::Probes {
            kind,
            probes: ProbesDesc {
                environment: self.environment.clone(),
                ..table.desc(ctx, kind)?
            },
        })
    }

    /// `model = "auto"` with `[ambient.probes]`: the table and the budget checked; the search
    /// runs when the volume is baked.
    fn auto_probes(&self, ctx: &Ctx) -> Result<AmbientDesc, SceneError> {
        let table = self.probes.as_ref().expect("called with probes");
        self.only(
            ctx,
            &[Key::Probes, Key::Environment, Key::MaxError],
            &format!("the \"{AUTO}\" ambient model with [ambient.probes]"),
        )?;
        let Some(max_error) = self.max_error else {
            return Err(ctx.err(
                Key::MaxError.field(),
                "required by model = \"auto\" with [ambient.probes]: the largest relative RMSE of \
                 l_A at the held-out points that the chosen volume may have (e.g. max_error = 0.1)",
            ));
        };
        if !(max_error.is_finite() && max_error > 0.0) {
            return Err(ctx.err(
                Key::MaxError.field(),
                format!("must be a positive number (got {max_error})"),
            ));
        }
        // Checked as the costliest candidate (SH9 at the table's counts) would be.
        let probes = table.desc(ctx, AmbientKind::Sh9)?;
        if probes.file.is_some() {
            return Err(ctx.err(
                probes::field("file"),
                "model = \"auto\" chooses a volume by baking candidates, it cannot read one; \
                 bake once (`ambit bake`) and name the chosen model instead",
            ));
        }
        Ok(AmbientDesc::AutoProbes {
            probes: ProbesDesc {
                environment: self.environment.clone(),
                ..probes
            },
            max_error,
        })
    }

    /// `model = "auto"`: the budget checked; the search runs on resolving.
    fn auto(&self, ctx: &Ctx) -> Result<AmbientDesc, SceneError> {
        self.only(
            ctx,
            &[Key::Environment, Key::MaxError, Key::Costs],
            &format!("the \"{AUTO}\" ambient model"),
        )?;
        let environment = required(ctx, &Key::Environment.field(), self.environment.as_ref())?;
        let max_error = self.max_error.unwrap_or(AmbientDesc::DEFAULT_MAX_ERROR);
        if !(max_error.is_finite() && max_error > 0.0) {
            return Err(ctx.err(
                Key::MaxError.field(),
                format!("must be a positive number (got {max_error})"),
            ));
        }
        Ok(AmbientDesc::Auto {
            environment: environment.clone(),
            max_error,
            costs: self.costs.clone(),
        })
    }

    /// `model = "cubemap"`, or any model with `environment`: the cubemap model keeps the
    /// environment for the renderer to filter, every other model is fitted on resolving.
    fn with_environment(&self, ctx: &Ctx) -> Result<AmbientDesc, SceneError> {
        let Some(kind) = self.model.parse::<AmbientKind>().ok() else {
            return Err(ctx.err(
                Key::Model.field(),
                format!("unknown ambient model \"{}\"", self.model),
            ));
        };
        let allowed: &[Key] = match kind {
            AmbientKind::Cubemap => &[Key::Environment, Key::Resolution],
            _ => &[Key::Environment],
        };
        let variant = format!("the \"{}\" ambient model with an environment", kind.name());
        self.only(ctx, allowed, &variant)?;
        let Some(environment) = self.environment.clone() else {
            return Err(ctx.err(
                Key::Environment.field(),
                "the \"cubemap\" model needs an environment image to filter (environment = \"sky.hdr\")",
            ));
        };
        match kind {
            AmbientKind::None => Err(ctx.err(
                Key::Environment.field(),
                "not used by the \"none\" ambient model",
            )),
            AmbientKind::Cubemap => {
                let resolution = self
                    .resolution
                    .unwrap_or(AmbientDesc::DEFAULT_CUBEMAP_RESOLUTION.into());
                if !(1..=256).contains(&resolution) {
                    return Err(ctx.err(
                        Key::Resolution.field(),
                        format!("must be in 1..=256 (got {resolution})"),
                    ));
                }
                Ok(AmbientDesc::Cubemap {
                    environment,
                    resolution: resolution as u32,
                })
            }
            kind => Ok(AmbientDesc::Fitted { kind, environment }),
        }
    }
}

/// The table that says `desc` (the builder checks a desc by checking its table).
impl From<&AmbientDesc> for AmbientTable {
    fn from(desc: &AmbientDesc) -> AmbientTable {
        let model = |name: &str| AmbientTable {
            model: name.to_string(),
            ..AmbientTable::default()
        };
        let rgb = |v: &Vec3| Some(v.to_array());
        match desc {
            AmbientDesc::None => model(AmbientKind::None.name()),
            AmbientDesc::Constant { color } => AmbientTable {
                color: rgb(color),
                ..model(AmbientKind::Constant.name())
            },
            AmbientDesc::Hemispheric {
                sky,
                ground,
                direction,
            } => AmbientTable {
                sky: rgb(sky),
                ground: rgb(ground),
                direction: rgb(direction),
                ..model(AmbientKind::Hemispheric.name())
            },
            AmbientDesc::Sh4(c) => AmbientTable {
                coefficients: Some(c.iter().map(Vec3::to_array).collect()),
                ..model(AmbientKind::Sh4.name())
            },
            AmbientDesc::Sh9(c) => AmbientTable {
                coefficients: Some(c.iter().map(Vec3::to_array).collect()),
                ..model(AmbientKind::Sh9.name())
            },
            AmbientDesc::SixDirection(c) => AmbientTable {
                six: c.map(|v| Some(v.to_array())),
                ..model(AmbientKind::SixDirection.name())
            },
            AmbientDesc::Cubemap {
                environment,
                resolution,
            } => AmbientTable {
                environment: Some(environment.clone()),
                resolution: Some((*resolution).into()),
                ..model(AmbientKind::Cubemap.name())
            },
            AmbientDesc::Fitted { kind, environment } => AmbientTable {
                environment: Some(environment.clone()),
                ..model(kind.name())
            },
            AmbientDesc::Probes { kind, probes } => AmbientTable {
                probes: Some(ProbesTable::from(probes)),
                environment: probes.environment.clone(),
                ..model(kind.name())
            },
            AmbientDesc::AutoProbes { probes, max_error } => AmbientTable {
                probes: Some(ProbesTable::from(probes)),
                environment: probes.environment.clone(),
                max_error: Some(*max_error),
                ..model(AUTO)
            },
            AmbientDesc::Auto {
                environment,
                max_error,
                costs,
            } => AmbientTable {
                environment: Some(environment.clone()),
                max_error: Some(*max_error),
                costs: costs.clone(),
                ..model(AUTO)
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table's keys are the struct's of before, in the same order (serde's messages list
    /// them), each named once.
    #[test]
    fn keys_are_the_format_s_in_order() {
        assert_eq!(
            NAMES.join(" "),
            "model color sky ground direction coefficients positive_x negative_x positive_y \
             negative_y positive_z negative_z preset environment resolution max_error costs probes"
        );
        let mut sorted = NAMES.to_vec();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), KEYS.len());
    }
}
