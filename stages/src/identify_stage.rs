//! The identify stage: **event** → **axles**.
//!
//! Each event window is read in place from shared memory (the same copy the weigher reads),
//! identified ([`IdentifyStep`]), and its vehicles published as [`AxlesRecord`]s: one per
//! vehicle, `LAST_OF_EVENT` on the last, or one `NO_VEHICLE` placeholder when the
//! identification finds none or fails (logged), so the weigher never waits for an event.
//! Trace: the event's, plus identify `in` (its identification began; when it waited for a
//! thread, that wait is the hop's, as a wait in the subscriber's buffer is) and `out` (just
//! before each send).
//! A filter `GAP` event (no window) is answered with the `NO_VEHICLE` placeholder.
//! Event ids are consecutive: when they jump (events shed for this stage while its input
//! buffer was full, or lost with a crashed filter), every skipped id is answered at once with
//! a `NOT_RECEIVED` placeholder, so the weigher reports it as a gap without waiting.
//! End of stream: forwarded as an `END_OF_STREAM` axles record; the loop ends.
//!
//! Threads (`identify.stage_threads`): when events are already waiting (a replay faster than
//! real time, a backlog after a burst), they are identified on up to that many threads at
//! once ([`InOrder`]'s pool: each thread that is done takes the next waiting event, a batch
//! does not wait for its slowest; its worker threads are started once, at the first backlog,
//! and stay for the stage's life); they are then handled in their order exactly as one by one (the
//! identification of a window does not depend on any other), so the records and their order
//! are the same for any thread count. A lone event is identified on the stage's thread. Each
//! window is identified from a copy (≈0.1 MB, microseconds against the identification's
//! 0.1–1 s; the identification reads it as f64 anyway) so that it can go to another thread;
//! the records are sent, and the window released, only from the stage's thread. At most
//! `4 × stage_threads` events (and no more than the event service's
//! `subscriber_max_borrowed`) are held at once.

use std::cell::RefCell;

use bwim_bus::iceoryx2::port::listener::Listener;
use bwim_bus::iceoryx2::prelude::SynchronousMultiplexing;
use bwim_bus::iceoryx2::service::Service;
use bwim_bus::{
    AxlesRecord, BusConfig, BusPublisher, EventHeader, Flow, MARKER_SEND_TIMEOUT, Stage, StageExit,
    StageSettings, Trace, axle_flags, clock, event_flags, on_sample, run_stage, services,
};
use bwim_site::Site;

use crate::convert::{end_of_stream_axles, is_vehicle, no_vehicle_record, not_received_record};
use crate::error::StageError;
use crate::event_window::EventView;
use crate::heap::HeapTrim;
use crate::in_order::InOrder;
use crate::linger::linger_after_end;
use crate::process::IdentifyStep;
use crate::silence::{ENDED_INPUT_QUIET, Silence};
use crate::{log_debug, log_info, log_warn};

/// What the identify stage did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct IdentifyReport {
    /// Why the loop ended.
    pub exit: Option<StageExit>,
    /// Events identified.
    pub events: u64,
    /// Vehicles found.
    pub vehicles: u64,
    /// Events without vehicle (none found).
    pub no_vehicle: u64,
    /// Events whose identification failed, or that were malformed.
    pub failures: u64,
    /// Records whose send failed or reached no subscriber.
    pub undelivered: u64,
    /// Event ids skipped on the input (never received), each answered with `NOT_RECEIVED`.
    pub not_received: u64,
    /// The end of stream was seen and forwarded.
    pub end_of_stream: bool,
    /// Events identified on a worker thread alongside the stage's (`identify.stage_threads`).
    pub identified_in_parallel: u64,
    /// CPU time of the worker threads (user, system; s): the stage thread's own time
    /// (`getrusage(RUSAGE_THREAD)`) does not hold it.
    pub worker_cpu_s: (f64, f64),
}

