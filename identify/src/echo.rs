//! Another lane's vehicle's echoes: records of one lane that are, or may be, the strain a
//! vehicle of another lane puts on this lane's girder.
//!
//! A load in lane A bends every girder, so lane B's chain sees A's axles too, weaker (the
//! transverse distribution). The lane decision ([`crate::identifier`]) gives an axle to every
//! lane whose unmixed load is a large enough share of it; when it errs, lane B gets a record of
//! A's axles. Such a record is recognised by time and amplitude: position `p` of record `r`
//! **is echoed** by record `o` of another lane when some position `q` of `o` passes the same
//! station with it,
//!
//! |τ_r(p) − (τ_o(q) + (s_r − s_o)/v_o)| · v_o ≤ `near_m`,
//!
//! and reads weaker on `r`'s chain than `q` does on `o`'s chain,
//!
//! A_r(p) < `cross_lane_ratio` · A_o(q),
//!
//! where τ is a position's passage at its chain's reference station s (the mean of its VSSB
//! passage times; s), v_o the speed of `o` (m/s), A the fitted load amplitudes (the same
//! arbitrary units on every chain: the chains are read through the same influence-line
//! model). Only records `o` of at least `min_vehicle_axles` positions echo others. A record
//! every position of which is echoed is an echo suspect, [`Quality::echo_of_lane`] set to
//! the first echoing record's lane:
//! - of fewer than `min_vehicle_axles` positions (no road vehicle) it is dropped;
//! - else it is kept and marked: a light vehicle beside a heavy one, axle beside axle, meets
//!   the same test, and dropping it would lose a vehicle without a word.
//!
//! **One vehicle read on two chains** ([`join_straddling`]): a vehicle between two lanes
//! loads both girders nearly alike, and under noise the lane decision can give some of its
//! axles to one lane and some to the other, two records that weigh together as half a
//! vehicle each. Two records of different lanes are joined when both are straddling (their
//! `cross_lane_ratio` at least the setting's: each chain sees the vehicle almost as strongly
//! as its own), their speeds differ by at most `join_speed_ratio` of the faster, and their
//! positions overlap along the road or lie at most `join_max_gap_m` apart (at one station;
//! the identification's longest axle spacing, which makes axles of one lane one vehicle). The
//! record of the larger summed amplitude keeps its lane, speed and trajectory and gains the
//! other's positions that pass farther than `near_m` from any of its own. Two vehicles side
//! by side are each clearly in their lane (not straddling); two straddling vehicles closer
//! than an axle spacing one behind the other would be one record in a lane too (the class
//! split, downstream, may cut them apart).
//!
//! [`Quality::echo_of_lane`]: crate::vehicle::Quality::echo_of_lane

use crate::vehicle::VehicleAxles;

/// The thresholds of the echo test (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EchoTest {
    /// Records of fewer positions are dropped when echoed, and echo no other.
    pub min_vehicle_axles: usize,
    /// An echoed position reads below this fraction of the echoing one.
    pub cross_lane_ratio: f64,
    /// Two positions pass together when this close (m, at the echoing vehicle's speed).
    pub near_m: f64,
    /// Largest relative speed difference of two straddling records joined as one vehicle
    /// ([`join_straddling`]; `None`: never joined).
    pub join_speed_ratio: Option<f64>,
    /// Largest gap along the road (m) between two straddling records joined as one vehicle
    /// (the identification's longest axle spacing: axles closer are one vehicle in a lane).
    pub join_max_gap_m: f64,
}

/// Passage (s) of position `p` of `r` at its chain's reference station `s_ref` (m): the mean
/// of its finite VSSB passages, else from its entry time, offset and speed.
fn passage(r: &VehicleAxles, p: usize, s_ref: f64) -> f64 {
    let (sum, n) = r.passage_times_s[p]
        .iter()
        .filter(|t| t.is_finite())
        .fold((0.0, 0usize), |(s, n), t| (s + t, n + 1));
    if n == 0 { r.t0_s + (r.offsets_m[p] + s_ref) / r.speed_mps } else { sum / n as f64 }
}

