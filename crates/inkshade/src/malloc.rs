//! Keeps freed heap memory in the process between frames.
//!
//! A software GPU (lavapipe, llvmpipe) allocates and frees its vertex, setup and bin buffers
//! for every draw. glibc hands freed memory at the top of a heap back to the kernel (trimming)
//! and serves large blocks with `mmap`, so every frame page-faults the same memory in again:
//! `perf` put 18% of a steady bunny frame (256x256, lavapipe) in the kernel's page-fault path,
//! and `strace` showed one `madvise` per frame. Raising the trim and mmap thresholds keeps that
//! memory mapped; the process's peak memory does not grow, only its release is deferred.

/// Raises glibc's trim and mmap thresholds (no-op elsewhere). Call once, first thing in `main`.
pub fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only changes allocator parameters; it is called before any other thread
    // exists, and a rejected value leaves the defaults (its result only says which).
    unsafe {
        libc::mallopt(libc::M_TRIM_THRESHOLD, 1 << 30);
        // 32 MiB is glibc's largest mmap threshold on 64-bit targets.
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
    }
}
