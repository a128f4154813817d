//! Shared harness of the tests: a device with validation required, the check that the
//! validation layer reported nothing (leaks at device destruction included), and closed forms
//! more than one binary checks against.
#![allow(dead_code)]

use ambit::lighting::image::cubemap::Cubemap;
use ambit::vk::{Gpu, GpuOptions, ValidationMode};
use glam::{DVec3, Vec3};

/// Options every GPU test uses: validation required, device from `AMBIT_DEVICE`.
pub fn options() -> GpuOptions {
    GpuOptions {
        validation: ValidationMode::Require,
        device_name: std::env::var("AMBIT_DEVICE").ok().filter(|s| !s.is_empty()),
    }
}

/// Runs `f` with a fresh validated GPU, destroys it, and fails on any validation error or
/// warning reported during the whole lifetime (including leaks at `vkDestroyDevice`).
pub fn with_gpu<T>(f: impl FnOnce(&Gpu) -> T) -> T {
    let gpu = Gpu::new(&options()).unwrap_or_else(|e| panic!("cannot open a validated GPU: {e}"));
    assert!(gpu.validation_enabled());
    let log = gpu.validation_log();
    let out = f(&gpu);
    drop(gpu);
    assert_eq!(
        (log.errors(), log.warnings()),
        (0, 0),
        "validation reported:\n{}",
        log.messages().join("\n")
    );
    out
}

/// The float-domain half of the reference policy ([`ambit::compare::compare_linear`] under the
/// default [`ambit::compare::LinearTolerance`]): the linear, unclamped values of every interior
/// pixel of `actual` (an rgba32f frame) within the documented relative error of the
/// reference's. Prints the measured maximum; panics naming `name` when over.
pub fn assert_linear_match(
    name: &str,
    actual: &ambit::frame::Frame,
    reference: &ambit::reference::ReferenceFrame,
) -> ambit::compare::LinearReport {
    let report = ambit::compare::compare_linear(
        actual,
        &reference.frame,
        &ambit::compare::LinearTolerance::default(),
        Some(&reference.edge_mask),
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"));
    eprintln!(
        "{name:28} linear: max relative error {:.2e}",
        report.max_relative_error
    );
    assert!(
        report.passed,
        "{name}: linear values over the policy:\n{report}"
    );
    report
}

/// Standard base64 (with padding) of `bytes`, for glTF data URIs.
pub fn base64(bytes: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(T[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// The environment a probe at `p` sees in a box `[-2, 2]³` whose only light is the `+X` wall of
/// radiance `e`: the wall a ray meets first is the axis of the smallest exit distance.
pub fn one_wall_environment(p: Vec3, e: f32, size: u32) -> Cubemap {
    let p = p.as_dvec3();
    Cubemap::from_fn(size, |d: DVec3| {
        let exit = |a: usize| {
            if d[a] == 0.0 {
                f64::INFINITY
            } else {
                (2.0 * d[a].signum() - p[a]) / d[a]
            }
        };
        let (tx, ty, tz) = (exit(0), exit(1), exit(2));
        if d.x > 0.0 && tx <= ty && tx <= tz {
            Vec3::splat(e)
        } else {
            Vec3::ZERO
        }
    })
}
