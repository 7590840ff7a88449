//! Event detection on synthetic streams with closed-form vehicle responses (see `common`).
#![allow(clippy::unwrap_used)]

mod common;

use bwim_filter::{Event, EventDetector, FilterError, Lowpass, cutoff_hz, filter_event};
use common::{FS, Stream, Vehicle, detect, site};

/// The event contains the whole crossing with at most the margins around it (± 0.15 s at the
/// end for the trigger low-pass's delay and the noise at the edges).
fn assert_bounds(e: &Event, v: &Vehicle) {
    let pre = FS as u64; // 1 s
    let post = FS as u64;
    let slack = (0.15 * FS) as u64;
    assert!(
        e.start_sample <= v.entry_sample(),
        "start {} > entry {}",
        e.start_sample,
        v.entry_sample()
    );
    assert!(e.start_sample + pre >= v.entry_sample(), "start {} too early", e.start_sample);
    assert!(
        e.end_sample() >= v.exit_sample() + post - slack,
        "end {} < exit {}",
        e.end_sample(),
        v.exit_sample()
    );
    assert!(
        e.end_sample() <= v.exit_sample() + post + slack,
        "end {} too late (exit {})",
        e.end_sample(),
        v.exit_sample()
    );
    assert!(e.trigger_sample >= v.entry_sample());
    // A slow vehicle's strain rises slowly: the trigger may come ~0.5 s after its entry.
    assert!(e.trigger_sample <= v.entry_sample() + (0.6 * FS) as u64);
}

#[test]
fn single_vehicle_bounds_and_crossing_time() {
    let v = Vehicle::truck3(12.0, 20.0, 1);
    let s = Stream::new(20.0, vec![v.clone()]);
    let events = detect(&site(), &s.samples(), 512);
    assert_eq!(events.len(), 1, "{:?}", events.iter().map(|e| e.start_sample).collect::<Vec<_>>());
    let e = &events[0];
    assert_bounds(e, &v);
    assert_eq!(e.id, 0);
    assert_eq!(e.channels, 10);
    assert_eq!(e.data.len(), 10 * e.len);
    assert_eq!(e.flags, Default::default());
    let rel = (e.crossing_time_s - v.crossing_time()).abs() / v.crossing_time();
    eprintln!(
        "crossing time {} s vs {} s ({:.1} %)",
        e.crossing_time_s,
        v.crossing_time(),
        rel * 100.0
    );
    assert!(rel < 0.15, "crossing time {} vs {}", e.crossing_time_s, v.crossing_time());
    // Baseline removed: the channel offsets (5c − 20 µε) are gone; the pre-trigger part is ~0.
    for c in 0..10 {
        assert!(
            (e.baseline[c] - (5.0 * c as f64 - 20.0)).abs() < 0.1,
            "baseline {c}: {}",
            e.baseline[c]
        );
        let head = &e.channel(c)[..(0.5 * FS) as usize];
        let mean = head.iter().sum::<f64>() / head.len() as f64;
        assert!(mean.abs() < 0.1, "channel {c} pre-trigger mean {mean}");
    }
    // The data is the raw strain minus the baseline: compare with the closed form at the peak.
    let g2 = e.channel(1); // G2 at 10 m
    let t_mid = v.t0 + (10.0 + 5.6 / 2.0) / v.v;
    let i = ((t_mid * FS) as u64 - e.start_sample) as usize;
    let truth =
        common::strain(std::slice::from_ref(&v), 2, 10.0, (e.start_sample + i as u64) as f64 / FS);
    assert!((g2[i] - truth).abs() < 2.5, "{} vs {truth}", g2[i]); // 5σ of the noise
}

#[test]
fn separate_vehicles_are_separate_events() {
    let vs = vec![
        Vehicle::truck3(10.0, 20.0, 1),
        Vehicle::truck3(16.0, 12.0, 2),
        Vehicle::truck3(25.0, 28.0, 1),
    ];
    let s = Stream::new(32.0, vs.clone());
    let events = detect(&site(), &s.samples(), 64);
    assert_eq!(events.len(), 3);
    for (k, (e, v)) in events.iter().zip(&vs).enumerate() {
        assert_eq!(e.id, k as u64);
        assert_bounds(e, v);
        let rel = (e.crossing_time_s - v.crossing_time()).abs() / v.crossing_time();
        assert!(rel < 0.15, "vehicle {k}: {} vs {}", e.crossing_time_s, v.crossing_time());
    }
}

