//! The weigh stage: **event** + **axles** → **vehicle** and the record sinks.
//!
//! Both weigh and identify read the same event window in shared memory. On an event, weigh
//! low-passes the channels the weighing reads (read in place) with the header's zero-phase
//! Butterworth and keeps the result by event id ([`WeighStep::prepare`]): the sample is
//! released at once (and its pages leave this process's mapping), and the filtering
//! overlaps identification. On axles records it collects them by event id; once it
//! has an event's `LAST_OF_EVENT` record and the event, it weighs the event's vehicles
//! together ([`WeighStep::weigh`]), publishes each on **vehicle**, writes it to every sink and
//! records its latency.
//!
//! - Trace of a record: its axles record's (acquire, filter, identify stamps), weigh `in` =
//!   when the join completed, weigh `out` = just before the send; sink `in`/`out` around the
//!   sink writes (not on the wire: the record is published first).
//! - Events without vehicle and failed weighings are logged and counted
//!   ([`WeighReport::events_without_vehicle`], [`WeighReport::weigh_failures`]; the vehicles
//!   of a failed weighing are still recorded, unweighed and flagged `weigh_failed`), and an
//!   `EVENT_DONE` marker goes out on **vehicle** so every event id is accounted for; a join
//!   that never completes is given up after `max_pending` newer entries, or left at the end of
//!   stream: an event without axles becomes a `GAP` record (reason `NOT_IDENTIFIED`, also
//!   written to the sinks), axles without event are only counted (the supervisor reports
//!   events that never reached this stage). An event answered `NOT_RECEIVED` (identify saw
//!   its id skipped) becomes that `GAP` record as soon as both have come.
//! - A filter `GAP` event (a span the filter never searched) becomes a `GAP` record (reason
//!   `NOT_FILTERED`). After a restart (`skip_through_event`), events up to that id, which the
//!   event service's history sends again, are ignored; so are axles of events already done.
//! - End of stream: once both inputs sent theirs, what is left is counted, sinks are
//!   finished, the latency report written, an `END_OF_STREAM` vehicle record sent; the loop ends.

use std::cell::RefCell;
use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

use bwim_bus::iceoryx2::port::listener::Listener;
use bwim_bus::iceoryx2::prelude::SynchronousMultiplexing;
use bwim_bus::iceoryx2::service::Service;
use bwim_bus::{
    AxlesRecord, BusConfig, BusPublisher, EventHeader, Flow, MARKER_SEND_TIMEOUT, Stage, StageExit,
    StageSettings, Trace, VehicleRecord as WireVehicle, axle_flags, clock, event_flags, gap_reason,
    on_sample, run_stage, services,
};
use bwim_site::Site;

use crate::convert::{end_of_stream_vehicle, event_done_vehicle, gap_records, wire_vehicle};
use crate::error::StageError;
use crate::event_window::EventView;
use crate::heap::HeapTrim;
use crate::latency::{Latency, LatencyReport};
use crate::linger::linger;
use crate::process::{PreparedEvent, WeighStep};
use crate::record::VehicleRecord;
use crate::silence::{ENDED_INPUT_QUIET, Silence};
use crate::sinks::{RecordSink, open_sinks};
use crate::{log_debug, log_error, log_info, log_warn};

/// Options of the weigh stage.
#[derive(Debug, Clone, Default)]
pub struct WeighOptions {
    /// Record files (kind by extension, see [`crate::sinks`]).
    pub records: Vec<PathBuf>,
    /// Where to write the latency report (JSON) at the end.
    pub latency: Option<PathBuf>,
    /// Keep the records in [`WeighReport::records`] (in-process use, tests).
    pub collect: bool,
    /// Joins waiting longer than this many newer events are given up (0 =
    /// [`DEFAULT_MAX_PENDING`]).
    pub max_pending: usize,
    /// After the end of stream, wait at most this long for the readers of **vehicle** to
    /// leave ([`crate::linger`]); 0 = not at all.
    pub linger: std::time::Duration,
    /// Ignore events (and their axles) up to this id: they were accounted for before this
    /// stage was restarted.
    pub skip_through_event: Option<u64>,
    /// (event, axles): that input's end of stream passed before this stage was restarted;
    /// it is taken as received.
    pub inputs_ended: (bool, bool),
}

