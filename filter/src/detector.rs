//! Event detection on a continuous multi-channel stream.
//!
//! # Input
//! Blocks of interleaved f32 microstrain (sample-major: `s0c0 s0c1 … s1c0 …`, the site's channel
//! order), of any whole number of frames, each with the stream index of its first sample.
//! A block must start where the previous one ended; a later start is a **gap** (reported in
//! [`BlockReport::gap`], an open event is closed and flagged `gap`, the pre-trigger history is
//! forgotten; a gap longer than `gap_reset_s` also restarts the baseline and noise estimate
//! with a new start-up window); an earlier start is refused with [`FilterError::BlockOverlap`] and changes nothing.
//! A value that is NaN, ±Inf or beyond `valid_limit_microstrain` in magnitude is **missing**:
//! it never enters the baseline or the noise estimate, the trigger holds the channel's last
//! valid value, and events fill and count it.
//!
//! # Start-up window
//! The first `warmup_s` of a stream (and after a gap reset) are buffered, not processed. When
//! the window is full (or a gap or [`EventDetector::flush`] ends it), every channel's baseline
//! and the noise σ are estimated from its quiet part (see `startup`: a shorth first guess, then
//! the quiet set by the detector's own rules below), the baseline and noise estimators start
//! from them, and the buffered frames are run through the steps below like any others. A
//! vehicle in the window, or one already on the bridge at the first sample, is thus an event;
//! events triggered in the window are flagged `startup`. No sample of the window enters the
//! estimators a second time (`feed_from` starts at its end), and the window's σ weighs at most
//! `startup_noise_weight_s` of samples in the noise estimate. Events of the window come out
//! when it ends (up to `warmup_s` late).
//!
//! # Per sample n (µε throughout)
//! 1. Trigger signal `s[n] = Σ_k w_k (x_k[n] − b_k)` over the trigger channels whose baseline is
//!    started (`b_k` the channel's baseline), then, if `trigger_lowpass_hz > 0`, a causal
//!    Butterworth low-pass, started at the steady state of 0 (the trigger's level on a quiet
//!    bridge: started at its first input instead, one sample's noise, unfiltered, sat on the
//!    output for a few samples and, where the low-pass makes the trigger's own σ small — a fast
//!    sample rate — opened noise events at the start of every stream). Events open and
//!    close on `d[n] = |s[n]|`, whatever the polarity, so that a vehicle of either sign is kept
//!    out of the baseline; `polarity` then decides which events are emitted: with `positive`
//!    (`negative`) only those where `s` (`−s`) exceeds the on threshold. Suppressed events use
//!    no id.
//! 2. **Baseline and noise** learn from the sample `m = n − G` (G = `baseline_guard_s`·fs),
//!    read from a ring buffer, if no event is open and `m` is not before `feed_from`; an event
//!    that closes at `end` sets `feed_from = end + G`. So nothing between `G` before a trigger
//!    and `G` after an event's end ever enters them: the baseline follows slow drift but not
//!    vehicles. It is extrapolated to sample n with each channel's drift rate (from a fast and
//!    a slow average), which removes the averaging and guard lags and carries the drift through
//!    events. See `baseline` and `noise` for the estimators. An event's `baseline` is this
//!    extrapolation at its trigger sample, removed as a constant from the whole window.
//! 3. **Trigger**, when idle and armed: `d[n] > on = max(k_on·σ, on_floor)`. The event starts `pre_trigger_s` earlier (clipped to
//!    the stream start, the last gap and the previous event's end: flag `clipped_start`); σ,
//!    `on`, `off = max(k_off·σ, off_floor)` and the baselines are frozen for the event.
//! 4. **Open**: every sample with `d ≥ off` is *active*. The event closes once the last active
//!    sample `a` is `max(settle, post)` samples old; its window ends at `a + 1 + post`. Vehicles
//!    closer than the settle time thus merge into one event.
//! 5. **Maximum length**: when the window reaches `max_event_s`, the event closes there. If the
//!    signal had settled (only the post margin was missing) it is flagged `clipped_end`;
//!    otherwise it is flagged `truncated` and the baseline is **re-acquired**: each channel's
//!    baseline becomes the mean of its last `max(G, 1)` samples, so a lasting offset (a parked
//!    vehicle, a gauge step) does not hold the detector open forever; triggering resumes after
//!    the settle time. The next event is flagged `rebaselined`.
//!
//! 6. **Stationary load**: an event whose trigger signal stays at or above `on` and within
//!    ± max(`stationary_band`·peak, `off`) of one value for `stationary_s` is flagged
//!    `stationary` (a vehicle stopped on the bridge: the moving-load methods downstream do not
//!    hold). The band is anchored at the first sample of the run, so the run's range is at most
//!    twice the band.
//!
//! Everything depends on the samples alone, never on where blocks begin: any block size gives
//! bit-identical events. Buffers (the pre-trigger ring, the open event's samples up to the
//! maximum length, the start-up window) are allocated in [`EventDetector::new`]; `push_block`
//! allocates only the events it emits.
//!
//! The **crossing time** of an event is `T_l / (1 − l/peak)`: `T_l` the duration of the run of
//! samples around the peak of `d` where `d ≥ l`, with the level `l = max(f·peak, off)`
//! (`f` = `crossing_fraction`, `off` the off threshold, so noise cannot split the run). It is
//! exact for a triangular response (one axle on a simply supported span, any apex position);
//! for a truck with a light front axle it is shorter (about −6 % for a 35/142/142 kN truck at
//! f = 0.02, as its front axle alone stays below the level for a while). When vehicles merge,
//! it is the crossing of the one with the highest peak, if the signal dips below `l` between
//! them.

