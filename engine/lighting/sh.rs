//! Real spherical harmonics up to l = 2: projection of an environment's radiance, windowing,
//! and conversion to the lecture's irradiance coefficients (conventions.md).
//! Coefficients only: the models made of them are
//! [`crate::lighting::AmbientModel::sh9_from_radiance`] and `sh4_from_radiance`.
//!
//! Basis: the standard orthonormal real SH (Ramamoorthi & Hanrahan 2001, Sloan's "Stupid SH
//! tricks"), indexed `k = l(l+1) + m`, with `x, y, z` the **world** components of the unit
//! direction (so `Y1-1 ∝ y`, `Y10 ∝ z`, `Y11 ∝ x`):
//!
//! | k | (l, m) | `Y_lm`                                  |
//! |---|--------|-----------------------------------------|
//! | 0 | (0, 0) | `½·sqrt(1/π)` = 0.282095                |
//! | 1 | (1,−1) | `sqrt(3/4π)·y` = 0.488603 y             |
//! | 2 | (1, 0) | `sqrt(3/4π)·z`                          |
//! | 3 | (1, 1) | `sqrt(3/4π)·x`                          |
//! | 4 | (2,−2) | `½·sqrt(15/π)·xy` = 1.092548 xy         |
//! | 5 | (2,−1) | `½·sqrt(15/π)·yz`                       |
//! | 6 | (2, 0) | `¼·sqrt(5/π)·(3z² − 1)` = 0.315392 (…)   |
//! | 7 | (2, 1) | `½·sqrt(15/π)·zx`                       |
//! | 8 | (2, 2) | `¼·sqrt(15/π)·(x² − y²)` = 0.546274 (…)  |
//!
//! Irradiance: `E(n) = Σ A_l L_lm Y_lm(n)` with the clamped-cosine coefficients
//! `A_0 = π, A_1 = 2π/3, A_2 = π/4`; the lecture's `l_A = E/π`. Its coefficient for each
//! polynomial term is `(A_l/π)·K_lm·L_lm`, `K_lm` the constant in the table, which equals
//! conventions.md's `c4 L00/π, 2 c2 L11/π, …` (R&H's rounded `c1..c5`; we use the exact values,
//! which agree to 1e-6 relative).
#![forbid(unsafe_code)]

use std::f64::consts::PI;

use glam::DVec3;

use crate::lighting::environment::Environment;
use crate::lighting::util::fibonacci_sphere;

/// Radiance SH coefficients `L_lm` (RGB), index `k = l(l+1) + m`.
pub type ShCoeffs = [DVec3; 9];

/// The band `l` of coefficient index `k`.
pub const BAND: [usize; 9] = [0, 1, 1, 1, 2, 2, 2, 2, 2];

/// `K_lm`: the constant of each basis polynomial (module table).
pub fn basis_constants() -> [f64; 9] {
    let k0 = 0.5 * (1.0 / PI).sqrt();
    let k1 = (3.0 / (4.0 * PI)).sqrt();
    let k2 = 0.5 * (15.0 / PI).sqrt();
    let k20 = 0.25 * (5.0 / PI).sqrt();
    let k22 = 0.25 * (15.0 / PI).sqrt();
    [k0, k1, k1, k1, k2, k2, k20, k2, k22]
}

/// The nine basis functions at unit direction `d`.
pub fn basis(d: DVec3) -> [f64; 9] {
    let k = basis_constants();
    let (x, y, z) = (d.x, d.y, d.z);
    [
        k[0],
        k[1] * y,
        k[2] * z,
        k[3] * x,
        k[4] * x * y,
        k[5] * y * z,
        k[6] * (3.0 * z * z - 1.0),
        k[7] * z * x,
        k[8] * (x * x - y * y),
    ]
}

/// Clamped-cosine convolution factors divided by π, per band: `A_l/π = 1, 2/3, 1/4`.
pub const COSINE_OVER_PI: [f64; 3] = [1.0, 2.0 / 3.0, 0.25];

/// Windowing applied to projected coefficients (to reduce ringing). Band `l` is multiplied
/// by a factor `σ_l` (`σ_0` is 1 for every window but `BandScale`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Window {
    /// No windowing.
    #[default]
    None,
    /// Explicit factors for bands 0, 1, 2 (e.g. cmgen's `[1, 0.9604, 0.8498]` for
    /// lightroom_14b).
    BandScale([f64; 3]),
    /// Hanning: `σ_l = (1 + cos(π l / w))/2` for `l < w`, else 0.
    Hanning { w: f64 },
    /// Lanczos-sinc to the fourth power, as Filament's cmgen:
    /// `σ_l = (sin(π l / w)/(π l / w))⁴` for `l < w`, else 0 (`σ_0 = 1`).
    Sinc4 { w: f64 },
}

