//! Moses' algorithm on synthetic windows built from the influence lines.
#![allow(clippy::unwrap_used)]

mod common;

use bwim_site::{Direction, SignalMode, Unknowns};
use bwim_weigh::{SignalsUsed, VehicleAxles, WeighError, WeighFlag, Weigher, Window};
use common::{FS, WEIGHTS, lines, rel, site, truck, window};
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const N: usize = 2048; // 4 s at 512 Hz

#[test]
fn noise_free_single_truck_is_recovered_exactly() {
    let s = site();
    let ils = lines(&s, true);
    let v = truck(1, 0.5, 20.0);
    let data = window(&s, &ils, &[(v.clone(), WEIGHTS.to_vec())], N);
    let w = Weigher::new(&s, &ils).unwrap();
    let r = &w.weigh(&Window::new(&data, 10, FS).unwrap(), &[v], None).unwrap()[0];
    assert_eq!(r.signals, SignalsUsed::Sum);
    for (a, b) in r.axle_weights_kn.iter().zip(WEIGHTS) {
        assert!(rel(*a, b) < 1e-9, "{a} vs {b}");
    }
    assert!(rel(r.gvw_kn, WEIGHTS.iter().sum()) < 1e-9);
    assert!(rel(r.group_weights_kn[1], 165.0) < 1e-9);
    assert_eq!(r.group_weights_kn.len(), 3);
    assert!(r.residual_rms_microstrain < 1e-9);
    assert!(
        r.flags
            .iter()
            .all(|f| !matches!(f, WeighFlag::AtBound { .. } | WeighFlag::PartialCrossing { .. })),
        "{:?}",
        r.flags
    );
}

#[test]
fn negative_direction_and_acceleration() {
    let mut s = site();
    s.lanes[1].direction = Direction::Negative;
    let ils = lines(&s, true);
    let mut v = truck(2, 0.3, 15.0);
    v.accel_mps2 = 1.5;
    let data = window(&s, &ils, &[(v.clone(), WEIGHTS.to_vec())], N);
    let w = Weigher::new(&s, &ils).unwrap();
    let r = &w.weigh(&Window::new(&data, 10, FS).unwrap(), &[v], None).unwrap()[0];
    for (a, b) in r.axle_weights_kn.iter().zip(WEIGHTS) {
        assert!(rel(*a, b) < 1e-9, "{a} vs {b}");
    }
}

fn add_noise(data: &mut [f64], sd: f64, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = Normal::new(0.0, sd).unwrap();
    data.iter_mut().for_each(|v| *v += n.sample(&mut rng));
}

#[test]
fn noisy_truck_is_within_tolerance_and_chi2_is_near_one() {
    let s = site();
    let ils = lines(&s, true);
    let v = truck(1, 0.5, 20.0);
    let mut data = window(&s, &ils, &[(v.clone(), WEIGHTS.to_vec())], N);
    add_noise(&mut data, 0.5, 7); // 0.5 µε per channel: 1 µε on the 4-channel sum
    let w = Weigher::new(&s, &ils).unwrap();
    let r = &w.weigh(&Window::new(&data, 10, FS).unwrap(), &[v], None).unwrap()[0];
    let gvw: f64 = WEIGHTS.iter().sum();
    println!(
        "noisy: {:?} gvw {} chi2 {:?} sigma {:?} cond {}",
        r.axle_weights_kn, r.gvw_kn, r.reduced_chi2, r.noise_std_microstrain, r.condition_number
    );
    assert!(rel(r.gvw_kn, gvw) < 0.01, "gvw {}", r.gvw_kn);
    for (a, b) in r.group_weights_kn.iter().zip([55.0, 165.0, 140.0]) {
        assert!(rel(*a, b) < 0.03, "group {a} vs {b}");
    }
    let sigma = r.noise_std_microstrain.unwrap();
    assert!((sigma - 1.0).abs() < 0.1, "sigma {sigma}");
    let chi2 = r.reduced_chi2.unwrap();
    assert!((0.85..1.15).contains(&chi2), "chi2 {chi2}");
    assert!(!r.flags.iter().any(|f| matches!(f, WeighFlag::HighResidual { .. })));
}