use bwim_site::{Site, TriggerPolarity};

use crate::baseline::Baseline;
use crate::noise::Noise;
use crate::startup::{Startup, StartupRules};
use crate::{Event, EventFlags, FilterError, HealthChecker, Lowpass, Sosfilt, health_flags};

/// A jump forward in the stream's sample index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Gap {
    /// The sample index the detector expected.
    pub expected: u64,
    /// The index the block started at instead.
    pub got: u64,
}

impl Gap {
    /// Samples missing.
    pub fn missing_samples(&self) -> u64 {
        self.got - self.expected
    }
}

/// What [`EventDetector::push_block`] noticed besides events.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BlockReport {
    /// The block did not start where the previous one ended.
    pub gap: Option<Gap>,
}

#[derive(Debug, Clone, Copy)]
struct Open {
    start: u64,
    trigger: u64,
    last_active: u64,
    sigma: f64,
    on: f64,
    off: f64,
    clipped_start: bool,
    startup: bool,
}

/// Streaming event detector for one site.
#[derive(Debug, Clone)]
pub struct EventDetector {
    // Configuration.
    channels: usize,
    fs: f64,
    trig_idx: Vec<usize>,
    trig_w: Vec<f64>,
    polarity: TriggerPolarity,
    pre: u64,
    post: u64,
    settle: u64,
    max_len: u64,
    guard: u64,
    gap_reset: u64,
    stationary: u64,
    stationary_band: f64,
    k_on: f64,
    k_off: f64,
    on_floor: f64,
    off_floor: f64,
    valid_limit: f32,
    crossing_fraction: f64,
    health: HealthChecker,
    // Stream state.
    next: Option<u64>,
    history_start: u64,
    ring_len: usize,
    ring_raw: Vec<f32>,
    ring_trig: Vec<f64>,
    slot: usize,
    baseline: Baseline,
    held: Vec<f64>,
    held_ok: Vec<bool>,
    noise: Noise,
    lowpass: Option<Sosfilt>,
    lp_primed: bool,
    feed_from: u64,
    armed_at: u64,
    open: Option<Open>,
    ev_raw: Vec<f32>,
    ev_trig: Vec<f64>,
    ev_baseline: Vec<f64>,
    prev_end: u64,
    next_id: u64,
    /// The baseline was re-acquired since the last event (flag `rebaselined` on the next).
    rebaselined: bool,
    // Start-up window.
    startup: Startup,
    in_startup: bool,
    /// Events triggered before this sample are flagged `startup`.
    startup_end: u64,
    /// Samples the start-up σ weighs in the noise estimate (at most).
    startup_noise_weight: u64,
}

fn samples(seconds: f64, fs: f64) -> u64 {
    (seconds * fs).round().max(0.0) as u64
}

