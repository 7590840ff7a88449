//! Bad input through the whole in-process pipeline (detect → identify → weigh, the code the
//! stage processes run): never a panic, no vehicle lost, and every record computed from
//! doubtful data carries the flag of the check that failed — never a silent wrong record.
//!
//! One HS20 truck (35.6 + 142.3 + 142.3 kN, 4.27 / 4.27 m) crosses the built-in 20 m bridge in
//! lane 1, entering at 30 s (after the detector's start-up window), and its stream is spoiled in
//! one way per case. The clean run is the control: it carries none of the data-quality flags
//! (how well it is read is the accuracy matrix's business, `bwim eval`).

use bwim::pipeline::Pipeline;
use bwim::record::VehicleRecord;
use bwim_sim::traffic::Scenario;
use bwim_sim::vehicle::TruckKind;
use bwim_sim::{BridgeModel, SimRun, SimSettings};
use bwim_site::Site;

/// When the truck's front axle reaches the bridge (s).
const ENTRY_S: f64 = 30.0;

/// The record flags (by their check name) that say the input data were doubtful.
const DATA_FLAGS: [&str; 8] = [
    "missing_values",
    "saturated",
    "dead_channel",
    "spikes",
    "stationary",
    "rebaselined",
    "event_truncated",
    "stream_gap",
];

fn site() -> Site {
    bwim_sim::default_site_with_lines().expect("built-in site")
}

fn truck(speed_mps: f64) -> Scenario {
    let lane = site().lanes[0].centre_y_m;
    Scenario::single(TruckKind::ThreeAxle, speed_mps, 1, lane).shifted_to(ENTRY_S)
}

fn simulate(site: &Site, scenario: &Scenario) -> SimRun {
    let bridge = BridgeModel::from_site(site).expect("bridge model");
    let settings = SimSettings { seed: 3, ..SimSettings::default() };
    bwim_sim::simulate_scenario(&bridge, site, scenario, &settings).expect("simulation")
}

/// Runs the pipeline over `samples` in blocks of 1000 frames; the records of each event.
fn records_per_event(site: &Site, samples: &[f32]) -> Vec<Vec<VehicleRecord>> {
    let mut p = Pipeline::new(site).expect("pipeline");
    let out = p.run_all(samples, 1000).expect("pipeline run");
    out.into_iter().map(|o| o.records).collect()
}

/// Simulates `scenario`, lets `spoil(samples, channels, fs)` damage the stream, runs the
/// pipeline; every record.
fn run(scenario: &Scenario, spoil: impl Fn(&mut [f32], usize, f64)) -> Vec<VehicleRecord> {
    let site = site();
    let mut sim = simulate(&site, scenario);
    spoil(&mut sim.samples, site.channels.len(), sim.fs);
    records_per_event(&site, &sim.samples).concat()
}

/// Simulates `scenario` on the built-in site and runs the pipeline on the site as `change`
/// leaves it; every record.
fn run_on(scenario: &Scenario, change: impl Fn(&mut Site)) -> Vec<VehicleRecord> {
    let mut site = site();
    let sim = simulate(&site, scenario);
    change(&mut site);
    records_per_event(&site, &sim.samples).concat()
}

fn has(r: &VehicleRecord, check: &str) -> bool {
    r.flags.iter().any(|f| f.split(':').next() == Some(check))
}

/// At least one record, and every record carries `check`.
fn all_flagged(what: &str, records: &[VehicleRecord], check: &str) {
    assert!(!records.is_empty(), "{what}: the vehicle was lost (no record)");
    for r in records {
        assert!(has(r, check), "{what}: a record without the {check} flag: {:?}", r.flags);
    }
}

/// Index of the first interleaved value of frame `t_s` s, channel `c`.
fn at(t_s: f64, fs: f64, channels: usize, c: usize) -> usize {
    (t_s * fs) as usize * channels + c
}

#[test]
fn a_clean_crossing_carries_no_data_flag() {
    let records = run(&truck(20.0), |_, _, _| {});
    assert!(!records.is_empty(), "the truck was lost");
    for r in &records {
        for check in DATA_FLAGS {
            assert!(!has(r, check), "clean run flagged {check}: {:?}", r.flags);
        }
    }
}

#[test]
fn nan_and_infinite_samples_are_filled_and_flagged() {
    let records = run(&truck(20.0), |s, c, fs| {
        let i = at(ENTRY_S + 0.6, fs, c, 1);
        s[i] = f32::NAN;
        s[i + c] = f32::INFINITY;
        s[i + 2 * c] = f32::NEG_INFINITY;
    });
    all_flagged("NaN/±Inf", &records, "missing_values");
    let r = &records[0];
    assert!(r.gvw_kn.is_finite() && r.speed_mps.is_finite(), "{r:?}");
}

