//! The signal model: measured windows, the signals the least squares fits, and which
//! influence lines describe a signal's response to a load in a lane.
//!
//! A window holds every site channel (site order), channel-major: sample k of channel c is
//! `data[c·n + k]`, in µε, sampled at fs (sample k is at t = k/fs window seconds). A fitted
//! signal is a weighted sum Σ_c w_c·ε_c of channels: a lane's weighing signal (its
//! `weigh_channels` with `weigh_weights`) or one channel alone.
//!
//! The response of a signal to a unit load in lane m is read from influence lines, in this
//! order: the lane-m line of the weighing sum (`channel = None`) when the signal is lane m's
//! weighing sum (same channels and weights); else Σ_c w_c·IL(m, c) from per-channel lines
//! (`channel = Some(c)`) for every channel of the signal; else it is unknown.

use bwim_site::{InfluenceLine, Interpolation, Site};

use crate::{IlTable, WeighError};

/// A measured window of every channel of a site.
#[derive(Debug, Clone, Copy)]
pub struct Window<'a> {
    data: &'a [f64],
    channels: usize,
    samples: usize,
    sample_rate_hz: f64,
}

impl<'a> Window<'a> {
    /// A window of `channels` channels, channel-major, at `sample_rate_hz`.
    pub fn new(data: &'a [f64], channels: usize, sample_rate_hz: f64) -> Result<Self, WeighError> {
        if channels == 0 || data.is_empty() {
            return Err(WeighError::input("window", "has no channels or no samples"));
        }
        if !data.len().is_multiple_of(channels) {
            return Err(WeighError::input(
                "window",
                format!("{} values do not split into {channels} equal channels", data.len()),
            ));
        }
        if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
            return Err(WeighError::input(
                "window sample rate",
                format!("must be positive, got {sample_rate_hz}"),
            ));
        }
        if data.iter().any(|v| !v.is_finite()) {
            return Err(WeighError::input("window", "holds non-finite samples"));
        }
        Ok(Window { data, channels, samples: data.len() / channels, sample_rate_hz })
    }

    /// Number of channels.
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Samples per channel.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// Sample rate (Hz).
    pub fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }

    /// The samples of channel `c`.
    pub fn channel(&self, c: usize) -> &'a [f64] {
        &self.data[c * self.samples..(c + 1) * self.samples]
    }

    pub(crate) fn check_against(&self, site: &Site) -> Result<(), WeighError> {
        if self.channels != site.channels.len() {
            return Err(WeighError::input(
                "window",
                format!("has {} channels, the site {}", self.channels, site.channels.len()),
            ));
        }
        if (self.sample_rate_hz - site.sample_rate_hz).abs() > 1e-9 * site.sample_rate_hz {
            return Err(WeighError::input(
                "window sample rate",
                format!("{} Hz, the site's is {} Hz", self.sample_rate_hz, site.sample_rate_hz),
            ));
        }
        Ok(())
    }
}

/// A fitted signal: Σ weight·channel over (channel index, weight) terms.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SignalDef {
    pub terms: Vec<(usize, f64)>,
    pub label: String,
}

impl SignalDef {
    pub fn lane_sum(site: &Site, lane: u32) -> Result<Self, WeighError> {
        let l =
            site.lane(lane).ok_or_else(|| WeighError::input("lane", format!("no lane {lane}")))?;
        let mut terms = Vec::new();
        for (name, w) in l.weigh_channels.iter().zip(l.weigh_weights()) {
            let c = site.channel_index(name).ok_or_else(|| {
                WeighError::input(format!("lane {lane} weigh_channels"), format!("no {name:?}"))
            })?;
            terms.push((c, w));
        }
        terms.sort_by_key(|t| t.0);
        Ok(SignalDef { terms, label: format!("the weighing sum of lane {lane}") })
    }

    pub fn channel(site: &Site, c: usize) -> Self {
        SignalDef { terms: vec![(c, 1.0)], label: format!("channel {:?}", site.channels[c].name) }
    }

    pub fn same_terms(&self, other: &SignalDef) -> bool {
        self.terms == other.terms
    }

    /// The signal's samples.
    pub fn compute(&self, window: &Window) -> Vec<f64> {
        let mut out = vec![0.0; window.samples()];
        for &(c, w) in &self.terms {
            for (o, v) in out.iter_mut().zip(window.channel(c)) {
                *o += w * v;
            }
        }
        out
    }
}

/// The influence lines of a site, prepared for evaluation.
#[derive(Debug, Clone)]
pub(crate) struct IlSet {
    /// (lane, channel index or None for the lane's sum, table): the lanes' centre lines
    /// (the first `centre_lines`), then the per-channel lines at lateral stations.
    lines: Vec<(u32, Option<usize>, IlTable)>,
    centre_lines: usize,
    /// (lane, channel index, y, index into `lines`) of every per-channel line at a lateral
    /// station, sorted by lane, channel and y.
    stations: Vec<(u32, usize, f64, usize)>,
}

/// A signal's response to a load in one lane: Σ coef·line.
pub(crate) type Response = Vec<(usize, f64)>;

