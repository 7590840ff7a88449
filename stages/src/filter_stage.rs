//! The filter stage: **raw** → **event**.
//!
//! Each raw block is read in place from shared memory and fed to the site's
//! [`EventDetector`] (baseline, noise, trigger: a tight per-sample loop over the loaned block;
//! no allocation per block). Each event that closes is published on **event** as its
//! baseline-removed window (f32, channel-major, written straight into the loaned sample) with
//! the low-pass the weigher must apply ([`crate::event_window`]).
//!
//! - Trace: the event carries the trace of the raw block holding the window's last sample
//!   (its acquire stamps give the end-to-end origin), plus filter `in` = the arrival of the
//!   block that closed the event and filter `out` = just before the send.
//! - A new stream (another `stream_id` or `epoch`): the detector is flushed (an open event is
//!   closed and sent) and restarts. A jump in `sequence` is logged and counted; the detector
//!   sees the jump in `first_sample` as a gap (flag `SAMPLE_GAP`).
//! - End of stream (an empty raw block): the detector is flushed, the last events are sent,
//!   then the end-of-stream marker; the loop ends.
//! - Blocks inconsistent with the site (channels, sample rate) are counted and skipped.
//! - Restart after a crash ([`Resume`]): event ids continue at `first_event_id`; if the first
//!   block starts after `after_sample` (the end of the last event the run saw), the span in
//!   between was never searched: a `GAP` event header for it goes out first (no payload).

use std::collections::VecDeque;

use bwim_bus::iceoryx2::port::listener::Listener;
use bwim_bus::iceoryx2::prelude::SynchronousMultiplexing;
use bwim_bus::iceoryx2::service::Service;
use bwim_bus::services::{self, EventChannel};
use bwim_bus::{
    BusConfig, BusPublisher, EventHeader, Flow, MARKER_SEND_TIMEOUT, RawHeader, Stage, StageExit,
    StageSettings, Trace, clock, on_sample, run_stage,
};
use bwim_filter::{Event, EventDetector};
use bwim_site::Site;

use crate::error::StageError;
use crate::event_window::{
    end_of_stream_header, event_header, gap_header, lowpass_for, wire_value,
};
use crate::heap::HeapTrim;
use crate::linger::linger_after_end;
use crate::silence::Silence;
use crate::{log_info, log_warn};

/// Raw blocks whose traces are kept to find the one holding an event's last sample.
const TRACE_RING: usize = 8192;

/// What the filter stage did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct FilterReport {
    /// Why the loop ended (`None` before it did).
    pub exit: Option<StageExit>,
    /// Raw blocks processed.
    pub blocks: u64,
    /// Frames processed.
    pub samples: u64,
    /// Events published.
    pub events: u64,
    /// `GAP` headers published (spans missed while the stage was down).
    pub gaps: u64,
    /// Jumps in the raw sequence numbers.
    pub sequence_gaps: u64,
    /// Blocks skipped (inconsistent with the site, or overlapping).
    pub rejected_blocks: u64,
    /// Events whose send failed or reached no subscriber.
    pub undelivered: u64,
    /// The end of stream was seen and forwarded.
    pub end_of_stream: bool,
}

/// Where a restarted filter stage takes over (given by the supervisor, see
/// `bus/CONTRACT.md`, "Gaps").
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Resume {
    /// Id of the first event (one past the last event published before the crash).
    pub first_event_id: u64,
    /// Stream index one past the last sample known to be searched (the end of the last
    /// event published before the crash, or the stream's first sample).
    pub after_sample: u64,
    /// The raw stream already ended, one past this sample, before the restart: no block will
    /// come. The stage reports the span after `after_sample` as a gap, sends the end of
    /// stream and ends.
    pub input_ended_at: Option<u64>,
    /// The raw log the source writes: the samples the crashed stage had not searched are
    /// read from it (as far as it holds them) before the live blocks.
    pub raw_log: Option<std::path::PathBuf>,
    /// Stream id and epoch of the raw stream, for the catch-up of a stage restarted after the
    /// stream's end (no live block tells them).
    pub raw_stream_epoch: Option<(u32, u32)>,
}

