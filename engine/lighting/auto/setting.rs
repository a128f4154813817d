//! The study's settings: a model with the options it is fitted with, its name (one mapping
//! both ways: [`Display`](std::fmt::Display) and [`FromStr`](std::str::FromStr)), its GPU
//! bytes and static cost, and its fit.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use crate::lighting::environment::Environment;
use crate::lighting::fit::{self, CubemapMethod, FitError, FitOptions};
use crate::lighting::pyramid::Pyramid;
use crate::lighting::sh;
use crate::lighting::{AmbientKind, AmbientModel};

mod baked {
    include!(concat!(env!("OUT_DIR"), "/ambient_costs.rs"));
}
pub use baked::{MODEL_STATIC_COST, VOLUME_STATIC_COST};

/// One way to approximate `l_A`: a model and the options it is fitted with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Setting {
    /// No ambient term.
    None,
    /// The mean radiance.
    Constant,
    /// The hemispheric least-squares fit.
    Hemispheric,
    /// SH l ≤ 1, unwindowed.
    Sh4,
    /// SH l ≤ 2, unwindowed.
    Sh9,
    /// SH9 windowed as Filament's cmgen does by default ([`sh::cmgen_window`]).
    Sh9Cmgen,
    /// The six-direction NNLS fit.
    SixDirection,
    /// The exact irradiance cubemap of this face size.
    Cubemap(u32),
    /// A cubemap of this face size filled with the (unwindowed) SH9 irradiance.
    CubemapFromSh9(u32),
}

/// Bytes per texel of the irradiance cube on the GPU (`R32G32B32A32_SFLOAT`).
pub const CUBE_TEXEL_BYTES: u64 = 16;

impl Setting {
    /// The settings `ambit study` compares, cheapest-looking first.
    pub fn study() -> Vec<Setting> {
        let mut all = vec![
            Setting::None,
            Setting::Constant,
            Setting::Hemispheric,
            Setting::Sh4,
            Setting::Sh9,
            Setting::Sh9Cmgen,
            Setting::SixDirection,
        ];
        all.extend([4, 8, 16, 32, 64].map(Setting::Cubemap));
        all.push(Setting::CubemapFromSh9(16));
        all
    }

    /// The candidates of `model = "auto"`: every study setting but `none`.
    pub fn candidates() -> Vec<Setting> {
        Self::study()
            .into_iter()
            .filter(|s| *s != Setting::None)
            .collect()
    }

    /// The name in reports and JSON (`sh9_cmgen`, `cubemap_16`, `cubemap_16_from_sh9`), also
    /// its [`Display`](std::fmt::Display); parsed back by [`FromStr`](std::str::FromStr).
    pub fn name(&self) -> String {
        match self {
            Setting::Sh9Cmgen => "sh9_cmgen".into(),
            Setting::Cubemap(r) => format!("cubemap_{r}"),
            Setting::CubemapFromSh9(r) => format!("cubemap_{r}_from_sh9"),
            other => other.kind().name().into(),
        }
    }

    /// The scene-file model name.
    pub fn kind(&self) -> AmbientKind {
        match self {
            Setting::None => AmbientKind::None,
            Setting::Constant => AmbientKind::Constant,
            Setting::Hemispheric => AmbientKind::Hemispheric,
            Setting::Sh4 => AmbientKind::Sh4,
            Setting::Sh9 | Setting::Sh9Cmgen => AmbientKind::Sh9,
            Setting::SixDirection => AmbientKind::SixDirection,
            Setting::Cubemap(_) | Setting::CubemapFromSh9(_) => AmbientKind::Cubemap,
        }
    }

    /// Bytes of the model's parameters on the GPU: one std140 `vec4` per colour or direction
    /// of the ambient block, or the irradiance cube's texels.
    pub fn bytes(&self) -> u64 {
        match self {
            Setting::None => 0,
            Setting::Constant => 16,
            Setting::Hemispheric => 3 * 16,
            Setting::Sh4 => 4 * 16,
            Setting::Sh9 | Setting::Sh9Cmgen => 9 * 16,
            Setting::SixDirection => 6 * 16,
            Setting::Cubemap(r) | Setting::CubemapFromSh9(r) => {
                6 * u64::from(*r) * u64::from(*r) * CUBE_TEXEL_BYTES
            }
        }
    }

