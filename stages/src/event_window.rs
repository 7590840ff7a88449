//! An event window as it travels on **event**: the library's [`Event`] as an [`EventHeader`]
//! plus its samples as `f32`, channel-major, baseline removed, **not** low-pass filtered; and
//! the borrowed view ([`EventView`]) that identify and weigh read in place.
//!
//! - Values: microstrain, each channel's baseline (frozen when the event opened) removed; the
//!   library's f64 window rounded to f32 (relative error ≤ 6e-8, far below gauge noise). The
//!   in-process pipeline goes through the same rounding ([`crate::process::EventStages`]), so
//!   both give the same records.
//! - Low-pass: the filter stage decides the cut-off from the event's crossing time
//!   ([`lowpass_for`], [`bwim_filter::cutoff_hz`]) and writes it with the order in the header;
//!   the weigher applies that zero-phase Butterworth.
//! - Flags: the library's [`EventFlags`] map one to one onto [`event_flags`] bits
//!   ([`flags_to_bits`], [`flags_from_bits`]); the count of filled missing values is not
//!   carried (only the `MISSING_VALUES` bit).

use bwim_bus::{EventHeader, RawHeader, event_flags};
use bwim_filter::{Event, EventFlags, cutoff_hz};
use bwim_site::Site;

use crate::error::StageError;

/// The library's event flags as [`event_flags`] bits.
pub fn flags_to_bits(f: &EventFlags) -> u32 {
    let mut b = 0;
    let mut set = |on: bool, bit: u32| {
        if on {
            b |= bit;
        }
    };
    set(f.clipped_start, event_flags::TRUNCATED_START);
    set(f.truncated, event_flags::TRUNCATED_END);
    set(f.gap, event_flags::SAMPLE_GAP);
    set(f.clipped_end, event_flags::CLIPPED_END);
    set(f.end_of_stream, event_flags::STREAM_ENDED);
    set(f.missing, event_flags::MISSING_VALUES);
    set(f.saturated, event_flags::SATURATED);
    set(f.dead_channel, event_flags::DEAD_CHANNEL);
    set(f.spikes, event_flags::SPIKES);
    set(f.stationary, event_flags::STATIONARY);
    set(f.rebaselined, event_flags::REBASELINED);
    b
}

/// [`event_flags`] bits as the library's event flags (other bits are ignored).
pub fn flags_from_bits(b: u32) -> EventFlags {
    EventFlags {
        truncated: b & event_flags::TRUNCATED_END != 0,
        clipped_start: b & event_flags::TRUNCATED_START != 0,
        clipped_end: b & event_flags::CLIPPED_END != 0,
        gap: b & event_flags::SAMPLE_GAP != 0,
        end_of_stream: b & event_flags::STREAM_ENDED != 0,
        missing: b & event_flags::MISSING_VALUES != 0,
        saturated: b & event_flags::SATURATED != 0,
        dead_channel: b & event_flags::DEAD_CHANNEL != 0,
        spikes: b & event_flags::SPIKES != 0,
        stationary: b & event_flags::STATIONARY != 0,
        rebaselined: b & event_flags::REBASELINED != 0,
        ..EventFlags::default()
    }
}

/// Cut-off (Hz) and order of the zero-phase low-pass for `event` on `site`: exactly what
/// [`bwim_filter::filter_event`] uses.
pub fn lowpass_for(event: &Event, site: &Site) -> (f64, usize) {
    let fc = cutoff_hz(&site.filter, site.bridge.length_m(), event.crossing_time_s, event.fs);
    (fc, site.filter.order)
}

/// The header of `event` (stream id, epoch, wall clock and trace left at 0 for the caller).
pub fn event_header(event: &Event, cutoff_hz: f64, order: usize) -> EventHeader {
    EventHeader {
        event_id: event.id,
        first_sample: event.start_sample,
        samples: event.len as u32,
        channels: event.channels as u32,
        sample_rate_hz: event.fs,
        cutoff_hz,
        filter_order: order as u32,
        flags: flags_to_bits(&event.flags),
        ..EventHeader::default()
    }
}

/// The header of the end-of-stream marker after the event `next_id − 1`.
pub fn end_of_stream_header(next_id: u64, channels: u32, fs: f64) -> EventHeader {
    EventHeader {
        event_id: next_id,
        channels,
        sample_rate_hz: fs,
        flags: event_flags::END_OF_STREAM,
        ..EventHeader::default()
    }
}

/// The header of a `GAP` event (no payload, `channels` 0): samples `[from, from + span)` of
/// the stream of `raw` were not searched for vehicles (a restarted filter stage, see
/// `bus/CONTRACT.md`).
pub fn gap_header(id: u64, from: u64, span: u64, raw: &RawHeader) -> EventHeader {
    let wall = if raw.first_sample_wall_ns == 0 {
        0
    } else {
        let back = (raw.first_sample.saturating_sub(from) as f64 / raw.sample_rate_hz * 1e9) as u64;
        raw.first_sample_wall_ns.saturating_sub(back)
    };
    EventHeader {
        event_id: id,
        first_sample: from,
        samples: u32::try_from(span).unwrap_or(u32::MAX),
        channels: 0,
        sample_rate_hz: raw.sample_rate_hz,
        flags: event_flags::GAP,
        stream_id: raw.stream_id,
        epoch: raw.epoch,
        first_sample_wall_ns: wall,
        ..EventHeader::default()
    }
}

