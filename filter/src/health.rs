//! Channel health checks of a window of raw samples, and the repair of what is repairable.
//!
//! # Input
//! A window of interleaved f32 microstrain (sample-major: `s0c0 s0c1 … s1c0 …`, the site's
//! channel order), any whole number of frames. Pure: no I/O, no state between windows.
//!
//! # Checks, per channel c over the window's n samples x₀ … x_{n−1} (µε)
//! Let F be the finite samples and b their rest level: the midpoint of the shortest interval
//! holding a fraction `saturation_rest_fraction` of F (the shorth, see `robust`), the quiet
//! level as long as the bridge is quiet for that fraction of the window.
//! - **Non-finite** ([`health_flags::NON_FINITE`]): any NaN or ±Inf sample (counted). They take
//!   no part in the other checks.
//! - **Saturated** ([`health_flags::SATURATED`]): when `min F < max F`, a run of at least
//!   N = `saturation_run_samples` consecutive samples exactly equal to `max F` (or `min F`),
//!   provided that value lies at least `saturation_min_excursion_microstrain` from b; or, if
//!   `full_scale_microstrain` = S is set, any sample with |x| ≥ S. The count is the number of
//!   samples in such runs or at or beyond S. (A constant channel is dead, not saturated.) A
//!   noise-free flat stretch at an extreme, away from the rest level (a lasting offset in
//!   noise-free simulated data), cannot be told from a clip and reads saturated.
//! - **Dead** ([`health_flags::DEAD`]): only if F spans at least `dead_min_window_s` of samples.
//!   Either F is exactly constant, or its trimmed range `R = Q(1 − p) − Q(p)` (Q the empirical
//!   quantile by nearest rank, p = `dead_trim_fraction`) is below the floor
//!   R_f = `dead_range_microstrain` while some other channel's R is at least
//!   `dead_moving_ratio` · R_f.
//! - **Spikes** ([`health_flags::SPIKES`]): a Hampel test. With the rolling median
//!   `μᵢ = median{x_j ∈ F : |j − i| ≤ hᵢ}`, `hᵢ = min(h, i, n − 1 − i)`, h = (w − 1)/2,
//!   w = `spike_window_samples`, and the residual `rᵢ = xᵢ − μᵢ`, sample i is a spike when
//!   `|rᵢ| > max(k·σ, r_min)` (k = `spike_sigmas`, r_min = `spike_min_microstrain`), σ the
//!   noise's MAD-σ from the second differences `dᵢ = x_{i+1} − 2xᵢ + x_{i−1}` (of finite
//!   triples): `σ = 1.4826 · median |dᵢ − median d| / √6` (var d = 6σ² for white noise; a
//!   second difference does not see slopes and barely sees a smooth response's curvature,
//!   so σ is the noise's even during a vehicle; a spike of height a moves three of them, so
//!   spikes do not inflate σ until they are a sixth of the samples). The median follows any
//!   monotone stretch exactly and a one-sided corner (the start of a ramp, a clip) too, so a
//!   fast-rising vehicle response has no residual; at a smooth peak it is biased by about
//!   |x''|·h²/(8 fs²). Since xᵢ is in its own window, |rᵢ| is at most xᵢ's distance to the
//!   median of its neighbours. The window shrinks symmetrically at the ends, so the first and
//!   the last sample are never spikes (they have no neighbour on one side).
//!
//! A report's `flags` are the OR of its channels'. [`repair`] replaces non-finite samples and
//! spikes by linear interpolation between the nearest good samples of the same channel (the
//! nearest one is held at the window's ends; a channel with no good sample becomes 0), so the
//! filter never feeds NaN into a Butterworth filter; saturated and dead channels cannot be
//! repaired and keep their flags. A record computed from a repaired window should carry the
//! report's flags.

use bwim_site::{HealthSettings, Site};

use crate::FilterError;
use crate::robust::shorth;

/// Bits of [`ChannelHealth::flags`] and [`HealthReport::flags`]: which check failed.
pub mod health_flags {
    /// NaN or ±Inf samples.
    pub const NON_FINITE: u32 = 1 << 0;
    /// A run at the channel's extreme value (clipping), or samples at or beyond full scale.
    pub const SATURATED: u32 = 1 << 1;
    /// Flat: exactly constant, or a range below the floor while other channels move.
    pub const DEAD: u32 = 1 << 2;
    /// Isolated outliers from the rolling median.
    pub const SPIKES: u32 = 1 << 3;
    /// Every flag.
    pub const ALL: u32 = NON_FINITE | SATURATED | DEAD | SPIKES;

