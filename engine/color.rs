//! sRGB colour conversions (IEC 61966-2-1), shared by the frame output ([`crate::frame`]), the
//! image comparison and the environment loaders ([`crate::lighting::io`]): the transfer
//! function both ways, 8-bit quantization, and exact table-driven 8-bit encoding and decoding.
#![forbid(unsafe_code)]

/// The sRGB transfer function (IEC 61966-2-1) of a linear value clamped to [0, 1].
pub fn linear_to_srgb(v: f32) -> f32 {
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// The inverse of [`linear_to_srgb`].
pub fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.040_45 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// Quantizes an encoded value in [0, 1] to 8 bits, rounding to nearest.
pub fn quantize_u8(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}

/// The linear value of an 8-bit sRGB code (a table of [`srgb_to_linear`]).
pub fn srgb8_to_linear(code: u8) -> f32 {
    static TABLE: std::sync::OnceLock<[f32; 256]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| std::array::from_fn(|i| srgb_to_linear(i as f32 / 255.0)))[code as usize]
}

/// `quantize_u8(linear_to_srgb(v))`, exactly, without a `powf` per value: the encoding is
/// monotonic in `v`, so it is the number of code thresholds at or below `v`, where threshold
/// `k` is the smallest `f32` that encodes to `k` or more (found once by bisection over the
/// `f32` bit patterns, which are ordered like the non-negative values they encode).
pub fn encode_srgb8(v: f32) -> u8 {
    static THRESHOLDS: std::sync::OnceLock<[f32; 255]> = std::sync::OnceLock::new();
    let t = THRESHOLDS.get_or_init(|| {
        std::array::from_fn(|k| {
            let code = k as u8 + 1;
            let (mut lo, mut hi) = (0u32, 1.0f32.to_bits());
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if quantize_u8(linear_to_srgb(f32::from_bits(mid))) >= code {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            f32::from_bits(lo)
        })
    });
    if v.is_nan() {
        return 0;
    }
    t.partition_point(|&th| th <= v) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trips_and_hits_the_standard_breakpoints() {
        assert_eq!(quantize_u8(linear_to_srgb(0.0)), 0);
        assert_eq!(quantize_u8(linear_to_srgb(1.0)), 255);
        assert_eq!(quantize_u8(linear_to_srgb(2.0)), 255);
        // 18% grey encodes to 118 (0.4613 · 255 = 117.6).
        assert_eq!(quantize_u8(linear_to_srgb(0.18)), 118);
        for i in 0..=255u8 {
            let v = i as f32 / 255.0;
            assert_eq!(quantize_u8(linear_to_srgb(srgb_to_linear(v))), i);
        }
    }

    #[test]
    fn the_threshold_encoder_equals_the_transfer_function_everywhere() {
        // Every code boundary, its neighbouring floats, and a dense sweep with out-of-range
        // values: the table lookup must agree with clamp + sRGB + rounding bit for bit.
        let mut values = vec![-1.0, -0.0, 0.0, 1.0, 1.5, f32::INFINITY, f32::MIN_POSITIVE];
        for i in 0..=200_000u32 {
            values.push(i as f32 / 200_000.0);
        }
        for k in 1..=255u8 {
            // The first linear value that reaches code k, by the reference function.
            // Bounded: 10⁴ steps reach 1.0, so a transfer function that never reaches code k
            // fails here instead of looping forever.
            let mut v = 0.0f32;
            let mut steps = 0;
            while quantize_u8(linear_to_srgb(v)) < k {
                assert!(steps <= 10_001, "code {k} is not reached below 1.0");
                v = (v + 1e-4).min(1.0);
                steps += 1;
            }
            for b in -3i32..=3 {
                values.push(f32::from_bits((v.to_bits() as i32 + b) as u32));
            }
        }
        for v in values {
            assert_eq!(encode_srgb8(v), quantize_u8(linear_to_srgb(v)), "v = {v:e}");
        }
        assert_eq!(encode_srgb8(f32::NAN), 0);
    }

    #[test]
    fn srgb8_decoding_round_trips_every_code() {
        for c in 0..=255u8 {
            assert_eq!(encode_srgb8(srgb8_to_linear(c)), c);
        }
    }
}