#[inline(always)]
fn directed(p: TriggerPolarity, s: f64) -> f64 {
    match p {
        TriggerPolarity::Positive => s,
        TriggerPolarity::Negative => -s,
        TriggerPolarity::Both => s.abs(),
    }
}

impl EventDetector {
    /// The longest window an event can have (samples per channel): `detection.max_event_s`,
    /// at least the two margins plus two samples. An event's window holds at most this many
    /// samples of every channel.
    pub fn max_window_samples(&self) -> u64 {
        self.max_len
    }

    /// A detector for `site` (validated here), its settings from `site.detection`.
    pub fn new(site: &Site) -> Result<Self, FilterError> {
        site.validate().map_err(|e| FilterError::Site(e.to_string()))?;
        let d = &site.detection;
        let fs = site.sample_rate_hz;
        let channels = site.channels.len();
        let (names, weights): (Vec<String>, Vec<f64>) = if d.trigger_channels.is_empty() {
            let mut names: Vec<String> = Vec::new();
            for lane in &site.lanes {
                for n in &lane.weigh_channels {
                    if !names.contains(n) {
                        names.push(n.clone());
                    }
                }
            }
            let w = vec![1.0; names.len()];
            (names, w)
        } else {
            let w =
                d.trigger_weights.clone().unwrap_or_else(|| vec![1.0; d.trigger_channels.len()]);
            (d.trigger_channels.clone(), w)
        };
        let mut trig_idx = Vec::with_capacity(names.len());
        for n in &names {
            let i = site
                .channel_index(n)
                .ok_or_else(|| FilterError::Site(format!("no channel named {n:?}")))?;
            trig_idx.push(i);
        }
        if weights.iter().all(|w| *w == 0.0) {
            return Err(FilterError::Site("detection: every trigger weight is zero".into()));
        }
        let pre = samples(d.pre_trigger_s, fs);
        let post = samples(d.post_trigger_s, fs);
        let settle = samples(d.settle_s, fs).max(1);
        let max_len = samples(d.max_event_s, fs).max(pre + post + 2);
        let guard = samples(d.baseline_guard_s, fs);
        let warmup = usize::try_from(samples(d.warmup_s, fs).max(1))
            .map_err(|_| FilterError::Site("detection.warmup_s is too long".into()))?;
        // Below this σ the on threshold is at its floor.
        let sigma_floor = d.on_floor_microstrain / d.k_on;
        let lowpass = if d.trigger_lowpass_hz > 0.0 {
            Some(Sosfilt::new(&Lowpass::design(d.trigger_lowpass_order, d.trigger_lowpass_hz, fs)?))
        } else {
            None
        };
        let ring_len = (pre.max(guard) + 1) as usize;
        let max_len_us = usize::try_from(max_len)
            .map_err(|_| FilterError::Site("detection.max_event_s is too long".into()))?;
        let k = trig_idx.len();
        let as_usize = |n: u64| usize::try_from(n).unwrap_or(usize::MAX);
        let rules = StartupRules {
            valid_limit: d.valid_limit_microstrain as f32,
            fraction: d.startup_quiet_fraction,
            clip: d.noise_clip,
            sigma_floor,
            k_on: d.k_on,
            on_floor: d.on_floor_microstrain,
            k_off: d.k_off,
            off_floor: d.off_floor_microstrain,
            pre: as_usize(pre),
            post: as_usize(post),
            hold: as_usize(settle.max(post)),
            guard: as_usize(guard),
            min_quiet: as_usize(samples(d.startup_min_quiet_s, fs)),
        };
        let startup = Startup::new(warmup, channels, k, rules, lowpass.clone());
        let health = HealthChecker::for_site(site)?;
        Ok(EventDetector {
            health,
            channels,
            fs,
            trig_idx,
            trig_w: weights,
            polarity: d.polarity,
            pre,
            post,
            settle,
            max_len,
            guard,
            gap_reset: samples(d.gap_reset_s, fs),
            stationary: samples(d.stationary_s, fs),
            stationary_band: d.stationary_band,
            k_on: d.k_on,
            k_off: d.k_off,
            on_floor: d.on_floor_microstrain,
            off_floor: d.off_floor_microstrain,
            valid_limit: d.valid_limit_microstrain as f32,
            crossing_fraction: d.crossing_fraction,
            next: None,
            history_start: 0,
            ring_len,
            ring_raw: vec![f32::NAN; ring_len * channels],
            ring_trig: vec![f64::NAN; ring_len],
            slot: 0,
            baseline: Baseline::new(
                channels,
                d.baseline_time_constant_s,
                d.baseline_trend_time_constant_s,
                fs,
            ),
            held: vec![0.0; k],
            held_ok: vec![false; k],
            noise: Noise::new(
                d.noise_time_constant_s,
                fs,
                d.noise_clip,
                sigma_floor,
                d.noise_max_growth_per_s,
            ),
            lowpass,
            lp_primed: false,
            feed_from: 0,
            armed_at: 0,
            open: None,
            ev_raw: Vec::with_capacity(max_len_us * channels),
            ev_trig: Vec::with_capacity(max_len_us),
            ev_baseline: vec![0.0; channels],
            prev_end: 0,
            next_id: 0,
            rebaselined: false,
            startup,
            in_startup: false,
            startup_end: 0,
            startup_noise_weight: samples(d.startup_noise_weight_s, fs),
        })
    }

