//! Shared harness of the GPU tests: a device with validation required, and the check that
//! the validation layer reported nothing, leaks at device destruction included.
#![allow(dead_code)]

use ambit::vk::{Gpu, GpuOptions, ValidationMode};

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
