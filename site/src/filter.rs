//! Settings of the filter stage: the low-pass filter of event windows and the event detector.
//!
//! Owned by the filter library (`bwim-filter`); every default here is a setting. Strains are in
//! microstrain (µε), times in seconds, frequencies in Hz.

use serde::{Deserialize, Serialize};

use crate::{Site, SiteError};

/// How the low-pass cut-off is chosen for an event.
///
/// The cut-off is the `Wn` of the one-way Butterworth design (its −3 dB point); the zero-phase
/// forward–backward filter is −6 dB there. Whatever the rule, the result is clamped to
/// `[FilterSettings::min_cutoff_hz, FilterSettings::max_cutoff_ratio · fs]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "rule")]
pub enum CutoffRule {
    /// He et al.: f_p = multiplier · v_e / (2 · L_bridge), v_e = (L_bridge + truck_length_max_m) / T,
    /// T the time the event's vehicle takes to cross.
    Paper {
        /// The factor (12 in the paper).
        multiplier: f64,
        /// Upper bound of a truck's length (m; 8.6 in the paper).
        truck_length_max_m: f64,
    },
    /// A fixed cut-off (Hz).
    Fixed {
        /// Cut-off frequency (Hz).
        hz: f64,
    },
}

impl Default for CutoffRule {
    fn default() -> Self {
        CutoffRule::Paper { multiplier: 12.0, truck_length_max_m: 8.6 }
    }
}

/// Low-pass filter of event windows (zero-phase Butterworth).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FilterSettings {
    /// Butterworth order (of the one-way filter; forward–backward doubles the attenuation).
    /// Default 4.
    pub order: usize,
    /// Cut-off rule. Default: the paper's rule with multiplier 12 and an 8.6 m truck.
    pub cutoff: CutoffRule,
    /// Lowest cut-off the rule may give (Hz). Default 0.1 Hz.
    pub min_cutoff_hz: f64,
    /// Highest cut-off the rule may give, as a fraction of the sample rate (must be below the
    /// Nyquist fraction 0.5). Default 0.45.
    pub max_cutoff_ratio: f64,
    /// Channel health checks of a window of raw samples (non-finite, saturated, dead, spikes):
    /// the `[filter.health]` table. Default: [`HealthSettings::default`].
    #[serde(default)]
    pub health: HealthSettings,
}

impl Default for FilterSettings {
    fn default() -> Self {
        FilterSettings {
            order: 4,
            cutoff: CutoffRule::default(),
            min_cutoff_hz: 0.1,
            max_cutoff_ratio: 0.45,
            health: HealthSettings::default(),
        }
    }
}

impl FilterSettings {
    pub(crate) fn validate(&self) -> Result<(), SiteError> {
        if self.order == 0 || self.order > 16 {
            return Err(SiteError::invalid(
                "filter.order",
                format!("must be 1..=16, got {}", self.order),
            ));
        }
        match &self.cutoff {
            CutoffRule::Paper { multiplier, truck_length_max_m } => {
                if !(multiplier.is_finite() && *multiplier > 0.0) {
                    return Err(SiteError::invalid("filter.cutoff.multiplier", "must be positive"));
                }
                if !(truck_length_max_m.is_finite() && *truck_length_max_m >= 0.0) {
                    return Err(SiteError::invalid(
                        "filter.cutoff.truck_length_max_m",
                        "must be non-negative",
                    ));
                }
            }
            CutoffRule::Fixed { hz } => {
                if !(hz.is_finite() && *hz > 0.0) {
                    return Err(SiteError::invalid("filter.cutoff.hz", "must be positive"));
                }
            }
        }
        if !(self.min_cutoff_hz.is_finite() && self.min_cutoff_hz > 0.0) {
            return Err(SiteError::invalid(
                "filter.min_cutoff_hz",
                format!("must be positive, got {}", self.min_cutoff_hz),
            ));
        }
        if !(self.max_cutoff_ratio > 0.0 && self.max_cutoff_ratio < 0.5) {
            return Err(SiteError::invalid(
                "filter.max_cutoff_ratio",
                format!("must lie in (0, 0.5), got {}", self.max_cutoff_ratio),
            ));
        }
        self.health.validate()
    }
}