    /// Channels per frame.
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Sample rate (Hz).
    pub fn sample_rate_hz(&self) -> f64 {
        self.fs
    }

    /// Indices (site channel order) and weights of the trigger channels.
    pub fn trigger_channels(&self) -> (&[usize], &[f64]) {
        (&self.trig_idx, &self.trig_w)
    }

    /// Numbers the next event `id` (the events after it `id + 1`, …): a restarted filter
    /// stage continues the ids of the one before it.
    pub fn set_next_id(&mut self, id: u64) {
        self.next_id = id;
    }

    /// The id the next event will get.
    pub fn next_id(&self) -> u64 {
        self.next_id
    }

    /// The sample index the next block must start at (None before the first block).
    pub fn next_sample(&self) -> Option<u64> {
        self.next
    }

    /// Current noise σ of the trigger signal (µε), once the start-up window has ended.
    pub fn noise_sigma(&self) -> Option<f64> {
        self.noise.ready().then(|| self.noise.sigma())
    }

    /// Baseline of channel `c` (µε) at the next sample, once started (after the start-up
    /// window).
    pub fn baseline(&self, c: usize) -> Option<f64> {
        let n = self.next.unwrap_or(0);
        (c < self.channels && self.baseline.count[c] > 0).then(|| self.baseline.at(c, n))
    }

    /// True while an event is open.
    pub fn is_open(&self) -> bool {
        self.open.is_some()
    }

    /// Processes one block of interleaved samples starting at stream index `first_sample`;
    /// events that close in it are appended to `out`.
    pub fn push_block(
        &mut self,
        first_sample: u64,
        block: &[f32],
        out: &mut Vec<Event>,
    ) -> Result<BlockReport, FilterError> {
        let c = self.channels;
        if !block.len().is_multiple_of(c) {
            return Err(FilterError::BlockLength { len: block.len(), channels: c });
        }
        let frames = (block.len() / c) as u64;
        if first_sample.checked_add(frames).is_none() {
            return Err(FilterError::BlockLength { len: block.len(), channels: c });
        }
        let mut report = BlockReport::default();
        match self.next {
            Some(e) if first_sample < e => {
                return Err(FilterError::BlockOverlap { expected: e, got: first_sample });
            }
            Some(e) if first_sample > e => {
                report.gap = Some(Gap { expected: e, got: first_sample });
                self.on_gap(e, first_sample, out);
            }
            Some(_) => {}
            None => self.start_stream(first_sample),
        }
        if frames == 0 {
            return Ok(report);
        }
        let mut n = first_sample;
        for frame in block.chunks_exact(c) {
            if self.in_startup {
                self.startup.push(frame, &self.trig_idx, &self.trig_w);
                if self.startup.is_full() {
                    self.finish_startup(out);
                }
            } else {
                self.step(n, frame, out);
            }
            n += 1;
        }
        self.next = Some(n);
        Ok(report)
    }