    /// The names of the flags set in `flags`, in bit order (`non_finite`, `saturated`, `dead`,
    /// `spikes`).
    pub fn names(flags: u32) -> Vec<&'static str> {
        [(NON_FINITE, "non_finite"), (SATURATED, "saturated"), (DEAD, "dead"), (SPIKES, "spikes")]
            .into_iter()
            .filter(|(bit, _)| flags & bit != 0)
            .map(|(_, name)| name)
            .collect()
    }
}

/// What the checks found on one channel.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ChannelHealth {
    /// [`health_flags`] bits of the checks that failed.
    pub flags: u32,
    /// NaN or ±Inf samples.
    pub non_finite: usize,
    /// Samples in saturation runs or at or beyond full scale.
    pub saturated: usize,
    /// Frame indices (within the window) of the spikes, ascending.
    pub spike_samples: Vec<usize>,
    /// Trimmed range R of the finite samples (µε; NaN when there are none).
    pub range_microstrain: f64,
    /// Noise MAD-σ from the second differences (µε; NaN with fewer than three consecutive
    /// finite samples).
    pub noise_sigma_microstrain: f64,
}

impl ChannelHealth {
    /// Number of spikes.
    pub fn spikes(&self) -> usize {
        self.spike_samples.len()
    }
}

/// What the checks found on a window.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HealthReport {
    /// One entry per channel, in the site's order.
    pub per_channel: Vec<ChannelHealth>,
    /// OR of every channel's flags.
    pub flags: u32,
}

impl HealthReport {
    /// True when no check failed.
    pub fn is_healthy(&self) -> bool {
        self.flags == 0
    }

    /// Indices of the channels with any of the bits of `flag` set.
    pub fn channels_with(&self, flag: u32) -> Vec<usize> {
        self.per_channel
            .iter()
            .enumerate()
            .filter(|(_, h)| h.flags & flag != 0)
            .map(|(c, _)| c)
            .collect()
    }
}

/// The health checks of one site's channels (settings and channel count fixed).
#[derive(Debug, Clone)]
pub struct HealthChecker {
    s: HealthSettings,
    channels: usize,
    dead_min_samples: usize,
}

