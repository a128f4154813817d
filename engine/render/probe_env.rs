//! What the ambient probe looks at (`ambit ambient probe`, `ambient strips`): a
//! [`ProbeSubject`], the ambient term of a scene or a model fitted to an environment together
//! with the environment it came from, rendered on the GPU over a `W × W/2` equirect image of
//! directions; and the exact `E/π` over the same directions ([`exact_frame`]) to show or
//! subtract ([`minus`]).
//!
//! Pixel `(i, j)` looks along [`Equirect::pixel_dir_of`] (conventions.md), on the GPU and in
//! [`equirect_dirs`] alike; alpha is 1 everywhere.
#![forbid(unsafe_code)]

use std::sync::Arc;

use glam::{DVec3, Vec3};

use crate::frame::Frame;
use crate::lighting::fit::{fit_model, FitError, FitOptions};
use crate::lighting::image::equirect::Equirect;
use crate::lighting::irradiance::exact_irradiance_many;
use crate::lighting::AmbientKind;
use crate::lighting::Environment;
use crate::render::irradiance::IrradianceFilter;
use crate::render::probe::AmbientProbe;
use crate::scene::Ambient;
use crate::vk::{Gpu, VkError};

/// An ambient term to probe, and the environment it came from when there is one.
#[derive(Clone, Debug)]
pub struct ProbeSubject {
    /// The term `l_A(n)` to render.
    pub ambient: Ambient,
    /// Its environment: needed for the exact `E/π`.
    pub environment: Option<Arc<Environment>>,
    /// Where a probe volume is probed (its interpolated model there); unused otherwise.
    pub at: Vec3,
}

#[cold]
fn unbaked() -> ! {
    panic!("a probe volume must be baked before it is probed (Renderer::bake, a caller bug)")
}

impl ProbeSubject {
    /// A scene's ambient term; a filtered cubemap keeps its environment, a model has none; a
    /// probe volume is probed at its box centre (see [`ProbeSubject::probed_at`]). A volume still to
    /// bake must be baked first ([`crate::render::Renderer::bake`]).
    pub fn of_ambient(ambient: Ambient) -> ProbeSubject {
        let environment = match &ambient {
            Ambient::FilteredCubemap { environment, .. } => Some(environment.clone()),
            Ambient::Model(_) | Ambient::Volume(_) | Ambient::Bake(_) => None,
        };
        let at = match &ambient {
            Ambient::Volume(v) => (v.grid.min + v.grid.max) * 0.5,
            Ambient::Bake(b) => (b.grid.min + b.grid.max) * 0.5,
            _ => Vec3::ZERO,
        };
        ProbeSubject {
            ambient,
            environment,
            at,
        }
    }

    /// Probes a volume at `x` (its eight nearest probes interpolated there).
    pub fn probed_at(mut self, x: Vec3) -> ProbeSubject {
        self.at = x;
        self
    }

    /// `kind` fitted to `env` with the default fit options; the cubemap model is the
    /// irradiance cube of face `resolution` filtered from `env` on the GPU.
    pub fn fitted(
        env: Arc<Environment>,
        kind: AmbientKind,
        resolution: u32,
    ) -> Result<ProbeSubject, FitError> {
        let ambient = if kind == AmbientKind::Cubemap {
            Ambient::FilteredCubemap {
                environment: env.clone(),
                resolution,
            }
        } else {
            Ambient::Model(fit_model(&env, kind, &FitOptions::default())?)
        };
        Ok(ProbeSubject {
            ambient,
            environment: Some(env),
            at: Vec3::ZERO,
        })
    }

    /// `l_A(n)` over a `width × width/2` equirect image, on the GPU (a filtered cubemap is
    /// filtered first).
    pub fn render(&self, gpu: &Gpu, width: u32) -> Result<Frame, VkError> {
        let probe = AmbientProbe::new(gpu)?;
        match &self.ambient {
            Ambient::Model(m) => probe.render(gpu, m, width),
            Ambient::Volume(v) => probe.render(gpu, &v.at(self.at), width),
            Ambient::Bake(_) => unbaked(),
            Ambient::FilteredCubemap {
                environment,
                resolution,
            } => {
                let filter = IrradianceFilter::new(gpu)?;
                let cube = filter.run(gpu, environment, *resolution)?;
                probe.render_cube(gpu, &cube, width)
            }
        }
    }
}

