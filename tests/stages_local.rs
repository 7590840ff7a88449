//! The stage loops of `bwim-stages` (filter, identify, weigh) run as threads on a simulated
//! stream published with `RawSource`, and must give exactly the records of the in-process
//! `bwim::pipeline::Pipeline` on the same samples; the records also survive the sinks.
//!
//! Each thread owns its node and ports (as processes would). iceoryx2's `ipc::Service` is used
//! between the threads, isolated by a prefix unique to this test process (the contract notes
//! that `local::Service` misbehaved with backpressure between threads); the stage code is the
//! same generic code either way.

use std::sync::mpsc;
use std::time::Duration;

use bwim::pipeline::Pipeline;
use bwim::record::VehicleRecord;
use bwim_bus::iceoryx2::prelude::ipc;
use bwim_bus::{BusConfig, StageSettings};
use bwim_sim::traffic::{TrafficConfig, TrafficGenerator, VehicleSpec};
use bwim_sim::{BridgeModel, SimSettings, Simulation};
use bwim_site::Site;
use bwim_stages::pacing::Pacer;
use bwim_stages::sinks::read_records;
use bwim_stages::source::{RawSource, SourceSpec};
use bwim_stages::{WeighOptions, run_filter, run_identify, run_weigh};

type I = ipc::Service;

/// The built-in simulated site with its FE model's theoretical influence lines (as
/// `bwim`'s `builtin_site`).
fn site() -> (Site, BridgeModel) {
    let site = bwim_sim::default_site_with_lines().expect("built-in site");
    let bridge = BridgeModel::from_site(&site).expect("bridge model");
    (site, bridge)
}

/// `n` vehicles of seeded random traffic, simulated to the end (as `bwim-acquire sim`).
fn simulate(site: &Site, bridge: &BridgeModel, n: usize, seed: u64) -> Vec<f32> {
    let lanes: Vec<(u32, f64)> = site.lanes.iter().map(|l| (l.id, l.centre_y_m)).collect();
    let vehicles: Vec<VehicleSpec> = TrafficGenerator::new(TrafficConfig::default(), &lanes, seed)
        .expect("traffic")
        .take(n)
        .collect();
    simulate_vehicles(site, bridge, vehicles, seed)
}

/// `vehicles` simulated to the last one's exit and the simulator's tail, noise 0.5 µε (seed
/// `seed`).
fn simulate_vehicles(
    site: &Site,
    bridge: &BridgeModel,
    vehicles: Vec<VehicleSpec>,
    seed: u64,
) -> Vec<f32> {
    let settings = SimSettings {
        seed,
        noise: bwim_sim::measure::NoiseLevel::AbsoluteMicrostrain(0.5),
        ..SimSettings::default()
    };
    let end_s = vehicles
        .iter()
        .filter_map(|v| v.time_at_m(bridge.length_m() + v.truck.model().length_m()))
        .fold(0.0_f64, f64::max)
        + settings.tail_s;
    let mut sim = Simulation::new(bridge, site, vehicles.into_iter(), &settings).expect("sim");
    let frames = (end_s * sim.fs_hz()).ceil() as usize;
    let mut out = vec![0.0f32; frames * sim.channels()];
    sim.next_block(&mut out).expect("simulate");
    out
}

fn watchdog<T: Send + 'static>(secs: u64, body: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    let h = std::thread::spawn(move || {
        let r = body();
        let _ = tx.send(());
        r
    });
    match rx.recv_timeout(Duration::from_secs(secs)) {
        Ok(()) => h.join().expect("test body"),
        Err(mpsc::RecvTimeoutError::Disconnected) => match h.join() {
            Ok(r) => r,
            Err(p) => std::panic::resume_unwind(p),
        },
        Err(mpsc::RecvTimeoutError::Timeout) => panic!("watchdog: still running after {secs} s"),
    }
}