/// Joins the pairs of `out` that are one straddling vehicle read on two chains (the module
/// docs), pair by pair, the strongest record first; `s_ref(lane)` is the reference station
/// (m) of the lane's chain.
pub fn join_straddling(
    mut out: Vec<VehicleAxles>,
    test: &EchoTest,
    s_ref: impl Fn(u32) -> f64,
) -> Vec<VehicleAxles> {
    let Some(ratio) = test.join_speed_ratio else { return out };
    let load = |r: &VehicleAxles| r.amplitudes.iter().sum::<f64>();
    loop {
        let tau: Vec<Vec<f64>> = out
            .iter()
            .map(|r| (0..r.amplitudes.len()).map(|p| passage(r, p, s_ref(r.lane))).collect())
            .collect();
        let straddles = |r: &VehicleAxles| r.quality.cross_lane_ratio >= test.cross_lane_ratio;
        let mut pair = None;
        'find: for i in 0..out.len() {
            for j in 0..out.len() {
                let (a, b) = (&out[i], &out[j]);
                if a.lane == b.lane || !straddles(a) || !straddles(b) || load(a) < load(b) {
                    continue;
                }
                if i > j && load(a) == load(b) {
                    continue;
                }
                let (va, vb) = (a.speed_mps, b.speed_mps);
                if (va - vb).abs() > ratio * va.max(vb) || tau[i].is_empty() || tau[j].is_empty() {
                    continue;
                }
                // b's passages at a's station.
                let shift = (s_ref(a.lane) - s_ref(b.lane)) / vb;
                let (a0, a1) = (tau[i][0], tau[i][tau[i].len() - 1]);
                let (b0, b1) = (tau[j][0] + shift, tau[j][tau[j].len() - 1] + shift);
                let gap = (b0 - a1).max(a0 - b1).max(0.0) * va.max(vb);
                if gap <= test.join_max_gap_m {
                    pair = Some((i, j, shift));
                    break 'find;
                }
            }
        }
        let Some((i, j, shift)) = pair else { return out };
        let v = out[i].speed_mps;
        let added: Vec<(f64, usize)> = tau[j]
            .iter()
            .map(|t| t + shift)
            .enumerate()
            .filter(|(_, t)| tau[i].iter().all(|o| (o - t).abs() * v > test.near_m))
            .map(|(q, t)| (t, q))
            .collect();
        let other = out.remove(j);
        let keep = if j < i { i - 1 } else { i };
        merge_positions(&mut out[keep], &tau[i], &other, &added);
    }
}

/// Adds positions `added` (their passage at `keep`'s station, the position index in `other`)
/// to `keep`, whose positions pass there at `own`: offsets, passage times (the pattern of
/// `keep`'s first position over its VSSBs), amplitudes and prominences, each added position
/// a group of its own; the first position stays the one at offset 0.
fn merge_positions(
    keep: &mut VehicleAxles,
    own: &[f64],
    other: &VehicleAxles,
    added: &[(f64, usize)],
) {
    if added.is_empty() {
        return;
    }
    let v = keep.speed_mps;
    let pattern: Vec<f64> = keep.passage_times_s[0].iter().map(|t| t - own[0]).collect();
    // (passage, offset-free record of the position): the old positions with their groups.
    struct Pos {
        tau: f64,
        times: Vec<f64>,
        amp: f64,
        prom: f64,
        group: Option<usize>,
        is_group: bool,
    }
    let group_of = |p: usize| keep.groups.iter().position(|g| g.contains(&p));
    let mut all: Vec<Pos> = (0..keep.amplitudes.len())
        .map(|p| Pos {
            tau: own[p],
            times: keep.passage_times_s[p].clone(),
            amp: keep.amplitudes[p],
            prom: keep.quality.prominence_sigma.get(p).copied().unwrap_or(0.0),
            group: group_of(p),
            is_group: keep.is_group.get(p).copied().unwrap_or(false),
        })
        .collect();
    for &(tau, q) in added {
        all.push(Pos {
            tau,
            times: pattern.iter().map(|d| tau + d).collect(),
            amp: other.amplitudes[q],
            prom: other.quality.prominence_sigma.get(q).copied().unwrap_or(0.0),
            group: None,
            is_group: false,
        });
    }
    all.sort_by(|a, b| a.tau.total_cmp(&b.tau));
    let first = all[0].tau;
    keep.t0_s += first - own[0];
    keep.offsets_m = all.iter().map(|p| (p.tau - first) * v).collect();
    keep.spacings_m = keep.offsets_m.windows(2).map(|w| w[1] - w[0]).collect();
    keep.passage_times_s = all.iter().map(|p| p.times.clone()).collect();
    keep.amplitudes = all.iter().map(|p| p.amp).collect();
    keep.quality.prominence_sigma = all.iter().map(|p| p.prom).collect();
    keep.is_group = all.iter().map(|p| p.is_group).collect();
    // Groups in order: consecutive old positions of one old group stay together.
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut last: Option<usize> = None;
    for (k, p) in all.iter().enumerate() {
        match (p.group, last, groups.last_mut()) {
            (Some(g), Some(l), Some(cur)) if g == l => cur.push(k),
            _ => groups.push(vec![k]),
        }
        last = p.group;
    }
    keep.groups = groups;
    keep.axle_count = all.len();
}