impl Window {
    /// The factor for band `l`.
    pub fn factor(&self, l: usize) -> f64 {
        let l_f = l as f64;
        match *self {
            Window::None => 1.0,
            Window::BandScale(s) => s.get(l).copied().unwrap_or(0.0),
            _ if l == 0 => 1.0,
            Window::Hanning { w } if l_f < w => 0.5 * (1.0 + (PI * l_f / w).cos()),
            Window::Sinc4 { w } if l_f < w => {
                let x = PI * l_f / w;
                (x.sin() / x).powi(4)
            }
            _ => 0.0,
        }
    }

    /// Applies the window to radiance coefficients.
    pub fn apply(&self, c: &ShCoeffs) -> ShCoeffs {
        std::array::from_fn(|k| c[k] * self.factor(BAND[k]))
    }
}

/// Projects an environment's radiance: `L_lm = Σ L(ω) Y_lm(ω) dΩ` over its samples, in f64.
pub fn project(env: &Environment) -> ShCoeffs {
    let _t = crate::timings::phase("sh project");
    // Partial sums over chunks of samples (in parallel for large environments), added in order.
    let partial = env.par_map_parts(|part| {
        let mut c = [DVec3::ZERO; 9];
        for s in env.range(part) {
            let y = basis(s.dir);
            let w = s.radiance * s.solid_angle;
            for k in 0..9 {
                c[k] += w * y[k];
            }
        }
        c
    });
    let mut c = [DVec3::ZERO; 9];
    for p in partial {
        for k in 0..9 {
            c[k] += p[k];
        }
    }
    c
}

/// The lecture's nine coefficients (`c00, c11, c1-1, c10, c2-2, c2-1, c21, c22, c20`, l_A units)
/// of radiance coefficients `L` (conventions.md).
pub fn lecture_coefficients(l: &ShCoeffs) -> [DVec3; 9] {
    let k = basis_constants();
    let e = |i: usize| l[i] * (COSINE_OVER_PI[BAND[i]] * k[i]);
    // Our index order is (0,0),(1,-1),(1,0),(1,1),(2,-2),(2,-1),(2,0),(2,1),(2,2).
    [e(0), e(3), e(1), e(2), e(4), e(5), e(7), e(8), e(6)]
}

/// `E(n)/π` of the l ≤ 2 radiance coefficients at unit normal `n` (unclamped), f64.
pub fn irradiance_over_pi(l: &ShCoeffs, n: DVec3) -> DVec3 {
    let y = basis(n);
    (0..9)
        .map(|k| l[k] * (COSINE_OVER_PI[BAND[k]] * y[k]))
        .sum()
}

/// Filament cmgen's automatic window (`--sh-window auto`, its default): sinc⁴
/// ([`Window::Sinc4`]) with the largest cutoff at which every channel of the windowed SH9
/// irradiance stays non-negative over the sphere. The cutoff is found as cmgen does: per
/// channel, bisection from `[3, 13]` bands (13 = 4·3 + 1) for at most 16 steps or until the
/// bracket is under 0.1 band, keeping the lower (non-negative) end; the smallest over the
/// channels wins. The minimum over the sphere is [`min_irradiance_over_pi`] (a numerical
/// search, not cmgen's closed form).
pub fn cmgen_window(l: &ShCoeffs) -> Window {
    let mut cutoff = 13.0f64;
    for channel in 0..3 {
        let (mut lo, mut hi) = (3.0f64, cutoff);
        for _ in 0..16 {
            if lo + 0.1 >= hi {
                break;
            }
            let m = 0.5 * (lo + hi);
            if min_irradiance_over_pi(&Window::Sinc4 { w: m }.apply(l), channel) < 0.0 {
                hi = m;
            } else {
                lo = m;
            }
        }
        cutoff = cutoff.min(lo);
    }
    Window::Sinc4 { w: cutoff }
}

