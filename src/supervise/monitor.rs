//! The vehicle monitor: a subscriber to **vehicle** that counts the records, pools their
//! traces into the latency histograms and, when asked, keeps the records — for whatever
//! process publishes them (our `bwim-weigh`, an external weigher, or the in-process threads).
//!
//! It runs on a thread of its own with its own node (ports are not `Send`), blocks on the bus
//! stage loop, and ends when its stop flag is set (then drains what is left) or on a
//! termination request. It notices the end of an external weigher's stream: once a publisher
//! was seen on **vehicle** (by the monitor, or by `bwim run` waiting for the external stage:
//! [`Monitor::mark_publisher_seen`]) and none is left, or a record carries the end-of-stream
//! flag, it sends [`Wake::StreamEnded`]. With [`Watch::weighed_all`] it also counts the
//! vehicles identify sent on **axles**: a publisher that leaves without an end of stream the
//! monitor read, having sent fewer records than identify found vehicles (and that does not come
//! back within [`GONE_GRACE`]), crashed or quit, or took unread records with it; the monitor
//! then sends [`Wake::StreamBroken`] instead: the run cannot restart an external weigher, and
//! must not report the vehicles it got as all there were.
//!
//! With `watch_events` it also keeps the books of the run (see `bus/CONTRACT.md`, "Gaps"):
//! every header on **event** (ids, windows) and every outcome on **vehicle** (a vehicle record,
//! a `GAP` record or an `EVENT_DONE` marker), in a shared [`Progress`]: where a restarted stage
//! takes over, and, at the end, the events that got no outcome ([`Progress::unaccounted`]).

use std::cell::RefCell;
use std::collections::{BTreeMap, BTreeSet};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Sender;
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::Duration;

use anyhow::{Context, Result, anyhow};
use bwim_bus::iceoryx2::prelude::{PortFactory, ServiceName, ZeroCopySend};
use bwim_bus::iceoryx2::service::Service;
use bwim_bus::services::VEHICLE_SERVICE;
use bwim_bus::{
    AxlesRecord, BusConfig, EventHeader, Flow, RawHeader, StageSettings, VehicleRecord, axle_flags,
    event_flags, on_sample, run_stage, services, vehicle_flags,
};

use super::Wake;
use super::latency::LatencyStats;

/// What the monitor saw.
#[derive(Debug, Clone, Default)]
pub struct Seen {
    /// Vehicle records received (end-of-stream markers excluded).
    pub vehicles: u64,
    /// Their latency histograms.
    pub latency: LatencyStats,
    /// The records, if kept.
    pub records: Vec<VehicleRecord>,
    /// Raw samples (frames) seen, if raw was watched.
    pub raw_frames: u64,
    /// Raw blocks seen (end-of-stream marker excluded).
    pub raw_blocks: u64,
    /// `last_sample_mono_ns` of the first and the last raw block (0 if none).
    pub raw_first_ns: u64,
    /// See [`Seen::raw_first_ns`].
    pub raw_last_ns: u64,
    /// Sample rate announced on raw (Hz; 0 if none seen).
    pub raw_rate_hz: f64,
    /// `weigh.out_ns` of the last vehicle record (0 if none).
    pub last_vehicle_ns: u64,
    /// `GAP` records seen on **vehicle** (kept in [`Seen::records`] too, if records are kept).
    pub gap_records: u64,
    /// Gap records per reason (`gap_reason` code, count), in code order.
    pub gap_reasons: std::collections::BTreeMap<u32, u64>,
    /// `EVENT_DONE` markers seen.
    pub events_done: u64,
}

/// One event window as announced on **event**.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventSpan {
    /// Event id.
    pub event_id: u64,
    /// Stream index of its first sample.
    pub first_sample: u64,
    /// Samples in it.
    pub samples: u64,
    /// Sample rate (Hz).
    pub sample_rate_hz: f64,
    /// Wall-clock time of its first sample (ns since the Unix epoch; 0 = unknown).
    pub wall_ns: u64,
}