#[test]
fn tikhonov_pulls_towards_the_prior() {
    let s = site();
    let ils = lines(&s, true);
    let v = truck(1, 0.5, 20.0);
    let mut data = window(&s, &ils, &[(v.clone(), WEIGHTS.to_vec())], N);
    add_noise(&mut data, 0.5, 11);
    let win = Window::new(&data, 10, FS).unwrap();
    let prior = vec![vec![60.0, 75.0, 75.0, 75.0, 75.0]];
    let dist = |lambda: f64, prior: Option<&[Vec<f64>]>| {
        let mut s2 = s.clone();
        s2.weigh.tikhonov = lambda;
        let r =
            Weigher::new(&s2, &ils).unwrap().weigh(&win, std::slice::from_ref(&v), prior).unwrap();
        let w = r[0].axle_weights_kn.clone();
        let target = prior.map_or(vec![0.0; 5], |p| p[0].clone());
        (w.iter().zip(&target).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt(), r[0].gvw_kn)
    };
    let d: Vec<f64> =
        [0.0, 1e-3, 1e-2, 1e-1, 1e6].iter().map(|&l| dist(l, Some(&prior)).0).collect();
    println!("distance to prior vs λ: {d:?}");
    for k in 1..d.len() {
        assert!(d[k] < d[k - 1], "{d:?}");
    }
    assert!(d[4] < 1e-4);
    // Without a prior the penalty shrinks towards zero.
    let (_, g0) = dist(0.0, None);
    let (_, g1) = dist(1.0, None);
    assert!(g1 < 0.9 * g0, "{g1} vs {g0}");
}

#[test]
fn side_by_side_trucks_are_separated_by_the_channels() {
    let s = site();
    let ils = lines(&s, true);
    let a = truck(1, 0.5, 20.0);
    let mut b = truck(2, 0.505, 20.0);
    b.axle_offsets_m = vec![0.0, 3.4, 4.7, 10.6, 11.9];
    let wb = vec![48.0, 70.0, 66.0, 90.0, 88.0];
    let clean = window(&s, &ils, &[(a.clone(), WEIGHTS.to_vec()), (b.clone(), wb.clone())], N);
    let win = Window::new(&clean, 10, FS).unwrap();
    let r = Weigher::new(&s, &ils).unwrap().weigh(&win, &[a.clone(), b.clone()], None).unwrap();
    assert_eq!(r[0].signals, SignalsUsed::Channels);
    for (x, y) in r[0].axle_weights_kn.iter().zip(WEIGHTS) {
        assert!(rel(*x, y) < 1e-9, "{x} vs {y}");
    }
    for (x, y) in r[1].axle_weights_kn.iter().zip(&wb) {
        assert!(rel(*x, *y) < 1e-9, "{x} vs {y}");
    }
    // The sum alone can hardly tell the two trucks apart: far worse conditioned, and with
    // noise the gross weights go astray while the stacked channels keep them.
    let mut s_sum = s.clone();
    s_sum.weigh.signal_mode = SignalMode::Sum;
    let rs =
        Weigher::new(&s_sum, &ils).unwrap().weigh(&win, &[a.clone(), b.clone()], None).unwrap();
    println!("condition number: channels {} sum {}", r[0].condition_number, rs[0].condition_number);
    assert_eq!(rs[0].signals, SignalsUsed::Sum);
    assert!(rs[0].condition_number > 10.0 * r[0].condition_number);
    let mut noisy = clean.clone();
    add_noise(&mut noisy, 0.5, 3);
    let win = Window::new(&noisy, 10, FS).unwrap();
    let gvw = [WEIGHTS.iter().sum::<f64>(), wb.iter().sum::<f64>()];
    let err = |res: &[bwim_weigh::WeighResult]| {
        res.iter().zip(gvw).map(|(r, g)| rel(r.gvw_kn, g)).fold(0.0, f64::max)
    };
    let ec =
        err(&Weigher::new(&s, &ils).unwrap().weigh(&win, &[a.clone(), b.clone()], None).unwrap());
    let es = err(&Weigher::new(&s_sum, &ils).unwrap().weigh(&win, &[a, b], None).unwrap());
    println!("max relative GVW error with noise: channels {ec} sum {es}");
    assert!(ec < 0.01 && es > 3.0 * ec, "{ec} {es}");
}

