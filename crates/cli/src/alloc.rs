//! The global allocator and its one tuning.
//!
//! mimalloc returns freed pages to the OS after 10 ms by default ("purging"). Training and
//! sampling free and re-allocate the same large activation buffers every step, so each step paid
//! the page faults of re-committing them: on the 2-core machine a 4-step training run spent
//! 10.9 s in the kernel against 17.1 s in user code; with purging off, 2.7 s (wall 33.5 s -> 22.7 s).
//! The price is that the resident set stays at its peak until the process exits.

#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// mimalloc's `mi_option_purge_delay` (the same index in its v2 and v3 headers).
const PURGE_DELAY: libmimalloc_sys::mi_option_t = 15;

/// Keeps freed memory mapped for reuse instead of returning it to the OS (`purge_delay = -1`),
/// unless `MIMALLOC_PURGE_DELAY` is set in the environment.
pub fn retain_freed_memory() {
    if std::env::var_os("MIMALLOC_PURGE_DELAY").is_none() {
        // SAFETY: setting an allocator option is thread-safe and valid at any time.
        unsafe { libmimalloc_sys::mi_option_set(PURGE_DELAY, -1) };
    }
}
