//! Equirectangular (lat-long) float RGB images and their mapping (conventions.md):
//! pixel `(i, j)` of a `W × H` image has centre `u = (i + .5)/W`, `v = (j + .5)/H`,
//! `φ = 2πu − π`, `θ = πv` (from +Y), `dir = (sin θ sin φ, cos θ, −sin θ cos φ)`.
//! So `u = 0.5` looks down −Z, `u = 0.75` down +X, row 0 is the zenith.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::f64::consts::PI;

use glam::{DVec3, Vec3};

/// A lat-long float RGB image, row-major, row 0 at the zenith.
#[derive(Clone, Debug, PartialEq)]
pub struct Equirect {
    /// Width in pixels (the `φ` direction).
    pub width: u32,
    /// Height in pixels (the `θ` direction, row 0 at the zenith).
    pub height: u32,
    /// The `width × height` pixels, row-major.
    pub pixels: Vec<Vec3>,
}

/// The unit direction of image coordinates `(u, v) ∈ [0, 1]²`.
pub fn uv_to_dir(u: f64, v: f64) -> DVec3 {
    let phi = 2.0 * PI * u - PI;
    let theta = PI * v;
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    DVec3::new(st * sp, ct, -st * cp)
}

/// Image coordinates `(u, v)` of a direction (need not be unit): the inverse of [`uv_to_dir`],
/// `u ∈ [0, 1)`, `v ∈ [0, 1]`.
pub fn dir_to_uv(dir: DVec3) -> (f64, f64) {
    let d = dir.normalize_or(DVec3::Y);
    let theta = d.y.clamp(-1.0, 1.0).acos();
    let phi = d.x.atan2(-d.z);
    let u = ((phi + PI) / (2.0 * PI)).rem_euclid(1.0);
    (u, theta / PI)
}

/// Solid angle of any pixel of row `j` in a `W × H` image:
/// `(cos(θ − Δθ/2) − cos(θ + Δθ/2))·Δφ`, steradians. The rows of one image sum to 4π.
pub fn row_solid_angle(width: u32, height: u32, j: u32) -> f64 {
    let dtheta = PI / height as f64;
    let dphi = 2.0 * PI / width as f64;
    let t0 = j as f64 * dtheta;
    ((t0).cos() - (t0 + dtheta).cos()) * dphi
}

impl Equirect {
    /// An image whose pixel `(i, j)` is `f(pixel centre direction)`.
    pub fn from_fn(width: u32, height: u32, mut f: impl FnMut(DVec3) -> Vec3) -> Equirect {
        let mut pixels = Vec::with_capacity(width as usize * height as usize);
        for j in 0..height {
            for i in 0..width {
                pixels.push(f(Self::pixel_dir_of(width, height, i, j)));
            }
        }
        Equirect {
            width,
            height,
            pixels,
        }
    }

    /// Unit direction through the centre of pixel `(i, j)` of a `width × height` image.
    pub fn pixel_dir_of(width: u32, height: u32, i: u32, j: u32) -> DVec3 {
        uv_to_dir(
            (i as f64 + 0.5) / width as f64,
            (j as f64 + 0.5) / height as f64,
        )
    }

    /// Unit direction through the centre of pixel `(i, j)`.
    pub fn pixel_dir(&self, i: u32, j: u32) -> DVec3 {
        Self::pixel_dir_of(self.width, self.height, i, j)
    }

    /// The value of pixel `(i, j)`.
    pub fn pixel(&self, i: u32, j: u32) -> Vec3 {
        self.pixels[(j * self.width + i) as usize]
    }

    /// Bilinear sample at direction `dir`: wraps in `φ`, clamps at the poles (rows 0 and
    /// `H − 1` are extended to `θ = 0` and `θ = π`).
    pub fn sample(&self, dir: DVec3) -> DVec3 {
        let (u, v) = dir_to_uv(dir);
        let (w, h) = (self.width as i64, self.height as i64);
        let x = u * w as f64 - 0.5;
        let y = (v * h as f64 - 0.5).clamp(0.0, (h - 1) as f64);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let at = |i: i64, j: i64| {
            let i = i.rem_euclid(w) as u32;
            let j = j.clamp(0, h - 1) as u32;
            self.pixel(i, j).as_dvec3()
        };
        (1.0 - fy) * ((1.0 - fx) * at(x0, y0) + fx * at(x0 + 1, y0))
            + fy * ((1.0 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1))
    }

    /// Whether every stored value is finite; the first offending `(i, j)` otherwise.
    pub fn first_non_finite(&self) -> Option<(u32, u32)> {
        self.pixels
            .iter()
            .position(|v| !v.is_finite())
            .map(|k| (k as u32 % self.width, k as u32 / self.width))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_sampling_at_pixel_centres_gives_the_pixels() {
        let (w, h) = (8, 4);
        let img = Equirect {
            width: w,
            height: h,
            pixels: (0..w * h)
                .map(|k| Vec3::new(k as f32, (k % w) as f32, (k / w) as f32))
                .collect(),
        };
        for j in 0..h {
            for i in 0..w {
                let got = img.sample(img.pixel_dir(i, j));
                let want = img.pixel(i, j).as_dvec3();
                assert!(
                    (got - want).abs().max_element() < 1e-9,
                    "({i}, {j}): {got} vs {want}"
                );
            }
        }
        // Pixel 3 of a twice as wide image lies at x = 1.25 pixels of this one (u = 3.5/16):
        // 3/4 of pixel 1 and 1/4 of pixel 2.
        let mid = img.sample(Equirect::pixel_dir_of(2 * w, h, 3, 1));
        let want = (0.75 * img.pixel(1, 1) + 0.25 * img.pixel(2, 1)).as_dvec3();
        assert!((mid - want).abs().max_element() < 1e-9, "{mid} vs {want}");
    }
}