/// The identify stage's bookkeeping (the identification itself is [`IdentifyStep`]'s, shared
/// by the threads that identify waiting events).
#[derive(Debug, Default)]
pub struct IdentifyState {
    report: IdentifyReport,
    /// The event id expected next (`None` before the first event of a fresh start).
    expected: Option<u64>,
}

type AxlesPublisher<S> = BusPublisher<S, AxlesRecord, ()>;

impl IdentifyState {
    /// Events up to `id` were accounted for (by a crashed predecessor): the next one
    /// expected is `id + 1`.
    pub fn accounted_through(&mut self, id: u64) {
        self.expected = Some(id.saturating_add(1));
    }

    /// Answers every id skipped before `id` with a `NOT_RECEIVED` placeholder, then expects
    /// `id + 1`. An id below the expected one (a repeat) changes nothing.
    fn skipped_before<S: Service>(&mut self, id: u64, out: &AxlesPublisher<S>, t_in: u64) {
        let (skip, expected) = skipped_ids(self.expected, id);
        self.expected = expected;
        match skip {
            Skip::None => {}
            Skip::Renumbered { from } => {
                log_warn!("event ids jumped from {from} to {id}: a new numbering, not losses");
            }
            Skip::Lost(ids) => {
                log_warn!(
                    "events {}..={} never reached this stage (shed while its input was full, \
                     or lost upstream): reported as not identified",
                    ids.start,
                    ids.end - 1
                );
                for lost in ids {
                    self.report.not_received += 1;
                    self.send(out, not_received_record(lost, Trace::default()), t_in);
                }
            }
        }
    }

    /// What was done so far.
    pub fn report(&self) -> &IdentifyReport {
        &self.report
    }

    fn send<S: Service>(&mut self, out: &AxlesPublisher<S>, mut r: AxlesRecord, t_in: u64) {
        r.trace.set_in(Stage::Identify, t_in);
        r.trace.set_out(Stage::Identify, clock::monotonic_ns());
        let sent = if r.flags & axle_flags::END_OF_STREAM != 0 {
            out.patiently(MARKER_SEND_TIMEOUT, |o| o.send(&r))
        } else {
            out.send(&r)
        };
        match sent {
            Ok(n) if n > 0 => {}
            Ok(_) => self.report.undelivered += 1,
            Err(e) => {
                self.report.undelivered += 1;
                log_warn!("axles of event {} not delivered: {e}", r.event_id);
            }
        }
    }

    /// Whether an event needs identifying (it is neither an end of stream nor a gap).
    fn needs_identification(h: &EventHeader) -> bool {
        h.flags & (event_flags::END_OF_STREAM | event_flags::GAP) == 0
    }

    /// Handles one event with its identification (`done`, as [`identified`] gives it; `None`
    /// for an event that needs none); `t_in` is the trace's identify `in`.
    fn on_event<S: Service>(
        &mut self,
        h: &EventHeader,
        out: &AxlesPublisher<S>,
        done: Option<Identified>,
        t_in: u64,
    ) -> Flow {
        self.skipped_before(h.event_id, out, t_in);
        if h.flags & event_flags::END_OF_STREAM != 0 {
            self.send(out, end_of_stream_axles(h.event_id, h.trace), t_in);
            self.report.end_of_stream = true;
            log_info!(
                "end of stream: {} events, {} vehicles, {} without vehicle, {} failed, {} never \
                 received",
                self.report.events,
                self.report.vehicles,
                self.report.no_vehicle,
                self.report.failures,
                self.report.not_received
            );
            return Flow::Stop;
        }
        if h.flags & event_flags::GAP != 0 {
            // A span the filter never searched: nothing to identify, the weigher reports it.
            self.send(out, no_vehicle_record(h), t_in);
            return Flow::Continue;
        }
        self.report.events += 1;
        let Identified { records, error } = done.unwrap_or_else(|| Identified {
            records: vec![no_vehicle_record(h)],
            error: Some(format!("event {}: not identified", h.event_id)),
        });
        if let Some(e) = error {
            self.report.failures += 1;
            log_warn!("{e}");
        } else if !records.iter().any(is_vehicle) {
            self.report.no_vehicle += 1;
            log_debug!("event {}: no vehicle found", h.event_id);
        }
        self.report.vehicles += records.iter().filter(|r| is_vehicle(r)).count() as u64;
        for r in records {
            self.send(out, r, t_in);
        }
        Flow::Continue
    }
}

