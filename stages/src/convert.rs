//! Library types ↔ wire types: identification results ↔ [`AxlesRecord`], the weigher's input
//! from an [`AxlesRecord`], and [`crate::record::VehicleRecord`] ↔ wire [`WireVehicle`].
//!
//! Both the stage processes and the in-process pipeline go through these functions, so the
//! records they give are equal by construction. What the wire cannot hold is rounded the same
//! way on both paths:
//! - `t0_s` on the wire is stream time (s from sample 0): `first_sample / fs + window t0`; the
//!   weigher's window time is recovered as `t0_s − first_sample / fs`.
//! - Quality: `speed_spread_m_s = vssb_speed_rms_rel · |v|`, `confidence = 1 −
//!   fit_residual_rel` (clamped to 0…1), `min_prominence_ue = min prominence (σ) · noise σ
//!   (µε)`, `peak_correlation = 0` (the model fit uses none), `lateral_y_m` the identified
//!   lateral position (0 = none); all f32.
//! - Axle groups: `axle_groups[i]` is the identification's group of position `i` (0, 1, … in
//!   order; a tandem's or tridem's axles share one), `group_count` their number; bit `i` of
//!   `unresolved_mask` marks a position of a group closer than the VSSB resolution (an axle
//!   the sub-axle fit found, or a whole group at its Eq. 17 position).
//! - At most [`MAX_AXLES`] positions (more: `AXLES_TRUNCATED`, the first 16 kept).
//! - Wire vehicle `residual` holds the Moses fit's residual RMS (µε).

use bwim_bus::{
    AxleQuality, AxlesRecord, EventHeader, MAX_AXLES, Trace, VehicleRecord as WireVehicle,
    axle_flags, gap_reason, vehicle_flags,
};
use bwim_identify::VehicleAxles;
use bwim_weigh::VehicleAxles as WeighAxles;

use crate::record::VehicleRecord;

/// The axles record of vehicle `index` of `n` identified in the event of `header`.
pub fn axles_record(header: &EventHeader, v: &VehicleAxles, index: usize, n: usize) -> AxlesRecord {
    let fs = header.sample_rate_hz;
    let count = v.offsets_m.len().min(v.axle_count).min(MAX_AXLES);
    let mut r = AxlesRecord {
        event_id: header.event_id,
        vehicle_index: index as u32,
        lane: v.lane,
        speed_m_s: v.speed_mps,
        accel_m_s2: v.accel_mps2,
        t0_s: header.first_sample as f64 / fs + v.t0_s,
        axle_count: count as u32,
        trace: header.trace,
        ..AxlesRecord::default()
    };
    let mut group = vec![None; count];
    for (g, members) in v.groups.iter().enumerate() {
        for &i in members {
            if let Some(slot) = group.get_mut(i) {
                *slot = Some(g);
            }
        }
    }
    // Positions the identification left out of its groups (none, by its contract) are groups
    // of their own; group indices are renumbered 0, 1, … in axle order.
    let mut next = 0u8;
    for (i, g) in group.iter().enumerate() {
        r.axle_offsets_m[i] = v.offsets_m[i];
        r.axle_times_s[i] = if v.speed_mps != 0.0 { v.offsets_m[i] / v.speed_mps } else { 0.0 };
        if i > 0 && (g.is_none() || *g != group[i - 1]) {
            next += 1;
        }
        r.axle_groups[i] = next;
        if v.is_group.get(i).copied().unwrap_or(false) {
            r.unresolved_mask |= 1 << i;
        }
    }
    r.group_count = if count > 0 { u32::from(next) + 1 } else { 0 };
    if v.axle_count > MAX_AXLES {
        r.flags |= axle_flags::AXLES_TRUNCATED;
    }
    if n > 1 {
        r.flags |= axle_flags::MULTIPLE_PRESENCE;
    }
    if index + 1 == n {
        r.flags |= axle_flags::LAST_OF_EVENT;
    }
    let q = &v.quality;
    let min_prom = q.prominence_sigma.iter().copied().fold(f64::INFINITY, f64::min);
    r.quality = AxleQuality {
        speed_spread_m_s: (q.vssb_speed_rms_rel * v.speed_mps.abs()) as f32,
        peak_correlation: 0.0,
        min_prominence_ue: if min_prom.is_finite() {
            (min_prom * q.noise_sigma_ue) as f32
        } else {
            0.0
        },
        confidence: (1.0 - q.fit_residual_rel).clamp(0.0, 1.0) as f32,
        lateral_y_m: q.lateral_y_m.filter(|y| *y > 0.0).map_or(0.0, |y| y as f32),
        reserved0: 0.0,
    };
    r
}