/// Thresholds of the channel health checks (`bwim-filter`'s `health` module), the
/// `[filter.health]` table.
///
/// Each check looks at one window of one channel's samples (µε). The defaults are argued from
/// what a working strain-gauge channel cannot do (repeat one value at a rail, stay flat while
/// its neighbours move, jump alone by many noise σ for a sample or two) and from the bridge
/// responses it must not mistake for a fault (smooth peaks of tens to hundreds of µε lasting
/// tenths of a second or more), not from one data set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HealthSettings {
    /// A run of at least this many consecutive samples exactly equal to the channel's window
    /// maximum (or minimum) is a saturated (clipped) channel. A working channel with noise of
    /// at least one ADC step repeats a value with probability well below ½ per sample, so
    /// eight equal samples at the window's extreme, where the signal is rarely found at all,
    /// do not occur by chance; a smooth peak stays within one ADC step of its apex for a few
    /// samples only (about `2·√(2q/|x''|)·fs`: 2–3 samples for a 100 µε peak of 1 s at 512 Hz
    /// and q = 0.01 µε). At least 2. Default 8.
    pub saturation_run_samples: usize,
    /// The run must lie at least this far (µε) from the channel's rest level over the window
    /// (see `saturation_rest_fraction`): a DAQ's range is set to hold the largest vehicles above the working level, so a rail
    /// within this of the working level cannot be a clip of a vehicle's response, while a
    /// quiet, coarsely quantised or slowly drifting channel may sit on its extreme code for
    /// many samples. Non-negative. Default 20 µε.
    pub saturation_min_excursion_microstrain: f64,
    /// The rest level of a channel is the midpoint of the shortest interval holding this
    /// fraction of its finite samples in the window (the shorth): the bridge's quiet level as
    /// long as it is quiet for this fraction of the window, however long a vehicle occupies
    /// the rest (a median would move into a vehicle's response that fills most of an event
    /// window, and the exactly constant quiet stretch of coarsely quantised or noise-free data
    /// would then look like a rail). A clip lasting longer than this fraction becomes the rest
    /// level and is found only by `full_scale_microstrain`. In (0, 1]. Default 0.25.
    pub saturation_rest_fraction: f64,
    /// The channel's full scale (µε), if known: any sample with |x| at or beyond it is
    /// saturated, whatever the run. Default none (the DAQ's range is not in the site file;
    /// the run test above needs no knowledge of it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub full_scale_microstrain: Option<f64>,
    /// A channel whose robust range over the window (between its `dead_trim_fraction` and
    /// `1 − dead_trim_fraction` quantiles) is below this (µε), while another channel's is at
    /// least `dead_moving_ratio` times it, is dead (flat). The noise of a working gauge and
    /// amplifier at BWIM bandwidths is at least about 0.05 µε RMS, a central 98 % range of at
    /// least 4.65 σ ≈ 0.23 µε, ten times this floor; an open or shorted input, or a stuck
    /// converter, reads the converter's own noise or nothing. Positive. Default 0.02 µε.
    pub dead_range_microstrain: f64,
    /// Fraction of samples trimmed from each end before the range of the dead test, so that a
    /// few spikes (up to this fraction) do not make a dead channel look alive. In [0, 0.5).
    /// Default 0.01.
    pub dead_trim_fraction: f64,
    /// The range test flags a channel only while another channel's range is at least this
    /// multiple of `dead_range_microstrain` (the system shows at least a working gauge's noise,
    /// so the floor means something); an exactly constant channel is dead regardless. At least
    /// 1. Default 10.
    pub dead_moving_ratio: f64,
    /// Both dead tests need at least this much time of finite samples in the window (s):
    /// over a second a working channel shows hundreds of independent noise samples, while a
    /// few samples may legitimately fall within one ADC step. Non-negative. Default 1 s.
    pub dead_min_window_s: f64,
    /// Length (samples, odd) of the rolling median of the spike test. A median of w samples
    /// passes runs of up to (w − 1)/2 outliers as spikes, follows any monotone stretch exactly
    /// (a fast-rising vehicle response leaves no residual) and is biased at a smooth peak by
    /// only about |x''|·(w − 1)²/(32 fs²) (0.03 µε for a 300 µε peak of σ_t = 0.15 s at
    /// 512 Hz). At a sharp corner where the slope changes by Δs the residual is about
    /// |Δs|·(w − 1)/(4 fs), which is why the window stays short. Odd, 3..=63. Default 5.
    pub spike_window_samples: usize,
    /// A sample is a spike when it differs from the rolling median by more than this many
    /// noise σ (the MAD-σ of the channel's second differences over the window, / √6). The
    /// residual is at most the sample's distance to the median of its neighbours, of σ about
    /// 1.15 σ for w = 5, so 6 σ is beyond 5 of its σ: below about 3e-7 per sample for
    /// Gaussian noise, a false spike in a few percent of windows of 10⁵ samples (over
    /// 3 minutes at 512 Hz) at worst, and in practice far fewer (the floor below, and the
    /// residual is usually much smaller than that bound). Positive. Default 6.
    pub spike_sigmas: f64,
    /// ... and by more than this (µε). The robust σ is zero on noise-free or coarsely quantised
    /// samples, where a residual of one ADC step or of a peak's curvature is no spike; and a
    /// one-sample spike of a µε moves the event's low-passed signal (cut-off a few Hz at a
    /// few hundred Hz sampling) by about a·2f_c/f_s ≈ 0.01 µε, negligible next to vehicle
    /// responses of tens of µε. Non-negative. Default 1 µε.
    pub spike_min_microstrain: f64,
}

