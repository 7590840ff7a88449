//! The generic stage loop: block on a WaitSet until an input's listener fires, drain that
//! input's subscriber into a closure, repeat; call a deadline callback when an input stays
//! silent; exit on SIGINT/SIGTERM, on a stop flag, or when a closure says [`Flow::Stop`].
//!
//! Generic over the iceoryx2 service kind: `ipc::Service` between processes,
//! `local::Service` between threads of one process (tests), with the same code.
//!
//! # Termination
//! Once a process waits on a WaitSet, iceoryx2 catches SIGINT and SIGTERM (the default action
//! no longer kills the process); the WaitSet reports them once. The loop therefore wakes at
//! least every [`StageSettings::wake_interval`] (a timed wait, not polling) and exits when a
//! signal was seen, when [`request_termination`] was called (a process-wide flag that every
//! loop of the process checks, so one signal stops all loops of a multi-threaded process) or
//! when the settings' stop flag is set.

use core::fmt::Debug;
use core::time::Duration;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::{
    CallbackProgression, IceoryxSend, SynchronousMultiplexing, WaitSetBuilder, ZeroCopySend,
};
use iceoryx2::sample::Sample;
use iceoryx2::service::Service;
use iceoryx2::waitset::WaitSetRunResult;

use crate::channel::{BusSubscriber, Receive};
use crate::error::BusError;

static TERMINATE: AtomicBool = AtomicBool::new(false);

/// Asks every stage loop of this process to exit at its next wake.
pub fn request_termination() {
    TERMINATE.store(true, Ordering::SeqCst);
}

/// Whether a termination was requested (by a signal seen by any loop, or by
/// [`request_termination`]).
pub fn termination_requested() -> bool {
    TERMINATE.load(Ordering::SeqCst)
}

/// What a handler wants the loop to do next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Keep going.
    Continue,
    /// Leave the loop ([`StageExit::Stopped`]).
    Stop,
}

/// Why [`run_stage`] returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StageExit {
    /// SIGINT or SIGTERM, or [`request_termination`].
    Terminated,
    /// A handler returned [`Flow::Stop`] or the stop flag was set.
    Stopped,
}

/// Settings of [`run_stage`].
#[derive(Debug, Clone)]
pub struct StageSettings {
    /// Longest time between two checks of the termination and stop flags.
    pub wake_interval: Duration,
    /// Set it (from any thread) to make the loop return [`StageExit::Stopped`].
    pub stop: Option<Arc<AtomicBool>>,
    /// A stage warns when its main input stays silent this long (`None`: never). Applied
    /// by the stages, not by [`run_stage`].
    pub silence_warn: Option<Duration>,
    /// An artificial delay after each sample of the stage's main input (zero: none): makes
    /// a stage slower than its input, to test and measure back-pressure. Applied by the
    /// stages ([`StageSettings::pause_after_input`]), not by [`run_stage`].
    pub work_delay: Duration,
}

impl Default for StageSettings {
    fn default() -> Self {
        Self {
            wake_interval: Duration::from_millis(200),
            stop: None,
            silence_warn: None,
            work_delay: Duration::ZERO,
        }
    }
}

impl StageSettings {
    /// Sleeps for [`StageSettings::work_delay`] (a stage calls it after each main input).
    pub fn pause_after_input(&self) {
        if !self.work_delay.is_zero() {
            std::thread::sleep(self.work_delay);
        }
    }
}

/// One input of a stage loop.
pub trait Inlet<'a, S: Service> {
    /// The listener whose events wake the loop (borrowed from the subscriber, not the inlet).
    fn listener(&self) -> &'a Listener<S>;
    /// How long the input may stay silent before [`Inlet::missed_deadline`] is called.
    fn deadline(&self) -> Option<Duration>;
    /// Consumes pending notifications, then every available sample.
    fn drain(&mut self) -> Result<Flow, BusError>;
    /// Called when the input stayed silent for its deadline.
    fn missed_deadline(&mut self) -> Flow;
}

type DeadlineFn<'a> = Box<dyn FnMut() -> Flow + 'a>;

/// An [`Inlet`] that hands every sample of a [`BusSubscriber`] to a closure (by value, so the
/// closure may keep it, within the QoS's `subscriber_max_borrowed`).
pub struct OnSample<'a, S, P, H, F>
where
    S: Service,
    P: Debug + IceoryxSend + ?Sized + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    subscriber: &'a BusSubscriber<S, P, H>,
    handler: F,
    deadline: Option<(Duration, DeadlineFn<'a>)>,
}

/// An inlet for `subscriber` that calls `handler` with each sample.
pub fn on_sample<'a, S, P, H, F>(
    subscriber: &'a BusSubscriber<S, P, H>,
    handler: F,
) -> OnSample<'a, S, P, H, F>
where
    S: Service,
    P: Debug + IceoryxSend + ?Sized + 'static,
    H: Debug + ZeroCopySend + 'static,
    F: FnMut(Sample<S, P, H>) -> Flow,
{
    OnSample { subscriber, handler, deadline: None }
}

