//! The per-event work of the identify and weigh stages, shared by the stage processes and the
//! in-process pipeline (`bwim::pipeline`), so both give the same records.
//!
//! One event, as the stages see it ([`crate::event_window`]):
//! 1. **identify** ([`IdentifyStep`]): the baseline-removed window (f32 on the wire) → the
//!    identification's vehicles → [`AxlesRecord`]s ([`crate::convert::axles_records`]; a
//!    `NO_VEHICLE` placeholder when none is found or identification fails).
//! 2. **weigh** ([`WeighStep`]): the window low-passed with the header's zero-phase
//!    Butterworth ([`WeighStep::prepare`]), joined with the event's axles records, the
//!    vehicles weighed together (Moses, [`bwim_weigh::Weigher`]) → [`VehicleRecord`]s.
//!
//! [`EventStages`] runs both on a library [`Event`], through the same wire conversions.
//! An event without vehicle gives an [`EventOutcome`] with its error and no record: never
//! dropped silently. A weighing that fails records the vehicles unweighed (`weigh_failed`); a
//! vehicle lighter than `weigh.min_relative_gvw` of the heaviest weighed with it is not
//! recorded, and counted ([`Weighed::echoes`]).

use bwim_bus::{AxlesRecord, EventHeader, MAX_AXLES, axle_flags, event_flags};
pub use bwim_classify::ClassTable;
use bwim_classify::VehicleAxles as ClassAxles;
use bwim_filter::{Event, FilterError, Lowpass};
use bwim_identify::{Identifier, VehicleAxles, Window as IdWindow};
use bwim_site::Site;
use bwim_weigh::{WeighFlag, WeighResult, Weigher, Window as WeighWindow};

use crate::convert::{self, is_vehicle, weigh_axles};
use crate::event_window::{EventView, event_header, lowpass_for, wire_values};
use crate::record::VehicleRecord;
use crate::split;

