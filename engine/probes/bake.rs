//! The bake: every probe of a volume captured by rendering the scene, then each capture
//! reduced to the volume's model, bounce after bounce ([`bake_with`]: the bounce loop, the
//! environment at the capture's size, the back-face count), by a step the caller supplies:
//! - [`bake_model`] / [`cpu_bounce`]: a capture function renders each face (the CPU reference's
//!   raster, or a GPU frame read back), the faces become a cube on the CPU and each cube is
//!   fitted like any environment ([`crate::lighting::fit::fit_model`], default options);
//! - the GPU renderer's bake (`render::Renderer::bake`) renders the faces into one buffer,
//!   reduces them to their moments on the GPU ([`crate::lighting::fit::moments`]) and
//!   finishes the fits from those.
//!
//! Bounce 1 renders the captures with `l_A = 0` (direct light, emission, background, or the
//! scene's environment where nothing is hit: composited after the capture,
//! [`super::capture::composite_environment`]); bounce `n` renders them with the volume of
//! bounce `n − 1` as the scene's ambient.
#![forbid(unsafe_code)]

use std::sync::Arc;
use std::time::Instant;

use glam::Vec3;

use super::capture::{
    back_face_fraction, composite_environment, face_scene, faces_coverage, faces_to_cubemap,
};
use crate::frame::Frame;
use crate::lighting::auto::{AutoError, VolumeChoice};
use crate::lighting::fit::moments::CaptureMoments;
use crate::lighting::fit::{fit_model, FitError, FitOptions};
use crate::lighting::image::cubemap::Cubemap;
use crate::lighting::image::resample::box_filtered_cubemap;
use crate::lighting::util::parallel_map;
use crate::lighting::volume_file::BakedVolume;
use crate::lighting::{AmbientKind, AmbientModel, Environment, ProbeVolume};
use crate::scene::{Ambient, ProbeBake, Scene};

/// A back-face fraction above which a probe is reported as inside geometry (Unity warns
/// about such probes likewise).
pub const BACK_FACE_WARNING: f64 = 0.25;

/// A bake failed.
#[derive(Debug, thiserror::Error)]
pub enum BakeError<E: std::error::Error + 'static> {
    /// Rendering a capture failed.
    #[error("capturing probe {probe} (bounce {bounce}): {source}")]
    Capture {
        /// Probe index (x fastest).
        probe: usize,
        /// Bounce, from 1.
        bounce: u32,
        /// Why.
        #[source]
        source: E,
    },
    /// Fitting a capture failed.
    #[error("fitting probe {probe}: {source}")]
    Fit {
        /// Probe index (x fastest).
        probe: usize,
        /// Why.
        #[source]
        source: FitError,
    },
    /// `model = "auto"` found no volume (nothing within budget, a fit failed, no held-out
    /// point outside geometry).
    #[error("{}: ambient.max_error: {source}", file.display())]
    Search {
        /// The scene file.
        file: std::path::PathBuf,
        /// Why.
        #[source]
        source: AutoError,
    },
}

/// What a bake made.
#[derive(Clone, Debug)]
pub struct BakeOutput {
    /// The volume, with its capture settings.
    pub baked: BakedVolume,
    /// Per probe, the fraction of capture directions that see a back face (x fastest).
    pub back_faces: Vec<f64>,
    /// The last bounce's capture of each probe (x fastest): always from the CPU path
    /// ([`bake_model`]); from the GPU bake only when the renderer keeps them.
    pub captures: Vec<Arc<Cubemap>>,
    /// The last bounce's moments of each probe (x fastest) where they were reduced on the
    /// GPU; empty from the CPU path.
    pub moments: Vec<CaptureMoments>,
    /// Wall time spent capturing, milliseconds.
    pub capture_ms: f64,
    /// Wall time spent fitting, milliseconds.
    pub fit_ms: f64,
    /// What `model = "auto"` chose and why ([`crate::scene::ProbeBake::search`]); `None` for a
    /// bake of a named model.
    pub choice: Option<Arc<VolumeChoice>>,
}

