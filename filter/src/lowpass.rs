//! Butterworth low-pass as second-order sections and zero-phase forward–backward filtering,
//! equal to scipy's `butter(N, Wn, output='sos', fs=fs)` and `sosfiltfilt(sos, x)`.
//!
//! # Design
//! [`Lowpass::design`] calls sci-rs's `butter_dyn` (the same zpk → bilinear → `zpk2sos` chain as
//! scipy; coefficients agree with scipy to ~1e-16) and keeps the sections with a0 = 1, plus
//! scipy's `sosfilt_zi` (the state of each section at the steady state of a unit step, scaled by
//! the DC gain of the sections before it), computed by sci-rs's `sosfilt_zi_dyn`.
//!
//! # Zero-phase filtering (scipy's `sosfiltfilt`, default `padtype='odd'`, `padlen=None`)
//! - taps: `ntaps = 2·n_sections + 1 − min(#sections with b2 = 0, #sections with a2 = 0)`
//!   (an odd order has one first-order section, so one tap less);
//! - pad length `edge = 3·ntaps`; the signal must be **longer** than `edge`, else
//!   [`FilterError::SignalTooShort`] (scipy raises `ValueError` for the same condition);
//! - odd extension: `ext = [2x₀ − x[edge..1], x, 2x_{n−1} − x[n−2..n−1−edge]]`;
//! - forward pass from state `zi·ext₀`, backward pass from state `zi·y_last`, then the `edge`
//!   samples at each end are dropped.
//!
//! The forward–backward response is |H(f)|², zero phase; at `cutoff_hz` it is −6 dB (the one-way
//! design is −3 dB there). The passes reuse a scratch buffer held by the [`Lowpass`], so
//! filtering allocates only when a longer signal than any before arrives. sci-rs's own
//! `sosfiltfilt_dyn` allocates several vectors per call and panics on short signals; it is used
//! in the tests as a second reference.

use sci_rs::signal::filter::design::{
    DigitalFilter, FilterBandType, FilterOutputType, Sos, butter_dyn,
};
use sci_rs::signal::filter::sosfilt_zi_dyn;

use crate::FilterError;
use crate::biquad::{Biquad, cascade_in_place, cascade_in_place_rev};

/// Highest Butterworth order accepted by [`Lowpass::design`].
pub const MAX_ORDER: usize = 32;

/// A designed Butterworth low-pass with its zero-phase filtering scratch.
///
/// Filtering takes `&mut self` for the scratch buffer: clone one per thread.
#[derive(Debug, Clone)]
pub struct Lowpass {
    order: usize,
    cutoff_hz: f64,
    fs: f64,
    sections: Vec<Biquad>,
    zi: Vec<[f64; 2]>,
    pad_len: usize,
    scratch: Vec<f64>,
}

impl Lowpass {
    /// Designs an `order`-th order Butterworth low-pass with −3 dB point `cutoff_hz` at sample
    /// rate `fs` (Hz). Needs `1 ≤ order ≤ 32` and `0 < cutoff_hz < fs/2`.
    pub fn design(order: usize, cutoff_hz: f64, fs: f64) -> Result<Self, FilterError> {
        if order == 0 || order > MAX_ORDER {
            return Err(FilterError::Design(format!("order must be 1..={MAX_ORDER}, got {order}")));
        }
        if !(fs.is_finite() && fs > 0.0) {
            return Err(FilterError::Design(format!("sample rate must be positive, got {fs} Hz")));
        }
        let wn = 2.0 * cutoff_hz / fs;
        if !(cutoff_hz.is_finite() && wn > 0.0 && wn < 1.0) {
            return Err(FilterError::Design(format!(
                "cut-off must lie in (0, fs/2) = (0, {}) Hz, got {cutoff_hz} Hz",
                0.5 * fs
            )));
        }
        // Normalised frequency, as scipy does with `fs` given: Wn = 2·fc/fs.
        let filter = butter_dyn::<f64>(
            order,
            vec![wn],
            Some(FilterBandType::Lowpass),
            Some(false),
            Some(FilterOutputType::Sos),
            None,
        );
        let DigitalFilter::Sos(sos) = filter else {
            return Err(FilterError::Design("sci-rs returned no second-order sections".into()));
        };
        let mut sos: Vec<Sos<f64>> = sos.sos;
        if sos.is_empty() {
            return Err(FilterError::Design("sci-rs returned no second-order sections".into()));
        }
        sosfilt_zi_dyn::<f64, _, Sos<f64>>(sos.iter_mut());
        let mut sections = Vec::with_capacity(sos.len());
        let mut zi = Vec::with_capacity(sos.len());
        for s in &sos {
            let a0 = s.a[0];
            if a0 == 0.0 || !a0.is_finite() {
                return Err(FilterError::Design(format!("section with a0 = {a0}")));
            }
            let q = Biquad {
                b: [s.b[0] / a0, s.b[1] / a0, s.b[2] / a0],
                a: [s.a[1] / a0, s.a[2] / a0],
            };
            if q.b.iter().chain(q.a.iter()).any(|v| !v.is_finite())
                || !(s.zi0.is_finite() && s.zi1.is_finite())
            {
                return Err(FilterError::Design(format!(
                    "non-finite coefficients for order {order}, cut-off {cutoff_hz} Hz at {fs} Hz"
                )));
            }
            sections.push(q);
            zi.push([s.zi0, s.zi1]);
        }
        let b_zeros = sections.iter().filter(|s| s.b[2] == 0.0).count();
        let a_zeros = sections.iter().filter(|s| s.a[1] == 0.0).count();
        let ntaps = 2 * sections.len() + 1 - b_zeros.min(a_zeros);
        Ok(Lowpass { order, cutoff_hz, fs, sections, zi, pad_len: 3 * ntaps, scratch: Vec::new() })
    }

