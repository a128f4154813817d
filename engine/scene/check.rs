//! The checks that scene descriptions share: each names the field (and the component of a
//! vector) in the error, and the file through [`Ctx`].
#![forbid(unsafe_code)]

use std::path::Path;

use glam::Vec3;

use super::{SceneError, MAX_LIGHTS};

/// Where errors point: the scene file (or the builder's name).
#[derive(Clone, Copy)]
pub(super) struct Ctx<'a> {
    pub(super) file: &'a Path,
}

impl Ctx<'_> {
    /// An error about `field` of the file.
    pub(super) fn err(&self, field: impl Into<String>, reason: impl Into<String>) -> SceneError {
        SceneError::new(self.file, field, reason)
    }
}

/// Rejects the fields in `present` that are not in `allowed`, naming the first.
pub(super) fn only_fields(
    ctx: &Ctx,
    prefix: &str,
    present: &[(&str, bool)],
    allowed: &[&str],
    variant: &str,
) -> Result<(), SceneError> {
    match present
        .iter()
        .find(|(name, set)| *set && !allowed.contains(name))
    {
        Some((name, _)) if allowed.is_empty() => {
            Err(ctx.err(format!("{prefix}.{name}"), format!("not used by {variant}")))
        }
        Some((name, _)) => Err(ctx.err(
            format!("{prefix}.{name}"),
            format!("not used by {variant} (it takes: {})", allowed.join(", ")),
        )),
        None => Ok(()),
    }
}

/// At most [`MAX_LIGHTS`] lights, `count` of them with the glTF lights.
pub(super) fn light_count(ctx: &Ctx, count: usize) -> Result<(), SceneError> {
    if count > MAX_LIGHTS {
        return Err(ctx.err(
            "lights",
            format!(
                "at most {MAX_LIGHTS} lights are supported (got {count}, glTF lights included)"
            ),
        ));
    }
    Ok(())
}

/// The error of a scene that has no camera (none given, none from a glTF object).
pub(super) fn missing_camera(ctx: &Ctx) -> SceneError {
    ctx.err(
        "camera",
        "missing [camera] (required unless a glTF object supplies a camera)",
    )
}

pub(super) fn required<T>(ctx: &Ctx, field: &str, v: Option<T>) -> Result<T, SceneError> {
    v.ok_or_else(|| ctx.err(field, "missing (required here)"))
}

pub(super) fn finite(ctx: &Ctx, field: &str, v: f32) -> Result<f32, SceneError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ctx.err(field, format!("must be a finite number (got {v})")))
    }
}

pub(super) fn positive(ctx: &Ctx, field: &str, v: f32) -> Result<f32, SceneError> {
    let v = finite(ctx, field, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(ctx.err(field, format!("must be > 0 (got {v})")))
    }
}

pub(super) fn non_negative(ctx: &Ctx, field: &str, v: f32) -> Result<f32, SceneError> {
    let v = finite(ctx, field, v)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(ctx.err(field, format!("must be >= 0 (got {v})")))
    }
}

pub(super) fn vec3(ctx: &Ctx, field: &str, v: [f32; 3]) -> Result<Vec3, SceneError> {
    for (k, c) in v.iter().enumerate() {
        finite(ctx, &format!("{field}[{k}]"), *c)?;
    }
    Ok(Vec3::from_array(v))
}

/// A linear RGB colour: finite, every channel ≥ 0.
pub(super) fn color(ctx: &Ctx, field: &str, v: [f32; 3]) -> Result<Vec3, SceneError> {
    for (k, c) in v.iter().enumerate() {
        non_negative(ctx, &format!("{field}[{k}]"), *c)?;
    }
    Ok(Vec3::from_array(v))
}

/// A direction: finite and nonzero, returned normalized. Normalized in f64, so that any
/// nonzero finite f32 vector is a direction (`[0, 1e-30, 0]` squares to 1e-60, which f32 flushes
/// to 0, and `[1e30, 1e30, 0]` squares past f32's range).
pub(super) fn unit(ctx: &Ctx, field: &str, v: [f32; 3]) -> Result<Vec3, SceneError> {
    let v = vec3(ctx, field, v)?;
    let n = v.as_dvec3().normalize_or_zero();
    if n == glam::DVec3::ZERO {
        return Err(ctx.err(field, format!("must be a nonzero direction (got {v})")));
    }
    Ok(n.as_vec3())
}