impl BakeOutput {
    /// The probes whose back-face fraction exceeds [`BACK_FACE_WARNING`].
    pub fn inside_geometry(&self) -> Vec<usize> {
        (0..self.back_faces.len())
            .filter(|&p| self.back_faces[p] > BACK_FACE_WARNING)
            .collect()
    }
}

/// The scene ambient that shades the captures of the bounce after `volume`: a one-probe
/// volume is its probe's model.
pub fn ambient_of(volume: &ProbeVolume) -> Ambient {
    match &volume.probes[..] {
        [one] => Ambient::Model(one.clone()),
        _ => Ambient::Volume(Arc::new(volume.clone())),
    }
}

/// Reduces a capture to model `kind`, as an environment is fitted.
pub fn reduce(capture: &Cubemap, kind: AmbientKind) -> Result<AmbientModel, FitError> {
    fit_model(
        &Environment::from_cubemap(capture),
        kind,
        &FitOptions::default(),
    )
}

/// One bounce of a bake, as its capture-and-reduce step sees it ([`bake_with`]).
pub struct Bounce<'a> {
    /// The bounce, from 1.
    pub number: u32,
    /// The scene baked.
    pub scene: &'a Scene,
    /// The probes' positions (x fastest).
    pub positions: &'a [Vec3],
    /// Capture face size.
    pub resolution: u32,
    /// The model each capture is reduced to.
    pub kind: AmbientKind,
    /// The ambient the captures are shaded with (the previous bounce's volume; none first).
    pub ambient: &'a Ambient,
    /// The scene's environment at the capture's face size, to put behind the captures
    /// ([`composite_environment`]).
    pub environment: Option<&'a Cubemap>,
}

impl Bounce<'_> {
    /// The scene face `face` of probe `probe` renders ([`face_scene`]).
    pub fn face_scene(&self, probe: usize, face: usize) -> Scene {
        face_scene(
            self.scene,
            self.positions[probe],
            face,
            self.resolution,
            self.ambient.clone(),
        )
    }
}

/// What one bounce made.
pub struct BounceOutput {
    /// The model of each probe.
    pub probes: Vec<AmbientModel>,
    /// Each probe's capture, where the step kept it (the CPU path always does).
    pub captures: Vec<Arc<Cubemap>>,
    /// Each probe's moments, where the step reduced to them ([`crate::lighting::fit::moments`]).
    pub moments: Vec<CaptureMoments>,
    /// Wall time spent capturing (and reducing on the GPU), milliseconds.
    pub capture_ms: f64,
    /// Wall time spent fitting on the CPU, milliseconds.
    pub fit_ms: f64,
}

/// The bake of a named model (`bake.search` is not read), all on the CPU ([`cpu_bounce`]):
/// each probe's six faces rendered by `capture` (a scene of `bake.resolution²` pixels, float
/// frame back, alpha = coverage), the environment put behind them and each capture reduced by
/// [`reduce`], bounce after bounce. [`crate::probes::bake()`] is this or the search.
pub fn bake_model<E: std::error::Error + 'static>(
    scene: &Scene,
    bake: &ProbeBake,
    capture: &mut dyn FnMut(&Scene) -> Result<Frame, E>,
) -> Result<BakeOutput, BakeError<E>> {
    bake_with(scene, bake, |b| cpu_bounce(b, &mut &mut *capture))
}

/// One bounce on the CPU: every face rendered by `capture` and read back, the faces made a
/// cube with the environment behind it, each cube fitted like an environment ([`reduce`]).
pub fn cpu_bounce<E: std::error::Error + 'static>(
    b: &Bounce<'_>,
    capture: &mut impl FnMut(&Scene) -> Result<Frame, E>,
) -> Result<BounceOutput, BakeError<E>> {
    let start = Instant::now();
    let mut captures = Vec::with_capacity(b.positions.len());
    for probe in 0..b.positions.len() {
        let mut frames = Vec::with_capacity(6);
        for face in 0..6 {
            frames.push(capture(&b.face_scene(probe, face)).map_err(|source| {
                BakeError::Capture {
                    probe,
                    bounce: b.number,
                    source,
                }
            })?);
        }
        let frames: [Frame; 6] = frames.try_into().expect("six faces");
        captures.push(Arc::new(cube_of_faces(&frames, b)));
    }
    let capture_ms = start.elapsed().as_secs_f64() * 1e3;
    let start = Instant::now();
    let probes = parallel_map(&captures, |c| reduce(c, b.kind))
        .into_iter()
        .enumerate()
        .map(|(probe, m)| m.map_err(|source| BakeError::Fit { probe, source }))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(BounceOutput {
        probes,
        captures,
        moments: Vec::new(),
        capture_ms,
        fit_ms: start.elapsed().as_secs_f64() * 1e3,
    })
}