impl HealthChecker {
    /// Checks the settings; `channels` ≥ 1, `sample_rate_hz` positive.
    pub fn new(
        settings: &HealthSettings,
        channels: usize,
        sample_rate_hz: f64,
    ) -> Result<Self, FilterError> {
        settings.validate().map_err(|e| FilterError::Site(e.to_string()))?;
        if channels == 0 {
            return Err(FilterError::Site("health check: needs at least one channel".into()));
        }
        if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
            return Err(FilterError::Site(format!(
                "health check: sample rate must be positive, got {sample_rate_hz}"
            )));
        }
        let dead_min = (settings.dead_min_window_s * sample_rate_hz).ceil();
        Ok(HealthChecker {
            s: settings.clone(),
            channels,
            // At least two samples: one sample is constant by definition.
            dead_min_samples: if dead_min.is_finite() {
                (dead_min as usize).max(2)
            } else {
                usize::MAX
            },
        })
    }

    /// The checker of a site: its `filter.health` settings, channels and sample rate.
    pub fn for_site(site: &Site) -> Result<Self, FilterError> {
        Self::new(&site.filter.health, site.channels.len(), site.sample_rate_hz)
    }

    /// Number of channels.
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Runs every check on a window (see the module docs).
    pub fn check(&self, samples: &[f32]) -> Result<HealthReport, FilterError> {
        let ch = self.channels;
        if !samples.len().is_multiple_of(ch) {
            return Err(FilterError::BlockLength { len: samples.len(), channels: ch });
        }
        let n = samples.len() / ch;
        let mut per_channel = Vec::with_capacity(ch);
        let mut constant = Vec::with_capacity(ch);
        let mut col = Vec::with_capacity(n);
        for c in 0..ch {
            col.clear();
            col.extend(samples.iter().skip(c).step_by(ch).map(|&v| f64::from(v)));
            let (h, is_constant) = self.check_channel(&col);
            per_channel.push(h);
            constant.push(is_constant);
        }
        // Dead: needs every channel's range.
        let moving = self.s.dead_moving_ratio * self.s.dead_range_microstrain;
        let ranges: Vec<f64> = per_channel.iter().map(|h| h.range_microstrain).collect();
        for c in 0..ch {
            let finite = n - per_channel[c].non_finite;
            if finite < self.dead_min_samples {
                continue;
            }
            let others_move = ranges.iter().enumerate().any(|(o, &r)| o != c && r >= moving);
            if constant[c] || (ranges[c] < self.s.dead_range_microstrain && others_move) {
                per_channel[c].flags |= health_flags::DEAD;
            }
        }
        let flags = per_channel.iter().fold(0, |f, h| f | h.flags);
        Ok(HealthReport { per_channel, flags })
    }

    /// Checks a window, then [`repair`]s it: the report and the number of samples replaced.
    pub fn check_and_repair(
        &self,
        samples: &mut [f32],
    ) -> Result<(HealthReport, usize), FilterError> {
        let report = self.check(samples)?;
        let repaired = repair(samples, self.channels, &report)?;
        Ok((report, repaired))
    }

    /// Every check of one channel but the dead test's comparison with the others; also
    /// whether its finite samples are exactly constant (and there are at least two).
    fn check_channel(&self, x: &[f64]) -> (ChannelHealth, bool) {
        let mut h = ChannelHealth {
            range_microstrain: f64::NAN,
            noise_sigma_microstrain: f64::NAN,
            ..ChannelHealth::default()
        };
        let sorted = sorted_finite(x);
        h.non_finite = x.len() - sorted.len();
        if h.non_finite > 0 {
            h.flags |= health_flags::NON_FINITE;
        }
        if sorted.is_empty() {
            return (h, false);
        }
        let nf = sorted.len();
        let (lo, hi) = (sorted[0], sorted[nf - 1]);
        let rest = shorth(&sorted, self.s.saturation_rest_fraction).map_or(lo, |(loc, _)| loc);
        let p = self.s.dead_trim_fraction;
        let q = |f: f64| sorted[((f * (nf - 1) as f64).round() as usize).min(nf - 1)];
        h.range_microstrain = q(1.0 - p) - q(p);
        let constant = lo == hi && nf >= 2;

        // Saturation.
        let mut sat = vec![false; x.len()];
        if lo < hi {
            for extreme in [hi, lo] {
                if (extreme - rest).abs() < self.s.saturation_min_excursion_microstrain {
                    continue;
                }
                let mut i = 0;
                while i < x.len() {
                    if x[i] != extreme {
                        i += 1;
                        continue;
                    }
                    let start = i;
                    while i < x.len() && x[i] == extreme {
                        i += 1;
                    }
                    if i - start >= self.s.saturation_run_samples {
                        sat[start..i].iter_mut().for_each(|s| *s = true);
                    }
                }
            }
        }
        if let Some(full) = self.s.full_scale_microstrain {
            for (s, v) in sat.iter_mut().zip(x) {
                if v.is_finite() && v.abs() >= full {
                    *s = true;
                }
            }
        }
        h.saturated = sat.iter().filter(|&&s| s).count();
        if h.saturated > 0 {
            h.flags |= health_flags::SATURATED;
        }

        // Spikes (Hampel). σ first, so that a sample whose distance to its window's extremes
        // is within the limit is passed without its median: the median lies between them, so
        // |xᵢ − μᵢ| cannot exceed that distance (floating-point subtraction is monotone).
        let mut d: Vec<i64> = x
            .windows(3)
            .map(|t| t[2] - 2.0 * t[1] + t[0])
            .filter(|v| v.is_finite())
            .map(key)
            .collect();
        let d_med = median_of_keys(&mut d);
        let mut dev: Vec<i64> = d.iter().map(|&k| key((value_of(k) - d_med).abs())).collect();
        let sigma = 1.4826 * median_of_keys(&mut dev) / 6f64.sqrt();
        h.noise_sigma_microstrain = sigma;
        // With no σ (fewer than three consecutive finite samples) the floor alone decides.
        let limit = (self.s.spike_sigmas * sigma).max(self.s.spike_min_microstrain);
        let half = self.s.spike_window_samples / 2;
        let n = x.len();
        let mut win = Vec::with_capacity(self.s.spike_window_samples);
        for i in 0..n {
            let xi = x[i];
            if !xi.is_finite() {
                continue;
            }
            let hw = half.min(i).min(n - 1 - i);
            let around = &x[i - hw..=i + hw];
            // Plain comparisons: NaN never moves the extremes, ±∞ only widens them (the exact
            // test below then decides).
            let (mut lo, mut hi) = (xi, xi);
            for &v in around {
                if v < lo {
                    lo = v;
                }
                if v > hi {
                    hi = v;
                }
            }
            if (xi - lo).max(hi - xi) <= limit {
                continue;
            }
            win.clear();
            win.extend(around.iter().copied().filter(|v| v.is_finite()).map(key));
            if (xi - median_of_keys(&mut win)).abs() > limit {
                h.spike_samples.push(i);
            }
        }
        if !h.spike_samples.is_empty() {
            h.flags |= health_flags::SPIKES;
        }
        (h, constant)
    }
}

