//! **vehicle**: the full record of one weighed vehicle.
//!
//! Fixed-size payload [`VehicleRecord`], no user header. Everything of [`AxlesRecord`] plus the
//! weights (kN), class, fit residual and flags.

use iceoryx2::prelude::ZeroCopySend;

use super::axles::{AxleQuality, AxlesRecord, MAX_AXLES};
use super::trace::Trace;

/// Bits of [`VehicleRecord::flags`].
pub mod vehicle_flags {
    /// The weighing settings judged the weights unreliable (e.g. ill-conditioned system).
    pub const WEIGHT_UNRELIABLE: u32 = 1 << 0;
    /// An axle weight came out negative (and was kept, or clamped by a constrained solver).
    pub const NEGATIVE_AXLE_WEIGHT: u32 = 1 << 1;
    /// The fit residual exceeds the weighing settings' threshold.
    pub const POOR_FIT: u32 = 1 << 2;
    /// Weighed while another vehicle was on the bridge.
    pub const MULTIPLE_PRESENCE: u32 = 1 << 3;
    /// End-of-stream marker (no vehicle): the weigher has sent every record of the stream.
    pub const END_OF_STREAM: u32 = 1 << 4;
    /// Not a vehicle: a reported gap. Event `event_id` (or the span of a filter `GAP` event)
    /// was not weighed: vehicles in it may be missing. `t0_s` = the start of the span (s from
    /// the stream's first sample), `axle_times_s[0]` = its end, `axle_count` = 0; the reason
    /// in [`VehicleRecord::vehicle_index`] ([`super::gap_reason`]).
    pub const GAP: u32 = 1 << 5;
    /// Marker (no vehicle): event `event_id` was weighed and gave no vehicle record (no
    /// vehicle found, or the weighing failed: see the weigher's log). Lets a reader account
    /// for every event id.
    pub const EVENT_DONE: u32 = 1 << 6;
    /// The record failed a check of the pipeline (doubtful data in its event, a doubtful
    /// weighing, lane, speed or axle configuration, no class, a split, another lane's
    /// vehicle's echo): the weigher's text record names which. bwim's weigher sets it for
    /// every failed check; a reader tests [`DOUBT_BITS`] ([`is_doubtful`]), so a weigher that
    /// sets only the specific bits above is read alike.
    pub const DOUBTFUL: u32 = 1 << 7;
    /// Every bit that says a record is doubtful.
    pub const DOUBT_BITS: u32 = WEIGHT_UNRELIABLE | NEGATIVE_AXLE_WEIGHT | POOR_FIT | DOUBTFUL;

    /// Whether a record with `flags` failed some check.
    pub const fn is_doubtful(flags: u32) -> bool {
        flags & DOUBT_BITS != 0
    }
}

/// Why a [`vehicle_flags::GAP`] record was sent (its `vehicle_index`).
pub mod gap_reason {
    /// The span passed while the filter stage was down (a filter `GAP` event).
    pub const NOT_FILTERED: u32 = 1;
    /// The event's axles never came (the identify stage was down or lost it).
    pub const NOT_IDENTIFIED: u32 = 2;
    /// The event never reached the weigh stage (it was down), found by the supervisor.
    pub const NOT_WEIGHED: u32 = 3;
    /// Raw samples never reached the filter stage (a DAQ that dropped them, a send that timed
    /// out under back-pressure): a filter `GAP | SAMPLE_GAP` event.
    pub const SAMPLES_MISSING: u32 = 4;
}

/// One weighed vehicle.
#[derive(Debug, Default, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("bwim.vehicle.v2")]
#[repr(C)]
pub struct VehicleRecord {
    /// As [`AxlesRecord::event_id`].
    pub event_id: u64,
    /// As [`AxlesRecord::vehicle_index`].
    pub vehicle_index: u32,
    /// As [`AxlesRecord::lane`].
    pub lane: u32,
    /// As [`AxlesRecord::speed_m_s`].
    pub speed_m_s: f64,
    /// As [`AxlesRecord::accel_m_s2`].
    pub accel_m_s2: f64,
    /// As [`AxlesRecord::t0_s`].
    pub t0_s: f64,
    /// As [`AxlesRecord::axle_count`].
    pub axle_count: u32,
    /// [`vehicle_flags`] bits.
    pub flags: u32,
    /// As [`AxlesRecord::axle_times_s`].
    pub axle_times_s: [f64; MAX_AXLES],
    /// As [`AxlesRecord::axle_offsets_m`].
    pub axle_offsets_m: [f64; MAX_AXLES],
    /// As [`AxlesRecord::axle_groups`].
    pub axle_groups: [u8; MAX_AXLES],
    /// As [`AxlesRecord::group_count`].
    pub group_count: u32,
    /// Vehicle class (site-defined code; 0 = unclassified).
    pub class_code: u32,
    /// As [`AxlesRecord::quality`].
    pub quality: AxleQuality,
    /// Wall-clock time of `t0_s` (ns since the Unix epoch; 0 = unknown).
    pub t0_wall_ns: u64,
    /// Weight of axle `i` (kN).
    pub axle_weights_kn: [f64; MAX_AXLES],
    /// Weight of axle group `g` (kN).
    pub group_weights_kn: [f64; MAX_AXLES],
    /// Gross vehicle weight (kN).
    pub gvw_kn: f64,
    /// RMS of the weighing fit's residual, measured minus modelled strain (µε).
    pub residual: f64,
    /// The [`AxlesRecord::flags`] of the identification.
    pub axle_flags: u32,
    /// As [`AxlesRecord::unresolved_mask`].
    pub unresolved_mask: u32,
    /// Stamps of event and axles, plus weigh stamps.
    pub trace: Trace,
}

impl VehicleRecord {
    /// A record with the identification copied from `axles` and no weights yet.
    pub fn from_axles(axles: &AxlesRecord) -> Self {
        Self {
            event_id: axles.event_id,
            vehicle_index: axles.vehicle_index,
            lane: axles.lane,
            speed_m_s: axles.speed_m_s,
            accel_m_s2: axles.accel_m_s2,
            t0_s: axles.t0_s,
            axle_count: axles.axle_count,
            flags: 0,
            axle_times_s: axles.axle_times_s,
            axle_offsets_m: axles.axle_offsets_m,
            axle_groups: axles.axle_groups,
            group_count: axles.group_count,
            class_code: 0,
            quality: axles.quality,
            t0_wall_ns: 0,
            axle_weights_kn: [0.0; MAX_AXLES],
            group_weights_kn: [0.0; MAX_AXLES],
            gvw_kn: 0.0,
            residual: 0.0,
            axle_flags: axles.flags,
            unresolved_mask: axles.unresolved_mask,
            trace: axles.trace,
        }
    }

    /// The valid axle weights.
    pub fn axle_weights(&self) -> &[f64] {
        &self.axle_weights_kn[..(self.axle_count as usize).min(MAX_AXLES)]
    }
}
