//! Noise-free static signals: speed and spacings exact; a group's axles resolved (or, with
//! `identify.report_group_axles` off, the group at its Eq. 17 position).
//!
//! Two fits are checked. With `identify.fit_blocks_per_base = 0` the model is sampled where the
//! data is and a static signal is fitted exactly (1e-6). With the default block means, the
//! model's block mean is the integral mean of the piecewise-linear model while the data's is the
//! mean of its samples: the two differ by the sampling error of the mean, O((dt/base)^2) of the
//! curvature, and speed and spacing may move by up to 1e-4.
#![allow(clippy::unwrap_used)]

mod common;

use bwim_identify::{Identifier, Window};
use common::*;

const XS: [f64; 4] = [8.0, 10.0, 12.0, 14.0];

/// Exactness of a fit on every sample, and of the default block-mean fit.
const EVERY_SAMPLE: f64 = 1e-6;
const BLOCK_MEAN: f64 = 1e-4;

fn run_with(
    beam: Beam,
    xs: &[f64],
    truck: Truck,
    v: f64,
    blocks: Option<f64>,
) -> Vec<bwim_identify::VehicleAxles> {
    let mut site = site(beam, xs);
    if let Some(b) = blocks {
        site.identify.fit_blocks_per_base = b;
    }
    run_site(&site, beam, truck, v)
}

fn run_site(
    site: &bwim_site::Site,
    beam: Beam,
    truck: Truck,
    v: f64,
) -> Vec<bwim_identify::VehicleAxles> {
    let p = vec![Passage::steady(truck, 0, v, 0.4)];
    let d = duration(beam, &p);
    let data = generate(beam, site, &p, Dynamics::none(), d);
    let id = Identifier::new(site).expect("identifier");
    id.identify(&Window::raw(site.sample_rate_hz, &data)).expect("identify")
}

fn check(beam: Beam, xs: &[f64], truck: Truck, v: f64) {
    check_with(beam, xs, truck.clone(), v, Some(0.0), EVERY_SAMPLE, EVERY_SAMPLE);
    check_with(beam, xs, truck, v, None, BLOCK_MEAN, BLOCK_MEAN);
}

fn check_with(
    beam: Beam,
    xs: &[f64],
    truck: Truck,
    v: f64,
    blocks: Option<f64>,
    tol_v: f64,
    tol_s: f64,
) {
    let res = xs.windows(2).map(|w| w[1] - w[0]).fold(f64::MAX, f64::min);
    let exp = expected_spacings(&truck, res);
    let out = run_with(beam, xs, truck.clone(), v, blocks);
    assert_eq!(out.len(), 1, "one vehicle expected: {out:#?}");
    let r = &out[0];
    assert_eq!(r.lane, 1);
    assert_eq!(r.axle_count, exp.len() + 1, "{r:#?}");
    assert!((r.speed_mps - v).abs() / v < tol_v, "speed {} vs {v}", r.speed_mps);
    for (a, b) in r.spacings_m.iter().zip(&exp) {
        assert!((a - b).abs() / b < tol_s, "spacing {a} vs {b}");
    }
    let t0 = 0.4;
    assert!((r.t0_s - t0).abs() < 1e-3 + tol_v * 2.0, "t0 {} vs {t0}", r.t0_s);
}

#[test]
fn two_axle_exact() {
    for v in [10.0, 20.0, 30.0] {
        check(Beam::Simple(20.0), &XS, Truck::two_axle(), v);
    }
}

#[test]
fn three_axle_exact() {
    for v in [10.0, 20.0, 30.0] {
        check(Beam::Simple(20.0), &XS, Truck::three_axle(), v);
    }
}

