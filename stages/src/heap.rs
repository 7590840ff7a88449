//! Giving freed heap memory back to the system.
//!
//! A stage's working set follows its backlog: the weigh stage holds the low-passed window of
//! every event waiting for its axles, identify fits large matrices per event. glibc's
//! allocator keeps what was freed for reuse, and fragmentation keeps most of it from ever
//! being returned, so a process's resident memory stays near the peak of its worst backlog
//! (the 24 h soak: weigh 44 → 139 MB). [`HeapTrim::after_input`], called after each input,
//! runs glibc's `malloc_trim(0)` at most once per interval, returning free pages to the
//! system (a walk of the heap's free lists). Elsewhere than glibc it does nothing.
//!
//! [`one_arena`], called once as a stage process starts, makes glibc serve every thread from
//! one arena: identify fits two events at once on scoped threads (`identify.stage_threads`),
//! and each new thread may get an arena of its own, whose freed memory the next batch's thread
//! does not reuse. The 24 h soak without kills (session 14): identify's resident memory
//! +12.9 % with two threads against +0.02 % with one; with one arena for both (then by
//! `MALLOC_ARENA_MAX=1`), +0.78 %, and the soak no slower (11.2 min against 11.7). The
//! price, since identify's threads both fit all the time (session 28, [`crate::in_order`]):
//! they contend for the arena's lock, identify 34–49 CPU s in `bwim bench --mode processes`
//! against 25–27 with `MALLOC_ARENA_MAX=2`; but with two arenas the no-kill soak read
//! identify's private memory +15 % (against −5.6 %), over the soak's 5 % target. So one
//! arena, and the environment's `MALLOC_ARENA_MAX=2` where throughput matters more.

use std::cell::Cell;
use std::time::{Duration, Instant};

/// Trim interval of the stages.
pub const TRIM_EVERY: Duration = Duration::from_secs(5);

/// Trims the heap at most once per interval.
#[derive(Debug)]
pub struct HeapTrim {
    every: Duration,
    last: Cell<Instant>,
}

impl HeapTrim {
    /// Trims at most once per `every`.
    pub fn new(every: Duration) -> Self {
        HeapTrim { every, last: Cell::new(Instant::now()) }
    }

    /// Call after each input: trims if the interval has passed.
    pub fn after_input(&self) {
        if self.last.get().elapsed() >= self.every {
            self.last.set(Instant::now());
            trim();
        }
    }
}

impl Default for HeapTrim {
    fn default() -> Self {
        Self::new(TRIM_EVERY)
    }
}

/// Returns the free memory at the top of the heap and in free chunks to the system.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
pub fn trim() {
    // SAFETY: malloc_trim only walks and releases the allocator's free memory; it takes the
    // allocator's own locks and is safe to call at any time.
    unsafe {
        libc::malloc_trim(0);
    }
}

/// Elsewhere than glibc: nothing to do.
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
pub fn trim() {}

/// Makes every thread of the process allocate from glibc's main arena (`M_ARENA_MAX` 1).
/// Call before the process starts threads. A `MALLOC_ARENA_MAX` in the environment wins.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
pub fn one_arena() {
    if std::env::var_os("MALLOC_ARENA_MAX").is_some() {
        return;
    }
    // SAFETY: mallopt only sets an allocator parameter; M_ARENA_MAX bounds the arenas made
    // from now on (the main one exists), and it takes the allocator's own lock.
    unsafe {
        libc::mallopt(libc::M_ARENA_MAX, 1);
    }
}

/// Elsewhere than glibc: nothing to do.
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
pub fn one_arena() {}