/// Runs the three stage loops as threads and publishes `samples` in blocks of `block`.
fn run_threads(
    prefix: &str,
    site: &Site,
    samples: Vec<f32>,
    block: usize,
    records: Vec<std::path::PathBuf>,
) -> (Vec<VehicleRecord>, bwim_stages::IdentifyReport) {
    let bus = BusConfig::with_prefix(prefix);
    let (ready_tx, ready_rx) = mpsc::channel::<&'static str>();
    let settings = StageSettings::default();
    let weigh = {
        let (bus, site, tx, settings) =
            (bus.clone(), site.clone(), ready_tx.clone(), settings.clone());
        std::thread::spawn(move || {
            let options = WeighOptions { records, collect: true, ..WeighOptions::default() };
            run_weigh::<I>(&bus, &site, &options, &settings, &mut || {
                let _ = tx.send("weigh");
            })
            .expect("weigh stage")
        })
    };
    let identify = {
        let (bus, site, tx, settings) =
            (bus.clone(), site.clone(), ready_tx.clone(), settings.clone());
        std::thread::spawn(move || {
            run_identify::<I>(&bus, &site, Default::default(), &settings, &mut || {
                let _ = tx.send("identify");
            })
            .expect("identify stage")
        })
    };
    let filter = {
        let (bus, site, tx, settings) = (bus.clone(), site.clone(), ready_tx, settings.clone());
        std::thread::spawn(move || {
            run_filter::<I>(&bus, &site, None, &settings, &mut || {
                let _ = tx.send("filter");
            })
            .expect("filter stage")
        })
    };
    for _ in 0..3 {
        ready_rx.recv_timeout(Duration::from_secs(30)).expect("stage ready");
    }
    let channels = site.channels.len();
    let spec = SourceSpec {
        node_name: "test-source".into(),
        stream_id: 0,
        channels,
        fs: site.sample_rate_hz,
        first_sample: 0,
        wall0_ns: 0,
        connect_grace: Duration::from_millis(50),
    };
    let mut source = RawSource::<I>::new(&bus, &spec).expect("source");
    let pacer = Pacer::new(0, site.sample_rate_hz, 0.0);
    for chunk in samples.chunks(block * channels) {
        source.send_copy(chunk, Some(&pacer), None);
    }
    source.end_of_stream().expect("end of stream");
    assert_eq!(source.report().undelivered, 0, "every raw block reached the filter");
    let f = filter.join().expect("filter thread");
    let i = identify.join().expect("identify thread");
    let w = weigh.join().expect("weigh thread");
    assert!(f.end_of_stream && i.end_of_stream && w.end_of_stream, "{f:?} {i:?}");
    assert_eq!(f.events, i.events, "identify saw every event");
    assert_eq!(w.events, f.events, "weigh joined every event");
    assert_eq!(w.incomplete_joins, 0);
    drop(source);
    (w.records, i)
}