/// The 5-axle truck's tridem (1.1 m spacings, under the 2 m VSSB resolution) is read axle by
/// axle by the sub-axle fit, flagged as one group; at its Eq. 17 position it stands where the
/// paper's grouped reading puts it (spacing 6.165 m).
#[test]
fn five_axle_reads_five_axles_with_the_tridem_as_one_group() {
    for v in [10.0, 20.0, 30.0] {
        // Inside the tridem the block means' sampling error weighs more (sub-axles 1.1 m
        // apart): measured ≤ 6.4e-4 relative at 30 m/s, so 1e-3 there.
        for (blocks, tol, tol_group) in
            [(Some(0.0), EVERY_SAMPLE, EVERY_SAMPLE), (None, BLOCK_MEAN, 1e-3)]
        {
            let out = run_with(Beam::Simple(20.0), &XS, Truck::five_axle(), v, blocks);
            assert_eq!(out.len(), 1);
            let r = &out[0];
            assert_eq!(r.axle_count, 5, "{r:#?}");
            assert_eq!(r.groups, vec![vec![0], vec![1], vec![2, 3, 4]]);
            assert_eq!(r.is_group, vec![false, false, true, true, true]);
            assert!((r.speed_mps - v).abs() / v < tol, "speed {}", r.speed_mps);
            assert!((r.spacings_m[0] - 3.0).abs() / 3.0 < tol, "{:?}", r.spacings_m);
            for (k, exp) in [(1, 5.065), (2, 1.1), (3, 1.1)] {
                assert!((r.spacings_m[k] - exp).abs() / exp < tol_group, "{:?}", r.spacings_m);
            }
            let eq = r.group_equivalent_spacings_m();
            assert!((eq[1] - 6.165).abs() / 6.165 < tol, "{eq:?}");
        }
    }
}

/// With `report_group_axles` off the tridem is one position at its Eq. 17 place.
#[test]
fn five_axle_reads_three_positions_without_group_axles() {
    let mut site = site(Beam::Simple(20.0), &XS);
    site.identify.report_group_axles = false;
    let out = run_site(&site, Beam::Simple(20.0), Truck::five_axle(), 20.0);
    assert_eq!(out.len(), 1);
    let r = &out[0];
    assert_eq!(r.axle_count, 3, "{r:#?}");
    assert_eq!(r.is_group, vec![false, false, true]);
    assert!((r.spacings_m[1] - 6.165).abs() / 6.165 < BLOCK_MEAN, "{:?}", r.spacings_m);
}

#[test]
fn continuous_and_unequal_spacing_exact() {
    check(Beam::TwoSpan(15.0), &[5.0, 6.5, 8.5, 10.0, 11.0], Truck::three_axle(), 20.0);
    check(Beam::FixedFixed(20.0), &XS, Truck::two_axle(), 15.0);
}

/// A truck braking or speeding up at constant acceleration (the acceleration fit): speed at the
/// entrance, acceleration and spacings (along the trajectory) exact on noise-free static
/// signals sampled where the model is; with the default block means within their sampling
/// error (the acceleration, a second-order effect of the passage times, within 5e-3 m/s²:
/// measured 1.4e-3 at 0.5 m/s²).
#[test]
fn accelerating_and_braking_trucks_read_entry_speed_acceleration_and_spacings() {
    let beam = Beam::Simple(20.0);
    for (truck, a) in
        [(Truck::two_axle(), 1.5), (Truck::three_axle(), -1.5), (Truck::three_axle(), 0.5)]
    {
        for (blocks, tol, tol_a) in [(Some(0.0), EVERY_SAMPLE, 1e-5), (None, BLOCK_MEAN, 5e-3)] {
            let mut site = site(beam, &XS);
            site.identify.fit_acceleration = true;
            if let Some(b) = blocks {
                site.identify.fit_blocks_per_base = b;
            }
            let v = 18.0;
            let p =
                vec![Passage { truck: truck.clone(), lane: 0, speed: v, t_enter: 0.4, accel: a }];
            let data = generate(beam, &site, &p, Dynamics::none(), duration(beam, &p));
            let id = Identifier::new(&site).expect("identifier");
            let out = id.identify(&Window::raw(site.sample_rate_hz, &data)).expect("identify");
            assert_eq!(out.len(), 1, "{out:#?}");
            let r = &out[0];
            assert_eq!(r.axle_count, truck.loads.len(), "{r:#?}");
            assert!((r.speed_mps - v).abs() / v < tol, "a {a}: speed {} vs {v}", r.speed_mps);
            assert!((r.accel_mps2 - a).abs() < tol_a, "accel {} vs {a}", r.accel_mps2);
            for (s, e) in r.spacings_m.iter().zip(&truck.spacings) {
                assert!((s - e).abs() / e < tol, "a {a}: spacings {:?}", r.spacings_m);
            }
            assert!((r.t0_s - 0.4).abs() < 1e-3, "t0 {}", r.t0_s);
        }
    }
}
