//! Everything bwim reads from one event, kept for display: the raw and filtered windows, each
//! lane's VSSB isolated strains, the identified vehicles and their weighing with its fit.
//!
//! The stages are called exactly as [`crate::pipeline::EventStages`] calls them (low-pass of
//! the baseline-removed window with the site's settings; identification on the raw window with
//! the filtered copy alongside; Moses weighing of the filtered window with one unknown per
//! identified axle position, no groups, no prior), so what is shown is what the pipeline
//! recorded. A stage that fails leaves its error here instead of its result; the stages before
//! it are still shown.
//!
//! Isolated strain (He et al. 2017, Eq. 13) of the VSSB with centre gauge O between P and Q of
//! a lane's `vssb_channels` (consecutive in travel order):
//! ε_O^I = ε_O − (l_OQ·ε_P + l_OP·ε_Q)/(l_OP + l_OQ), computed by [`bwim_identify::chain`] from
//! the filtered window (from the raw one if the low-pass failed).

use bwim_filter::{Event, FilteredEvent, filter_event};
use bwim_identify::chain::Chain;
use bwim_identify::{Filtered, Identifier, VehicleAxles, Window as IdWindow};
use bwim_site::Site;
use bwim_weigh::{VehicleAxles as WeighAxles, WeighResult, Weigher, Window as WeighWindow};

use super::fitted::{Fit, Signal, fitted_signal};

/// One VSSB's isolated strain.
#[derive(Debug, Clone, PartialEq)]
pub struct VssbSignal {
    /// Channel names of P, O, Q.
    pub gauges: [String; 3],
    /// Isolated strain (µε), one value per window sample.
    pub strain: Vec<f64>,
}

/// A lane's VSSBs.
#[derive(Debug, Clone, PartialEq)]
pub struct LaneVssbs {
    /// Lane id.
    pub lane: u32,
    /// The VSSBs in chain order (the order of `VehicleAxles::passage_times_s`' inner vectors),
    /// or why they could not be formed.
    pub vssbs: Result<Vec<VssbSignal>, String>,
}

/// The Moses fit of one weighing signal.
#[derive(Debug, Clone, PartialEq)]
pub struct LaneFit {
    /// The lanes (with a vehicle) whose weighing sum this signal is (lanes may share one).
    pub lanes: Vec<u32>,
    /// The measured (filtered) weighing signal (µε).
    pub measured: Vec<f64>,
    /// The fitted signal, or why it could not be rebuilt.
    pub fit: Result<Fit, String>,
}

/// One event as bwim read it.
#[derive(Debug, Clone)]
pub struct EventAnalysis {
    /// The detector's event (baseline-removed raw strain).
    pub event: Event,
    /// Its low-pass, or why it failed.
    pub filtered: Result<FilteredEvent, String>,
    /// Every lane's VSSB isolated strains.
    pub lanes: Vec<LaneVssbs>,
    /// The identified vehicles, or why identification failed.
    pub vehicles: Result<Vec<VehicleAxles>, String>,
    /// One weighing per vehicle, or why weighing failed (or was not attempted).
    pub weights: Result<Vec<WeighResult>, String>,
    /// The fit of the weighing signal of every lane with a vehicle (one per distinct signal).
    pub fits: Vec<LaneFit>,
}

/// Splits a channel-major buffer into one vector per channel.
fn split(data: &[f64], channels: usize, len: usize) -> Vec<Vec<f64>> {
    (0..channels).map(|c| data[c * len..(c + 1) * len].to_vec()).collect()
}

/// The weighing stage's view of identified vehicles (as the pipeline passes them): a vehicle
/// is straddling when another lane's chain sees it at `cross_lane_ratio` or more of its own
/// (`identify.cross_lane_ratio`, the identify stage's `lane_uncertain`).
pub fn weigh_axles(vehicles: &[VehicleAxles], cross_lane_ratio: f64) -> Vec<WeighAxles> {
    vehicles
        .iter()
        .map(|v| WeighAxles {
            lane: v.lane,
            speed_mps: v.speed_mps,
            accel_mps2: v.accel_mps2,
            t0_s: v.t0_s,
            axle_offsets_m: v.offsets_m.clone(),
            groups: v.groups.clone(),
            lateral_y_m: v.quality.lateral_y_m,
            straddling: v.quality.cross_lane_ratio >= cross_lane_ratio,
        })
        .collect()
}

