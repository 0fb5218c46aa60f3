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

/// Hands the heap's free pages back to the system (no-op elsewhere): called once after a
/// model is prepared and once after it is uploaded.
///
/// With the thresholds raised by [`keep_freed_memory`], the temporaries of preparation
/// (adjacency buckets, welding records, normal classes) stay mapped after they are freed, and
/// the upload and the first frame then add their own memory on top: the process's peak would
/// be the sum of both phases instead of the larger one. `malloc_trim` releases the free pages
/// of every arena once; frames after it still keep their memory mapped.
pub fn release_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: malloc_trim only returns free pages to the kernel; live allocations are
    // untouched, and it is safe to call from any thread at any time.
    unsafe {
        libc::malloc_trim(0);
    }
}
