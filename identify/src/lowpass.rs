//! Zero-phase Butterworth low-pass (scipy `butter` + `sosfiltfilt`), the filter stage's own
//! [`bwim_filter::Lowpass`] (sci-rs's design, scipy's passes, checked against scipy there).
//!
//! The identification filters its data and its models with the same [`Lowpass`], so a fitted
//! model sees exactly the distortion the data saw. sosfiltfilt pads by odd reflection of
//! 3·(2·sections + 1) samples and rejects shorter signals: [`Lowpass::apply`] says so.

use crate::IdentifyError;

/// A designed low-pass filter. `&self` filtering: one design serves every thread.
#[derive(Debug, Clone)]
pub struct Lowpass {
    inner: bwim_filter::Lowpass,
}

impl Lowpass {
    /// Designs an `order`-th order Butterworth low-pass at `cutoff_hz` (at most 0.95 of the
    /// Nyquist frequency) for rate `fs_hz`.
    pub fn new(order: usize, cutoff_hz: f64, fs_hz: f64) -> Result<Self, IdentifyError> {
        let nyq = 0.5 * fs_hz;
        if !(cutoff_hz.is_finite() && cutoff_hz > 0.0 && order > 0) {
            return Err(IdentifyError::Numerics(format!(
                "low-pass needs a positive cut-off and order, got {cutoff_hz} Hz, order {order}"
            )));
        }
        let wn = cutoff_hz.min(0.95 * nyq);
        let inner = bwim_filter::Lowpass::design(order, wn, fs_hz)
            .map_err(|e| IdentifyError::Numerics(format!("low-pass design: {e}")))?;
        Ok(Lowpass { inner })
    }

    /// The cut-off (Hz).
    pub fn cutoff_hz(&self) -> f64 {
        self.inner.cutoff_hz()
    }

    /// Shortest signal the filter accepts.
    pub fn min_len(&self) -> usize {
        self.inner.min_len()
    }

    /// Filters forward and backward.
    pub fn apply(&self, x: &[f64]) -> Result<Vec<f64>, IdentifyError> {
        if x.len() < self.min_len() {
            return Err(IdentifyError::Window(format!(
                "{} samples are too few for the low-pass (needs {})",
                x.len(),
                self.min_len()
            )));
        }
        let mut buf = Vec::new();
        self.inner
            .filtfilt_shared(x, &mut buf)
            .map_err(|e| IdentifyError::Numerics(format!("low-pass: {e}")))?;
        let edge = self.inner.pad_len();
        buf.truncate(edge + x.len());
        buf.drain(..edge);
        Ok(buf)
    }

    /// Standard deviation gain for white noise: sqrt(Σ h²) of the zero-phase impulse response.
    pub fn white_noise_gain(&self, len: usize) -> Result<f64, IdentifyError> {
        let n = len.max(self.min_len()).max(64);
        let mut imp = vec![0.0; n];
        imp[n / 2] = 1.0;
        let h = self.apply(&imp)?;
        Ok(h.iter().map(|v| v * v).sum::<f64>().sqrt())
    }
}