/// The placeholder of an event without vehicle (`NO_VEHICLE | LAST_OF_EVENT`).
pub fn no_vehicle_record(header: &EventHeader) -> AxlesRecord {
    AxlesRecord {
        event_id: header.event_id,
        t0_s: header.first_sample as f64 / header.sample_rate_hz,
        flags: axle_flags::NO_VEHICLE | axle_flags::LAST_OF_EVENT,
        trace: header.trace,
        ..AxlesRecord::default()
    }
}

/// The placeholder for an event that never reached the identifier (its id was skipped):
/// `NOT_RECEIVED | NO_VEHICLE | LAST_OF_EVENT`. The event's time is not known here.
pub fn not_received_record(event_id: u64, trace: Trace) -> AxlesRecord {
    AxlesRecord {
        event_id,
        flags: axle_flags::NOT_RECEIVED | axle_flags::NO_VEHICLE | axle_flags::LAST_OF_EVENT,
        trace,
        ..AxlesRecord::default()
    }
}

/// The end-of-stream marker on **axles**.
pub fn end_of_stream_axles(event_id: u64, trace: Trace) -> AxlesRecord {
    AxlesRecord { event_id, flags: axle_flags::END_OF_STREAM, trace, ..AxlesRecord::default() }
}

/// Every axles record of one event: one per vehicle, or the placeholder.
pub fn axles_records(header: &EventHeader, vehicles: &[VehicleAxles]) -> Vec<AxlesRecord> {
    if vehicles.is_empty() {
        return vec![no_vehicle_record(header)];
    }
    let n = vehicles.len();
    vehicles.iter().enumerate().map(|(i, v)| axles_record(header, v, i, n)).collect()
}

/// Whether `r` describes a vehicle (not a placeholder or marker).
pub fn is_vehicle(r: &AxlesRecord) -> bool {
    r.flags & (axle_flags::NO_VEHICLE | axle_flags::END_OF_STREAM) == 0
}

/// The weigher's input for `r`, the event starting at `first_sample` sampled at `fs`.
pub fn weigh_axles(r: &AxlesRecord, first_sample: u64, fs: f64) -> WeighAxles {
    WeighAxles {
        lane: r.lane,
        speed_mps: r.speed_m_s,
        accel_mps2: r.accel_m_s2,
        t0_s: r.t0_s - first_sample as f64 / fs,
        axle_offsets_m: r.axle_offsets().to_vec(),
        groups: groups_of(r),
        lateral_y_m: lateral_y_m(&r.quality),
        straddling: r.flags & axle_flags::LANE_UNCERTAIN != 0,
    }
}

/// The axle groups of `r` as index lists (from `axle_groups`), a partition of its axles in
/// order; empty when the record's group indices are not a valid partition (each axle is then
/// its own group).
pub fn groups_of(r: &AxlesRecord) -> Vec<Vec<usize>> {
    let n = (r.axle_count as usize).min(MAX_AXLES);
    crate::record::group_partition(r.axle_groups[..n].iter().map(|&g| usize::from(g)))
        .unwrap_or_default()
}

/// Whether position `i` of `r` is an unresolved group.
pub fn is_group(mask: u32, count: usize) -> Vec<bool> {
    (0..count).map(|i| i < 32 && mask & (1 << i) != 0).collect()
}

/// RMS relative VSSB speed disagreement back from the wire quality.
pub fn vssb_speed_rms_rel(r: &AxlesRecord) -> f64 {
    let v = r.speed_m_s.abs();
    if v > 0.0 { f64::from(r.quality.speed_spread_m_s) / v } else { 0.0 }
}

