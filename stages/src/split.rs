//! Two vehicles read as one: the split by class plausibility.
//!
//! A truck following another in its lane closer than the identification's longest axle
//! spacing (`identify.max_axle_spacing_m`, 15 m) is read as one vehicle with the axles of
//! both. Weighing is not affected (Moses weighs axles: two vehicles at one speed are the same
//! axles at the same positions), but the record is one vehicle of an axle pattern that no
//! class of the site's table matches, or only a rule on the axle count alone (FHWA's class
//! 13, seven or more axles: [`read_by_spacings`]). When `classify.split_unclassified` is on,
//! such a vehicle is split at the spacing that leaves two vehicles of at least two axles each
//! which the table both classifies by their spacings, with their own weights; among several
//! such spacings the longest (the gap between two vehicles includes both overhangs; no cut
//! falls inside an axle group, read as one position or axle by axle, nor at a spacing below
//! `classify.split_min_gap_m`, nor where a part would be a lone axle group,
//! `classify.split_min_part_groups`). A vehicle some class
//! matches by its spacings is never split: a follower whose axle pattern, with its leader's,
//! is a plausible vehicle stays merged (the classes cannot tell).
//!
//! The second vehicle's kinematics follow the first's trajectory: with s(τ) = v·τ + a/2·τ²
//! the distance the first axle travelled since it entered at t0, the follower's front axle
//! (offset d behind it) enters at t0 + τ_d where s(τ_d) = d, at speed v + a·τ_d; its offsets
//! are the first vehicle's minus d.

use bwim_bus::{AxlesRecord, MAX_AXLES, axle_flags};
use bwim_classify::ClassTable;
use bwim_weigh::{WeighFlag, WeighResult};

/// Where to split a vehicle of these spacings (m), axle weights (kN) and axle group indices
/// (one per axle, as [`AxlesRecord::axle_groups`]; empty: every axle its own group): the
/// index of the first axle of the second vehicle, never inside a group, nor at a spacing
/// below `min_gap_m` (`classify.split_min_gap_m`: both overhangs and the gap), nor leaving a
/// part of fewer than `min_groups` groups (`classify.split_min_part_groups`: a lone axle group
/// is no vehicle, its steer axle is missing), or `None`.
pub fn split_point(
    table: &ClassTable,
    spacings: &[f64],
    weights: &[f64],
    groups: &[u8],
    min_gap_m: f64,
    min_groups: usize,
) -> Option<usize> {
    let n = weights.len();
    if n < 4 || spacings.len() + 1 != n {
        return None;
    }
    if read_by_spacings(table, spacings, weights) {
        return None;
    }
    let classified = |s: &[f64], w: &[f64]| read_by_spacings(table, s, w);
    let grouped = groups.len() == n;
    let between_groups = |k: usize| !grouped || groups[k] != groups[k - 1];
    // Groups of axles a..b (the indices are consecutive and increasing along the vehicle).
    let group_count = |a: usize, b: usize| {
        if grouped { usize::from(groups[b - 1].saturating_sub(groups[a])) + 1 } else { b - a }
    };
    (2..=n - 2)
        .filter(|&k| {
            between_groups(k)
                && group_count(0, k) >= min_groups
                && group_count(k, n) >= min_groups
                && spacings[k - 1] >= min_gap_m
                && classified(&spacings[..k - 1], &weights[..k])
                && classified(&spacings[k..], &weights[k..])
        })
        .max_by(|&a, &b| spacings[a - 1].total_cmp(&spacings[b - 1]))
}

/// Whether `table` classifies a vehicle of these spacings (m) and axle weights (kN) by a rule
/// that looks at its spacings or length: a rule on the axle count alone (FHWA's class 13,
/// "seven or more axles") holds any two vehicles of enough axles read as one, so it is no
/// evidence against a split.
pub fn read_by_spacings(table: &ClassTable, spacings: &[f64], weights: &[f64]) -> bool {
    let gvw: f64 = weights.iter().sum();
    let v = bwim_classify::VehicleAxles::new(spacings).with_axle_weights(weights).with_gvw(gvw);
    table.matching_rule(&v).is_some_and(|(_, r)| r.spacings_m.is_some() || r.length_m.is_some())
}