/// Per-channel lines of `lane` for a load at `y` m from the left kerb: the lanes' shares
/// interpolated linearly in y between the lane centres (2.2 and 6.3 m), so that the lines of
/// any y are the linear interpolation of any two stations around it.
fn lines_at_y(
    s: &bwim_site::Site,
    lane: u32,
    y: f64,
    station: bool,
) -> Vec<bwim_site::InfluenceLine> {
    let f = (y - 2.2) / (6.3 - 2.2);
    let sum = bwim_weigh::theoretical_influence_line(s, lane).unwrap();
    (1..=4)
        .map(|g| {
            let mut il = sum.clone();
            il.channel = Some(format!("G{g}_x10"));
            let share = (1.0 - f) * common::share(1, g) + f * common::share(2, g);
            il.microstrain_per_kn.iter_mut().for_each(|v| *v *= share);
            il.lateral_y_m = station.then_some(y);
            il
        })
        .collect()
}

#[test]
fn a_vehicle_between_the_lanes_is_weighed_with_the_lines_of_where_it_drives() {
    let s = site();
    // A truck of lane 1 on the roadway's centre (4.05 m, between the stations 3.7 and 4.2 m)
    // beside one on lane 2's centre: the window is made with the lines of where each drives.
    let y = 4.05;
    let mut a = truck(1, 0.5, 20.0);
    a.lateral_y_m = Some(y);
    a.straddling = true;
    let mut b = truck(2, 0.9, 20.0);
    b.axle_offsets_m = vec![0.0, 3.4, 4.7, 10.6, 11.9];
    let wb = vec![48.0, 70.0, 66.0, 90.0, 88.0];
    let mut truth = lines_at_y(&s, 1, y, false);
    truth.extend(lines(&s, true).into_iter().filter(|l| l.lane == 2));
    let data = window(&s, &truth, &[(a.clone(), WEIGHTS.to_vec()), (b.clone(), wb.clone())], N);
    let win = Window::new(&data, 10, FS).unwrap();
    // The weigher's lines: the centre lines of both lanes and lane 1's stations.
    let mut ils = lines(&s, true);
    for st in [2.2, 2.7, 3.2, 3.7, 4.2, 4.7] {
        ils.extend(lines_at_y(&s, 1, st, true));
    }
    let weigh = |site: &bwim_site::Site, a: &VehicleAxles| {
        Weigher::new(site, &ils).unwrap().weigh(&win, &[a.clone(), b.clone()], None).unwrap()
    };
    let r = weigh(&s, &a);
    assert_eq!(r[0].signals, SignalsUsed::Channels);
    for (x, w) in r[0].axle_weights_kn.iter().zip(WEIGHTS) {
        assert!(rel(*x, w) < 1e-9, "{x} vs {w}");
    }
    for (x, w) in r[1].axle_weights_kn.iter().zip(&wb) {
        assert!(rel(*x, *w) < 1e-9, "{x} vs {w}");
    }
    assert!(r[0].residual_rms_microstrain < 1e-9, "{}", r[0].residual_rms_microstrain);
    // With the lane's centre lines (the setting off, no position, or a position beyond the
    // stations) the fit misses the load on the far girders and the other truck takes part.
    let gvw = |r: &[bwim_weigh::WeighResult]| {
        (rel(r[0].gvw_kn, WEIGHTS.iter().sum()), rel(r[1].gvw_kn, wb.iter().sum()))
    };
    let mut off = s.clone();
    off.weigh.lateral_stations = bwim_site::LateralStations::Off;
    let centre = weigh(&off, &a);
    println!("relative GVW errors with the centre lines: {:?}", gvw(&centre));
    assert!(gvw(&centre).0 > 0.01 || gvw(&centre).1 > 0.01, "{:?}", gvw(&centre));
    assert!(centre[0].residual_rms_microstrain > 0.1, "{}", centre[0].residual_rms_microstrain);
    for y in [None, Some(1.0), Some(5.0)] {
        let r = weigh(&s, &VehicleAxles { lateral_y_m: y, ..a.clone() });
        assert_eq!(r[0].axle_weights_kn, centre[0].axle_weights_kn, "{y:?}");
    }
    // `straddling` (the default) models only the vehicles identification found between two
    // lanes; `all` every vehicle with a position.
    let on_lane = VehicleAxles { straddling: false, ..a.clone() };
    assert_eq!(weigh(&s, &on_lane)[0].axle_weights_kn, centre[0].axle_weights_kn);
    let mut all = s.clone();
    all.weigh.lateral_stations = bwim_site::LateralStations::All;
    assert_eq!(weigh(&all, &on_lane)[0].axle_weights_kn, r[0].axle_weights_kn);
    // A station given twice is refused, naming the line.
    let mut twice = ils.clone();
    twice.push(ils.last().unwrap().clone());
    let e = Weigher::new(&s, &twice).unwrap_err().to_string();
    assert!(e.contains("y = 4.7 m"), "{e}");
}

