//! The bridge's dominant vibration frequency in a fit's residual.
//!
//! A static influence-line model of a gauge's strain leaves the bridge's vibration under the
//! vehicle in the residual: on the built-in 20 m bridge at 30 m/s on a smooth road about
//! 80 % of a noise-free gauge fit's residual power lies within ±0.5 Hz of one frequency.
//! Fitted as a nuisance ([`crate::fit::Oscillation`]) it no longer hides a light axle's
//! smooth contribution, nor counts as correlated noise in the residual's effective rows.
//!
//! The frequency is the peak of the Hann-windowed periodogram pooled over the signals,
//! P(f) = Σ_j |Σ_n w_n·r_{j,n}·e^{−2πi·f·n/f_r}|² (f_r the rows per second, w the Hann
//! window, which keeps a slow misfit's leakage out of the band): on the rows' resolution
//! f_r/N first, then on a grid eight times finer over the best bin's neighbours, refined by a
//! parabola through the peak and its neighbours. Frequencies in Hz.

/// Grid points per periodogram bin f_r/N.
const OVERSAMPLE: f64 = 8.0;

/// The frequency (Hz) in `band_hz` where the pooled periodogram of `residual` (one row list
/// per signal, `row_rate_hz` rows per second) peaks; `None` for empty rows, a band outside
/// (1.5 periods of the rows, Nyquist), a residual without power there, or a maximum on the
/// band's edge (the power rises beyond the band: no peak inside it).
pub fn dominant_frequency(
    residual: &[Vec<f64>],
    row_rate_hz: f64,
    band_hz: (f64, f64),
) -> Option<f64> {
    let n = residual.iter().map(Vec::len).min()?;
    if n < 8 || row_rate_hz.is_nan() || row_rate_hz <= 0.0 {
        return None;
    }
    let duration = n as f64 / row_rate_hz;
    let lo = band_hz.0.max(1.5 / duration);
    let hi = band_hz.1.min(0.5 * row_rate_hz);
    if hi.is_nan() || lo.is_nan() || hi <= lo {
        return None;
    }
    let hann: Vec<f64> = (0..n)
        .map(|i| {
            let x = std::f64::consts::PI * i as f64 / (n - 1) as f64;
            x.sin().powi(2)
        })
        .collect();
    let windowed: Vec<Vec<f64>> =
        residual.iter().map(|r| r.iter().zip(&hann).map(|(x, w)| x * w).collect()).collect();
    let power = |f: f64| -> f64 {
        let w = 2.0 * std::f64::consts::PI * f / row_rate_hz;
        let (c1, s1) = (w.cos(), w.sin());
        windowed
            .iter()
            .map(|r| {
                // e^{-iwk} by rotation: one complex multiply per row.
                let (mut c, mut s, mut re, mut im) = (1.0, 0.0, 0.0, 0.0);
                for x in r {
                    re += x * c;
                    im -= x * s;
                    (c, s) = (c * c1 - s * s1, s * c1 + c * s1);
                }
                re * re + im * im
            })
            .sum()
    };
    // The bins first, then the finer grid over the best bin's neighbours.
    let bin = row_rate_hz / n as f64;
    let coarse = ((hi - lo) / bin).floor() as usize;
    let (kc, _) =
        (0..=coarse).map(|k| (k, power(lo + k as f64 * bin))).max_by(|a, b| a.1.total_cmp(&b.1))?;
    // A maximum on the band's edge is power rising beyond it (a slow misfit such as a
    // missing axle's bump below the band), not a vibration inside it.
    if kc == 0 || kc == coarse {
        return None;
    }
    let df = bin / OVERSAMPLE;
    let from = (lo + kc as f64 * bin - bin).max(lo);
    let to = (lo + kc as f64 * bin + bin).min(hi);
    let steps = ((to - from) / df).floor() as usize;
    let grid: Vec<(f64, f64)> = (0..=steps)
        .map(|k| {
            let f = from + k as f64 * df;
            (f, power(f))
        })
        .collect();
    let (k, &(f, p)) = grid.iter().enumerate().max_by(|a, b| a.1.1.total_cmp(&b.1.1))?;
    if p.is_nan() || p <= 0.0 {
        return None;
    }
    if k == 0 || k + 1 == grid.len() {
        return Some(f);
    }
    let (a, c) = (grid[k - 1].1, grid[k + 1].1);
    let den = a - 2.0 * p + c;
    let shift = if den < 0.0 { (0.5 * (a - c) / den).clamp(-0.5, 0.5) } else { 0.0 };
    Some(f + shift * df)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A decaying sinusoid on a slow ramp, with another weaker one outside the band: the
    /// frequency to a small fraction of the periodogram's resolution.
    #[test]
    fn the_strongest_vibration_in_the_band_is_found_beside_a_slow_misfit() {
        let fr = 128.0;
        let rows = 300;
        let f0 = 5.83;
        let signals: Vec<Vec<f64>> = (0..3)
            .map(|j| {
                (0..rows)
                    .map(|i| {
                        let t = i as f64 / fr;
                        let amp = (1.0 + j as f64) * (-0.3 * t).exp();
                        amp * (2.0 * std::f64::consts::PI * f0 * t + j as f64).cos()
                            + 4.0 * (t - 1.0)
                            + 0.5 * (2.0 * std::f64::consts::PI * 25.0 * t).sin()
                    })
                    .collect()
            })
            .collect();
        let f = dominant_frequency(&signals, fr, (1.5, 15.0)).expect("a peak");
        let resolution = fr / rows as f64;
        assert!((f - f0).abs() < 0.05 * resolution, "found {f} Hz for {f0} Hz");
        // The 25 Hz component is the peak of a band that holds it.
        let g = dominant_frequency(&signals, fr, (20.0, 40.0)).expect("a peak");
        assert!((g - 25.0).abs() < 0.1 * resolution, "found {g} Hz for 25 Hz");
    }

    /// A smooth bump (a missing axle's response under white noise) has its power below any
    /// band of vibrations: its periodogram falls across the band, and no peak is reported.
    #[test]
    fn a_slow_bump_is_no_vibration() {
        let fr = 128.0;
        let bump: Vec<f64> = (0..400)
            .map(|i| {
                let t = i as f64 / fr - 1.5;
                (-t * t / 0.08).exp()
            })
            .collect();
        assert_eq!(dominant_frequency(&[bump], fr, (1.5, 15.0)), None);
    }

    #[test]
    fn no_frequency_without_rows_power_or_band() {
        assert_eq!(dominant_frequency(&[], 128.0, (1.5, 15.0)), None);
        assert_eq!(dominant_frequency(&[vec![0.0; 200]], 128.0, (1.5, 15.0)), None);
        let ramp: Vec<f64> = (0..200).map(|i| i as f64).collect();
        // A band above Nyquist, and one below 1.5 periods of the 1.56 s of rows.
        assert_eq!(dominant_frequency(std::slice::from_ref(&ramp), 128.0, (70.0, 90.0)), None);
        assert_eq!(dominant_frequency(&[ramp], 128.0, (0.1, 0.9)), None);
    }
}
