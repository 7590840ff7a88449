//! In-process round trips of every service over `local::Service`, the stage loop, deadlines,
//! backpressure, history and trace stamping. Every test runs under a watchdog.

mod common;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use bwim_bus::iceoryx2::prelude::local;
use bwim_bus::{
    AxlesRecord, BusConfig, BusError, EventHeader, Flow, MAX_AXLES, Overflow, RawHeader, Stage,
    StageExit, StageSettings, VehicleRecord, clock, on_sample, run_stage, services,
};
use common::watchdog;

type L = local::Service;

fn config(tag: &str) -> BusConfig {
    BusConfig::with_prefix(common::unique_prefix(tag))
}

fn raw_header(seq: u64, channels: u32, samples: u32) -> RawHeader {
    let mut h = RawHeader {
        stream_id: 7,
        channels,
        sequence: seq,
        first_sample: seq * u64::from(samples),
        samples,
        epoch: 3,
        sample_rate_hz: 512.0,
        last_sample_mono_ns: clock::monotonic_ns(),
        first_sample_wall_ns: clock::wall_clock_ns(),
        ..RawHeader::default()
    };
    h.trace.set_in(Stage::Acquire, h.last_sample_mono_ns);
    h.trace.stamp_out(Stage::Acquire);
    h
}

fn axles(event_id: u64, n: u32) -> AxlesRecord {
    let mut a = AxlesRecord {
        event_id,
        vehicle_index: 1,
        lane: 1,
        speed_m_s: 22.5,
        accel_m_s2: -0.1,
        t0_s: 12.25,
        axle_count: n,
        group_count: 2,
        ..AxlesRecord::default()
    };
    for i in 0..n as usize {
        a.axle_offsets_m[i] = 1.3 * i as f64;
        a.axle_times_s[i] = a.axle_offsets_m[i] / a.speed_m_s;
        a.axle_groups[i] = u8::from(i > 0);
    }
    a.axle_offsets_m[MAX_AXLES - 1] = 99.0; // beyond axle_count: must travel untouched too
    a
}

#[test]
fn raw_round_trip_with_header_and_notification() {
    watchdog(20, || {
        let cfg = config("raw");
        let node = cfg.node::<L>("raw_rt").expect("node");
        let ch = services::raw(&node, &cfg).expect("raw service");
        let sub = ch.subscriber().expect("subscriber");
        let publ = ch.publisher().expect("publisher");
        let (c, n) = (4u32, 32u32);
        let data: Vec<f32> = (0..c * n).map(|k| k as f32 * 0.25 - 3.0).collect();
        for seq in 0..3 {
            let h = raw_header(seq, c, n);
            assert_eq!(publ.send_slice(&h, &data).expect("send"), 1);
        }
        assert!(sub.wait_notification(Duration::from_secs(5)).expect("wait"));
        for seq in 0..3 {
            let s = sub.receive_checked().expect("receive").expect("a sample per send");
            let h = s.user_header();
            assert_eq!((h.sequence, h.first_sample, h.stream_id, h.epoch), (seq, seq * 32, 7, 3));
            assert_eq!(s.payload(), &data[..]);
            assert!(h.trace.get(Stage::Acquire).out_ns >= h.trace.get(Stage::Acquire).in_ns);
        }
        assert!(sub.receive().expect("receive").is_none());
    });
}

#[test]
fn header_and_payload_must_agree() {
    watchdog(20, || {
        let cfg = config("len");
        let node = cfg.node::<L>("len").expect("node");
        let ch = services::raw(&node, &cfg).expect("raw service");
        let publ = ch.publisher().expect("publisher");
        let h = raw_header(0, 3, 10);
        match publ.send_slice(&h, &[0.0; 29]) {
            Err(BusError::PayloadLength { announced: 30, payload: 29, .. }) => {}
            other => panic!("expected PayloadLength, got {other:?}"),
        }
    });
}