/// The vehicle's lateral position back from the wire quality of an axles or a vehicle record
/// (`None`: not estimated, 0).
pub fn lateral_y_m(q: &AxleQuality) -> Option<f64> {
    (q.lateral_y_m > 0.0).then(|| f64::from(q.lateral_y_m))
}

/// Relative residual of the axle fit back from the wire quality.
pub fn fit_residual_rel(r: &AxlesRecord) -> f64 {
    1.0 - f64::from(r.quality.confidence)
}

/// Flag-text prefixes (see [`crate::process`]) and the wire bits they set.
const FLAG_BITS: [(&str, u32); 8] = [
    ("weight_at_bound", vehicle_flags::NEGATIVE_AXLE_WEIGHT),
    ("ill_conditioned", vehicle_flags::WEIGHT_UNRELIABLE),
    ("weigh: NotConverged", vehicle_flags::WEIGHT_UNRELIABLE),
    ("axle_not_observed", vehicle_flags::WEIGHT_UNRELIABLE),
    ("high_residual", vehicle_flags::POOR_FIT),
    ("speed_at_bound", vehicle_flags::POOR_FIT),
    ("saturated", vehicle_flags::WEIGHT_UNRELIABLE),
    ("dead_channel", vehicle_flags::WEIGHT_UNRELIABLE),
];

/// The wire [`vehicle_flags`] bits of a record's flag texts (plus `MULTIPLE_PRESENCE` from
/// the identification). Every flag text is a failed check, so a record with any has
/// `DOUBTFUL`.
pub fn vehicle_flag_bits(rec: &VehicleRecord, axles: &AxlesRecord) -> u32 {
    let mut b = if rec.flags.is_empty() { 0 } else { vehicle_flags::DOUBTFUL };
    for f in &rec.flags {
        for (prefix, bit) in FLAG_BITS {
            if f.starts_with(prefix) {
                b |= bit;
            }
        }
    }
    if axles.flags & axle_flags::MULTIPLE_PRESENCE != 0 {
        b |= vehicle_flags::MULTIPLE_PRESENCE;
    }
    b
}

/// The wire record of `rec`, weighed from `axles` in the event of `header`.
pub fn wire_vehicle(rec: &VehicleRecord, axles: &AxlesRecord, header: &EventHeader) -> WireVehicle {
    let mut w = WireVehicle::from_axles(axles);
    let n = rec.axle_weights_kn.len().min(MAX_AXLES);
    w.axle_weights_kn[..n].copy_from_slice(&rec.axle_weights_kn[..n]);
    // Group g's weight is the sum of its axles' (axle_groups from the axles record).
    for (g, members) in rec.groups().iter().enumerate().take(MAX_AXLES) {
        w.group_weights_kn[g] = members.iter().filter_map(|&i| rec.axle_weights_kn.get(i)).sum();
    }
    w.gvw_kn = rec.gvw_kn;
    w.residual = rec.residual_rms_microstrain;
    w.flags = vehicle_flag_bits(rec, axles);
    w.class_code = rec.class_code;
    if header.first_sample_wall_ns != 0 {
        let dt = rec.entry_time_s - header.first_sample as f64 / header.sample_rate_hz;
        w.t0_wall_ns = (header.first_sample_wall_ns as f64 + dt * 1e9).max(0.0) as u64;
    }
    w
}

/// The end-of-stream marker on **vehicle**.
pub fn end_of_stream_vehicle(event_id: u64, trace: Trace) -> WireVehicle {
    WireVehicle { event_id, flags: vehicle_flags::END_OF_STREAM, trace, ..WireVehicle::default() }
}