#[test]
fn without_per_channel_lines_two_lanes_fall_back_to_the_sum() {
    let s = site();
    let ils = lines(&s, false);
    let a = truck(1, 0.5, 20.0);
    let b = truck(2, 2.0, 18.0);
    let both = lines(&s, true);
    let data =
        window(&s, &both, &[(a.clone(), WEIGHTS.to_vec()), (b.clone(), WEIGHTS.to_vec())], N);
    let r = Weigher::new(&s, &ils)
        .unwrap()
        .weigh(&Window::new(&data, 10, FS).unwrap(), &[a, b], None)
        .unwrap();
    assert_eq!(r[0].signals, SignalsUsed::Sum);
    for res in &r {
        assert!(rel(res.gvw_kn, WEIGHTS.iter().sum()) < 1e-9, "{}", res.gvw_kn);
    }
}

#[test]
fn group_unknowns_share_equally() {
    let mut s = site();
    s.weigh.unknowns = Unknowns::Groups;
    let ils = lines(&s, true);
    let v = truck(1, 0.5, 20.0);
    let w = [55.0, 80.0, 80.0, 70.0, 70.0];
    let data = window(&s, &ils, &[(v.clone(), w.to_vec())], N);
    let r = &Weigher::new(&s, &ils)
        .unwrap()
        .weigh(&Window::new(&data, 10, FS).unwrap(), &[v], None)
        .unwrap()[0];
    for (a, b) in r.axle_weights_kn.iter().zip(w) {
        assert!(rel(*a, b) < 1e-9, "{a} vs {b}");
    }
}