/// What the weigh stage did.
#[derive(Debug, Clone, Default)]
pub struct WeighReport {
    /// Why the loop ended.
    pub exit: Option<StageExit>,
    /// Events weighed or accounted for.
    pub events: u64,
    /// Vehicle records written.
    pub vehicles: u64,
    /// Events for which identification gave no vehicle.
    pub events_without_vehicle: u64,
    /// Events whose weighing failed (their vehicles recorded unweighed).
    pub weigh_failures: u64,
    /// Vehicles not recorded: lighter than `weigh.min_relative_gvw` of the heaviest weighed
    /// with them (another vehicle's echo, the bridge ringing).
    pub echoes_dropped: u64,
    /// Joins given up or left at end of stream (event or axles missing).
    pub incomplete_joins: u64,
    /// Gap records written (filter gaps, events whose axles never came).
    pub gaps: u64,
    /// Events and axles records ignored as already accounted for (after a restart).
    pub skipped: u64,
    /// Records whose send failed or reached no subscriber.
    pub undelivered: u64,
    /// Sink write failures.
    pub sink_failures: u64,
    /// Both inputs ended.
    pub end_of_stream: bool,
    /// The latency summaries.
    pub latency: LatencyReport,
    /// The records (with [`WeighOptions::collect`]).
    pub records: Vec<VehicleRecord>,
}

#[derive(Default)]
struct PendingAxles {
    records: Vec<AxlesRecord>,
    complete: bool,
    t_ns: u64,
}

/// The weigh stage's state: the join and the outputs.
pub struct WeighState {
    step: WeighStep,
    channels: usize,
    events: BTreeMap<u64, (PreparedEvent, u64)>,
    axles: BTreeMap<u64, PendingAxles>,
    eos_event: Option<Trace>,
    eos_axles: Option<Trace>,
    /// Recently finished event ids (late or repeated axles of them are ignored).
    finished: BTreeSet<u64>,
    sinks: Vec<Box<dyn RecordSink>>,
    latency: Latency,
    options: WeighOptions,
    report: WeighReport,
}

type VehiclePublisher<S> = BusPublisher<S, WireVehicle, ()>;

/// Default of [`WeighOptions::max_pending`]: twice what can legitimately be ahead of an
/// event's axles (identify's 32-event buffer, plus the 32 events of history a restarted
/// identify gets). Each held event is its low-passed window (f32), so this bounds memory.
pub const DEFAULT_MAX_PENDING: usize = 128;

impl WeighState {
    /// The state for `site`; opens the sinks.
    pub fn new(site: &Site, options: &WeighOptions) -> Result<Self, StageError> {
        let mut options = options.clone();
        if options.max_pending == 0 {
            options.max_pending = DEFAULT_MAX_PENDING;
        }
        let step = WeighStep::new(site)?;
        for f in step.fallbacks() {
            if f.outcome.is_ok() {
                log_warn!("{f}");
            } else {
                log_error!("{f}");
            }
        }
        Ok(WeighState {
            step,
            channels: site.channels.len(),
            events: BTreeMap::new(),
            axles: BTreeMap::new(),
            eos_event: None,
            eos_axles: None,
            finished: BTreeSet::new(),
            sinks: open_sinks(&options.records, &site.name)?,
            latency: Latency::new(),
            options,
            report: WeighReport::default(),
        })
    }

    /// What was done so far.
    pub fn report(&self) -> &WeighReport {
        &self.report
    }

    /// Takes the end of stream of the event (`true`) or axles input as received (a restart
    /// after it passed, [`WeighOptions::inputs_ended`]).
    pub fn input_ended<S: Service>(&mut self, event: bool, out: &VehiclePublisher<S>) -> Flow {
        let (eos, name) =
            if event { (&mut self.eos_event, "event") } else { (&mut self.eos_axles, "axles") };
        if eos.is_none() {
            *eos = Some(Trace::default());
            log_info!("restarted after the end of stream of {name}: taken as ended");
        }
        self.maybe_finish(out)
    }