/// A library record from a wire record (e.g. from an alternative weigher). Lossy: the wire has
/// no event start sample (0), reduced chi-square (none), condition number (NaN) or cut-off
/// (NaN), and its flags become the bit names.
pub fn record_from_wire(w: &WireVehicle) -> VehicleRecord {
    let n = (w.axle_count as usize).min(MAX_AXLES);
    let is_gap = w.flags & vehicle_flags::GAP != 0;
    let offsets = w.axle_offsets_m[..n].to_vec();
    let spacings = offsets.windows(2).map(|p| p[1] - p[0]).collect();
    let names = [
        (vehicle_flags::WEIGHT_UNRELIABLE, "weight_unreliable"),
        (vehicle_flags::NEGATIVE_AXLE_WEIGHT, "negative_axle_weight"),
        (vehicle_flags::POOR_FIT, "poor_fit"),
        (vehicle_flags::MULTIPLE_PRESENCE, "multiple_presence"),
        (vehicle_flags::GAP, "gap"),
        (vehicle_flags::DOUBTFUL, "doubtful"),
    ];
    VehicleRecord {
        event_id: w.event_id,
        vehicle_index: if is_gap { 0 } else { w.vehicle_index },
        event_start_sample: 0,
        entry_time_s: w.t0_s,
        lane: w.lane,
        speed_mps: w.speed_m_s,
        accel_mps2: w.accel_m_s2,
        axle_count: n,
        axle_offsets_m: offsets,
        spacings_m: spacings,
        is_group: is_group(w.unresolved_mask, n),
        axle_groups: w.axle_groups[..n].iter().map(|&g| u32::from(g)).collect(),
        class_code: w.class_code,
        axle_weights_kn: w.axle_weights_kn[..n].to_vec(),
        gvw_kn: w.gvw_kn,
        residual_rms_microstrain: w.residual,
        reduced_chi2: None,
        condition_number: f64::NAN,
        cutoff_hz: f64::NAN,
        vssb_speed_rms_rel: {
            let v = w.speed_m_s.abs();
            if v > 0.0 { f64::from(w.quality.speed_spread_m_s) / v } else { 0.0 }
        },
        fit_residual_rel: 1.0 - f64::from(w.quality.confidence),
        lateral_y_m: lateral_y_m(&w.quality),
        flags: names
            .iter()
            .filter(|(bit, _)| w.flags & bit != 0)
            .map(|(_, name)| (*name).to_string())
            .chain(is_gap.then(|| gap_flag(w.vehicle_index).to_string()))
            .collect(),
        gap_end_s: is_gap.then_some(w.axle_times_s[0]),
    }
}

/// The record flag naming a gap's reason ([`gap_reason`]).
pub fn gap_flag(reason: u32) -> &'static str {
    match reason {
        gap_reason::NOT_FILTERED => "gap: not searched for vehicles (the filter stage was down)",
        gap_reason::NOT_IDENTIFIED => {
            "gap: not identified (no axles came: the identify stage was down, or too slow and \
             the event was dropped for it)"
        }
        gap_reason::NOT_WEIGHED => {
            "gap: not weighed (no outcome came: the weigh stage was down, or too slow, or the \
             run stopped first)"
        }
        gap_reason::SAMPLES_MISSING => "gap: raw samples missing (dropped before the filter)",
        _ => "gap",
    }
}

/// A gap (see `bus/CONTRACT.md`, "Gaps"): event `event_id`, stream samples `[from, from +
/// samples)` at `fs` Hz (wall-clock time of `from`: `wall_ns`, 0 = unknown) may hold vehicles
/// that are not reported, for `reason` ([`gap_reason`]). The wire record and the sink record.
pub fn gap_records(
    event_id: u64,
    from: u64,
    samples: u64,
    fs: f64,
    wall_ns: u64,
    reason: u32,
) -> (WireVehicle, VehicleRecord) {
    let t0 = from as f64 / fs;
    let t1 = (from + samples) as f64 / fs;
    let mut w = WireVehicle {
        event_id,
        vehicle_index: reason,
        t0_s: t0,
        t0_wall_ns: wall_ns,
        speed_m_s: f64::NAN,
        gvw_kn: f64::NAN,
        flags: vehicle_flags::GAP,
        ..WireVehicle::default()
    };
    w.axle_times_s[0] = t1;
    let r = VehicleRecord {
        event_id,
        vehicle_index: 0,
        event_start_sample: from,
        entry_time_s: t0,
        lane: 0,
        speed_mps: f64::NAN,
        accel_mps2: f64::NAN,
        axle_count: 0,
        axle_offsets_m: Vec::new(),
        spacings_m: Vec::new(),
        is_group: Vec::new(),
        axle_groups: Vec::new(),
        class_code: 0,
        axle_weights_kn: Vec::new(),
        gvw_kn: f64::NAN,
        residual_rms_microstrain: f64::NAN,
        reduced_chi2: None,
        condition_number: f64::NAN,
        cutoff_hz: f64::NAN,
        vssb_speed_rms_rel: f64::NAN,
        fit_residual_rel: f64::NAN,
        lateral_y_m: None,
        flags: vec!["gap".into(), gap_flag(reason).into()],
        gap_end_s: Some(t1),
    };
    (w, r)
}

