//! The memory allocator's settings for the `tactx` binary.
//!
//! glibc's malloc serves blocks above its mmap threshold with fresh `mmap`s, and hands
//! memory back to the system once enough is free at the top of a heap. A run that allocates
//! and frees the same large buffers over and over then takes every page anew from the
//! kernel, faulting each one in and zeroing it. `tactx generate` is such a run: every
//! trajectory holds its observations (a 602 kB image per Daimon frame) and builds its shard's
//! columns, then frees them all. On the paper preset that was 13.4 million page faults and a
//! minute of system time; with freed memory kept it is 28,500 faults and 22 s, and the run
//! took 3 min 53 s against 4 min 20 s back to back (docs/speed.md, the paper-scale generate).

/// Tells glibc's malloc to keep freed memory for reuse: blocks up to 32 MB (its largest mmap
/// threshold) come from the heap, and a heap is trimmed only past 2 GB free at its top. The
/// peak memory is the same (the freed blocks are reused, not added to); it is simply not
/// handed back between trajectories. Does nothing on other C libraries.
pub fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: `mallopt` only changes the allocator's parameters; it is called first thing in
    // `main`, before any other thread exists.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, i32::MAX);
    }
}