#[test]
fn doubtful_solutions_are_flagged() {
    let s = site();
    let ils = lines(&s, true);
    // A "negative" axle: the least squares wants it below zero.
    let v = truck(1, 0.5, 20.0);
    let w = [55.0, 85.0, -20.0, 72.0, 68.0];
    let data = window(&s, &ils, &[(v.clone(), w.to_vec())], N);
    let win = Window::new(&data, 10, FS).unwrap();
    let weigher = Weigher::new(&s, &ils).unwrap();
    let r = &weigher.weigh(&win, &[v], None).unwrap()[0];
    assert_eq!(r.axle_weights_kn[2], 0.0);
    assert!(r.flags.contains(&WeighFlag::AtBound { axle: 2 }), "{:?}", r.flags);
    // A truck still on the bridge when the window ends, and one that never arrives.
    let late = truck(1, 3.5, 20.0);
    let never = truck(2, 10.0, 20.0);
    let data = window(&s, &ils, &[(late.clone(), WEIGHTS.to_vec())], N);
    let win = Window::new(&data, 10, FS).unwrap();
    let r = weigher.weigh(&win, &[late, never], None).unwrap();
    assert!(
        r[0].flags.iter().any(|f| matches!(f, WeighFlag::PartialCrossing { axle: 4, .. })),
        "{:?}",
        r[0].flags
    );
    assert!(r[1].flags.contains(&WeighFlag::NotObserved { axle: 0 }), "{:?}", r[1].flags);
    assert_eq!(r[1].gvw_kn, 0.0);
    // A tandem of two axles 1 cm apart: ill-conditioned.
    let mut v = truck(1, 0.5, 20.0);
    v.axle_offsets_m = vec![0.0, 4.0, 4.01];
    v.groups = vec![];
    let data = window(&s, &ils, &[(v.clone(), vec![50.0, 80.0, 80.0])], N);
    let r = &weigher.weigh(&Window::new(&data, 10, FS).unwrap(), &[v], None).unwrap()[0];
    assert!(r.flags.iter().any(|f| matches!(f, WeighFlag::IllConditioned { .. })), "{:?}", r.flags);
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let s = site();
    let ils = lines(&s, false);
    let w = Weigher::new(&s, &ils).unwrap();
    let data = vec![0.0; 10 * 100];
    let win = Window::new(&data, 10, FS).unwrap();
    assert!(matches!(w.weigh(&win, &[], None), Err(WeighError::Input { .. })));
    assert!(Window::new(&[], 10, FS).is_err());
    assert!(Window::new(&data[..999], 10, FS).is_err());
    assert!(Window::new(&data, 10, 0.0).is_err());
    let small = vec![0.0; 9 * 100];
    assert!(w.weigh(&Window::new(&small, 9, FS).unwrap(), &[truck(1, 0.0, 20.0)], None).is_err());
    assert!(
        w.weigh(&Window::new(&data, 10, 500.0).unwrap(), &[truck(1, 0.0, 20.0)], None).is_err()
    );
    assert!(w.weigh(&win, &[truck(7, 0.0, 20.0)], None).is_err());
    let bad = VehicleAxles { axle_offsets_m: vec![], ..truck(1, 0.0, 20.0) };
    assert!(w.weigh(&win, &[bad], None).is_err());
    assert!(w.weigh(&win, &[truck(1, 0.0, 20.0)], Some(&[vec![1.0]])).is_err());
    // Channels mode without per-channel lines: the missing line is named.
    let mut s2 = s.clone();
    s2.weigh.signal_mode = SignalMode::Channels;
    let e = Weigher::new(&s2, &ils).unwrap().weigh(&win, &[truck(1, 0.0, 20.0)], None);
    assert!(matches!(e, Err(WeighError::MissingInfluenceLine { lane: 1, .. })), "{e:?}");
    let e = Weigher::new(&s, &[]).unwrap().weigh(&win, &[truck(1, 0.0, 20.0)], None);
    assert!(matches!(e, Err(WeighError::MissingInfluenceLine { .. })), "{e:?}");
    // An influence line of an unknown lane or channel.
    let mut il = ils[0].clone();
    il.lane = 9;
    assert!(Weigher::new(&s, &[il]).is_err());
    let mut il = ils[0].clone();
    il.channel = Some("nope".into());
    assert!(Weigher::new(&s, &[il]).is_err());
    assert!(Weigher::new(&s, &[ils[0].clone(), ils[0].clone()]).is_err());
}

