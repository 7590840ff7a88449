//! Across `ipc::Service`: a round trip, backpressure with a slow reader, and a real child
//! process running the stage loop that must exit on SIGTERM. Each test uses its own prefix
//! and removes the files it left in /dev/shm and /tmp/iceoryx2.

mod common;

use std::io::Read;
use std::time::Duration;

use bwim_bus::iceoryx2::prelude::ipc;
use bwim_bus::leftovers;
use bwim_bus::{
    AxlesRecord, BusConfig, Flow, Overflow, RawHeader, Stage, StageSettings, VehicleRecord,
    on_sample, run_stage, services,
};
use common::{unique_prefix, watchdog};

type I = ipc::Service;

const CHILD_ENV: &str = "BWIM_BUS_CHILD_PREFIX";

#[test]
fn ipc_round_trip_and_cleanup() {
    let prefix = unique_prefix("ipc");
    let p = prefix.clone();
    watchdog(20, move || {
        let cfg = BusConfig::with_prefix(p);
        let node = cfg.node::<I>("ipc_rt").expect("node");
        let raw = services::raw(&node, &cfg).expect("raw");
        let ve = services::vehicle(&node, &cfg).expect("vehicle");
        let (raw_sub, raw_pub) = (raw.subscriber().expect("s"), raw.publisher().expect("p"));
        let (ve_sub, ve_pub) = (ve.subscriber().expect("s"), ve.publisher().expect("p"));
        let h = RawHeader { channels: 2, samples: 3, sequence: 11, ..RawHeader::default() };
        raw_pub.send_slice(&h, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]).expect("send raw");
        let s = raw_sub.receive_checked().expect("receive").expect("raw block");
        assert_eq!(
            (s.user_header().sequence, s.payload()),
            (11, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0][..])
        );
        let v = VehicleRecord { event_id: 77, gvw_kn: 401.5, ..VehicleRecord::default() };
        ve_pub.send(&v).expect("send vehicle");
        assert_eq!(*ve_sub.receive().expect("receive").expect("vehicle"), v);
    });
    leftovers::remove(&prefix);
    assert_eq!(leftovers::find(&prefix), Vec::<std::path::PathBuf>::new());
}

#[test]
fn ipc_backpressure_waits_for_a_slow_reader_and_loses_nothing() {
    // Buffer of 2, 200 records: all arrive in order because the publisher waits (within its
    // timeout) for the reader thread. DropOldest would lose records. The reader acknowledges
    // record 0 first: a subscriber that has not yet connected its side counts as absent and
    // iceoryx2 drops (rather than waits) once the buffer is full.
    let prefix = unique_prefix("bpr");
    let p = prefix.clone();
    watchdog(20, move || {
        let mut cfg = BusConfig::with_prefix(p);
        cfg.axles.subscriber_buffer = 2;
        cfg.axles.history_size = 0;
        cfg.axles.overflow = Overflow::Backpressure { timeout: Duration::from_secs(10) };
        let (ack_tx, ack_rx) = std::sync::mpsc::channel();
        let (sub_tx, sub_rx) = std::sync::mpsc::channel();
        let reader_cfg = cfg.clone();
        let reader = std::thread::spawn(move || {
            let node = reader_cfg.node::<I>("bpr_reader").expect("node");
            let ax = services::axles(&node, &reader_cfg).expect("axles");
            let sub = ax.subscriber().expect("sub");
            sub_tx.send(()).expect("subscribed");
            let mut ids = Vec::new();
            while ids.len() < 200 {
                sub.wait_notification(Duration::from_millis(50)).expect("wait");
                while let Some(a) = sub.receive().expect("receive") {
                    ids.push(a.event_id);
                    if ids.len() == 1 {
                        ack_tx.send(()).expect("ack");
                    }
                }
            }
            ids
        });
        sub_rx.recv().expect("reader subscribed");
        let node = cfg.node::<I>("bpr_writer").expect("node");
        let ax = services::axles(&node, &cfg).expect("axles");
        let publ = ax.publisher().expect("pub");
        let rec = |id| AxlesRecord { event_id: id, ..AxlesRecord::default() };
        assert_eq!(publ.send(&rec(0)).expect("send"), 1);
        ack_rx.recv().expect("reader connected");
        for id in 1..200 {
            assert_eq!(publ.send(&rec(id)).expect("send"), 1, "record {id} delivered");
        }
        let ids = reader.join().expect("reader");
        assert_eq!(ids, (0..200).collect::<Vec<u64>>());
    });
    leftovers::remove(&prefix);
}