#[test]
fn a_saturated_channel_is_flagged() {
    let records = run(&truck(20.0), |s, c, _| {
        let peak = s.iter().skip(1).step_by(c).copied().fold(0.0f32, f32::max);
        for x in s.iter_mut().skip(1).step_by(c) {
            *x = x.min(0.6 * peak);
        }
    });
    all_flagged("saturated", &records, "saturated");
}

#[test]
fn a_dead_channel_is_flagged() {
    let records = run(&truck(20.0), |s, c, _| {
        for x in s.iter_mut().skip(1).step_by(c) {
            *x = 0.0;
        }
    });
    all_flagged("dead channel", &records, "dead_channel");
}

#[test]
fn spikes_are_flagged() {
    let records = run(&truck(20.0), |s, c, fs| {
        for k in 0..4 {
            s[at(ENTRY_S + 0.6, fs, c, 1) + k * 97 * c] += 400.0;
        }
    });
    all_flagged("spikes", &records, "spikes");
}

/// A truck at 1 m/s (the slowest the simulator drives) is read, and not taken for a stopped
/// one.
#[test]
fn a_crawling_truck_is_read_and_not_taken_for_a_stopped_one() {
    let records = run(&truck(1.0), |_, _, _| {});
    assert_eq!(records.len(), 1, "{records:?}");
    let r = &records[0];
    assert_eq!(r.axle_count, 3, "{r:?}");
    assert!((r.speed_mps - 1.0).abs() < 0.05, "speed {}", r.speed_mps);
    assert!((r.gvw_kn - 320.2).abs() < 0.05 * 320.2, "GVW {}", r.gvw_kn);
    assert!(!has(r, "stationary"), "{:?}", r.flags);
}

/// The truck at 5 m/s stops 3 s after entering (all axles on the bridge) for `stop_s`, then
/// drives on: the frame at the stop is repeated (a static load).
fn stopped(stop_s: f64) -> Vec<Vec<VehicleRecord>> {
    let site = site();
    let sim = simulate(&site, &truck(5.0));
    let c = site.channels.len();
    let k = at(ENTRY_S + 3.0, sim.fs, c, 0);
    let frame = &sim.samples[k..k + c];
    let mut samples = sim.samples[..k].to_vec();
    for _ in 0..(stop_s * sim.fs) as usize {
        samples.extend_from_slice(frame);
    }
    samples.extend_from_slice(&sim.samples[k..]);
    records_per_event(&site, &samples)
}

#[test]
fn a_truck_that_stops_on_the_bridge_is_flagged_stationary() {
    let events = stopped(10.0);
    all_flagged("stop 10 s", &events.concat(), "stationary");
}

/// A stop longer than `max_event_s` (60 s): the event is cut there and flagged, and the
/// departure, measured from the re-acquired (loaded) baseline, is flagged too.
#[test]
fn a_stop_longer_than_the_longest_event_is_truncated_and_the_departure_flagged() {
    assert_eq!(site().detection.max_event_s, 60.0);
    let events = stopped(70.0);
    assert!(events.len() >= 2, "the truncated event and the departure: {events:?}");
    all_flagged("stop 70 s, first event", &events[0], "event_truncated");
    all_flagged("stop 70 s, first event", &events[0], "stationary");
    for later in &events[1..] {
        all_flagged("stop 70 s, departure", later, "rebaselined");
    }
}

/// Two HS20 trucks in one lane, 5 m from the leader's rear to the follower's front (one event
/// on a 20 m bridge): identification reads one vehicle of six axles, which no class matches;
/// it is split into the two trucks (`classify.split_unclassified`), each with its three axles,
/// its class and the total weight shared, the follower entering when it did and flagged
/// `split`. With the
/// split off, the one record keeps every axle and the total weight and is flagged
/// `unclassified`.
#[test]
fn two_trucks_closer_than_the_bridge_are_split_into_two() {
    let mut scenario = truck(15.0);
    let mut follower = scenario.vehicles[0].clone();
    follower.id = 2;
    follower.entry_time_s += (follower.truck.model().length_m() + 5.0) / 15.0;
    let follower_entry = follower.entry_time_s;
    scenario.vehicles.push(follower);
    let records = run(&scenario, |_, _, _| {});
    assert_eq!(records.len(), 2, "{records:?}");
    for r in &records {
        assert_eq!(r.axle_count, 3, "{r:?}");
        // Moses weighs the same six axles split or not: the total is close, the share between
        // the trucks less so (measured −8 % and +11 %: the leader's rear and the follower's
        // front axle trade weight).
        assert!((r.gvw_kn - 320.2).abs() < 0.15 * 320.2, "GVW {}", r.gvw_kn);
        assert_ne!(r.class_code, 0, "{r:?}");
        assert!(!has(r, "unclassified"), "{:?}", r.flags);
    }
    let gvw: f64 = records.iter().map(|r| r.gvw_kn).sum();
    assert!((gvw - 640.4).abs() < 0.05 * 640.4, "total GVW {gvw}");
    assert!(has(&records[1], "split"), "{:?}", records[1].flags);
    let entry = records[1].entry_time_s;
    assert!((entry - follower_entry).abs() < 0.05, "follower entry {entry} for {follower_entry}");

    let unsplit = run_on(&scenario, |s| s.classify.split_unclassified = false);
    assert_eq!(unsplit.len(), 1, "{unsplit:?}");
    assert_eq!(unsplit[0].axle_count, 6, "{unsplit:?}");
    assert!((unsplit[0].gvw_kn - 640.4).abs() < 0.05 * 640.4, "total GVW {}", unsplit[0].gvw_kn);
    assert!(has(&unsplit[0], "unclassified"), "{:?}", unsplit[0].flags);
}

