//! Conversions between the image kinds, in one place so that [`super::cubemap`] and
//! [`super::equirect`] need not know each other:
//! - any radiance function → cubemap ([`box_filtered_cubemap`]): each texel is the
//!   solid-angle-weighted mean of `k × k` samples at sub-texel centres;
//! - equirect → cubemap ([`equirect_to_cubemap`]): that box filter over the equirect's bilinear
//!   samples;
//! - cubemap → equirect ([`cubemap_to_equirect`]): the cube's seamless bilinear sample at each
//!   pixel centre.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use glam::{DVec3, Vec3};

use crate::lighting::image::cubemap::{self, Cubemap};
use crate::lighting::image::equirect::Equirect;

/// A cubemap of face size `size` whose texels are the solid-angle-weighted mean of
/// `radiance` at the centres of a `k × k` grid of sub-texels (`k = supersample.max(1)`),
/// each weighted by its exact solid angle.
pub fn box_filtered_cubemap(
    size: u32,
    supersample: u32,
    radiance: impl Fn(DVec3) -> DVec3,
) -> Cubemap {
    let k = supersample.max(1);
    let sub = (size * k) as f64;
    let mut cube = Cubemap::filled(size, Vec3::ZERO);
    for (face, texels) in cube.faces.iter_mut().enumerate() {
        for j in 0..size {
            for i in 0..size {
                let (mut acc, mut w) = (DVec3::ZERO, 0.0);
                for b in 0..k {
                    for a in 0..k {
                        let x0 = 2.0 * (i * k + a) as f64 / sub - 1.0;
                        let y0 = 2.0 * (j * k + b) as f64 / sub - 1.0;
                        let h = 2.0 / sub;
                        let sa = cubemap::rect_solid_angle(x0, y0, x0 + h, y0 + h);
                        let d = cubemap::face_dir(face, x0 + h / 2.0, y0 + h / 2.0).normalize();
                        acc += radiance(d) * sa;
                        w += sa;
                    }
                }
                texels[(j * size + i) as usize] = (acc / w).as_vec3();
            }
        }
    }
    cube
}

/// Resamples an equirect into a cubemap of `size²` faces: each texel is the average of
/// `k × k` bilinear samples of the image at sub-texel centres, weighted by their exact solid
/// angles (`k = supersample`, at least 1; [`box_filtered_cubemap`]). `k` of about
/// `ceil(W / (4·size))` covers every source pixel.
pub fn equirect_to_cubemap(img: &Equirect, size: u32, supersample: u32) -> Cubemap {
    box_filtered_cubemap(size, supersample, |d| img.sample(d))
}

/// Resamples a cubemap into an equirectangular image `width × width/2` (conventions.md
/// mapping), each pixel the seamless bilinear sample at its centre direction.
pub fn cubemap_to_equirect(cube: &Cubemap, width: u32) -> Equirect {
    let height = (width / 2).max(1);
    Equirect::from_fn(width, height, |d| cube.sample_f64(d).as_vec3())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unsupersampled_box_filter_samples_each_texel_centre() {
        let cube = box_filtered_cubemap(3, 1, |d| d);
        for t in cube.texels() {
            let err = (t.value.as_dvec3() - t.dir).abs().max_element();
            assert!(
                err < 1e-6,
                "face {} ({}, {}): {} vs {}",
                t.face,
                t.i,
                t.j,
                t.value,
                t.dir
            );
        }
    }

    #[test]
    fn a_supersampled_box_filter_is_the_solid_angle_weighted_mean_of_the_finer_cube() {
        // Independently: the texels of a (size·k)² cube, each weighted by its own solid angle,
        // summed into the size² texel that holds them.
        let (size, k) = (2u32, 3u32);
        let radiance = |d: DVec3| DVec3::new((3.0 * d.x).exp(), d.y * d.y, 1.0 + d.z);
        let cube = box_filtered_cubemap(size, k, radiance);
        let mut acc = vec![(DVec3::ZERO, 0.0); 6 * (size * size) as usize];
        for t in Cubemap::filled(size * k, Vec3::ZERO).texels() {
            let slot =
                &mut acc[t.face * (size * size) as usize + ((t.j / k) * size + t.i / k) as usize];
            slot.0 += radiance(t.dir) * t.solid_angle;
            slot.1 += t.solid_angle;
        }
        for (t, (sum, w)) in cube.texels().zip(acc) {
            let expected = sum / w;
            let err = (t.value.as_dvec3() - expected).abs() / expected.abs().max(DVec3::ONE);
            assert!(
                err.max_element() < 1e-6,
                "face {} ({}, {}): {} vs {expected}",
                t.face,
                t.i,
                t.j,
                t.value
            );
        }
    }

    #[test]
    fn a_cube_resampled_to_an_equirect_is_its_sample_at_each_pixel_centre() {
        // Linear in the direction, so the seamless bilinear sample at any direction is known:
        // the cube's texels hold their centre directions; at an equirect pixel centre the
        // sample is a blend of nearby texel directions, within a texel's angle of the pixel's.
        let cube = Cubemap::from_fn(8, |d| d.as_vec3());
        let img = cubemap_to_equirect(&cube, 16);
        assert_eq!((img.width, img.height), (16, 8));
        for j in 0..img.height {
            for i in 0..img.width {
                let want = cube.sample_f64(img.pixel_dir(i, j)).as_vec3();
                assert_eq!(img.pixel(i, j), want, "({i}, {j})");
                let dir = img.pixel_dir(i, j).as_vec3();
                assert!(
                    want.normalize().dot(dir) > 0.99,
                    "({i}, {j}): {want} vs {dir}"
                );
            }
        }
    }
}