/// `a` cut before axle `k` into two vehicles, the second with vehicle index `index`; `None`
/// when `k` leaves a part without axles or the first never reaches the cut.
pub fn split_axles(a: &AxlesRecord, k: usize, index: u32) -> Option<[AxlesRecord; 2]> {
    let n = (a.axle_count as usize).min(MAX_AXLES);
    if k == 0 || k >= n {
        return None;
    }
    let d = a.axle_offsets_m[k];
    // The weigher's own trajectory of the first axle (window time as the record's).
    let path = crate::convert::weigh_axles(a, 0, 1.0);
    let tau = path.time_at_m(d)? - path.t0_s;
    let mut first = first_axles(a, k);
    first.flags &= !axle_flags::LAST_OF_EVENT;
    let mut second = *a;
    let m = n - k;
    second.vehicle_index = index;
    second.axle_count = m as u32;
    let g0 = a.axle_groups[k];
    second.group_count = a.group_count.saturating_sub(u32::from(g0)).max(1);
    second.t0_s = a.t0_s + tau;
    second.speed_m_s = a.speed_m_s + a.accel_m_s2 * tau;
    second.unresolved_mask = a.unresolved_mask >> k;
    second.axle_offsets_m = [0.0; MAX_AXLES];
    second.axle_times_s = [0.0; MAX_AXLES];
    second.axle_groups = [0; MAX_AXLES];
    for i in 0..m {
        let o = a.axle_offsets_m[k + i] - d;
        second.axle_offsets_m[i] = o;
        second.axle_times_s[i] = if second.speed_m_s != 0.0 { o / second.speed_m_s } else { 0.0 };
        second.axle_groups[i] = a.axle_groups[k + i].saturating_sub(g0);
    }
    Some([first, second])
}

/// `a`'s first `k` axles (1 ≤ `k` ≤ its axle count): the record as it is, without the axles
/// from `k` on (their offsets, times and groups zeroed, the group count and unresolved mask
/// cut to the first `k`).
pub fn first_axles(a: &AxlesRecord, k: usize) -> AxlesRecord {
    let mut first = *a;
    first.axle_count = k as u32;
    first.group_count = u32::from(a.axle_groups[k - 1]) + 1;
    first.unresolved_mask = a.unresolved_mask & ((1u32 << k) - 1);
    for i in k..MAX_AXLES {
        first.axle_offsets_m[i] = 0.0;
        first.axle_times_s[i] = 0.0;
        first.axle_groups[i] = 0;
    }
    first
}

