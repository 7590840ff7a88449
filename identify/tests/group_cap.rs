//! `identify.group_max_axles`: no group is built larger than the cap. A truck with a quad
//! group (four axles 1.3 m apart, noise-free, on the synthetic beam with its exact lines) is
//! read with its quad resolved when the cap allows four, and with no group of more than
//! three at the default.
#![allow(clippy::unwrap_used)]

mod common;

use bwim_identify::{Identifier, VehicleAxles, Window};
use common::*;

const XS: [f64; 4] = [8.0, 10.0, 12.0, 14.0];
const L: f64 = 20.0;

/// The lane-1 record of `truck` at `speed` with the cap `max`.
fn read(truck: &Truck, max: usize, speed: f64) -> VehicleAxles {
    let beam = Beam::Simple(L);
    let mut site = with_exact_lines(site(beam, &XS), L);
    site.identify.group_max_axles = max;
    let id = Identifier::new(&site).unwrap();
    let p = vec![Passage::steady(truck.clone(), 0, speed, 0.4)];
    let data = generate(beam, &site, &p, Dynamics::none(), duration(beam, &p));
    let out = id.identify(&Window::raw(site.sample_rate_hz, &data)).unwrap();
    out.into_iter().find(|r| r.lane == 1).expect("the truck is found in lane 1")
}

fn largest_group(r: &VehicleAxles) -> usize {
    r.groups.iter().map(Vec::len).max().unwrap_or(0)
}

/// At 18 m/s the quad is read exactly with a cap of four (measured: spacings 1.3000–1.3001 m);
/// at the default of three no group holds more than three axles (it read a 1.67 m pair and a
/// position 2.0 m behind it), while the 5-axle truck's tridem is still resolved.
#[test]
fn no_group_is_built_beyond_the_cap() {
    let quad = Truck {
        loads: vec![50.0, 110.0, 70.0, 70.0, 70.0, 70.0],
        spacings: vec![3.2, 5.0, 1.3, 1.3, 1.3],
    };
    let four = read(&quad, 4, 18.0);
    assert_eq!(four.groups.last(), Some(&vec![2, 3, 4, 5]), "cap 4: {:?}", four.groups);
    for s in &four.spacings_m[2..] {
        assert!((s - 1.3).abs() < 0.01, "cap 4: spacings {:?}", four.spacings_m);
    }
    let three = read(&quad, 3, 18.0);
    assert!(largest_group(&three) <= 3, "cap 3: {:?}", three.groups);
    let tridem = read(&Truck::five_axle(), 3, 18.0);
    assert_eq!(tridem.groups.last(), Some(&vec![2, 3, 4]), "5-axle truck: {:?}", tridem.groups);
}