/// A long window of several vehicles (rows far beyond one block of the solve's block-wise QR)
/// weighs as the dense least squares of the whole window, built and solved here apart: the
/// weights, the residual and the condition number.
#[test]
fn a_long_window_of_many_vehicles_solves_as_the_dense_least_squares() {
    let s = site();
    let ils = lines(&s, true);
    let n = 12_000; // 23.4 s: 4 weighing channels × 12,000 rows, several blocks each
    let mut trucks = Vec::new();
    for (k, (lane, t0)) in [(1, 0.5), (2, 4.0), (1, 9.0), (2, 14.5)].into_iter().enumerate() {
        let w: Vec<f64> = WEIGHTS.iter().map(|x| x * (1.0 + 0.1 * k as f64)).collect();
        trucks.push((truck(lane, t0, 18.0), w));
    }
    let mut data = window(&s, &ils, &trucks, n);
    add_noise(&mut data, 0.5, 11);
    let vehicles: Vec<VehicleAxles> = trucks.iter().map(|(v, _)| v.clone()).collect();
    let r = Weigher::new(&s, &ils)
        .unwrap()
        .weigh(&Window::new(&data, 10, FS).unwrap(), &vehicles, None)
        .unwrap();
    assert_eq!(r[0].signals, SignalsUsed::Channels);

    // The dense reference: one column per axle, the window of that axle alone at 1 kN, on
    // the four weighing channels.
    let weigh_ch: Vec<usize> = ["G1_x10", "G2_x10", "G3_x10", "G4_x10"]
        .iter()
        .map(|c| s.channel_index(c).unwrap())
        .collect();
    let rows = weigh_ch.len() * n;
    let stack = |win: &[f64]| -> Vec<f64> {
        weigh_ch.iter().flat_map(|&c| win[c * n..(c + 1) * n].iter().copied()).collect()
    };
    let mut cols = Vec::new();
    for (v, w) in &trucks {
        for i in 0..w.len() {
            let mut unit = vec![0.0; w.len()];
            unit[i] = 1.0;
            cols.extend(stack(&window(&s, &ils, &[(v.clone(), unit)], n)));
        }
    }
    let p = cols.len() / rows;
    let a = nalgebra::DMatrix::from_column_slice(rows, p, &cols);
    let b = nalgebra::DVector::from_vec(stack(&data));
    let svd = a.clone().svd(true, true);
    let x = svd.solve(&b, 1e-12).unwrap();
    let resid = (&b - &a * &x).norm_squared();
    let got: Vec<f64> = r.iter().flat_map(|v| v.axle_weights_kn.iter().copied()).collect();
    assert_eq!(got.len(), p);
    for (g, e) in got.iter().zip(x.iter()) {
        assert!(rel(*g, *e) < 1e-9, "{g} vs the dense solution {e}");
    }
    let rms = (resid / rows as f64).sqrt();
    assert!(
        rel(r[0].residual_rms_microstrain, rms) < 1e-9,
        "{} vs {rms}",
        r[0].residual_rms_microstrain
    );
    let sv = &svd.singular_values;
    let cond = sv.max() / sv.min();
    assert!(rel(r[0].condition_number, cond) < 1e-6, "{} vs {cond}", r[0].condition_number);
    // And it is the truth's neighbourhood (0.5 µε of noise on 23 s of four channels).
    for (v, (_, w)) in r.iter().zip(&trucks) {
        assert!(rel(v.gvw_kn, w.iter().sum()) < 0.01, "gvw {}", v.gvw_kn);
    }
}

#[test]
fn a_site_without_lines_weighs_with_the_theoretical_line_and_says_so() {
    // The signals from per-channel lines whose sum is the theoretical line: the site itself
    // names no line, so `from_site` must take the theoretical one for both lanes.
    let s = site();
    assert!(s.weigh.influence_lines.is_empty() && s.weigh.theoretical_fallback);
    let ils = lines(&s, true);
    let v = truck(2, 0.5, 20.0);
    let data = window(&s, &ils, &[(v.clone(), WEIGHTS.to_vec())], N);
    let w = Weigher::from_site(&s).unwrap();
    let lanes: Vec<(u32, bool)> =
        w.fallbacks().iter().map(|f| (f.lane, f.outcome.is_ok())).collect();
    assert_eq!(lanes, [(1, true), (2, true)]);
    let r =
        &w.weigh(&Window::new(&data, 10, FS).unwrap(), std::slice::from_ref(&v), None).unwrap()[0];
    for (a, b) in r.axle_weights_kn.iter().zip(WEIGHTS) {
        assert!(rel(*a, b) < 1e-9, "{a} vs {b}");
    }

    // A lane the site describes is not replaced; without a section there is no theory, and
    // the lane's vehicles fail naming the missing line.
    let mut one = s.clone();
    one.weigh.influence_lines = ils.iter().filter(|l| l.lane == 1).cloned().collect();
    one.bridge.section = None;
    let w = Weigher::from_site(&one).unwrap();
    assert_eq!(w.fallbacks().len(), 1);
    assert_eq!(w.fallbacks()[0].lane, 2);
    let why = w.fallbacks()[0].outcome.clone().unwrap_err();
    assert!(why.contains("section"), "{why}");
    let e =
        w.weigh(&Window::new(&data, 10, FS).unwrap(), std::slice::from_ref(&v), None).unwrap_err();
    assert!(matches!(e, WeighError::MissingInfluenceLine { lane: 2, .. }), "{e}");

    // Off: no fallback at all.
    let mut off = s.clone();
    off.weigh.theoretical_fallback = false;
    let w = Weigher::from_site(&off).unwrap();
    assert!(w.fallbacks().is_empty());
    assert!(w.weigh(&Window::new(&data, 10, FS).unwrap(), &[v], None).is_err());
}
