//! **axles**: one identified vehicle of an event: lane, speed, axle times and spacings, groups.
//!
//! Fixed-size payload [`AxlesRecord`], no user header. Times in s, distances in m, speeds in m/s
//! (positive in the lane's direction of travel).

use iceoryx2::prelude::ZeroCopySend;

use super::trace::Trace;

/// Maximum number of axles a record holds.
pub const MAX_AXLES: usize = 16;

/// Bits of [`AxlesRecord::flags`].
pub mod axle_flags {
    /// Another vehicle was on the bridge at the same time.
    pub const MULTIPLE_PRESENCE: u32 = 1 << 0;
    /// The speed comes from a fallback (e.g. one gauge pair only) and is less certain.
    pub const SPEED_UNCERTAIN: u32 = 1 << 1;
    /// More than [`super::MAX_AXLES`] axles were detected; the record holds the first ones.
    pub const AXLES_TRUNCATED: u32 = 1 << 2;
    /// The lane assignment is uncertain.
    pub const LANE_UNCERTAIN: u32 = 1 << 3;
    /// Quality figures are below the identification settings' thresholds (reserved: bwim's
    /// identify stage does not set it; another identifier may).
    pub const LOW_QUALITY: u32 = 1 << 4;
    /// The last record of its event: a weigher may weigh the event's vehicles (weighed
    /// together) once it has this one.
    pub const LAST_OF_EVENT: u32 = 1 << 5;
    /// No vehicle: the identification found none in the event, or failed (`axle_count = 0`,
    /// also `LAST_OF_EVENT`). A weigher writes no vehicle for it and counts the event as a gap.
    pub const NO_VEHICLE: u32 = 1 << 6;
    /// End-of-stream marker (no vehicle): every record of the stream was sent before it.
    pub const END_OF_STREAM: u32 = 1 << 7;
    /// The event never reached the identifier (its input buffer was full and the event was
    /// shed for it, or it was lost with a crashed stage): identify saw the event ids jump and
    /// sends this (with `NO_VEHICLE | LAST_OF_EVENT`) for every id it skipped, so a weigher
    /// reports the event as a gap (`NOT_IDENTIFIED`) at once instead of waiting for axles.
    pub const NOT_RECEIVED: u32 = 1 << 8;
    /// Every axle passes with an axle of another lane's vehicle and reads on this lane's chain
    /// far weaker than that axle on its own chain (below `identify.cross_lane_ratio` of it):
    /// the record may be that vehicle's strain on this lane's girder, not a vehicle.
    pub const ECHO_SUSPECT: u32 = 1 << 9;
    /// The lateral estimate found no position within the lane's stations that explains how
    /// the vehicle's strain is shared across the girders (its residual smallest at the first
    /// or last station): a part of another lane's vehicle, vehicles read as one, or a vehicle
    /// beyond the stations' reach.
    pub const LATERAL_UNPLACED: u32 = 1 << 10;
}

/// Quality figures of an identification.
#[derive(Debug, Default, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("bwim.axle_quality.v2")]
#[repr(C)]
pub struct AxleQuality {
    /// Spread (standard deviation) of the speed estimates of different gauge pairs (m/s).
    pub speed_spread_m_s: f32,
    /// Peak of the normalised cross-correlation used for the speed (−1…1; 0 if unused).
    pub peak_correlation: f32,
    /// Smallest prominence among the accepted axle peaks (microstrain).
    pub min_prominence_ue: f32,
    /// Overall confidence of the identifier (0…1).
    pub confidence: f32,
    /// Lateral position of the vehicle (m from the left kerb), from the strains of every
    /// girder; 0 = not estimated (no vehicle's centre drives on the kerb). New in v2.
    pub lateral_y_m: f32,
    /// Reserved, 0 (keeps every record free of padding). New in v2.
    pub reserved0: f32,
}

/// One vehicle's axles.
#[derive(Debug, Default, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("bwim.axles.v2")]
#[repr(C)]
pub struct AxlesRecord {
    /// The event this vehicle belongs to ([`crate::EventHeader::event_id`]).
    pub event_id: u64,
    /// Index of the vehicle within its event (0-based, in order of arrival).
    pub vehicle_index: u32,
    /// Lane index (0-based, into the site's lanes).
    pub lane: u32,
    /// Speed (m/s), positive in the lane's direction.
    pub speed_m_s: f64,
    /// Acceleration (m/s²), 0 if assumed constant speed.
    pub accel_m_s2: f64,
    /// Time (s, from sample 0 of the stream) at which axle 0 passes the bridge entrance (x = 0).
    pub t0_s: f64,
    /// Number of valid entries in the per-axle arrays (≤ [`MAX_AXLES`]).
    pub axle_count: u32,
    /// [`axle_flags`] bits.
    pub flags: u32,
    /// Time of axle `i` at the entrance relative to axle 0 (s); `axle_times_s[0] = 0`.
    pub axle_times_s: [f64; MAX_AXLES],
    /// Distance of axle `i` behind axle 0 (m); `axle_offsets_m[0] = 0`.
    pub axle_offsets_m: [f64; MAX_AXLES],
    /// Axle group (0-based) of axle `i`; axles of one group (tandem, tridem) share an id.
    pub axle_groups: [u8; MAX_AXLES],
    /// Number of axle groups.
    pub group_count: u32,
    /// Bit `i` set: reported axle `i` belongs to an axle group closer than the VSSB resolution
    /// (tandem, tridem): either an axle of it that the identification resolved (it shares its
    /// `axle_groups` id with the group's other axles), or, alone in its group, the whole group
    /// standing at its load-weighted, static-equivalent position (He et al. Eq. 17). Was the
    /// zero `reserved0` before; 0 = no such group.
    pub unresolved_mask: u32,
    /// Quality figures.
    pub quality: AxleQuality,
    /// Stamps of the event this record came from, plus identify stamps.
    pub trace: Trace,
}

impl AxlesRecord {
    /// The valid axle times.
    pub fn axle_times(&self) -> &[f64] {
        &self.axle_times_s[..(self.axle_count as usize).min(MAX_AXLES)]
    }

    /// The valid axle offsets.
    pub fn axle_offsets(&self) -> &[f64] {
        &self.axle_offsets_m[..(self.axle_count as usize).min(MAX_AXLES)]
    }

    /// Spacing between axle `i` and axle `i + 1` (m), for the valid axles.
    pub fn spacings(&self) -> impl Iterator<Item = f64> + '_ {
        self.axle_offsets().windows(2).map(|w| w[1] - w[0])
    }
}