impl Default for HealthSettings {
    fn default() -> Self {
        HealthSettings {
            saturation_run_samples: 8,
            saturation_min_excursion_microstrain: 20.0,
            saturation_rest_fraction: 0.25,
            full_scale_microstrain: None,
            dead_range_microstrain: 0.02,
            dead_trim_fraction: 0.01,
            dead_moving_ratio: 10.0,
            dead_min_window_s: 1.0,
            spike_window_samples: 5,
            spike_sigmas: 6.0,
            spike_min_microstrain: 1.0,
        }
    }
}

impl HealthSettings {
    /// Checks every threshold; the error names the field (`filter.health.…`).
    pub fn validate(&self) -> Result<(), SiteError> {
        let f = |k: &str| format!("filter.health.{k}");
        if self.saturation_run_samples < 2 {
            return Err(SiteError::invalid(
                f("saturation_run_samples"),
                format!("must be at least 2, got {}", self.saturation_run_samples),
            ));
        }
        if let Some(fs) = self.full_scale_microstrain
            && !(fs.is_finite() && fs > 0.0)
        {
            return Err(SiteError::invalid(
                f("full_scale_microstrain"),
                format!("must be positive, got {fs}"),
            ));
        }
        for (name, v) in [
            ("saturation_min_excursion_microstrain", self.saturation_min_excursion_microstrain),
            ("dead_min_window_s", self.dead_min_window_s),
            ("spike_min_microstrain", self.spike_min_microstrain),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SiteError::invalid(f(name), format!("must be non-negative, got {v}")));
            }
        }
        for (name, v) in [
            ("dead_range_microstrain", self.dead_range_microstrain),
            ("spike_sigmas", self.spike_sigmas),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SiteError::invalid(f(name), format!("must be positive, got {v}")));
            }
        }
        if !(self.saturation_rest_fraction > 0.0 && self.saturation_rest_fraction <= 1.0) {
            return Err(SiteError::invalid(
                f("saturation_rest_fraction"),
                format!("must lie in (0, 1], got {}", self.saturation_rest_fraction),
            ));
        }
        if !(self.dead_trim_fraction >= 0.0 && self.dead_trim_fraction < 0.5) {
            return Err(SiteError::invalid(
                f("dead_trim_fraction"),
                format!("must lie in [0, 0.5), got {}", self.dead_trim_fraction),
            ));
        }
        if !(self.dead_moving_ratio.is_finite() && self.dead_moving_ratio >= 1.0) {
            return Err(SiteError::invalid(
                f("dead_moving_ratio"),
                format!("must be finite and at least 1, got {}", self.dead_moving_ratio),
            ));
        }
        let w = self.spike_window_samples;
        if !(3..=63).contains(&w) || w.is_multiple_of(2) {
            return Err(SiteError::invalid(
                f("spike_window_samples"),
                format!("must be odd, 3..=63, got {w}"),
            ));
        }
        Ok(())
    }
}

/// Which sign of the trigger signal is a vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum TriggerPolarity {
    /// Positive excursions (sagging at the trigger gauges: the usual simply supported case).
    Positive,
    /// Negative excursions (e.g. gauges over an interior support).
    Negative,
    /// Either sign (the magnitude is compared with the thresholds).
    #[default]
    Both,
}