/// `f64::total_cmp`'s order as an integer order: the sign-magnitude bits flipped to two's
/// complement, as `total_cmp` does (its own inverse: it keeps the sign bit). Sorts and
/// selections on the keys compare without a closure, and equal keys are equal bits, so an
/// unstable sort gives the stable one's result.
fn flip(b: i64) -> i64 {
    b ^ ((((b >> 63) as u64) >> 1) as i64)
}

/// The key of `x` in [`f64::total_cmp`]'s order (see [`flip`]).
fn key(x: f64) -> i64 {
    flip(x.to_bits() as i64)
}

/// The value of a [`key`].
fn value_of(k: i64) -> f64 {
    f64::from_bits(flip(k) as u64)
}

/// The finite values of `x`, ascending.
fn sorted_finite(x: &[f64]) -> Vec<f64> {
    let mut keys: Vec<i64> = x.iter().copied().filter(|v| v.is_finite()).map(key).collect();
    keys.sort_unstable();
    keys.into_iter().map(value_of).collect()
}

/// Median of the values of `keys` (mean of the two middle ones for an even count; NaN if
/// empty), by selection (O(n), the keys reordered): the values of the middle ranks of the
/// sorted values.
fn median_of_keys(keys: &mut [i64]) -> f64 {
    let n = keys.len();
    if n == 0 {
        return f64::NAN;
    }
    let (below, mid, _) = keys.select_nth_unstable(n / 2);
    let mid = value_of(*mid);
    if n % 2 == 1 {
        return mid;
    }
    let lower = below.iter().max().map_or(mid, |&k| value_of(k));
    0.5 * (lower + mid)
}

/// Replaces every non-finite sample and every spike of `report` (which must come from this
/// window) by linear interpolation between the nearest good samples of its channel (the nearest
/// one held at the ends; 0 when the channel has none). Returns the number of samples replaced.
pub fn repair(
    samples: &mut [f32],
    channels: usize,
    report: &HealthReport,
) -> Result<usize, FilterError> {
    if channels == 0 || !samples.len().is_multiple_of(channels) {
        return Err(FilterError::BlockLength { len: samples.len(), channels });
    }
    if report.per_channel.len() != channels {
        return Err(FilterError::LengthMismatch {
            what: "health report channels",
            expected: channels,
            got: report.per_channel.len(),
        });
    }
    let n = samples.len() / channels;
    let mut repaired = 0;
    let mut bad = vec![false; n];
    for (c, h) in report.per_channel.iter().enumerate() {
        bad.iter_mut().for_each(|b| *b = false);
        for (i, b) in bad.iter_mut().enumerate() {
            *b = !samples[i * channels + c].is_finite();
        }
        for &i in &h.spike_samples {
            if i >= n {
                return Err(FilterError::LengthMismatch {
                    what: "health report spike index (window frames)",
                    expected: n,
                    got: i + 1,
                });
            }
            bad[i] = true;
        }
        let mut i = 0;
        while i < n {
            if !bad[i] {
                i += 1;
                continue;
            }
            let start = i;
            while i < n && bad[i] {
                i += 1;
            }
            // Bad run start..i, good samples (if any) at start − 1 and i.
            let left = start.checked_sub(1).map(|j| f64::from(samples[j * channels + c]));
            let right = (i < n).then(|| f64::from(samples[i * channels + c]));
            for j in start..i {
                let v = match (left, right) {
                    (Some(a), Some(b)) => {
                        let t = (j + 1 - start) as f64 / (i + 1 - start) as f64;
                        a + t * (b - a)
                    }
                    (Some(a), None) => a,
                    (None, Some(b)) => b,
                    (None, None) => 0.0,
                };
                samples[j * channels + c] = v as f32;
            }
            repaired += i - start;
        }
    }
    Ok(repaired)
}

