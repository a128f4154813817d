//! Image metrics against hand-computed values.

use ambit::color::srgb_to_linear;
use ambit::compare::{
    compare, compare_linear, diff_heatmap, heatmap_color, write_failure_images, CompareError,
    LinearTolerance, Tolerance,
};
use ambit::frame::Frame;
use glam::Vec4;

const W: u32 = 16;
const H: u32 = 8;

/// Linear value whose 8-bit sRGB code is exactly `code`.
fn code(code: u8) -> f32 {
    srgb_to_linear(code as f32 / 255.0)
}

fn grey_frame() -> Frame {
    let c = code(100);
    Frame::filled(W, H, Vec4::new(c, c, c, 1.0))
}

#[test]
fn identical_frames_have_zero_error_and_infinite_psnr() {
    let f = grey_frame();
    let r = compare(&f, &f, &Tolerance::default(), None).unwrap();
    assert_eq!(r.max_abs_error, [0.0; 3]);
    assert_eq!(r.rmse, [0.0; 3]);
    assert_eq!(r.linear_max_abs_error, [0.0; 3]);
    assert_eq!(r.psnr_db, f64::INFINITY);
    assert_eq!((r.pixels_over, r.fraction_over), (0, 0.0));
    assert_eq!(r.interior_pixels, (W * H) as u64);
    assert!(r.passed);
    // Infinite PSNR is written as null.
    let json = serde_json::to_value(&r).unwrap();
    assert!(json["psnr_db"].is_null());
}

#[test]
fn one_pixel_three_codes_off_matches_the_closed_forms() {
    let expected = grey_frame();
    let mut actual = expected.clone();
    let (x, y) = (5, 3);
    actual.pixels[(y * W + x) as usize].x = code(103);
    let r = compare(&actual, &expected, &Tolerance::default(), None).unwrap();
    assert_eq!(r.pixels_over, 1);
    assert_eq!(r.fraction_over, 1.0 / (W * H) as f64);
    assert!((r.max_abs_error[0] - 3.0 / 255.0).abs() < 1e-12);
    assert_eq!((r.max_abs_error[1], r.max_abs_error[2]), (0.0, 0.0));
    let n = (W * H) as f64;
    let d = 3.0 / 255.0;
    assert!((r.rmse[0] - (d * d / n).sqrt()).abs() < 1e-12);
    let mse = d * d / (3.0 * n);
    assert!(
        (r.psnr_db - 10.0 * (1.0 / mse).log10()).abs() < 1e-9,
        "{}",
        r.psnr_db
    );
    let lin = (code(103) - code(100)) as f64;
    assert!((r.linear_max_abs_error[0] - lin).abs() < 1e-7);
    let worst = r.worst.unwrap();
    assert_eq!((worst.x, worst.y), (x, y));
    assert_eq!(worst.actual[0], code(103));
    assert!(!r.passed, "an interior pixel over 2/255 fails");
}

#[test]
fn two_codes_off_is_within_tolerance() {
    let expected = grey_frame();
    let mut actual = expected.clone();
    actual.pixels[0].z = code(102);
    let r = compare(&actual, &expected, &Tolerance::default(), None).unwrap();
    assert_eq!(r.pixels_over, 0);
    assert!(r.passed);
}

#[test]
fn a_nan_pixel_is_counted_and_fails() {
    let expected = grey_frame();
    let mut actual = expected.clone();
    actual.pixels[9].y = f32::NAN;
    let r = compare(&actual, &expected, &Tolerance::default(), None).unwrap();
    assert_eq!((r.nonfinite_actual, r.nonfinite_expected), (1, 0));
    assert!(
        r.to_string()
            .contains("non-finite pixels:         1 actual, 0 expected"),
        "{r}"
    );
    assert_eq!(r.pixels_over, 1);
    assert!(!r.passed);
    let worst = r.worst.unwrap();
    assert_eq!((worst.x, worst.y), (9, 0));
    // Linear metrics skip the non-finite pixel instead of becoming NaN.
    assert_eq!(r.linear_max_abs_error, [0.0; 3]);
    // Also when the NaN sits under the ignore mask.
    let mut mask = vec![false; (W * H) as usize];
    mask[9] = true;
    let r = compare(&actual, &expected, &Tolerance::default(), Some(&mask)).unwrap();
    assert!(!r.passed);
}

