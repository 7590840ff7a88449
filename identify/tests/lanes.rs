//! Multiple presence and the lane decision: one vehicle per lane, no phantom.
#![allow(clippy::unwrap_used)]

mod common;

use bwim_identify::{Identifier, VehicleAxles, Window};
use common::*;

const XS: [f64; 4] = [8.0, 10.0, 12.0, 14.0];

fn run(passages: &[Passage], dy: Dynamics) -> Vec<VehicleAxles> {
    let beam = Beam::Simple(20.0);
    let site = site(beam, &XS);
    let data = generate(beam, &site, passages, dy, duration(beam, passages));
    Identifier::new(&site).unwrap().identify(&Window::raw(512.0, &data)).unwrap()
}

fn check_vehicle(out: &[VehicleAxles], lane: u32, truck: &Truck, v: f64, tol: f64) {
    let r = out
        .iter()
        .find(|r| r.lane == lane)
        .unwrap_or_else(|| panic!("no vehicle in lane {lane}: {out:#?}"));
    let exp = expected_spacings(truck, 2.0);
    let spacings = r.group_equivalent_spacings_m();
    assert_eq!(spacings.len(), exp.len(), "lane {lane}: {r:#?}");
    assert!((r.speed_mps - v).abs() / v < tol, "lane {lane} speed {} vs {v}", r.speed_mps);
    for (a, b) in spacings.iter().zip(&exp) {
        assert!((a - b).abs() / b < 2.0 * tol, "lane {lane} spacing {a} vs {b}");
    }
}

#[test]
fn single_vehicle_gives_no_phantom() {
    for (lane, truck) in [(0, Truck::two_axle()), (1, Truck::three_axle()), (0, Truck::five_axle())]
    {
        let p = [Passage::steady(truck.clone(), lane, 20.0, 0.5)];
        let out = run(&p, Dynamics::rough(0.02, 3));
        assert_eq!(out.len(), 1, "{out:#?}");
        check_vehicle(&out, lane as u32 + 1, &truck, 20.0, 0.05);
    }
}

#[test]
fn vehicle_on_the_centre_line_is_one_vehicle() {
    let p = [Passage::steady(Truck::three_axle(), 2, 20.0, 0.5)];
    let out = run(&p, Dynamics::none());
    assert_eq!(out.len(), 1, "{out:#?}");
}

#[test]
fn side_by_side_and_staggered_give_one_vehicle_per_lane() {
    for gap in [0.0, 5.0] {
        for v in [10.0, 20.0, 30.0] {
            let p = [
                Passage::steady(Truck::two_axle(), 0, v, 0.5),
                Passage::steady(Truck::three_axle(), 1, v, 0.5 - gap / v),
            ];
            let out = run(&p, Dynamics::none());
            assert_eq!(out.len(), 2, "gap {gap} v {v}: {out:#?}");
            check_vehicle(&out, 1, &p[0].truck, v, 0.02);
            check_vehicle(&out, 2, &p[1].truck, v, 0.02);
        }
    }
}

#[test]
fn different_speeds_in_two_lanes() {
    for v2 in [10.0, 15.0, 25.0, 30.0] {
        let p = [
            Passage::steady(Truck::two_axle(), 0, 20.0, 0.5),
            Passage::steady(Truck::three_axle(), 1, v2, 0.5),
        ];
        let out = run(&p, Dynamics::none());
        assert_eq!(out.len(), 2, "v2 {v2}: {out:#?}");
        check_vehicle(&out, 1, &p[0].truck, 20.0, 0.02);
        check_vehicle(&out, 2, &p[1].truck, v2, 0.02);
    }
}

/// At a head-to-head distance of 10 m the lane-2 truck's rear axle passes 1.46 m ahead of the
/// lane-1 truck's front axle, closer than the 2 m gauge spacing: both chains see one peak.
#[test]
fn staggered_ten_metres() {
    for v in [10.0, 20.0, 30.0] {
        let p = [
            Passage::steady(Truck::two_axle(), 0, v, 0.5),
            Passage::steady(Truck::three_axle(), 1, v, 0.5 - 10.0 / v),
        ];
        let out = run(&p, Dynamics::none());
        assert_eq!(out.len(), 2, "v {v}: {out:#?}");
        check_vehicle(&out, 1, &p[0].truck, v, 0.02);
        check_vehicle(&out, 2, &p[1].truck, v, 0.02);
    }
}

/// Side by side, the lane-1 truck's rear axle passes 0.8 m ahead of the lane-2 truck's (the
/// simulator's 2-axle truck beside its 3-axle one, the paper's Table 6 at 0 m): closer than
/// the merge tolerance of the chains' candidates, so the two merge into one candidate axle.
/// Both trucks are still read. (On the FE simulator this case fails, for the transverse
/// transfer this beam generator has not: `identify/NOTES.md`, session 11.)
#[test]
fn side_by_side_axles_closer_than_the_merge_tolerance() {
    let three = Truck { loads: vec![35.6, 142.3, 142.3], spacings: vec![4.4, 4.3] };
    for v in [10.0, 20.0, 30.0] {
        let p = [
            Passage::steady(Truck::two_axle(), 0, v, 0.5),
            Passage::steady(three.clone(), 1, v, 0.5),
        ];
        let out = run(&p, Dynamics::none());
        assert_eq!(out.len(), 2, "v {v}: {out:#?}");
        check_vehicle(&out, 1, &p[0].truck, v, 0.02);
        check_vehicle(&out, 2, &p[1].truck, v, 0.02);
    }
}
