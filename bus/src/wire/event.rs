//! **event**: the filtered window of one vehicle event (one or more vehicles on the bridge).
//!
//! Payload: `[f32]`, **channel-major** (`c0s0 c0s1 … c1s0 …`): value `(c, i)` is at
//! `c × samples + i`, microstrain with each channel's baseline removed (the detector's window,
//! **not** low-pass filtered: identification works on it as it is). User header:
//! [`EventHeader`]; its `cutoff_hz` and `filter_order` give the zero-phase low-pass a weigher
//! applies (scipy: `sosfiltfilt(butter(filter_order, cutoff_hz, fs=sample_rate_hz,
//! output='sos'), x)`, which `bwim_filter::Lowpass` equals).

use iceoryx2::prelude::ZeroCopySend;

use super::trace::Trace;

/// Bits of [`EventHeader::flags`].
pub mod event_flags {
    /// The pre-trigger margin is shorter than asked: the stream start, a gap or the previous
    /// event's end came first (signal before the window is missing).
    pub const TRUNCATED_START: u32 = 1 << 0;
    /// The window reached the detector's maximum length before the signal settled.
    pub const TRUNCATED_END: u32 = 1 << 1;
    /// The window was closed because raw samples were missing (a jump in `first_sample`).
    pub const SAMPLE_GAP: u32 = 1 << 2;
    /// The detector saw more than one vehicle in the window.
    pub const MULTIPLE_PRESENCE: u32 = 1 << 3;
    /// The post-trigger margin is shorter than asked (maximum length, gap or end of stream)
    /// although the signal had settled.
    pub const CLIPPED_END: u32 = 1 << 4;
    /// The window was closed because the stream ended (the detector was flushed).
    pub const STREAM_ENDED: u32 = 1 << 5;
    /// Some input values in the window were missing (NaN, ±Inf, beyond the valid limit) and
    /// were filled with the channel's last valid value.
    pub const MISSING_VALUES: u32 = 1 << 6;
    /// End-of-stream marker: no window (`samples = 0`, empty payload); every event of the
    /// stream was sent before it. `event_id` is one past the last event's.
    pub const END_OF_STREAM: u32 = 1 << 7;
    /// A channel of the window is saturated: a run of samples at its extreme value far from its
    /// rest level, or beyond `filter.health.full_scale_microstrain`.
    pub const SATURATED: u32 = 1 << 8;
    /// A channel of the window is dead: exactly constant, or flat while other channels move.
    pub const DEAD_CHANNEL: u32 = 1 << 9;
    /// A channel of the window has spikes (isolated outliers from its rolling median).
    pub const SPIKES: u32 = 1 << 10;
    /// Not an event window: the samples `[first_sample, first_sample + samples)` were not
    /// searched for vehicles (the filter stage restarted after a crash and this span passed
    /// while it was down; with `SAMPLE_GAP`: they never reached it). No payload: `channels`
    /// is 0.
    pub const GAP: u32 = 1 << 11;
    /// The load stood still on the bridge for at least the site's `detection.stationary_s`
    /// (a vehicle stopped): speed, axles and weights, which assume moving loads, are doubtful.
    pub const STATIONARY: u32 = 1 << 12;
    /// The first window after a `TRUNCATED_END` one: its baseline was re-acquired at the level
    /// the truncated window ended on (the departure of a parked vehicle reads negative here).
    pub const REBASELINED: u32 = 1 << 13;
}

/// User header of an event.
#[derive(Debug, Default, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("bwim.event.v1")]
#[repr(C)]
pub struct EventHeader {
    /// Event identifier, unique per stream and epoch, increasing.
    pub event_id: u64,
    /// Index (from the start of the stream) of the window's first sample.
    pub first_sample: u64,
    /// Samples per channel in the window.
    pub samples: u32,
    /// Channels.
    pub channels: u32,
    /// Sample rate (Hz).
    pub sample_rate_hz: f64,
    /// Cut-off frequency (Hz) of the zero-phase Butterworth low-pass to apply to the window
    /// before weighing (chosen by the filter stage from the event's crossing time).
    pub cutoff_hz: f64,
    /// Order of that low-pass (per pass; zero-phase filtering doubles it).
    pub filter_order: u32,
    /// [`event_flags`] bits.
    pub flags: u32,
    /// The raw stream the event came from.
    pub stream_id: u32,
    /// The raw stream's epoch.
    pub epoch: u32,
    /// Wall-clock time of the window's first sample (ns since the Unix epoch; 0 = unknown).
    pub first_sample_wall_ns: u64,
    /// Acquire stamps of the raw block holding the window's last sample, plus filter stamps.
    pub trace: Trace,
}

impl crate::channel::SliceHeader for EventHeader {
    fn samples(&self) -> u32 {
        self.samples
    }
    fn channels(&self) -> u32 {
        self.channels
    }
}
