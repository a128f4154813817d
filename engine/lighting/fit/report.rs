//! Measuring a fit: the exact `E/π` on a fixed Fibonacci sphere of normals ([`Reference`]),
//! the report of a model against it ([`FitReport`]), and [`fit`], which fits a model and
//! reports it. Reports compare the model as the engine evaluates it ([`AmbientModel::eval`],
//! clamped at 0) with the exact value on [`super::FitOptions::report_normals`] normals (2000 by
//! default).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use glam::{DVec3, Vec3};
use serde::ser::SerializeMap;
use serde::{Deserialize, Serialize};

use super::models::{fit_model, fit_model_using, FitError, FitOptions};
use crate::lighting::environment::Environment;
use crate::lighting::image::cubemap::Cubemap;
use crate::lighting::irradiance;
use crate::lighting::pyramid::Pyramid;
use crate::lighting::util::fibonacci_sphere;
use crate::lighting::{AmbientKind, AmbientModel, SIX_DIRECTION_KEYS};

/// Rec. 709 luminance weights used by [`FitReport::relative_rmse`].
pub const LUMINANCE: [f64; 3] = [0.2126, 0.7152, 0.0722];

/// How well a model matches the exact `E/π` on the report normals.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// `sqrt(Σ_n Σ_c w_c (l_A,c − E_c/π)² / Σ_n Σ_c w_c (E_c/π)²)`, `w` = [`LUMINANCE`]
    /// (luminance-weighted per-channel errors, so channel errors cannot cancel).
    pub relative_rmse: f64,
    /// Largest absolute error of any channel at any normal, l_A units (radiance).
    pub max_error: f64,
    /// Smallest value of any channel of the *unclamped* model (negative: SH ringing).
    pub min_value: f64,
}

/// A fitted model and its report. Serializes with the scene file's keys, plus `"error"`.
#[derive(Clone, Debug, PartialEq)]
pub struct FitResult {
    /// The fitted model.
    pub model: AmbientModel,
    /// How well it fits.
    pub report: FitReport,
}

/// The exact `E/π` at a fixed set of normals, computed once and shared between fits.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    /// Unit normals (Fibonacci sphere).
    pub normals: Vec<DVec3>,
    /// Exact `E/π` at each normal.
    pub values: Vec<DVec3>,
}

impl Reference {
    /// The exact irradiance of `env` on a Fibonacci sphere of `count` normals.
    pub fn new(env: &Environment, count: usize) -> Reference {
        let normals = fibonacci_sphere(count);
        let values = irradiance::exact_irradiance_many(env, &normals);
        Reference { normals, values }
    }

    /// [`Reference::new`] from the environment's already built pyramid (the same values up to
    /// [`crate::lighting::pyramid::EXACT_WALK_LIMIT`] samples; the bounded walk above).
    pub fn from_pyramid(pyramid: &Pyramid, count: usize) -> Reference {
        let normals = fibonacci_sphere(count);
        let values = pyramid.irradiance_fit_many(&normals);
        Reference { normals, values }
    }

    /// The report of `model` against these values.
    pub fn report(&self, model: &AmbientModel) -> FitReport {
        let (mut num, mut den) = (0.0, 0.0);
        let (mut max_error, mut min_value) = (0.0f64, f64::INFINITY);
        for (n, exact) in self.normals.iter().zip(&self.values) {
            let nf = n.as_vec3();
            let got = model.eval(nf).as_dvec3();
            let raw = model.eval_unclamped(nf).as_dvec3();
            for c in 0..3 {
                let e = got[c] - exact[c];
                num += LUMINANCE[c] * e * e;
                den += LUMINANCE[c] * exact[c] * exact[c];
                max_error = max_error.max(e.abs());
                min_value = min_value.min(raw[c]);
            }
        }
        FitReport {
            relative_rmse: if den > 0.0 {
                (num / den).sqrt()
            } else {
                num.sqrt()
            },
            max_error,
            min_value,
        }
    }
}

/// Fits model `kind` to `env` and reports its error (module docs).
pub fn fit(
    env: &Environment,
    kind: AmbientKind,
    options: &FitOptions,
) -> Result<FitResult, FitError> {
    if env.is_empty() {
        return Err(FitError::EmptyEnvironment);
    }
    // One pyramid serves the report and the fits that need exact irradiance.
    let pyramid = Pyramid::new(env);
    let reference = Reference::from_pyramid(&pyramid, options.report_normals);
    let t = crate::timings::phase("fit model");
    let model = fit_model_using(env, Some(&pyramid), kind, options)?;
    t.end();
    let _t = crate::timings::phase("fit report");
    let report = reference.report(&model);
    Ok(FitResult { model, report })
}

/// [`fit`] with a precomputed [`Reference`] (to fit many models to one environment).
pub fn fit_with_reference(
    env: &Environment,
    kind: AmbientKind,
    options: &FitOptions,
    reference: &Reference,
) -> Result<FitResult, FitError> {
    let model = fit_model(env, kind, options)?;
    let report = reference.report(&model);
    Ok(FitResult { model, report })
}

fn rgb(v: Vec3) -> [f32; 3] {
    v.to_array()
}

impl Serialize for FitResult {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(None)?;
        map.serialize_entry("model", self.model.kind().name())?;
        match &self.model {
            AmbientModel::None => {}
            AmbientModel::Constant { color } => map.serialize_entry("color", &rgb(*color))?,
            AmbientModel::Hemispheric {
                sky,
                ground,
                direction,
            } => {
                map.serialize_entry("sky", &rgb(*sky))?;
                map.serialize_entry("ground", &rgb(*ground))?;
                map.serialize_entry("direction", &rgb(*direction))?;
            }
            AmbientModel::Sh4(c) => {
                map.serialize_entry("coefficients", &c.map(rgb))?;
            }
            AmbientModel::Sh9(c) => {
                map.serialize_entry("coefficients", &c.map(rgb))?;
            }
            AmbientModel::Cubemap(cube) => map.serialize_entry("resolution", &cube.size)?,
            AmbientModel::SixDirection(c) => {
                for (key, v) in SIX_DIRECTION_KEYS.iter().zip(c) {
                    map.serialize_entry(key, &rgb(*v))?;
                }
            }
        }
        map.serialize_entry("error", &self.report)?;
        map.end()
    }
}

/// The irradiance cubemap (`E/π` per texel) of a cubemap fit, if it is one. Its texels are
/// not serialized: [`FitResult`] writes only `"resolution"` for the cubemap model.
pub fn cubemap_of(result: &FitResult) -> Option<&Cubemap> {
    match &result.model {
        AmbientModel::Cubemap(c) => Some(c),
        _ => None,
    }
}