/// Marks every echo suspect of `out` and drops those of too few positions. `s_ref(lane)` is
/// the reference station (m) of the lane's chain.
pub fn sort_out(
    mut out: Vec<VehicleAxles>,
    test: &EchoTest,
    s_ref: impl Fn(u32) -> f64,
) -> Vec<VehicleAxles> {
    let few = |r: &VehicleAxles| r.axle_count < test.min_vehicle_axles;
    // Every position's passage at its own chain's reference, once.
    let tau: Vec<Vec<f64>> = out
        .iter()
        .map(|r| (0..r.amplitudes.len()).map(|p| passage(r, p, s_ref(r.lane))).collect())
        .collect();
    // The lane of the first record of another lane whose stronger position passes with
    // position p of record i.
    let echoed = |i: usize, p: usize| {
        let r = &out[i];
        out.iter().enumerate().filter(|(_, o)| o.lane != r.lane && !few(o)).find_map(|(j, o)| {
            let shift = (s_ref(r.lane) - s_ref(o.lane)) / o.speed_mps;
            tau[j]
                .iter()
                .zip(&o.amplitudes)
                .any(|(t_o, a_o)| {
                    (tau[i][p] - (t_o + shift)).abs() * o.speed_mps <= test.near_m
                        && r.amplitudes[p] < test.cross_lane_ratio * a_o
                })
                .then_some(o.lane)
        })
    };
    // A record is an echo of the first echoing lane when every position is echoed.
    let echo_of: Vec<Option<u32>> = (0..out.len())
        .map(|i| {
            let mut first = None;
            for p in 0..out[i].amplitudes.len() {
                let lane = echoed(i, p)?;
                first.get_or_insert(lane);
            }
            first
        })
        .collect();
    for (r, e) in out.iter_mut().zip(echo_of) {
        r.quality.echo_of_lane = e;
    }
    out.retain(|r| !(few(r) && r.quality.echo_of_lane.is_some()));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::Quality;
    use bwim_site::SpeedMethod;

    const TEST: EchoTest = EchoTest {
        min_vehicle_axles: 2,
        cross_lane_ratio: 0.7,
        near_m: 2.0,
        join_speed_ratio: Some(0.1),
        join_max_gap_m: 15.0,
    };

    /// A record of `lane` at `v` m/s whose positions pass the reference (station 10 m) at
    /// `times` (s) with `amplitudes`.
    fn record(lane: u32, v: f64, times: &[f64], amplitudes: &[f64]) -> VehicleAxles {
        let offsets: Vec<f64> = times.iter().map(|t| (t - times[0]) * v).collect();
        VehicleAxles {
            lane,
            speed_mps: v,
            accel_mps2: 0.0,
            t0_s: times[0] - 10.0 / v,
            axle_count: times.len(),
            passage_times_s: times.iter().map(|&t| vec![t - 0.1, t + 0.1]).collect(),
            spacings_m: offsets.windows(2).map(|p| p[1] - p[0]).collect(),
            offsets_m: offsets,
            groups: (0..times.len()).map(|i| vec![i]).collect(),
            is_group: vec![false; times.len()],
            amplitudes: amplitudes.to_vec(),
            method: SpeedMethod::ModelFit,
            quality: Quality::default(),
        }
    }

    fn truck() -> VehicleAxles {
        // Three axles 4.2 m and 1.3 m apart at 20 m/s.
        record(1, 20.0, &[1.0, 1.21, 1.275], &[30.0, 100.0, 100.0])
    }

    #[test]
    fn a_weak_copy_of_another_lanes_axles_is_marked_and_a_lone_one_dropped() {
        // Lane 2 reads the truck's first two axles at a wrong speed (40 m/s), 40 % as strong.
        let copy = record(2, 40.0, &[1.01, 1.205], &[12.0, 40.0]);
        let lone = record(2, 30.0, &[1.27], &[35.0]);
        let out = sort_out(vec![truck(), copy, lone], &TEST, |_| 10.0);
        assert_eq!(out.len(), 2, "the 1-axle copy is dropped: {out:#?}");
        assert_eq!(out[0].quality.echo_of_lane, None, "the truck is no echo");
        assert_eq!(out[1].quality.echo_of_lane, Some(1));
    }

    #[test]
    fn a_vehicle_with_an_axle_of_its_own_or_a_strong_one_is_no_echo() {
        // Its second axle passes 0.3 s (6 m) after any of the truck's.
        let own = record(2, 20.0, &[1.0, 1.575], &[12.0, 40.0]);
        // Axle beside axle, but its rear axle reads as strong as the truck's.
        let strong = record(2, 20.0, &[1.0, 1.21], &[12.0, 75.0]);
        // A lone axle of its own: kept (unclassified downstream), not an echo.
        let lone = record(2, 20.0, &[2.0], &[20.0]);
        let out = sort_out(vec![truck(), own, strong, lone], &TEST, |_| 10.0);
        assert_eq!(out.len(), 4);
        assert!(out.iter().all(|r| r.quality.echo_of_lane.is_none()), "{out:#?}");
    }

    #[test]
    fn chains_at_other_stations_are_compared_at_one_station() {
        // Lane 2's chain sits 4 m further on: the truck passes it 0.2 s later.
        let copy = record(2, 20.0, &[1.2, 1.41], &[12.0, 40.0]);
        let s_ref = |lane: u32| if lane == 2 { 14.0 } else { 10.0 };
        let out = sort_out(vec![truck(), copy.clone()], &TEST, s_ref);
        assert_eq!(out[1].quality.echo_of_lane, Some(1));
        let out = sort_out(vec![truck(), copy], &TEST, |_| 10.0);
        assert_eq!(out[1].quality.echo_of_lane, None, "0.2 s = 4 m apart at one station");
    }

    /// `r` seen by the other lane's chain at `ratio` of its own chain's amplitude.
    fn seen(mut r: VehicleAxles, ratio: f64) -> VehicleAxles {
        r.quality.cross_lane_ratio = ratio;
        r
    }

    #[test]
    fn a_straddling_truck_read_on_both_chains_is_one_record() {
        // A 3-axle truck (4.2 m, 4.2 m at 20 m/s) on the roadway's centre: lane 1 reads its
        // first and last axles, lane 2 (its chain 2 m further on: 0.1 s later) the middle
        // one and the last again.
        let a = seen(record(1, 20.0, &[1.0, 1.42], &[30.0, 100.0]), 0.9);
        let b = seen(record(2, 19.0, &[1.31, 1.52], &[90.0, 95.0]), 0.85);
        let s_ref = |lane: u32| if lane == 2 { 12.0 } else { 10.0 };
        let out = join_straddling(vec![a.clone(), b.clone()], &TEST, s_ref);
        assert_eq!(out.len(), 1, "{out:#?}");
        let j = &out[0];
        assert_eq!((j.lane, j.speed_mps, j.axle_count), (2, 19.0, 3), "the stronger record's");
        // Lane 1's first axle at lane 2's station, 2 m on at its own 20 m/s; the entry time
        // moves with the first position.
        let t_first = 1.0 + 2.0 / 20.0;
        assert!((j.t0_s - (b.t0_s + t_first - 1.31)).abs() < 1e-12, "{}", j.t0_s);
        let want = [0.0, (1.31 - t_first) * 19.0, (1.52 - t_first) * 19.0];
        for (o, w) in j.offsets_m.iter().zip(want) {
            assert!((o - w).abs() < 1e-9, "{:?} vs {want:?}", j.offsets_m);
        }
        assert_eq!(j.groups, vec![vec![0], vec![1], vec![2]]);
        assert_eq!(j.amplitudes, vec![30.0, 90.0, 95.0]);
        assert_eq!(j.passage_times_s[0], vec![t_first - 0.1, t_first + 0.1]);
        assert_eq!(j.spacings_m.len(), 2);
        // Not one vehicle: one of them clearly in its lane, speeds 30 % apart, 20 m apart
        // along the road, or the join off.
        let clear = seen(b.clone(), 0.3);
        assert_eq!(join_straddling(vec![a.clone(), clear], &TEST, s_ref).len(), 2);
        let fast = seen(record(2, 28.0, &[1.31, 1.52], &[90.0, 95.0]), 0.85);
        assert_eq!(join_straddling(vec![a.clone(), fast], &TEST, s_ref).len(), 2);
        let far = seen(record(2, 19.0, &[2.6, 2.8], &[90.0, 95.0]), 0.85);
        assert_eq!(join_straddling(vec![a.clone(), far], &TEST, s_ref).len(), 2);
        let off = EchoTest { join_speed_ratio: None, ..TEST };
        assert_eq!(join_straddling(vec![a, b], &off, s_ref).len(), 2);
    }

    #[test]
    fn one_lane_alone_has_no_echo() {
        let out = sort_out(vec![truck(), record(1, 20.0, &[5.0], &[1.0])], &TEST, |_| 10.0);
        assert_eq!(out.len(), 2);
    }
}