    /// Ends the stream: an open event is closed (flag `end_of_stream`) and emitted, and the
    /// detector is ready for a new stream (event ids continue).
    pub fn flush(&mut self, out: &mut Vec<Event>) {
        if self.in_startup && self.startup.len() > 0 {
            self.finish_startup(out);
        }
        if let (Some(o), Some(end)) = (self.open.take(), self.next) {
            let flags = EventFlags {
                end_of_stream: true,
                clipped_end: o.last_active + 1 + self.post > end,
                ..EventFlags::default()
            };
            self.emit(&o, end, flags, out);
        }
        self.open = None;
        self.next = None;
        self.baseline.reset();
        self.noise.reset();
        self.held_ok.iter_mut().for_each(|h| *h = false);
        self.lp_primed = false;
    }

    fn start_stream(&mut self, first: u64) {
        self.history_start = first;
        self.feed_from = first;
        self.armed_at = first;
        self.prev_end = first;
        self.next = Some(first);
        self.begin_startup(first);
    }

    fn begin_startup(&mut self, first: u64) {
        self.in_startup = true;
        self.startup.begin(first);
    }

    /// Ends the start-up window: starts the baseline and the noise estimate from it and runs
    /// its frames through the detector (which may emit events).
    fn finish_startup(&mut self, out: &mut Vec<Event>) {
        let mut su = std::mem::take(&mut self.startup);
        let first = su.first();
        let len = su.len() as u64;
        match su.estimate() {
            None => {
                // No trigger signal in the window: nothing could trigger; try the next one.
                su.begin(first + len);
            }
            Some(est) => {
                for c in 0..self.channels {
                    let (b, k, age) = su.channel(c);
                    if k > 0 {
                        self.baseline.restart(c, b, k, age);
                    }
                }
                let end = first + len;
                self.baseline.set_last(end - 1);
                self.noise.start(est.sigma, est.quiet.min(self.startup_noise_weight).max(1));
                self.feed_from = self.feed_from.max(end);
                self.startup_end = end;
                self.in_startup = false;
                for j in 0..su.len() {
                    self.step(first + j as u64, su.frame(j), out);
                }
                su.begin(end);
            }
        }
        self.startup = su;
    }

    fn on_gap(&mut self, expected: u64, got: u64, out: &mut Vec<Event>) {
        if self.in_startup && self.startup.len() > 0 {
            self.finish_startup(out);
        }
        if let Some(o) = self.open.take() {
            let flags = EventFlags {
                gap: true,
                clipped_end: o.last_active + 1 + self.post > expected,
                ..EventFlags::default()
            };
            self.emit(&o, expected, flags, out);
            self.feed_from = got + self.guard;
        }
        self.history_start = got;
        self.prev_end = self.prev_end.max(got);
        self.lp_primed = false;
        if got - expected > self.gap_reset {
            self.baseline.reset();
            self.noise.reset();
            self.held_ok.iter_mut().for_each(|h| *h = false);
            self.begin_startup(got);
        } else if self.in_startup {
            // The window found no trigger signal: start it again after the gap.
            self.begin_startup(got);
        }
        self.feed_from = self.feed_from.max(got);
        self.armed_at = self.armed_at.max(got);
    }

    #[inline(always)]
    fn slot_back(&self, back: u64) -> usize {
        // back < ring_len is guaranteed by the callers.
        let b = back as usize;
        if self.slot >= b { self.slot - b } else { self.slot + self.ring_len - b }
    }