/// The capture of six face frames of bounce `b`: the cube, with the environment behind it.
pub fn cube_of_faces(frames: &[Frame; 6], b: &Bounce<'_>) -> Cubemap {
    let mut cube = faces_to_cubemap(frames);
    if let Some(env) = b.environment {
        composite_environment(&mut cube, &faces_coverage(frames), b.scene.background, env);
    }
    cube
}

/// Bakes `bake` for `scene` with `step` capturing and reducing each bounce's probes: the
/// bounce loop, the environment at the capture's size and the back-face count around it.
pub fn bake_with<E: std::error::Error + 'static>(
    scene: &Scene,
    bake: &ProbeBake,
    mut step: impl FnMut(&Bounce<'_>) -> Result<BounceOutput, BakeError<E>>,
) -> Result<BakeOutput, BakeError<E>> {
    let positions = bake.grid.positions();
    let back_faces = parallel_map(&positions, |p| {
        back_face_fraction(scene, *p, bake.resolution)
    });
    let (mut capture_ms, mut fit_ms) = (0.0, 0.0);
    let mut ambient = Ambient::Model(AmbientModel::None);
    let environment = capture_environment(bake);
    let mut volume = None;
    let (mut captures, mut moments) = (Vec::new(), Vec::new());
    for number in 1..=bake.bounces {
        let out = step(&Bounce {
            number,
            scene,
            positions: &positions,
            resolution: bake.resolution,
            kind: bake.kind,
            ambient: &ambient,
            environment: environment.as_deref(),
        })?;
        capture_ms += out.capture_ms;
        fit_ms += out.fit_ms;
        (captures, moments) = (out.captures, out.moments);
        let v = ProbeVolume {
            grid: bake.grid,
            probes: out.probes,
        };
        ambient = ambient_of(&v);
        volume = Some(v);
    }
    Ok(BakeOutput {
        baked: BakedVolume {
            volume: volume.expect("at least one bounce"),
            resolution: bake.resolution,
            bounces: bake.bounces,
        },
        back_faces,
        captures,
        moments,
        capture_ms,
        fit_ms,
        choice: None,
    })
}

/// The environment of `bake` at its capture's face size: as given when it is (the scene
/// resolves it so), else box-filtered from the cube given (a bake at another resolution).
pub fn capture_environment(bake: &ProbeBake) -> Option<Arc<Cubemap>> {
    bake.environment.as_ref().map(|env| {
        if env.size == bake.resolution {
            env.clone()
        } else {
            let k = env.size.div_ceil(bake.resolution).max(1);
            Arc::new(box_filtered_cubemap(bake.resolution, k, |d| {
                env.sample_f64(d)
            }))
        }
    })
}

/// The cube capture of `scene` at `position`: six faces of `resolution²` rendered by
/// `capture` with ambient `ambient`, `environment` composited where nothing is hit.
pub fn capture_probe<E>(
    scene: &Scene,
    position: Vec3,
    resolution: u32,
    ambient: &Ambient,
    environment: Option<&Cubemap>,
    capture: &mut dyn FnMut(&Scene) -> Result<Frame, E>,
) -> Result<Cubemap, E> {
    let mut frames = Vec::with_capacity(6);
    for face in 0..6 {
        let s = face_scene(scene, position, face, resolution, ambient.clone());
        frames.push(capture(&s)?);
    }
    let frames: [Frame; 6] = frames.try_into().expect("six faces");
    let mut cube = faces_to_cubemap(&frames);
    if let Some(env) = environment {
        composite_environment(&mut cube, &faces_coverage(&frames), scene.background, env);
    }
    Ok(cube)
}
