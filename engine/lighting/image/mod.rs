//! Environment images on the CPU: float RGB cubemaps ([`cubemap`]) and equirectangular
//! (lat-long) images ([`equirect`]), each with its mapping and sampling, and the conversions
//! between them ([`resample`]). `cubemap` and `equirect` know nothing of each other; only
//! `resample` knows both.
#![forbid(unsafe_code)]

pub mod cubemap;
pub mod equirect;
pub mod resample;
