//! Times `identify` for one 5-axle vehicle (10 channels, 512 Hz, ~4 s window, 5 % noise with
//! bounce, hop and the first mode). Run: `cargo run -p bwim-identify --release --example bench`.
//! `bench DIR [RUNS]` times instead the whole recording of a case directory as `bwim simulate`
//! writes it (site.toml + recording.csv) as one window, e.g. under a profiler.
#![allow(clippy::unwrap_used)]

mod case;

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

use bwim_identify::{Identifier, Window};
use common::*;

fn main() {
    if let Some(dir) = std::env::args().nth(1) {
        let runs = std::env::args().nth(2).map_or(5, |r| r.parse().unwrap());
        return bench_dir(&dir, runs);
    }
    let beam = Beam::Simple(20.0);
    let site = site(beam, &[8.0, 10.0, 12.0, 14.0]);
    let id = Identifier::new(&site).unwrap();
    for v in [10.0, 20.0, 30.0] {
        let p = vec![Passage::steady(Truck::five_axle(), 0, v, 0.5)];
        let d = duration(beam, &p).max(4.0);
        let data = generate(beam, &site, &p, Dynamics::rough(0.05, 1), d);
        let w = Window::raw(512.0, &data);
        let runs = 20;
        let mut out = Vec::new();
        let t = Instant::now();
        for _ in 0..runs {
            out = id.identify(&w).unwrap();
        }
        let us = t.elapsed().as_secs_f64() * 1e6 / runs as f64;
        let r = &out[0];
        println!(
            "v {v:>4} m/s, window {:.2} s: {us:>9.0} µs per identify; speed {:.3}, spacings {:?}",
            data[0].len() as f64 / 512.0,
            r.speed_mps,
            r.spacings_m
        );
    }
}

/// Times `identify` on the recording of case directory `dir`, `runs` times.
fn bench_dir(dir: &str, runs: usize) {
    let (site, data) = case::load(dir);
    let id = Identifier::new(&site).unwrap();
    let w = Window::raw(site.sample_rate_hz, &data);
    let t = Instant::now();
    let mut out = Vec::new();
    for _ in 0..runs {
        out = id.identify(&w).unwrap();
    }
    let us = t.elapsed().as_secs_f64() * 1e6 / runs as f64;
    for r in &out {
        println!(
            "{dir}: {us:.0} µs per identify; lane {} speed {:.4}, acceleration {:.3}, spacings {:?}",
            r.lane, r.speed_mps, r.accel_mps2, r.spacings_m
        );
    }
}
