//! CPU time from `getrusage`: the calling thread's (`RUSAGE_THREAD`, Linux), for the per-stage
//! CPU figures of the in-process pipeline, and the conversion of any `rusage`.

/// (user, system) seconds of `r`.
pub fn rusage_seconds(r: &libc::rusage) -> (f64, f64) {
    let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    (tv(r.ru_utime), tv(r.ru_stime))
}

/// The calling thread's CPU time so far: (user, system) seconds; zeros if the call fails.
pub fn this_thread() -> (f64, f64) {
    // SAFETY: a zeroed `rusage` is a valid value for `getrusage` to overwrite.
    let mut r: libc::rusage = unsafe { core::mem::zeroed() };
    // SAFETY: `r` is a valid, writable `rusage`; RUSAGE_THREAD is supported on Linux.
    let rc = unsafe { libc::getrusage(libc::RUSAGE_THREAD, &mut r) };
    if rc == 0 { rusage_seconds(&r) } else { (0.0, 0.0) }
}

#[cfg(test)]
mod tests {
    use std::time::{Duration, Instant};

    fn total() -> f64 {
        let (user, system) = super::this_thread();
        user + system
    }

    #[test]
    fn a_thread_reads_its_own_time_only() {
        // A busy thread sees its own time grow (spinning until it has used 50 ms, within a
        // generous wall-clock limit for a loaded machine) ...
        let busy = std::thread::spawn(|| {
            let start = Instant::now();
            let mut x = 0u64;
            while total() < 0.05 && start.elapsed() < Duration::from_secs(20) {
                for _ in 0..10_000 {
                    x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
                }
            }
            std::hint::black_box(x);
            total()
        });
        let busy = busy.join().expect("busy thread");
        assert!(busy >= 0.05, "busy thread read {busy} s");
        // ... and a thread started after it sees none of that time (the process's would).
        let idle = std::thread::spawn(|| {
            std::thread::sleep(Duration::from_millis(50));
            total()
        });
        let idle = idle.join().expect("idle thread");
        assert!(idle < 0.02, "idle thread read {idle} s, after the busy one's {busy} s");
    }
}