/// A 5-axle truck and an HS20 following it in lane 2 as closely as traffic does (the HS20
/// enters 1.3–2.1 s after the leader, as the leader's last axle leaves): the follower's fit
/// window then holds only the tail of the leader's responses, which once made the fit refuse
/// the follower, lost without a record. Both are read, the follower with its own axles, speed
/// and weight; the sweep of headways puts the tail on the window's edge for some of them.
#[test]
fn a_truck_entering_as_its_leader_leaves_is_read() {
    let lane2 = site().lanes[1].centre_y_m;
    let mut misread = Vec::new();
    for k in 0..=20 {
        let headway = 1.3 + 0.04 * k as f64;
        let mut scenario =
            Scenario::single(TruckKind::FiveAxle, 22.0, 2, lane2).shifted_to(ENTRY_S);
        let mut follower = scenario.vehicles[0].clone();
        follower.id = 2;
        follower.truck = TruckKind::ThreeAxle;
        follower.speed_mps = 19.6;
        follower.entry_time_s += headway;
        scenario.vehicles.push(follower);
        let records = run(&scenario, |_, _, _| {});
        let hs20 = records
            .iter()
            .find(|r| r.lane == 2 && (r.entry_time_s - (ENTRY_S + headway)).abs() < 0.5);
        let ok = hs20.is_some_and(|r| {
            r.axle_count == 3
                && (r.speed_mps - 19.6).abs() < 0.05 * 19.6
                && (r.gvw_kn - 320.2).abs() < 0.1 * 320.2
        });
        if !ok {
            misread.push((headway, records));
        }
    }
    assert!(misread.is_empty(), "{} headways misread: {misread:#?}", misread.len());
}

/// A lone 2-axle truck in lane 1 on a good road with 0.5 µε of noise (the soak's traffic): the
/// lane-2 chain's fit of its axles at a wrong speed once gave 0–10 kN single-axle "vehicles"
/// in lane 2 (most of the soak's phantom records). Over six seeds: one record each, in lane 1,
/// with both axles. The control run with `identify.min_vehicle_axles = 1` (the echo rule off)
/// shows the echoes are there to be dropped.
#[test]
fn a_single_truck_gives_no_echo_in_the_other_lane() {
    let mut site = site();
    let y = site.lanes[0].centre_y_m + 0.35;
    let scenario = Scenario::single(TruckKind::TwoAxle, 23.4, 1, y).shifted_to(ENTRY_S);
    let bridge = BridgeModel::from_site(&site).expect("bridge model");
    let runs: Vec<SimRun> = (1..=6)
        .map(|seed| {
            let settings = SimSettings {
                seed,
                noise: bwim_sim::measure::NoiseLevel::AbsoluteMicrostrain(0.5),
                ..SimSettings::default()
            };
            bwim_sim::simulate_scenario(&bridge, &site, &scenario, &settings).expect("simulation")
        })
        .collect();
    for (seed, sim) in (1..).zip(&runs) {
        let records = records_per_event(&site, &sim.samples).concat();
        assert_eq!(records.len(), 1, "seed {seed}: {records:#?}");
        assert_eq!((records[0].lane, records[0].axle_count), (1, 2), "seed {seed}: {records:#?}");
    }
    site.identify.min_vehicle_axles = 1;
    let echoes: usize = runs
        .iter()
        .map(|sim| records_per_event(&site, &sim.samples).concat())
        .map(|r| r.iter().filter(|r| r.lane == 2 && r.axle_count == 1).count())
        .sum();
    assert!(echoes > 0, "no echo without the rule: the test no longer tests it");
}