/// The minimum over unit normals of channel `channel` of [`irradiance_over_pi`]: the best of
/// 2000 Fibonacci-sphere normals, each of the 8 best refined by a compass search on the sphere
/// (steps halving from 0.05 rad to 1e-9 rad). The function is a quadratic polynomial on the
/// sphere, smooth, so this finds its minimum to ~1e-12 of its scale.
pub fn min_irradiance_over_pi(l: &ShCoeffs, channel: usize) -> f64 {
    let f = |n: DVec3| irradiance_over_pi(l, n)[channel];
    let mut starts: Vec<(f64, DVec3)> = fibonacci_sphere(2000)
        .into_iter()
        .map(|n| (f(n), n))
        .collect();
    starts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best = f64::INFINITY;
    for &(mut value, mut n) in starts.iter().take(8) {
        let mut step = 0.05;
        while step > 1e-9 {
            let (t, b) = n.any_orthonormal_pair();
            let mut moved = false;
            for d in [t, -t, b, -b] {
                let m = (n + d * step).normalize();
                let v = f(m);
                if v < value {
                    (value, n, moved) = (v, m, true);
                    break;
                }
            }
            if !moved {
                step *= 0.5;
            }
        }
        best = best.min(value);
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_minimum_over_the_sphere_of_a_linear_irradiance_is_its_closed_form() {
        // Bands 0 and 1 only: E/π = c + b·n, whose minimum over unit n is c − |b| (at −b/|b|).
        // c and b come from evaluations (c = (f(n) + f(−n))/2, b_i = (f(e_i) − f(−e_i))/2), so
        // this checks the search, not the SH formulas; the minimum's direction is between the
        // 2000 starting normals, so only the refinement reaches 1e-10.
        let mut l: ShCoeffs = [DVec3::ZERO; 9];
        l[0] = DVec3::new(2.0, 1.0, 3.0);
        l[1] = DVec3::new(0.7, -0.2, 1.1);
        l[2] = DVec3::new(-0.4, 0.9, 0.3);
        l[3] = DVec3::new(0.25, 0.5, -1.3);
        for channel in 0..3 {
            let f = |n: DVec3| irradiance_over_pi(&l, n)[channel];
            let c = 0.5 * (f(DVec3::X) + f(-DVec3::X));
            let b = DVec3::new(
                0.5 * (f(DVec3::X) - f(-DVec3::X)),
                0.5 * (f(DVec3::Y) - f(-DVec3::Y)),
                0.5 * (f(DVec3::Z) - f(-DVec3::Z)),
            );
            assert!((f(-b.normalize()) - (c - b.length())).abs() < 1e-12);
            let min = min_irradiance_over_pi(&l, channel);
            assert!(
                (min - (c - b.length())).abs() < 1e-10,
                "channel {channel}: {min} vs {}",
                c - b.length()
            );
        }
    }

    #[test]
    fn windows_follow_their_formulas_and_vanish_from_band_w_on() {
        let hanning = Window::Hanning { w: 2.0 };
        let sinc4 = Window::Sinc4 { w: 2.0 };
        assert_eq!((hanning.factor(0), sinc4.factor(0)), (1.0, 1.0));
        assert!((hanning.factor(1) - 0.5).abs() < 1e-15); // (1 + cos(π/2))/2
        assert!((sinc4.factor(1) - (2.0 / PI).powi(4)).abs() < 1e-15); // (sin(π/2)/(π/2))⁴
        for l in [2, 3] {
            assert_eq!((hanning.factor(l), sinc4.factor(l)), (0.0, 0.0), "band {l}");
        }
        assert_eq!(
            Window::Hanning { w: 2.5 }.factor(2),
            0.5 * (1.0 + (PI * 0.8).cos())
        );
    }

    #[test]
    fn exact_constants_match_conventions() {
        let (c1, c2, c4, c5) = (0.429043, 0.511664, 0.886227, 0.247708);
        let k = basis_constants();
        let lec = [
            (k[0], c4 / PI),
            (k[1] * 2.0 / 3.0, 2.0 * c2 / PI),
            (k[4] / 4.0, 2.0 * c1 / PI),
            (k[8] / 4.0, c1 / PI),
            (k[6] / 4.0, c5 / PI),
        ];
        for (ours, theirs) in lec {
            assert!((ours / theirs - 1.0).abs() < 2e-6, "{ours} vs {theirs}");
        }
        // Spot values of the table.
        assert!((k[0] - 0.282095).abs() < 1e-6 && (k[1] - 0.488603).abs() < 1e-6);
        assert!((k[4] - 1.092548).abs() < 1e-6 && (k[6] - 0.315392).abs() < 1e-6);
    }

    #[test]
    fn windows() {
        assert_eq!(Window::None.factor(2), 1.0);
        assert_eq!(Window::BandScale([1.0, 0.9604, 0.8498]).factor(1), 0.9604);
        assert!((Window::Hanning { w: 3.0 }.factor(1) - 0.75).abs() < 1e-12);
        assert_eq!(Window::Sinc4 { w: 3.0 }.factor(0), 1.0);
        assert_eq!(Window::Sinc4 { w: 2.0 }.factor(2), 0.0);
    }
}
