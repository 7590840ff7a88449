//! The vehicle record: everything bwim knows of one vehicle, as written to the sinks.
//!
//! Times are seconds from the stream's first sample; weights in kN; speeds in m/s; spacings and
//! offsets in m, measured from the first reported axle position. A reported position that is an
//! unresolved axle group (`is_group`) stands at the group's static-equivalent position (He et
//! al. Eq. 17) and its weight is the group's.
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
    /// Whether each position is an unresolved axle group.
    pub is_group: Vec<bool>,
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
    /// Everything doubtful about this record, each naming the check that failed.
    pub flags: Vec<String>,
    /// A gap record (flag `gap`; no vehicle: vehicles may be missing between `entry_time_s`
    /// and this time, s from the stream's first sample). `None` for a vehicle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gap_end_s: Option<f64>,
}

impl VehicleRecord {
    /// Whether this is a gap record, not a vehicle.
    pub fn is_gap(&self) -> bool {
        self.gap_end_s.is_some()
    }
}