#[test]
fn overlapping_vehicles_merge() {
    // B enters lane 2 while A is still on the bridge; C enters 0.3 s (< settle 0.5 s) after B
    // leaves: all three are one event. D, 6 s later, is another.
    let a = Vehicle::truck3(10.0, 20.0, 1);
    let b = Vehicle::truck3(10.8, 20.0, 2);
    let c = Vehicle::truck3(b.t_exit() + 0.3, 20.0, 1);
    let d = Vehicle::truck3(c.t_exit() + 6.0, 20.0, 2);
    let s = Stream::new(d.t_exit() + 4.0, vec![a.clone(), b, c.clone(), d.clone()]);
    let events = detect(&site(), &s.samples(), 7);
    assert_eq!(
        events.len(),
        2,
        "{:?}",
        events.iter().map(|e| (e.start_sample, e.len)).collect::<Vec<_>>()
    );
    let merged = Vehicle {
        t0: a.t0,
        v: 20.0,
        axles: vec![(0.0, 1.0), ((c.t_exit() - a.t0) * 20.0 - 20.0, 1.0)],
        lane: 1,
    };
    assert_bounds(&events[0], &merged);
    assert_bounds(&events[1], &d);
}

#[test]
fn drift_is_followed_without_false_triggers() {
    // Per channel: 0.005 µε/s ramp plus a 2 µε sine of 10 min period (each channel its phase).
    let mut s = Stream::new(300.0, vec![]);
    s.ramp = 0.005;
    s.sine = (2.0, 600.0);
    let site = site();
    let samples = s.samples();
    let mut det = EventDetector::new(&site).unwrap();
    let mut out = Vec::new();
    det.push_block(0, &samples, &mut out).unwrap();
    assert!(
        out.is_empty(),
        "false triggers at {:?}",
        out.iter().map(|e| e.trigger_sample).collect::<Vec<_>>()
    );
    // The baseline is at the drifted level (lag ≈ rate · (τ + guard) = 0.03 · 12 s).
    let t = 300.0 - 1.0 / FS;
    for c in 0..10 {
        let truth = 5.0 * c as f64 - 20.0
            + 0.005 * t
            + 2.0 * (2.0 * std::f64::consts::PI * t / 600.0 + c as f64).sin();
        let b = det.baseline(c).unwrap();
        assert!((b - truth).abs() < 0.6, "channel {c}: baseline {b} vs {truth}");
    }
    // With vehicles on the drifting stream: each found, bounds right.
    let vs = vec![Vehicle::truck3(100.0, 20.0, 1), Vehicle::truck3(200.0, 15.0, 2)];
    s.vehicles = vs.clone();
    let events = detect(&site, &s.samples(), 512);
    assert_eq!(events.len(), 2);
    for (e, v) in events.iter().zip(&vs) {
        assert_bounds(e, v);
    }
}

#[test]
fn long_event_is_truncated_and_the_baseline_reacquired() {
    let mut site = site();
    site.detection.max_event_s = 5.0;
    // A load parked on the trigger section (8 µε on each of the four channels) from 20 s to 40 s.
    let mut s = Stream::new(60.0, vec![Vehicle::truck3(50.0, 20.0, 1)]);
    s.extra = Some(|t| if (20.0..40.0).contains(&t) { 8.0 } else { 0.0 });
    let events = detect(&site, &s.samples(), 333);
    let first = &events[0];
    assert!(first.flags.truncated && first.flags.clipped_end);
    assert_eq!(first.len, (5.0 * FS) as usize);
    // What the filter stage sizes the event publisher's slots by: no window is longer.
    let longest = EventDetector::new(&site).expect("detector").max_window_samples();
    assert_eq!(longest, first.len as u64);
    assert!(events.iter().all(|e| e.len as u64 <= longest));
    assert!(
        first.trigger_sample >= (20.0 * FS) as u64 && first.trigger_sample < (20.1 * FS) as u64
    );
    // No event between the truncation and the load leaving: the baseline took the new level.
    assert!(
        events.iter().all(
            |e| e.trigger_sample < (26.0 * FS) as u64 || e.trigger_sample >= (40.0 * FS) as u64
        )
    );
    // The load leaving is one more truncated event; then the truck is a normal event.
    let last = events.last().unwrap();
    assert!(!last.flags.truncated);
    assert_bounds(last, &Vehicle::truck3(50.0, 20.0, 1));
    assert_eq!(
        events.len(),
        3,
        "{:?}",
        events.iter().map(|e| (e.trigger_sample, e.flags)).collect::<Vec<_>>()
    );
}

