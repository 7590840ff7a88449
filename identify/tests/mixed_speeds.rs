//! Detection in a window of vehicles at different speeds: a light, fast truck following a
//! heavy, slow one in the same lane, entering as the slow one's rear axle is 3 m from the far
//! support. The window's stack is taken at the heavy truck's speed (the cross-correlation's);
//! the fast truck's axles are then stacked at the wrong lag and sink below the threshold or
//! join the slow truck, unless detection stacks again at its own speed
//! (`identify.detect_restack_speed_ratio`). A follower closer than this (its front axle within
//! max_axle_spacing, at the window's speed, of the leader's rear) is not separated by the
//! detection yet (`identify/NOTES.md`).
#![allow(clippy::unwrap_used)]

mod common;

use bwim_identify::{Identifier, VehicleAxles, Window};
use common::*;

const XS: [f64; 4] = [8.0, 10.0, 12.0, 14.0];

fn run(passages: &[Passage], dy: Dynamics, restack: f64) -> Vec<VehicleAxles> {
    let beam = Beam::Simple(20.0);
    let mut site = site(beam, &XS);
    site.identify.detect_restack_speed_ratio = restack;
    let data = generate(beam, &site, passages, dy, duration(beam, passages));
    Identifier::new(&site).unwrap().identify(&Window::raw(512.0, &data)).unwrap()
}

/// The 5-axle at `slow` m/s, then the 3-axle at `fast` m/s entering as the 5-axle's rear
/// axle is 17 m on the 20 m span.
fn follower(slow: f64, fast: f64) -> [Passage; 2] {
    let five = Truck::five_axle();
    let t_fast = 0.5 + (17.0 + five.length()) / slow;
    [Passage::steady(five, 0, slow, 0.5), Passage::steady(Truck::three_axle(), 0, fast, t_fast)]
}

fn at_speed(out: &[VehicleAxles], v: f64) -> Option<&VehicleAxles> {
    out.iter().find(|r| r.lane == 1 && (r.speed_mps - v).abs() / v < 0.05)
}

/// Both trucks read as two vehicles of lane 1 at their own speeds, each with at least two axles.
fn both_read(out: &[VehicleAxles], slow: f64, fast: f64) -> bool {
    out.iter().filter(|r| r.lane == 1).count() == 2
        && [slow, fast].iter().all(|&v| at_speed(out, v).is_some_and(|r| r.axle_count >= 2))
}

#[test]
fn a_fast_light_truck_behind_a_slow_heavy_one_is_read_at_its_own_speed() {
    let mut lost_without = 0;
    for (seed, (slow, fast)) in
        [(12.0, 26.0), (14.0, 26.0), (12.0, 22.0), (14.0, 30.0)].into_iter().enumerate()
    {
        let p = follower(slow, fast);
        let dy = Dynamics::rough(0.03, seed as u64 + 1);
        let out = run(&p, dy, 0.1);
        assert!(both_read(&out, slow, fast), "{slow}/{fast}: {out:#?}");
        let r = at_speed(&out, fast).unwrap();
        if r.axle_count == 3 {
            for (a, b) in r.spacings_m.iter().zip(&p[1].truck.spacings) {
                assert!((a - b).abs() / b < 0.05, "{slow}/{fast}: spacing {a} for {b}");
            }
        }
        // The control: one stack at the window's speed.
        if !both_read(&run(&p, dy, 0.0), slow, fast) {
            lost_without += 1;
        }
    }
    assert!(lost_without > 0, "the cases do not need the second stack");
}