/// Why a stage could not be built or an event could not be processed.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// The filter stage (detection or low-pass).
    #[error("filter: {0}")]
    Filter(#[from] bwim_filter::FilterError),
    /// The identification stage.
    #[error("identify: {0}")]
    Identify(#[from] bwim_identify::IdentifyError),
    /// The weighing stage.
    #[error("weigh: {0}")]
    Weigh(#[from] bwim_weigh::WeighError),
    /// The class table (`classify` in the site file).
    #[error("classify: {0}")]
    Classify(#[from] bwim_classify::TableError),
    /// The lines of the site's bridge description for identification
    /// (`identify.chain_lines`).
    #[error("identify: the bridge model's influence lines (identify.chain_lines): {0}")]
    BridgeLines(#[from] bwim_sim::SimError),
}

/// What became of one event.
#[derive(Debug, Clone, PartialEq)]
pub struct EventOutcome {
    /// The detector's event id.
    pub event_id: u64,
    /// Stream index of the window's first sample.
    pub start_sample: u64,
    /// Samples in the window.
    pub len: usize,
    /// The vehicles found and weighed.
    pub records: Vec<VehicleRecord>,
    /// Why the event gave no record (or fewer than it should), if a stage failed.
    pub error: Option<String>,
}

/// The identify stage's work.
pub struct IdentifyStep {
    identifier: Identifier,
    /// The identification settings (the lane and speed doubts are judged with them).
    settings: bwim_site::IdentifySettings,
}

impl IdentifyStep {
    /// Prepares the identification of `site`, with the chain lines `identify.chain_lines`
    /// names ([`crate::chain_lines::identify_site`]).
    pub fn new(site: &Site) -> Result<Self, PipelineError> {
        let own = crate::chain_lines::identify_site(site)?;
        Ok(IdentifyStep { identifier: Identifier::new(&own)?, settings: site.identify.clone() })
    }

    /// The vehicles of one window.
    pub fn identify(&self, view: &EventView) -> Result<Vec<VehicleAxles>, PipelineError> {
        let raw = view.channels_f64();
        Ok(self.identifier.identify(&IdWindow::raw(view.header.sample_rate_hz, &raw))?)
    }

    /// The axles records of one window (the placeholder if none or on error) and the error.
    pub fn axles(&self, view: &EventView) -> (Vec<AxlesRecord>, Option<PipelineError>) {
        match self.identify(view) {
            Ok(v) => {
                let mut recs = convert::axles_records(view.header, &v);
                for (r, v) in recs.iter_mut().zip(&v) {
                    if v.quality.cross_lane_ratio >= self.settings.cross_lane_ratio {
                        r.flags |= axle_flags::LANE_UNCERTAIN;
                    }
                    if self.settings.at_speed_bound(v.speed_mps) {
                        r.flags |= axle_flags::SPEED_UNCERTAIN;
                    }
                    if v.quality.echo_of_lane.is_some() {
                        r.flags |= axle_flags::ECHO_SUSPECT;
                    }
                    if v.quality.lateral_unplaced {
                        r.flags |= axle_flags::LATERAL_UNPLACED;
                    }
                }
                (recs, None)
            }
            Err(e) => (vec![convert::no_vehicle_record(view.header)], Some(e)),
        }
    }
}

/// An event window ready for weighing: its header and the low-passed samples of the
/// channels the weighing reads.
#[derive(Debug, Clone)]
pub struct PreparedEvent {
    /// The event's header.
    pub header: EventHeader,
    /// Channel-major low-passed samples (µε) of the site channels [`WeighStep::channels`]
    /// names, in that order, or why the low-pass failed. Kept as f32, like the window on the
    /// bus (relative rounding 6·10⁻⁸, far below any strain noise), and only the weighed
    /// channels (4 of the default site's 10): the weigh stage holds one per event waiting
    /// for its axles.
    pub filtered: Result<Vec<f32>, String>,
}

/// The class table of `site.classify`: its inline table, else its built-in scheme; `None` for
/// the scheme `none`.
pub fn class_table(site: &Site) -> Result<Option<ClassTable>, PipelineError> {
    let c = &site.classify;
    Ok(match (&c.table, c.scheme.as_str()) {
        (Some(text), _) => Some(ClassTable::from_toml_str(text)?),
        (None, "none") => None,
        (None, name) => Some(ClassTable::builtin(name)?),
    })
}

/// The class code `table` gives a vehicle with these axle spacings (m), axle weights and GVW
/// (kN); 0 when no class matches.
pub fn class_code(table: &ClassTable, spacings: &[f64], weights: &[f64], gvw: f64) -> u32 {
    let v = ClassAxles::new(spacings).with_axle_weights(weights).with_gvw(gvw);
    table.classify(&v).code()
}

/// The record flag of each event flag that makes a record doubtful ([`event_flags`]).
const EVENT_FLAG_TEXT: [(u32, &str); 8] = [
    (event_flags::TRUNCATED_END, "event_truncated: the signal did not settle within max_event_s"),
    (event_flags::SAMPLE_GAP, "stream_gap: samples were missing in the event"),
    (event_flags::MISSING_VALUES, "missing_values: non-finite samples were filled"),
    (event_flags::SATURATED, "saturated: a channel clipped at its range in the event"),
    (event_flags::DEAD_CHANNEL, "dead_channel: a channel was flat while others moved"),
    (event_flags::SPIKES, "spikes: a channel had isolated outliers in the event"),
    (
        event_flags::STATIONARY,
        "stationary: a load stood still on the bridge (a vehicle stopped); speed, axles and \
         weights assume moving loads",
    ),
    (
        event_flags::REBASELINED,
        "rebaselined: the baseline was re-acquired after a truncated event; strain is measured \
         from the level that event ended on",
    ),
];

/// Where a vehicle read as two was cut ([`crate::split`]).
#[derive(Debug, Clone, Copy)]
struct Cut {
    /// Axles of the vehicle before the cut.
    axles: usize,
    /// The spacing cut (m).
    spacing_m: f64,
}

/// The weigh stage's work.
pub struct WeighStep {
    weigher: Weigher,
    /// Site indices of the channels the weighing reads ([`Weigher::channels_read`]).
    channels: Vec<usize>,
    /// The site's channel count.
    site_channels: usize,
    classes: Option<ClassTable>,
    split_unclassified: bool,
    split_min_gap_m: f64,
    split_min_part_groups: usize,
    /// `weigh.min_relative_gvw`.
    min_relative_gvw: f64,
    /// `weigh.drop_unloaded_last_axles`.
    drop_unloaded_last_axles: bool,
}

/// What [`WeighStep::weigh`] made of one event.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Weighed {
    /// One record per vehicle (none: the event had no vehicle).
    pub records: Vec<VehicleRecord>,
    /// Vehicles not recorded: lighter than `weigh.min_relative_gvw` of the heaviest weighed
    /// with them.
    pub echoes: u64,
    /// Why the weighing failed, if it did (the records are then unweighed, flagged
    /// [`WEIGH_FAILED`]).
    pub failure: Option<String>,
}

impl WeighStep {
    /// Prepares the weighing of `site` and its class table (`site.classify`).
    pub fn new(site: &Site) -> Result<Self, PipelineError> {
        let weigher = Weigher::from_site(site)?;
        Ok(WeighStep {
            channels: weigher.channels_read(),
            weigher,
            site_channels: site.channels.len(),
            classes: class_table(site)?,
            split_unclassified: site.classify.split_unclassified,
            split_min_gap_m: site.classify.split_min_gap_m,
            split_min_part_groups: site.classify.split_min_part_groups,
            min_relative_gvw: site.weigh.min_relative_gvw,
            drop_unloaded_last_axles: site.weigh.drop_unloaded_last_axles,
        })
    }

    /// The lanes weighed with the theoretical line, or that cannot be weighed
    /// ([`Weigher::fallbacks`]).
    pub fn fallbacks(&self) -> &[bwim_weigh::Fallback] {
        self.weigher.fallbacks()
    }

    /// The class code of a weighed vehicle (0: unclassified, or no table), and a flag when
    /// the reading is doubtful: an unresolved axle group counts as one axle here.
    fn classify(&self, spacings: &[f64], weights: &[f64], gvw: f64, groups: bool) -> (u32, bool) {
        let Some(t) = &self.classes else { return (0, false) };
        (class_code(t, spacings, weights, gvw), groups)
    }

    /// The vehicles and weights without those lighter than `weigh.min_relative_gvw` of the
    /// heaviest of the event's (never the heaviest itself; an unweighed GVW is not compared),
    /// also removed from `axles`; and how many were dropped.
    fn drop_echoes(
        &self,
        axles: &mut Vec<AxlesRecord>,
        vehicles: Vec<AxlesRecord>,
        weights: Vec<WeighResult>,
    ) -> (Vec<AxlesRecord>, Vec<WeighResult>, u64) {
        let heaviest =
            weights.iter().map(|w| w.gvw_kn).filter(|g| g.is_finite()).fold(0.0, f64::max);
        let floor = self.min_relative_gvw * heaviest;
        let (kept, dropped): (Vec<_>, Vec<_>) = vehicles
            .into_iter()
            .zip(weights)
            .partition(|(_, w)| w.gvw_kn.is_nan() || w.gvw_kn >= floor);
        axles.retain(|a| dropped.iter().all(|(d, _)| d.vehicle_index != a.vehicle_index));
        let (vehicles, weights) = kept.into_iter().unzip();
        (vehicles, weights, dropped.len() as u64)
    }

    /// Cuts from each vehicle (and its copy in `axles`) its last axles that the weighing held
    /// at 0 kN (`weigh.drop_unloaded_last_axles`, [`unloaded_tail`]); returns the vehicle
    /// index and the axles removed of each vehicle cut.
    fn drop_unloaded_tails(
        &self,
        axles: &mut [AxlesRecord],
        vehicles: &mut [AxlesRecord],
        weights: &mut [WeighResult],
    ) -> Vec<(u32, usize)> {
        let mut cut = Vec::new();
        if !self.drop_unloaded_last_axles {
            return cut;
        }
        for (a, w) in vehicles.iter_mut().zip(weights.iter_mut()) {
            let Some(k) = unloaded_tail(a, w) else { continue };
            cut.push((a.vehicle_index, a.axle_count as usize - k));
            *a = split::first_axles(a, k);
            let [kept, _] = split::split_weights(w, k);
            *w = kept;
            if let Some(slot) = axles.iter_mut().find(|x| x.vehicle_index == a.vehicle_index) {
                *slot = *a;
            }
        }
        cut
    }

    /// Splits the vehicles that are two read as one ([`crate::split`]): each vehicle with its
    /// weights and, for a part of a split, the cut ([`Cut`]). `axles` then holds the parts in
    /// place of each split vehicle, by vehicle index.
    fn split(
        &self,
        axles: &mut Vec<AxlesRecord>,
        vehicles: Vec<AxlesRecord>,
        weights: Vec<WeighResult>,
    ) -> Vec<(AxlesRecord, WeighResult, Option<Cut>)> {
        let whole = vehicles.into_iter().zip(weights);
        let Some(table) = self.classes.as_ref().filter(|_| self.split_unclassified) else {
            return whole.map(|(a, w)| (a, w, None)).collect();
        };
        let mut next = axles.iter().map(|a| a.vehicle_index).max().map_or(0, |i| i + 1);
        let mut out = Vec::new();
        for (a, w) in whole {
            let spacings: Vec<f64> = a.spacings().collect();
            let groups = &a.axle_groups[..(a.axle_count as usize).min(MAX_AXLES)];
            let parts = split::split_point(
                table,
                &spacings,
                &w.axle_weights_kn,
                groups,
                self.split_min_gap_m,
                self.split_min_part_groups,
            )
            .and_then(|k| Some((k, split::split_axles(&a, k, next)?)));
            let Some((k, [first, second])) = parts else {
                out.push((a, w, None));
                continue;
            };
            next += 1;
            let cut = Cut { axles: a.axle_count as usize, spacing_m: spacings[k - 1] };
            let [w1, w2] = split::split_weights(&w, k);
            if let Some(slot) = axles.iter_mut().find(|x| x.vehicle_index == a.vehicle_index) {
                *slot = first;
            }
            axles.push(second);
            out.extend([(first, w1, Some(cut)), (second, w2, Some(cut))]);
        }
        axles.sort_by_key(|x| x.vehicle_index);
        out
    }

    /// Site indices of the channels the weighing reads, the channels of
    /// [`PreparedEvent::filtered`].
    pub fn channels(&self) -> &[usize] {
        &self.channels
    }

    /// Low-passes the weighed channels of the window of `view` with its header's cut-off and
    /// order (zero-phase), as [`bwim_filter::filter_event`] does each channel.
    pub fn prepare(&self, view: &EventView) -> PreparedEvent {
        let h = view.header;
        let filtered = (|| -> Result<Vec<f32>, FilterError> {
            let mut lp = Lowpass::design(h.filter_order as usize, h.cutoff_hz, h.sample_rate_hz)?;
            let data = view.channels_to_f64(&self.channels);
            let mut out = vec![0.0; data.len()];
            lp.filtfilt_channels(&data, self.channels.len(), &mut out)?;
            Ok(out.iter().map(|&v| v as f32).collect())
        })()
        .map_err(|e| PipelineError::Filter(e).to_string());
        PreparedEvent { header: *h, filtered }
    }

    /// Weighs the vehicles of `axles` (one event's records, in order) together on `event`.
    /// No vehicle in `axles`: no record. A vehicle that is two read as one
    /// (`classify.split_unclassified`, [`crate::split`]) is replaced in `axles` by its two
    /// parts, the second with a vehicle index after the event's last; each record has the
    /// axles record of its vehicle index.
    pub fn weigh(&self, event: &PreparedEvent, axles: &mut Vec<AxlesRecord>) -> Weighed {
        let vehicles: Vec<AxlesRecord> = axles.iter().filter(|a| is_vehicle(a)).copied().collect();
        if vehicles.is_empty() {
            return Weighed::default();
        }
        let h = &event.header;
        let fs = h.sample_rate_hz;
        let mut unloaded: Vec<(u32, usize)> = Vec::new();
        let weighed = (|| -> Result<Vec<WeighResult>, String> {
            let kept = event.filtered.as_ref().map_err(Clone::clone)?;
            // The whole window again, for the weigher's channel indices: the weighed channels
            // low-passed, the others (never read) zero.
            let n = h.samples as usize;
            if kept.len() != n * self.channels.len() {
                return Err(format!(
                    "event {}: {} low-passed values for {} weighed channels × {n} samples",
                    h.event_id,
                    kept.len(),
                    self.channels.len()
                ));
            }
            let mut filtered = vec![0.0f64; n * self.site_channels];
            for (k, &c) in self.channels.iter().enumerate() {
                for (o, &v) in
                    filtered[c * n..(c + 1) * n].iter_mut().zip(&kept[k * n..(k + 1) * n])
                {
                    *o = f64::from(v);
                }
            }
            let input: Vec<_> =
                vehicles.iter().map(|a| weigh_axles(a, h.first_sample, fs)).collect();
            let w = WeighWindow::new(&filtered, self.site_channels, fs)
                .map_err(|e| PipelineError::from(e).to_string())?;
            self.weigher.weigh(&w, &input, None).map_err(|e| PipelineError::from(e).to_string())
        })();
        // A weighing that fails loses no vehicle: each is recorded as identified, without
        // weights (NaN), flagged with the reason.
        let (parts, echoes, failure) = match weighed {
            Ok(weights) => {
                let (mut vehicles, mut weights, echoes) =
                    self.drop_echoes(axles, vehicles, weights);
                unloaded = self.drop_unloaded_tails(axles, &mut vehicles, &mut weights);
                (self.split(axles, vehicles, weights), echoes, None)
            }
            Err(e) => {
                let unweighed = vehicles.into_iter().map(|a| (a, unweighed(&a), None)).collect();
                (unweighed, 0, Some(e))
            }
        };
        let flags_event: Vec<String> = EVENT_FLAG_TEXT
            .iter()
            .filter(|(bit, _)| h.flags & bit != 0)
            .map(|(_, text)| text.to_string())
            .collect();
        let records = parts
            .into_iter()
            .map(|(a, w, cut)| {
                let mut flags = flags_event.clone();
                if let Some(e) = &failure {
                    flags.push(format!(
                        "{WEIGH_FAILED}: {e} (speed, axles and spacings as identified; no weights)"
                    ));
                }
                flags.extend(w.flags.iter().map(flag_text));
                if let Some(&(_, k)) = unloaded.iter().find(|(i, _)| *i == a.vehicle_index) {
                    flags.push(format!(
                        "{UNLOADED_AXLES_DROPPED}: {k} last axle(s) weighed 0 kN, read as no axles \
                         of this vehicle and removed"
                    ));
                }
                if let Some(Cut { axles, spacing_m }) = cut {
                    flags.push(format!(
                        "split: read as one vehicle of {axles} axles that no class matches by its \
                         spacings, split at the {spacing_m:.2} m spacing into two classified \
                         vehicles"
                    ));
                }
                if a.flags & axle_flags::SPEED_UNCERTAIN != 0 {
                    flags.push(format!(
                        "speed_at_bound: {:.2} m/s is at identify.min_speed_mps or max_speed_mps",
                        a.speed_m_s
                    ));
                }
                if a.flags & axle_flags::LANE_UNCERTAIN != 0 {
                    flags.push(
                        "lane_uncertain: another lane's chain sees the vehicle almost as strongly \
                         (straddling, or side by side)"
                            .to_string(),
                    );
                }
                if a.flags & axle_flags::ECHO_SUSPECT != 0 {
                    flags.push(
                        "echo_suspect: every axle passes with an axle of another lane's vehicle \
                         and reads far weaker (that vehicle's strain on this lane's girder, or a \
                         light vehicle beside it)"
                            .to_string(),
                    );
                }
                if a.flags & axle_flags::LATERAL_UNPLACED != 0 {
                    flags.push(
                        "lateral_unplaced: no lateral position in the lane explains how the \
                         vehicle's strain is shared across the girders (part of another lane's \
                         vehicle, vehicles read as one, or a vehicle beyond the lane's stations)"
                            .to_string(),
                    );
                }
                let n = a.axle_count as usize;
                let spacings: Vec<f64> = a.spacings().collect();
                let is_group = convert::is_group(a.unresolved_mask, n);
                let axle_groups: Vec<u32> =
                    a.axle_groups[..n.min(MAX_AXLES)].iter().map(|&g| u32::from(g)).collect();
                // A flagged position alone in its group is a whole group read as one axle.
                let whole_group = (0..n).any(|i| {
                    is_group[i] && axle_groups.iter().filter(|&&g| g == axle_groups[i]).count() == 1
                });
                let (class_code, class_doubt) =
                    self.classify(&spacings, &w.axle_weights_kn, w.gvw_kn, whole_group);
                if class_code == 0 && self.classes.is_some() {
                    flags.push(
                        "unclassified: no class of the table matches (an unusual vehicle, or \
                         vehicles read as one)"
                            .to_string(),
                    );
                }
                if class_doubt {
                    flags.push(
                        "class_with_group: an unresolved axle group was classified as one axle"
                            .to_string(),
                    );
                }
                VehicleRecord {
                    event_id: h.event_id,
                    vehicle_index: a.vehicle_index,
                    event_start_sample: h.first_sample,
                    entry_time_s: a.t0_s,
                    lane: a.lane,
                    speed_mps: a.speed_m_s,
                    accel_mps2: a.accel_m_s2,
                    axle_count: n,
                    axle_offsets_m: a.axle_offsets().to_vec(),
                    spacings_m: spacings,
                    is_group,
                    axle_groups,
                    class_code,
                    axle_weights_kn: w.axle_weights_kn,
                    gvw_kn: w.gvw_kn,
                    residual_rms_microstrain: w.residual_rms_microstrain,
                    reduced_chi2: w.reduced_chi2,
                    condition_number: w.condition_number,
                    cutoff_hz: h.cutoff_hz,
                    vssb_speed_rms_rel: convert::vssb_speed_rms_rel(&a),
                    fit_residual_rel: convert::fit_residual_rel(&a),
                    lateral_y_m: convert::lateral_y_m(&a.quality),
                    flags,
                    gap_end_s: None,
                }
            })
            .collect();
        Weighed { records, echoes, failure }
    }
}

/// First word of the flag of a vehicle whose weighing failed ([`WeighStep::weigh`]).
pub const WEIGH_FAILED: &str = "weigh_failed";

/// Flag-text prefix of a record whose last axles were weighed 0 kN and removed
/// (`weigh.drop_unloaded_last_axles`).
pub const UNLOADED_AXLES_DROPPED: &str = "unloaded_axles_dropped";

/// Where to cut the axles of `a` that `w` holds at 0 kN at its end: the first axle of the
/// trailing run of axles at the bound, moved on to the end of the group it falls in (only
/// whole groups go), or `None` when no such axle, or when fewer than two axles would remain.
pub fn unloaded_tail(a: &AxlesRecord, w: &WeighResult) -> Option<usize> {
    let n = (a.axle_count as usize).min(MAX_AXLES).min(w.axle_weights_kn.len());
    let at_bound =
        |i: usize| w.flags.iter().any(|f| matches!(f, WeighFlag::AtBound { axle } if *axle == i));
    let mut k = n;
    while k > 0 && at_bound(k - 1) {
        k -= 1;
    }
    // Never inside a group: the cut moves on to the group's end.
    while k > 0 && k < n && a.axle_groups[k] == a.axle_groups[k - 1] {
        k += 1;
    }
    (k >= 2 && k < n).then_some(k)
}

/// The weighing of a vehicle that could not be weighed: every weight NaN, no flags.
fn unweighed(a: &AxlesRecord) -> WeighResult {
    let n = (a.axle_count as usize).min(MAX_AXLES);
    let groups = convert::groups_of(a).len();
    WeighResult {
        lane: a.lane,
        axle_weights_kn: vec![f64::NAN; n],
        // No valid partition: every axle its own group.
        group_weights_kn: vec![f64::NAN; if groups == 0 { n } else { groups }],
        gvw_kn: f64::NAN,
        residual_rms_microstrain: f64::NAN,
        reduced_chi2: None,
        noise_std_microstrain: None,
        condition_number: f64::NAN,
        signals: bwim_weigh::SignalsUsed::Sum,
        flags: Vec::new(),
    }
}

/// The per-event stages (identify, low-pass, weigh) in one process, on library events.
pub struct EventStages {
    site: Site,
    identify: IdentifyStep,
    weigh: WeighStep,
}

impl EventStages {
    /// Builds the per-event stages for `site`.
    pub fn new(site: &Site) -> Result<Self, PipelineError> {
        Ok(EventStages {
            site: site.clone(),
            identify: IdentifyStep::new(site)?,
            weigh: WeighStep::new(site)?,
        })
    }

    /// The event as the filter stage publishes it: header and f32 samples.
    pub fn wire_event(&self, event: &Event) -> (EventHeader, Vec<f32>) {
        let (fc, order) = lowpass_for(event, &self.site);
        (event_header(event, fc, order), wire_values(event))
    }

    /// Identifies, low-passes and weighs one event, exactly as the stage processes do.
    pub fn process(&self, event: &Event) -> EventOutcome {
        let mut outcome = EventOutcome {
            event_id: event.id,
            start_sample: event.start_sample,
            len: event.len,
            records: Vec::new(),
            error: None,
        };
        let (header, data) = self.wire_event(event);
        let view = match EventView::new(&header, &data, self.site.channels.len()) {
            Ok(v) => v,
            Err(e) => {
                outcome.error = Some(e.to_string());
                return outcome;
            }
        };
        let (mut axles, id_error) = self.identify.axles(&view);
        let prepared = self.weigh.prepare(&view);
        let records = self.weigh.weigh(&prepared, &mut axles).records;
        if records.is_empty() {
            outcome.error = Some(match id_error {
                Some(e) => e.to_string(),
                None => "identify: no vehicle found in the event".into(),
            });
        }
        outcome.records = records;
        outcome
    }
}

/// A weighing flag as record text (`check: detail`).
pub fn flag_text(f: &WeighFlag) -> String {
    match f {
        WeighFlag::AtBound { axle } => format!("weight_at_bound: axle {axle} weighs 0 kN"),
        WeighFlag::NotObserved { axle } => format!("axle_not_observed: axle {axle}"),
        WeighFlag::PartialCrossing { axle, fraction } => {
            format!("partial_crossing: axle {axle}, {:.0} % in the window", fraction * 100.0)
        }
        WeighFlag::IllConditioned { condition_number } => {
            format!("ill_conditioned: condition number {condition_number:.3e}")
        }
        WeighFlag::HighResidual { residual_rms_microstrain, reduced_chi2 } => format!(
            "high_residual: rms {residual_rms_microstrain:.3} µε, reduced chi2 {}",
            reduced_chi2.map_or("n/a".to_string(), |c| format!("{c:.2}"))
        ),
        other => format!("weigh: {other:?}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bwim_weigh::SignalsUsed;

    /// A record of `groups.len()` axles 2 m apart in groups `groups`.
    fn axles(groups: &[u8]) -> AxlesRecord {
        let mut a = AxlesRecord {
            speed_m_s: 20.0,
            axle_count: groups.len() as u32,
            group_count: u32::from(groups.last().copied().unwrap_or(0)) + 1,
            ..AxlesRecord::default()
        };
        for (i, g) in groups.iter().enumerate() {
            a.axle_offsets_m[i] = 2.0 * i as f64;
            a.axle_groups[i] = *g;
        }
        a
    }

    /// Weights of `n` axles, those of `zero` at the bound.
    fn weights(n: usize, zero: &[usize]) -> WeighResult {
        WeighResult {
            lane: 1,
            axle_weights_kn: (0..n).map(|i| if zero.contains(&i) { 0.0 } else { 50.0 }).collect(),
            group_weights_kn: vec![],
            gvw_kn: 0.0,
            residual_rms_microstrain: 0.1,
            reduced_chi2: None,
            noise_std_microstrain: None,
            condition_number: 5.0,
            signals: SignalsUsed::Sum,
            flags: zero.iter().map(|&axle| WeighFlag::AtBound { axle }).collect(),
        }
    }

    #[test]
    fn only_whole_trailing_groups_at_zero_load_are_cut_and_two_axles_stay() {
        let single = axles(&[0, 1, 2]);
        assert_eq!(unloaded_tail(&single, &weights(3, &[2])), Some(2));
        assert_eq!(unloaded_tail(&single, &weights(3, &[1])), None, "not at the end");
        assert_eq!(unloaded_tail(&single, &weights(3, &[])), None);
        assert_eq!(unloaded_tail(&single, &weights(3, &[1, 2])), None, "one axle would stay");
        assert_eq!(unloaded_tail(&axles(&[0, 1]), &weights(2, &[1])), None);
        let tridem = axles(&[0, 1, 2, 2, 2]);
        assert_eq!(unloaded_tail(&tridem, &weights(5, &[2, 3, 4])), Some(2), "the whole group");
        assert_eq!(unloaded_tail(&tridem, &weights(5, &[4])), None, "never inside a group");
        let four = axles(&[0, 1, 2, 3]);
        assert_eq!(unloaded_tail(&four, &weights(4, &[2, 3])), Some(2));
    }
}
