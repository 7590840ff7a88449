//! Settings of the identification stage (VSSB axle detection and speed).
//!
//! Owned by the identification library (`bwim-identify`); every default here is a setting, and
//! each default is stated relative to the site's own geometry where that is possible (gauge
//! spacings, the vehicle's speed), never fitted to one bridge's cases.

use serde::{Deserialize, Serialize};

use crate::SiteError;

/// How vehicle speed and axle passage times are estimated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SpeedMethod {
    /// Model-based (default): the known single-axle response of every signal of the lane's gauge
    /// chain, fitted jointly (variable projection: amplitudes linear, speed and passage times by
    /// Levenberg–Marquardt), the number of axles chosen by a penalised residual.
    #[default]
    ModelFit,
    /// He et al. with Kalin et al.'s speed: lag of the cross-correlation of consecutive VSSBs'
    /// isolated strains (parabolic sub-sample peak), axle times from the stacked peaks.
    CrossCorrelation,
    /// He et al. as written: Eq. 14 from the times of each axle's isolated peaks on consecutive
    /// VSSBs, averaged over axles; spacings by Eq. 15.
    PeakTimes,
}

/// Which signals of the gauge chain the model fit uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FitSignal {
    /// The isolated strains (every combination of the chain's gauges that cancels what is linear
    /// along the chain): the response to one axle is exact for any supports (Eq. 11/13).
    #[default]
    Isolated,
    /// The isolated fit, then speed and passage times refined on the chain's global strains
    /// against the moment influence lines of the site's 1-D beam (needs the supports to be
    /// modelled well; elastic supports need the section).
    IsolatedThenGlobal,
}

/// Where identification takes the per-channel influence lines of the chains' gauges from
/// (`identify.chain_lines`). Applied where the identification is set up (`bwim-stages`'
/// identify step, which builds the bridge model's lines); the identification library itself
/// reads `weigh.influence_lines`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ChainLines {
    /// The site's own lines when they hold one of every chain gauge for a load in every lane,
    /// else the lines of the site's bridge description (the FE model, as `bwim simulate`
    /// writes them, lateral stations included). A calibrated site (`bwim calibrate` writes
    /// the weighing signals' lines only) is thus identified with the model's shapes and
    /// weighed with its calibrated lines. A site that does not describe its girders'
    /// section (`bridge.section`), or whose model cannot be built, keeps its own lines (a
    /// warning is logged).
    #[default]
    Auto,
    /// The site's own lines only: without a line of every chain gauge the chains are fitted
    /// with the 1-D triangles (Eq. 11).
    Site,
    /// Always the lines of the site's bridge description, whatever lines the site holds.
    BridgeModel,
}

