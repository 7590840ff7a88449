//! Noticing a silent upstream: a stage whose main input stays quiet for
//! `StageSettings::silence_warn` logs a warning once (the upstream stage is silent or gone),
//! and a note when samples come again. On a quiet road **event** may be silent for hours
//! (no vehicle), so the message names both causes; on **raw** silence is always a fault.
//!
//! Use: call [`Silence::heard`] in the input's sample handler and [`Silence::missed`] from its
//! deadline (`OnSample::with_deadline`).

use std::cell::Cell;
use std::time::Duration;

use bwim_bus::Flow;

use crate::{log_info, log_warn};

/// After a restart past the end of its input, how long a stage waits for what the service's
/// history still holds before it takes the input as ended (identify, weigh).
pub const ENDED_INPUT_QUIET: Duration = Duration::from_secs(1);

/// The silence watch of one input.
#[derive(Debug)]
pub struct Silence {
    what: &'static str,
    after: Duration,
    warned: Cell<bool>,
    /// Silences noticed so far.
    count: Cell<u64>,
}

impl Silence {
    /// A watch of input `what` (e.g. "raw samples"), warning after `after` of silence.
    pub fn new(what: &'static str, after: Duration) -> Self {
        Silence { what, after, warned: Cell::new(false), count: Cell::new(0) }
    }

    /// A sample arrived.
    pub fn heard(&self) {
        if self.warned.replace(false) {
            log_info!("{} again after a silence", self.what);
        }
    }

    /// The input's deadline passed (called again while it stays silent: warns once).
    pub fn missed(&self) -> Flow {
        if !self.warned.replace(true) {
            self.count.set(self.count.get() + 1);
            log_warn!(
                "no {} for {:.0} s: the upstream stage is silent or gone",
                self.what,
                self.after.as_secs_f64()
            );
        }
        Flow::Continue
    }

    /// How often the input fell silent.
    pub fn silences(&self) -> u64 {
        self.count.get()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_warning_per_silence() {
        let s = Silence::new("raw samples", Duration::from_secs(10));
        assert_eq!(s.missed(), Flow::Continue);
        s.missed();
        assert_eq!(s.silences(), 1, "a long silence is one");
        s.heard();
        s.heard();
        s.missed();
        assert_eq!(s.silences(), 2);
    }
}