#[test]
fn event_round_trip_channel_major_and_large_window_grows() {
    watchdog(20, || {
        let mut cfg = config("evt");
        cfg.event_initial_values = 64; // force the publisher to grow its segment
        let node = cfg.node::<L>("evt").expect("node");
        let ch = services::event(&node, &cfg).expect("event service");
        let sub = ch.subscriber().expect("subscriber");
        let publ = ch.publisher().expect("publisher");
        let (c, n) = (3usize, 1000usize);
        // Source sample-major, sent channel-major via send_from_fn.
        let frames: Vec<f32> =
            (0..c * n).map(|k| (k % c) as f32 * 1000.0 + (k / c) as f32).collect();
        let mut h = EventHeader {
            event_id: 42,
            first_sample: 5000,
            samples: n as u32,
            channels: c as u32,
            sample_rate_hz: 512.0,
            cutoff_hz: 20.0,
            filter_order: 4,
            flags: bwim_bus::event_flags::MULTIPLE_PRESENCE,
            ..EventHeader::default()
        };
        h.trace.stamp_in(Stage::Filter);
        h.trace.stamp_out(Stage::Filter);
        publ.send_from_fn(&h, c * n, |k| frames[(k % n) * c + k / n], |_| {}).expect("send");
        assert!(sub.wait_notification(Duration::from_secs(5)).expect("wait"));
        let s = sub.receive_checked().expect("receive").expect("event");
        assert_eq!(s.user_header(), &h);
        let p = s.payload();
        for ch_i in 0..c {
            for i in 0..n {
                assert_eq!(p[ch_i * n + i], ch_i as f32 * 1000.0 + i as f32);
            }
        }
    });
}

#[test]
fn axles_and_vehicle_round_trip_bit_exact() {
    watchdog(20, || {
        let cfg = config("axv");
        let node = cfg.node::<L>("axv").expect("node");
        let ax = services::axles(&node, &cfg).expect("axles");
        let ve = services::vehicle(&node, &cfg).expect("vehicle");
        let (ax_sub, ax_pub) = (ax.subscriber().expect("sub"), ax.publisher().expect("pub"));
        let (ve_sub, ve_pub) = (ve.subscriber().expect("sub"), ve.publisher().expect("pub"));

        let mut a = axles(9, 5);
        a.trace.stamp_in(Stage::Identify);
        a.trace.stamp_out(Stage::Identify);
        ax_pub.send(&a).expect("send axles");
        let got = ax_sub.receive().expect("receive").expect("axles record");
        assert_eq!(*got, a);
        assert_eq!(got.spacings().collect::<Vec<_>>().len(), 4);

        let mut v = VehicleRecord::from_axles(&got);
        assert_eq!((v.event_id, v.axle_count, v.axle_offsets_m), (9, 5, a.axle_offsets_m));
        v.axle_weights_kn[..5].copy_from_slice(&[50.0, 80.0, 80.0, 70.0, 70.0]);
        v.gvw_kn = v.axle_weights().iter().sum();
        v.trace.stamp_in(Stage::Weigh);
        v.trace.stamp_out(Stage::Weigh);
        ve_pub.send(&v).expect("send vehicle");
        let got = ve_sub.receive().expect("receive").expect("vehicle record");
        assert_eq!(*got, v);
        assert_eq!(got.gvw_kn, 350.0);
    });
}

#[test]
fn late_subscriber_gets_history() {
    watchdog(20, || {
        let cfg = config("hist");
        let node = cfg.node::<L>("hist").expect("node");
        let ve = services::vehicle(&node, &cfg).expect("vehicle");
        let publ = ve.publisher().expect("pub");
        for id in 0..5 {
            let v = VehicleRecord { event_id: id, ..VehicleRecord::default() };
            publ.send(&v).expect("send");
        }
        let sub = ve.subscriber().expect("late subscriber");
        publ.update_connections().expect("deliver history");
        let mut ids = Vec::new();
        while let Some(s) = sub.receive().expect("receive") {
            ids.push(s.event_id);
        }
        assert_eq!(ids, [0, 1, 2, 3, 4], "history_size 16 ≥ 5 records");
    });
}

#[test]
fn backpressure_gives_up_after_its_timeout() {
    // A subscriber that never reads: with Overflow::Backpressure the publisher must stop
    // waiting after its timeout (send reaches 0 subscribers) instead of blocking forever.
    watchdog(20, || {
        let mut cfg = config("bp");
        cfg.axles.subscriber_buffer = 2;
        cfg.axles.history_size = 0;
        cfg.axles.overflow = Overflow::Backpressure { timeout: Duration::from_millis(20) };
        let node = cfg.node::<L>("bp").expect("node");
        let ax = services::axles(&node, &cfg).expect("axles");
        let _sub = ax.subscriber().expect("sub");
        let publ = ax.publisher().expect("pub");
        let reached: Vec<usize> =
            (0..5).map(|id| publ.send(&axles(id, 2)).expect("send does not fail")).collect();
        assert_eq!(reached, [1, 1, 0, 0, 0], "buffer of 2, nobody reads");
    });
}