/// Identifies the vehicles of `event` as the pipeline does: the raw window with its filtered
/// copy alongside.
pub fn identify_event(
    site: &Site,
    event: &Event,
    filtered: &FilteredEvent,
) -> Result<Vec<VehicleAxles>, String> {
    let raw = split(&event.data, event.channels, event.len);
    let filt = split(&filtered.data, filtered.channels, filtered.len);
    // The site identification is set up with, as the identify stage's (`identify.chain_lines`).
    let site = bwim_stages::chain_lines::identify_site(site).map_err(|e| e.to_string())?;
    Identifier::new(&site)
        .and_then(|id| {
            id.identify(&IdWindow {
                fs_hz: event.fs,
                raw: &raw,
                filtered: Some(Filtered {
                    channels: &filt,
                    cutoff_hz: filtered.cutoff_hz,
                    order: filtered.order,
                }),
            })
        })
        .map_err(|e| e.to_string())
}

impl EventAnalysis {
    /// Runs the stages of `site` on `event`.
    pub fn new(site: &Site, event: Event) -> Self {
        let filtered = filter_event(&event, &site.filter, site.bridge.length_m())
            .map_err(|e| format!("low-pass: {e}"));
        let raw = split(&event.data, event.channels, event.len);
        let filt = filtered.as_ref().ok().map(|f| split(&f.data, f.channels, f.len));
        let shown = filt.as_ref().unwrap_or(&raw);
        let lanes = (0..site.lanes.len())
            .map(|i| LaneVssbs {
                lane: site.lanes[i].id,
                vssbs: Chain::new(site, i).map_err(|e| e.to_string()).map(|chain| {
                    let iso = chain.isolated(shown);
                    chain
                        .vssbs
                        .iter()
                        .zip(iso)
                        .map(|(v, strain)| VssbSignal {
                            gauges: v.idx.map(|k| site.channels[chain.channels[k]].name.clone()),
                            strain,
                        })
                        .collect()
                }),
            })
            .collect();

        let vehicles = match &filtered {
            Ok(f) => identify_event(site, &event, f),
            Err(_) => Err("not attempted: the low-pass failed".into()),
        };

        let mut fits = Vec::new();
        let weights = match (&vehicles, &filtered) {
            (Ok(v), _) if v.is_empty() => Err("not attempted: no vehicle identified".into()),
            (Ok(v), Ok(f)) => {
                let axles = weigh_axles(v, site.identify.cross_lane_ratio);
                let result = Weigher::from_site(site)
                    .and_then(|w| {
                        let win = WeighWindow::new(&f.data, f.channels, f.fs)?;
                        w.weigh(&win, &axles, None)
                    })
                    .map_err(|e| format!("weigh: {e}"));
                let mut lanes: Vec<u32> = v.iter().map(|v| v.lane).collect();
                lanes.dedup();
                lanes.sort_unstable();
                lanes.dedup();
                let mut signals: Vec<(Vec<u32>, Result<Signal, String>)> = Vec::new();
                for lane in lanes {
                    let sig = Signal::lane_sum(site, lane).map_err(|e| e.to_string());
                    match signals.iter_mut().find(|(_, s)| s.is_ok() && *s == sig) {
                        Some((l, _)) => l.push(lane),
                        None => signals.push((vec![lane], sig)),
                    }
                }
                for (lanes, sig) in signals {
                    let measured = sig
                        .as_ref()
                        .map(|s| s.compute(f.len, |c| f.channel(c)))
                        .unwrap_or_default();
                    let fit = match (&sig, &result) {
                        (Ok(s), Ok(w)) => {
                            let kn: Vec<Vec<f64>> =
                                w.iter().map(|r| r.axle_weights_kn.clone()).collect();
                            fitted_signal(site, s, &axles, &kn, f.len, f.fs)
                                .map_err(|e| e.to_string())
                        }
                        (Err(e), _) | (_, Err(e)) => Err(e.clone()),
                    };
                    fits.push(LaneFit { lanes, measured, fit });
                }
                result
            }
            (Err(_), _) => Err("not attempted: identification failed".into()),
            (_, Err(_)) => Err("not attempted: the low-pass failed".into()),
        };
        EventAnalysis { event, filtered, lanes, vehicles, weights, fits }
    }

    /// Time (s from the recording's first sample) of window sample `k`.
    pub fn time_s(&self, k: usize) -> f64 {
        (self.event.start_sample + k as u64) as f64 / self.event.fs
    }

    /// Window time `t` (s) as recording time (s).
    pub fn to_recording_time(&self, t: f64) -> f64 {
        self.event.start_sample as f64 / self.event.fs + t
    }
}