/// Baseline tracking and event detection on the raw stream.
///
/// The detector removes a per-channel baseline (an exponential average of samples that are
/// `baseline_guard_s` old and lie outside events and their guard times, extrapolated with the
/// channel's drift rate), sums the trigger
/// channels with their weights, optionally low-passes that sum causally, and opens an event when
/// it exceeds `max(k_on · σ, on_floor_microstrain)`; σ is a running robust noise estimate of the
/// trigger signal. The event stays open until the signal has stayed below
/// `max(k_off · σ, off_floor_microstrain)` for `settle_s`. Baseline and σ start from a robust
/// estimate over the first `warmup_s` of the stream, through which the detector then runs, so
/// vehicles at the very start are events too (flagged `startup`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DetectionSettings {
    /// Channels summed (with `trigger_weights`) into the trigger signal; empty = every lane's
    /// weighing channels (each once, weight 1).
    pub trigger_channels: Vec<String>,
    /// Weights of the trigger channels (default 1 each).
    pub trigger_weights: Option<Vec<f64>>,
    /// Which sign of the trigger signal is a vehicle: events open and close on its magnitude
    /// (so a vehicle of either sign stays out of the baseline), and only those whose peak of
    /// this sign exceeds the on threshold are emitted. Default `both`.
    pub polarity: TriggerPolarity,
    /// Margin kept before the trigger (s). Default 1 s.
    pub pre_trigger_s: f64,
    /// Margin kept after the last sample above the off threshold (s). Default 1 s.
    pub post_trigger_s: f64,
    /// Longest event (s); a longer one is closed and flagged truncated (never shorter than the
    /// two margins plus two samples). Default 60 s.
    pub max_event_s: f64,
    /// The event closes only after the trigger signal has stayed below the off threshold this
    /// long (s); vehicles closer than this merge into one event. Default 0.5 s.
    pub settle_s: f64,
    /// On threshold in units of the noise σ of the trigger signal. Default 6.
    pub k_on: f64,
    /// Off threshold in units of σ (≤ `k_on`). Default 3.
    pub k_off: f64,
    /// Lowest on threshold (µε of the trigger signal). Default 1 µε.
    pub on_floor_microstrain: f64,
    /// Lowest off threshold (µε of the trigger signal, ≤ `on_floor_microstrain`). Default 0.5 µε.
    pub off_floor_microstrain: f64,
    /// Time constant of the baseline's exponential average (s); a drift of rate r is followed
    /// with a lag of about r · (τ + baseline_guard_s). Default 10 s.
    pub baseline_time_constant_s: f64,
    /// Time constant (s) of a second, slower average; the two averages' difference gives each
    /// channel's drift rate, with which the baseline is extrapolated past the guard delay and
    /// through events (so a drifting gauge neither lags nor holds an event open). Must exceed
    /// `baseline_time_constant_s`; 0 = no drift-rate term. Default 30 s.
    pub baseline_trend_time_constant_s: f64,
    /// Samples enter the baseline and the noise estimate this long after they arrive, and not
    /// before this long after an event's end (s): the approach of a vehicle before its trigger
    /// and its tail never move the baseline. Default 2 s.
    pub baseline_guard_s: f64,
    /// Time constant of the noise estimate (s). Default 30 s.
    pub noise_time_constant_s: f64,
    /// Each squared trigger sample is clipped at (noise_clip · max(σ, σ_floor))² before it
    /// enters the noise estimate (σ_floor = `on_floor_microstrain / k_on`, below which σ does not
    /// change the on threshold), so passing vehicles below the trigger barely move it (and a
    /// start-up window busy throughout keeps the samples within noise_clip · σ of its level).
    /// Default 4.
    pub noise_clip: f64,
    /// The noise σ may grow by at most this factor per second (≥ 1 bound on its growth rate,
    /// whatever the samples; it may fall freely). Default 2.
    pub noise_max_growth_per_s: f64,
    /// Start-up window (s): the first samples of a stream (and after a gap longer than
    /// `gap_reset_s`) are buffered this long; the baseline of every channel and the noise σ
    /// are then estimated robustly from the quiet part of the window (a first guess from the
    /// densest `startup_quiet_fraction` of the trigger signal, then the samples the detector's
    /// own rules leave outside events, their margins and guard), and the window is run through
    /// the detector with these estimates, so a vehicle in it, or one already on the bridge
    /// when the stream starts, is an event (flagged `startup`). A stream or a gap ending
    /// earlier ends the window there. Longer is more robust (more quiet time to find, better σ)
    /// but delays the first events by as much. Default 10 s.
    pub warmup_s: f64,
    /// Fraction of the start-up window's samples, the densest ones of the trigger signal, taken
    /// as the first guess of the quiet level and σ (the shortest interval holding that
    /// fraction); the detector's own rules (thresholds, margins, guard) then decide which
    /// samples of the window are quiet. The first guess holds while the bridge's quiet noise is
    /// the densest part of more than this fraction of the window; lower tolerates busier
    /// starts, with a noisier first guess. In (0, 1); default 0.25.
    pub startup_quiet_fraction: f64,
    /// Weight of the start-up σ in the running noise estimate, as seconds of later samples
    /// (at most the quiet samples it came from). It is an in-sample estimate (the window's
    /// baselines were fitted to the same samples), so it lacks the baseline tracking error
    /// (guard delay, drift before its rate is known) that later samples show; a small weight
    /// lets them take over within seconds. Default 1 s.
    pub startup_noise_weight_s: f64,
    /// Least quiet time (s) in the start-up window for its estimate by the detector's rules;
    /// with less (a window busy throughout) σ stays at the first guess, on the safe (high)
    /// side. Default 1 s.
    pub startup_min_quiet_s: f64,
    /// Cut-off of the causal Butterworth low-pass of the trigger signal (Hz, below fs/2);
    /// 0 = none. Default 5 Hz.
    pub trigger_lowpass_hz: f64,
    /// Order of that low-pass. Default 2.
    pub trigger_lowpass_order: usize,
    /// The crossing time is the duration over which the trigger signal stays above
    /// `l = max(crossing_fraction · peak, off threshold)` around its peak, divided by
    /// (1 − l/peak) (exact for a triangular response). Default 0.02.
    pub crossing_fraction: f64,
    /// A sample whose magnitude exceeds this (µε) is treated as missing, like NaN. Default 1e5.
    pub valid_limit_microstrain: f64,
    /// A gap in the stream longer than this (s) resets the baseline and noise estimate (a
    /// shorter one keeps them). Default 10 s.
    pub gap_reset_s: f64,
    /// An event whose trigger signal stays above the on threshold and within a band of
    /// ±`stationary_band`·peak (at least ± the off threshold) for this long (s) is flagged
    /// `stationary`: a load stood still on the bridge (a vehicle stopped in a jam, or a gauge
    /// stuck), so speed, axles and weights, which assume a moving vehicle, are doubtful. A
    /// vehicle moving at 1 m/s changes the signal by several per cent of its peak per second.
    /// 0 = no check. Default 3 s.
    pub stationary_s: f64,
    /// Half-width of the band of `stationary_s`, as a fraction of the event's peak. Default
    /// 0.02.
    pub stationary_band: f64,
}