/// Identifies one event window of `channels` channels (no state changed, no record sent): the
/// records, and the error when the identification failed or the window was malformed.
fn identified(step: &IdentifyStep, channels: usize, h: &EventHeader, data: &[f32]) -> Identified {
    match EventView::new(h, data, channels) {
        Ok(view) => {
            let (records, error) = step.axles(&view);
            Identified { records, error: error.map(|e| format!("event {}: {e}", h.event_id)) }
        }
        Err(e) => Identified { records: vec![no_vehicle_record(h)], error: Some(e.to_string()) },
    }
}

/// One event's identification: its records and, when it failed, what went wrong.
struct Identified {
    records: Vec<AxlesRecord>,
    error: Option<String>,
}

/// The longest jump of the event ids answered id by id. Far more than any buffer holds; a
/// longer one is not a loss but a new numbering (an upstream stage that broke the contract),
/// and enumerating it could flood the axles service.
const MAX_SKIPPED: u64 = 1 << 16;

/// What an arriving event id says about the ones before it.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Skip {
    /// It is the one expected, a repeat, or the first.
    None,
    /// These ids never came.
    Lost(std::ops::Range<u64>),
    /// A jump longer than [`MAX_SKIPPED`] from the expected id `from`.
    Renumbered { from: u64 },
}

/// What event `id` skipped while `expected` is the next one expected (`None`: nothing yet),
/// and the id expected after it. A repeated or late id (below `expected`) changes nothing.
fn skipped_ids(expected: Option<u64>, id: u64) -> (Skip, Option<u64>) {
    let next = Some(id.saturating_add(1));
    match expected {
        Some(e) if id < e => (Skip::None, expected),
        Some(e) if id == e => (Skip::None, next),
        Some(e) if id - e > MAX_SKIPPED => (Skip::Renumbered { from: e }, next),
        Some(e) => (Skip::Lost(e..id), next),
        None => (Skip::None, next),
    }
}

/// Where a restarted identify stage takes over (given by the supervisor).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct IdentifyResume {
    /// Events up to this id were identified before the crash: the event service's history
    /// sends them again, they are skipped.
    pub skip_through_event: Option<u64>,
    /// The event stream ended before this restart (see [`ENDED_INPUT_QUIET`]).
    pub input_ended: bool,
}