/// The `EVENT_DONE` marker of event `event_id` (weighed, no vehicle record).
pub fn event_done_vehicle(event_id: u64, trace: Trace) -> WireVehicle {
    WireVehicle { event_id, flags: vehicle_flags::EVENT_DONE, trace, ..WireVehicle::default() }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bwim_identify::Quality;
    use bwim_site::SpeedMethod;

    fn vehicle(n: usize) -> VehicleAxles {
        let offsets: Vec<f64> = (0..n).map(|i| i as f64 * 1.3).collect();
        VehicleAxles {
            lane: 2,
            speed_mps: 21.5,
            accel_mps2: 0.0,
            t0_s: 0.75,
            axle_count: n,
            passage_times_s: Vec::new(),
            spacings_m: offsets.windows(2).map(|p| p[1] - p[0]).collect(),
            offsets_m: offsets,
            // Axles 1 and 2 (1.3 m apart) are one group.
            groups: (0..n)
                .filter(|&i| i != 2)
                .map(|i| if i == 1 && n > 2 { vec![1, 2] } else { vec![i] })
                .collect(),
            is_group: (0..n).map(|i| (i == 1 || i == 2) && n > 2).collect(),
            amplitudes: vec![1.0; n],
            method: SpeedMethod::ModelFit,
            quality: Quality {
                prominence_sigma: vec![30.0, 12.0, 50.0],
                vssb_speed_rms_rel: 0.01,
                fit_residual_rel: 0.125,
                noise_sigma_ue: 0.5,
                lateral_y_m: Some(4.25),
                ..Quality::default()
            },
        }
    }

    #[test]
    fn axles_round_trip_into_the_weighers_input() {
        let h = EventHeader {
            event_id: 9,
            first_sample: 5120,
            samples: 10,
            channels: 1,
            sample_rate_hz: 512.0,
            ..EventHeader::default()
        };
        let v = vehicle(3);
        let recs = axles_records(&h, &[v.clone(), vehicle(2)]);
        assert_eq!(recs.len(), 2);
        let r = recs[0];
        assert_eq!((r.event_id, r.vehicle_index, r.lane, r.axle_count), (9, 0, 2, 3));
        assert_eq!(r.flags, axle_flags::MULTIPLE_PRESENCE);
        assert_eq!(recs[1].flags, axle_flags::MULTIPLE_PRESENCE | axle_flags::LAST_OF_EVENT);
        assert_eq!(r.t0_s, 10.0 + 0.75);
        assert_eq!(r.axle_offsets(), &v.offsets_m[..]);
        assert_eq!(is_group(r.unresolved_mask, 3), vec![false, true, true]);
        assert_eq!((&r.axle_groups[..3], r.group_count), (&[0u8, 1, 1][..], 2));
        assert_eq!(groups_of(&r), vec![vec![0], vec![1, 2]]);
        let w = weigh_axles(&r, h.first_sample, h.sample_rate_hz);
        assert_eq!(w.t0_s, 0.75);
        assert_eq!(w.axle_offsets_m, v.offsets_m);
        assert_eq!(w.groups, vec![vec![0], vec![1, 2]]);
        assert_eq!(recs[1].group_count, 2, "two axles, each its own group");
        // Group indices that are not a partition in order: every axle its own group.
        let mut bad = r;
        bad.axle_groups[..3].copy_from_slice(&[0, 2, 2]);
        assert!(groups_of(&bad).is_empty());
        assert!((vssb_speed_rms_rel(&r) - 0.01).abs() < 1e-8);
        assert!((fit_residual_rel(&r) - 0.125).abs() < 1e-7);
        assert_eq!(r.quality.min_prominence_ue, 6.0);
    }

    #[test]
    fn no_vehicle_and_truncation() {
        let h = EventHeader { event_id: 4, sample_rate_hz: 512.0, ..EventHeader::default() };
        let recs = axles_records(&h, &[]);
        assert_eq!(recs.len(), 1);
        assert!(!is_vehicle(&recs[0]));
        assert_ne!(recs[0].flags & axle_flags::LAST_OF_EVENT, 0);
        let r = axles_record(&h, &vehicle(20), 0, 1);
        assert_eq!(r.axle_count as usize, MAX_AXLES);
        assert_ne!(r.flags & axle_flags::AXLES_TRUNCATED, 0);
    }

    #[test]
    fn vehicle_record_through_the_wire_keeps_what_fits() {
        let h = EventHeader {
            event_id: 1,
            first_sample: 512,
            sample_rate_hz: 512.0,
            ..EventHeader::default()
        };
        let a = axles_record(&h, &vehicle(3), 0, 1);
        let rec = VehicleRecord {
            event_id: 1,
            vehicle_index: 0,
            event_start_sample: 512,
            entry_time_s: a.t0_s,
            lane: 2,
            speed_mps: a.speed_m_s,
            accel_mps2: 0.0,
            axle_count: 3,
            axle_offsets_m: a.axle_offsets().to_vec(),
            spacings_m: a.spacings().collect(),
            is_group: vec![false, true, true],
            axle_groups: vec![0, 1, 1],
            axle_weights_kn: vec![50.0, 120.0, 80.5],
            gvw_kn: 250.5,
            residual_rms_microstrain: 0.4,
            reduced_chi2: Some(1.1),
            condition_number: 3.0,
            cutoff_hz: 12.0,
            vssb_speed_rms_rel: vssb_speed_rms_rel(&a),
            fit_residual_rel: fit_residual_rel(&a),
            lateral_y_m: lateral_y_m(&a.quality),
            flags: vec!["high_residual: rms 0.4".into()],
            class_code: 9,
            gap_end_s: None,
        };
        let w = wire_vehicle(&rec, &a, &h);
        assert_eq!(w.flags, vehicle_flags::POOR_FIT | vehicle_flags::DOUBTFUL);
        // A check without a bit of its own still makes the record doubtful; none, not.
        let unclassified =
            VehicleRecord { flags: vec!["unclassified: no class".into()], ..rec.clone() };
        assert_eq!(wire_vehicle(&unclassified, &a, &h).flags, vehicle_flags::DOUBTFUL);
        let clean = VehicleRecord { flags: Vec::new(), ..rec.clone() };
        assert_eq!(wire_vehicle(&clean, &a, &h).flags, 0);
        let back = record_from_wire(&w);
        assert_eq!(back.axle_weights_kn, rec.axle_weights_kn);
        assert_eq!(back.is_group, rec.is_group);
        assert_eq!(back.axle_groups, rec.axle_groups);
        assert_eq!((w.group_count, &w.group_weights_kn[..3]), (2, &[50.0, 200.5, 0.0][..]));
        assert_eq!(back.gvw_kn, rec.gvw_kn);
        assert_eq!(back.entry_time_s, rec.entry_time_s);
        assert_eq!(back.axle_offsets_m, rec.axle_offsets_m);
        assert_eq!(back.vssb_speed_rms_rel, rec.vssb_speed_rms_rel);
        // The lateral position rides on the wire quality (f32: 4.25 is exact).
        assert_eq!((rec.lateral_y_m, back.lateral_y_m), (Some(4.25), Some(4.25)));
        assert_eq!(w.quality.lateral_y_m, 4.25);
        assert_eq!(back.flags, vec!["poor_fit".to_string(), "doubtful".to_string()]);
        assert_eq!(w.class_code, 9);
        assert_eq!(back.class_code, 9);
    }
}
