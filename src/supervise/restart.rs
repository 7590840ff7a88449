//! Restarting a crashed stage: the policy and each child's back-off.
//!
//! A restartable child that ends with anything but exit 0 (SIGKILL, a panic's exit 101, an
//! abort) while the run goes on is started again after a delay: [`Restart::first_delay`]
//! (default 0.2 s, so within 1 s of the crash), doubled at each crash that follows within
//! [`Restart::healthy_after`] of the last start, up to [`Restart::max_delay`]. After
//! [`Restart::max_consecutive`] such crashes in a row the supervisor gives up and the run
//! fails: a stage that dies at once every time (a bad site file) is not restarted for ever.
//! What a restarted stage needs to take over (resume ids, dead-node clean-up) is its owner's
//! business: the supervisor calls a hook that turns the child's spec into the restart's.

use std::time::{Duration, Instant};

/// The restart policy of a supervisor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Restart {
    /// Delay before the first restart after a healthy run.
    pub first_delay: Duration,
    /// Longest delay (the doubling stops here).
    pub max_delay: Duration,
    /// A child that ran this long since its last start counts as healthy: its next crash
    /// starts the back-off again at `first_delay`.
    pub healthy_after: Duration,
    /// Crashes in a row (each within `healthy_after` of its start) before giving up.
    pub max_consecutive: u32,
}

impl Default for Restart {
    fn default() -> Self {
        Restart {
            first_delay: Duration::from_millis(200),
            max_delay: Duration::from_secs(5),
            healthy_after: Duration::from_secs(30),
            max_consecutive: 8,
        }
    }
}

/// The restart state of one child.
#[derive(Debug, Clone, Default)]
pub struct BackOff {
    /// Crashes in a row (reset by a healthy run).
    pub consecutive: u32,
    /// Restarts so far.
    pub restarts: u32,
    /// When the pending restart is due.
    pub due: Option<Instant>,
}

impl BackOff {
    /// Notes a crash of a child started at `started` and ended at `ended`; returns the delay
    /// before its restart, or `None` if the policy gives up.
    pub fn crashed(
        &mut self,
        policy: &Restart,
        started: Instant,
        ended: Instant,
    ) -> Option<Duration> {
        if ended.duration_since(started) >= policy.healthy_after {
            self.consecutive = 0;
        }
        if self.consecutive >= policy.max_consecutive {
            return None;
        }
        let factor = 1u32 << self.consecutive.min(16);
        let delay = policy.first_delay.saturating_mul(factor).min(policy.max_delay);
        self.consecutive += 1;
        self.due = Some(ended + delay);
        Some(delay)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn delays_double_up_to_the_cap_and_reset_after_a_healthy_run() {
        let p = Restart {
            first_delay: Duration::from_millis(100),
            max_delay: Duration::from_millis(350),
            healthy_after: Duration::from_secs(10),
            max_consecutive: 5,
        };
        let t0 = Instant::now();
        let mut b = BackOff::default();
        let quick = |b: &mut BackOff| b.crashed(&p, t0, t0 + Duration::from_secs(1));
        let ms: Vec<u128> = (0..5).map(|_| quick(&mut b).unwrap().as_millis()).collect();
        assert_eq!(ms, [100, 200, 350, 350, 350]);
        assert_eq!(quick(&mut b), None, "the sixth crash in a row gives up");
        // A child that ran longer than healthy_after starts the back-off again.
        let healthy = b.crashed(&p, t0, t0 + Duration::from_secs(11));
        assert_eq!(healthy, Some(Duration::from_millis(100)));
        assert_eq!(b.due, Some(t0 + Duration::from_secs(11) + Duration::from_millis(100)));
    }
}