/// The filter stage's state between blocks.
pub struct FilterState {
    site: Site,
    detector: EventDetector,
    events: Vec<Event>,
    traces: VecDeque<(u64, Trace)>,
    stream: Option<(u32, u32)>,
    next_sequence: u64,
    wall0_ns: u64,
    next_event_id: u64,
    last_trace: Trace,
    resume: Option<Resume>,
    report: FilterReport,
}

type EventPublisher<S> = BusPublisher<S, [f32], EventHeader>;

impl FilterState {
    /// Values (every channel) in the longest event window this state's detector can close.
    pub fn max_window_values(&self) -> usize {
        let samples = usize::try_from(self.detector.max_window_samples()).unwrap_or(usize::MAX);
        samples.saturating_mul(self.site.channels.len())
    }

    /// The state for `site`.
    pub fn new(site: &Site) -> Result<Self, StageError> {
        Ok(FilterState {
            site: site.clone(),
            detector: EventDetector::new(site).map_err(crate::process::PipelineError::from)?,
            events: Vec::with_capacity(8),
            traces: VecDeque::with_capacity(TRACE_RING),
            stream: None,
            next_sequence: 0,
            wall0_ns: 0,
            next_event_id: 0,
            last_trace: Trace::default(),
            resume: None,
            report: FilterReport::default(),
        })
    }

    /// A state that takes over from a crashed stage (see [`Resume`]).
    pub fn resuming(site: &Site, resume: Resume) -> Result<Self, StageError> {
        let mut s = Self::new(site)?;
        s.detector.set_next_id(resume.first_event_id);
        s.next_event_id = resume.first_event_id;
        s.resume = Some(resume);
        Ok(s)
    }

    /// Sends a `GAP` header: samples `[from, to)` of the stream of `h` were not searched
    /// (`missing`: they never came, else this stage was down).
    fn send_gap<S: Service>(
        &mut self,
        from: u64,
        to: u64,
        h: &RawHeader,
        missing: bool,
        out: &EventPublisher<S>,
        t_in: u64,
    ) {
        let why = if missing { "raw samples missing" } else { "restarted" };
        let id = self.detector.next_id();
        let mut g = gap_header(id, from, to - from, h);
        if missing {
            g.flags |= bwim_bus::event_flags::SAMPLE_GAP;
        }
        g.trace = h.trace;
        g.trace.set_in(Stage::Filter, t_in);
        g.trace.set_out(Stage::Filter, clock::monotonic_ns());
        log_warn!(
            "{why}: samples {from}..{to} ({:.1} s) were not searched; gap event {id} sent",
            (to - from) as f64 / h.sample_rate_hz
        );
        if let Err(e) = out.patiently(MARKER_SEND_TIMEOUT, |o| o.send_slice(&g, &[])) {
            self.report.undelivered += 1;
            log_warn!("gap event {id} not delivered: {e}");
        }
        self.report.gaps += 1;
        self.detector.set_next_id(id + 1);
        self.next_event_id = id + 1;
    }

    /// Before a block: samples between where the stream was searched up to and this block
    /// were not searched. For a restarted stage ([`Resume`]) "up to" is `after_sample` and
    /// the span is read from the raw log if there is one; otherwise it is the detector's next
    /// sample (samples lost upstream). Whatever is left is reported as one gap.
    fn check_continuity<S: Service>(&mut self, h: &RawHeader, out: &EventPublisher<S>, t_in: u64) {
        let resume = self.resume.take();
        let Some(mut pos) = resume.as_ref().map(|r| r.after_sample).or(self.detector.next_sample())
        else {
            return;
        };
        if h.first_sample <= pos {
            return;
        }
        if let Some(dir) = resume.as_ref().and_then(|r| r.raw_log.as_deref()) {
            pos = self.catch_up(dir, pos, h, out, t_in);
        }
        if h.first_sample > pos {
            self.send_gap(pos, h.first_sample, h, resume.is_none(), out, t_in);
        }
    }

