//! Giving freed heap memory back to the system.
//!
//! **The allocator.** bwim's binaries (`bwim` and the stage processes, `src/main.rs` and
//! `src/bin/`) allocate through mimalloc (`#[global_allocator]`, the `mimalloc` crate): its
//! per-thread heaps take no lock, where glibc's one arena made identify's threads contend
//! (session 29, `bwim bench --mode processes` alternated with the glibc build: 332–335×
//! against 179–188× real time, identify 28 against 49–50 CPU s), and its memory stays flat
//! over the 24 h no-kill soak (identify's private memory +1.3 %, the largest `rss_growth_pct`
//! 2.9 %) once identify's worker threads live as long as the stage
//! ([`crate::in_order::InOrder::with_pool`]; started anew for every backlog they left their
//! thread heaps behind: +6.4 %). It holds more (identify ≈ 70 MB private against glibc's
//! ≈ 26 MB). Its options come from `MIMALLOC_*` environment variables (mimalloc's own
//! documentation). What follows is glibc's, which the library crates' other users (tests,
//! examples, a host program) and the C code inside bwim's binaries (SQLite) still use.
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
//! one arena: each new thread may get an arena of its own, whose freed memory other threads
//! do not reuse. The 24 h soak without kills (session 14): identify's resident memory
//! +12.9 % with two threads against +0.02 % with one; with one arena for both (then by
//! `MALLOC_ARENA_MAX=1`), +0.78 %, and the soak no slower (11.2 min against 11.7). The
//! price, once identify's threads both fit all the time (session 28, [`crate::in_order`]):
//! they contend for the arena's lock, identify 34–49 CPU s in `bwim bench --mode processes`
//! against 25–27 with `MALLOC_ARENA_MAX=2`; but with two arenas the no-kill soak read
//! identify's private memory +15 % (against −5.6 %), and +19.6 % still with the workers kept
//! for the stage's life (session 29): fragmentation, not the threads' turnover. Hence
//! mimalloc in the binaries.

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