/// The books of a run, shared between the monitor thread and the supervisor.
#[derive(Debug, Clone, Default)]
pub struct Progress {
    /// The event with the highest id seen on **event** (a `GAP` header included).
    pub last_event: Option<EventSpan>,
    /// Stream index of the first raw sample seen (with `watch_raw`).
    pub first_raw_sample: Option<u64>,
    /// Highest event id with an outcome on **vehicle**.
    pub last_outcome: Option<u64>,
    /// The end of stream seen on **raw**: one past the last sample.
    pub raw_ended_at: Option<u64>,
    /// Stream id and epoch of the last raw block seen.
    pub raw_stream: Option<(u32, u32)>,
    /// The end of stream was seen on **event**.
    pub event_ended: bool,
    /// The end of stream was seen on **axles**.
    pub axles_ended: bool,
    /// Highest event id whose last axles record (`LAST_OF_EVENT`) was seen on **axles**.
    pub last_identified: Option<u64>,
    /// Events seen on **event** with no outcome yet.
    open: BTreeMap<u64, EventSpan>,
    /// Outcomes whose event header has not been seen (yet).
    early: BTreeSet<u64>,
}

impl Progress {
    fn event(&mut self, h: &EventHeader) {
        let span = EventSpan {
            event_id: h.event_id,
            first_sample: h.first_sample,
            samples: u64::from(h.samples),
            sample_rate_hz: h.sample_rate_hz,
            wall_ns: h.first_sample_wall_ns,
        };
        if self.last_event.is_none_or(|e| e.event_id < h.event_id) {
            self.last_event = Some(span);
        }
        if !self.early.remove(&h.event_id) {
            self.open.insert(h.event_id, span);
        }
    }

    fn outcome(&mut self, event_id: u64) {
        self.last_outcome = Some(self.last_outcome.map_or(event_id, |l| l.max(event_id)));
        if self.open.remove(&event_id).is_none() {
            self.early.insert(event_id);
        }
    }

    /// The marks of the books without the per-event sets (what a restart needs).
    pub fn clone_marks(&self) -> Progress {
        Progress {
            last_event: self.last_event,
            first_raw_sample: self.first_raw_sample,
            last_outcome: self.last_outcome,
            raw_ended_at: self.raw_ended_at,
            raw_stream: self.raw_stream,
            event_ended: self.event_ended,
            axles_ended: self.axles_ended,
            last_identified: self.last_identified,
            open: BTreeMap::new(),
            early: BTreeSet::new(),
        }
    }

    /// Events seen on **event** that have no outcome on **vehicle**, oldest first.
    pub fn unaccounted(&self) -> Vec<EventSpan> {
        self.open.values().copied().collect()
    }

    /// Where a restarted filter stage takes over: the next event id and the sample up to
    /// which the stream was searched (the end of the last event, else the first raw sample).
    ///
    /// Always after the last event seen, with new ids: the events the dead filter had sent
    /// that its readers had not yet taken either still reach them or are lost with its
    /// shared memory (both happen, depending on when iceoryx2 cleans the dead node) and then
    /// become `NOT_IDENTIFIED` gaps. Searching them again under their old ids was tried: an
    /// old window that still reached identify was then joined with a new window of the same
    /// id (wrong weights); under new ids they would be counted twice.
    pub fn filter_resume(&self) -> (u64, u64) {
        match self.last_event {
            Some(e) => (e.event_id + 1, e.first_sample + e.samples),
            None => (0, self.first_raw_sample.unwrap_or(0)),
        }
    }
}

/// [`Progress`] behind a lock.
pub type SharedProgress = Arc<Mutex<Progress>>;

/// Runs `f` on the progress (a poisoned lock still holds valid books).
pub fn with_progress<T>(p: &SharedProgress, f: impl FnOnce(&mut Progress) -> T) -> T {
    f(&mut p.lock().unwrap_or_else(PoisonError::into_inner))
}

/// A running monitor.
pub struct Monitor {
    stop: Arc<AtomicBool>,
    handle: JoinHandle<Result<Seen>>,
    progress: SharedProgress,
    publisher_seen: Arc<AtomicBool>,
}