/// Unit directions of a `width × width/2` equirect image, row by row.
pub fn equirect_dirs(width: u32) -> Vec<DVec3> {
    let height = (width / 2).max(1);
    (0..height)
        .flat_map(|j| (0..width).map(move |i| Equirect::pixel_dir_of(width, height, i, j)))
        .collect()
}

/// The exact `E/π` of `env` over a `width × width/2` equirect image.
pub fn exact_frame(env: &Environment, width: u32) -> Frame {
    let exact = exact_irradiance_many(env, &equirect_dirs(width));
    Frame {
        width,
        height: (width / 2).max(1),
        pixels: exact.iter().map(|e| e.as_vec3().extend(1.0)).collect(),
    }
}

/// `frame − exact`, pixel by pixel (colour only; alpha 1).
///
/// # Panics
/// When the two frames differ in size.
pub fn minus(frame: &Frame, exact: &Frame) -> Frame {
    assert_eq!(
        (frame.width, frame.height),
        (exact.width, exact.height),
        "probe frames of one size"
    );
    Frame {
        width: frame.width,
        height: frame.height,
        pixels: frame
            .pixels
            .iter()
            .zip(&exact.pixels)
            .map(|(p, e)| (p.truncate() - e.truncate()).extend(1.0))
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lighting::image::cubemap::Cubemap;
    use glam::Vec4;

    /// The same radiance in every direction (a uniform 8² cube).
    fn constant(radiance: glam::Vec3) -> Environment {
        Environment::from_cubemap(&Cubemap::filled(8, radiance))
    }

    #[test]
    fn directions_run_row_by_row_from_the_zenith() {
        let dirs = equirect_dirs(8);
        assert_eq!(dirs.len(), 8 * 4);
        for d in &dirs {
            assert!((d.length() - 1.0).abs() < 1e-12);
        }
        // The first row is nearest the zenith (+Y), the last nearest the nadir.
        assert!(
            dirs[0].y > 0.9 && dirs[31].y < -0.9,
            "{:?} {:?}",
            dirs[0],
            dirs[31]
        );
        assert_eq!(dirs[9], Equirect::pixel_dir_of(8, 4, 1, 1));
        // A width of 1 still has one row.
        assert_eq!(equirect_dirs(1).len(), 1);
    }

    #[test]
    fn minus_subtracts_colour_and_sets_alpha() {
        let a = Frame::filled(2, 1, Vec4::new(1.0, 0.5, 0.25, 0.0));
        let b = Frame::filled(2, 1, Vec4::new(0.25, 0.5, 1.0, 1.0));
        let d = minus(&a, &b);
        assert_eq!(d.pixels, vec![Vec4::new(0.75, 0.0, -0.75, 1.0); 2]);
    }

    #[test]
    fn a_constant_environment_has_the_same_exact_value_everywhere() {
        // Uniform radiance L: E/π = L in every direction.
        let env = constant(glam::Vec3::new(0.5, 1.0, 2.0));
        let f = exact_frame(&env, 8);
        assert_eq!((f.width, f.height), (8, 4));
        for p in &f.pixels {
            assert!((p.x - 0.5).abs() < 1e-3 && (p.y - 1.0).abs() < 1e-3, "{p}");
            assert!((p.z - 2.0).abs() < 2e-3 && p.w == 1.0, "{p}");
        }
    }

    #[test]
    fn a_scene_model_has_no_environment_and_a_fitted_one_keeps_it() {
        let model = crate::lighting::AmbientModel::Constant {
            color: glam::Vec3::ONE,
        };
        assert!(ProbeSubject::of_ambient(Ambient::Model(model))
            .environment
            .is_none());
        let env = Arc::new(constant(glam::Vec3::ONE));
        let cube = ProbeSubject::fitted(env.clone(), AmbientKind::Cubemap, 8).unwrap();
        assert!(matches!(
            cube.ambient,
            Ambient::FilteredCubemap { resolution: 8, .. }
        ));
        assert!(Arc::ptr_eq(cube.environment.as_ref().unwrap(), &env));
        let sh9 = ProbeSubject::fitted(env, AmbientKind::Sh9, 8).unwrap();
        assert!(matches!(sh9.ambient, Ambient::Model(ref m) if m.kind() == AmbientKind::Sh9));
    }
}