impl IlSet {
    pub fn new(
        site: &Site,
        lines: &[InfluenceLine],
        interpolation: Interpolation,
    ) -> Result<Self, WeighError> {
        let length = site.bridge.length_m();
        let mut out: Vec<(u32, Option<usize>, IlTable)> = Vec::new();
        let channel_of = |i: usize, il: &InfluenceLine| match &il.channel {
            None => Ok(None),
            Some(name) => site.channel_index(name).map(Some).ok_or_else(|| {
                WeighError::input(
                    format!("influence_line[{i}].channel"),
                    format!("no channel {name:?}"),
                )
            }),
        };
        for (i, il) in lines.iter().enumerate() {
            if site.lane(il.lane).is_none() {
                return Err(WeighError::input(
                    format!("influence_line[{i}].lane"),
                    format!("no lane {}", il.lane),
                ));
            }
        }
        for (i, il) in lines.iter().enumerate().filter(|(_, il)| il.lateral_y_m.is_none()) {
            let ch = channel_of(i, il)?;
            if out.iter().any(|(l, c, _)| *l == il.lane && *c == ch) {
                return Err(WeighError::input(
                    format!("influence_line[{i}]"),
                    format!("a second line for lane {} and channel {:?}", il.lane, il.channel),
                ));
            }
            out.push((il.lane, ch, IlTable::new(il, interpolation, length)?));
        }
        let centre_lines = out.len();
        // Stations of a weighing sum (`channel = None`) are not used: the sums hardly depend
        // on the lateral position.
        let mut stations: Vec<(u32, usize, f64, usize)> = Vec::new();
        for (i, il) in lines.iter().enumerate() {
            let Some(y) = il.lateral_y_m else { continue };
            let Some(ch) = channel_of(i, il)? else { continue };
            if !y.is_finite() {
                return Err(WeighError::input(
                    format!("influence_line[{i}].lateral_y_m"),
                    format!("must be finite, got {y}"),
                ));
            }
            if stations.iter().any(|&(l, c, sy, _)| l == il.lane && c == ch && sy == y) {
                return Err(WeighError::input(
                    format!("influence_line[{i}]"),
                    format!(
                        "a second line for lane {} and channel {:?} at y = {y} m",
                        il.lane, il.channel
                    ),
                ));
            }
            stations.push((il.lane, ch, y, out.len()));
            out.push((il.lane, Some(ch), IlTable::new(il, interpolation, length)?));
        }
        stations.sort_by(|a, b| (a.0, a.1).cmp(&(b.0, b.1)).then(a.2.total_cmp(&b.2)));
        Ok(IlSet { lines: out, centre_lines, stations })
    }

    /// The centre line of `lane` and channel `ch` (`None`: the lane's weighing sum).
    fn find(&self, lane: u32, ch: Option<usize>) -> Option<usize> {
        self.lines[..self.centre_lines].iter().position(|(l, c, _)| *l == lane && *c == ch)
    }

    /// Channel `ch`'s response to a load in `lane` at `y` m from the left kerb: the two
    /// lateral stations around y, weighted linearly (one station when y is on it); `None`
    /// when the lines hold no station on one side of y.
    fn at_station(&self, lane: u32, ch: usize, y: f64) -> Option<Response> {
        // The stations are sorted by lane, channel and y: this channel's are one run.
        let from = self.stations.partition_point(|s| (s.0, s.1) < (lane, ch));
        let to = self.stations.partition_point(|s| (s.0, s.1) <= (lane, ch));
        let of = &self.stations[from..to];
        let k = of.partition_point(|s| s.2 < y);
        let hi = of.get(k)?;
        if hi.2 == y {
            return Some(vec![(hi.3, 1.0)]);
        }
        let lo = of.get(k.checked_sub(1)?)?;
        let f = (y - lo.2) / (hi.2 - lo.2);
        Some(vec![(lo.3, 1.0 - f), (hi.3, f)])
    }

    /// How the per-channel `signal` responds to a load in `lane` at `y` m from the left kerb:
    /// each of its channels' lines at the lateral stations around y ([`IlSet::at_station`]);
    /// `None` when a channel has no station on one side of y (the caller then takes the
    /// lane's centre line, [`IlSet::response`]).
    pub fn response_at(&self, signal: &SignalDef, lane: u32, y: f64) -> Option<Response> {
        let mut out = Response::new();
        for &(c, w) in &signal.terms {
            out.extend(self.at_station(lane, c, y)?.into_iter().map(|(i, f)| (i, w * f)));
        }
        Some(out)
    }

    /// How `signal` responds to a load in `lane`, if the lines say.
    pub fn response(&self, site: &Site, signal: &SignalDef, lane: u32) -> Option<Response> {
        if let Ok(sum) = SignalDef::lane_sum(site, lane)
            && sum.same_terms(signal)
            && let Some(i) = self.find(lane, None)
        {
            return Some(vec![(i, 1.0)]);
        }
        signal.terms.iter().map(|&(c, w)| self.find(lane, Some(c)).map(|i| (i, w))).collect()
    }

    /// Evaluates a response at x.
    pub fn eval(&self, response: &Response, x: f64) -> f64 {
        response.iter().map(|&(i, w)| w * self.lines[i].2.eval(x)).sum()
    }

    /// The union of the supports of a response's lines.
    pub fn support(&self, response: &Response) -> (f64, f64) {
        response.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &(i, _)| {
            let (s, e) = self.lines[i].2.support();
            (a.min(s), b.max(e))
        })
    }
}