#[test]
fn a_reader_full_for_a_whole_timeout_is_given_up_at_once_until_it_drains() {
    // Buffer of 2 and a reader that does not read: the third send waits the 1 s timeout and
    // fails; the fourth fails at once (the breaker); once the reader drained, sends reach it
    // again and a full buffer is waited for again.
    let prefix = unique_prefix("brk");
    let p = prefix.clone();
    watchdog(30, move || {
        let mut cfg = BusConfig::with_prefix(p);
        cfg.axles.subscriber_buffer = 2;
        cfg.axles.history_size = 0;
        let timeout = Duration::from_secs(1);
        cfg.axles.overflow = Overflow::Backpressure { timeout };
        let node = cfg.node::<I>("brk").expect("node");
        let ax = services::axles(&node, &cfg).expect("axles");
        let sub = ax.subscriber().expect("sub");
        let publ = ax.publisher().expect("pub");
        sub.update_connections().expect("connect");
        let rec = |id| AxlesRecord { event_id: id, ..AxlesRecord::default() };
        let timed = |id| {
            let t = std::time::Instant::now();
            let r = publ.send(&rec(id));
            (r.is_ok(), t.elapsed())
        };
        assert!(timed(0).0 && timed(1).0, "room for two");
        let (ok, waited) = timed(2);
        assert!(!ok && waited >= timeout, "waited {waited:?} for the full reader, then failed");
        assert_eq!(publ.tripped_receivers(), 1);
        let (ok, waited) = timed(3);
        assert!(!ok && waited < timeout / 2, "tripped: given up at once ({waited:?})");
        let mut got = Vec::new();
        while let Some(a) = sub.receive().expect("receive") {
            got.push(a.event_id);
        }
        assert_eq!(got, vec![0, 1]);
        assert!(timed(4).0, "drained: reached again");
        assert_eq!(publ.tripped_receivers(), 0, "re-armed");
        assert!(timed(5).0);
        let (ok, waited) = timed(6);
        assert!(!ok && waited >= timeout, "a full buffer is waited for again ({waited:?})");
    });
    leftovers::remove(&prefix);
}

/// The child process: a stage raw → axles over ipc, until SIGTERM. Does nothing unless
/// started by `child_stage_exits_on_sigterm` (which sets the environment variable).
#[test]
fn child_stage_process() {
    let Ok(prefix) = std::env::var(CHILD_ENV) else { return };
    let cfg = BusConfig::with_prefix(prefix);
    let node = cfg.node::<I>("child_stage").expect("node");
    let raw = services::raw(&node, &cfg).expect("raw");
    let ax = services::axles(&node, &cfg).expect("axles");
    let input = raw.subscriber().expect("sub");
    let out = ax.publisher().expect("pub");
    let mut inlet = on_sample(&input, |s| {
        let mut a = AxlesRecord { event_id: s.user_header().sequence, ..AxlesRecord::default() };
        a.trace = s.user_header().trace;
        a.trace.stamp_in(Stage::Identify);
        a.trace.stamp_out(Stage::Identify);
        out.send(&a).expect("send axles");
        Flow::Continue
    });
    let exit = run_stage(&mut [&mut inlet], &StageSettings::default()).expect("stage loop");
    println!("child exit: {exit:?}");
}

