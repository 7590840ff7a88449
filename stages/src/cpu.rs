//! CPU time of the calling thread, for the per-stage CPU figures of the in-process pipeline
//! (a thread's own time: `getrusage(RUSAGE_THREAD)`, Linux).

/// The calling thread's CPU time so far: (user, system) seconds; zeros if the call fails.
pub fn this_thread() -> (f64, f64) {
    // SAFETY: a zeroed `rusage` is a valid value for `getrusage` to overwrite.
    let mut r: libc::rusage = unsafe { core::mem::zeroed() };
    // SAFETY: `r` is a valid, writable `rusage`; RUSAGE_THREAD is supported on Linux.
    let rc = unsafe { libc::getrusage(libc::RUSAGE_THREAD, &mut r) };
    if rc != 0 {
        return (0.0, 0.0);
    }
    let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    (tv(r.ru_utime), tv(r.ru_stime))
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_busy_thread_reads_its_own_time_only() {
        let busy = std::thread::spawn(|| {
            let t = std::time::Instant::now();
            let mut x = 0u64;
            while t.elapsed() < std::time::Duration::from_millis(200) {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
            }
            std::hint::black_box(x);
            super::this_thread()
        });
        let idle = std::thread::spawn(|| {
            std::thread::sleep(std::time::Duration::from_millis(200));
            super::this_thread()
        });
        let ((bu, bs), (iu, is)) =
            (busy.join().expect("busy thread"), idle.join().expect("idle thread"));
        // Spinning 0.2 s of wall time on a loaded machine still counts tens of milliseconds;
        // sleeping counts next to none.
        assert!(bu + bs > 0.02, "busy thread: {bu} + {bs} s");
        assert!(iu + is < 0.02, "idle thread: {iu} + {is} s");
    }
}