    #[inline(always)]
    fn step(&mut self, n: u64, frame: &[f32], out: &mut Vec<Event>) {
        let nc = self.channels;
        let slot = self.slot;
        // 1. Store the frame, missing values as NaN.
        let lim = self.valid_limit;
        let row = &mut self.ring_raw[slot * nc..(slot + 1) * nc];
        for (d, &v) in row.iter_mut().zip(frame) {
            *d = if v.abs() <= lim { v } else { f32::NAN };
        }
        // 2. Trigger signal.
        let mut s = 0.0;
        let mut any = false;
        for (k, &c) in self.trig_idx.iter().enumerate() {
            let v = row[c];
            if !v.is_nan() {
                self.held[k] = v as f64;
                self.held_ok[k] = true;
            }
            if self.held_ok[k] && self.baseline.count[c] > 0 {
                s += self.trig_w[k] * (self.held[k] - self.baseline.at(c, n));
                any = true;
            }
        }
        let sf = if any {
            match &mut self.lowpass {
                Some(lp) => {
                    if !self.lp_primed {
                        lp.reset_steady(0.0);
                        self.lp_primed = true;
                    }
                    lp.step(s)
                }
                None => s,
            }
        } else {
            self.lp_primed = false;
            f64::NAN
        };
        self.ring_trig[slot] = sf;
        // 3. Delayed feed of the baseline and the noise estimate.
        if self.open.is_none()
            && let Some(m) = n.checked_sub(self.guard)
            && m >= self.history_start
            && m >= self.feed_from
        {
            let ms = self.slot_back(self.guard);
            self.baseline.feed(&self.ring_raw[ms * nc..(ms + 1) * nc], m);
            self.noise.feed(self.ring_trig[ms]);
        }
        // 4. Detection.
        let d = sf.abs();
        match self.open {
            None => {
                if n >= self.armed_at && self.noise.ready() {
                    let sigma = self.noise.sigma();
                    let on = (self.k_on * sigma).max(self.on_floor);
                    if d > on {
                        self.open_event(n, sigma, on);
                    }
                }
            }
            Some(mut o) => {
                let row = &self.ring_raw[slot * nc..(slot + 1) * nc];
                self.ev_raw.extend_from_slice(row);
                self.ev_trig.push(sf);
                if d >= o.off {
                    o.last_active = n;
                }
                self.open = Some(o);
                let quiet = n - o.last_active;
                if quiet >= self.settle.max(self.post) {
                    self.open = None;
                    let end = o.last_active + 1 + self.post;
                    self.emit(&o, end, EventFlags::default(), out);
                    self.feed_from = end + self.guard;
                } else if n + 1 - o.start >= self.max_len {
                    self.open = None;
                    if quiet >= self.settle {
                        let end = (o.last_active + 1 + self.post).min(n + 1);
                        let flags = EventFlags {
                            clipped_end: o.last_active + 1 + self.post > end,
                            ..EventFlags::default()
                        };
                        self.emit(&o, end, flags, out);
                        self.feed_from = end + self.guard;
                    } else {
                        let flags = EventFlags {
                            truncated: true,
                            clipped_end: true,
                            ..EventFlags::default()
                        };
                        self.emit(&o, n + 1, flags, out);
                        self.reacquire(n);
                    }
                }
            }
        }
        self.slot = if slot + 1 == self.ring_len { 0 } else { slot + 1 };
    }

    fn open_event(&mut self, n: u64, sigma: f64, on: f64) {
        let start = n.saturating_sub(self.pre).max(self.history_start).max(self.prev_end);
        let off = (self.k_off * sigma).max(self.off_floor).min(on);
        self.ev_raw.clear();
        self.ev_trig.clear();
        let nc = self.channels;
        for j in start..=n {
            let sj = self.slot_back(n - j);
            self.ev_raw.extend_from_slice(&self.ring_raw[sj * nc..(sj + 1) * nc]);
            self.ev_trig.push(self.ring_trig[sj]);
        }
        for (c, b) in self.ev_baseline.iter_mut().enumerate() {
            *b = if self.baseline.count[c] > 0 { self.baseline.at(c, n) } else { 0.0 };
        }
        self.open = Some(Open {
            start,
            trigger: n,
            last_active: n,
            sigma,
            on,
            off,
            clipped_start: n - start < self.pre,
            startup: n < self.startup_end,
        });
    }

    /// After a truncated event ending at sample n: each channel's baseline becomes the mean of
    /// its last max(G, 1) valid samples.
    fn reacquire(&mut self, n: u64) {
        let nc = self.channels;
        let avail = n + 1 - self.history_start;
        let w = self.guard.max(1).min(avail).min(self.ring_len as u64);
        for c in 0..nc {
            let mut sum = 0.0;
            let mut k = 0u64;
            for back in 0..w {
                let sj = self.slot_back(back);
                let v = self.ring_raw[sj * nc + c];
                if !v.is_nan() {
                    sum += v as f64;
                    k += 1;
                }
            }
            if k > 0 {
                self.baseline.restart(c, sum / k as f64, k, (k - 1) as f64 / 2.0);
            }
        }
        self.baseline.set_last(n);
        self.rebaselined = true;
        self.feed_from = n + 1;
        self.lp_primed = false;
        self.armed_at = n + 1 + self.settle;
        self.prev_end = n + 1;
    }