    /// Handles one event (window read in place).
    pub fn on_event<S: Service>(
        &mut self,
        h: &EventHeader,
        data: &[f32],
        out: &VehiclePublisher<S>,
    ) -> Flow {
        let t = clock::monotonic_ns();
        if h.flags & event_flags::END_OF_STREAM != 0 {
            self.eos_event = Some(h.trace);
            return self.maybe_finish(out);
        }
        if self.done_before(h.event_id) {
            self.report.skipped += 1;
            return Flow::Continue;
        }
        if h.flags & event_flags::GAP != 0 {
            self.axles.remove(&h.event_id);
            self.report.events += 1;
            let reason = if h.flags & event_flags::SAMPLE_GAP != 0 {
                gap_reason::SAMPLES_MISSING
            } else {
                gap_reason::NOT_FILTERED
            };
            self.gap(h, reason, out);
            return Flow::Continue;
        }
        let prepared = match EventView::new(h, data, self.channels) {
            Ok(view) => self.step.prepare(&view),
            Err(e) => PreparedEvent { header: *h, filtered: Err(e.to_string()) },
        };
        self.events.insert(h.event_id, (prepared, t));
        self.try_join(h.event_id, out);
        self.prune(out);
        Flow::Continue
    }

    /// Handles one axles record.
    pub fn on_axles<S: Service>(&mut self, a: &AxlesRecord, out: &VehiclePublisher<S>) -> Flow {
        let t = clock::monotonic_ns();
        if a.flags & axle_flags::END_OF_STREAM != 0 {
            self.eos_axles = Some(a.trace);
            return self.maybe_finish(out);
        }
        if self.done_before(a.event_id) {
            self.report.skipped += 1;
            return Flow::Continue;
        }
        let p = self.axles.entry(a.event_id).or_default();
        p.records.push(*a);
        p.t_ns = t;
        if a.flags & axle_flags::LAST_OF_EVENT != 0 {
            p.complete = true;
            self.try_join(a.event_id, out);
        }
        self.prune(out);
        Flow::Continue
    }

    fn try_join<S: Service>(&mut self, id: u64, out: &VehiclePublisher<S>) {
        let ready =
            self.axles.get(&id).is_some_and(|p| p.complete) && self.events.contains_key(&id);
        if !ready {
            return;
        }
        let (Some(pending), Some((event, t_event))) =
            (self.axles.remove(&id), self.events.remove(&id))
        else {
            return;
        };
        let t_in = pending.t_ns.max(t_event);
        self.report.events += 1;
        self.mark_finished(id);
        let mut axles = pending.records;
        if axles.iter().any(|a| a.flags & axle_flags::NOT_RECEIVED != 0) {
            // Identify never had this event (shed for it, or lost upstream).
            self.gap(&event.header, gap_reason::NOT_IDENTIFIED, out);
            return;
        }
        axles.sort_by_key(|a| a.vehicle_index);
        let weighed = self.step.weigh(&event, &mut axles);
        self.report.echoes_dropped += weighed.echoes;
        if let Some(e) = &weighed.failure {
            self.report.weigh_failures += 1;
            log_warn!("event {id}: its vehicles are recorded unweighed: {e}");
        }
        if !weighed.records.is_empty() {
            self.emit(&event.header, &axles, weighed.records, t_in, out);
            return;
        }
        self.report.events_without_vehicle += 1;
        log_debug!("event {id}: no vehicle to weigh");
        let mut trace = axles.first().map_or(event.header.trace, |a| a.trace);
        trace.merge(&event.header.trace);
        trace.set_in(Stage::Weigh, t_in);
        trace.set_out(Stage::Weigh, clock::monotonic_ns());
        if let Err(e) = out.send(&event_done_vehicle(id, trace)) {
            log_warn!("event {id}: its EVENT_DONE marker was not delivered: {e}");
        }
    }

    /// Whether event `id` was accounted for already (before a restart, or finished).
    fn done_before(&self, id: u64) -> bool {
        self.options.skip_through_event.is_some_and(|s| id <= s) || self.finished.contains(&id)
    }

    fn mark_finished(&mut self, id: u64) {
        self.finished.insert(id);
        // Late axles can only be of recent events: keep the last few thousand ids.
        while self.finished.len() > 4096 {
            self.finished.pop_first();
        }
    }