#[test]
fn stage_threads_give_the_pipelines_records() {
    let prefix = format!("bwst{}_", std::process::id());
    let p = prefix.clone();
    watchdog(240, move || {
        let (site, bridge) = site();
        let samples = simulate(&site, &bridge, 12, 7);
        let mut pipeline = Pipeline::new(&site).expect("pipeline");
        let outcomes = pipeline.run_all(&samples, 1024).expect("pipeline run");
        let expected: Vec<VehicleRecord> =
            outcomes.iter().flat_map(|o| o.records.iter().cloned()).collect();
        assert!(
            expected.len() >= 6,
            "the reference finds most of the 12 vehicles: {} ({} events)",
            expected.len(),
            outcomes.len()
        );
        let dir = std::env::temp_dir().join(format!("bwim-stages-local-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        let files: Vec<_> = ["r.jsonl", "r.csv", "r.sqlite"].iter().map(|f| dir.join(f)).collect();
        // Another block size than the reference: the detector is block-size independent.
        let (got, _) = run_threads(&p, &site, samples.clone(), 300, files.clone());
        assert_eq!(got, expected, "stage threads vs in-process pipeline");
        // The source sends flat out, so events wait for identify: with four threads they are
        // identified several at once, and the records must not change.
        let mut four = site.clone();
        four.identify.stage_threads = 4;
        let (got4, report) = run_threads(&format!("{p}t4"), &four, samples, 300, Vec::new());
        assert!(report.identified_in_parallel > 0, "no event waited: {report:?}");
        assert_eq!(got4, expected, "four identify threads vs in-process pipeline");
        for f in &files {
            let back = read_records(f).expect("read sink");
            assert_eq!(back, expected, "sink {}", f.display());
        }
        let _ = std::fs::remove_dir_all(&dir);
    });
    bwim_bus::leftovers::remove(&prefix);
}

/// The first event of one simulated truck (seed 3), as the filter stage publishes it.
fn one_truck_event(site: &Site, bridge: &BridgeModel) -> (bwim_bus::EventHeader, Vec<f32>) {
    first_event(site, &simulate(site, bridge, 1, 3))
}

/// The first event of a simulated stream, as the filter stage publishes it.
fn first_event(site: &Site, samples: &[f32]) -> (bwim_bus::EventHeader, Vec<f32>) {
    let mut detector = bwim_filter::EventDetector::new(site).expect("detector");
    let mut events = Vec::new();
    detector.push_block(0, samples, &mut events).expect("detect");
    detector.flush(&mut events);
    let event = events.iter().find(|e| e.len > 0).expect("an event");
    bwim_stages::process::EventStages::new(site).expect("stages").wire_event(event)
}

/// The weigh step low-passes and keeps only the channels the weighing reads (every lane's
/// `weigh_channels`): the same values as the whole window low-passed, and a change in any
/// other channel changes nothing of the weighing.
#[test]
fn the_weigh_step_keeps_and_reads_only_the_weighed_channels() {
    use bwim_filter::Lowpass;
    use bwim_stages::event_window::EventView;
    use bwim_stages::process::{IdentifyStep, WeighStep};
    let (site, bridge) = site();
    let (h, data) = one_truck_event(&site, &bridge);
    let nc = site.channels.len();
    let view = EventView::new(&h, &data, nc).expect("view");
    let (axles, err) = IdentifyStep::new(&site).expect("identify").axles(&view);
    assert!(err.is_none(), "{err:?}");
    let step = WeighStep::new(&site).expect("weigh");
    let weighed: Vec<usize> = ["G1_x10", "G2_x10", "G3_x10", "G4_x10"]
        .iter()
        .map(|c| site.channel_index(c).expect("channel"))
        .collect();
    let mut sorted = weighed.clone();
    sorted.sort_unstable();
    assert_eq!(step.channels(), sorted.as_slice(), "the default site weighs its midspan gauges");
    let prepared = step.prepare(&view);
    let kept = prepared.filtered.as_ref().expect("low-passed");
    let n = view.len();
    assert_eq!(kept.len(), n * 4, "4 of {nc} channels kept");
    // Equal to the whole window low-passed, channel by channel.
    let mut lp =
        Lowpass::design(h.filter_order as usize, h.cutoff_hz, h.sample_rate_hz).expect("design");
    let all = view.to_f64();
    let mut out = vec![0.0; all.len()];
    lp.filtfilt_channels(&all, nc, &mut out).expect("filtfilt");
    for (k, &c) in step.channels().iter().enumerate() {
        for i in 0..n {
            assert_eq!(kept[k * n + i], out[c * n + i] as f32, "channel {c} sample {i}");
        }
    }
    let records = step.weigh(&prepared, &mut axles.clone()).records;
    assert!(records.iter().any(|r| r.gvw_kn > 50.0), "the truck weighed: {records:?}");
    // Another channel changed (one the weighing never reads): the same records.
    let other = (0..nc).find(|c| !weighed.contains(c)).expect("an unweighed channel");
    let mut changed = data.clone();
    changed[other * n..(other + 1) * n].iter_mut().enumerate().for_each(|(i, v)| *v += i as f32);
    let view2 = EventView::new(&h, &changed, nc).expect("view");
    let prepared2 = step.prepare(&view2);
    assert_eq!(prepared2.filtered, prepared.filtered);
    assert_eq!(step.weigh(&prepared2, &mut axles.clone()).records, records);
}

/// A weighing that cannot be done loses no vehicle: on the built-in site stripped of its
/// influence lines and of the girder section (no theoretical line either), the truck is
/// recorded as identified, unweighed (NaN), flagged `weigh_failed` with the reason; with the
/// section back, the theoretical line weighs it (`weigh.theoretical_fallback`).
#[test]
fn a_failed_weighing_records_the_vehicles_unweighed() {
    use bwim_stages::event_window::EventView;
    use bwim_stages::process::{IdentifyStep, WEIGH_FAILED, WeighStep};
    let (mut site, bridge) = site();
    // Every identified vehicle weighed and recorded, echoes too (`weigh.min_relative_gvw`
    // cannot judge an unweighed one), so that the two runs record the same vehicles.
    site.weigh.min_relative_gvw = 0.0;
    let (h, data) = one_truck_event(&site, &bridge);
    let view = EventView::new(&h, &data, site.channels.len()).expect("view");
    let (axles, err) = IdentifyStep::new(&site).expect("identify").axles(&view);
    assert!(err.is_none(), "{err:?}");
    let identified = WeighStep::new(&site).expect("weigh");
    let full = identified.weigh(&identified.prepare(&view), &mut axles.clone());
    assert!(full.failure.is_none(), "{:?}", full.failure);
    let full = full.records;
    assert!(!full.is_empty() && full.iter().all(|r| r.gvw_kn.is_finite()), "{full:?}");

    let mut bare = site.clone();
    bare.weigh.influence_lines.clear();
    bare.bridge.section = None;
    let step = WeighStep::new(&bare).expect("weigh");
    assert!(step.fallbacks().iter().all(|f| f.outcome.is_err()), "{:?}", step.fallbacks());
    let weighed = step.weigh(&step.prepare(&view), &mut axles.clone());
    let why = weighed.failure.expect("the weighing failed");
    assert!(why.contains("no influence line"), "{why}");
    let records = weighed.records;
    assert_eq!(records.len(), full.len(), "every vehicle recorded");
    for (r, f) in records.iter().zip(&full) {
        assert!(r.gvw_kn.is_nan() && r.axle_weights_kn.iter().all(|w| w.is_nan()), "{r:?}");
        assert_eq!((r.speed_mps, &r.spacings_m, r.lane), (f.speed_mps, &f.spacings_m, f.lane));
        let flag = r.flags.iter().find(|t| t.starts_with(WEIGH_FAILED)).expect("flagged");
        assert!(flag.contains("no influence line"), "{flag}");
    }

    let mut theory = bare.clone();
    theory.bridge.section = site.bridge.section;
    let step = WeighStep::new(&theory).expect("weigh");
    let weighed = step.weigh(&step.prepare(&view), &mut axles.clone());
    assert!(weighed.failure.is_none(), "{:?}", weighed.failure);
    let records = weighed.records;
    assert_eq!(records.len(), full.len());
    assert!(records.iter().all(|r| r.gvw_kn.is_finite()), "{records:?}");
    assert!(records.iter().any(|r| r.gvw_kn > 50.0), "the truck weighed: {records:?}");
    assert!(records.iter().all(|r| !r.flags.iter().any(|t| t.starts_with(WEIGH_FAILED))));
}

/// A vehicle the Moses fit finds no load for, weighed with a real one, is not recorded
/// (`weigh.min_relative_gvw`) and is counted; with the setting at 0 it is recorded at 0 kN.
#[test]
fn a_weightless_vehicle_beside_a_truck_is_dropped_as_its_echo() {
    use bwim_stages::event_window::EventView;
    use bwim_stages::process::{IdentifyStep, WeighStep};
    let (site, bridge) = site();
    let (h, data) = one_truck_event(&site, &bridge);
    let view = EventView::new(&h, &data, site.channels.len()).expect("view");
    let (axles, err) = IdentifyStep::new(&site).expect("identify").axles(&view);
    assert!(err.is_none(), "{err:?}");
    let truck = *axles.iter().find(|a| bwim_stages::convert::is_vehicle(a)).expect("a truck");
    // The same axles in the other lane, long after the window: no strain of its own.
    let mut ghost = truck;
    ghost.vehicle_index = axles.iter().map(|a| a.vehicle_index).max().unwrap_or(0) + 1;
    ghost.lane = if truck.lane == 1 { 2 } else { 1 };
    ghost.t0_s += 1000.0;
    ghost.axle_times_s.iter_mut().for_each(|t| *t += 1000.0);
    let mut with_ghost = axles.clone();
    with_ghost.push(ghost);

    let step = WeighStep::new(&site).expect("weigh");
    let alone = step.weigh(&step.prepare(&view), &mut axles.clone());
    let ghosted = step.weigh(&step.prepare(&view), &mut with_ghost.clone());
    assert_eq!(ghosted.records, alone.records, "the ghost is not recorded and changes nothing");
    assert_eq!(ghosted.echoes, alone.echoes + 1, "the ghost counted, with the event's own");

    let mut keep = site.clone();
    keep.weigh.min_relative_gvw = 0.0;
    let step = WeighStep::new(&keep).expect("weigh");
    let all = step.weigh(&step.prepare(&view), &mut axles.clone());
    assert_eq!(
        all.records.len() as u64,
        alone.records.len() as u64 + alone.echoes,
        "kept: the event's own echoes"
    );
    let ghosted = step.weigh(&step.prepare(&view), &mut with_ghost);
    assert_eq!(ghosted.records.len(), all.records.len() + 1);
    let g = ghosted.records.iter().find(|r| r.vehicle_index == ghost.vehicle_index);
    let g = g.expect("ghost");
    assert!(g.gvw_kn.abs() < 1e-9, "{g:?}");
    assert_eq!((all.echoes, ghosted.echoes), (0, 0));
}

/// The event of one 3-axle truck in lane 1 at `y_m` from the left kerb, 20 m/s (seed 5).
fn truck_at(site: &Site, bridge: &BridgeModel, y_m: f64) -> (bwim_bus::EventHeader, Vec<f32>) {
    let spec = VehicleSpec {
        id: 1,
        truck: bwim_sim::vehicle::TruckKind::ThreeAxle,
        lane: 1,
        lateral_y_m: y_m,
        speed_mps: 20.0,
        accel_mps2: 0.0,
        entry_time_s: 6.0,
    };
    first_event(site, &simulate_vehicles(site, bridge, vec![spec], 5))
}

/// A truck whose strain across the girders fits no lateral position among its lane's
/// stations (lane 1's reach from 1.0 m; the truck hugs the kerb at 0.92 m, its wheel 2 cm
/// from it) is flagged `LATERAL_UNPLACED` by the identify step, and `lateral_unplaced` (so
/// doubtful) by the weigh step; at the lane's centre it is placed and not flagged.
#[test]
fn a_vehicle_placed_nowhere_in_its_lane_is_flagged() {
    use bwim_bus::axle_flags;
    use bwim_stages::event_window::EventView;
    use bwim_stages::process::{IdentifyStep, WeighStep};
    let (site, bridge) = site();
    let identify = IdentifyStep::new(&site).expect("identify");
    let weigh = WeighStep::new(&site).expect("weigh");
    for (y, unplaced) in [(2.125, false), (0.92, true)] {
        let (h, data) = truck_at(&site, &bridge, y);
        let view = EventView::new(&h, &data, site.channels.len()).expect("view");
        let (mut axles, err) = identify.axles(&view);
        assert!(err.is_none(), "{err:?}");
        let trucks: Vec<_> = axles.iter().filter(|a| bwim_stages::convert::is_vehicle(a)).collect();
        assert_eq!(trucks.len(), 1, "y {y}: {axles:?}");
        let truck = trucks[0];
        assert_eq!(truck.lane, 1);
        let bit = truck.flags & axle_flags::LATERAL_UNPLACED != 0;
        assert_eq!(bit, unplaced, "y {y}: flags {:#b}", truck.flags);
        let placed = bwim_stages::convert::lateral_y_m(&truck.quality);
        assert_eq!(placed.is_none(), unplaced, "y {y}: placed at {placed:?}");
        let weighed = weigh.weigh(&weigh.prepare(&view), &mut axles);
        let text = weighed
            .records
            .iter()
            .any(|r| r.flags.iter().any(|f| f.starts_with("lateral_unplaced")));
        assert_eq!(text, unplaced, "y {y}: {:?}", weighed.records);
    }
}