    /// Whether the trigger signal `trig` of an event (its peak `peak`) stays above the on
    /// threshold and within ± max(`stationary_band`·peak, off) of one value for `stationary`
    /// samples (module docs).
    fn is_stationary(&self, trig: &[f64], peak: f64, o: &Open) -> bool {
        if self.stationary == 0 {
            return false;
        }
        let band = (self.stationary_band * peak).max(o.off);
        let mut anchor: Option<(usize, f64)> = None;
        for (i, &v) in trig.iter().enumerate() {
            if v.is_nan() || v.abs() < o.on {
                anchor = None;
                continue;
            }
            match anchor {
                Some((a, x)) if (v - x).abs() <= band => {
                    if (i - a) as u64 >= self.stationary {
                        return true;
                    }
                }
                _ => anchor = Some((i, v)),
            }
        }
        false
    }

    fn emit(&mut self, o: &Open, end: u64, mut flags: EventFlags, out: &mut Vec<Event>) {
        // Crossing time from the trigger signal: the run above `level` around the peak.
        let len = (end - o.start) as usize;
        let trig = &self.ev_trig[..len];
        let p = self.polarity;
        let dir = |i: usize| directed(p, trig[i]);
        let mut peak = 0.0;
        let mut at = None;
        for i in 0..len {
            let d = dir(i);
            if d > peak {
                peak = d;
                at = Some(i);
            }
        }
        let crossing_time_s = match at {
            Some(k) => {
                let level = (self.crossing_fraction * peak).max(o.off).min(peak);
                let mut a = k;
                while a > 0 && dir(a - 1) >= level {
                    a -= 1;
                }
                let mut b = k;
                while b + 1 < len && dir(b + 1) >= level {
                    b += 1;
                }
                let frac = if level < peak { level / peak } else { 0.0 };
                (b - a + 1) as f64 / self.fs / (1.0 - frac)
            }
            None => len as f64 / self.fs,
        };
        if self.polarity != TriggerPolarity::Both && peak <= o.on {
            // A vehicle of the other sign: kept out of the baseline, not reported.
            self.prev_end = end;
            return;
        }
        let nc = self.channels;
        let mut data = vec![0.0; len * nc];
        let mut missing = 0usize;
        for c in 0..nc {
            let b = self.ev_baseline[c];
            let mut fill = 0.0;
            let dst = &mut data[c * len..(c + 1) * len];
            for (i, d) in dst.iter_mut().enumerate() {
                let v = self.ev_raw[i * nc + c];
                if v.is_nan() {
                    missing += 1;
                    *d = fill;
                } else {
                    let x = v as f64 - b;
                    fill = x;
                    *d = x;
                }
            }
        }
        flags.clipped_start = o.clipped_start;
        flags.startup = o.startup;
        flags.stationary = self.is_stationary(trig, peak, o);
        flags.rebaselined = std::mem::take(&mut self.rebaselined);
        flags.missing = missing > 0;
        // Channel health of the raw window (missing values are NaN there and counted above).
        let channel_health: Vec<u32> = match self.health.check(&self.ev_raw[..len * nc]) {
            Ok(r) => r.per_channel.iter().map(|h| h.flags & !health_flags::NON_FINITE).collect(),
            Err(_) => vec![0; nc],
        };
        let any = |bit: u32| channel_health.iter().any(|f| f & bit != 0);
        flags.saturated = any(health_flags::SATURATED);
        flags.dead_channel = any(health_flags::DEAD);
        flags.spikes = any(health_flags::SPIKES);
        out.push(Event {
            id: self.next_id,
            start_sample: o.start,
            len,
            channels: nc,
            fs: self.fs,
            data,
            baseline: self.ev_baseline.clone(),
            crossing_time_s,
            trigger_sample: o.trigger,
            trigger_peak: peak,
            noise_sigma: o.sigma,
            on_threshold: o.on,
            off_threshold: o.off,
            missing_values: missing,
            channel_health,
            flags,
        });
        self.next_id += 1;
        self.prev_end = end;
    }
}