    /// Reports event `h` as a gap (wire and sinks).
    fn gap<S: Service>(&mut self, h: &EventHeader, reason: u32, out: &VehiclePublisher<S>) {
        self.mark_finished(h.event_id);
        let (mut w, rec) = gap_records(
            h.event_id,
            h.first_sample,
            u64::from(h.samples),
            h.sample_rate_hz,
            h.first_sample_wall_ns,
            reason,
        );
        log_warn!("event {}: {}", h.event_id, rec.flags.last().map_or("gap", String::as_str));
        w.trace = h.trace;
        w.trace.stamp_in(Stage::Weigh);
        w.trace.stamp_out(Stage::Weigh);
        if let Err(e) = out.patiently(MARKER_SEND_TIMEOUT, |o| o.send(&w)) {
            self.report.undelivered += 1;
            log_warn!("gap record of event {} not delivered: {e}", h.event_id);
        }
        for sink in &mut self.sinks {
            if let Err(e) = sink.write(&rec).and_then(|()| sink.flush()) {
                self.report.sink_failures += 1;
                log_error!("{e}");
            }
        }
        self.report.gaps += 1;
        if self.options.collect {
            self.report.records.push(rec);
        }
    }

    fn emit<S: Service>(
        &mut self,
        header: &EventHeader,
        axles: &[AxlesRecord],
        records: Vec<VehicleRecord>,
        t_in: u64,
        out: &VehiclePublisher<S>,
    ) {
        for rec in records {
            let Some(a) = axles.iter().find(|a| a.vehicle_index == rec.vehicle_index) else {
                continue;
            };
            let mut w = wire_vehicle(&rec, a, header);
            w.trace = a.trace;
            w.trace.merge(&header.trace);
            w.trace.set_in(Stage::Weigh, t_in);
            w.trace.set_out(Stage::Weigh, clock::monotonic_ns());
            match out.send(&w) {
                Ok(n) if n > 0 => {}
                Ok(_) => self.report.undelivered += 1,
                Err(e) => {
                    self.report.undelivered += 1;
                    log_warn!("vehicle record of event {} not delivered: {e}", rec.event_id);
                }
            }
            let mut trace = w.trace;
            trace.stamp_in(Stage::Sink);
            for sink in &mut self.sinks {
                if let Err(e) = sink.write(&rec) {
                    self.report.sink_failures += 1;
                    log_error!("{e}");
                }
            }
            trace.stamp_out(Stage::Sink);
            self.latency.record(&trace);
            self.report.vehicles += 1;
            if self.options.collect {
                self.report.records.push(rec);
            }
        }
        for sink in &mut self.sinks {
            if let Err(e) = sink.flush() {
                self.report.sink_failures += 1;
                log_error!("{e}");
            }
        }
    }

    /// Gives up joins that waited for `max_pending` newer entries.
    fn prune<S: Service>(&mut self, out: &VehiclePublisher<S>) {
        let max = self.options.max_pending;
        while self.events.len() > max {
            if let Some((id, (event, _))) = self.events.pop_first() {
                self.report.incomplete_joins += 1;
                log_warn!("event {id}: its axles never came; given up");
                self.gap(&event.header, gap_reason::NOT_IDENTIFIED, out);
            }
        }
        while self.axles.len() > max {
            if let Some((id, _)) = self.axles.pop_first() {
                self.report.incomplete_joins += 1;
                log_warn!("axles of event {id}: the event never came; given up");
            }
        }
    }

    fn maybe_finish<S: Service>(&mut self, out: &VehiclePublisher<S>) -> Flow {
        let (Some(te), Some(ta)) = (self.eos_event, self.eos_axles) else {
            return Flow::Continue;
        };
        let left = self.events.len() + self.axles.len();
        if left > 0 {
            self.report.incomplete_joins += left as u64;
            log_warn!(
                "end of stream: {} events without axles, {} axles without event",
                self.events.len(),
                self.axles.len()
            );
        }
        while let Some((_, (event, _))) = self.events.pop_first() {
            self.gap(&event.header, gap_reason::NOT_IDENTIFIED, out);
        }
        for sink in &mut self.sinks {
            if let Err(e) = sink.finish() {
                self.report.sink_failures += 1;
                log_error!("{e}");
            }
        }
        self.report.latency = self.latency.report();
        if let Some(path) = &self.options.latency {
            let text = serde_json::to_string_pretty(&self.report.latency).unwrap_or_default();
            if let Err(e) = std::fs::write(path, text) {
                log_error!("latency report {}: {e}", path.display());
            }
        }
        let mut trace = ta;
        trace.merge(&te);
        trace.stamp_in(Stage::Weigh);
        trace.stamp_out(Stage::Weigh);
        let last_id = self.report.events;
        if let Err(e) =
            out.patiently(MARKER_SEND_TIMEOUT, |o| o.send(&end_of_stream_vehicle(last_id, trace)))
        {
            log_warn!("end of stream not delivered on vehicle: {e}");
        }
        self.report.end_of_stream = true;
        log_info!(
            "end of stream: {} vehicles from {} events ({} without vehicle, {} weighing failures, {} echoes dropped, {} incomplete, {} gap records)",
            self.report.vehicles,
            self.report.events,
            self.report.events_without_vehicle,
            self.report.weigh_failures,
            self.report.echoes_dropped,
            self.report.incomplete_joins,
            self.report.gaps
        );
        Flow::Stop
    }