    /// Keeps the trace of the block ending at `end` (to find the one of an event's last
    /// sample), at most [`TRACE_RING`].
    fn remember_trace(&mut self, end: u64, trace: Trace) {
        if self.traces.len() == TRACE_RING {
            self.traces.pop_front();
        }
        self.traces.push_back((end, trace));
    }

    /// Feeds the raw log's samples `[from, h.first_sample)` of `h`'s epoch to the detector;
    /// returns the sample reached (where a gap in the log, if any, starts).
    fn catch_up<S: Service>(
        &mut self,
        dir: &std::path::Path,
        from: u64,
        h: &RawHeader,
        out: &EventPublisher<S>,
        t_in: u64,
    ) -> u64 {
        let reader = match bwim_rawlog::RawLogReader::open(dir) {
            Ok(r) => r,
            Err(e) => {
                log_warn!("restarted: raw log {} unreadable ({e}): no catch-up", dir.display());
                return from;
            }
        };
        let channels = self.site.channels.len();
        let query = bwim_rawlog::Query::sample_index(from, h.first_sample).with_epoch(h.epoch);
        let mut pos = from;
        let mut blocks = 0u64;
        for b in reader.query(query) {
            let m = b.meta;
            if m.stream_id != h.stream_id || m.channels as usize != channels {
                continue;
            }
            if m.end_sample() <= pos {
                continue; // before the span
            }
            if m.first_sample > pos {
                log_warn!("restarted: the raw log has no samples {pos}..{}", m.first_sample);
                break; // a hole in the log: the caller reports what is left as a gap
            }
            let skip = usize::try_from(pos - m.first_sample).unwrap_or(usize::MAX);
            let end = m.end_sample().min(h.first_sample);
            let take = usize::try_from(end - pos).unwrap_or(0);
            let Some(values) = b.samples.get(skip * channels..(skip + take) * channels) else {
                log_warn!("restarted: raw log block at {} is short", m.first_sample);
                break;
            };
            if let Err(e) = self.detector.push_block(pos, values, &mut self.events) {
                log_warn!("restarted: raw log samples from {pos}: {e}");
                break;
            }
            self.remember_trace(end, h.trace);
            self.report.samples += take as u64;
            blocks += 1;
            pos = end;
            if !self.events.is_empty() {
                self.publish(out, t_in);
            }
            if pos >= h.first_sample {
                break;
            }
        }
        if pos > from {
            log_info!(
                "restarted: samples {from}..{pos} ({:.1} s, {blocks} blocks) searched from the raw log",
                (pos - from) as f64 / h.sample_rate_hz
            );
        }
        pos
    }

    /// What was done so far.
    pub fn report(&self) -> &FilterReport {
        &self.report
    }

    fn trace_of_sample(&self, sample: u64) -> Trace {
        let i = self.traces.partition_point(|(end, _)| *end <= sample);
        self.traces.get(i).map_or(self.last_trace, |(_, t)| *t)
    }

    fn publish<S: Service>(&mut self, out: &EventPublisher<S>, t_in: u64) {
        let events = std::mem::take(&mut self.events);
        for event in &events {
            let (fc, order) = lowpass_for(event, &self.site);
            let mut h = event_header(event, fc, order);
            if let Some((stream, epoch)) = self.stream {
                h.stream_id = stream;
                h.epoch = epoch;
            }
            if self.wall0_ns != 0 {
                h.first_sample_wall_ns =
                    self.wall0_ns + (event.start_sample as f64 / event.fs * 1e9) as u64;
            }
            h.trace = self.trace_of_sample(event.end_sample().saturating_sub(1));
            h.trace.set_in(Stage::Filter, t_in);
            let len = event.data.len();
            let stamp = |h: &mut EventHeader| h.trace.set_out(Stage::Filter, clock::monotonic_ns());
            match out.send_from_fn(&h, len, |i| wire_value(event, i), stamp) {
                Ok(n) if n > 0 => {}
                Ok(_) => self.report.undelivered += 1,
                Err(e) => {
                    self.report.undelivered += 1;
                    log_warn!("event {} not delivered: {e}", event.id);
                }
            }
            self.report.events += 1;
            self.next_event_id = event.id + 1;
        }
        self.events = events;
        self.events.clear();
    }