#[test]
fn child_stage_exits_on_sigterm() {
    if std::env::var(CHILD_ENV).is_ok() {
        return; // we are the child: only `child_stage_process` runs there
    }
    let prefix = unique_prefix("sig");
    let p = prefix.clone();
    watchdog(30, move || {
        let exe = std::env::current_exe().expect("test binary");
        let mut child = std::process::Command::new(exe)
            .args(["--exact", "child_stage_process", "--nocapture", "--test-threads", "1"])
            .env(CHILD_ENV, &p)
            .stdout(std::process::Stdio::piped())
            .spawn()
            .expect("spawn child");

        let cfg = BusConfig::with_prefix(p);
        let node = cfg.node::<I>("parent").expect("node");
        let raw = services::raw(&node, &cfg).expect("raw");
        let ax = services::axles(&node, &cfg).expect("axles");
        let publ = raw.publisher().expect("pub");
        let sub = ax.subscriber().expect("sub");
        // Publish until three answers came back (the child may start late; each wait blocks
        // on the listener).
        let mut answers = Vec::new();
        let mut seq = 0u64;
        while answers.len() < 3 {
            let mut h =
                RawHeader { channels: 1, samples: 1, sequence: seq, ..RawHeader::default() };
            h.trace.stamp_in(Stage::Acquire);
            h.trace.stamp_out(Stage::Acquire);
            publ.send_slice(&h, &[seq as f32]).expect("send raw");
            seq += 1;
            sub.wait_notification(Duration::from_millis(100)).expect("wait");
            while let Some(a) = sub.receive().expect("receive") {
                answers.push(*a);
            }
        }
        for a in &answers {
            let t = a.trace;
            assert!(t.get(Stage::Acquire).out_ns <= t.get(Stage::Identify).in_ns, "{t:?}");
            assert!(t.transport_ns(Stage::Acquire, Stage::Identify).is_some());
        }

        let status = std::process::Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .status()
            .expect("run kill");
        assert!(status.success());
        let status = loop {
            if let Some(s) = child.try_wait().expect("wait for child") {
                break s;
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        let mut out = String::new();
        child.stdout.take().expect("stdout").read_to_string(&mut out).expect("read stdout");
        assert!(status.success(), "child exited with {status:?}; output:\n{out}");
        assert!(out.contains("child exit: Terminated"), "child output:\n{out}");
    });
    leftovers::remove(&prefix);
}

/// Resident memory of this process's mappings of files whose name holds `prefix` (the
/// `Rss:` of their entries in /proc/self/smaps), kB: the test's own shared memory, whatever
/// the tests running beside it map.
fn rss_of_prefix_kb(prefix: &str) -> u64 {
    let smaps = std::fs::read_to_string("/proc/self/smaps").expect("smaps");
    let mut ours = false;
    let mut kb = 0;
    for line in smaps.lines() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("Rss:") if ours => {
                kb += words.next().and_then(|v| v.parse::<u64>().ok()).expect("kB")
            }
            Some(w) if w.contains('-') && !w.ends_with(':') => {
                ours = words.nth(4).is_some_and(|path| path.contains(prefix));
            }
            _ => {}
        }
    }
    kb
}

/// Sends `rounds` event windows of `values` values and reads each one whole; returns the
/// resident shared memory after them (kB).
fn send_windows(
    publ: &bwim_bus::BusPublisher<I, [f32], bwim_bus::EventHeader>,
    sub: &bwim_bus::BusSubscriber<I, [f32], bwim_bus::EventHeader>,
    values: usize,
    rounds: usize,
    prefix: &str,
) -> u64 {
    for round in 0..rounds {
        let h = bwim_bus::EventHeader {
            event_id: round as u64,
            channels: 1,
            samples: u32::try_from(values).expect("values"),
            ..Default::default()
        };
        publ.send_from_fn(&h, values, |i| i as f32, |_| ()).expect("send");
        let s = sub.receive().expect("receive").expect("an event");
        assert_eq!(s.payload().iter().map(|&x| f64::from(x)).sum::<f64>() > 0.0, values > 1);
    }
    rss_of_prefix_kb(prefix)
}

type EventPub = bwim_bus::BusPublisher<I, [f32], bwim_bus::EventHeader>;
type EventSub = bwim_bus::BusSubscriber<I, [f32], bwim_bus::EventHeader>;