/// `w` cut before axle `k`: each part keeps its axles' weights and the flags of its axles
/// (renumbered); the fit's own figures (residual, condition, the flags of the whole fit) are
/// the same fit's, so both parts carry them.
pub fn split_weights(w: &WeighResult, k: usize) -> [WeighResult; 2] {
    let part = |range: std::ops::Range<usize>| {
        let axle_weights_kn = w.axle_weights_kn[range.clone()].to_vec();
        let flags = w
            .flags
            .iter()
            .filter_map(|f| {
                let moved = |axle: usize| range.contains(&axle).then(|| axle - range.start);
                Some(match *f {
                    WeighFlag::AtBound { axle } => WeighFlag::AtBound { axle: moved(axle)? },
                    WeighFlag::NotObserved { axle } => {
                        WeighFlag::NotObserved { axle: moved(axle)? }
                    }
                    WeighFlag::PartialCrossing { axle, fraction } => {
                        WeighFlag::PartialCrossing { axle: moved(axle)?, fraction }
                    }
                    ref other => other.clone(),
                })
            })
            .collect();
        WeighResult {
            gvw_kn: axle_weights_kn.iter().sum(),
            group_weights_kn: axle_weights_kn.clone(),
            axle_weights_kn,
            flags,
            ..w.clone()
        }
    };
    let n = w.axle_weights_kn.len();
    [part(0..k.min(n)), part(k.min(n)..n)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::process::class_code;
    use bwim_weigh::SignalsUsed;

    const HS20: [f64; 3] = [35.6, 142.3, 142.3];
    /// The default minimum gap of a cut (m).
    const G: f64 = 3.0;

    fn fhwa() -> ClassTable {
        ClassTable::builtin("fhwa13").expect("fhwa13")
    }

    #[test]
    fn two_trucks_read_as_one_split_at_the_gap_and_a_plausible_vehicle_does_not() {
        let t = fhwa();
        // Two HS20s 5 m apart: six axles no class matches; split before the fourth.
        let w: Vec<f64> = HS20.iter().chain(&HS20).copied().collect();
        assert_eq!(split_point(&t, &[4.27, 4.27, 5.0, 4.27, 4.27], &w, &[], G, 2), Some(3));
        // The same axles, the gap's two axles one group: never a cut inside it.
        let grouped = [0, 1, 2, 2, 3, 4];
        assert_ne!(split_point(&t, &[4.27, 4.27, 5.0, 4.27, 4.27], &w, &grouped, G, 2), Some(3));
        // A 2-axle truck 7.9 m behind an HS20: the cut is at the 7.9 m gap, not inside a truck.
        let w2 = [35.6, 142.3, 142.3, 24.5, 49.0];
        let s2 = [4.27, 4.27, 12.0, 7.9];
        assert_eq!(split_point(&t, &s2, &w2, &[0, 1, 2, 3, 4], G, 2), Some(3));
        // One HS20, and one 5-axle semi-trailer (class 9): nothing to split.
        assert_eq!(split_point(&t, &[4.27, 4.27], &HS20, &[], G, 2), None);
        let semi = [50.0, 80.0, 80.0, 80.0, 80.0];
        assert_ne!(class_code(&t, &[3.0, 5.065, 1.1, 1.1], &semi, 370.0), 0);
        assert_eq!(split_point(&t, &[3.0, 5.065, 1.1, 1.1], &semi, &[0, 1, 2, 2, 2], G, 2), None);
        // A 2S3 semi with an HS20 7.5 m behind: eight axles, class 13 by the axle count alone
        // (no evidence against two vehicles), split at the gap, not inside the tridem.
        let s8 = [3.0, 5.065, 1.1, 1.1, 7.5, 4.27, 4.27];
        let w8: Vec<f64> = semi.iter().chain(&HS20).copied().collect();
        assert_eq!(class_code(&t, &s8, &w8, w8.iter().sum()), 13);
        assert!(!read_by_spacings(&t, &s8, &w8));
        assert_eq!(split_point(&t, &s8, &w8, &[0, 1, 2, 2, 2, 3, 4, 5], G, 2), Some(5));
        // A steer axle read as two axles 1.28 m apart ahead of a 2S3, weighed light: a
        // motorcycle (FHWA class 1: its spacing, 9 kN) and a 2S3 without its steer axle; the
        // cut spacing is below the minimum gap (both overhangs and a gap), so no split.
        let s6 = [1.28, 2.36, 5.0, 1.29, 0.96];
        let w6 = [4.0, 5.0, 70.0, 60.0, 60.0, 50.0];
        assert!(!read_by_spacings(&t, &s6, &w6));
        let g6 = [0, 0, 1, 2, 2, 2];
        assert_eq!(split_point(&t, &s6, &w6, &g6, G, 2), None);
        assert_eq!(split_point(&t, &s6, &w6, &[0, 1, 2, 3, 3, 3], 0.0, 2), Some(2));
        // Weighed as a steer axle is (30 kN), the front is no motorcycle: no split at any gap.
        let w6_heavy = [12.0, 18.0, 70.0, 60.0, 60.0, 50.0];
        assert_eq!(split_point(&t, &s6, &w6_heavy, &[0, 1, 2, 3, 3, 3], 0.0, 2), None);
        // A 2S3 whose tandem was read as one axle and its tridem as two sub-axles 2.0 m apart
        // (beyond a tandem's 1.92 m): no 4-axle class; the cut at 5.36 m would leave a lone
        // axle group as a "2-axle vehicle" of 220 kN, which is no vehicle.
        let s4 = [2.98, 5.36, 2.0];
        let w4 = [50.0, 120.0, 110.0, 110.0];
        assert!(!read_by_spacings(&t, &s4, &w4));
        assert_eq!(split_point(&t, &s4, &w4, &[0, 1, 2, 2], G, 1), Some(2));
        assert_eq!(split_point(&t, &s4, &w4, &[0, 1, 2, 2], G, 2), None);
        // Lengths that do not agree: no split.
        assert_eq!(split_point(&t, &[4.27], &w, &[], G, 2), None);
    }

    #[test]
    fn the_follower_enters_on_the_leaders_trajectory() {
        let mut a = AxlesRecord {
            vehicle_index: 1,
            speed_m_s: 10.0,
            accel_m_s2: 1.0,
            t0_s: 2.0,
            axle_count: 5,
            group_count: 5,
            flags: axle_flags::LAST_OF_EVENT | axle_flags::MULTIPLE_PRESENCE,
            unresolved_mask: 0b10010,
            ..AxlesRecord::default()
        };
        for (i, o) in [0.0, 4.0, 8.0, 13.0, 17.0].iter().enumerate() {
            a.axle_offsets_m[i] = *o;
            a.axle_groups[i] = i as u8;
        }
        let mut grouped = a;
        grouped.axle_groups[..5].copy_from_slice(&[0, 1, 1, 2, 3]);
        grouped.group_count = 4;
        let [f, s] = split_axles(&grouped, 3, 7).expect("split");
        assert_eq!((f.group_count, s.group_count), (2, 2), "groups kept on both sides");
        assert_eq!(
            (f.axle_groups[..3].to_vec(), s.axle_groups[..2].to_vec()),
            (vec![0, 1, 1], vec![0, 1])
        );
        let [f, s] = split_axles(&a, 3, 7).expect("split");
        assert_eq!((f.vehicle_index, f.axle_count, f.group_count), (1, 3, 3));
        assert_eq!(f.axle_offsets(), &[0.0, 4.0, 8.0]);
        assert_eq!(f.unresolved_mask, 0b010);
        assert_eq!(f.flags, axle_flags::MULTIPLE_PRESENCE, "only the last part ends the event");
        assert_eq!((s.vehicle_index, s.axle_count, s.group_count), (7, 2, 2));
        assert_eq!(s.axle_offsets(), &[0.0, 4.0]);
        assert_eq!(s.unresolved_mask, 0b10);
        assert_eq!(s.flags, a.flags);
        // 13 m at 10 m/s and 1 m/s²: τ = √(100 + 26) − 10 s.
        let tau = 126f64.sqrt() - 10.0;
        assert!((s.t0_s - (2.0 + tau)).abs() < 1e-12, "{}", s.t0_s);
        assert!((s.speed_m_s - (10.0 + tau)).abs() < 1e-12, "{}", s.speed_m_s);
        assert_eq!(s.axle_groups[..2], [0, 1]);
        // Braking to a stop before the cut: no follower there.
        let stopping = AxlesRecord { accel_m_s2: -5.0, ..a };
        assert!(split_axles(&stopping, 3, 7).is_none());
        assert!(split_axles(&a, 0, 7).is_none() && split_axles(&a, 5, 7).is_none());
    }

    #[test]
    fn weights_and_their_flags_go_with_their_axles() {
        let w = WeighResult {
            lane: 1,
            axle_weights_kn: vec![30.0, 140.0, 150.0, 40.0, 130.0],
            group_weights_kn: vec![30.0, 140.0, 150.0, 40.0, 130.0],
            gvw_kn: 490.0,
            residual_rms_microstrain: 0.2,
            reduced_chi2: Some(1.1),
            noise_std_microstrain: Some(0.1),
            condition_number: 12.0,
            signals: SignalsUsed::Sum,
            flags: vec![
                WeighFlag::AtBound { axle: 4 },
                WeighFlag::NotObserved { axle: 1 },
                WeighFlag::IllConditioned { condition_number: 12.0 },
            ],
        };
        let [a, b] = split_weights(&w, 3);
        assert_eq!((a.axle_weights_kn.clone(), a.gvw_kn), (vec![30.0, 140.0, 150.0], 320.0));
        assert_eq!((b.axle_weights_kn.clone(), b.gvw_kn), (vec![40.0, 130.0], 170.0));
        assert_eq!(
            a.flags,
            vec![
                WeighFlag::NotObserved { axle: 1 },
                WeighFlag::IllConditioned { condition_number: 12.0 }
            ]
        );
        assert_eq!(
            b.flags,
            vec![
                WeighFlag::AtBound { axle: 1 },
                WeighFlag::IllConditioned { condition_number: 12.0 }
            ]
        );
        assert_eq!((b.residual_rms_microstrain, b.condition_number), (0.2, 12.0));
    }
}
