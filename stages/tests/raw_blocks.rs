//! The filter stage's handling of bad raw blocks, block by block on the real bus
//! (`local::Service`, one thread): a block with the wrong channel count or sample rate, a
//! duplicate and an out-of-order block are skipped and counted; a block that never came is
//! reported downstream as a `GAP | SAMPLE_GAP` event covering exactly its samples; the stream
//! goes on after each.

use std::time::Duration;

use bwim_bus::iceoryx2::prelude::local;
use bwim_bus::{BusConfig, EventHeader, RawHeader, event_flags, services};
use bwim_stages::filter_stage::FilterState;

type L = local::Service;

const FRAMES: u32 = 512;

fn header(seq: u64, channels: u32, fs: f64) -> RawHeader {
    RawHeader {
        stream_id: 1,
        epoch: 1,
        sequence: seq,
        first_sample: seq * u64::from(FRAMES),
        samples: FRAMES,
        channels,
        sample_rate_hz: fs,
        ..RawHeader::default()
    }
}

/// A quiet block: small deterministic noise on every channel.
fn quiet(seq: u64, channels: usize) -> Vec<f32> {
    (0..FRAMES as usize * channels)
        .map(|i| (((i as u64 + seq * 7919) * 2_654_435_761 % 1000) as f32 / 1000.0 - 0.5) * 0.2)
        .collect()
}

#[test]
fn bad_blocks_are_skipped_counted_and_missing_ones_reported() {
    let (tx, rx) = std::sync::mpsc::channel();
    let h = std::thread::spawn(move || {
        body();
        let _ = tx.send(());
    });
    match rx.recv_timeout(Duration::from_secs(120)) {
        Ok(()) => {}
        Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
            if let Err(p) = h.join() {
                std::panic::resume_unwind(p);
            }
        }
        Err(e) => panic!("watchdog: still running after 120 s ({e})"),
    }
}

fn body() {
    let site = bwim_sim::default_site();
    let nc = site.channels.len();
    let fs = site.sample_rate_hz;
    let bus = BusConfig::with_prefix(format!("bwrb{}_", std::process::id()));
    let node = bus.node::<L>("rawblocks").expect("node");
    let events = services::event(&node, &bus).expect("event service");
    let out = events.publisher().expect("event publisher");
    let sub = events.subscriber().expect("event subscriber");
    let mut stage = FilterState::new(&site).expect("filter state");
    let feed = |stage: &mut FilterState, h: RawHeader, n: usize| {
        let payload = quiet(h.sequence, n);
        stage.on_raw(&h, &payload, &out);
    };
    for seq in 0..3 {
        feed(&mut stage, header(seq, nc as u32, fs), nc);
    }
    feed(&mut stage, header(2, nc as u32, fs), nc); // duplicate
    feed(&mut stage, header(4, nc as u32, fs), nc); // block 3 never came (yet)
    feed(&mut stage, header(3, nc as u32, fs), nc); // ... then came late: out of order
    feed(&mut stage, header(5, nc as u32 - 1, fs), nc - 1); // a channel short
    feed(&mut stage, header(5, nc as u32, fs / 2.0), nc); // another sample rate
    feed(&mut stage, header(5, nc as u32, fs), nc);
    let r = stage.report().clone();
    assert_eq!(r.blocks, 5, "blocks 0, 1, 2, 4, 5 were searched: {r:?}");
    assert_eq!(r.samples, 5 * u64::from(FRAMES), "{r:?}");
    assert_eq!(r.rejected_blocks, 4, "duplicate, late, short, other rate: {r:?}");
    assert_eq!(r.gaps, 1, "{r:?}");
    let mut gaps: Vec<EventHeader> = Vec::new();
    while let Some(s) = sub.receive().expect("receive") {
        gaps.push(*s.user_header());
    }
    assert_eq!(gaps.len(), 1, "one event: the gap ({gaps:?})");
    let g = gaps[0];
    assert_eq!(g.flags & event_flags::GAP, event_flags::GAP);
    assert_eq!(g.flags & event_flags::SAMPLE_GAP, event_flags::SAMPLE_GAP);
    assert_eq!((g.first_sample, g.samples), (3 * u64::from(FRAMES), FRAMES), "{g:?}");
    assert_eq!(g.channels, 0, "a gap has no payload");
}