/// Runs `body` under a watchdog with an event publisher and subscriber on a fresh prefix
/// (slots of `slot` values, no history, a buffer of two) and that prefix; returns what it
/// returns, once the prefix's files are removed.
fn with_event_ports<T: Send + 'static>(
    tag: &str,
    slot: usize,
    body: impl FnOnce(EventPub, EventSub, &str) -> T + Send + 'static,
) -> T {
    let prefix = unique_prefix(tag);
    let p = prefix.clone();
    let (tx, rx) = std::sync::mpsc::channel();
    watchdog(30, move || {
        let mut cfg = BusConfig::with_prefix(p.clone());
        cfg.event.history_size = 0;
        cfg.event.subscriber_buffer = 2;
        cfg.event_initial_values = slot;
        let node = cfg.node::<I>("pages").expect("node");
        let ev = services::event(&node, &cfg).expect("event");
        let sub = ev.subscriber().expect("sub");
        let publ = ev.publisher().expect("pub");
        tx.send(body(publ, sub, &p)).expect("result");
    });
    leftovers::remove(&prefix);
    rx.recv().expect("result")
}

#[test]
fn a_releasing_publisher_gives_back_the_pages_a_long_window_left_in_its_slots() {
    // Slots of 1 Mi values (4 MiB). Long windows touch whole slots, in the publisher's and
    // the reader's mapping; short ones that follow reuse the same slots. A plain publisher
    // keeps the long windows' pages resident; a releasing one frees them.
    const SLOT: usize = 1 << 20;
    let mut freed = Vec::new();
    for release in [false, true] {
        freed.push(with_event_ports(
            if release { "rel" } else { "kep" },
            SLOT,
            move |publ, sub, p| {
                let publ = if release { publ.releasing_unused_pages() } else { publ };
                let before = rss_of_prefix_kb(p);
                let long = send_windows(&publ, &sub, SLOT, 4, p);
                assert!(long >= before + 4 * 1024, "long windows resident: {before} → {long} kB");
                let short = send_windows(&publ, &sub, 16, 64, p);
                long.saturating_sub(short)
            },
        ));
    }
    assert!(freed[0] < 1024, "a plain publisher keeps the pages: {} kB freed", freed[0]);
    assert!(freed[1] >= 4 * 1024, "a releasing one frees them: {} kB freed", freed[1]);
}

#[test]
fn a_forgetting_reader_gives_up_its_mapping_of_what_it_read_and_reads_it_again_unchanged() {
    // Long windows from a plain publisher, each read whole by a subscriber of this process:
    // the subscriber's mapping keeps the pages it read, unless it forgets them when done.
    const SLOT: usize = 1 << 20;
    let mut resident = Vec::new();
    for forget in [false, true] {
        resident.push(with_event_ports(
            if forget { "fgt" } else { "kpr" },
            SLOT,
            move |publ, sub, p| {
                let sub = if forget { sub.forgetting_read_pages() } else { sub };
                let before = rss_of_prefix_kb(p);
                for round in 0..4u32 {
                    let h = bwim_bus::EventHeader {
                        event_id: u64::from(round),
                        channels: 1,
                        samples: SLOT as u32,
                        ..Default::default()
                    };
                    publ.send_from_fn(&h, SLOT, |i| (i as u32 ^ round) as f32, |_| ())
                        .expect("send");
                    let s = sub.receive().expect("receive").expect("an event");
                    let sum = |v: &[f32]| v.iter().map(|&x| f64::from(x)).sum::<f64>();
                    let first = sum(s.payload());
                    sub.done_with(s.payload());
                    // Still borrowed: read again, unchanged.
                    assert_eq!(sum(s.payload()), first, "round {round}: the data changed");
                    assert_eq!(s.payload()[12_345], (12_345u32 ^ round) as f32);
                    sub.done_with(s.payload());
                }
                rss_of_prefix_kb(p).saturating_sub(before)
            },
        ));
    }
    // Both keep the publisher's pages of the slot (≥ 4 MiB); the plain reader also its own
    // mapping of them, the forgetting one not.
    assert!(resident[0] >= 8 * 1024, "a plain reader keeps them: {} kB", resident[0]);
    assert!(
        resident[0].saturating_sub(resident[1]) >= 4 * 1024 - 64,
        "a forgetting reader gives its mapping up: {} → {} kB",
        resident[0],
        resident[1]
    );
}