    /// Finishes the sinks without an end of stream (stopped by a signal).
    fn close(&mut self) {
        if self.report.end_of_stream {
            return;
        }
        for sink in &mut self.sinks {
            if let Err(e) = sink.finish() {
                log_error!("{e}");
            }
        }
        self.report.latency = self.latency.report();
        if let Some(path) = &self.options.latency {
            let text = serde_json::to_string_pretty(&self.report.latency).unwrap_or_default();
            if let Err(e) = std::fs::write(path, text) {
                log_error!("latency report {}: {e}", path.display());
            }
        }
    }
}

/// Runs the weigh stage on the bus of `bus` until both inputs ended, a signal or the stop
/// flag. `ready` is called once the ports exist and are connected.
pub fn run_weigh<S: Service + 'static>(
    bus: &BusConfig,
    site: &Site,
    options: &WeighOptions,
    settings: &StageSettings,
    ready: &mut dyn FnMut(),
) -> Result<WeighReport, StageError>
where
    Listener<S>: SynchronousMultiplexing,
{
    let node = bus.node::<S>("bwim-weigh")?;
    let ev = services::event(&node, bus)?;
    let ax = services::axles(&node, bus)?;
    let ve = services::vehicle(&node, bus)?;
    // A window's pages leave this process's mapping once it is low-passed and kept (see
    // `BusSubscriber::forgetting_read_pages`).
    let events = ev.subscriber()?.forgetting_read_pages();
    let axles = ax.subscriber()?;
    events.update_connections()?;
    axles.update_connections()?;
    let output = ve.publisher()?;
    let state = RefCell::new(WeighState::new(site, options)?);
    ready();
    let exit = {
        let heap = HeapTrim::default();
        let silence = Silence::new(
            "events (a quiet road, or the filter stage)",
            settings.silence_warn.unwrap_or_default(),
        );
        let mut on_event = on_sample(&events, |s| {
            silence.heard();
            let h = *s.user_header();
            let flow = state.borrow_mut().on_event(&h, s.payload(), &output);
            events.done_with(s.payload());
            heap.after_input();
            settings.pause_after_input();
            flow
        });
        let mut on_axles = on_sample(&axles, |s| {
            let flow = state.borrow_mut().on_axles(&s, &output);
            heap.after_input();
            flow
        });
        // A restart after the end of an input: what the service's history still holds comes
        // first; after a quiet second the input is taken as ended.
        let (event_ended, axles_ended) = options.inputs_ended;
        if event_ended {
            on_event = on_event
                .with_deadline(ENDED_INPUT_QUIET, || state.borrow_mut().input_ended(true, &output));
        } else if let Some(d) = settings.silence_warn {
            on_event = on_event.with_deadline(d, || silence.missed());
        }
        if axles_ended {
            on_axles = on_axles.with_deadline(ENDED_INPUT_QUIET, || {
                state.borrow_mut().input_ended(false, &output)
            });
        }
        run_stage(&mut [&mut on_event, &mut on_axles], settings)?
    };
    let mut state = state.into_inner();
    if state.report.end_of_stream {
        linger(&node, || ve.subscriber_count(), options.linger);
    }
    state.close();
    let mut report = std::mem::take(&mut state.report);
    report.exit = Some(exit);
    Ok(report)
}
