//! The C allocator under a CPU Vulkan driver.
//!
//! llvmpipe (lavapipe's rasterizer) allocates each frame's bins and vertex data with `malloc`
//! and frees them when the frame is done. glibc gives the top of a heap back to the kernel as
//! soon as more than 128 KiB of it is free (`M_TRIM_THRESHOLD`). Every frame then faults its
//! memory back in, page by page, zeroed by the kernel. On the sphere grid, the main thread's
//! page faults were 16-22 % of all the process's samples in steady frames. In some minutes
//! they also made the frame 1.5× slower (README, "Fast frames", tenth stop).

/// The heap top glibc keeps before giving it back: above any frame's bins.
const TRIM_THRESHOLD: i32 = 1 << 30;
/// Blocks from this size up are mapped on their own, as glibc's own adaptive threshold
/// would reach at most (its 64-bit ceiling, `DEFAULT_MMAP_THRESHOLD_MAX`); setting the trim
/// threshold would otherwise freeze that threshold at its 128 KiB start.
const MMAP_THRESHOLD: i32 = 32 << 20;

/// Keeps memory that `free` releases inside the process for the next frame, instead of
/// giving it back to the kernel at once. The setting applies to the whole process: the
/// `ambit` command line calls this before the first frame of the commands that render frame
/// after frame (`bench`, `regress`, `bake`, `study`). An embedder that renders on lavapipe may
/// call it too; the cost is that the process's resident memory stays at its high-water mark
/// (a single sphere-grid `render` peaks 0.6-1.3 MiB higher with it, three runs).
///
/// Returns whether the allocator took the settings: `false` off glibc, where this does
/// nothing.
pub fn retain_freed_host_memory() -> bool {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: mallopt takes two plain integers, and these are two of its documented
        // parameters. It changes only glibc's own thresholds, under glibc's arena lock.
        unsafe {
            libc::mallopt(libc::M_TRIM_THRESHOLD, TRIM_THRESHOLD) == 1
                && libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD) == 1
        }
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        false
    }
}

#[cfg(all(test, target_os = "linux", target_env = "gnu"))]
mod tests {
    use super::*;

    const NAME: &str = "vk::host_allocator::tests::freed_frame_memory_stays_in_the_heap";
    /// A frame's worth of llvmpipe-sized blocks: 128 of 64 KiB.
    const BLOCKS: usize = 128;
    const BLOCK: usize = 64 << 10;

    fn info() -> libc::mallinfo2 {
        // SAFETY: mallinfo2 only reads glibc's statistics into the returned struct.
        unsafe { libc::mallinfo2() }
    }

    /// Allocates and frees a frame's blocks; returns how far the heap shrank when they were
    /// freed, in bytes.
    fn shrink_after_a_frame() -> usize {
        let blocks: Vec<Vec<u8>> = (0..BLOCKS)
            .map(|k| std::hint::black_box(vec![k as u8; BLOCK]))
            .collect();
        let during = info();
        assert!(
            during.hblkhd < BLOCK,
            "small blocks were mapped on their own"
        );
        drop(blocks);
        during.arena.saturating_sub(info().arena)
    }

    /// By default glibc gives a frame's freed blocks back to the kernel (the heap shrinks by
    /// most of their 8 MiB); with the settings the heap keeps them. The settings are
    /// process-wide and other tests' allocations would blur the statistics, so the test runs
    /// itself alone in a child process.
    #[test]
    fn freed_frame_memory_stays_in_the_heap() {
        if std::env::var_os("AMBIT_HOST_ALLOCATOR_CHILD").is_none() {
            let out = std::process::Command::new(std::env::current_exe().unwrap())
                .args(["--exact", NAME, "--test-threads", "1", "--nocapture"])
                .env("AMBIT_HOST_ALLOCATOR_CHILD", "1")
                .output()
                .unwrap();
            let stdout = String::from_utf8_lossy(&out.stdout);
            assert!(
                out.status.success() && stdout.contains("1 passed"),
                "child: {stdout}\n{}",
                String::from_utf8_lossy(&out.stderr)
            );
            return;
        }
        let default = shrink_after_a_frame();
        assert!(
            default >= BLOCKS * BLOCK / 2,
            "by default the heap shrank {default} B"
        );
        assert!(retain_freed_host_memory());
        let retained = shrink_after_a_frame();
        assert_eq!(
            retained, 0,
            "with the settings the heap shrank {retained} B"
        );
        assert!(
            info().fordblks >= BLOCKS * BLOCK,
            "the blocks are not free in the heap"
        );
    }
}