/// What the monitor watches besides **vehicle**.
#[derive(Debug, Clone, Copy, Default)]
pub struct Watch {
    /// Keep the vehicle records.
    pub keep_records: bool,
    /// Count the raw blocks and samples.
    pub raw: bool,
    /// Keep the books of **event** against **vehicle** ([`Progress`]).
    pub events: bool,
    /// Print a status line on stderr this often (`None`: never): vehicles, gaps by reason,
    /// signal seen, events in the pipeline, and a raw stream gone silent.
    pub status_every: Option<Duration>,
    /// Count the vehicles identify sends on **axles**: a vehicle publisher (an external
    /// weigher) that leaves without an end of stream, having sent fewer records (vehicles,
    /// gaps, `EVENT_DONE` markers) than that, broke the stream rather than ended it.
    pub weighed_all: bool,
}

/// How long a vehicle publisher that left short of identify's vehicles may stay gone before
/// the stream is called broken (a weigher restarted by its own supervisor comes back).
pub const GONE_GRACE: Duration = Duration::from_secs(3);

/// Whether a vehicle record is an end-of-stream marker rather than a vehicle.
pub type EndMarker = fn(&VehicleRecord) -> bool;

impl Monitor {
    /// Starts the monitor on service kind `S`; returns once its subscriber exists (so no
    /// record published afterwards is missed).
    pub fn start<S: Service + 'static>(
        config: &BusConfig,
        watch: Watch,
        end_marker: EndMarker,
        tx: Sender<Wake>,
    ) -> Result<Self>
    where
        bwim_bus::iceoryx2::port::listener::Listener<S>:
            bwim_bus::iceoryx2::prelude::SynchronousMultiplexing,
    {
        let stop = Arc::new(AtomicBool::new(false));
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let config = config.clone();
        let flag = stop.clone();
        let progress = SharedProgress::default();
        let books = progress.clone();
        let publisher_seen = Arc::new(AtomicBool::new(false));
        let seen = publisher_seen.clone();
        let handle = std::thread::Builder::new()
            .name("bwim-monitor".into())
            .spawn(move || {
                let ends = Ends { end_marker, publisher_seen: &seen, tx: &tx };
                run::<S>(&config, watch, ends, &flag, &books, &ready_tx)
            })
            .context("starting the vehicle monitor thread")?;
        match ready_rx.recv_timeout(Duration::from_secs(30)) {
            Ok(()) => Ok(Monitor { stop, handle, progress, publisher_seen }),
            Err(_) => match handle.join() {
                Ok(Err(e)) => Err(e.context("vehicle monitor")),
                _ => Err(anyhow!("the vehicle monitor did not start")),
            },
        }
    }

    /// The books of the run so far (with [`Watch::events`]).
    pub fn progress(&self) -> SharedProgress {
        self.progress.clone()
    }

    /// Tells the monitor that a vehicle publisher exists (`bwim run` saw an external weigher
    /// connect), so that its leaving ends the stream even if the monitor's own checks (every
    /// 250 ms of silence) never caught it alive: a weigher that lived shorter than that and
    /// left without lingering (its records lost with its shared memory) would otherwise
    /// leave the run waiting for the supervisor's 60 s idle limit.
    pub fn mark_publisher_seen(&self) {
        self.publisher_seen.store(true, Ordering::SeqCst);
    }

    /// Stops the monitor (after it drained what is pending) and returns what it saw.
    pub fn finish(self) -> Result<Seen> {
        self.stop.store(true, Ordering::SeqCst);
        self.handle.join().map_err(|_| anyhow!("the vehicle monitor thread panicked"))?
    }
}

/// Raw silent at least this long is said so in the status line.
const RAW_SILENT_STATUS: Duration = Duration::from_secs(10);

/// One status line of a running pipeline ([`Watch::status_every`]).
fn status_line(s: &Seen, watch: Watch, books: &SharedProgress) -> String {
    let mut line = format!("{} vehicle(s), {} gap record(s)", s.vehicles, s.gap_records);
    if !s.gap_reasons.is_empty() {
        line.push_str(&format!(" ({})", crate::cmd::run::gap_reasons_text(s)));
    }
    if watch.raw && s.raw_rate_hz > 0.0 {
        line.push_str(&format!(", {:.0} s of signal", s.raw_frames as f64 / s.raw_rate_hz));
    }
    if watch.events {
        let (open, ended) = with_progress(books, |p| (p.open.len(), p.raw_ended_at.is_some()));
        line.push_str(&format!(", {open} event(s) in the pipeline"));
        let quiet = bwim_bus::clock::monotonic_ns().saturating_sub(s.raw_last_ns);
        if !ended && s.raw_last_ns > 0 && quiet >= RAW_SILENT_STATUS.as_nanos() as u64 {
            line.push_str(&format!(", raw silent for {:.0} s", quiet as f64 / 1e9));
        }
    }
    line
}

