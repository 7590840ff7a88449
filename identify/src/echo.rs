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

    const TEST: EchoTest = EchoTest { min_vehicle_axles: 2, cross_lane_ratio: 0.7, near_m: 2.0 };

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

    #[test]
    fn one_lane_alone_has_no_echo() {
        let out = sort_out(vec![truck(), record(1, 20.0, &[5.0], &[1.0])], &TEST, |_| 10.0);
        assert_eq!(out.len(), 2);
    }
}