    /// The static cost of the model's term ([`MODEL_STATIC_COST`]).
    pub fn static_cost(&self) -> u32 {
        MODEL_STATIC_COST[self.kind() as usize]
    }

    /// Fits this setting to `env`, reusing its `pyramid` and radiance SH.
    pub fn fit(
        &self,
        env: &Environment,
        pyramid: &Pyramid,
        radiance_sh: &sh::ShCoeffs,
    ) -> Result<AmbientModel, FitError> {
        let mut options = FitOptions::default();
        match *self {
            Setting::None => return Ok(AmbientModel::None),
            Setting::Sh9Cmgen => options.window = sh::cmgen_window(radiance_sh),
            Setting::Cubemap(r) => options.cubemap_resolution = r,
            Setting::CubemapFromSh9(r) => {
                options.cubemap_resolution = r;
                options.cubemap_method = CubemapMethod::FromSh9;
            }
            _ => {}
        }
        fit::fit_model_using(env, Some(pyramid), self.kind(), &options)
    }
}

impl std::fmt::Display for Setting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

/// A setting name that is none of [`Setting::study`]'s, nor a cubemap of face size 1..=256.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown setting `{0}` (e.g. sh9, sh9_cmgen, cubemap_16, cubemap_16_from_sh9)")]
pub struct UnknownSetting(pub String);

impl std::str::FromStr for Setting {
    type Err = UnknownSetting;

    /// Parses [`Setting::name`].
    fn from_str(name: &str) -> Result<Setting, UnknownSetting> {
        Self::study()
            .into_iter()
            .chain((1..=256).flat_map(|r| [Setting::Cubemap(r), Setting::CubemapFromSh9(r)]))
            .find(|s| s.name() == name)
            .ok_or_else(|| UnknownSetting(name.to_owned()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn setting_names_round_trip_and_bytes_follow_the_gpu_layout() {
        for s in Setting::study() {
            assert_eq!(s.name().parse::<Setting>(), Ok(s));
        }
        assert_eq!(
            "cubemap_256_from_sh9".parse::<Setting>(),
            Ok(Setting::CubemapFromSh9(256))
        );
        assert_eq!(
            "cubemap_0".parse::<Setting>(),
            Err(UnknownSetting("cubemap_0".into()))
        );
        assert_eq!(Setting::Cubemap(16).bytes(), 6 * 256 * 16);
        assert_eq!(Setting::Sh9Cmgen.bytes(), 144);
        // One std140 vec4 per colour or direction (hemispheric: sky, ground, direction).
        let bytes: Vec<(String, u64)> = Setting::study()
            .into_iter()
            .map(|s| (s.to_string(), s.bytes()))
            .collect();
        let want = [
            ("none", 0),
            ("constant", 16),
            ("hemispheric", 48),
            ("sh4", 64),
            ("sh9", 144),
            ("sh9_cmgen", 144),
            ("six_direction", 96),
            ("cubemap_4", 6 * 16 * 16),
            ("cubemap_8", 6 * 64 * 16),
            ("cubemap_16", 6 * 256 * 16),
            ("cubemap_32", 6 * 1024 * 16),
            ("cubemap_64", 6 * 4096 * 16),
            ("cubemap_16_from_sh9", 6 * 256 * 16),
        ];
        assert_eq!(bytes, want.map(|(n, b)| (n.to_string(), b)).to_vec());
    }

    #[test]
    fn auto_candidates_are_the_study_settings_but_none() {
        let study = Setting::study();
        assert_eq!(study[0], Setting::None);
        assert_eq!(Setting::candidates(), study[1..].to_vec());
    }

    #[test]
    fn static_costs_order_the_models_by_their_arithmetic() {
        let c = |k: AmbientKind| MODEL_STATIC_COST[k as usize];
        assert_eq!(c(AmbientKind::None), 0);
        assert!(c(AmbientKind::Constant) < c(AmbientKind::Hemispheric));
        assert!(c(AmbientKind::Hemispheric) < c(AmbientKind::Sh4));
        assert!(c(AmbientKind::Sh4) < c(AmbientKind::Sh9));
        // The cube's single sample instruction weighs SAMPLE_WEIGHT.
        assert!(c(AmbientKind::Cubemap) > c(AmbientKind::Constant) + 30);
    }
}
