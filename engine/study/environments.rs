//! The study's environments: the five Probulator probes when the shared data is present, and
//! four procedural ones the engine makes itself.
#![forbid(unsafe_code)]

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DVec3, Vec3};

use crate::lighting::image::cubemap::face_coords;
use crate::lighting::image::resample::box_filtered_cubemap;
use crate::lighting::io::{self, EnvironmentError};
use crate::lighting::{Environment, Procedural};

/// One environment of a study.
#[derive(Clone, Debug)]
pub struct StudyEnvironment {
    pub name: String,
    /// The file it came from, or `procedural`.
    pub source: String,
    pub environment: Arc<Environment>,
}

/// Face size of the procedural environments' cubes (6 × 32² = 6144 samples).
const PROCEDURAL_FACE: u32 = 32;

/// The four procedural environments:
/// - `soft_sky`: a blue sky brightening toward the zenith over a dim brown ground;
/// - `sky_sun`: a constant sky with a small intense sun (0.5° radius, radiance 5000);
/// - `sky_ground`: two colours, sky above the horizon and ground below (hemispheric and SH4
///   represent its irradiance exactly);
/// - `bright_wall`: dark everywhere but the +X cube face (one bright wall).
pub fn procedural() -> Vec<StudyEnvironment> {
    let make = |name: &str, env: Environment| StudyEnvironment {
        name: name.into(),
        source: "procedural".into(),
        environment: Arc::new(env),
    };
    let soft_sky = box_filtered_cubemap(PROCEDURAL_FACE, 4, |d: DVec3| {
        let d = d.normalize();
        if d.y > 0.0 {
            DVec3::new(0.35, 0.5, 0.9) * (0.6 + 0.8 * d.y)
        } else {
            DVec3::new(0.12, 0.09, 0.06) * (1.0 + 0.5 * d.y)
        }
    });
    let wall = box_filtered_cubemap(PROCEDURAL_FACE, 1, |d: DVec3| {
        if face_coords(d).0 == 0 {
            DVec3::splat(4.0)
        } else {
            DVec3::splat(0.02)
        }
    });
    vec![
        make("soft_sky", Environment::from_cubemap(&soft_sky)),
        make(
            "sky_sun",
            Procedural::Sun {
                sky: Vec3::new(0.3, 0.45, 0.8),
                sun: Vec3::new(5000.0, 4600.0, 4000.0),
                direction: Vec3::new(0.5, 0.8, 0.3),
                angular_radius: 0.5 * PI / 180.0,
            }
            .environment(PROCEDURAL_FACE),
        ),
        make(
            "sky_ground",
            Procedural::SkyGround {
                sky: Vec3::new(0.5, 0.7, 1.0),
                ground: Vec3::new(0.25, 0.18, 0.1),
                up: Vec3::Y,
            }
            .environment(PROCEDURAL_FACE),
        ),
        make("bright_wall", Environment::from_cubemap(&wall)),
    ]
}

/// Where the shared data (the Probulator probes) is looked for: `AMBIT_TEST_DATA` when set,
/// else `shared/data` beside the project the library was built from (its
/// `CARGO_MANIFEST_DIR/../shared/data`), never the working directory. Returns the folder and
/// how it was chosen, for the command to say.
pub fn data_dir() -> (PathBuf, &'static str) {
    match std::env::var_os("AMBIT_TEST_DATA").filter(|v| !v.is_empty()) {
        Some(d) => (PathBuf::from(d), "AMBIT_TEST_DATA"),
        None => (
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data"),
            "the project's shared data (set AMBIT_TEST_DATA to use another folder)",
        ),
    }
}

/// The Probulator probes under `data_dir/probulator/probes/` (sorted by name), if any.
pub fn probes(data_dir: &Path) -> Result<Vec<StudyEnvironment>, EnvironmentError> {
    let dir = data_dir.join("probulator/probes");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return Ok(Vec::new());
    };
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "hdr"))
        .collect();
    paths.sort();
    paths.iter().map(|p| from_file(p)).collect()
}

/// An environment file (equirect `.hdr`/`.exr`, KTX cube), named by its file stem.
pub fn from_file(path: &Path) -> Result<StudyEnvironment, EnvironmentError> {
    let env = io::load(path)?.into_environment();
    Ok(StudyEnvironment {
        name: path
            .file_stem()
            .map_or("environment".into(), |s| s.to_string_lossy().into_owned()),
        source: path.display().to_string(),
        environment: Arc::new(env),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn procedural_environments_cover_the_sphere() {
        for e in procedural() {
            let total = e.environment.total_solid_angle();
            // The sun adds its disc on top of the full sky cube.
            let disc = if e.name == "sky_sun" {
                2.0 * PI * (1.0 - (0.5 * PI / 180.0).cos())
            } else {
                0.0
            };
            assert!(
                (total - 4.0 * PI - disc).abs() < 1e-9,
                "{}: {total}",
                e.name
            );
        }
    }
}
