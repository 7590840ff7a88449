//! Time lag between two signals by FFT cross-correlation with parabolic sub-sample peak.
//!
//! c[k] = Σ_t a[t] · b[t + k]: if b is a delayed by d samples (b[t] = a[t − d]), c peaks at
//! k = d. Computed as IFFT(conj(A)·B) on zero-padded real FFTs (realfft), searched over
//! `min_lag..=max_lag`, and refined by the vertex of the parabola through the peak and its two
//! neighbours. The FFT plans (twiddle tables) are made once per length and thread and kept.

use std::cell::RefCell;

use realfft::RealFftPlanner;
use realfft::num_complex::Complex;

thread_local! {
    /// realfft's planner keeps every plan it made: a length's twiddles are computed once.
    static PLANNER: RefCell<RealFftPlanner<f64>> = RefCell::new(RealFftPlanner::new());
}

/// Lag (samples, fractional) and the correlation value at it.
pub fn xcorr_lag(a: &[f64], b: &[f64], min_lag: usize, max_lag: usize) -> Option<(f64, f64)> {
    let n = a.len().min(b.len());
    if n < 3 || min_lag > max_lag || max_lag + 2 >= n {
        return None;
    }
    let m = (2 * n).next_power_of_two();
    let (fwd, inv) = PLANNER.with_borrow_mut(|p| (p.plan_fft_forward(m), p.plan_fft_inverse(m)));
    let mut pa = vec![0.0; m];
    pa[..n].copy_from_slice(&a[..n]);
    let mut pb = vec![0.0; m];
    pb[..n].copy_from_slice(&b[..n]);
    let mut sa = fwd.make_output_vec();
    let mut sb = fwd.make_output_vec();
    fwd.process(&mut pa, &mut sa).ok()?;
    fwd.process(&mut pb, &mut sb).ok()?;
    let mut prod: Vec<Complex<f64>> = sa.iter().zip(&sb).map(|(x, y)| x.conj() * y).collect();
    if let Some(first) = prod.first_mut() {
        first.im = 0.0;
    }
    if let Some(last) = prod.last_mut() {
        last.im = 0.0;
    }
    let mut c = inv.make_output_vec();
    inv.process(&mut prod, &mut c).ok()?;
    let lo = min_lag.max(1);
    let hi = max_lag;
    let mut best = lo;
    for k in lo..=hi {
        if c[k] > c[best] {
            best = k;
        }
    }
    let (y0, y1, y2) = (c[best - 1], c[best], c[best + 1]);
    let den = y0 - 2.0 * y1 + y2;
    let frac = if den < 0.0 { (0.5 * (y0 - y2) / den).clamp(-0.5, 0.5) } else { 0.0 };
    Some((best as f64 + frac, y1 / m as f64))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delayed_pulse_lag_is_recovered_to_a_fraction_of_a_sample() {
        let pulse = |t: f64| (-(t / 8.0).powi(2)).exp();
        let a: Vec<f64> = (0..400).map(|i| pulse(i as f64 - 150.0)).collect();
        let b: Vec<f64> = (0..400).map(|i| pulse(i as f64 - 150.0 - 23.3)).collect();
        let (lag, _) = xcorr_lag(&a, &b, 1, 100).expect("lag");
        assert!((lag - 23.3).abs() < 0.05, "{lag}");
    }
}