impl<'a, S, P, H, F> OnSample<'a, S, P, H, F>
where
    S: Service,
    P: Debug + IceoryxSend + ?Sized + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    /// Calls `on_missed` whenever no notification arrived for `deadline` (repeatedly while
    /// the input stays silent).
    pub fn with_deadline(
        mut self,
        deadline: Duration,
        on_missed: impl FnMut() -> Flow + 'a,
    ) -> Self {
        self.deadline = Some((deadline, Box::new(on_missed)));
        self
    }
}

impl<'a, S, P, H, F> Inlet<'a, S> for OnSample<'a, S, P, H, F>
where
    S: Service,
    P: Debug + IceoryxSend + ?Sized + 'static,
    H: Debug + ZeroCopySend + 'static,
    F: FnMut(Sample<S, P, H>) -> Flow,
    BusSubscriber<S, P, H>: Receive<S, P, H>,
{
    fn listener(&self) -> &'a Listener<S> {
        self.subscriber.listener()
    }

    fn deadline(&self) -> Option<Duration> {
        self.deadline.as_ref().map(|d| d.0)
    }

    fn drain(&mut self) -> Result<Flow, BusError> {
        // Notifications first, then data: a sample sent after the drain re-arms the listener.
        self.subscriber.take_notifications()?;
        while let Some(sample) = self.subscriber.next_sample()? {
            if (self.handler)(sample) == Flow::Stop {
                return Ok(Flow::Stop);
            }
        }
        Ok(Flow::Continue)
    }

    fn missed_deadline(&mut self) -> Flow {
        match &mut self.deadline {
            Some((_, f)) => f(),
            None => Flow::Continue,
        }
    }
}

/// Runs a stage: waits on a WaitSet for the inputs' listeners and drains each input that
/// fired. Every input is also drained once at the start (history delivered before the loop
/// started may not have been notified).
pub fn run_stage<'a, S: Service + 'a>(
    inlets: &mut [&mut dyn Inlet<'a, S>],
    settings: &StageSettings,
) -> Result<StageExit, BusError>
where
    Listener<S>: SynchronousMultiplexing,
{
    fn iox(op: &'static str, e: impl Debug) -> BusError {
        BusError::iox(op, "-", e)
    }
    let waitset = WaitSetBuilder::new().create::<S>().map_err(|e| iox("create waitset", e))?;
    let listeners: Vec<(&'a Listener<S>, Option<Duration>)> =
        inlets.iter().map(|i| (i.listener(), i.deadline())).collect();
    let mut guards = Vec::with_capacity(listeners.len());
    for (listener, deadline) in &listeners {
        let guard = match deadline {
            Some(d) => waitset.attach_deadline(*listener, *d),
            None => waitset.attach_notification(*listener),
        };
        guards.push(guard.map_err(|e| iox("attach to waitset", e))?);
    }
    let stopped = || settings.stop.as_ref().is_some_and(|s| s.load(Ordering::SeqCst));

    // The first wait does not block: it makes iceoryx2 install its SIGINT/SIGTERM handlers
    // before any input is handled; every input is then drained once.
    let mut first = true;
    loop {
        if termination_requested() {
            return Ok(StageExit::Terminated);
        }
        if stopped() {
            return Ok(StageExit::Stopped);
        }
        let mut failure: Option<BusError> = None;
        let mut stop = false;
        let mut woken = false;
        let result = waitset
            .wait_and_process_once_with_timeout(
                |id| {
                    woken = true;
                    for (guard, inlet) in guards.iter().zip(inlets.iter_mut()) {
                        let flow = if id.has_event_from(guard) {
                            match inlet.drain() {
                                Ok(flow) => flow,
                                Err(e) => {
                                    failure = Some(e);
                                    Flow::Stop
                                }
                            }
                        } else if id.has_missed_deadline(guard) {
                            inlet.missed_deadline()
                        } else {
                            Flow::Continue
                        };
                        if flow == Flow::Stop {
                            stop = true;
                            return CallbackProgression::Stop;
                        }
                    }
                    CallbackProgression::Continue
                },
                if first { Duration::ZERO } else { settings.wake_interval },
            )
            .map_err(|e| iox("wait on waitset", e))?;
        // The first pass, and every wake without a notification, drains every input: samples
        // can arrive unannounced (the history a publisher hands a new subscriber comes with no
        // notification, and a publisher blocked on that full buffer would wait for ever).
        if (first || !woken) && failure.is_none() && !stop {
            first = false;
            for inlet in inlets.iter_mut() {
                match inlet.drain() {
                    Ok(Flow::Continue) => {}
                    Ok(Flow::Stop) => stop = true,
                    Err(e) => failure = Some(e),
                }
                if stop || failure.is_some() {
                    break;
                }
            }
        }
        if let Some(e) = failure {
            return Err(e);
        }
        if stop {
            return Ok(StageExit::Stopped);
        }
        match result {
            WaitSetRunResult::TerminationRequest | WaitSetRunResult::Interrupt => {
                // Interrupt is any signal that broke the wait; SIGINT/SIGTERM are reported as
                // TerminationRequest by the next wait, so only that one ends the loop.
                if result == WaitSetRunResult::TerminationRequest {
                    request_termination();
                }
            }
            WaitSetRunResult::StopRequest | WaitSetRunResult::AllEventsHandled => {}
        }
    }
}