/// Identification settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IdentifySettings {
    /// Lowest plausible vehicle speed (m/s).
    pub min_speed_mps: f64,
    /// Highest plausible vehicle speed (m/s).
    pub max_speed_mps: f64,
    /// Shortest plausible spacing between two reported axle positions (m).
    pub min_axle_spacing_m: f64,
    /// Longest spacing between consecutive axles of one vehicle (m); a longer gap starts the
    /// next vehicle.
    pub max_axle_spacing_m: f64,
    /// Most axle positions reported for one vehicle.
    pub max_axles: usize,
    /// Speed and axle-time estimator.
    pub speed_method: SpeedMethod,
    /// Model fit: after the constant-speed fit, fit the vehicle's constant acceleration with
    /// its speed and passage times (a vehicle braking or speeding up on the bridge; the
    /// record's speed is then the speed at the lane's entrance and its spacings lie along the
    /// real trajectory), kept by `accel_min_z`. Exact on noise-free static signals, but on
    /// the default site (a chain of four gauges over 6 m, so two VSSBs 2 m apart) an axle's
    /// own speed is read over 2 m only, and the constant-speed fit's misfit makes the axles'
    /// speeds differ by a few % even without noise or roughness: the simulator's 3-axle truck
    /// on a smooth road at 20 m/s reads −1.4 m/s² for true −1.5, 0 and +1.5 alike
    /// (`identify/NOTES.md`, session 16). Default off: measured, it only costs (+7 %
    /// identify instructions; `bwim eval --quick`: no record better, four worse at `accel_min_z` 3).
    /// For chains that see each axle over a longer base.
    pub fit_acceleration: bool,
    /// Largest |acceleration| the fit may reach (m/s²). Default 4 (past a truck's firm
    /// braking, ~3 m/s²; far past the ±1.5 of traffic at a junction).
    pub max_accel_mps2: f64,
    /// The fitted acceleration is reported only when it is at least this many of its standard
    /// errors from 0 (else the constant-speed fit stands); 0 reports every fitted one. The
    /// standard error is counted over the residual's effective rows N·(1 − ρ)/(1 + ρ) (see
    /// `group_split_effective_rows`): a smooth misfit (bounce, roughness) the acceleration
    /// would absorb is not taken for independent samples. Default 3 (measured with
    /// `fit_acceleration` on, `bwim eval --quick`, 228 records: at 0 every fitted acceleration
    /// is reported and the single trucks' speed p95 |e| rose 10.3 → 18.6 %, the accelerating
    /// trucks' entry speed p95 14.3 → 24.1 %; at 3 four records take an acceleration, all
    /// wrongly, and single speed p95 is 12.4 %: `identify/NOTES.md`, session 16).
    pub accel_min_z: f64,
    /// Signals used by the model fit.
    pub fit_signal: FitSignal,
    /// Detection low-pass cut-off in cycles per VSSB base: f_c = detect_cycles · v / l_PQ, with
    /// v the speed seed (the isolated response of one axle lasts l_PQ / v).
    pub detect_cycles: f64,
    /// A detected peak needs a prominence of at least this fraction of the chain's largest one.
    pub detect_min_relative_prominence: f64,
    /// A detected peak needs a prominence of at least this many noise standard deviations (of
    /// the processed detection signal).
    pub detect_noise_sigmas: f64,
    /// Detection stacks the VSSBs at the window's speed (the cross-correlation's); a vehicle
    /// whose own speed (Eq. 14 per axle, median) differs from it by more than this fraction is
    /// detected again at its own speed (its lighter axles are smeared by the wrong lag).
    /// 0 turns it off.
    pub detect_restack_speed_ratio: f64,
    /// Low-pass of the model fit (data and model filtered alike), in cycles per VSSB base
    /// (f_c = cycles · v / l_PQ); `None` fits the raw window (least squares is then the
    /// maximum-likelihood estimator under white noise).
    pub fit_lowpass_cycles: Option<f64>,
    /// The model fit works on block means of the window's samples, this many blocks per time an
    /// axle takes to cross the shortest VSSB base (l_PQ / v): D = ⌊fs · l_PQ / (v · this)⌋
    /// samples per block (at least 1) and the model is the exact mean of the responses over
    /// each block. The isolated responses are linear between kinks l_PQ / v apart, so block
    /// means keep nearly all their timing information while the fit's cost falls by ~D
    /// (512 Hz, 2 m base: D = 6 at 10 m/s, 2 at 30 m/s; a 100 Hz DAQ gets D = 1). 0 fits
    /// every sample. Ignored (D = 1) with `fit_lowpass_cycles`, a load variation order above
    /// 0 or the global refinement's load spline. Default 16.
    pub fit_blocks_per_base: f64,
    /// Butterworth order of the identification low-pass filters (applied forward–backward).
    pub lowpass_order: usize,
    /// One amplitude per axle and VSSB (true) instead of one per axle for the whole chain: an
    /// axle's load changes between its crossings of consecutive VSSBs (bounce), which would
    /// otherwise shift its fitted times.
    pub amplitude_per_vssb: bool,
    /// Polynomial order in time of each axle's load while it crosses the chain (0 = constant;
    /// 1 = linear, absorbs slow bounce at the cost of timing variance).
    pub load_variation_order: usize,
    /// Global refinement: each axle's load is a cubic B-spline of its position with knots this
    /// far apart in time at the vehicle's speed (s), so that bounce does not bias the speed;
    /// the load's kinks at the supports and gauges then carry the timing.
    pub global_load_knot_s: f64,
    /// Global refinement: number of bridge modes projected out of the gauge chain.
    pub global_nuisance_modes: usize,
    /// Number of bridge vibration modes projected out of the gauge chain at every sample (their
    /// shapes from the site's 1-D beam); the isolated signals lose one combination per mode.
    pub nuisance_modes: usize,
    /// Most Levenberg–Marquardt iterations per fit.
    pub fit_max_iterations: usize,
    /// Levenberg–Marquardt stops when an accepted step lowers the residual sum of squares by
    /// less than this fraction of it. 1e-6 (default) moves the speeds by ~1e-4 relative against
    /// 1e-9 (`bwim eval --quick`: every summary figure within 0.2 %) and cuts the time per
    /// event by about a quarter (`cargo run -p bwim-identify --release --example bench`).
    pub fit_rel_tolerance: f64,
    /// Multiplier of the BIC penalty ln(N) per parameter in the choice of the number of axles.
    pub order_penalty: f64,
    /// An axle is kept only if its fitted load is at least this fraction of its vehicle's
    /// largest.
    pub min_relative_axle_load: f64,
    /// Test each reported position for an unresolved group (a split into two sub-axles closer
    /// than the VSSB can separate); a group is reported at its load-weighted position (Eq. 17).
    pub group_split_test: bool,
    /// A split whose refit (speed free) moves its sub-axle beyond the VSSB resolution from
    /// the others has found an axle of a position of its own (a steer axle read merged with
    /// the group behind it at a wrong speed): kept, instead of being refused as a split that
    /// left its group, when its loads and spacings are plausible, the vehicle stays within
    /// `max_axles`, and it passes the axle-count criterion (`order_penalty`) with the
    /// likelihood over the effective residual rows (as `group_split_effective_rows`) or, for
    /// a new position ahead of the first or behind the last, the outer-axle test's criterion
    /// on the gauges (`outer_axle_penalty`; needs `outer_axle_test` and the site's
    /// per-channel lines). Default on (`identify/NOTES.md` session 18).
    pub split_new_position: bool,
    /// The add step (the residual's matched filter) judges a new axle at the vehicle's fitted
    /// speed, as the group split does, and refits an accepted one with the speed free: a new
    /// axle may not buy its gain with a speed change (on a rough road one dynamically loaded
    /// axle's peaks at the two VSSBs read as two axles at a wrong speed). Default on
    /// (`identify/NOTES.md` session 25).
    pub add_axle_speed_held: bool,
    /// Before the isolated add step, test one more axle ahead of the vehicle's first or behind
    /// its last on the chain's gauge strains with the site's influence lines, which see an
    /// axle over the whole span, not over one VSSB base (a light steer axle under noise).
    /// Needs the site's per-channel lines of the chain's lane; without them, no test.
    pub outer_axle_test: bool,
    /// The outer-axle test keeps the extra axle when N_eff·ln(RSS₀/RSS₁) exceeds this multiple
    /// of the BIC penalty of its two parameters (time and load), 2·ln N (N the fit's samples,
    /// N_eff the effective residual rows of the fit without it, as in
    /// `group_split_effective_rows`), its load is at least `min_relative_axle_load` of the
    /// vehicle's largest, and the isolated fit then keeps it as plausible. Default 0.5
    /// (`identify/NOTES.md` session 17: 0.3–1.0 add no axle at noise 0; 0.3 a phantom more).
    pub outer_axle_penalty: f64,
    /// Combine the isolated fit's speed with the speed of a fit of the chain's gauges with
    /// the site's influence lines, each weighted by the inverse of its variance (the standard
    /// errors inflated for the residual's correlation). Needs the site's per-channel lines of
    /// the chain's lane; without them the isolated speed stays.
    pub gauge_speed: bool,
    /// The two speeds of `gauge_speed` are combined only when they differ by at most this
    /// many of their combined standard errors; else the isolated speed stays. Default 6
    /// (`identify/NOTES.md` session 17: 3 refused most of the corrections under noise, the
    /// isolated fit's standard error understating its error; 10 let through a constant-speed
    /// gauge fit of an accelerating truck far off).
    pub gauge_speed_max_z: f64,
    /// Step of the outer-axle test's search over the extra axle's spacing (m); the best is
    /// then refined to a fifth of it.
    pub outer_axle_step_m: f64,
    /// Place the outer-axle test's extra axle where the gauge strains' and the isolated
    /// strains' evidence together are largest: at each spacing the gauge fit's gain
    /// N_eff·ln(RSS₀/RSS₁) plus the isolated fit's own (the vehicle held, the axle's one-axle
    /// update on rows that cover every spacing; 0 where its isolated load is not positive).
    /// The gauges tell that a light axle is there, not where (an axle further out is alone on
    /// the span longer and absorbs more noise and vibration); the VSSBs' isolated strains
    /// place it within their base. The axle is then accepted when the gauges' margin is
    /// positive and, with the isolated gain added and `outer_axle_penalty` × its amplitudes ×
    /// ln N taken off, still is. Default off (`identify/NOTES.md` session 31: axle count and
    /// class up half a point on the whole matrix, GVW δmin 15.50 → 16.06 % and one phantom
    /// record without a flag).
    pub outer_axle_joint: bool,
    /// The outer-axle test searches inside the vehicle too: one more axle within every
    /// spacing wide enough to hold a position of its own, at least r·(1 + (g − 1)/2) from both
    /// neighbours (r the VSSB resolution, `group_max_spacing_m`, by default the shortest VSSB
    /// base; g = `group_max_axles`: a neighbour read as one position may hide a group that
    /// reaches (g − 1)/2 resolutions either side of it). A light axle between heavy ones, such
    /// as a following truck's steer axle behind its leader, that the isolated strains'
    /// matched filter misses under noise; a sub-axle, or a group's axle read apart from its
    /// group, is the group split's to judge. Default on (`identify/NOTES.md` session 31:
    /// following trucks both found 82.8 → 86.2 % on the whole matrix, every single-truck
    /// reading the same).
    pub outer_axle_inner: bool,
    /// Fit the bridge's vibration as a nuisance in the gauge fits of the outer-axle test (and
    /// of a split that finds a position of its own beyond the vehicle): one frequency, the
    /// peak of the fit's residual periodogram in `vibration_band_hz`, with per-gauge
    /// amplitudes whose envelope is a polynomial of `vibration_envelope_terms` terms, kept
    /// when it beats the fit without it by the axle count's criterion (`order_penalty`) and
    /// the peak lies inside the band. The static lines leave the vibration in the residual,
    /// where it hides a light axle and counts as correlated noise (`identify/NOTES.md`
    /// session 24).
    pub outer_axle_vibration: bool,
    /// Fit the bridge's vibration (as `outer_axle_vibration`) in the gauge fit of
    /// `gauge_speed` too.
    pub gauge_speed_vibration: bool,
    /// Band searched for the vibration's frequency (Hz, low and high); frequencies with
    /// fewer than 1.5 periods in the fit's rows and above the rows' Nyquist are left out.
    pub vibration_band_hz: [f64; 2],
    /// Polynomial terms of the vibration's envelope (1 = constant amplitude and phase).
    pub vibration_envelope_terms: usize,
    /// After the axles are chosen, refit the vehicle with each axle's load a straight line in
    /// time on every VSSB (`load_variation_order` 1, every sample) and keep that fit's speed
    /// and passage times when it beats the constant-load fit on the same rows by the
    /// criterion with `load_slope_penalty` over their N rows. A dynamic load that
    /// changes within one VSSB crossing (bounce of a light truck, a few Hz) shifts the
    /// constant-load triangles' fitted times; the slope absorbs that shift, at the cost of
    /// timing variance under noise, hence the test. Only for vehicles without an axle group
    /// (the slopes of axles closer than the VSSB resolution trade with their times). Default
    /// off: measured on 720 single-truck cases (`bwim eval --seeds 2 --no-two-trucks
    /// --no-accel --no-following`, `identify/NOTES.md` session 20) it cuts the 25 m/s
    /// resonance (3-axle truck, average road, noise 0: +12.9 → +2.4 %) and the noise-0
    /// spacing p95 (7.8 → 6.8 %) but costs at 5 % noise (speed p90 6.1 → 7.2 %, p95
    /// 9.9 → 11.6 %: a light truck at 10 m/s takes slopes that fit its noise).
    pub load_slope_refit: bool,
    /// Multiplier of the BIC penalty ln N per parameter in `load_slope_refit`'s test (the
    /// likelihood over the fit's N rows). 0 or positive; default 1.
    pub load_slope_penalty: f64,
    /// Model each vehicle where it drives across the deck: its lateral position is the
    /// station of the site's per-channel influence lines (`weigh.influence_line` entries with
    /// `lateral_y_m`, which `bwim simulate` writes every 0.5 m to ±2.5 m of each lane's centre)
    /// whose lines best reproduce every channel with lines there (Moses' model over all of
    /// them, `bwim_identify::lateral`), and a vehicle off its lane's centre station is fitted
    /// again with its chain's lines of that station. Without station lines (e.g. calibrated
    /// ones) nothing changes. Default on: a vehicle on the roadway's centre read −1.1 % in
    /// speed with the lane centre's lines on a smooth road, −0.04 % with its own.
    pub lateral_stations: bool,
    /// Largest relative speed change the refit at a vehicle's lateral position may make
    /// (default 0.05); a larger one keeps the lane centre's fit. The lines' shape moves a
    /// well-read vehicle by about 1 % between a lane's centre and the roadway's centre; a
    /// refit that moves it further has slid to another minimum of a poorly determined
    /// vehicle (a 2-axle truck read as one position at 5 % noise went +8 → −49 %).
    pub lateral_refit_max_change: f64,
    /// Rows per second of the lateral estimate (the window's samples taken every
    /// ⌈fs / rate⌉; the strains' lateral shares change no faster than the vehicle crosses).
    /// Default 128.
    pub lateral_row_rate_hz: f64,
    /// Consecutive axles closer than this are one reported position (an axle group the VSSB
    /// cannot separate); `None` = the chain's smallest gauge spacing (the VSSB's resolution).
    pub group_max_spacing_m: Option<f64>,
    /// Lane decision: an axle is seen "clearly" in one lane when every other chain shows it at
    /// less than this fraction of that lane's chain amplitude; axles above it on several chains
    /// are shared (side-by-side axles).
    pub cross_lane_ratio: f64,
    /// Lane decision: after unmixing the chains' amplitudes by the cross-lane ratios measured on
    /// the clear axles, an axle belongs to every lane whose unmixed load is at least this
    /// fraction of its largest.
    pub shared_axle_min_ratio: f64,
    /// Lane decision: a lane's vehicle of fewer axles than this (no road vehicle has one) is
    /// dropped when its axles pass with axles of another lane's vehicle and read on its chain
    /// below `cross_lane_ratio` of theirs on that vehicle's chain (that vehicle's echo on this
    /// lane's chain); else it joins the nearest vehicle of its lane within
    /// `max_axle_spacing_m` (a vehicle whose axles were read apart); else it is kept (flagged
    /// unclassified).
    /// 1 = keep every one as it is.
    pub min_vehicle_axles: usize,
    /// Two records of different lanes that are one vehicle between the lanes read on both
    /// chains are joined (`bwim_identify::echo::join_straddling`): both straddling
    /// (`cross_lane_ratio` at least the setting's), overlapping along the road, their speeds
    /// at most this fraction apart (default 0.15; 0: never joined). Under 5–10 % noise the
    /// lane decision split a 3-axle truck on the roadway's centre into one record per lane in
    /// 33 of the whole matrix's 3,600 single-truck cases, each weighing −35 … −92 %.
    pub join_straddling_speed_ratio: f64,
    /// Stations x (m) where a transverse member (diaphragm, cross-beam) joins the girders. It
    /// passes a concentrated force between girders there, whatever the axle's position: a kink
    /// of the girder's moment at that x, which an isolated strain reads as the response to a
    /// load at that x (Eq. 13 does not cancel it when x lies inside the chain). The force is
    /// modelled per axle as an unknown amplitude times the shape of the deflection influence
    /// line at that x (it follows the girders' relative deflection there). `None` (default):
    /// one at every interior gauge of a chain (gauges are usually placed at cross-members, and
    /// the site description does not say); `Some(vec![])`: none.
    pub transfer_force_x_m: Option<Vec<f64>>,
    /// Detection stacks only the VSSBs whose centre carries no transfer force (above), when at
    /// least one such VSSB remains: the transfer force is a broad response of its own sign that
    /// would otherwise stand out as extra axles, most on the chain of the less loaded girder.
    pub detect_skip_transfer_vssbs: bool,
    /// Fit the isolated signals with responses built from the site's per-channel influence
    /// lines of the chain's gauges (`weigh.influence_lines` with `channel` set, theoretical or
    /// calibrated) when every gauge has one for a load in the chain's lane: the deck's load
    /// sharing and the cross-members' transfer forces are then in the responses. Without such
    /// lines (or with `false`) the exact triangles of the 1-D chain are used.
    pub use_channel_influence_lines: bool,
    /// Where the chains' per-channel lines come from: `auto` (default), `site` or
    /// `bridge_model` ([`ChainLines`]). Measured (ARCHITECTURE.md, "A bridge that is not the
    /// site's description"): the FE lines of a wrong bridge model cost the identification
    /// little, a site without chain lines (the 1-D triangles) much more.
    pub chain_lines: ChainLines,
    /// With influence-line responses: also fit the transfer-force groups (see
    /// `transfer_force_x_m`) for what the lines miss: a vehicle off the lane centre, for which
    /// the lines' share of the cross-member force is wrong. (Measured on `bwim eval --quick`
    /// at noise 0: without them a vehicle at the roadway centre reads 1–2 % fast; adding the
    /// lines of the other lanes as free components instead was ill-conditioned and worse.)
    pub influence_lines_transfer_force: bool,
    /// Report every axle of a group closer than the VSSB resolution at its own fitted position
    /// (the group's axles share a group index and carry the group flag) instead of one position
    /// at the group's load-weighted centre (He et al. Eq. 17). Default true.
    pub report_group_axles: bool,
    /// A group's axles are reported one by one only when each carries at least this fraction of
    /// the group's heaviest axle's fitted load (and they are `min_axle_spacing_m` apart); else
    /// the group is one position at its Eq. 17 place. A tandem's or tridem's suspension shares
    /// the load (within ±20 % on a loaded truck); a sub-axle far lighter than its neighbour is
    /// the fit absorbing a misfit of one axle's response. Default 0.4.
    pub group_axle_min_load_ratio: f64,
    /// Multiplier of the BIC penalty in the test that adds a sub-axle to a reported position
    /// (the split of `group_split_test`, and an added axle that ends closer than the VSSB
    /// resolution to another); `order_penalty` is the one for the axle count. Default 0.3,
    /// with `group_split_effective_rows` (measured, `identify/NOTES.md` session 10: the
    /// 5-axle truck's tridem read whole in 59 % of 270 runs at 1, 84 % at 0.4, 90 % at 0.3).
    pub group_split_penalty: f64,
    /// The split test's likelihood term counts the residual's effective number of independent
    /// rows, N·(1 − ρ)/(1 + ρ) with ρ ∈ [0, 0.99] the lag-1 autocorrelation of the unsplit
    /// fit's residual rows, instead of N. A split that only absorbs smooth misfit (bounce,
    /// road roughness, model error: a correlated residual) then buys little, while against
    /// white noise (ρ ≈ 0) the test is the plain BIC. Default on.
    pub group_split_effective_rows: bool,
    /// A split the isolated strains refuse (`group_split_penalty`) is accepted when its
    /// margin there (the criterion's gain less its penalty) and its margin on the chain's gauge
    /// strains with the site's lines (the outer-axle test's: gain over the effective rows less
    /// `outer_axle_penalty` × 2 × ln N per added axle, the speed and the split's times held)
    /// sum above zero: two independent looks at the same sub-axle, each too weak alone at 5 %
    /// noise. A split that only absorbs the isolated fit's misfit gains little on the gauges,
    /// whose residual on a rough road is smooth (few effective rows). Needs the lines and the
    /// outer-axle test; default on (measured, `identify/NOTES.md` session 30).
    pub group_split_gauges: bool,
    /// Most axles of one group the split test and the add step build (a position of this many
    /// fitted axles is not split further, and an added axle that would make it larger is
    /// refused). Tandems and tridems are the groups of the EU's weights and dimensions rules
    /// (Directive 96/53/EC) and of FHWA's classes; set 4 or more where quad-axle groups run
    /// (heavy-haul trailers); 1 builds no sub-axles at all. Default 3.
    pub group_max_axles: usize,
    /// Final fits of a window with several vehicles: each vehicle is fitted with the others
    /// as interferers at their latest fitted times, in turn, this many rounds (1..=10; one
    /// vehicle is fitted once). Each round costs a fit of every vehicle. Default 2: the
    /// rounds need not converge, and a third one moved hard cases further off more often
    /// than closer (`bwim eval --quick --seeds 3`, 504 cases, `identify/NOTES.md` session
    /// 12: two-truck speed p95 33.5 → 25.0 %, single-truck class 68.5 → 69.4 %, but
    /// two-truck axle count 41.0 → 38.9 %).
    pub interferer_passes: usize,
    /// The identify stage identifies waiting events on up to this many threads at once
    /// (1..=8; the records are the same for any number: each window is identified on its
    /// own). Default 2, one per core of the roadside PC this is built for: a backlog (a
    /// replay, a burst) is then worked off about 1.7× faster than on one (`bwim bench`,
    /// README); a lone event stays on one thread.
    pub stage_threads: usize,
}