#[test]
fn ignored_pixels_leave_the_interior_counts() {
    let expected = grey_frame();
    let mut actual = expected.clone();
    let index = (2 * W + 7) as usize;
    actual.pixels[index] = Vec4::new(1.0, 0.0, 0.0, 1.0);
    let mut mask = vec![false; (W * H) as usize];
    mask[index] = true;
    let r = compare(&actual, &expected, &Tolerance::default(), Some(&mask)).unwrap();
    assert_eq!((r.pixels_over, r.max_abs_error), (0, [0.0; 3]));
    assert_eq!(r.psnr_db, f64::INFINITY);
    assert_eq!((r.ignored_pixels, r.ignored_over), (1, 1));
    assert_eq!(r.interior_pixels, (W * H) as u64 - 1);
    assert!(r.passed, "edge pixels are unconstrained by default");
    let strict = Tolerance {
        max_ignored_fraction_over: 0.0,
        ..Tolerance::default()
    };
    assert!(
        !compare(&actual, &expected, &strict, Some(&mask))
            .unwrap()
            .passed
    );
}

#[test]
fn mismatched_sizes_and_masks_are_errors() {
    let a = grey_frame();
    let b = Frame::filled(W, H + 1, Vec4::ONE);
    assert!(matches!(
        compare(&a, &b, &Tolerance::default(), None),
        Err(CompareError::SizeMismatch { .. })
    ));
    assert!(matches!(
        compare(&a, &a, &Tolerance::default(), Some(&[false; 3])),
        Err(CompareError::MaskSize { len: 3, .. })
    ));
}

#[test]
fn report_serializes_with_the_documented_keys() {
    let f = grey_frame();
    let json = serde_json::to_value(compare(&f, &f, &Tolerance::default(), None).unwrap()).unwrap();
    for key in [
        "width",
        "height",
        "max_abs_error",
        "rmse",
        "psnr_db",
        "linear_max_abs_error",
        "pixels_over",
        "fraction_over",
        "nonfinite_actual",
        "nonfinite_expected",
        "worst",
        "ignored_pixels",
        "ignored_over",
        "passed",
    ] {
        assert!(json.get(key).is_some(), "missing key {key}");
    }
    for key in ["x", "y", "actual", "expected"] {
        assert!(json["worst"].get(key).is_some(), "missing worst.{key}");
    }
}

#[test]
fn heatmap_colours_known_errors() {
    let expected = grey_frame();
    let mut actual = expected.clone();
    actual.pixels[1].x = code(104); // 4 codes → green
    actual.pixels[2].y = code(101); // 1 code → half-way to blue
    actual.pixels[3].z = code(150); // ≥ 8 codes → red
    actual.pixels[4].x = f32::INFINITY; // non-finite → magenta
    let img = diff_heatmap(&actual, &expected);
    assert_eq!(img.get_pixel(0, 0).0, [0, 0, 0]);
    assert_eq!(img.get_pixel(1, 0).0, [0, 255, 0]);
    assert_eq!(img.get_pixel(2, 0).0, [0, 0, 128]);
    assert_eq!(img.get_pixel(3, 0).0, [255, 0, 0]);
    assert_eq!(img.get_pixel(4, 0).0, [255, 0, 255]);
    assert_eq!(heatmap_color(5.0), [128, 255, 0]);
}