#[test]
fn drop_oldest_keeps_the_newest() {
    watchdog(20, || {
        let mut cfg = config("ovf");
        cfg.axles.subscriber_buffer = 2;
        cfg.axles.history_size = 0;
        cfg.axles.overflow = Overflow::DropOldest;
        let node = cfg.node::<L>("ovf").expect("node");
        let ax = services::axles(&node, &cfg).expect("axles");
        let sub = ax.subscriber().expect("sub");
        let publ = ax.publisher().expect("pub");
        for id in 0..6 {
            publ.send(&axles(id, 2)).expect("safe overflow never fails");
        }
        let mut ids = Vec::new();
        while let Some(s) = sub.receive().expect("receive") {
            ids.push(s.event_id);
        }
        assert_eq!(ids, [4, 5]);
    });
}

#[test]
fn mismatched_qos_is_refused() {
    watchdog(20, || {
        let cfg = config("qos");
        let node = cfg.node::<L>("qos").expect("node");
        let _ax = services::axles(&node, &cfg).expect("axles");
        let mut other = cfg.clone();
        other.axles.overflow = Overflow::DropOldest;
        match services::axles(&node, &other) {
            Err(BusError::Iceoryx { op: "open publish-subscribe", .. }) => {}
            other => panic!("expected an open error for a different overflow, got {other:?}"),
        }
    });
}

#[test]
fn stage_loop_forwards_raw_to_axles_between_threads() {
    // Thread A publishes raw blocks; thread B runs the stage loop (raw → axles); the main
    // test thread collects axles. Thread-safe service kinds are not needed: each thread owns
    // its node and ports, as separate processes would.
    watchdog(20, || {
        let cfg = config("loop");
        let stop = Arc::new(AtomicBool::new(false));
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();

        let stage_cfg = cfg.clone();
        let stage_stop = stop.clone();
        let stage = std::thread::spawn(move || {
            let node = stage_cfg.node::<L>("stage").expect("node");
            let raw = services::raw(&node, &stage_cfg).expect("raw");
            let ax = services::axles(&node, &stage_cfg).expect("axles");
            let input = raw.subscriber().expect("sub");
            let out = ax.publisher().expect("pub");
            ready_tx.send(()).expect("ready");
            let mut seen = 0u64;
            let mut inlet = on_sample(&input, |s| {
                let mut trace = s.user_header().trace;
                trace.stamp_in(Stage::Identify);
                let mut a = axles(s.user_header().sequence, 2);
                a.speed_m_s = f64::from(s.payload().iter().sum::<f32>());
                trace.stamp_out(Stage::Identify);
                a.trace = trace;
                out.send(&a).expect("send axles");
                seen += 1;
                Flow::Continue
            });
            let settings = StageSettings { stop: Some(stage_stop), ..StageSettings::default() };
            let exit = run_stage(&mut [&mut inlet], &settings).expect("stage loop");
            drop(inlet);
            (exit, seen)
        });

        ready_rx.recv().expect("stage ready");
        let node = cfg.node::<L>("collector").expect("node");
        let raw = services::raw(&node, &cfg).expect("raw");
        let ax = services::axles(&node, &cfg).expect("axles");
        let sub = ax.subscriber().expect("sub");
        let publ = raw.publisher().expect("pub");
        let mut got = Vec::new();
        for seq in 0..10u64 {
            let h = raw_header(seq, 2, 4);
            let data = [seq as f32; 8];
            publ.send_slice(&h, &data).expect("send raw");
            // Wait for the answer before the next block (no polling: blocks on the listener).
            while got.len() <= seq as usize {
                sub.wait_notification(Duration::from_secs(5)).expect("wait");
                while let Some(a) = sub.receive().expect("receive") {
                    got.push(*a);
                }
            }
        }
        stop.store(true, Ordering::SeqCst);
        let (exit, seen) = stage.join().expect("stage thread");
        assert_eq!(exit, StageExit::Stopped);
        assert_eq!(seen, 10);
        for (seq, a) in got.iter().enumerate() {
            assert_eq!(a.event_id, seq as u64);
            assert_eq!(a.speed_m_s, 8.0 * seq as f64);
            let t = a.trace;
            let acq = t.get(Stage::Acquire);
            let idf = t.get(Stage::Identify);
            assert!(acq.in_ns > 0 && acq.in_ns <= acq.out_ns, "acquire stamps {acq:?}");
            assert!(acq.out_ns <= idf.in_ns && idf.in_ns <= idf.out_ns, "order {t:?}");
            assert!(t.transport_ns(Stage::Acquire, Stage::Identify).is_some());
        }
    });
}

