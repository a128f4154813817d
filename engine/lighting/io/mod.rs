//! Reading environments from files: the loaders ([`load`] and its parts, [`EnvironmentImage`]),
//! their errors ([`EnvironmentError`]) and size limit ([`MAX_SAMPLES`], [`check_size`]), and
//! the two decoders of our own: [`ktx`] (KTX 1/2 cubemaps) and [`rgbe`] (a fast Radiance
//! `.hdr` decoder for the common layout; every other image goes to the `image` crate).
#![forbid(unsafe_code)]

mod error;
pub mod ktx;
mod load;
pub mod rgbe;

pub use error::{check_size, EnvironmentError, MAX_SAMPLES, MEMORY_BUDGET, PEAK_BYTES_PER_SAMPLE};
pub use load::{
    load, load_equirect, load_face_folder, load_faces, load_ktx, EnvironmentImage, FACE_STEMS,
};
