//! Shared test helpers: a watchdog, unique prefixes, clean-up of iceoryx2 files.
#![allow(dead_code)]

use std::sync::mpsc;
use std::time::Duration;

/// Runs `body` on its own thread and fails the test if it does not finish within `secs`
/// (a hung iceoryx2 call must fail the test, not hang the suite). Panics of `body` propagate.
pub fn watchdog<F: FnOnce() + Send + 'static>(secs: u64, body: F) {
    let (tx, rx) = mpsc::channel();
    let handle = std::thread::spawn(move || {
        body();
        let _ = tx.send(());
    });
    match rx.recv_timeout(Duration::from_secs(secs)) {
        Ok(()) => handle.join().expect("test body"),
        Err(mpsc::RecvTimeoutError::Disconnected) => {
            if let Err(panic) = handle.join() {
                std::panic::resume_unwind(panic);
            }
        }
        Err(mpsc::RecvTimeoutError::Timeout) => {
            panic!("watchdog: test still running after {secs} s")
        }
    }
}

/// A prefix unique to this process and `tag` (short: iceoryx2 file names are limited).
pub fn unique_prefix(tag: &str) -> String {
    format!("bwt{}{tag}_", std::process::id())
}
