//! The figures of "beyond the paper" (issue 6): axle groups resolved, trucks that change speed,
//! trucks following in one lane, lane and class.
//!
//! - Groups: every single-truck case whose truck has an axle group (axles closer than the
//!   truth's group threshold, 2.5 m: the 5-axle truck's 1.1 m tridem on the built-in trucks),
//!   on a road good or better at noise ≤ 5 %. A vehicle counts as found when its record has
//!   every axle (the group resolved); the spacing error (m) is |identified − true| of each
//!   pair of axles inside a group, over the records that have every axle.
//! - Speed that changes ([`Scenario::Accel`], every noise level): the record's speed against
//!   the true speed at the entrance (%), its acceleration against the true one (m/s²), and its
//!   spacings against the true group-equivalent spacings (%).
//! - Following trucks ([`Scenario::Following`], every noise level): a case counts when both
//!   trucks are found and weighed (a record each, matched by entry time, with a GVW above 0).
//! - Lane and class: those of the single-truck cases ([`Summary`]).
//!
//! p95 is the nearest-rank percentile of the absolute values; `None` when nothing was measured.

use bwim_sim::road::RoadClass;
use serde::Serialize;

use crate::eval::cases::Scenario;
use crate::eval::score::CaseResult;
use crate::eval::summary::{ErrSummary, Summary, share};

/// Highest noise of the group figures (%).
pub const GROUP_MAX_NOISE_PCT: f64 = 5.0;

/// Issue 6's figures.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct Beyond {
    /// Vehicles with an axle group scored for [`Beyond::group_axles_found_pct`].
    pub group_vehicles: usize,
    /// Of them, the % whose record has every axle.
    pub group_axles_found_pct: f64,
    /// p95 of |spacing error| (m) inside groups, over the records with every axle.
    pub group_spacing_abs_err_m_p95: Option<f64>,
    /// Accelerating or braking cases.
    pub accel_cases: usize,
    /// % of their trucks found.
    pub accel_found_pct: f64,
    /// p95 of |speed − true entry speed| / true entry speed (%).
    pub accel_speed_abs_err_pct_p95: Option<f64>,
    /// p95 of |acceleration − true| (m/s²).
    pub accel_abs_err_p95: Option<f64>,
    /// p95 of |spacing error| (%) of the accelerating trucks.
    pub accel_spacing_abs_err_pct_p95: Option<f64>,
    /// Following-truck cases.
    pub following_cases: usize,
    /// % of them with both trucks found and weighed.
    pub following_found_pct: f64,
    /// Lane right, single-truck cases (%).
    pub lane_ok_pct: f64,
    /// Class right, single-truck cases (%).
    pub class_ok_pct: f64,
}

fn p95(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| ErrSummary::of(v).p95_abs_pct)
}