    /// Ends a restarted stage whose input ended before it started (see
    /// [`Resume::input_ended_at`]): the gap up to `end`, then the end of stream.
    pub fn end_without_input<S: Service>(&mut self, end: u64, out: &EventPublisher<S>) {
        let t_in = clock::monotonic_ns();
        let channels = self.site.channels.len() as u32;
        let fs = self.site.sample_rate_hz;
        let mut eos =
            RawHeader { first_sample: end, sample_rate_hz: fs, channels, ..RawHeader::default() };
        match self.resume.as_ref().and_then(|r| r.raw_stream_epoch) {
            Some((stream, epoch)) => (eos.stream_id, eos.epoch) = (stream, epoch),
            // Without the stream's id and epoch the raw log cannot be read.
            None => {
                if let Some(r) = self.resume.as_mut() {
                    r.raw_log = None;
                }
            }
        }
        self.check_continuity(&eos, out, t_in);
        // What the catch-up left open ends with the stream.
        self.detector.flush(&mut self.events);
        self.publish(out, t_in);
        let mut h = end_of_stream_header(self.next_event_id, channels, fs);
        h.trace.set_in(Stage::Filter, t_in);
        h.trace.set_out(Stage::Filter, clock::monotonic_ns());
        if let Err(e) = out.patiently(MARKER_SEND_TIMEOUT, |o| o.send_slice(&h, &[])) {
            log_warn!("end of stream not delivered on event: {e}");
        }
        self.report.end_of_stream = true;
        log_info!("restarted after the end of the raw stream: end of stream sent");
    }

    /// Handles one raw block (header and payload read in place).
    pub fn on_raw<S: Service>(
        &mut self,
        h: &RawHeader,
        payload: &[f32],
        out: &EventPublisher<S>,
    ) -> Flow {
        let t_in = clock::monotonic_ns();
        let channels = self.site.channels.len();
        if h.channels as usize != channels
            || (h.sample_rate_hz - self.site.sample_rate_hz).abs() > 1e-9 * self.site.sample_rate_hz
        {
            self.report.rejected_blocks += 1;
            if self.report.rejected_blocks.is_power_of_two() {
                log_warn!(
                    "raw block {}: {} channels at {} Hz, the site has {channels} at {} Hz: skipped ({} so far)",
                    h.sequence,
                    h.channels,
                    h.sample_rate_hz,
                    self.site.sample_rate_hz,
                    self.report.rejected_blocks
                );
            }
            return Flow::Continue;
        }
        let id = (h.stream_id, h.epoch);
        if self.stream != Some(id) {
            if self.stream.is_some() {
                log_info!("new raw stream {id:?}: the detector restarts");
                self.detector.flush(&mut self.events);
                self.publish(out, t_in);
                self.traces.clear();
            }
            self.stream = Some(id);
            self.next_sequence = h.sequence;
        }
        if h.sequence != self.next_sequence {
            self.report.sequence_gaps += 1;
            log_warn!("raw: expected block {}, got {}", self.next_sequence, h.sequence);
        }
        self.next_sequence = h.sequence + 1;
        if !h.is_end_of_stream() {
            // (Samples lost upstream: the detector also closes any open event at the jump.)
            self.check_continuity(h, out, t_in);
        }
        if h.first_sample_wall_ns != 0 {
            self.wall0_ns = h
                .first_sample_wall_ns
                .saturating_sub((h.first_sample as f64 / h.sample_rate_hz * 1e9) as u64);
        }
        self.last_trace = h.trace;
        if h.is_end_of_stream() {
            self.detector.flush(&mut self.events);
            self.publish(out, t_in);
            let mut eos =
                end_of_stream_header(self.next_event_id, channels as u32, h.sample_rate_hz);
            eos.stream_id = h.stream_id;
            eos.epoch = h.epoch;
            eos.trace = h.trace;
            eos.trace.set_in(Stage::Filter, t_in);
            eos.trace.set_out(Stage::Filter, clock::monotonic_ns());
            if let Err(e) = out.patiently(MARKER_SEND_TIMEOUT, |o| o.send_slice(&eos, &[])) {
                log_warn!("end of stream not delivered on event: {e}");
            }
            self.report.end_of_stream = true;
            log_info!(
                "end of stream: {} blocks, {} samples, {} events",
                self.report.blocks,
                self.report.samples,
                self.report.events
            );
            return Flow::Stop;
        }
        self.remember_trace(h.first_sample + u64::from(h.samples), h.trace);
        match self.detector.push_block(h.first_sample, payload, &mut self.events) {
            Ok(_) => {
                self.report.blocks += 1;
                self.report.samples += u64::from(h.samples);
            }
            Err(e) => {
                self.report.rejected_blocks += 1;
                log_warn!("raw block {}: {e}: skipped", h.sequence);
            }
        }
        if !self.events.is_empty() {
            self.publish(out, t_in);
        }
        Flow::Continue
    }
}