fn count_publishers<S: Service>(node: &bwim_bus::iceoryx2::node::Node<S>) -> Option<usize> {
    let name = ServiceName::new(VEHICLE_SERVICE).ok()?;
    let f = node.service_builder(&name).publish_subscribe::<VehicleRecord>().open().ok()?;
    Some(f.dynamic_config().number_of_publishers())
}

/// How the monitor tells the end of the stream: a marker record, or the publisher gone.
struct Ends<'a> {
    end_marker: EndMarker,
    /// A vehicle publisher was seen (by the monitor, or by `bwim run`).
    publisher_seen: &'a AtomicBool,
    tx: &'a Sender<Wake>,
}

fn run<S: Service>(
    config: &BusConfig,
    watch: Watch,
    ends: Ends<'_>,
    stop: &Arc<AtomicBool>,
    books: &SharedProgress,
    ready: &Sender<()>,
) -> Result<Seen>
where
    bwim_bus::iceoryx2::port::listener::Listener<S>:
        bwim_bus::iceoryx2::prelude::SynchronousMultiplexing,
    VehicleRecord: ZeroCopySend,
{
    let node = config.node::<S>("bwim-monitor").context("monitor node")?;
    let channel = services::vehicle(&node, config).context("opening vehicle")?;
    let sub = channel.subscriber().context("vehicle subscriber")?;
    sub.update_connections().context("vehicle subscriber")?;
    let keep = watch.keep_records;
    let raw_channel =
        if watch.raw { Some(services::raw(&node, config).context("opening raw")?) } else { None };
    let raw_sub = match &raw_channel {
        Some(c) => Some(c.subscriber().context("raw subscriber")?),
        None => None,
    };
    if let Some(r) = &raw_sub {
        r.update_connections().context("raw subscriber")?;
    }
    let event_channel = if watch.events {
        Some(services::event(&node, config).context("opening event")?)
    } else {
        None
    };
    let axles_channel = if watch.events || watch.weighed_all {
        Some(services::axles(&node, config).context("opening axles")?)
    } else {
        None
    };
    let axles_sub = match &axles_channel {
        Some(c) => Some(c.subscriber().context("axles subscriber")?),
        None => None,
    };
    if let Some(a) = &axles_sub {
        a.update_connections().context("axles subscriber")?;
    }
    let event_sub = match &event_channel {
        Some(c) => Some(c.subscriber().context("event subscriber")?),
        None => None,
    };
    if let Some(e) = &event_sub {
        e.update_connections().context("event subscriber")?;
    }
    let _ = ready.send(());

    let seen = RefCell::new(Seen::default());
    let Ends { end_marker, publisher_seen, tx } = ends;
    let ended = RefCell::new(false);
    // The stream's end (or break) is told once.
    let finish = |wake: Wake| {
        if !ended.replace(true) {
            let _ = tx.send(wake);
        }
    };
    let end = |why: &str| finish(Wake::StreamEnded(why.to_string()));
    // Vehicles identify sent on axles; since when no vehicle publisher is left.
    let identified = std::cell::Cell::new(0_u64);
    let gone_since = std::cell::Cell::new(None::<std::time::Instant>);
    let take = |r: &VehicleRecord| {
        publisher_seen.store(true, Ordering::SeqCst);
        if end_marker(r) {
            end("end of stream on vehicle");
            return;
        }
        if watch.events {
            with_progress(books, |p| p.outcome(r.event_id));
        }
        let mut s = seen.borrow_mut();
        if r.flags & vehicle_flags::EVENT_DONE != 0 {
            s.events_done += 1;
            return;
        }
        if r.flags & vehicle_flags::GAP != 0 {
            s.gap_records += 1;
            *s.gap_reasons.entry(r.vehicle_index).or_default() += 1;
            if keep {
                s.records.push(*r);
            }
            return;
        }
        s.vehicles += 1;
        s.last_vehicle_ns = s.last_vehicle_ns.max(r.trace.get(bwim_bus::Stage::Weigh).out_ns);
        s.latency.add(&r.trace);
        if keep {
            s.records.push(*r);
        }
    };
    let status_at = std::cell::Cell::new(std::time::Instant::now());
    let status = || {
        let Some(every) = watch.status_every else { return };
        if status_at.get().elapsed() < every {
            return;
        }
        status_at.set(std::time::Instant::now());
        eprintln!("bwim run: status: {}", status_line(&seen.borrow(), watch, books));
    };
    let check_publishers = || match count_publishers(&node) {
        Some(0) if publisher_seen.load(Ordering::SeqCst) => {
            let records = {
                let s = seen.borrow();
                s.vehicles + s.gap_records + s.events_done
            };
            if !watch.weighed_all || records >= identified.get() {
                end("the vehicle publisher left");
                return;
            }
            let since = gone_since.get().unwrap_or_else(std::time::Instant::now);
            gone_since.set(Some(since));
            if since.elapsed() >= GONE_GRACE {
                finish(Wake::StreamBroken(format!(
                    "the vehicle publisher left without an end of stream, short of identify's \
                     vehicles: {records} record(s) came for {} identified (it crashed or quit, \
                     or left before its records were read); the others were not weighed",
                    identified.get()
                )));
            }
        }
        Some(n) if n > 0 => {
            publisher_seen.store(true, Ordering::SeqCst);
            gone_since.set(None);
        }
        _ => {}
    };
    let mut inlet = on_sample(&sub, |sample| {
        take(sample.payload());
        status();
        Flow::Continue
    })
    .with_deadline(Duration::from_millis(250), || {
        check_publishers();
        status();
        Flow::Continue
    });
    let take_event = |h: &EventHeader| {
        with_progress(books, |p| {
            if h.flags & event_flags::END_OF_STREAM == 0 {
                p.event(h);
            } else {
                p.event_ended = true;
            }
        });
    };
    let take_axles = |a: &AxlesRecord| {
        if a.flags & axle_flags::END_OF_STREAM != 0 {
            if watch.events {
                with_progress(books, |p| p.axles_ended = true);
            }
            return;
        }
        if a.flags & axle_flags::NO_VEHICLE == 0 {
            identified.set(identified.get() + 1);
        }
        if watch.events && a.flags & axle_flags::LAST_OF_EVENT != 0 {
            with_progress(books, |p| {
                p.last_identified =
                    Some(p.last_identified.map_or(a.event_id, |l| l.max(a.event_id)));
            });
        }
    };
    let take_raw = |h: &RawHeader| {
        if h.is_end_of_stream() {
            if watch.events {
                with_progress(books, |p| p.raw_ended_at = Some(h.first_sample));
            }
            return;
        }
        if watch.events {
            with_progress(books, |p| {
                p.first_raw_sample.get_or_insert(h.first_sample);
                p.raw_stream = Some((h.stream_id, h.epoch));
            });
        }
        let mut s = seen.borrow_mut();
        s.raw_blocks += 1;
        s.raw_frames += u64::from(h.samples);
        if s.raw_first_ns == 0 {
            s.raw_first_ns = h.last_sample_mono_ns;
        }
        s.raw_last_ns = h.last_sample_mono_ns;
        s.raw_rate_hz = h.sample_rate_hz;
    };
    let settings = StageSettings { stop: Some(stop.clone()), ..StageSettings::default() };
    {
        let mut raw_inlet = raw_sub.as_ref().map(|r| {
            on_sample(r, |sample| {
                take_raw(sample.user_header());
                Flow::Continue
            })
        });
        let mut event_inlet = event_sub.as_ref().map(|e| {
            on_sample(e, |sample| {
                take_event(sample.user_header());
                Flow::Continue
            })
        });
        let mut axles_inlet = axles_sub.as_ref().map(|a| {
            on_sample(a, |sample| {
                take_axles(sample.payload());
                Flow::Continue
            })
        });
        let mut inlets: Vec<&mut dyn bwim_bus::Inlet<'_, S>> = vec![&mut inlet];
        if let Some(a) = axles_inlet.as_mut() {
            inlets.push(a);
        }
        if let Some(r) = raw_inlet.as_mut() {
            inlets.push(r);
        }
        if let Some(e) = event_inlet.as_mut() {
            inlets.push(e);
        }
        run_stage::<S>(&mut inlets, &settings).context("vehicle monitor loop")?;
    }
    drop(inlet);
    if let Some(e) = &event_sub {
        while let Some(sample) = e.receive().context("event monitor")? {
            take_event(sample.user_header());
        }
    }
    while let Some(sample) = sub.receive().context("vehicle monitor")? {
        take(sample.payload());
    }
    if let Some(r) = &raw_sub {
        while let Some(sample) = r.receive().context("raw monitor")? {
            take_raw(sample.user_header());
        }
    }
    Ok(seen.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;
    use bwim_bus::iceoryx2::prelude::ipc;

    /// Removes the prefix's shared-memory files when the test ends, passed or not.
    struct RemoveFiles(String);

    impl Drop for RemoveFiles {
        fn drop(&mut self) {
            bwim_bus::leftovers::remove(&self.0);
        }
    }

    #[test]
    fn a_publisher_seen_by_the_run_ends_the_stream_when_it_leaves() {
        let config = BusConfig::with_prefix(format!("bwmon{}_", std::process::id()));
        let _files = RemoveFiles(config.prefix.clone());
        let (tx, rx) = std::sync::mpsc::channel();
        let monitor = Monitor::start::<ipc::Service>(&config, Watch::default(), |_| false, tx)
            .expect("monitor");
        {
            // A weigher that lives far shorter than the monitor's 250 ms check and sends
            // nothing: only `bwim run` saw it (its wait for the external stage).
            let node = config.node::<ipc::Service>("short-lived-weigher").expect("node");
            let vehicle = services::vehicle(&node, &config).expect("vehicle service");
            let _publisher = vehicle.publisher().expect("publisher");
            monitor.mark_publisher_seen();
        }
        match rx.recv_timeout(Duration::from_secs(20)) {
            Ok(Wake::StreamEnded(why)) => assert!(why.contains("publisher left"), "{why}"),
            other => panic!("expected the stream to end, got {other:?}"),
        }
        let seen = monitor.finish().expect("monitor result");
        assert_eq!(seen.vehicles, 0);
        assert!(super::super::cleanup::after_run(&config).is_some(), "no node left");
        assert!(bwim_bus::leftovers::find(&config.prefix).is_empty(), "files left");
    }

    #[test]
    fn a_weigher_that_leaves_short_of_the_identified_vehicles_breaks_the_stream() {
        let config = BusConfig::with_prefix(format!("bwmob{}_", std::process::id()));
        let _files = RemoveFiles(config.prefix.clone());
        let (tx, rx) = std::sync::mpsc::channel();
        let watch = Watch { weighed_all: true, ..Watch::default() };
        let monitor =
            Monitor::start::<ipc::Service>(&config, watch, |_| false, tx).expect("monitor");
        let node = config.node::<ipc::Service>("identify").expect("node");
        let axles = services::axles(&node, &config).expect("axles service");
        let identify = axles.publisher().expect("axles publisher");
        let started = std::time::Instant::now();
        {
            // Identify found two vehicles; the weigher sends one record and leaves.
            let node = config.node::<ipc::Service>("weigher").expect("node");
            let vehicle = services::vehicle(&node, &config).expect("vehicle service");
            let weigher = vehicle.publisher().expect("vehicle publisher");
            monitor.mark_publisher_seen();
            for i in 0..2 {
                let flags = if i == 1 { axle_flags::LAST_OF_EVENT } else { 0 };
                let a = AxlesRecord { event_id: 0, vehicle_index: i, flags, ..Default::default() };
                identify.send(&a).expect("axles");
            }
            weigher.send(&VehicleRecord { event_id: 0, ..Default::default() }).expect("vehicle");
            std::thread::sleep(Duration::from_millis(300));
        }
        match rx.recv_timeout(Duration::from_secs(20)) {
            Ok(Wake::StreamBroken(why)) => {
                assert!(why.contains("1 record(s) came for 2 identified"), "{why}")
            }
            other => panic!("expected a broken stream, got {other:?}"),
        }
        assert!(started.elapsed() >= GONE_GRACE, "given the grace to come back");
        drop((identify, axles, node));
        let seen = monitor.finish().expect("monitor result");
        assert_eq!(seen.vehicles, 1);
        assert!(super::super::cleanup::after_run(&config).is_some(), "no node left");
    }
}
