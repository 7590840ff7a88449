//! A vehicle event (one or more vehicles on the bridge) as the detector emits it, and its
//! zero-phase low-pass.
//!
//! `data` is channel-major: channel `c`'s samples are `data[c·len .. (c+1)·len]`, sample `i` of
//! the window is stream sample `start_sample + i`. Values are microstrain with the channel's
//! baseline (the value in `baseline`, frozen when the event opened) removed, so a vehicle on a
//! simply supported span reads positive. Missing input values (NaN, ±Inf, or beyond the valid
//! limit) are filled with the channel's last valid value in the window (0, i.e. the baseline,
//! before the first one) and counted in `missing_values`.

use bwim_site::FilterSettings;

use crate::{FilterError, Lowpass, cutoff_hz};

/// Conditions an event was closed under.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EventFlags {
    /// Closed at the maximum length before the trigger signal settled.
    pub truncated: bool,
    /// The pre-trigger margin is shorter than asked (stream start, gap, or the previous event's
    /// end came first).
    pub clipped_start: bool,
    /// The post-trigger margin is shorter than asked (maximum length, gap or end of stream).
    pub clipped_end: bool,
    /// Closed because the stream had a gap.
    pub gap: bool,
    /// Closed by [`crate::EventDetector::flush`] at the end of the stream.
    pub end_of_stream: bool,
    /// Some input values in the window were missing and were filled (see `missing_values`).
    pub missing: bool,
    /// Triggered in the start-up window (the stream's first `warmup_s`, or the first after a
    /// reset): the baseline removed and the noise σ are the start-up estimates from that window
    /// rather than a settled baseline.
    pub startup: bool,
    /// A channel of the window is saturated (clipped at its range; [`crate::health_flags`]).
    pub saturated: bool,
    /// A channel of the window is dead (flat while others move).
    pub dead_channel: bool,
    /// A channel of the window has spikes (isolated outliers).
    pub spikes: bool,
    /// The load stood still on the bridge (detection setting `stationary_s`): a vehicle
    /// stopped, so the moving-load methods do not hold for this window.
    pub stationary: bool,
    /// The first event after a truncated one: the baseline it is measured from was
    /// re-acquired at the level the truncated event ended on (a parked vehicle leaving reads
    /// as a negative event here).
    pub rebaselined: bool,
}

/// One event: the window of every channel around one or more vehicles.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// Sequential per detector, from 0.
    pub id: u64,
    /// Stream index of the window's first sample.
    pub start_sample: u64,
    /// Samples per channel.
    pub len: usize,
    /// Channels (the site's, in stream order).
    pub channels: usize,
    /// Sample rate (Hz).
    pub fs: f64,
    /// Channel-major baseline-removed strain (µε), `channels · len` values.
    pub data: Vec<f64>,
    /// Per channel, the baseline removed (µε).
    pub baseline: Vec<f64>,
    /// Estimated time the vehicle(s) took to cross (s): the duration over which the trigger
    /// signal exceeds `crossing_fraction` of its peak, divided by `1 − crossing_fraction`.
    pub crossing_time_s: f64,
    /// Stream index of the sample that opened the event.
    pub trigger_sample: u64,
    /// Peak of the trigger signal in the window (µε, in the detector's polarity).
    pub trigger_peak: f64,
    /// Noise σ of the trigger signal when the event opened (µε).
    pub noise_sigma: f64,
    /// On threshold used (µε).
    pub on_threshold: f64,
    /// Off threshold used (µε).
    pub off_threshold: f64,
    /// Input values (sample × channel) in the window that were missing and filled.
    pub missing_values: usize,
    /// Per channel, the [`crate::health_flags`] the window raised (saturated, dead, spikes;
    /// missing values are in `missing_values`), from [`crate::HealthChecker`] on the raw window.
    pub channel_health: Vec<u32>,
    /// How the event was closed.
    pub flags: EventFlags,
}

impl Event {
    /// Stream index one past the window's last sample.
    pub fn end_sample(&self) -> u64 {
        self.start_sample + self.len as u64
    }

    /// Channel `c`'s samples (empty if `c` is out of range).
    pub fn channel(&self, c: usize) -> &[f64] {
        if c < self.channels { &self.data[c * self.len..(c + 1) * self.len] } else { &[] }
    }

    /// Duration of the window (s).
    pub fn duration_s(&self) -> f64 {
        self.len as f64 / self.fs
    }
}

/// An event after the zero-phase low-pass.
#[derive(Debug, Clone, PartialEq)]
pub struct FilteredEvent {
    /// The event's id.
    pub id: u64,
    /// The event's first sample index.
    pub start_sample: u64,
    /// Samples per channel.
    pub len: usize,
    /// Channels.
    pub channels: usize,
    /// Sample rate (Hz).
    pub fs: f64,
    /// Cut-off used (Hz, −3 dB of the one-way design).
    pub cutoff_hz: f64,
    /// Butterworth order used.
    pub order: usize,
    /// Channel-major filtered strain (µε), same layout as [`Event::data`].
    pub data: Vec<f64>,
}

impl FilteredEvent {
    /// Channel `c`'s filtered samples (empty if `c` is out of range).
    pub fn channel(&self, c: usize) -> &[f64] {
        if c < self.channels { &self.data[c * self.len..(c + 1) * self.len] } else { &[] }
    }
}

/// Low-passes every channel of `event` with the zero-phase Butterworth of `settings`, its
/// cut-off from [`cutoff_hz`] with the event's crossing time and `bridge_length_m`.
///
/// Fails if the event is shorter than the filter's edge padding allows
/// ([`FilterError::SignalTooShort`]) or the design is impossible.
pub fn filter_event(
    event: &Event,
    settings: &FilterSettings,
    bridge_length_m: f64,
) -> Result<FilteredEvent, FilterError> {
    let fc = cutoff_hz(settings, bridge_length_m, event.crossing_time_s, event.fs);
    let mut lp = Lowpass::design(settings.order, fc, event.fs)?;
    if event.data.len() != event.channels * event.len {
        return Err(FilterError::LengthMismatch {
            what: "event data",
            expected: event.channels * event.len,
            got: event.data.len(),
        });
    }
    let mut data = vec![0.0; event.data.len()];
    lp.filtfilt_channels(&event.data, event.channels, &mut data)?;
    Ok(FilteredEvent {
        id: event.id,
        start_sample: event.start_sample,
        len: event.len,
        channels: event.channels,
        fs: event.fs,
        cutoff_hz: fc,
        order: settings.order,
        data,
    })
}