/// Runs the filter stage on the bus of `bus` until end of stream, a signal or the stop flag.
/// `ready` is called once the ports exist and are connected. After the end of stream it
/// lingers until its readers are gone, at most [`DEFAULT_LINGER`] ([`crate::linger`]).
/// `resume`: this stage takes over from a crashed one ([`Resume`]).
pub fn run_filter<S: Service>(
    bus: &BusConfig,
    site: &Site,
    resume: Option<Resume>,
    settings: &StageSettings,
    ready: &mut dyn FnMut(),
) -> Result<FilterReport, StageError>
where
    Listener<S>: SynchronousMultiplexing,
{
    let ended_at = resume.as_ref().and_then(|r| r.input_ended_at);
    let mut state = match resume {
        Some(r) => FilterState::resuming(site, r)?,
        None => FilterState::new(site)?,
    };
    // The event publisher's slots sized for the longest window this site's detector can
    // close, so its shared memory never has to grow (and be mapped again by every reader)
    // in the middle of a run.
    let mut bus = bus.clone();
    bus.event_initial_values = bus.event_initial_values.max(state.max_window_values());
    let bus = &bus;
    let node = bus.node::<S>("bwim-filter")?;
    let raw = services::raw(&node, bus)?;
    let ev: EventChannel<S> = services::event(&node, bus)?;
    let input = raw.subscriber()?;
    input.update_connections()?;
    // Windows range from a car's second to a crawling truck's minute: each send frees the
    // pages of its slot beyond its window, so resident memory follows the windows in flight.
    let output = ev.publisher()?.releasing_unused_pages();
    ready();
    // After the end of stream: keep the ports until the readers of event are gone.
    let linger = || linger_after_end(&node, || ev.subscriber_count(), || output.serve_history());
    if let Some(end) = ended_at {
        state.end_without_input(end, &output);
        linger();
        let mut report = state.report.clone();
        report.exit = Some(StageExit::Stopped);
        return Ok(report);
    }
    let exit = {
        let silence = Silence::new("raw samples", settings.silence_warn.unwrap_or_default());
        let heap = HeapTrim::default();
        let mut inlet = on_sample(&input, |s| {
            silence.heard();
            let h = *s.user_header();
            let flow = state.on_raw(&h, s.payload(), &output);
            heap.after_input();
            settings.pause_after_input();
            flow
        });
        if let Some(d) = settings.silence_warn {
            inlet = inlet.with_deadline(d, || silence.missed());
        }
        run_stage(&mut [&mut inlet], settings)?
    };
    if state.report.end_of_stream {
        linger();
    }
    let mut report = state.report.clone();
    report.exit = Some(exit);
    Ok(report)
}