#[test]
fn heatmap_puts_each_error_at_its_own_pixel_and_marks_missing_ones() {
    let expected = grey_frame();
    let mut actual = expected.clone();
    let (x, y) = (W - 2, H - 1);
    actual.pixels[(y * W + x) as usize].x = code(104); // 4 codes → green, last row only
    let img = diff_heatmap(&actual, &expected);
    for j in 0..H {
        for i in 0..W {
            let want = if (i, j) == (x, y) {
                [0, 255, 0]
            } else {
                [0, 0, 0]
            };
            assert_eq!(img.get_pixel(i, j).0, want, "pixel ({i}, {j})");
        }
    }
    // A frame one column narrower: the missing column is magenta in every row (not the next
    // row's first pixel), the rest compares.
    let narrow = Frame::filled(W - 1, H, expected.pixels[0]);
    let img = diff_heatmap(&narrow, &expected);
    assert_eq!((img.width(), img.height()), (W, H));
    for j in 0..H {
        assert_eq!(img.get_pixel(W - 1, j).0, [255, 0, 255], "row {j}");
        assert_eq!(img.get_pixel(W - 2, j).0, [0, 0, 0], "row {j}");
    }
}

#[test]
fn failure_images_are_written_side_by_side() {
    let dir = ambit::testdata::Scratch::new("compare");
    let expected = grey_frame();
    let mut actual = expected.clone();
    actual.pixels[0].x = 1.0;
    write_failure_images(&dir, "case", &actual, &expected).unwrap();
    for suffix in ["actual", "expected", "diff"] {
        let path = dir.join(format!("case.{suffix}.png"));
        assert!(path.is_file(), "{}", path.display());
    }
    let diff = image::open(dir.join("case.diff.png")).unwrap().to_rgb8();
    assert_eq!(diff.get_pixel(0, 0).0, [255, 0, 0]);
}

/// A frame of linear values `v` (RGB), alpha 1.
fn flat(v: [f32; 3]) -> Frame {
    Frame::filled(W, H, Vec4::new(v[0], v[1], v[2], 1.0))
}

#[test]
fn linear_policy_measures_relative_error_above_the_floor_and_absolute_below() {
    let policy = LinearTolerance::default();
    assert_eq!((policy.relative, policy.floor), (5e-3, 0.1));
    let expected = flat([0.5, 0.2, 0.01]);
    let r = compare_linear(&expected, &expected, &policy, None).unwrap();
    assert_eq!((r.max_relative_error, r.pixels_over), (0.0, 0));
    assert_eq!(r.interior_pixels, (W * H) as u64);
    assert!(r.passed);
    // One pixel's red 0.4 % high: 4e-3, within; 1 % high: over, and named as the worst.
    for (scale, over) in [(1.004f32, false), (1.01, true)] {
        let mut actual = expected.clone();
        actual.pixels[(3 * W + 5) as usize].x *= scale;
        let r = compare_linear(&actual, &expected, &policy, None).unwrap();
        let want = f64::from(0.5 * scale - 0.5) / 0.5;
        assert!((r.max_relative_error - want).abs() < 1e-6, "{r}");
        assert_eq!((r.pixels_over, r.passed), (u64::from(over), !over), "{r}");
        let w = r.worst.unwrap();
        assert_eq!((w.x, w.y, w.expected[0]), (5, 3, 0.5));
    }
    // Below the floor the error is taken against 0.1: blue 0.01 + 4e-4 is 4e-3 (within),
    // + 6e-4 is 6e-3 (over), although both are 4-6 % of the value.
    for (delta, over) in [(4e-4f32, false), (6e-4, true)] {
        let actual = flat([0.5, 0.2, 0.01 + delta]);
        let r = compare_linear(&actual, &expected, &policy, None).unwrap();
        assert!(
            (r.max_relative_error - f64::from(delta) / 0.1).abs() < 1e-6,
            "{r}"
        );
        assert_eq!(r.pixels_over, if over { (W * H) as u64 } else { 0 });
        assert_eq!(r.passed, !over);
    }
}