impl Beyond {
    /// The figures of `cases`; lane and class from `single` (the single-truck summary).
    pub fn of(cases: &[CaseResult], single: &Summary) -> Self {
        let mut b = Beyond {
            lane_ok_pct: single.lane_ok_pct,
            class_ok_pct: single.class_ok_pct,
            ..Beyond::default()
        };
        let (mut found, mut spacing) = (0, Vec::new());
        let (mut accel_found, mut accel_n) = (0, 0);
        let (mut speed, mut accel, mut accel_spacing) = (Vec::new(), Vec::new(), Vec::new());
        let mut following_ok = 0;
        for c in cases {
            match c.scenario {
                Scenario::Single { road, .. }
                    if road != RoadClass::Average && c.noise_pct <= GROUP_MAX_NOISE_PCT =>
                {
                    for v in c.vehicles.iter().filter(|v| v.has_group()) {
                        b.group_vehicles += 1;
                        if v.every_axle_found() {
                            found += 1;
                            spacing.extend(&v.group_spacing_abs_err_m);
                        }
                    }
                }
                Scenario::Accel { .. } => {
                    b.accel_cases += 1;
                    for v in &c.vehicles {
                        accel_n += 1;
                        let (Some(s), Some(a)) = (v.speed_mps, v.accel_mps2) else { continue };
                        accel_found += 1;
                        speed.push((s - v.speed_true_mps) / v.speed_true_mps * 100.0);
                        accel.push(a - v.accel_true_mps2);
                        accel_spacing.extend(&v.spacing_err_pct);
                    }
                }
                Scenario::Following { .. } => {
                    b.following_cases += 1;
                    let weighed = |v: &crate::eval::score::VehicleScore| {
                        v.found && v.gvw_kn.is_some_and(|g| g > 0.0)
                    };
                    if c.vehicles.len() == 2 && c.vehicles.iter().all(weighed) {
                        following_ok += 1;
                    }
                }
                _ => {}
            }
        }
        b.group_axles_found_pct = share(found, b.group_vehicles);
        b.group_spacing_abs_err_m_p95 = p95(&spacing);
        b.accel_found_pct = share(accel_found, accel_n);
        b.accel_speed_abs_err_pct_p95 = p95(&speed);
        b.accel_abs_err_p95 = p95(&accel);
        b.accel_spacing_abs_err_pct_p95 = p95(&accel_spacing);
        b.following_found_pct = share(following_ok, b.following_cases);
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::cases::Loading;
    use crate::eval::matching::LaneGeometry;
    use crate::eval::score::score;
    use crate::record::VehicleRecord;
    use bwim_sim::truth::TruthVehicle;
    use bwim_sim::vehicle::TruckKind;

    /// A truck with a 1.1 m tridem (the 5-axle truck's layout).
    fn tridem_truck(id: u64, entry: f64, accel: f64) -> TruthVehicle {
        TruthVehicle {
            id,
            truck: "5-axle".into(),
            lane: 1,
            lateral_y_m: 2.2,
            speed_mps: 20.0,
            accel_mps2: accel,
            entry_time_s: entry,
            axle_offsets_m: vec![0.0, 3.0, 8.065, 9.165, 10.265],
            axle_loads_kn: vec![50.0, 80.0, 80.0, 80.0, 80.0],
            spacings_m: vec![3.0, 5.065, 1.1, 1.1],
            gvw_kn: 370.0,
            axle_groups: vec![vec![0], vec![1], vec![2, 3, 4]],
        }
    }

    /// A record of these spacings; axles closer than 2 m (the default site's VSSB resolution)
    /// are one group, flagged.
    fn record(entry: f64, speed: f64, spacings: &[f64], gvw: f64) -> VehicleRecord {
        let mut offsets = vec![0.0];
        let mut axle_groups = vec![0u32];
        for s in spacings {
            offsets.push(offsets.last().copied().unwrap_or(0.0) + s);
            let g = axle_groups.last().copied().unwrap_or(0);
            axle_groups.push(if *s < 2.0 { g } else { g + 1 });
        }
        let is_group = (0..offsets.len())
            .map(|i| axle_groups.iter().filter(|&&g| g == axle_groups[i]).count() > 1)
            .collect();
        VehicleRecord {
            event_id: 1,
            vehicle_index: 0,
            event_start_sample: 0,
            entry_time_s: entry,
            lane: 1,
            speed_mps: speed,
            accel_mps2: 0.0,
            axle_count: offsets.len(),
            is_group,
            axle_groups,
            axle_weights_kn: vec![gvw / offsets.len() as f64; offsets.len()],
            axle_offsets_m: offsets,
            spacings_m: spacings.to_vec(),
            class_code: 0,
            gvw_kn: gvw,
            residual_rms_microstrain: 0.1,
            reduced_chi2: None,
            condition_number: 1.0,
            cutoff_hz: 10.0,
            vssb_speed_rms_rel: 0.0,
            fit_residual_rel: 0.0,
            lateral_y_m: None,
            flags: Vec::new(),
            gap_end_s: None,
        }
    }

    fn case(scenario: Scenario, truth: &[TruthVehicle], records: &[VehicleRecord]) -> CaseResult {
        CaseResult::scored(
            scenario,
            0.0,
            score(truth, records, None, &LaneGeometry::centres(&[2.2, 6.3])),
            Vec::new(),
        )
    }

    #[test]
    fn groups_speed_changes_and_followers_are_scored_against_the_truth() {
        let single = |road| Scenario::Single {
            truck: TruckKind::FiveAxle,
            speed_mps: 20.0,
            road,
            loading: Loading::Lane1Centre,
            seed: 1,
        };
        let t = tridem_truck(1, 6.0, 0.0);
        let cases = vec![
            // Every axle, tridem spacings 1.12 and 1.07 m: found, errors 0.02 and 0.03 m.
            case(
                single(RoadClass::Smooth),
                std::slice::from_ref(&t),
                &[record(6.0, 20.0, &[3.0, 5.07, 1.12, 1.07], 370.0)],
            ),
            // The tridem as one position: not found.
            case(
                single(RoadClass::Good),
                std::slice::from_ref(&t),
                &[record(6.0, 20.0, &[3.0, 6.165], 370.0)],
            ),
            // The average road is not scored for groups.
            case(
                single(RoadClass::Average),
                std::slice::from_ref(&t),
                &[record(6.0, 20.0, &[3.0, 6.165], 370.0)],
            ),
            // Braking at 1 m/s², read at 19 m/s for 20 at entry, acceleration 0.
            case(
                Scenario::Accel {
                    truck: TruckKind::FiveAxle,
                    speed_mps: 20.0,
                    accel_mps2: -1.0,
                    road: RoadClass::Good,
                    seed: 1,
                },
                &[tridem_truck(1, 6.0, -1.0)],
                &[record(6.0, 19.0, &[3.0, 6.165], 370.0)],
            ),
        ];
        let following = |gap_m| Scenario::Following {
            lead: TruckKind::FiveAxle,
            follower: TruckKind::FiveAxle,
            gap_m,
            speed_mps: 20.0,
            road: RoadClass::Good,
            seed: 1,
        };
        let pair = [tridem_truck(1, 6.0, 0.0), tridem_truck(2, 7.0, 0.0)];
        let mut all = cases;
        // Both read; then the follower missed.
        all.push(case(
            following(10.0),
            &pair,
            &[record(6.0, 20.0, &[3.0, 6.165], 370.0), record(7.0, 20.0, &[3.0, 6.165], 360.0)],
        ));
        all.push(case(following(5.0), &pair, &[record(6.0, 20.0, &[3.0, 6.165], 730.0)]));
        let b = Beyond::of(
            &all,
            &Summary::of(all.iter().filter(|c| matches!(c.scenario, Scenario::Single { .. }))),
        );
        assert_eq!(b.group_vehicles, 2, "smooth and good roads only");
        assert!((b.group_axles_found_pct - 50.0).abs() < 1e-9, "{}", b.group_axles_found_pct);
        let g = b.group_spacing_abs_err_m_p95.expect("group spacings");
        assert!((g - 0.03).abs() < 1e-9, "{g}");
        assert_eq!((b.accel_cases, b.accel_found_pct), (1, 100.0));
        let s = b.accel_speed_abs_err_pct_p95.expect("speed");
        assert!((s - 5.0).abs() < 1e-9, "{s}");
        assert_eq!(b.accel_abs_err_p95, Some(1.0));
        assert_eq!(b.following_cases, 2);
        assert!((b.following_found_pct - 50.0).abs() < 1e-9, "{}", b.following_found_pct);
    }
}
