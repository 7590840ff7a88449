//! The raw log of a simulated acquisition holds exactly the blocks published on **raw**: same
//! metadata (the raw header minus the trace), same samples bit for bit, same order, nothing
//! more (no end-of-stream marker), nothing damaged. In process: the `sim` source runs on a
//! thread with a unique iceoryx2 prefix, the test subscribes to raw, under a watchdog.
#![allow(clippy::unwrap_used)]

use std::sync::mpsc;
use std::time::{Duration, Instant};

use bwim_acquire::sim_source::{SimArgs, run_sim};
use bwim_bus::iceoryx2::prelude::ipc;
use bwim_bus::{BusConfig, RawHeader, services};
use bwim_rawlog::{BlockMeta, RawLogReader};
use bwim_sim::road::RoadClass;
use bwim_stages::raw_log::{RawLogTap, block_meta};

const WATCHDOG_S: u64 = 60;

#[test]
fn the_raw_log_of_a_simulated_run_holds_exactly_the_published_blocks() {
    let prefix = format!("bwt{}acqlog_", std::process::id());
    let dir = tempfile::tempdir().unwrap();
    let log_dir = dir.path().join("raw");
    let (tx, rx) = mpsc::channel();
    let body = {
        let prefix = prefix.clone();
        let log_dir = log_dir.clone();
        std::thread::spawn(move || {
            let r = published_vs_logged(&prefix, &log_dir);
            let _ = tx.send(());
            r
        })
    };
    let finished = rx.recv_timeout(Duration::from_secs(WATCHDOG_S));
    bwim_bus::leftovers::remove(&prefix);
    assert!(finished.is_ok() || body.is_finished(), "watchdog: still running after {WATCHDOG_S} s");
    let (published, logged, report) = body.join().unwrap();

    assert!(published.len() > 10, "{} blocks published", published.len());
    assert_eq!(report.skipped_corrupt, 0, "{report:?}");
    assert_eq!(logged.len(), published.len(), "blocks logged vs published");
    for (i, ((pm, pv), (lm, lv))) in published.iter().zip(&logged).enumerate() {
        assert_eq!(pm, lm, "block {i}: metadata");
        assert!(
            pv.len() == lv.len() && pv.iter().zip(lv).all(|(a, b)| a.to_bits() == b.to_bits()),
            "block {i}: samples differ"
        );
    }
    // Sequence 0.., contiguous samples from 0, one epoch, wall clock known.
    for (i, (m, _)) in published.iter().enumerate() {
        assert_eq!(m.sequence, i as u64);
        assert!(m.samples > 0 && m.first_sample_wall_ns > 0);
        assert_eq!(m.epoch, published[0].0.epoch);
        if i > 0 {
            assert_eq!(m.first_sample, published[i - 1].0.end_sample());
        }
    }
}

type Blocks = Vec<(BlockMeta, Vec<f32>)>;

fn published_vs_logged(
    prefix: &str,
    log_dir: &std::path::Path,
) -> (Blocks, Blocks, bwim_rawlog::ReadReport) {
    let bus = BusConfig::with_prefix(prefix);
    let site = bwim_sim::default_site();
    let node = bus.node::<ipc::Service>("test-raw-reader").unwrap();
    let raw = services::raw(&node, &bus).unwrap();
    let subscriber = raw.subscriber().unwrap();
    let _ = subscriber.receive().unwrap(); // connect

    let args = SimArgs {
        vehicles: Some(1),
        seed: 3,
        speed: 0.0,
        flow: bwim_sim::traffic::TrafficConfig::default().flow_veh_per_h,
        noise_microstrain: 0.5,
        road: RoadClass::Good,
        lead_in: Some(1.0),
        block_frames: Some(256),
        stream_id: 7,
        connect_grace_ms: 100,
    };
    let tap = RawLogTap::open(log_dir, &site.raw_log).unwrap();
    let source = {
        let bus = bus.clone();
        let site = site.clone();
        std::thread::spawn(move || run_sim(&bus, &site, &args, Some(tap), &mut || {}).unwrap())
    };

    let mut published: Blocks = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(WATCHDOG_S);
    loop {
        assert!(Instant::now() < deadline, "no end of stream");
        match subscriber.receive_checked().unwrap() {
            Some(s) => {
                let h: RawHeader = *s.user_header();
                if h.is_end_of_stream() {
                    break;
                }
                published.push((block_meta(&h), s.payload().to_vec()));
            }
            None => std::thread::sleep(Duration::from_millis(1)),
        }
    }
    drop(subscriber);
    drop(raw);
    let report = source.join().unwrap();
    assert!(report.end_of_stream && report.undelivered == 0, "{report:?}");
    assert_eq!(report.blocks, published.len() as u64);

    let reader = RawLogReader::open(log_dir).unwrap();
    let mut blocks = reader.blocks();
    let logged: Blocks = blocks.by_ref().map(|b| (b.meta, b.samples.into_owned())).collect();
    (published, logged, blocks.into_report())
}