/// Value `i` of `event`'s payload (channel-major, as [`Event::data`]), as written on the wire.
#[inline]
pub fn wire_value(event: &Event, i: usize) -> f32 {
    event.data[i] as f32
}

/// The payload of `event` in a buffer (the in-process pipeline; stages write in place).
pub fn wire_values(event: &Event) -> Vec<f32> {
    event.data.iter().map(|v| *v as f32).collect()
}

/// An event window borrowed from a received sample (or from a buffer in-process).
#[derive(Debug, Clone, Copy)]
pub struct EventView<'a> {
    /// The header.
    pub header: &'a EventHeader,
    /// `channels × samples` values, channel-major.
    pub data: &'a [f32],
}

impl<'a> EventView<'a> {
    /// A view after checking the header against its payload and `site_channels`.
    pub fn new(
        header: &'a EventHeader,
        data: &'a [f32],
        site_channels: usize,
    ) -> Result<Self, StageError> {
        let what = || format!("event {}", header.event_id);
        if header.channels as usize != site_channels {
            return Err(StageError::input(
                what(),
                format!("{} channels, the site has {site_channels}", header.channels),
            ));
        }
        if header.samples as usize * header.channels as usize != data.len() {
            return Err(StageError::input(
                what(),
                format!(
                    "{} samples × {} channels announced, payload has {} values",
                    header.samples,
                    header.channels,
                    data.len()
                ),
            ));
        }
        if header.samples == 0 {
            return Err(StageError::input(what(), "the window is empty"));
        }
        if !(header.sample_rate_hz.is_finite() && header.sample_rate_hz > 0.0) {
            return Err(StageError::input(
                what(),
                format!("sample rate {} Hz", header.sample_rate_hz),
            ));
        }
        Ok(EventView { header, data })
    }

    /// Samples per channel.
    pub fn len(&self) -> usize {
        self.header.samples as usize
    }

    /// True for an empty window.
    pub fn is_empty(&self) -> bool {
        self.header.samples == 0
    }

    /// Channels.
    pub fn channels(&self) -> usize {
        self.header.channels as usize
    }

    /// Stream time (s) of the window's first sample.
    pub fn start_time_s(&self) -> f64 {
        self.header.first_sample as f64 / self.header.sample_rate_hz
    }

    /// The window as one f64 vector per channel (the identification's input).
    pub fn channels_f64(&self) -> Vec<Vec<f64>> {
        let n = self.len();
        self.data
            .chunks_exact(n.max(1))
            .map(|c| c.iter().map(|v| f64::from(*v)).collect())
            .collect()
    }

    /// The window as one channel-major f64 buffer.
    pub fn to_f64(&self) -> Vec<f64> {
        self.data.iter().map(|v| f64::from(*v)).collect()
    }

    /// Channels `channels` (indices into the window's, in that order) as one channel-major
    /// f64 buffer.
    pub fn channels_to_f64(&self, channels: &[usize]) -> Vec<f64> {
        let n = self.len();
        channels
            .iter()
            .flat_map(|&c| self.data[c * n..(c + 1) * n].iter().map(|&v| f64::from(v)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_round_trip_every_combination() {
        for m in 0u32..64 {
            let f = EventFlags {
                truncated: m & 1 != 0,
                clipped_start: m & 2 != 0,
                clipped_end: m & 4 != 0,
                gap: m & 8 != 0,
                end_of_stream: m & 16 != 0,
                missing: m & 32 != 0,
                ..EventFlags::default()
            };
            let b = flags_to_bits(&f);
            assert_eq!(b & event_flags::END_OF_STREAM, 0, "never the marker");
            assert_eq!(flags_from_bits(b), f);
        }
    }

    #[test]
    fn view_checks_lengths() {
        let h = EventHeader {
            event_id: 3,
            samples: 4,
            channels: 2,
            sample_rate_hz: 512.0,
            ..EventHeader::default()
        };
        let data = [0.0f32; 8];
        assert!(EventView::new(&h, &data, 2).is_ok());
        assert!(EventView::new(&h, &data[..7], 2).is_err());
        assert!(EventView::new(&h, &data, 3).is_err());
        let v = EventView::new(&h, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0], 2).expect("view");
        assert_eq!(v.channels_f64(), vec![vec![1.0, 2.0, 3.0, 4.0], vec![5.0, 6.0, 7.0, 8.0]]);
        assert_eq!(v.channels_to_f64(&[1]), vec![5.0, 6.0, 7.0, 8.0]);
        assert_eq!(v.channels_to_f64(&[1, 0]), [&v.to_f64()[4..], &v.to_f64()[..4]].concat());
    }
}
