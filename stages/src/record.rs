//! The vehicle record: everything bwim knows of one vehicle, as written to the sinks.
//!
//! Times are seconds from the stream's first sample; weights in kN; speeds in m/s; spacings and
//! offsets in m, measured from the first reported axle position. Axles closer than the VSSB
//! resolution (a tandem, a tridem) are reported one by one as the sub-axle fit found them, flagged
//! `is_group` and sharing one `axle_groups` index; with `identify.report_group_axles` off, or when
//! the fit found one axle where the group is, the group is one position at its static-equivalent
//! place (He et al. Eq. 17, flagged `is_group`, alone in its group) carrying the group's weight.
//! [`VehicleRecord::group_equivalent`] gives the groups' Eq. 17 positions and weights either way.
//!
//! In JSON, a non-finite number is written `null` and read back as NaN.

use serde::{Deserialize, Deserializer, Serialize};

/// JSON has no NaN or infinity (serde_json writes `null`): read `null` back as NaN.
fn nan_if_null<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// One vehicle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VehicleRecord {
    /// The event (one or more vehicles on the bridge) this vehicle was found in.
    pub event_id: u64,
    /// Index of the vehicle within its event.
    pub vehicle_index: u32,
    /// Stream index of the event window's first sample.
    pub event_start_sample: u64,
    /// Time the first axle reached the lane's entrance (s from the stream's first sample).
    #[serde(deserialize_with = "nan_if_null")]
    pub entry_time_s: f64,
    /// Lane id.
    pub lane: u32,
    /// Speed at entry (m/s).
    #[serde(deserialize_with = "nan_if_null")]
    pub speed_mps: f64,
    /// Acceleration (m/s²).
    #[serde(deserialize_with = "nan_if_null")]
    pub accel_mps2: f64,
    /// Reported axle positions (an unresolved group counts once).
    pub axle_count: usize,
    /// Offsets of the positions behind the first (m).
    pub axle_offsets_m: Vec<f64>,
    /// Spacings between consecutive positions (m).
    pub spacings_m: Vec<f64>,
    /// Whether each position belongs to an axle group closer than the VSSB resolution: an axle
    /// of a group whose axles the sub-axle fit found (several positions sharing one
    /// `axle_groups` index), or a whole unresolved group at its static-equivalent position (a
    /// position alone in its group).
    pub is_group: Vec<bool>,
    /// Group index of each position (0, 1, … in order; positions sharing one are one group of
    /// closely spaced axles). Empty in records written before groups were resolved: every
    /// position its own group.
    #[serde(default)]
    pub axle_groups: Vec<u32>,
    /// Vehicle class code in the site's class table (`classify`; 0 = unclassified).
    #[serde(default)]
    pub class_code: u32,
    /// Weight of each position (kN).
    pub axle_weights_kn: Vec<f64>,
    /// Gross vehicle weight (kN).
    #[serde(deserialize_with = "nan_if_null")]
    pub gvw_kn: f64,
    /// RMS of the Moses fit's residual (µε).
    #[serde(deserialize_with = "nan_if_null")]
    pub residual_rms_microstrain: f64,
    /// Reduced chi-square of the Moses fit, if the noise level is known.
    pub reduced_chi2: Option<f64>,
    /// Condition number of the Moses system.
    #[serde(deserialize_with = "nan_if_null")]
    pub condition_number: f64,
    /// Low-pass cut-off applied to the event (Hz).
    #[serde(deserialize_with = "nan_if_null")]
    pub cutoff_hz: f64,
    /// Identification quality: RMS relative disagreement of the VSSBs' speeds.
    #[serde(deserialize_with = "nan_if_null")]
    pub vssb_speed_rms_rel: f64,
    /// Identification quality: relative residual of the axle fit.
    #[serde(deserialize_with = "nan_if_null")]
    pub fit_residual_rel: f64,
    /// Lateral position of the vehicle (m from the left kerb), from the strains of every girder;
    /// `None` (JSON `null`) where not estimated.
    #[serde(default)]
    pub lateral_y_m: Option<f64>,
    /// Everything doubtful about this record, each naming the check that failed.
    pub flags: Vec<String>,
    /// A gap record (flag `gap`; no vehicle: vehicles may be missing between `entry_time_s`
    /// and this time, s from the stream's first sample). `None` for a vehicle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gap_end_s: Option<f64>,
}

/// The positions 0, 1, … partitioned into axle groups by their group indices, which must
/// run 0, 0, 1, 2, 2, … (each the previous one or the next); `None` when they do not.
pub fn group_partition(indices: impl IntoIterator<Item = usize>) -> Option<Vec<Vec<usize>>> {
    let mut out: Vec<Vec<usize>> = Vec::new();
    for (i, g) in indices.into_iter().enumerate() {
        if g + 1 == out.len() {
            out[g].push(i);
        } else if g == out.len() {
            out.push(vec![i]);
        } else {
            return None;
        }
    }
    Some(out)
}

impl VehicleRecord {
    /// The positions of each axle group (from `axle_groups`, [`group_partition`]; every
    /// position its own group when `axle_groups` is not one valid index per position).
    pub fn groups(&self) -> Vec<Vec<usize>> {
        let n = self.axle_offsets_m.len();
        let parts = if self.axle_groups.len() == n {
            group_partition(self.axle_groups.iter().map(|&g| g as usize))
        } else {
            None
        };
        parts.unwrap_or_else(|| (0..n).map(|i| vec![i]).collect())
    }

    /// Each group at its static-equivalent position (He et al. Eq. 17: the weight-weighted mean
    /// of its axles' offsets; the plain mean when it weighs nothing): (offset behind the first
    /// position in m, group weight in kN), in order.
    pub fn group_equivalent(&self) -> Vec<(f64, f64)> {
        self.groups()
            .iter()
            .map(|g| {
                let w: f64 =
                    g.iter().map(|&i| self.axle_weights_kn.get(i).copied().unwrap_or(0.0)).sum();
                let mean = g.iter().map(|&i| self.axle_offsets_m[i]).sum::<f64>() / g.len() as f64;
                let pos = if w > 0.0 {
                    g.iter()
                        .map(|&i| {
                            self.axle_weights_kn.get(i).copied().unwrap_or(0.0)
                                * self.axle_offsets_m[i]
                        })
                        .sum::<f64>()
                        / w
                } else {
                    mean
                };
                (pos, w)
            })
            .collect()
    }

    /// Whether this is a gap record, not a vehicle.
    pub fn is_gap(&self) -> bool {
        self.gap_end_s.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn group_indices_partition_the_positions_or_are_refused() {
        assert_eq!(group_partition([0, 1, 1, 2]), Some(vec![vec![0], vec![1, 2], vec![3]]));
        assert_eq!(group_partition([]), Some(Vec::new()));
        // Not starting at 0, skipping an index, or going back: not a partition in order.
        assert_eq!(group_partition([1, 1]), None);
        assert_eq!(group_partition([0, 2]), None);
        assert_eq!(group_partition([0, 1, 0]), None);
    }
}