impl Default for IdentifySettings {
    fn default() -> Self {
        IdentifySettings {
            min_speed_mps: 2.0,
            max_speed_mps: 45.0,
            min_axle_spacing_m: 0.8,
            max_axle_spacing_m: 15.0,
            max_axles: 12,
            speed_method: SpeedMethod::default(),
            fit_acceleration: false,
            max_accel_mps2: 4.0,
            accel_min_z: 3.0,
            fit_signal: FitSignal::default(),
            detect_cycles: 1.0,
            detect_min_relative_prominence: 0.08,
            detect_noise_sigmas: 4.0,
            detect_restack_speed_ratio: 0.1,
            fit_lowpass_cycles: None,
            fit_blocks_per_base: 16.0,
            lowpass_order: 4,
            amplitude_per_vssb: true,
            load_variation_order: 0,
            global_load_knot_s: 0.1,
            global_nuisance_modes: 1,
            nuisance_modes: 0,
            fit_max_iterations: 40,
            fit_rel_tolerance: 1e-6,
            order_penalty: 1.0,
            min_relative_axle_load: 0.08,
            group_split_test: true,
            split_new_position: true,
            add_axle_speed_held: true,
            outer_axle_test: true,
            gauge_speed: true,
            gauge_speed_max_z: 6.0,
            load_slope_refit: false,
            load_slope_penalty: 1.0,
            lateral_stations: true,
            lateral_refit_max_change: 0.05,
            lateral_row_rate_hz: 128.0,
            outer_axle_penalty: 0.5,
            outer_axle_step_m: 1.0,
            outer_axle_joint: false,
            outer_axle_inner: true,
            outer_axle_vibration: true,
            gauge_speed_vibration: false,
            vibration_band_hz: [1.5, 15.0],
            vibration_envelope_terms: 3,
            group_max_spacing_m: None,
            cross_lane_ratio: 0.7,
            join_straddling_speed_ratio: 0.15,
            shared_axle_min_ratio: 0.25,
            min_vehicle_axles: 2,
            transfer_force_x_m: None,
            detect_skip_transfer_vssbs: true,
            use_channel_influence_lines: true,
            chain_lines: ChainLines::default(),
            influence_lines_transfer_force: true,
            report_group_axles: true,
            group_axle_min_load_ratio: 0.4,
            group_split_penalty: 0.3,
            group_split_effective_rows: true,
            group_split_gauges: true,
            group_max_axles: 3,
            interferer_passes: 2,
            stage_threads: 2,
        }
    }
}