#[test]
fn linear_policy_sees_hdr_errors_the_8_bit_policy_cannot() {
    // Both clamp to white in the PNG, so the 8-bit comparison is exact; 2.0 vs 2.02 is 1 % off.
    let expected = flat([2.0, 1.5, 3.0]);
    let actual = flat([2.02, 1.5, 3.0]);
    let eight = compare(&actual, &expected, &Tolerance::default(), None).unwrap();
    assert!(eight.passed && eight.max_abs_error == [0.0; 3]);
    let r = compare_linear(&actual, &expected, &LinearTolerance::default(), None).unwrap();
    assert!(!r.passed);
    assert!((r.max_relative_error - 0.01).abs() < 1e-6, "{r}");
    assert!(r.to_string().starts_with("FAILED (linear)"), "{r}");
}

#[test]
fn linear_policy_ignores_masked_pixels_but_never_a_non_finite_one() {
    let expected = flat([0.5, 0.5, 0.5]);
    let mut actual = expected.clone();
    actual.pixels[7].y = 0.9;
    let mut mask = vec![false; (W * H) as usize];
    mask[7] = true;
    let policy = LinearTolerance::default();
    let r = compare_linear(&actual, &expected, &policy, Some(&mask)).unwrap();
    assert!(r.passed && r.max_relative_error == 0.0, "{r}");
    assert_eq!(r.interior_pixels, (W * H) as u64 - 1);
    actual.pixels[7].y = f32::NAN;
    let r = compare_linear(&actual, &expected, &policy, Some(&mask)).unwrap();
    assert!(!r.passed, "NaN in an ignored pixel still fails");
    let r = compare_linear(&actual, &expected, &policy, None).unwrap();
    assert_eq!(r.pixels_over, 1);
    assert_eq!((r.worst.unwrap().x, r.worst.unwrap().y), (7, 0));
    assert!(matches!(
        compare_linear(&Frame::filled(2, 2, Vec4::ONE), &expected, &policy, None),
        Err(CompareError::SizeMismatch { .. })
    ));
    assert!(matches!(
        compare_linear(&expected, &expected, &policy, Some(&[false; 3])),
        Err(CompareError::MaskSize { len: 3, .. })
    ));
}

#[test]
fn the_worst_pixel_is_the_first_of_equals_in_row_major_order() {
    let expected = grey_frame();
    let linear = LinearTolerance::default();
    // No error anywhere: every pixel ties at 0, so the worst is (0, 0).
    let r = compare(&expected, &expected, &Tolerance::default(), None).unwrap();
    assert_eq!((r.worst.unwrap().x, r.worst.unwrap().y), (0, 0));
    let r = compare_linear(&expected, &expected, &linear, None).unwrap();
    assert_eq!((r.worst.unwrap().x, r.worst.unwrap().y), (0, 0));
    // The same three-code error at (9, 2) and (4, 5): the first in row-major order, (9, 2);
    // likewise for two NaN pixels.
    for value in [code(103), f32::NAN] {
        let mut actual = expected.clone();
        for (x, y) in [(9, 2), (4, 5)] {
            actual.pixels[(y * W + x) as usize].y = value;
        }
        let r = compare(&actual, &expected, &Tolerance::default(), None).unwrap();
        assert_eq!((r.worst.unwrap().x, r.worst.unwrap().y), (9, 2), "{value}");
        let r = compare_linear(&actual, &expected, &linear, None).unwrap();
        assert_eq!((r.worst.unwrap().x, r.worst.unwrap().y), (9, 2), "{value}");
    }
}

#[test]
fn the_text_report_gives_errors_in_codes() {
    let expected = grey_frame();
    let mut actual = expected.clone();
    actual.pixels[0].y = code(103);
    let text = compare(&actual, &expected, &Tolerance::default(), None)
        .unwrap()
        .to_string();
    assert!(text.starts_with("FAILED: 16x8 pixels"), "{text}");
    assert!(
        text.contains("max abs error (codes/255): [0.00, 3.00, 0.00]"),
        "{text}"
    );
    assert!(
        text.contains("pixels over tolerance:     1 of 128"),
        "{text}"
    );
    assert!(text.contains("worst pixel (0, 0)"), "{text}");
}