#[cfg(test)]
mod tests {
    use super::health_flags::{DEAD, NON_FINITE, SATURATED, SPIKES};
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    const FS: f64 = 512.0;
    const CHANNELS: usize = 4;
    const NOISE: f64 = 0.1;

    /// The key-based sort and median give the values of a stable `total_cmp` sort, signed
    /// zeros, infinities and repeats included, for odd and even counts (the sort keeps the
    /// finite values only).
    #[test]
    fn sort_and_median_follow_total_cmp() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let normal = Normal::new(0.0, 3.0).expect("a valid normal");
        for n in [1usize, 2, 3, 4, 5, 10, 11, 257] {
            let mut v: Vec<f64> = (0..n).map(|_| normal.sample(&mut rng)).collect();
            v[0] = -0.0;
            if n > 2 {
                v[1] = 0.0;
                v[2] = f64::NEG_INFINITY;
            }
            if n > 4 {
                v[3] = v[4];
            }
            let mut want = v.clone();
            want.sort_by(f64::total_cmp);
            // −∞ is not finite: `sorted_finite` leaves it out.
            let finite: Vec<f64> = want.iter().copied().filter(|x| x.is_finite()).collect();
            let bits = |x: &[f64]| x.iter().map(|y| y.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&sorted_finite(&v)), bits(&finite), "n = {n}");
            let m = if n % 2 == 1 { want[n / 2] } else { 0.5 * (want[n / 2 - 1] + want[n / 2]) };
            let mut keys: Vec<i64> = v.iter().map(|&x| key(x)).collect();
            assert_eq!(median_of_keys(&mut keys).to_bits(), m.to_bits(), "n = {n}");
        }
        assert!(median_of_keys(&mut []).is_nan());
    }

    /// Truth and a noisy copy of a simulated-looking 4 s window: a smooth bump per channel
    /// (a vehicle's response: peak at 2 s, σ_t 0.3 s, amplitudes of a lightly loaded to a
    /// heavily loaded girder) plus Gaussian noise of σ = 0.1 µε.
    fn window(seed: u64) -> (Vec<f64>, Vec<f32>) {
        let n = (4.0 * FS) as usize;
        let amp = [50.0, 120.0, 80.0, 15.0];
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let noise = Normal::new(0.0, NOISE).expect("valid σ");
        let mut truth = Vec::with_capacity(n * CHANNELS);
        let mut noisy = Vec::with_capacity(n * CHANNELS);
        for i in 0..n {
            let t = i as f64 / FS;
            for a in amp {
                let v = 3.0 + a * (-0.5 * ((t - 2.0) / 0.3f64).powi(2)).exp();
                truth.push(v);
                noisy.push((v + noise.sample(&mut rng)) as f32);
            }
        }
        (truth, noisy)
    }

    fn checker() -> HealthChecker {
        HealthChecker::new(&HealthSettings::default(), CHANNELS, FS).expect("valid settings")
    }

    fn flags_of(r: &HealthReport) -> Vec<u32> {
        r.per_channel.iter().map(|h| h.flags).collect()
    }

    #[test]
    fn a_clean_window_raises_no_flag() {
        for seed in 0..5 {
            let (_, x) = window(seed);
            let r = checker().check(&x).expect("whole frames");
            assert_eq!(flags_of(&r), vec![0; CHANNELS], "seed {seed}: {r:?}");
            assert!(r.is_healthy());
            for h in &r.per_channel {
                // The noise σ, barely raised by the bump's curvature (MAD of 2046 correlated
                // second differences: a few percent of sampling spread).
                let s = h.noise_sigma_microstrain;
                assert!((s / NOISE - 1.0).abs() < 0.15, "{s}");
            }
        }
    }

    #[test]
    fn non_finite_samples_are_flagged_on_their_channel_counted_and_repaired() {
        let (truth, mut x) = window(7);
        let n = x.len() / CHANNELS;
        let c = 1;
        let bad =
            [(10, f32::NAN), (500, f32::INFINITY), (501, f32::NEG_INFINITY), (1024, f32::NAN)];
        for (i, v) in bad {
            x[i * CHANNELS + c] = v;
        }
        x[(n - 1) * CHANNELS + c] = f32::NAN; // at the end: held from the last good sample
        let (r, repaired) = checker().check_and_repair(&mut x).expect("whole frames");
        let mut expect = vec![0; CHANNELS];
        expect[c] = NON_FINITE;
        assert_eq!(flags_of(&r), expect, "{r:?}");
        assert_eq!(r.per_channel[c].non_finite, bad.len() + 1);
        assert_eq!(repaired, bad.len() + 1);
        assert_eq!(r.channels_with(NON_FINITE), vec![c]);
        assert_eq!(health_flags::names(r.flags), vec!["non_finite"]);
        for (i, (&v, &t)) in x.iter().zip(&truth).enumerate() {
            assert!(v.is_finite(), "sample {i}");
            // Noise of σ = 0.1 µε: every repaired (and untouched) sample within 6 σ of truth.
            assert!((f64::from(v) - t).abs() < 6.0 * NOISE, "sample {i}: {v} vs {t}");
        }
    }

    #[test]
    fn a_clipped_channel_is_saturated() {
        let (_, mut x) = window(3);
        let c = 2;
        let clip = 60.0f32; // the 83 µε peak of channel 2 clipped at 60 µε
        for v in x.iter_mut().skip(c).step_by(CHANNELS) {
            *v = v.min(clip);
        }
        let r = checker().check(&x).expect("whole frames");
        let mut expect = vec![0; CHANNELS];
        expect[c] = SATURATED;
        assert_eq!(flags_of(&r), expect, "{r:?}");
        // 3 + 80·exp(−½u²) ≥ 60 for |u| ≤ 0.8234: 2·0.8234·0.3 s·512 Hz ≈ 253 samples.
        let sat = r.per_channel[c].saturated;
        assert!((245..=260).contains(&sat), "{sat}");

        // A known full scale flags samples beyond it without any run.
        let s = HealthSettings { full_scale_microstrain: Some(100.0), ..HealthSettings::default() };
        let (_, y) = window(3);
        let r = HealthChecker::new(&s, CHANNELS, FS).expect("valid").check(&y).expect("frames");
        assert_eq!(r.channels_with(SATURATED), vec![1], "{r:?}"); // only the 123 µε channel
        assert!(r.per_channel[1].saturated > 100);
    }

    #[test]
    fn a_constant_or_flat_channel_is_dead() {
        let (_, mut x) = window(4);
        for v in x.iter_mut().skip(3).step_by(CHANNELS) {
            *v = 12.5;
        }
        let r = checker().check(&x).expect("whole frames");
        assert_eq!(flags_of(&r), vec![0, 0, 0, DEAD], "{r:?}");

        // Flat but not constant: the converter's own noise (0.002 µε) while the others move.
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let tiny = Normal::new(0.0, 0.002).expect("valid σ");
        for v in x.iter_mut().skip(3).step_by(CHANNELS) {
            *v = (-4.0 + tiny.sample(&mut rng)) as f32;
        }
        let r = checker().check(&x).expect("whole frames");
        assert_eq!(flags_of(&r), vec![0, 0, 0, DEAD], "{r:?}");

        // Every channel that flat: nothing moves, so only exact constants would be dead.
        let all_flat: Vec<f32> =
            (0..x.len()).map(|_| (1.0 + tiny.sample(&mut rng)) as f32).collect();
        assert!(checker().check(&all_flat).expect("frames").is_healthy());

        // Shorter than dead_min_window_s: a constant channel is not judged.
        let short = &x[..(0.5 * FS) as usize * CHANNELS];
        let mut short = short.to_vec();
        for v in short.iter_mut().skip(3).step_by(CHANNELS) {
            *v = 12.5;
        }
        assert_eq!(checker().check(&short).expect("frames").flags & DEAD, 0);
    }

    #[test]
    fn spikes_are_counted_and_repaired() {
        let (truth, mut x) = window(5);
        let c = 0;
        let at = [40, 300, 700, 1000, 1030, 1500, 2000];
        for (k, &i) in at.iter().enumerate() {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            x[i * CHANNELS + c] += sign * (5.0 + 10.0 * k as f32);
        }
        // A two-sample spike on the same channel (two of its samples).
        x[1200 * CHANNELS + c] += 20.0;
        x[1201 * CHANNELS + c] += 18.0;
        let (r, repaired) = checker().check_and_repair(&mut x).expect("whole frames");
        let mut expect = vec![0; CHANNELS];
        expect[c] = SPIKES;
        assert_eq!(flags_of(&r), expect, "{r:?}");
        let mut want: Vec<usize> = at.to_vec();
        want.extend([1200, 1201]);
        want.sort_unstable();
        assert_eq!(r.per_channel[c].spike_samples, want);
        assert_eq!(r.per_channel[c].spikes(), 9);
        assert_eq!(repaired, 9);
        for &i in &want {
            let (v, t) = (f64::from(x[i * CHANNELS + c]), truth[i * CHANNELS + c]);
            assert!((v - t).abs() < 6.0 * NOISE, "sample {i}: {v} vs {t}");
        }
        // Repair leaves the window healthy.
        assert!(checker().check(&x).expect("frames").is_healthy());
    }

    #[test]
    fn a_large_fast_vehicle_peak_is_not_a_spike() {
        // 300 µε rising from nothing in about 0.1 s (σ_t = 0.05 s): a heavy axle at speed on a
        // short span, far steeper than the cases above, with and without noise. Its curvature
        // leaves 0.23 µε at the apex (½·|x''|/fs² for the median of 5). Channel 1: a ramp at
        // 4000 µε/s (8 µε per sample) to a lasting offset of 200 µε (a parked load), noisy.
        let n = (3.0 * FS) as usize;
        for noise in [0.0, NOISE] {
            let mut rng = ChaCha8Rng::seed_from_u64(11);
            let dist = Normal::new(0.0, noise).expect("valid σ");
            let ramp_noise = Normal::new(0.0, NOISE).expect("valid σ");
            let x: Vec<f32> = (0..n)
                .flat_map(|i| {
                    let t = i as f64 / FS;
                    let peak = 300.0 * (-0.5 * ((t - 1.5) / 0.05f64).powi(2)).exp();
                    let ramp = (4000.0 * (t - 1.0)).clamp(0.0, 200.0);
                    [peak + dist.sample(&mut rng), ramp + ramp_noise.sample(&mut rng)]
                })
                .map(|v| v as f32)
                .collect();
            let r = HealthChecker::new(&HealthSettings::default(), 2, FS)
                .expect("valid")
                .check(&x)
                .expect("frames");
            assert!(r.is_healthy(), "noise {noise}: {r:?}");
        }
    }

    #[test]
    fn bad_shapes_are_errors_not_panics() {
        let c = checker();
        assert!(matches!(c.check(&[0.0; 5]), Err(FilterError::BlockLength { .. })));
        assert!(c.check(&[]).expect("empty window").is_healthy());
        let all_nan = vec![f32::NAN; 4 * CHANNELS];
        let mut w = all_nan.clone();
        let (r, k) = c.check_and_repair(&mut w).expect("frames");
        assert_eq!(r.flags, NON_FINITE);
        assert_eq!(k, all_nan.len());
        assert!(w.iter().all(|&v| v == 0.0));
        assert!(HealthChecker::new(&HealthSettings::default(), 0, FS).is_err());
        assert!(HealthChecker::new(&HealthSettings::default(), 1, f64::NAN).is_err());
        let bad = HealthSettings { spike_window_samples: 4, ..HealthSettings::default() };
        assert!(HealthChecker::new(&bad, 1, FS).is_err());
        let other = HealthReport { per_channel: vec![ChannelHealth::default()], flags: 0 };
        assert!(repair(&mut [0.0; 8], CHANNELS, &other).is_err());
        assert!(repair(&mut [0.0; 8], 0, &other).is_err());
    }
}