impl IdentifySettings {
    /// Whether `v` (m/s) sits at `min_speed_mps` or `max_speed_mps` (within 1e-3 of it): the
    /// speed fit's bound, not a measurement.
    pub fn at_speed_bound(&self, v: f64) -> bool {
        [self.min_speed_mps, self.max_speed_mps].iter().any(|b| (v - b).abs() <= 1e-3 * b)
    }

    pub(crate) fn validate(&self) -> Result<(), SiteError> {
        if !(self.min_speed_mps > 0.0
            && self.max_speed_mps > self.min_speed_mps
            && self.max_speed_mps.is_finite())
        {
            return Err(SiteError::invalid(
                "identify.max_speed_mps",
                "need 0 < min_speed_mps < max_speed_mps",
            ));
        }
        if !(self.min_axle_spacing_m.is_finite() && self.min_axle_spacing_m > 0.0) {
            return Err(SiteError::invalid("identify.min_axle_spacing_m", "must be positive"));
        }
        if !(self.max_axle_spacing_m.is_finite()
            && self.max_axle_spacing_m > self.min_axle_spacing_m)
        {
            return Err(SiteError::invalid(
                "identify.max_axle_spacing_m",
                "must be finite and larger than min_axle_spacing_m",
            ));
        }
        if !(1..=8).contains(&self.stage_threads) {
            return Err(SiteError::invalid("identify.stage_threads", "must be 1..=8"));
        }
        if !(1..=10).contains(&self.interferer_passes) {
            return Err(SiteError::invalid("identify.interferer_passes", "must be 1..=10"));
        }
        if self.max_axles == 0 || self.max_axles > 64 {
            return Err(SiteError::invalid("identify.max_axles", "must be 1..=64"));
        }
        if !(1..=64).contains(&self.group_max_axles) {
            return Err(SiteError::invalid(
                "identify.group_max_axles",
                format!("must be 1..=64, got {}", self.group_max_axles),
            ));
        }
        if self.min_vehicle_axles == 0 || self.min_vehicle_axles > self.max_axles {
            return Err(SiteError::invalid(
                "identify.min_vehicle_axles",
                format!(
                    "must be 1..=max_axles ({}), got {}",
                    self.max_axles, self.min_vehicle_axles
                ),
            ));
        }
        let positive = [
            ("detect_cycles", self.detect_cycles),
            ("detect_noise_sigmas", self.detect_noise_sigmas),
            ("order_penalty", self.order_penalty),
            ("max_accel_mps2", self.max_accel_mps2),
            ("group_split_penalty", self.group_split_penalty),
            ("outer_axle_penalty", self.outer_axle_penalty),
            ("outer_axle_step_m", self.outer_axle_step_m),
            ("gauge_speed_max_z", self.gauge_speed_max_z),
            ("lateral_row_rate_hz", self.lateral_row_rate_hz),
            ("lateral_refit_max_change", self.lateral_refit_max_change),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(SiteError::invalid(
                    format!("identify.{name}"),
                    format!("must be positive, got {v}"),
                ));
            }
        }
        let fractions = [
            ("detect_min_relative_prominence", self.detect_min_relative_prominence),
            ("detect_restack_speed_ratio", self.detect_restack_speed_ratio),
            ("min_relative_axle_load", self.min_relative_axle_load),
            ("cross_lane_ratio", self.cross_lane_ratio),
            ("join_straddling_speed_ratio", self.join_straddling_speed_ratio),
            ("shared_axle_min_ratio", self.shared_axle_min_ratio),
            ("group_axle_min_load_ratio", self.group_axle_min_load_ratio),
        ];
        for (name, v) in fractions {
            if !(v.is_finite() && (0.0..1.0).contains(&v)) {
                return Err(SiteError::invalid(
                    format!("identify.{name}"),
                    format!("must lie in [0, 1), got {v}"),
                ));
            }
        }
        for (name, v) in
            [("load_slope_penalty", self.load_slope_penalty), ("accel_min_z", self.accel_min_z)]
        {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SiteError::invalid(
                    format!("identify.{name}"),
                    format!("must be 0 or positive, got {v}"),
                ));
            }
        }
        let [lo, hi] = self.vibration_band_hz;
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
            return Err(SiteError::invalid(
                "identify.vibration_band_hz",
                format!("need 0 < low < high, finite, got [{lo}, {hi}]"),
            ));
        }
        if !(1..=6).contains(&self.vibration_envelope_terms) {
            return Err(SiteError::invalid("identify.vibration_envelope_terms", "must be 1..=6"));
        }
        if let Some(c) = self.fit_lowpass_cycles
            && !(c.is_finite() && c > 0.0)
        {
            return Err(SiteError::invalid("identify.fit_lowpass_cycles", "must be positive"));
        }
        let b = self.fit_blocks_per_base;
        if !(b.is_finite() && (b == 0.0 || b >= 1.0)) {
            return Err(SiteError::invalid(
                "identify.fit_blocks_per_base",
                format!("must be 0 (fit every sample) or at least 1, got {b}"),
            ));
        }
        if let Some(g) = self.group_max_spacing_m
            && !(g.is_finite() && g > 0.0)
        {
            return Err(SiteError::invalid("identify.group_max_spacing_m", "must be positive"));
        }
        if self.lowpass_order == 0 || self.lowpass_order > 12 {
            return Err(SiteError::invalid("identify.lowpass_order", "must be 1..=12"));
        }
        if self.load_variation_order > 3 {
            return Err(SiteError::invalid("identify.load_variation_order", "must be 0..=3"));
        }
        if !(self.global_load_knot_s.is_finite() && self.global_load_knot_s > 0.0) {
            return Err(SiteError::invalid("identify.global_load_knot_s", "must be positive"));
        }
        if self.global_nuisance_modes > 4 {
            return Err(SiteError::invalid("identify.global_nuisance_modes", "must be 0..=4"));
        }
        if self.nuisance_modes > 4 {
            return Err(SiteError::invalid("identify.nuisance_modes", "must be 0..=4"));
        }
        if let Some(xs) = &self.transfer_force_x_m
            && xs.iter().any(|x| !x.is_finite())
        {
            return Err(SiteError::invalid("identify.transfer_force_x_m", "must be finite"));
        }
        if !(self.fit_rel_tolerance.is_finite()
            && self.fit_rel_tolerance > 0.0
            && self.fit_rel_tolerance < 1.0)
        {
            return Err(SiteError::invalid(
                "identify.fit_rel_tolerance",
                format!("must lie in (0, 1), got {}", self.fit_rel_tolerance),
            ));
        }
        if self.fit_max_iterations == 0 {
            return Err(SiteError::invalid("identify.fit_max_iterations", "must be positive"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The penalties that may be 0 are refused below it, naming the key.
    #[test]
    fn non_negative_settings_refuse_negative_values_by_name() {
        for name in ["load_slope_penalty", "accel_min_z"] {
            let mut s = IdentifySettings::default();
            match name {
                "load_slope_penalty" => s.load_slope_penalty = 0.0,
                _ => s.accel_min_z = 0.0,
            }
            assert!(s.validate().is_ok(), "{name} = 0");
            match name {
                "load_slope_penalty" => s.load_slope_penalty = -1.0,
                _ => s.accel_min_z = -1.0,
            }
            let err = s.validate().expect_err("a negative value").to_string();
            assert!(err.contains(&format!("identify.{name}")), "{err}");
        }
    }
}
