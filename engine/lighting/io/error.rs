//! Why loading an environment failed ([`EnvironmentError`]: every message names the file and
//! the reason), and the size limit that refuses an environment before it is decoded.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::path::{Path, PathBuf};

use glam::Vec3;

use crate::lighting::io::ktx::KtxError;
use crate::lighting::io::rgbe::RgbeError;

/// Loading an environment failed. Every message names the file and the reason.
#[derive(Debug, thiserror::Error)]
pub enum EnvironmentError {
    /// The file cannot be read.
    #[error("{path}: cannot read environment: {reason}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// The file's contents are not a valid environment.
    #[error("{path}: invalid environment: {reason}")]
    Format {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// A KTX file's contents are not a cubemap [`crate::lighting::io::ktx`] reads.
    #[error("{path}: invalid environment: {reason}")]
    Ktx {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: KtxError,
    },
    /// A Radiance `.hdr` file's header or pixel data is corrupt.
    #[error("{path}: cannot read environment: {reason}")]
    Rgbe {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: RgbeError,
    },
    /// A texel is NaN or infinite.
    #[error("{path}: non-finite radiance {value} at {location} (environments must be finite)")]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// Which texel.
        location: String,
        /// Its value.
        value: String,
    },
    /// Not `.hdr`, `.exr`, `.ktx` or `.ktx2`.
    #[error("{path}: unsupported environment extension (use .hdr, .exr, .ktx or .ktx2)")]
    Extension {
        /// The file.
        path: PathBuf,
    },
    #[error(
        "{path}: environment too large: {what} is {samples} samples, which would need about \
         {need_gib:.1} GiB; the limit is {limit} samples ({budget} GiB at {per_sample} bytes \
         per sample, e.g. a 20480x10240 equirect): downsample it"
    )]
    /// The environment would need more memory than ambit allows.
    TooLarge {
        /// The file.
        path: PathBuf,
        /// What is too large (e.g. the image size).
        what: String,
        /// Its samples.
        samples: u64,
        /// Memory it would need, GiB.
        need_gib: f64,
        /// The most samples allowed.
        limit: u64,
        /// The memory budget, GiB.
        budget: u64,
        /// Bytes per sample.
        per_sample: u64,
    },
}

/// The memory an environment may take while it is loaded, fitted and filtered: 24 GiB.
pub const MEMORY_BUDGET: u64 = 24 << 30;

/// Bytes per environment sample budgeted over the load → fit/filter pipeline, an upper bound
/// counted from the data structures (README, "Bounded memory"): an equirect holds its float
/// pixels (12; 24 while a general decoder's buffer is converted, or 12 + ~4 of `.hdr` file
/// bytes) and the pyramid's sample indices (4 + 4 while sorting); a cube also holds
/// [`crate::lighting::Sample`]s (56) and its file's texels (up to 16).
pub const PEAK_BYTES_PER_SAMPLE: u64 = 112;

/// The most samples an environment may have: [`MEMORY_BUDGET`] / [`PEAK_BYTES_PER_SAMPLE`]
/// (230 M: a 2:1 equirect up to 21 450 × 10 725, a cube up to 6 × 6 192²).
pub const MAX_SAMPLES: u64 = MEMORY_BUDGET / PEAK_BYTES_PER_SAMPLE;

/// Refuses sizes over [`MAX_SAMPLES`] before anything is decoded or allocated.
pub fn check_size(path: &Path, what: String, samples: u64) -> Result<(), EnvironmentError> {
    if samples == 0 {
        return Err(format_err(path, format!("{what} has no pixels")));
    }
    if samples > MAX_SAMPLES {
        return Err(EnvironmentError::TooLarge {
            path: path.to_owned(),
            what,
            samples,
            need_gib: samples as f64 * PEAK_BYTES_PER_SAMPLE as f64 / (1u64 << 30) as f64,
            limit: MAX_SAMPLES,
            budget: MEMORY_BUDGET >> 30,
            per_sample: PEAK_BYTES_PER_SAMPLE,
        });
    }
    Ok(())
}

pub(super) fn read_err(path: &Path, reason: impl ToString) -> EnvironmentError {
    EnvironmentError::Read {
        path: path.to_owned(),
        reason: reason.to_string(),
    }
}

pub(super) fn format_err(path: &Path, reason: impl ToString) -> EnvironmentError {
    EnvironmentError::Format {
        path: path.to_owned(),
        reason: reason.to_string(),
    }
}

pub(super) fn non_finite(path: &Path, location: String, value: Vec3) -> EnvironmentError {
    EnvironmentError::NonFinite {
        path: path.to_owned(),
        location,
        value: format!("({}, {}, {})", value.x, value.y, value.z),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_size_accepts_up_to_max_samples_and_refuses_none_and_more() {
        let path = Path::new("env.hdr");
        assert!(check_size(path, "a".into(), 1).is_ok());
        assert!(check_size(path, "a".into(), MAX_SAMPLES).is_ok());
        match check_size(path, "a".into(), MAX_SAMPLES + 1) {
            Err(EnvironmentError::TooLarge { samples, limit, .. }) => {
                assert_eq!((samples, limit), (MAX_SAMPLES + 1, MAX_SAMPLES));
            }
            other => panic!("{other:?}"),
        }
        let none = check_size(path, "a 0x0 image".into(), 0).unwrap_err();
        assert!(
            none.to_string().contains("a 0x0 image has no pixels"),
            "{none}"
        );
    }
}