    /// Butterworth order.
    pub fn order(&self) -> usize {
        self.order
    }

    /// Cut-off (Hz), the −3 dB point of the one-way filter.
    pub fn cutoff_hz(&self) -> f64 {
        self.cutoff_hz
    }

    /// Sample rate (Hz).
    pub fn sample_rate_hz(&self) -> f64 {
        self.fs
    }

    /// The second-order sections (a0 = 1), in cascade order.
    pub fn sections(&self) -> &[Biquad] {
        &self.sections
    }

    /// scipy's `sosfilt_zi`: per section, the state at the steady state of a unit step.
    pub fn steady_state(&self) -> &[[f64; 2]] {
        &self.zi
    }

    /// Edge padding of [`Lowpass::filtfilt`] (samples at each end).
    pub fn pad_len(&self) -> usize {
        self.pad_len
    }

    /// Shortest signal [`Lowpass::filtfilt`] accepts (`pad_len + 1`).
    pub fn min_len(&self) -> usize {
        self.pad_len + 1
    }

    /// Zero-phase filters `x` into `y` (same length), as scipy's `sosfiltfilt(sos, x)`.
    pub fn filtfilt(&mut self, x: &[f64], y: &mut [f64]) -> Result<(), FilterError> {
        if y.len() != x.len() {
            return Err(FilterError::LengthMismatch {
                what: "filtfilt output",
                expected: x.len(),
                got: y.len(),
            });
        }
        let ext = self.load(x)?;
        y.copy_from_slice(ext);
        Ok(())
    }

    /// Zero-phase filters `x` in place.
    pub fn filtfilt_in_place(&mut self, x: &mut [f64]) -> Result<(), FilterError> {
        let ext = self.load(x)?;
        x.copy_from_slice(ext);
        Ok(())
    }

    /// Runs [`zero_phase`] in the scratch buffer held by `self` and returns the filtered
    /// samples (the middle of the scratch buffer).
    fn load(&mut self, x: &[f64]) -> Result<&[f64], FilterError> {
        zero_phase(&self.sections, &self.zi, self.pad_len, x, &mut self.scratch)
    }

    /// Zero-phase filters `x` in `scratch` (grown as needed, never shrunk) and returns the
    /// filtered samples, a slice of it: the same passes as [`Lowpass::filtfilt`], to the bit,
    /// with no buffer of the filter's own, so one design serves any number of threads.
    pub fn filtfilt_shared<'s>(
        &self,
        x: &[f64],
        scratch: &'s mut Vec<f64>,
    ) -> Result<&'s [f64], FilterError> {
        zero_phase(&self.sections, &self.zi, self.pad_len, x, scratch)
    }

    /// Zero-phase filters every channel of a channel-major window (`data[c·len + i]`,
    /// `len = data.len() / channels`) into `out` (same layout).
    pub fn filtfilt_channels(
        &mut self,
        data: &[f64],
        channels: usize,
        out: &mut [f64],
    ) -> Result<(), FilterError> {
        if channels == 0 || !data.len().is_multiple_of(channels) {
            return Err(FilterError::BlockLength { len: data.len(), channels });
        }
        if out.len() != data.len() {
            return Err(FilterError::LengthMismatch {
                what: "filtfilt_channels output",
                expected: data.len(),
                got: out.len(),
            });
        }
        let len = data.len() / channels;
        if len <= self.pad_len {
            return Err(FilterError::SignalTooShort { len, pad_len: self.pad_len });
        }
        for (x, y) in data.chunks_exact(len).zip(out.chunks_exact_mut(len)) {
            self.filtfilt(x, y)?;
        }
        Ok(())
    }
}

/// scipy's `sosfiltfilt` of `x` through `sections` (steady states `zi`, `edge` samples of odd
/// padding at each end) in `scratch`: returns the filtered samples, the middle of it.
fn zero_phase<'s>(
    sections: &[Biquad],
    zi: &[[f64; 2]],
    edge: usize,
    x: &[f64],
    scratch: &'s mut Vec<f64>,
) -> Result<&'s [f64], FilterError> {
    let n = x.len();
    if n <= edge {
        return Err(FilterError::SignalTooShort { len: n, pad_len: edge });
    }
    let total = n + 2 * edge;
    if scratch.len() < total {
        scratch.resize(total, 0.0);
    }
    let ext = &mut scratch[..total];
    // Odd extension (scipy's odd_ext).
    let (x0, xl) = (x[0], x[n - 1]);
    for i in 0..edge {
        ext[i] = 2.0 * x0 - x[edge - i];
        ext[edge + n + i] = 2.0 * xl - x[n - 2 - i];
    }
    ext[edge..edge + n].copy_from_slice(x);
    // One state pair per section (at most MAX_ORDER / 2 + 1 sections).
    let mut buf = [[0.0; 2]; MAX_ORDER / 2 + 1];
    let state = &mut buf[..sections.len()];
    // Forward pass from the steady state of ext[0].
    let e0 = ext[0];
    for (z, zi) in state.iter_mut().zip(zi) {
        *z = [zi[0] * e0, zi[1] * e0];
    }
    cascade_in_place(sections, state, ext);
    // Backward pass from the steady state of the forward output's last sample.
    let y0 = ext[total - 1];
    for (z, zi) in state.iter_mut().zip(zi) {
        *z = [zi[0] * y0, zi[1] * y0];
    }
    cascade_in_place_rev(sections, state, ext);
    Ok(&scratch[edge..edge + n])
}