#[test]
fn silent_upstream_calls_the_deadline_callback() {
    watchdog(20, || {
        let cfg = config("dl");
        let node = cfg.node::<L>("dl").expect("node");
        let raw = services::raw(&node, &cfg).expect("raw");
        let input = raw.subscriber().expect("sub");
        let _publ = raw.publisher().expect("a publisher that never sends");
        let mut missed = 0;
        let mut samples = 0;
        let mut inlet = on_sample(&input, |_| {
            samples += 1;
            Flow::Continue
        })
        .with_deadline(Duration::from_millis(30), || {
            missed += 1;
            if missed == 3 { Flow::Stop } else { Flow::Continue }
        });
        let exit = run_stage(&mut [&mut inlet], &StageSettings::default()).expect("loop");
        drop(inlet);
        assert_eq!(exit, StageExit::Stopped);
        assert_eq!((missed, samples), (3, 0));
    });
}

#[test]
fn stage_loop_drains_history_present_before_it_started() {
    watchdog(20, || {
        let cfg = config("pre");
        let node = cfg.node::<L>("pre").expect("node");
        let ve = services::vehicle(&node, &cfg).expect("vehicle");
        let input = ve.subscriber().expect("sub");
        let publ = ve.publisher().expect("pub");
        for id in 0..3 {
            publ.send(&VehicleRecord { event_id: id, ..VehicleRecord::default() }).expect("send");
        }
        input.take_notifications().expect("drop the notifications: only data is left");
        let mut ids = Vec::new();
        let mut inlet = on_sample(&input, |s| {
            ids.push(s.event_id);
            if ids.len() == 3 { Flow::Stop } else { Flow::Continue }
        });
        let exit = run_stage(&mut [&mut inlet], &StageSettings::default()).expect("loop");
        drop(inlet);
        assert_eq!(exit, StageExit::Stopped);
        assert_eq!(ids, [0, 1, 2]);
    });
}

#[test]
fn two_inputs_in_one_loop() {
    // weigh's shape: event and axles, joined by event id.
    watchdog(20, || {
        let cfg = config("two");
        let node = cfg.node::<L>("two").expect("node");
        let ev = services::event(&node, &cfg).expect("event");
        let ax = services::axles(&node, &cfg).expect("axles");
        let (ev_sub, ev_pub) = (ev.subscriber().expect("s"), ev.publisher().expect("p"));
        let (ax_sub, ax_pub) = (ax.subscriber().expect("s"), ax.publisher().expect("p"));
        let h = EventHeader { event_id: 5, samples: 2, channels: 1, ..EventHeader::default() };
        ev_pub.send_slice(&h, &[1.0, 2.0]).expect("send event");
        ax_pub.send(&axles(5, 3)).expect("send axles");
        let events = std::cell::RefCell::new(Vec::new());
        let joined = std::cell::Cell::new(0);
        let mut on_event = on_sample(&ev_sub, |s| {
            events.borrow_mut().push(s); // keep the sample (zero-copy) until its axles arrive
            Flow::Continue
        });
        let mut on_axles = on_sample(&ax_sub, |a| {
            if events.borrow().iter().any(|e| e.user_header().event_id == a.event_id) {
                joined.set(joined.get() + 1);
            }
            if joined.get() == 1 { Flow::Stop } else { Flow::Continue }
        });
        let exit = run_stage(&mut [&mut on_event, &mut on_axles], &StageSettings::default())
            .expect("loop");
        assert_eq!(exit, StageExit::Stopped);
        assert_eq!(joined.get(), 1);
    });
}