/// Runs the identify stage on the bus of `bus` until end of stream, a signal or the stop flag.
/// `ready` is called once the ports exist and are connected. After the end of stream it
/// lingers until its readers are gone, at most [`DEFAULT_LINGER`] ([`crate::linger`]).
/// `resume`: this stage takes over from a crashed one ([`IdentifyResume`]).
pub fn run_identify<S: Service + 'static>(
    bus: &BusConfig,
    site: &Site,
    resume: IdentifyResume,
    settings: &StageSettings,
    ready: &mut dyn FnMut(),
) -> Result<IdentifyReport, StageError>
where
    Listener<S>: SynchronousMultiplexing,
{
    let node = bus.node::<S>("bwim-identify")?;
    let ev = services::event(&node, bus)?;
    let ax = services::axles(&node, bus)?;
    // A window's pages leave this process's mapping once it is identified (see
    // `BusSubscriber::forgetting_read_pages`): its resident memory is then its own.
    let input = ev.subscriber()?.forgetting_read_pages();
    input.update_connections()?;
    let output = ax.publisher()?;
    let step = IdentifyStep::new(site)?;
    let channels = site.channels.len();
    let state = RefCell::new(IdentifyState::default());
    let threads = site.identify.stage_threads.max(1);
    if let Some(n) = resume.skip_through_event {
        state.borrow_mut().accounted_through(n);
    }
    ready();
    let config =
        InOrder { threads, capacity: (4 * threads).min(bus.event.subscriber_max_borrowed.max(1)) };
    // `in` is when its identification began: a wait for a free thread is the hop's queueing,
    // as a wait in the subscriber's buffer is.
    let work = |(h, data): (EventHeader, Vec<f32>)| {
        (clock::monotonic_ns(), identified(&step, channels, &h, &data))
    };
    let (exit, worker_cpu) = config.with_pool(work, |pool| {
        let heap = HeapTrim::default();
        let silence = Silence::new(
            "events (a quiet road, or the filter stage)",
            settings.silence_warn.unwrap_or_default(),
        );
        let skipped = |h: &EventHeader| {
            h.flags & event_flags::END_OF_STREAM == 0
                && resume.skip_through_event.is_some_and(|n| h.event_id <= n)
        };
        let mut inlet = on_sample(&input, |first| {
            silence.heard();
            let report = pool.run(
                (first, clock::monotonic_ns()),
                // The events already waiting; an error is the drain's to report, at its next
                // receive.
                || input.receive().ok().flatten().map(|s| (s, clock::monotonic_ns())),
                |(s, _)| {
                    let h = *s.user_header();
                    (IdentifyState::needs_identification(&h) && !skipped(&h))
                        .then(|| (h, s.payload().to_vec()))
                },
                |(s, t_received), done| {
                    let h = *s.user_header();
                    if skipped(&h) {
                        return Flow::Continue;
                    }
                    let (t_in, done) = done.map_or((t_received, None), |(t, r)| (t, Some(r)));
                    let flow = state.borrow_mut().on_event(&h, &output, done, t_in);
                    input.done_with(s.payload());
                    heap.after_input();
                    settings.pause_after_input();
                    flow
                },
            );
            state.borrow_mut().report.identified_in_parallel += report.on_workers;
            report.flow
        });
        if resume.input_ended {
            // A restart after the end of the event stream: take what the service's history
            // still holds (its end of stream, if the filter is still there); after a quiet
            // second, nothing more will come.
            inlet = inlet.with_deadline(ENDED_INPUT_QUIET, || {
                log_info!("restarted after the end of the event stream: end of stream sent");
                let mut s = state.borrow_mut();
                s.send(&output, end_of_stream_axles(0, Trace::default()), clock::monotonic_ns());
                s.report.end_of_stream = true;
                Flow::Stop
            });
        } else if let Some(d) = settings.silence_warn {
            inlet = inlet.with_deadline(d, || silence.missed());
        }
        run_stage(&mut [&mut inlet], settings)
    });
    let exit = exit?;
    let mut report = state.into_inner().report;
    if report.end_of_stream {
        linger_after_end(&node, || ax.subscriber_count(), || output.serve_history());
    }
    report.exit = Some(exit);
    report.worker_cpu_s = worker_cpu;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::{Skip, skipped_ids};

    #[test]
    fn a_jump_in_the_event_ids_names_every_skipped_id_and_a_repeat_none() {
        assert_eq!(skipped_ids(None, 7), (Skip::None, Some(8)), "the first event skips nothing");
        assert_eq!(skipped_ids(Some(8), 8), (Skip::None, Some(9)));
        assert_eq!(skipped_ids(Some(9), 12), (Skip::Lost(9..12), Some(13)), "9, 10, 11 lost");
        assert_eq!(skipped_ids(Some(13), 10), (Skip::None, Some(13)), "a repeat changes nothing");
        // A restart that accounted through 4 and first gets 6: 5 was lost.
        assert_eq!(skipped_ids(Some(5), 6), (Skip::Lost(5..6), Some(7)));
        // A new numbering, not a loss; the largest id does not overflow.
        let far = 5 + (1 << 20);
        assert_eq!(skipped_ids(Some(5), far), (Skip::Renumbered { from: 5 }, Some(far + 1)));
        assert_eq!(skipped_ids(Some(5), 5 + (1 << 16)).0, Skip::Lost(5..5 + (1 << 16)));
        assert_eq!(skipped_ids(None, u64::MAX), (Skip::None, Some(u64::MAX)));
    }
}
