//! Float RGB cubemaps on the CPU: Vulkan face selection, exact texel solid angles,
//! seamless bilinear sampling. (Being written: see the lighting helper.)
#![forbid(unsafe_code)]

use glam::Vec3;

/// A square float RGB cubemap, faces in Vulkan order `+X, −X, +Y, −Y, +Z, −Z`,
/// each face `size × size` texels, row-major, row 0 = `t = 0` (the top row).
#[derive(Clone, Debug, PartialEq)]
pub struct Cubemap {
    pub size: u32,
    pub faces: [Vec<Vec3>; 6],
}

impl Cubemap {
    /// Samples at direction `dir` (need not be unit).
    pub fn sample(&self, dir: Vec3) -> Vec3 {
        let _ = dir;
        todo!("seamless bilinear sampling")
    }
}