fn messy_stream() -> Vec<f32> {
    let vs = vec![
        Vehicle::truck3(9.0, 20.0, 1),
        Vehicle::truck3(15.0, 11.0, 2),
        Vehicle::truck3(15.9, 25.0, 1),
        Vehicle::truck3(26.0, 30.0, 2),
    ];
    let mut s = Stream::new(30.0, vs);
    // 0.003 µε/s per channel: the steepest part of a ±50 µε daily cycle, before the drift rate
    // is known (the first 30 s).
    s.ramp = 0.003;
    let mut x = s.samples();
    // NaN bursts on a trigger channel (G2_x10, index 1): idle, then inside an event.
    for i in (12 * 512)..(12 * 512 + 100) {
        x[i * 10 + 1] = f32::NAN;
    }
    for i in (27 * 512)..(27 * 512 + 40) {
        x[i * 10 + 1] = f32::NAN;
    }
    // Inf and an absurd value elsewhere.
    x[20 * 512 * 10 + 3] = f32::INFINITY;
    x[20 * 512 * 10 + 5] = -1e30;
    x
}

#[test]
fn events_are_bit_identical_for_any_block_size() {
    let x = messy_stream();
    let site = site();
    let whole = detect(&site, &x, x.len() / 10);
    assert_eq!(
        whole.len(),
        3,
        "{:?}",
        whole.iter().map(|e| (e.start_sample, e.len)).collect::<Vec<_>>()
    );
    for block in [1, 7, 64, 512] {
        let ev = detect(&site, &x, block);
        assert_eq!(ev, whole, "block size {block}");
    }
}

#[test]
fn missing_values_never_poison_the_detector() {
    let x = messy_stream();
    let site = site();
    let events = detect(&site, &x, 100);
    // Vehicle 1, the merged pair 2+3, vehicle 4 (which holds the second NaN burst).
    assert_eq!(events.len(), 3);
    assert!(!events[0].flags.missing);
    let last = &events[2];
    assert!(last.flags.missing);
    assert_eq!(last.missing_values, 40);
    assert_bounds(last, &Vehicle::truck3(26.0, 30.0, 2));
    for e in &events {
        assert!(e.data.iter().all(|v| v.is_finite()));
        assert!(e.baseline.iter().all(|v| v.is_finite()));
    }
    // Filled values hold the last valid one.
    let g2 = last.channel(1);
    let i0 = 27 * 512 - last.start_sample as usize;
    for i in i0..i0 + 40 {
        assert_eq!(g2[i], g2[i0 - 1]);
    }
    // A channel that is dead for the whole stream: still works, its data is 0, counted missing.
    let mut dead = x.clone();
    for i in 0..dead.len() / 10 {
        dead[i * 10 + 8] = f32::NAN; // G1_x10, a trigger channel
    }
    let ev = detect(&site, &dead, 512);
    assert_eq!(ev.len(), 3);
    assert!(ev[0].channel(8).iter().all(|v| *v == 0.0));
    assert_eq!(ev[0].missing_values, ev[0].len);
}

#[test]
fn gaps_overlaps_and_bad_blocks() {
    let site = site();
    let v = Vehicle::truck3(12.0, 20.0, 1);
    let x = Stream::new(30.0, vec![v.clone(), Vehicle::truck3(25.0, 20.0, 1)]).samples();
    let mut det = EventDetector::new(&site).unwrap();
    let mut out = Vec::new();
    // Wrong length: refused.
    assert_eq!(
        det.push_block(0, &x[..15], &mut out),
        Err(FilterError::BlockLength { len: 15, channels: 10 })
    );
    // Up to the middle of the first vehicle.
    let cut = (12.5 * FS) as usize;
    det.push_block(0, &x[..cut * 10], &mut out).unwrap();
    assert!(det.is_open());
    // A block that repeats samples: refused, nothing changes.
    assert_eq!(
        det.push_block(cut as u64 - 5, &x[(cut - 5) * 10..(cut + 5) * 10], &mut out),
        Err(FilterError::BlockOverlap { expected: cut as u64, got: cut as u64 - 5 })
    );
    assert!(out.is_empty());
    // Skip 3 s: a gap; the open event is closed and flagged.
    let resume = cut + (3.0 * FS) as usize;
    let r = det.push_block(resume as u64, &x[resume * 10..], &mut out).unwrap();
    let gap = r.gap.unwrap();
    assert_eq!(
        (gap.expected, gap.got, gap.missing_samples()),
        (cut as u64, resume as u64, 3 * 512)
    );
    assert!(out.len() >= 2);
    let e0 = &out[0];
    assert!(e0.flags.gap && e0.flags.clipped_end && !e0.flags.truncated);
    assert_eq!(e0.end_sample(), cut as u64);
    // The second vehicle after the gap is a normal event.
    let e_last = out.last().unwrap();
    assert_bounds(e_last, &Vehicle::truck3(25.0, 20.0, 1));
    assert!(!e_last.flags.gap);
}