impl Default for DetectionSettings {
    fn default() -> Self {
        DetectionSettings {
            trigger_channels: Vec::new(),
            trigger_weights: None,
            polarity: TriggerPolarity::default(),
            pre_trigger_s: 1.0,
            post_trigger_s: 1.0,
            max_event_s: 60.0,
            settle_s: 0.5,
            k_on: 6.0,
            k_off: 3.0,
            on_floor_microstrain: 1.0,
            off_floor_microstrain: 0.5,
            baseline_time_constant_s: 10.0,
            baseline_trend_time_constant_s: 30.0,
            baseline_guard_s: 2.0,
            noise_time_constant_s: 30.0,
            noise_clip: 4.0,
            noise_max_growth_per_s: 2.0,
            warmup_s: 10.0,
            startup_quiet_fraction: 0.25,
            startup_noise_weight_s: 1.0,
            startup_min_quiet_s: 1.0,
            trigger_lowpass_hz: 5.0,
            trigger_lowpass_order: 2,
            crossing_fraction: 0.02,
            valid_limit_microstrain: 1e5,
            gap_reset_s: 10.0,
            stationary_s: 3.0,
            stationary_band: 0.02,
        }
    }
}

impl DetectionSettings {
    pub(crate) fn validate(&self, site: &Site) -> Result<(), SiteError> {
        for (k, name) in self.trigger_channels.iter().enumerate() {
            if site.channel_index(name).is_none() {
                return Err(SiteError::invalid(
                    format!("detection.trigger_channels[{k}]"),
                    format!("no channel named {name:?}"),
                ));
            }
        }
        if let Some(w) = &self.trigger_weights {
            if w.len() != self.trigger_channels.len() {
                return Err(SiteError::invalid(
                    "detection.trigger_weights",
                    "needs one weight per trigger channel",
                ));
            }
            if w.iter().any(|v| !v.is_finite()) {
                return Err(SiteError::invalid("detection.trigger_weights", "must be finite"));
            }
        }
        for (name, v) in [
            ("pre_trigger_s", self.pre_trigger_s),
            ("post_trigger_s", self.post_trigger_s),
            ("max_event_s", self.max_event_s),
            ("settle_s", self.settle_s),
            ("k_off", self.k_off),
            ("off_floor_microstrain", self.off_floor_microstrain),
            ("baseline_guard_s", self.baseline_guard_s),
            ("warmup_s", self.warmup_s),
            ("startup_noise_weight_s", self.startup_noise_weight_s),
            ("startup_min_quiet_s", self.startup_min_quiet_s),
            ("trigger_lowpass_hz", self.trigger_lowpass_hz),
            ("baseline_trend_time_constant_s", self.baseline_trend_time_constant_s),
            ("gap_reset_s", self.gap_reset_s),
            ("stationary_s", self.stationary_s),
            ("stationary_band", self.stationary_band),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SiteError::invalid(
                    format!("detection.{name}"),
                    format!("must be non-negative, got {v}"),
                ));
            }
        }
        for (name, v) in [
            ("max_event_s", self.max_event_s),
            ("k_on", self.k_on),
            ("on_floor_microstrain", self.on_floor_microstrain),
            ("baseline_time_constant_s", self.baseline_time_constant_s),
            ("noise_time_constant_s", self.noise_time_constant_s),
            ("noise_clip", self.noise_clip),
            ("valid_limit_microstrain", self.valid_limit_microstrain),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SiteError::invalid(
                    format!("detection.{name}"),
                    format!("must be positive, got {v}"),
                ));
            }
        }
        if !(self.noise_max_growth_per_s.is_finite() && self.noise_max_growth_per_s > 1.0) {
            return Err(SiteError::invalid(
                "detection.noise_max_growth_per_s",
                format!("must be finite and above 1, got {}", self.noise_max_growth_per_s),
            ));
        }
        if !(self.startup_quiet_fraction > 0.0 && self.startup_quiet_fraction < 1.0) {
            return Err(SiteError::invalid(
                "detection.startup_quiet_fraction",
                format!("must lie in (0, 1), got {}", self.startup_quiet_fraction),
            ));
        }
        if self.baseline_trend_time_constant_s > 0.0
            && self.baseline_trend_time_constant_s <= self.baseline_time_constant_s
        {
            return Err(SiteError::invalid(
                "detection.baseline_trend_time_constant_s",
                "must exceed baseline_time_constant_s (or be 0: no drift-rate term)",
            ));
        }
        if self.k_off > self.k_on {
            return Err(SiteError::invalid("detection.k_off", "must not exceed k_on"));
        }
        if self.off_floor_microstrain > self.on_floor_microstrain {
            return Err(SiteError::invalid(
                "detection.off_floor_microstrain",
                "must not exceed on_floor_microstrain",
            ));
        }
        if self.trigger_lowpass_hz > 0.0 {
            if self.trigger_lowpass_hz >= 0.5 * site.sample_rate_hz {
                return Err(SiteError::invalid(
                    "detection.trigger_lowpass_hz",
                    format!(
                        "must be below fs/2 = {} Hz (0 = no low-pass), got {}",
                        0.5 * site.sample_rate_hz,
                        self.trigger_lowpass_hz
                    ),
                ));
            }
            if self.trigger_lowpass_order == 0 || self.trigger_lowpass_order > 16 {
                return Err(SiteError::invalid(
                    "detection.trigger_lowpass_order",
                    format!("must be 1..=16, got {}", self.trigger_lowpass_order),
                ));
            }
        }
        if !(self.crossing_fraction > 0.0 && self.crossing_fraction < 1.0) {
            return Err(SiteError::invalid(
                "detection.crossing_fraction",
                format!("must lie in (0, 1), got {}", self.crossing_fraction),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::Site;
    use crate::tests::paper_site_toml;

    fn with(extra: &str) -> Result<Site, crate::SiteError> {
        Site::from_toml_str(&format!("{}{extra}", paper_site_toml()))
    }

    #[test]
    fn defaults_are_valid_and_round_trip() {
        let site = with("[detection]\npolarity = \"positive\"\nk_on = 8.0\n").expect("valid");
        assert_eq!(site.detection.polarity, super::TriggerPolarity::Positive);
        assert_eq!(site.detection.k_on, 8.0);
        assert_eq!(site.filter.max_cutoff_ratio, 0.45);
        assert_eq!(site.filter.health, super::HealthSettings::default());
        let again =
            Site::from_toml_str(&site.to_toml_string().expect("serialise")).expect("reparse");
        assert_eq!(site, again);
    }

    #[test]
    fn health_settings_parse_under_filter_and_round_trip() {
        let site = with("[filter.health]\nfull_scale_microstrain = 2500.0\nspike_sigmas = 8.0\n")
            .expect("valid");
        assert_eq!(site.filter.health.full_scale_microstrain, Some(2500.0));
        assert_eq!(site.filter.health.spike_sigmas, 8.0);
        assert_eq!(site.filter.health.saturation_run_samples, 8);
        let again =
            Site::from_toml_str(&site.to_toml_string().expect("serialise")).expect("reparse");
        assert_eq!(site, again);
        let e = with("[filter.health]\nspike_k = 3.0\n").expect_err("unknown key").to_string();
        assert!(e.contains("spike_k"), "{e}");
    }

    #[test]
    fn bad_detection_settings_are_named() {
        for (extra, field) in [
            ("[detection]\nk_off = 9.0\n", "detection.k_off"),
            ("[detection]\ntrigger_lowpass_hz = 256.0\n", "detection.trigger_lowpass_hz"),
            ("[detection]\ncrossing_fraction = 1.0\n", "detection.crossing_fraction"),
            (
                "[detection]\nbaseline_trend_time_constant_s = 5.0\n",
                "detection.baseline_trend_time_constant_s",
            ),
            ("[detection]\nnoise_clip = 0.0\n", "detection.noise_clip"),
            ("[detection]\nnoise_max_growth_per_s = 1.0\n", "detection.noise_max_growth_per_s"),
            ("[detection]\nstartup_quiet_fraction = 0.0\n", "detection.startup_quiet_fraction"),
            ("[detection]\nstartup_quiet_fraction = 1.0\n", "detection.startup_quiet_fraction"),
            ("[detection]\nwarmup_s = -1.0\n", "detection.warmup_s"),
            ("[detection]\nstartup_noise_weight_s = -1.0\n", "detection.startup_noise_weight_s"),
            ("[detection]\nstartup_min_quiet_s = -1.0\n", "detection.startup_min_quiet_s"),
            ("[filter]\nmax_cutoff_ratio = 0.5\n", "filter.max_cutoff_ratio"),
            ("[filter]\nmin_cutoff_hz = -1.0\n", "filter.min_cutoff_hz"),
            (
                "[filter.health]\nsaturation_run_samples = 1\n",
                "filter.health.saturation_run_samples",
            ),
            (
                "[filter.health]\nfull_scale_microstrain = 0.0\n",
                "filter.health.full_scale_microstrain",
            ),
            (
                "[filter.health]\ndead_range_microstrain = 0.0\n",
                "filter.health.dead_range_microstrain",
            ),
            ("[filter.health]\ndead_trim_fraction = 0.5\n", "filter.health.dead_trim_fraction"),
            (
                "[filter.health]\nsaturation_rest_fraction = 0.0\n",
                "filter.health.saturation_rest_fraction",
            ),
            ("[filter.health]\ndead_moving_ratio = 0.5\n", "filter.health.dead_moving_ratio"),
            ("[filter.health]\ndead_min_window_s = -1.0\n", "filter.health.dead_min_window_s"),
            ("[filter.health]\nspike_window_samples = 4\n", "filter.health.spike_window_samples"),
            ("[filter.health]\nspike_window_samples = 65\n", "filter.health.spike_window_samples"),
            ("[filter.health]\nspike_sigmas = nan\n", "filter.health.spike_sigmas"),
            (
                "[filter.health]\nspike_min_microstrain = -1.0\n",
                "filter.health.spike_min_microstrain",
            ),
            (
                "[filter.health]\nsaturation_min_excursion_microstrain = inf\n",
                "filter.health.saturation_min_excursion_microstrain",
            ),
        ] {
            let e = with(extra).expect_err(field).to_string();
            assert!(e.contains(field), "{e}");
        }
    }
}
