//! `identify.load_slope_refit`: the final refit with each axle's load a straight line in time
//! on every VSSB. A static crossing keeps its constant-load reading (the test refuses the
//! slope terms); a load that changes within the VSSB crossings (bounce ±30 % at 3 Hz at
//! 25 m/s, noise-free; six phases) is read at a truer speed with the refit than without.
#![allow(clippy::unwrap_used)]

mod common;

use bwim_identify::{Identifier, VehicleAxles, Window};
use common::*;

const XS: [f64; 4] = [8.0, 10.0, 12.0, 14.0];

fn identify(refit: bool, dy: Dynamics, v: f64) -> Vec<VehicleAxles> {
    let beam = Beam::Simple(20.0);
    let mut site = site(beam, &XS);
    site.identify.load_slope_refit = refit;
    let p = vec![Passage::steady(Truck::two_axle(), 0, v, 0.4)];
    let data = generate(beam, &site, &p, dy, duration(beam, &p));
    let id = Identifier::new(&site).unwrap();
    id.identify(&Window::raw(site.sample_rate_hz, &data)).unwrap()
}

#[test]
fn a_static_crossing_is_read_as_without_the_refit() {
    for v in [10.0, 25.0] {
        let (on, off) = (identify(true, Dynamics::none(), v), identify(false, Dynamics::none(), v));
        assert_eq!(on.len(), 1);
        assert_eq!(on[0].speed_mps, off[0].speed_mps, "at {v} m/s");
        assert_eq!(on[0].spacings_m, off[0].spacings_m, "at {v} m/s");
    }
}

#[test]
fn a_load_changing_within_the_crossings_is_read_at_a_truer_speed() {
    let v = 25.0;
    let (mut err_on, mut err_off) = (0.0, 0.0);
    for seed in 0..6 {
        let dy = Dynamics { bounce: 0.3, bounce_hz: 3.0, ..Dynamics::none() };
        let dy = Dynamics { seed, ..dy };
        let (on, off) = (identify(true, dy, v), identify(false, dy, v));
        assert_eq!((on.len(), off.len()), (1, 1), "seed {seed}");
        err_on += (on[0].speed_mps - v).abs() / v;
        err_off += (off[0].speed_mps - v).abs() / v;
    }
    eprintln!("mean |speed error|: refit {:.3} %, without {:.3} %", err_on / 0.06, err_off / 0.06);
    assert!(err_on < 0.5 * err_off, "refit {err_on} vs without {err_off} (sums over 6 seeds)");
}