#[test]
fn flush_closes_an_open_event() {
    let site = site();
    let v = Vehicle::truck3(12.0, 20.0, 1);
    let x = Stream::new(12.6, vec![v]).samples();
    let mut det = EventDetector::new(&site).unwrap();
    let mut out = Vec::new();
    det.push_block(1000, &x, &mut out).unwrap();
    assert!(out.is_empty());
    det.flush(&mut out);
    assert_eq!(out.len(), 1);
    assert!(out[0].flags.end_of_stream && out[0].flags.clipped_end);
    assert_eq!(out[0].end_sample(), 1000 + (x.len() / 10) as u64);
    assert_eq!(det.next_sample(), None);
    // A new stream after flush: ids continue.
    let y = Stream::new(20.0, vec![Vehicle::truck3(12.0, 20.0, 1)]).samples();
    det.push_block(0, &y, &mut out).unwrap();
    det.flush(&mut out);
    assert_eq!(out.len(), 2);
    assert_eq!(out[1].id, 1);
}

#[test]
fn filter_event_uses_the_paper_cutoff() {
    let site = site();
    let v = Vehicle::truck3(12.0, 20.0, 1);
    let events = detect(&site, &Stream::new(20.0, vec![v]).samples(), 512);
    let e = &events[0];
    let f = filter_event(e, &site.filter, 20.0).unwrap();
    let fc = cutoff_hz(&site.filter, 20.0, e.crossing_time_s, FS);
    assert_eq!(f.cutoff_hz, fc);
    // Paper rule with the true crossing time gives 12 · (28.6 / 1.28) / 40 = 6.7 Hz.
    assert!((fc - 6.7).abs() < 1.0, "{fc}");
    assert_eq!((f.order, f.len, f.channels, f.id), (4, e.len, 10, e.id));
    let mut lp = Lowpass::design(4, fc, FS).unwrap();
    for c in 0..10 {
        let mut y = vec![0.0; e.len];
        lp.filtfilt(e.channel(c), &mut y).unwrap();
        assert_eq!(f.channel(c), y.as_slice());
    }
    // Filtering removes most of the noise: residual vs the closed form drops.
    let truth: Vec<f64> = (0..e.len)
        .map(|i| {
            common::strain(
                &[Vehicle::truck3(12.0, 20.0, 1)],
                2,
                10.0,
                (e.start_sample + i as u64) as f64 / FS,
            )
        })
        .collect();
    let rms = |a: &[f64]| {
        (a.iter().zip(&truth).map(|(x, t)| (x - t).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
    };
    let (raw, filt) = (rms(e.channel(1)), rms(f.channel(1)));
    eprintln!("rms error vs truth: raw {raw:.3} µε, filtered {filt:.3} µε");
    assert!(filt < 0.5 * raw);
}

#[test]
fn a_steep_drift_neither_lags_nor_holds_events_open() {
    // 0.02 µε/s per channel (0.08 µε/s on the trigger sum), vehicles once the drift rate is
    // known; two of them 3 s apart so the baseline is stale for a while.
    let vs = vec![
        Vehicle::truck3(60.0, 20.0, 1),
        Vehicle::truck3(63.0, 10.0, 2),
        Vehicle::truck3(75.0, 25.0, 1),
    ];
    let mut s = Stream::new(85.0, vs.clone());
    s.ramp = 0.02;
    let x = s.samples();
    let events = detect(&site(), &x, 512);
    assert_eq!(
        events.len(),
        3,
        "{:?}",
        events.iter().map(|e| (e.start_sample, e.len)).collect::<Vec<_>>()
    );
    for (e, v) in events.iter().zip(&vs) {
        assert_bounds(e, v);
        // The baseline removed is the drifted offset at the trigger, without lag.
        let t = e.trigger_sample as f64 / FS;
        for c in 0..10 {
            let truth = 5.0 * c as f64 - 20.0 + 0.02 * t;
            assert!(
                (e.baseline[c] - truth).abs() < 0.1,
                "channel {c}: {} vs {truth}",
                e.baseline[c]
            );
        }
    }
}

#[test]
fn polarity_selects_the_sign() {
    // The same stream negated (e.g. gauges over an interior support).
    let v = Vehicle::truck3(12.0, 20.0, 1);
    let x: Vec<f32> = Stream::new(20.0, vec![v.clone()]).samples().iter().map(|s| -s).collect();
    let mut site = site();
    site.detection.polarity = bwim_site::TriggerPolarity::Positive;
    assert!(detect(&site, &x, 512).is_empty());
    for p in [bwim_site::TriggerPolarity::Negative, bwim_site::TriggerPolarity::Both] {
        site.detection.polarity = p;
        let ev = detect(&site, &x, 512);
        assert_eq!(ev.len(), 1, "{p:?}");
        assert_bounds(&ev[0], &v);
        assert!(ev[0].trigger_peak > 30.0);
    }
}

#[test]
fn unhealthy_channels_flag_the_event_and_name_the_channel() {
    use bwim_filter::health_flags;
    let v = Vehicle::truck3(12.0, 20.0, 1);
    let s = Stream::new(20.0, vec![v.clone()]);
    // Strains of a heavy truck (×5: the synthetic truck gives ~17 µε, below the smallest clip
    // excursion the checks judge, `saturation_min_excursion_microstrain` = 20 µε).
    let clean: Vec<f32> = s.samples().iter().map(|x| 5.0 * x).collect();
    let site = site();
    let nc = 10;
    let frames = clean.len() / nc;
    // Channel 1 (the largest strain) clipped at 60 % of its peak above rest; channel 5 stuck
    // (constant); a spike train on 7.
    let rest1 = clean[nc + 1];
    let peak1 = (0..frames).map(|i| clean[i * nc + 1]).fold(f32::MIN, f32::max);
    assert!(peak1 - rest1 > 50.0, "channel 1 rises {} µε", peak1 - rest1);
    let clip = rest1 + 0.6 * (peak1 - rest1);
    let mut bad = clean.clone();
    for i in 0..frames {
        bad[i * nc + 1] = bad[i * nc + 1].min(clip);
        bad[i * nc + 5] = 1.25;
    }
    for k in 0..9 {
        bad[((13.0 + 0.31 * k as f64) * FS) as usize * nc + 7] += 40.0;
    }
    let ok = detect(&site, &clean, 512);
    assert_eq!(ok.len(), 1);
    assert!(ok[0].channel_health.iter().all(|f| *f == 0), "{:?}", ok[0].channel_health);
    let ev = detect(&site, &bad, 512);
    assert_eq!(ev.len(), 1);
    let e = &ev[0];
    assert!(e.flags.saturated && e.flags.dead_channel && e.flags.spikes, "{:?}", e.flags);
    assert_eq!(e.channel_health[1], health_flags::SATURATED, "{:?}", e.channel_health);
    assert_eq!(e.channel_health[5], health_flags::DEAD, "{:?}", e.channel_health);
    assert_eq!(e.channel_health[7], health_flags::SPIKES, "{:?}", e.channel_health);
    for c in [0, 2, 3, 4, 6, 8, 9] {
        assert_eq!(e.channel_health[c], 0, "channel {c}: {:?}", e.channel_health);
    }
}

/// A quiet stream gives no event, also where the trigger low-pass makes the trigger's σ far
/// below one sample's noise (a slow trigger cut-off, or a fast sample rate): the low-pass
/// starts at the quiet level 0, not at its first (noisy) input, which used to open a noise
/// event at the start of every such stream.
#[test]
fn a_quiet_stream_opens_no_event_at_its_start() {
    let mut site = site();
    site.detection.trigger_lowpass_hz = 1.0;
    for seed in 1..=8 {
        let mut s = Stream::new(20.0, Vec::new());
        s.seed = seed;
        let events = detect(&site, &s.samples(), 512);
        let starts: Vec<u64> = events.iter().map(|e| e.start_sample).collect();
        assert!(events.is_empty(), "seed {seed}: events at {starts:?}");
    }
}
