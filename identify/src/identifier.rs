//! The identification of one event window: detection per chain, lane decision, model fit per
//! vehicle, output records.
//!
//! 1. **Detect** on every lane's chain ([`crate::detect`]): seeds of vehicles (speed, axle
//!    passage times at the chain's reference position).
//! 2. **First fit per chain**: every seed of the chain fitted jointly ([`crate::fit`]).
//! 3. **Lane decision**: the axles of all chains (of one direction) are merged when they pass at
//!    the same time at the same speed; each merged axle's amplitude is fitted on every chain
//!    with all axles present. An axle is *clearly* in lane c when every other chain shows it at
//!    less than `cross_lane_ratio` of chain c's amplitude. Lanes with at least one clear axle
//!    carry a vehicle, made of the axles whose amplitude on that lane's chain is at least
//!    `cross_lane_ratio` of their largest (so side-by-side axles that coincide belong to both);
//!    when no axle is clear (a vehicle between two chains), the axles form one vehicle in the
//!    lane whose chain sees it strongest. A single vehicle seen weaker on the other lane's chain
//!    thus yields no phantom.
//! 4. **Final fit per vehicle** on its own lane's chain, the other vehicles' axles present as
//!    interferers (amplitudes fitted, times fixed), twice so that interferers use refined
//!    times; the number of axles is chosen by the penalised criterion (prune insignificant,
//!    one more axle ahead, behind or inside found on the gauge strains: the outer-axle test,
//!    add from the residual's matched filter), every position tested for an unresolved group
//!    of up to `group_max_axles` axles.
//!    A sub-axle (a split of a position, or an added axle closer than the VSSB resolution to
//!    another) is judged by its own criterion (`group_split_penalty`, over the effective rows
//!    N·(1 − ρ)/(1 + ρ) of the residual: [`FitResult::effective_rows`]; a split it refuses
//!    passes when its margin there and the outer-axle test's margin on the gauge strains sum
//!    above zero, `group_split_gauges`); a split, and every
//!    axle the matched filter adds (`add_axle_speed_held`), is judged with the speed held at
//!    the fit's and refitted with it free once accepted. A split whose refit moves a sub-axle
//!    beyond the VSSB resolution is a new position (`split_new_position`: the axle-count
//!    criterion over the effective rows, or beyond the vehicle's ends the outer-axle test's on
//!    the gauges). A group's fitted axles are reported one by one when they are plausible
//!    (spacing, load share: `Identifier::plausible_group`), else as one position at its
//!    Eq. 17 place.
//!    With `IsolatedThenGlobal`, the speed and times are then refined on the chain's global
//!    strains against the 1-D beam's influence lines.
//! 5. **Acceleration** (`fit_acceleration`): the vehicle fitted once more with a constant
//!    acceleration free ([`crate::motion`]), kept when it stands `accel_min_z` standard errors
//!    (over the residual's effective rows) from 0; the record then gives the speed at the
//!    lane's entrance and spacings along the trajectory.
//!
//! The paper's estimators (`PeakTimes`, `CrossCorrelation`) skip steps 2 and 4 and report the
//! detection's figures (the lane decision uses the same amplitude rule).

use std::ops::Deref;

use bwim_site::{Direction, FitSignal, IdentifySettings, Site, SpeedMethod};

use crate::IdentifyError;
use nalgebra::{DMatrix, DVector};

use crate::beam::BeamModel;
use crate::chain::{Chain, FitBasis};
use crate::detect::{Detection, detect, per_axle_speed};
use crate::echo;
use crate::fit::{AddedAxle, FitResult, Oscillation, Problem, VehicleModel};
use crate::lateral::{self, LateralVehicle};
use crate::lowpass::Lowpass;
use crate::motion::Trajectory;
use crate::pwl::Pwl;
use crate::vehicle::{Quality, VehicleAxles};
use crate::vibration::dominant_frequency;
use crate::window::Window;

/// Axles of two vehicles closer than this (m) are one shared axle (not an interferer).
const COINCIDENT_M: f64 = 0.1;

/// Most times the final fits are redone after [`Identifier::join_cut_vehicles`] joined two.
const MAX_JOIN_ROUNDS: usize = 2;

/// A gauge fit of an unsplit vehicle on `crop`, with the vibration it was fitted with
/// ([`Identifier::cached_gauge_margin`]).
struct GaugeBase {
    crop: Rows,
    fit: FitResult,
    osc: Option<Oscillation>,
}

/// Where the outer-axle test's extra axle may lie ([`Identifier::outer_axle`]): at a
/// spacing d ∈ [`d_lo`, `d_hi`] (m) from the axle passing at `t_a`, time t_a + sign·d/v,
/// inserted at index `k` of the vehicle's axles.
struct Region {
    t_a: f64,
    sign: f64,
    d_lo: f64,
    d_hi: f64,
    k: usize,
}

/// A vehicle's lateral estimate ([`Identifier::lateral_position`]).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Placement {
    /// Between the lane's stations: m from the left kerb.
    At(f64),
    /// The residual is smallest at the first or last station ([`lateral::minimum`]).
    Unplaced,
}

/// The samples a fit uses: window samples `from..to`, averaged in blocks of `block`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Rows {
    from: usize,
    to: usize,
    block: usize,
}

/// A fit's model beyond its signals and vehicles ([`Identifier::fit_signals`]): its rows
/// (`None`: those the vehicles' responses cover, in the block means of
/// [`Identifier::fit_block`]), each axle's load in time (a polynomial of `load_order`, or a
/// B-spline of knots `spline` s apart) and one baseline constant per signal.
#[derive(Debug, Clone, Copy)]
struct Model {
    crop: Option<Rows>,
    spline: Option<f64>,
    load_order: usize,
    /// The bridge's vibration fitted as a nuisance (the gauge fits of the outer-axle test).
    oscillation: Option<Oscillation>,
}

/// Per-chain context prepared once per site.
struct ChainCtx {
    chain: Chain,
    iso_basis: FitBasis,
    global_basis: Option<FitBasis>,
    /// The chain's gauges themselves with the site's influence lines of the chain's lane: the
    /// signals of the outer-axle test and the gauge speed (`None` without such lines or with
    /// both steps off, and then no window projects on it).
    gauge_basis: Option<FitBasis>,
    /// The lane's centre lines of the identifier's lateral channels (`None` without them).
    lateral_lines: Option<Vec<Pwl>>,
    /// The lane's lateral stations (`None` without station lines or with the step off).
    lateral: Option<Lateral>,
    /// The isolated basis's mode shapes and transfer-force groups (for a station's basis).
    modes: Vec<Vec<f64>>,
    transfer: bool,
    /// Whether the gauge basis is in use (outer-axle test or gauge speed).
    gauge_steps: bool,
}

/// A lane's lateral stations (`identify.lateral_stations`).
struct Lateral {
    /// Station positions (m from the left kerb), increasing; one of them the lane's centre.
    ys: Vec<f64>,
    /// Index of the lane's centre in `ys`.
    centre: usize,
    /// Per station: the lines of the identifier's lateral channels (this chain's travel).
    lines: Vec<Vec<Pwl>>,
    /// Per station: the lines of the chain's own gauges (this chain's travel).
    own: Vec<Vec<Pwl>>,
}

/// A vehicle's final fit, its reported groups and the interferers it was fitted with.
type Kept = (FitResult, Vec<Vec<usize>>, Vec<VehicleModel>);

/// A vehicle's isolated basis and gauge basis at its lateral position.
type Bases = (FitBasis, Option<FitBasis>);

/// The identification stage for one site.
pub struct Identifier {
    settings: IdentifySettings,
    fs: f64,
    n_channels: usize,
    chains: Vec<ChainCtx>,
    /// Site channels of the lateral estimate: those with lines for every lane, at its centre
    /// and its stations (empty: no estimate).
    lateral_channels: Vec<usize>,
}

/// One axle in the lane decision (all chains merged).
#[derive(Debug, Clone)]
struct UAxle {
    v: f64,
    /// Time at travel position 0 of the direction (s).
    t_entry: f64,
    direction: Direction,
    prominence: f64,
}

/// Per-call data of one chain.
struct ChainRun {
    iso_raw: Vec<Vec<f64>>,
    iso_proj: Vec<Vec<f64>>,
    global_proj: Option<Vec<Vec<f64>>>,
    gauge_proj: Option<Vec<Vec<f64>>>,
    det: Detection,
}

/// A chain's per-call data with the bases of one lateral station (the lane's centre, or the
/// station a vehicle drives at: `identify.lateral_stations`); derefs to the data.
#[derive(Clone, Copy)]
struct RunView<'a> {
    data: &'a ChainRun,
    iso: &'a FitBasis,
    gauge: Option<&'a FitBasis>,
}

impl Deref for RunView<'_> {
    type Target = ChainRun;
    fn deref(&self) -> &ChainRun {
        self.data
    }
}

/// A vehicle decided for a lane.
#[derive(Debug, Clone)]
struct LaneVehicle {
    chain: usize,
    axles: Vec<usize>,
    cross_ratio: f64,
    /// Speed to start the final fit from, when not the median of the axles' (a lone axle that
    /// joined the vehicle keeps out of it).
    speed: Option<f64>,
}

impl Identifier {
    /// Prepares the chains of every lane of `site`.
    pub fn new(site: &Site) -> Result<Self, IdentifyError> {
        site.validate().map_err(|e| IdentifyError::Site(e.to_string()))?;
        let s = site.identify.clone();
        let all: Vec<Chain> =
            (0..site.lanes.len()).map(|li| Chain::new(site, li)).collect::<Result<_, _>>()?;
        let use_lateral = s.lateral_stations && s.use_channel_influence_lines;
        // Each chain's stations, found once (empty with the step off).
        let stations: Vec<Vec<f64>> = all
            .iter()
            .map(|ch| if use_lateral { ch.lateral_stations(site) } else { Vec::new() })
            .collect();
        let lateral_channels: Vec<usize> = if use_lateral {
            (0..site.channels.len())
                .filter(|&c| {
                    all.iter().zip(&stations).all(|(ch, st)| {
                        std::iter::once(None)
                            .chain(st.iter().copied().map(Some))
                            .all(|y| ch.line_of(site, c, y).is_some())
                    })
                })
                .collect()
        } else {
            Vec::new()
        };
        let mut chains = Vec::new();
        for (li, (chain, chain_stations)) in all.into_iter().zip(stations).enumerate() {
            let needs_beam = s.nuisance_modes > 0 || s.fit_signal == FitSignal::IsolatedThenGlobal;
            let beam =
                if needs_beam { Some(BeamModel::new(&site.bridge, &chain.x)?) } else { None };
            let modes = match &beam {
                Some(b) => b.mode_strain_shapes(&chain.x, s.nuisance_modes)?,
                None => Vec::new(),
            };
            let site_lines = chain.gauge_lines(site);
            let lines = site_lines.as_deref().filter(|_| s.use_channel_influence_lines);
            let transfer = lines.is_none() || s.influence_lines_transfer_force;
            let iso_basis = chain.isolated_basis_with(&modes, lines, transfer)?;
            let has_lateral = lateral_channels.len() >= 2 && lines.is_some();
            let gauge_steps = s.outer_axle_test || s.gauge_speed;
            let gauge_basis = site_lines.filter(|_| gauge_steps).map(|l| chain.gauge_basis(l));
            let global_basis = match (&beam, s.fit_signal) {
                (Some(b), FitSignal::IsolatedThenGlobal) => {
                    let gm = b.mode_strain_shapes(&chain.x, s.global_nuisance_modes)?;
                    Some(chain.global_basis(b, &gm)?)
                }
                _ => None,
            };
            let lateral_lines =
                has_lateral.then(|| chain.lines_for(site, &lateral_channels, None)).flatten();
            let centre_y = site.lanes[li].centre_y_m;
            let stations: Vec<f64> = if has_lateral {
                chain_stations.into_iter().filter(|y| *y != centre_y).collect()
            } else {
                Vec::new()
            };
            let lateral = match &lateral_lines {
                Some(centre_lines) if !stations.is_empty() => {
                    let mut ys = stations;
                    ys.push(centre_y);
                    ys.sort_by(f64::total_cmp);
                    let centre = ys.iter().position(|y| *y == centre_y).unwrap_or(0);
                    let mut st_lines = Vec::with_capacity(ys.len());
                    let mut own = Vec::with_capacity(ys.len());
                    for (k, &y) in ys.iter().enumerate() {
                        let at = (k != centre).then_some(y);
                        let missing = || {
                            IdentifyError::Site(format!(
                                "lane {}: station {y} m lost a line it was chosen for",
                                chain.lane
                            ))
                        };
                        let lat = chain.lines_for(site, &lateral_channels, at);
                        st_lines.push(lat.ok_or_else(missing)?);
                        own.push(chain.lines_for(site, &chain.channels, at).ok_or_else(missing)?);
                    }
                    Some(Lateral { ys, centre, lines: st_lines, own })
                }
                _ => None,
            };
            chains.push(ChainCtx {
                chain,
                iso_basis,
                global_basis,
                gauge_basis,
                lateral_lines,
                lateral,
                modes,
                transfer,
                gauge_steps,
            });
        }
        Ok(Identifier {
            settings: s,
            fs: site.sample_rate_hz,
            n_channels: site.channels.len(),
            chains,
            lateral_channels,
        })
    }

    /// The settings in use.
    pub fn settings(&self) -> &IdentifySettings {
        &self.settings
    }

    /// Identifies every vehicle in the window.
    pub fn identify(&self, window: &Window) -> Result<Vec<VehicleAxles>, IdentifyError> {
        window.check(self.n_channels, self.fs)?;
        let n = window.len();
        let s = &self.settings;
        let mut runs = Vec::new();
        let isos: Vec<Vec<Vec<f64>>> =
            self.chains.iter().map(|c| c.chain.isolated(window.raw)).collect();
        let mut dets = Vec::new();
        for (ctx, iso_raw) in self.chains.iter().zip(&isos) {
            dets.push(detect(&ctx.chain, iso_raw, self.fs, s, 0.0)?);
        }
        let event_max = dets.iter().map(|d| d.max_prominence).fold(0.0, f64::max);
        for ((ctx, iso_raw), det0) in self.chains.iter().zip(isos).zip(dets) {
            let det = if det0.max_prominence < event_max && self.chains.len() > 1 {
                detect(&ctx.chain, &iso_raw, self.fs, s, event_max)?
            } else {
                det0
            };
            let iso_proj = ctx.chain.project(&ctx.iso_basis, window.raw, 0, n);
            let global_proj =
                ctx.global_basis.as_ref().map(|b| ctx.chain.project(b, window.raw, 0, n));
            let gauge_proj =
                ctx.gauge_basis.as_ref().map(|b| ctx.chain.project(b, window.raw, 0, n));
            runs.push(ChainRun { iso_raw, iso_proj, global_proj, gauge_proj, det });
        }
        // Step 2: candidate axles of every chain (fitted when the method is the model fit).
        let mut uaxles: Vec<UAxle> = Vec::new();
        for (ci, (ctx, run)) in self.chains.iter().zip(&runs).enumerate() {
            let s_ref = ctx.chain.s_ref();
            let mut vehicles: Vec<VehicleModel> =
                run.det.seeds.iter().map(|sd| VehicleModel::free(sd.v, sd.taus.clone())).collect();
            let mut proms: Vec<Vec<f64>> =
                run.det.seeds.iter().map(|sd| sd.prominence_sigma.clone()).collect();
            if s.speed_method == SpeedMethod::ModelFit
                && !vehicles.is_empty()
                && let Some(f) =
                    self.fit_iso(ci, &self.view(&runs, ci, None), &vehicles, vehicles[0].v)
            {
                vehicles = f.vehicles.clone();
                proms = f
                    .amplitudes
                    .iter()
                    .zip(&f.amplitude_se)
                    .map(|(a, e)| a.iter().zip(e).map(|(a, e)| a / e.max(1e-300)).collect())
                    .collect();
            }
            for (veh, pr) in vehicles.iter().zip(&proms) {
                for (tau, p) in veh.taus.iter().zip(pr) {
                    if *p <= 0.0 {
                        continue;
                    }
                    let cand = UAxle {
                        v: veh.v,
                        t_entry: tau - s_ref / veh.v,
                        direction: ctx.chain.direction,
                        prominence: *p,
                    };
                    self.merge_axle(&mut uaxles, cand);
                }
            }
        }
        uaxles.sort_by(|a, b| a.t_entry.total_cmp(&b.t_entry));
        if uaxles.is_empty() {
            return Ok(Vec::new());
        }
        // Step 3: lane decision.
        let amps = self.chain_amplitudes(&runs, &uaxles);
        let mut lane_vehicles = self.lone_axles(self.decide_lanes(&uaxles, &amps), &uaxles, &amps);
        // Step 4: final fits.
        let mut out = Vec::new();
        if s.speed_method == SpeedMethod::ModelFit {
            let mut params: Vec<(f64, Vec<f64>)> = lane_vehicles
                .iter()
                .map(|lv| {
                    let v = lv.speed.unwrap_or_else(|| median_speed(&lv.axles, &uaxles));
                    let s_ref = self.chains[lv.chain].chain.s_ref();
                    // Each axle's own passage at s_ref (what was measured), not its entry time
                    // moved at another axle's speed.
                    (v, lv.axles.iter().map(|&a| uaxles[a].t_entry + s_ref / uaxles[a].v).collect())
                })
                .collect();
            let mut results: Vec<Option<Kept>>;
            // A vehicle cut in two by the clustering (its front read at a wrong speed before
            // the final fit) is joined when the two parts' fits overlap, and fitted again.
            let mut joins = 0;
            loop {
                results = vec![None; lane_vehicles.len()];
                // Interferers use the other vehicles' refined times: repeat when there are
                // several.
                let passes = if lane_vehicles.len() > 1 { s.interferer_passes } else { 1 };
                for pass in 0..passes {
                    // The outer-axle test (costly with many interferers) in the last round only.
                    let outer = pass + 1 == passes;
                    for (k, lv) in lane_vehicles.iter().enumerate() {
                        let interferers = self.interferers(lv.chain, k, &lane_vehicles, &params);
                        let own = VehicleModel::free(params[k].0, params[k].1.clone());
                        let run = &self.view(&runs, lv.chain, None);
                        if let Some((f, groups)) =
                            self.refine_vehicle(lv.chain, run, own, interferers.clone(), outer)
                        {
                            params[k] = (f.vehicles[0].v, f.vehicles[0].taus.clone());
                            results[k] = Some((f, groups, interferers));
                        }
                    }
                }
                let loads: Vec<f64> = results
                    .iter()
                    .map(|r| r.as_ref().map_or(0.0, |(f, _, _)| f.amplitudes[0].iter().sum()))
                    .collect();
                if joins >= MAX_JOIN_ROUNDS
                    || !self.join_cut_vehicles(
                        &mut lane_vehicles,
                        &mut params,
                        &loads,
                        &uaxles,
                        &amps,
                    )
                {
                    break;
                }
                joins += 1;
            }
            // Lateral positions: a vehicle off its lane's centre is fitted again (same axles)
            // with its chain's lines interpolated to where it drives.
            let mut lateral_y = vec![None; lane_vehicles.len()];
            let mut unplaced = vec![false; lane_vehicles.len()];
            let mut bases: Vec<Option<Bases>> = vec![None; lane_vehicles.len()];
            for k in 0..lane_vehicles.len() {
                match self.lateral_position(window, k, &lane_vehicles, &results) {
                    Some(Placement::At(y)) => {
                        lateral_y[k] = Some(y);
                        bases[k] = self.lateral_bases(lane_vehicles[k].chain, y);
                    }
                    Some(Placement::Unplaced) => unplaced[k] = true,
                    None => {}
                }
            }
            for (k, lv) in lane_vehicles.iter().enumerate() {
                let (Some(b), Some((f, _, interferers))) = (&bases[k], &results[k]) else {
                    continue;
                };
                let view = self.view(&runs, lv.chain, Some(b));
                let own = VehicleModel { free: true, speed_free: true, ..f.vehicles[0].clone() };
                let all = with_interferers(own, interferers);
                let v0 = f.vehicles[0].v;
                let refit = self.fit_iso(lv.chain, &view, &all, v0).filter(|g| {
                    let v = g.vehicles[0].v;
                    g.vehicles[0].taus.windows(2).all(|w| w[1] > w[0])
                        && !s.at_speed_bound(v)
                        && (v / v0 - 1.0).abs() <= s.lateral_refit_max_change
                });
                // The refit replaces the fit; its groups and interferers stay.
                match (refit, results[k].as_mut()) {
                    (Some(g), Some(kept)) => kept.0 = g,
                    _ => bases[k] = None,
                }
            }
            for (k, lv) in lane_vehicles.iter().enumerate() {
                if let Some((f, groups, interferers)) = &results[k] {
                    let run = &self.view(&runs, lv.chain, bases[k].as_ref());
                    let mut f = f.clone();
                    if let Some(g) = self.refine_global(lv.chain, run, &f, interferers) {
                        f = g;
                    }
                    if let Some(g) = self.refine_gauge_speed(lv, run, &f, interferers) {
                        f = g;
                    }
                    if let Some(g) = self.refine_load_slope(lv.chain, run, &f, groups, interferers)
                    {
                        f = g;
                    }
                    if let Some(g) = self.refine_accel(lv.chain, run, &f, interferers) {
                        f = g;
                    }
                    if let Some(v) = self.record_from_fit(lv, run, &f, groups) {
                        // A fit that ends at a speed bound has not found the vehicle's speed:
                        // the detection's (cross-correlation or seed) figures replace it when
                        // they are inside the bounds.
                        if self.settings.at_speed_bound(v.speed_mps)
                            && let Some(d) = self.record_from_detection(lv, run, &uaxles)
                            && !self.settings.at_speed_bound(d.speed_mps)
                        {
                            out.push(d);
                            continue;
                        }
                        let mut v = v;
                        v.quality.lateral_y_m = lateral_y[k];
                        v.quality.lateral_unplaced = unplaced[k];
                        out.push(v);
                    }
                }
            }
        } else {
            for lv in &lane_vehicles {
                let run = &self.view(&runs, lv.chain, None);
                if let Some(v) = self.record_from_detection(lv, run, &uaxles) {
                    out.push(v);
                }
            }
        }
        let mut out = self.sort_out_echoes(out);
        out.sort_by(|a, b| a.lane.cmp(&b.lane).then(a.t0_s.total_cmp(&b.t0_s)));
        Ok(out)
    }

    /// Chain `ci`'s data of this call with `bases` (`None`: the lane's centre ones).
    fn view<'a>(
        &'a self,
        runs: &'a [ChainRun],
        ci: usize,
        bases: Option<&'a Bases>,
    ) -> RunView<'a> {
        let ctx = &self.chains[ci];
        match bases {
            Some((iso, gauge)) => RunView { data: &runs[ci], iso, gauge: gauge.as_ref() },
            None => {
                RunView { data: &runs[ci], iso: &ctx.iso_basis, gauge: ctx.gauge_basis.as_ref() }
            }
        }
    }

    /// Chain `ci`'s bases for a vehicle at lateral position `y` (m): its gauges' lines
    /// interpolated linearly between the two stations around `y` (kept within the stations).
    /// Linear, not a higher order: the lines change shape with kinks in y (where a wheel
    /// crosses a girder), and a cubic through stations 0.5 m apart read a vehicle on the
    /// roadway's centre worse than the linear (−0.5 against −0.4 % in speed). `None` without
    /// stations, within 1 mm of the lane's centre (its own bases), or when a basis cannot be
    /// built.
    fn lateral_bases(&self, ci: usize, y: f64) -> Option<Bases> {
        let ctx = &self.chains[ci];
        let lat = ctx.lateral.as_ref()?;
        if (y - lat.ys[lat.centre]).abs() < 1e-3 {
            return None;
        }
        let last = lat.ys.len() - 1;
        let y = y.clamp(lat.ys[0], lat.ys[last]);
        let k = lat.ys.partition_point(|s| *s <= y).clamp(1, last) - 1;
        let w = ((y - lat.ys[k]) / (lat.ys[k + 1] - lat.ys[k])).clamp(0.0, 1.0);
        let lines: Vec<Pwl> = lat.own[k]
            .iter()
            .zip(&lat.own[k + 1])
            .map(|(a, b)| Pwl::combine(&[(1.0 - w, a), (w, b)]))
            .collect::<Option<_>>()?;
        let iso = ctx.chain.isolated_basis_with(&ctx.modes, Some(&lines), ctx.transfer).ok()?;
        let gauge = ctx.gauge_steps.then(|| ctx.chain.gauge_basis(lines));
        Some((iso, gauge))
    }

    /// Lateral position of lane vehicle `k` ([`crate::lateral`]): its fitted axles on each
    /// station's lines of the lateral channels, every other fitted vehicle of the window on
    /// its lane's centre lines. `None` (not estimated) without stations, without a fit, or
    /// when the rows are too few or the normal equations singular.
    fn lateral_position(
        &self,
        window: &Window,
        k: usize,
        lvs: &[LaneVehicle],
        results: &[Option<Kept>],
    ) -> Option<Placement> {
        let ctx = &self.chains[lvs[k].chain];
        let lat = ctx.lateral.as_ref()?;
        let own = &results[k].as_ref()?.0.vehicles[0];
        let mut others = Vec::new();
        for (o, lv) in lvs.iter().enumerate() {
            if o == k {
                continue;
            }
            let Some((f, _, _)) = &results[o] else { continue };
            let octx = &self.chains[lv.chain];
            others.push(LateralVehicle {
                model: &f.vehicles[0],
                s_ref: octx.chain.s_ref(),
                lines: octx.lateral_lines.as_deref()?,
            });
        }
        // The vehicle's crossing: its first axle at the lines' first non-zero travel position
        // to its last axle past their last.
        let (mut a, mut b) = (f64::MAX, f64::MIN);
        for l in &lat.lines[lat.centre] {
            let (x, y) = l.support();
            a = a.min(x);
            b = b.max(y);
        }
        let s_ref = ctx.chain.s_ref();
        let traj = own.trajectory();
        let first = traj.axle(*own.taus.first()?);
        let last = traj.axle(*own.taus.last()?);
        let t_from = own.taus.first()? + first.time_to(a - s_ref);
        let t_to = own.taus.last()? + last.time_to(b - s_ref);
        let n = window.len();
        let from = ((t_from * self.fs).floor().max(0.0) as usize).min(n);
        let to = ((t_to * self.fs).ceil().max(0.0) as usize).min(n);
        let step = (self.fs / self.settings.lateral_row_rate_hz).ceil().max(1.0) as usize;
        let data: Vec<&[f64]> =
            self.lateral_channels.iter().map(|&c| window.raw[c].as_slice()).collect();
        let stations: Vec<&[Pwl]> = lat.lines.iter().map(Vec::as_slice).collect();
        let rss = lateral::station_rss(
            &data,
            self.fs,
            (from, to, step),
            (own, s_ref),
            &stations,
            &others,
        )?;
        Some(lateral::minimum(&lat.ys, &rss).map_or(Placement::Unplaced, Placement::At))
    }

    /// Joins two vehicles of one chain that the final fits left overlapping (the first axle
    /// of one at or before the last of the other: impossible in one lane): one vehicle the
    /// step-2 fits had cut in two (under noise a light steer axle's seed speed can be far off,
    /// the clustering, [`Self::decide_lanes`], then starts a vehicle at the next axle, and the
    /// front part's final fit takes one of the rear part's axles at its wrong speed).
    /// Vehicles that do not overlap stay apart, however close: a truck following another at
    /// the same speed is split or kept by the weighing's class test. The joined vehicle starts
    /// from the speed of the part of the larger summed load `loads` (the first on a tie) with
    /// both parts' passage times. Whether anything was joined.
    fn join_cut_vehicles(
        &self,
        lvs: &mut Vec<LaneVehicle>,
        params: &mut Vec<(f64, Vec<f64>)>,
        loads: &[f64],
        ua: &[UAxle],
        amps: &[Vec<f64>],
    ) -> bool {
        let s = &self.settings;
        let mut order: Vec<usize> = (0..lvs.len()).filter(|&k| !params[k].1.is_empty()).collect();
        order.sort_by(|&a, &b| {
            lvs[a].chain.cmp(&lvs[b].chain).then(params[a].1[0].total_cmp(&params[b].1[0]))
        });
        let pair = order.windows(2).find_map(|w| {
            let (a, b) = (w[0], w[1]);
            let ((_, ta), (_, tb)) = (&params[a], &params[b]);
            let (last, first) = (ta.last()?, tb.first()?);
            let same_chain = lvs[a].chain == lvs[b].chain;
            let room = ta.len() + tb.len() <= s.max_axles;
            (same_chain && room && first <= last).then_some((a, b))
        });
        let Some((a, b)) = pair else { return false };
        let v = if loads[b] > loads[a] { params[b].0 } else { params[a].0 };
        let (lb, mut pb) = (lvs.remove(b), params.remove(b));
        let a = if b < a { a - 1 } else { a };
        let lv = &mut lvs[a];
        lv.axles.extend(lb.axles);
        lv.axles.sort_by(|&x, &y| ua[x].t_entry.total_cmp(&ua[y].t_entry));
        lv.cross_ratio = cross_ratio(amps, lv.chain, &lv.axles);
        lv.speed = Some(v);
        let p = &mut params[a];
        p.0 = v;
        p.1.append(&mut pb.1);
        p.1.sort_by(f64::total_cmp);
        true
    }

    fn merge_axle(&self, list: &mut Vec<UAxle>, cand: UAxle) {
        let tol = 0.35 * self.min_base();
        for u in list.iter_mut() {
            if u.direction == cand.direction
                && (u.v - cand.v).abs() <= 0.25 * u.v
                && (u.t_entry - cand.t_entry).abs() * u.v <= tol
            {
                if cand.prominence > u.prominence {
                    *u = cand;
                }
                return;
            }
        }
        list.push(cand);
    }

    /// Amplitude of every merged axle on every chain (all axles present, times fixed).
    fn chain_amplitudes(&self, runs: &[ChainRun], ua: &[UAxle]) -> Vec<Vec<f64>> {
        let mut out = Vec::new();
        for (ci, ctx) in self.chains.iter().enumerate() {
            let run = &self.view(runs, ci, None);
            let s_ref = ctx.chain.s_ref();
            let idx: Vec<usize> =
                (0..ua.len()).filter(|&a| ua[a].direction == ctx.chain.direction).collect();
            let vehicles: Vec<VehicleModel> = idx
                .iter()
                .map(|&a| VehicleModel::fixed(ua[a].v, vec![ua[a].t_entry + s_ref / ua[a].v]))
                .collect();
            let mut amps = vec![0.0; ua.len()];
            if !vehicles.is_empty()
                && let Some(f) =
                    self.fit_iso(ci, run, &vehicles, median(ua.iter().map(|u| u.v).collect()))
            {
                for (k, &a) in idx.iter().enumerate() {
                    amps[a] = f.amplitudes[k][0].max(0.0);
                }
            }
            out.push(amps);
        }
        out
    }

    fn decide_lanes(&self, ua: &[UAxle], amps: &[Vec<f64>]) -> Vec<LaneVehicle> {
        let r = self.settings.cross_lane_ratio;
        let nc = self.chains.len();
        // Clusters: consecutive axles of one direction within max spacing and similar speed.
        // An axle whose amplitude on every chain is below min_relative_axle_load of the event's
        // largest is no axle (the residue of a fit on a chain far from every vehicle).
        let top_all = amps.iter().flatten().fold(0.0, |m: f64, x| m.max(*x));
        let strong = |a: usize| {
            (0..nc).any(|c| amps[c][a] >= self.settings.min_relative_axle_load * top_all)
        };
        let mut clusters: Vec<Vec<usize>> = Vec::new();
        for a in (0..ua.len()).filter(|&a| strong(a)) {
            let joined = clusters.iter_mut().find(|c| {
                let l = *c.last().unwrap_or(&a);
                ua[l].direction == ua[a].direction
                    && (ua[a].t_entry - ua[l].t_entry) * ua[l].v <= self.settings.max_axle_spacing_m
                    && (ua[a].v - ua[l].v).abs() <= 0.25 * ua[l].v
            });
            match joined {
                Some(c) => c.push(a),
                None => clusters.push(vec![a]),
            }
        }
        let mut out = Vec::new();
        for cl in clusters {
            let best =
                |a: usize| (0..nc).max_by(|&x, &y| amps[x][a].total_cmp(&amps[y][a])).unwrap_or(0);
            let mut clear_lanes: Vec<usize> = Vec::new();
            for &a in &cl {
                let c = best(a);
                let top = amps[c][a];
                if top > 0.0
                    && (0..nc).filter(|&o| o != c).all(|o| amps[o][a] < r * top)
                    && !clear_lanes.contains(&c)
                {
                    clear_lanes.push(c);
                }
            }
            if clear_lanes.is_empty() {
                let c = (0..nc)
                    .max_by(|&x, &y| {
                        let sx: f64 = cl.iter().map(|&a| amps[x][a]).sum();
                        let sy: f64 = cl.iter().map(|&a| amps[y][a]).sum();
                        sx.total_cmp(&sy)
                    })
                    .unwrap_or(0);
                let cross_ratio = cross_ratio(amps, c, &cl);
                out.push(LaneVehicle { chain: c, axles: cl.clone(), cross_ratio, speed: None });
                continue;
            }
            // Unmix: chain c reads lane l's axle at M[c][l] of lane l's own chain, estimated from
            // the clear axles (median ratio; by symmetry from the transposed pair if a lane has
            // no clear axle); each axle's per-lane loads a = M⁻¹·A.
            let mut m = DMatrix::<f64>::identity(nc, nc);
            for l in 0..nc {
                for c in 0..nc {
                    if c == l {
                        continue;
                    }
                    let ratios: Vec<f64> = cl
                        .iter()
                        .filter(|&&a| best(a) == l && clear_lanes.contains(&l) && amps[l][a] > 0.0)
                        .map(|&a| amps[c][a] / amps[l][a])
                        .collect();
                    if !ratios.is_empty() {
                        m[(c, l)] = median(ratios);
                    }
                }
            }
            for l in 0..nc {
                for c in 0..nc {
                    if c != l && !clear_lanes.contains(&l) {
                        m[(c, l)] = m[(l, c)];
                    }
                }
            }
            let minv = m.clone().try_inverse().unwrap_or_else(|| DMatrix::identity(nc, nc));
            let mut per_lane: Vec<Vec<usize>> = vec![Vec::new(); nc];
            for &a in &cl {
                let av = DVector::from_iterator(nc, (0..nc).map(|c| amps[c][a]));
                let loads = (&minv * av).map(|x| x.max(0.0));
                let top = loads.max();
                if !(top.is_finite() && top > 0.0) {
                    continue;
                }
                for l in 0..nc {
                    if loads[l] >= self.settings.shared_axle_min_ratio * top {
                        per_lane[l].push(a);
                    }
                }
            }
            for (c, axles) in per_lane.into_iter().enumerate() {
                if axles.is_empty() {
                    continue;
                }
                let cross_ratio = cross_ratio(amps, c, &axles);
                out.push(LaneVehicle { chain: c, axles, cross_ratio, speed: None });
            }
        }
        out
    }

    /// Lane vehicles of fewer than `min_vehicle_axles` axles ("lone" ones) each join the
    /// nearest vehicle of their chain within `max_axle_spacing_m` (a vehicle whose axles were
    /// read apart, at different speeds: on a rough road bounce scatters the seeds' speeds past
    /// the clustering's 25 %); a host that had enough axles starts its final fit from its own
    /// speed, not one moved by the joined axle's. (Echoes of another lane's vehicle are
    /// dropped after the final fit, [`Identifier::drop_echoes`]: a lone vehicle here may still
    /// gain its missing axles there.)
    fn lone_axles(
        &self,
        mut lvs: Vec<LaneVehicle>,
        ua: &[UAxle],
        amps: &[Vec<f64>],
    ) -> Vec<LaneVehicle> {
        let s = &self.settings;
        let few = |lv: &LaneVehicle| lv.axles.len() < s.min_vehicle_axles;
        // Distance (m) between two axle sets at the slower of the speeds.
        let gap = |a: &[usize], b: &[usize]| {
            a.iter()
                .flat_map(|&i| b.iter().map(move |&j| (i, j)))
                .map(|(i, j)| (ua[i].t_entry - ua[j].t_entry).abs() * ua[i].v.min(ua[j].v))
                .fold(f64::MAX, f64::min)
        };
        loop {
            let pair =
                (0..lvs.len()).flat_map(|k| (0..lvs.len()).map(move |o| (k, o))).find(|&(k, o)| {
                    k != o
                        && few(&lvs[o])
                        && lvs[k].chain == lvs[o].chain
                        && gap(&lvs[k].axles, &lvs[o].axles) <= s.max_axle_spacing_m
                });
            let Some((k, o)) = pair else { break };
            let lone = lvs.remove(o);
            let host = &mut lvs[if k > o { k - 1 } else { k }];
            if !few(host) && host.speed.is_none() {
                host.speed = Some(median_speed(&host.axles, ua));
            }
            for a in lone.axles {
                if !host.axles.contains(&a) {
                    host.axles.push(a);
                }
            }
            host.axles.sort_by(|&x, &y| ua[x].t_entry.total_cmp(&ua[y].t_entry));
            host.cross_ratio = cross_ratio(amps, host.chain, &host.axles);
        }
        lvs
    }

    /// Another lane's vehicle's echoes dropped or marked ([`crate::echo`]), positions near
    /// within half the shortest VSSB base.
    fn sort_out_echoes(&self, out: Vec<VehicleAxles>) -> Vec<VehicleAxles> {
        let s = &self.settings;
        let test = echo::EchoTest {
            min_vehicle_axles: s.min_vehicle_axles,
            cross_lane_ratio: s.cross_lane_ratio,
            near_m: 0.5 * self.min_base(),
            join_speed_ratio: (s.join_straddling_speed_ratio > 0.0)
                .then_some(s.join_straddling_speed_ratio),
            join_max_gap_m: s.max_axle_spacing_m,
        };
        let s_ref = |lane: u32| {
            self.chains.iter().find(|c| c.chain.lane == lane).map_or(0.0, |c| c.chain.s_ref())
        };
        let out = echo::join_straddling(out, &test, s_ref);
        echo::sort_out(out, &test, s_ref)
    }

    /// Other vehicles' axles, as fixed single-axle vehicles at chain `chain`'s reference.
    fn interferers(
        &self,
        chain: usize,
        own: usize,
        lvs: &[LaneVehicle],
        params: &[(f64, Vec<f64>)],
    ) -> Vec<VehicleModel> {
        let s_ref = self.chains[chain].chain.s_ref();
        let dir = self.chains[chain].chain.direction;
        let mut out: Vec<VehicleModel> = Vec::new();
        for (k, lv) in lvs.iter().enumerate() {
            if k == own || self.chains[lv.chain].chain.direction != dir {
                continue;
            }
            let (v, taus) = &params[k];
            let shift = (s_ref - self.chains[lv.chain].chain.s_ref()) / v;
            for t in taus {
                let t = t + shift;
                let dup = params[own].1.iter().any(|o| (o - t).abs() * v < COINCIDENT_M)
                    || out.iter().any(|o| (o.taus[0] - t).abs() * v < 1e-3);
                if !dup {
                    out.push(VehicleModel::fixed(*v, vec![t]));
                }
            }
        }
        out
    }

    /// The shortest VSSB base of every chain (m).
    fn min_base(&self) -> f64 {
        self.chains.iter().map(|c| c.chain.min_base()).fold(f64::MAX, f64::min)
    }

    fn margin_s(&self, v: f64, lp: Option<&Lowpass>) -> f64 {
        let base = self.min_base();
        let f = lp.map_or(0.0, |l| 3.0 / l.cutoff_hz());
        (0.5 * base / v).max(f).max(0.05)
    }

    /// Fits `vehicles` on chain `ci`'s isolated fit signals.
    fn fit_iso(
        &self,
        ci: usize,
        run: &RunView<'_>,
        vehicles: &[VehicleModel],
        v_filter: f64,
    ) -> Option<FitResult> {
        let ctx = &self.chains[ci];
        self.fit_signals(ctx, run.iso, &run.iso_proj, vehicles, v_filter, self.model(None))
    }

    /// Like [`Self::fit_iso`] on fixed rows (crop and block size: fits compared by their
    /// criterion must share both).
    fn fit_iso_crop(
        &self,
        ci: usize,
        run: &RunView<'_>,
        vehicles: &[VehicleModel],
        v_filter: f64,
        crop: Rows,
    ) -> Option<FitResult> {
        let ctx = &self.chains[ci];
        self.fit_signals(ctx, run.iso, &run.iso_proj, vehicles, v_filter, self.model(Some(crop)))
    }

    /// Samples per fit row (block mean) for a vehicle at `v` on chain `ctx`: see
    /// `IdentifySettings::fit_blocks_per_base`; 1 where the model cannot be block-averaged.
    fn fit_block(&self, ctx: &ChainCtx, v: f64, spline: bool) -> usize {
        let s = &self.settings;
        let k = s.fit_blocks_per_base;
        if k > 0.0 && s.fit_lowpass_cycles.is_none() && !spline && s.load_variation_order == 0 {
            ((self.fs * ctx.chain.min_base() / (v * k)).floor() as usize).max(1)
        } else {
            1
        }
    }

    /// Samples covered by `vehicles`' responses on `basis`, widened by `extra` m each side.
    fn crop_for(
        &self,
        ctx: &ChainCtx,
        basis: &FitBasis,
        vehicles: &[VehicleModel],
        v_filter: f64,
        extra: f64,
        n: usize,
    ) -> (usize, usize) {
        let s_ref = ctx.chain.s_ref();
        let (mut a, mut b) = (f64::MAX, f64::MIN);
        for r in &basis.responses {
            let (x, y) = r.support();
            a = a.min(x);
            b = b.max(y);
        }
        let any_free = vehicles.iter().any(|v| v.free);
        let (mut t_lo, mut t_hi) = (f64::MAX, f64::MIN);
        for veh in vehicles.iter().filter(|v| v.free || !any_free) {
            for t in &veh.taus {
                t_lo = t_lo.min(t + (a - extra - s_ref) / veh.v);
                t_hi = t_hi.max(t + (b + extra - s_ref) / veh.v);
            }
        }
        let lp = self.settings.fit_lowpass_cycles.and_then(|c| {
            Lowpass::new(self.settings.lowpass_order, c * v_filter / ctx.chain.min_base(), self.fs)
                .ok()
        });
        let m = self.margin_s(v_filter, lp.as_ref());
        let from = (((t_lo - m) * self.fs).floor().max(0.0) as usize).min(n);
        let to = (((t_hi + m) * self.fs).ceil().max(0.0) as usize).min(n);
        (from, to)
    }

    /// The site's fit model on rows `crop`: each axle's load a polynomial of
    /// `load_variation_order`, no spline.
    fn model(&self, crop: Option<Rows>) -> Model {
        Model {
            crop,
            spline: None,
            load_order: self.settings.load_variation_order,
            oscillation: None,
        }
    }

    /// Fits `vehicles` on the fit signals `proj` of `basis` with `model`.
    fn fit_signals(
        &self,
        ctx: &ChainCtx,
        basis: &FitBasis,
        proj: &[Vec<f64>],
        vehicles: &[VehicleModel],
        v_filter: f64,
        model: Model,
    ) -> Option<FitResult> {
        self.with_problem((ctx, basis, proj), vehicles, v_filter, model, |p| p.fit(vehicles))
    }

    /// `then` on the fit problem of `vehicles` on the fit signals `proj` of `basis` (chain
    /// `ctx`'s) with `model`: its rows, block means, low-pass and amplitude groups.
    fn with_problem<R>(
        &self,
        (ctx, basis, proj): (&ChainCtx, &FitBasis, &[Vec<f64>]),
        vehicles: &[VehicleModel],
        v_filter: f64,
        model: Model,
        then: impl FnOnce(&Problem) -> Option<R>,
    ) -> Option<R> {
        let Model { crop, spline, load_order, oscillation } = model;
        let s = &self.settings;
        let n = proj.first()?.len();
        let lp = match s.fit_lowpass_cycles {
            Some(c) => Some(
                Lowpass::new(s.lowpass_order, c * v_filter / ctx.chain.min_base(), self.fs).ok()?,
            ),
            None => None,
        };
        let s_ref = ctx.chain.s_ref();
        let Rows { from, to, block } = crop.unwrap_or_else(|| {
            let (from, to) = self.crop_for(ctx, basis, vehicles, v_filter, 0.0, n);
            Rows { from, to, block: self.fit_block(ctx, v_filter, spline.is_some()) }
        });
        if to <= from + 8 {
            return None;
        }
        let rows = (to - from) / block;
        let data: Vec<Vec<f64>> = match &lp {
            Some(l) => proj
                .iter()
                .map(|x| l.apply(x).map(|f| f[from..to].to_vec()))
                .collect::<Result<_, _>>()
                .ok()?,
            None => proj
                .iter()
                .map(|x| {
                    x[from..from + rows * block]
                        .chunks_exact(block)
                        .map(|c| c.iter().sum::<f64>() / block as f64)
                        .collect()
                })
                .collect(),
        };
        if let Some(l) = &lp
            && to - from < l.min_len()
        {
            return None;
        }
        let mut groups: Vec<Vec<crate::pwl::Pwl>> =
            if s.amplitude_per_vssb && !basis.components.is_empty() {
                basis.components.clone()
            } else {
                vec![basis.responses.clone()]
            };
        // Transfer forces (not with a load spline: the global basis has none).
        let n_nuisance = if spline.is_none() { basis.nuisance.len() } else { 0 };
        if n_nuisance > 0 {
            groups.extend(basis.nuisance.iter().cloned());
        }
        let prob = Problem {
            fs: self.fs,
            t0: from as f64 / self.fs,
            block,
            signals: &data,
            groups: &groups,
            multiples: crate::fit::shape_multiples(&groups),
            n_nuisance,
            lowpass: lp.as_ref(),
            s_ref,
            load_order,
            spline: spline.map(|dt| {
                let (a, b) = basis.responses.iter().fold((f64::MAX, f64::MIN), |(a, b), r| {
                    (a.min(r.support().0), b.max(r.support().1))
                });
                (((b - a) / (v_filter * dt)).ceil().max(1.0) as usize, (a, b))
            }),
            t_c: (ctx.chain.extent().1 - ctx.chain.extent().0) / (2.0 * v_filter),
            baseline_terms: 1,
            oscillation,
            v_bounds: (s.min_speed_mps, s.max_speed_mps),
            a_max: s.max_accel_mps2,
            max_iterations: s.fit_max_iterations,
            rel_tolerance: s.fit_rel_tolerance,
        };
        then(&prob)
    }

    /// Final fit of one vehicle on its chain with model-order selection and group tests, and
    /// with `outer` the outer-axle test ([`Self::outer_axle`]). Returns the fit (vehicle 0 is
    /// the own one) and the group flag of each own position.
    fn refine_vehicle(
        &self,
        ci: usize,
        run: &RunView<'_>,
        own: VehicleModel,
        interferers: Vec<VehicleModel>,
        outer: bool,
    ) -> Option<(FitResult, Vec<Vec<usize>>)> {
        let s = &self.settings;
        let pen = s.order_penalty;
        let n = run.iso_proj.first()?.len();
        let ctx = &self.chains[ci];
        let (from, to) = self.crop_for(
            ctx,
            run.iso,
            std::slice::from_ref(&own),
            own.v,
            0.5 * s.max_axle_spacing_m,
            n,
        );
        let crop = Rows { from, to, block: self.fit_block(ctx, own.v, false) };
        let fit = |own: &VehicleModel| {
            let all = with_interferers(own.clone(), &interferers);
            self.fit_iso_crop(ci, run, &all, own.v, crop)
        };
        // A fit judged with the speed held (a split, an added axle), refitted with it free.
        let refit_free = |judged: &FitResult| {
            fit(&VehicleModel { speed_free: true, ..judged.vehicles[0].clone() })
        };
        let mut best = fit(&own)?;
        // Prune: non-physical axles first, then insignificant ones by the criterion.
        loop {
            let veh = &best.vehicles[0];
            if veh.taus.len() <= 1 {
                break;
            }
            let amps = &best.amplitudes[0];
            let top = amps.iter().fold(0.0, |m: f64, a| m.max(*a));
            let mut drop: Option<usize> = None;
            if let Some(i) = amps.iter().position(|a| *a <= s.min_relative_axle_load * top) {
                drop = Some(i);
            }
            if drop.is_none() {
                for i in 1..veh.taus.len() {
                    if (veh.taus[i] - veh.taus[i - 1]) * veh.v < s.min_axle_spacing_m {
                        drop = Some(if amps[i] < amps[i - 1] { i } else { i - 1 });
                        break;
                    }
                }
            }
            let forced = drop.is_some();
            if drop.is_none() {
                let z: Vec<f64> = amps
                    .iter()
                    .zip(&best.amplitude_se[0])
                    .map(|(a, e)| a / e.max(1e-300))
                    .collect();
                drop = (0..z.len()).min_by(|&a, &b| z[a].total_cmp(&z[b]));
            }
            let Some(i) = drop else { break };
            let mut cand = veh.clone();
            cand.taus.remove(i);
            match fit(&cand) {
                Some(f) if forced || f.criterion(pen) < best.criterion(pen) => best = f,
                _ => break,
            }
        }
        // Outer axles: one more axle ahead of or behind the vehicle, tested on the gauges' own
        // strains, which see a light axle over the whole span instead of one VSSB base; before
        // the isolated add step (so that it does not place a sub-axle for the missing axle's
        // misfit) and after the group splits (the vehicle's speed and axles are then closer).
        let add_outer = |mut best: FitResult| {
            while outer && best.vehicles[0].taus.len() < s.max_axles {
                let Some(t_new) = self.outer_axle(ci, run, &best, &interferers) else { break };
                let mut cand = best.vehicles[0].clone();
                cand.taus.push(t_new);
                cand.taus.sort_by(f64::total_cmp);
                match fit(&cand) {
                    Some(f) if self.plausible_axles(&f) => best = f,
                    _ => break,
                }
            }
            best
        };
        best = add_outer(best);
        let n_after_outer = best.vehicles[0].taus.len();
        // Add: the residual's matched filter for one more axle. One that ends closer than the
        // VSSB resolution to another is a sub-axle of that position: it passes the group
        // split's test (`group_split_penalty`, the effective rows, a plausible group) instead.
        let res = self.group_spacing(ci);
        let added = |f: &FitResult, base: &FitResult, k: usize| {
            let fv = &f.vehicles[0];
            let members = group_members(fv, res);
            let Some(g) = members.iter().find(|g| g.contains(&k)) else { return false };
            if g.len() == 1 {
                return f.criterion(pen) < base.criterion(pen);
            }
            g.len() <= s.group_max_axles
                && self.split_wins(f, base)
                && (!s.report_group_axles || self.plausible_group(fv, &f.amplitudes[0], g))
        };
        while best.vehicles[0].taus.len() < s.max_axles {
            let veh = best.vehicles[0].clone();
            let Some(t_new) = self.matched_filter_peak(ci, run, &best, &veh) else { break };
            let mut cand = veh.clone();
            cand.taus.push(t_new);
            cand.taus.sort_by(f64::total_cmp);
            let k = cand.taus.iter().position(|t| *t == t_new).unwrap_or(0);
            // Judged at the vehicle's fitted speed, as a group split is: a new axle may not buy
            // its gain with a speed change (one dynamically loaded axle's peaks at two VSSBs
            // read as two axles at a wrong speed); an accepted one is refitted with it free.
            let hold = s.add_axle_speed_held && cand.speed_free;
            cand.speed_free &= !hold;
            let Some(mut judged) =
                fit(&cand).filter(|f| added(f, &best, k) && self.plausible_axles(f))
            else {
                break;
            };
            if hold {
                // Free for the later steps also when the free refit fails or is implausible.
                judged.vehicles[0].speed_free = true;
                judged = refit_free(&judged).filter(|f| self.plausible_axles(f)).unwrap_or(judged);
            }
            best = judged;
        }
        // Groups: consecutive fitted axles closer than the VSSB resolution are one position;
        // each position is then tested for unresolved sub-axles by splitting its fitted axles.
        let mut members = group_members(&best.vehicles[0], res);
        if s.group_split_test {
            let mut p = 0;
            while p < members.len() {
                let mut accepted = false;
                if members[p].len() < s.group_max_axles {
                    // The gauge fit of the unsplit vehicle for `group_split_gauges`, made once
                    // for the candidates that share its rows.
                    let mut gauge_base: Option<GaugeBase> = None;
                    for mut cand in split_candidates(&best.vehicles[0], &members[p], res) {
                        // Judged at the vehicle's fitted speed: a sub-axle may not buy its
                        // gain with a speed change (that is the misfit of bounce or of
                        // roughness being absorbed); an accepted split is then refitted with
                        // the speed free.
                        cand.speed_free = false;
                        let Some(judged) = fit(&cand) else { continue };
                        let iso = self.split_margin(&judged, &best);
                        // Refused on the isolated strains alone: the gauge strains' evidence
                        // (the outer-axle test's margin) added to theirs.
                        let wins = iso > 0.0
                            || (s.group_split_gauges
                                && self
                                    .cached_gauge_margin(
                                        ci,
                                        run,
                                        &mut gauge_base,
                                        &best.vehicles[0],
                                        &judged.vehicles[0],
                                        &interferers,
                                    )
                                    .is_some_and(|g| iso + g > 0.0));
                        if !wins {
                            continue;
                        }
                        let Some(f) = refit_free(&judged) else { continue };
                        let m2 = group_members(&f.vehicles[0], res);
                        let fv = &f.vehicles[0];
                        let total: f64 =
                            m2.get(p).map_or(0.0, |g| g.iter().map(|&k| f.amplitudes[0][k]).sum());
                        let near_interferer = m2.get(p).is_some_and(|g| {
                            g.iter().any(|&k| {
                                interferers.iter().any(|o| {
                                    o.taus.iter().any(|t| {
                                        (t - fv.taus[k]).abs() * fv.v
                                            < 0.35 * res.max(ctx.chain.min_base())
                                    })
                                })
                            })
                        });
                        // A split whose sub-axles the refit moves apart beyond the VSSB
                        // resolution has found an axle of a position of its own (a steer
                        // axle read merged with the group behind it at a wrong speed). It
                        // is judged by the axle-count criterion over the effective rows (over
                        // N, a rough road's 2-axle truck bought a third axle with a 30 %
                        // speed change), or, when it lies beyond the first or last position,
                        // by the outer-axle test's criterion on the gauges (inside the
                        // vehicle the gauge fit buys a phantom with the groups' load misfit).
                        let bv = &best.vehicles[0];
                        let outside = |a: Option<&f64>, b: Option<&f64>| {
                            a.zip(b).is_some_and(|(a, b)| (a - b).abs() * fv.v > 0.5 * res)
                        };
                        let beyond = outside(fv.taus.first(), bv.taus.first())
                            || outside(fv.taus.last(), bv.taus.last());
                        let new_position = s.split_new_position
                            && m2.len() == members.len() + 1
                            && fv.taus.len() <= s.max_axles
                            && self.plausible_axles(&f)
                            && (beats(&f, &best, pen, true)
                                || (beyond
                                    && self
                                        .gauge_margin(ci, run, bv, fv, &interferers)
                                        .is_some_and(|m| m > 0.0)));
                        let same_position = m2.len() == members.len()
                            && m2[p]
                                .iter()
                                .all(|&k| f.amplitudes[0][k] > s.min_relative_axle_load * total)
                            && (!s.report_group_axles
                                || self.plausible_group(fv, &f.amplitudes[0], &m2[p]));
                        let ok = (same_position || new_position)
                            && !near_interferer
                            && fv.taus.windows(2).all(|w| w[1] > w[0]);
                        if ok {
                            best = f;
                            members = m2;
                            accepted = true;
                            break;
                        }
                    }
                }
                if !accepted {
                    p += 1;
                }
            }
        }
        // The outer test again on the final axles and speed, unless the add and split steps
        // changed nothing (the fit is then the one the first test saw); an axle it adds is a
        // position of its own unless it falls within the VSSB resolution of the first or last.
        let n_axles = best.vehicles[0].taus.len();
        if n_axles != n_after_outer {
            best = add_outer(best);
            if best.vehicles[0].taus.len() > n_axles {
                members = group_members(&best.vehicles[0], res);
            }
        }
        Some((best, members))
    }

    /// Time (at s_ref) of one more axle of `f`'s own vehicle ahead of its first axle or behind
    /// its last (and with `outer_axle_inner` inside its spacings, a group's reach from both
    /// neighbours), found on the chain's gauge strains with the site's influence lines (Moses'
    /// model on this girder, the vehicle's speed and passage times held): the place along
    /// `[min_axle_spacing_m, max_axle_spacing_m]` on either side (or inside) where the extra
    /// axle lowers the residual most (with `outer_axle_joint`, where that and the isolated
    /// strains' gain together are largest), returned when it passes `outer_axle_penalty`'s
    /// criterion over the residual's effective rows with a plausible load. `None` without the
    /// lines or the test (`outer_axle_test`).
    fn outer_axle(
        &self,
        ci: usize,
        run: &RunView<'_>,
        f: &FitResult,
        interferers: &[VehicleModel],
    ) -> Option<f64> {
        let s = &self.settings;
        if !s.outer_axle_test {
            return None;
        }
        let veh = &f.vehicles[0];
        let v = veh.v;
        let (first, last) = (*veh.taus.first()?, *veh.taus.last()?);
        let crop = self.gauge_crop(ci, run, veh)?;
        let held =
            |taus: Vec<f64>, osc| self.gauge_fit_held(ci, run, v, taus, interferers, crop, osc);
        let (base, osc) =
            self.with_vibration(s.outer_axle_vibration, |osc| held(veh.taus.clone(), osc))?;
        // Where the extra axle may lie ([`Region`]): spacings d ∈ [d_lo, d_hi] from an axle
        // passing at t_a, on a lattice d = d_lo + j·step/5 (time t_a + sign·d/v, inserted at
        // index k): ahead of the first axle and behind the last (d_lo = `min_axle_spacing_m`,
        // d_hi = `max_axle_spacing_m`), and with `outer_axle_inner` inside every spacing
        // wide enough to hold an axle beyond the VSSB resolution of both neighbours.
        let step = s.outer_axle_step_m;
        let fine_step = step / 5.0;
        let (d_min, d_max) = (s.min_axle_spacing_m, s.max_axle_spacing_m);
        let n = veh.taus.len();
        let mut regions = vec![
            Region { t_a: first, sign: -1.0, d_lo: d_min, d_hi: d_max, k: 0 },
            Region { t_a: last, sign: 1.0, d_lo: d_min, d_hi: d_max, k: n },
        ];
        if s.outer_axle_inner {
            // Inside, a position of its own: a neighbour read as one position may hide a
            // group of up to `group_max_axles` axles within ±(g − 1)/2 resolutions of it, and
            // the new axle must lie a resolution beyond that (a sub-axle, or a group's axle
            // read apart from its group, is the group split's to judge).
            let res = self.group_spacing(ci);
            let reach = 0.5 * s.group_max_axles.saturating_sub(1) as f64 * res;
            let d_lo = d_min.max(res + reach);
            for (i, w) in veh.taus.windows(2).enumerate() {
                let spacing = (w[1] - w[0]) * v;
                if spacing >= 2.0 * d_lo {
                    let d_hi = spacing - d_lo;
                    regions.push(Region { t_a: w[0], sign: 1.0, d_lo, d_hi, k: i + 1 });
                }
            }
        }
        let j_max = |r: &Region| ((r.d_hi - r.d_lo) / fine_step + 1e-9).floor().max(0.0) as usize;
        let time = |r: usize, j: usize| {
            let reg = &regions[r];
            reg.t_a + reg.sign * (reg.d_lo + j as f64 * fine_step) / v
        };
        // With `outer_axle_joint` the isolated strains' gain at every lattice point (per
        // region), which the candidates' scores add to the gauges', and its bar.
        let iso: Option<(Vec<Vec<f64>>, f64)> = s
            .outer_axle_joint
            .then(|| {
                let times: Vec<f64> = (0..regions.len())
                    .flat_map(|r| (0..=j_max(&regions[r])).map(move |j| time(r, j)))
                    .collect();
                let (gains, bar) = self.isolated_added_gains(ci, run, veh, interferers, &times)?;
                let mut it = gains.into_iter();
                let per =
                    regions.iter().map(|r| it.by_ref().take(j_max(r) + 1).collect()).collect();
                Some((per, bar))
            })
            .flatten();
        let (ctx, basis, proj) = (&self.chains[ci], run.gauge?, run.gauge_proj.as_ref()?);
        let all = with_interferers(VehicleModel::fixed(v, veh.taus.clone()), interferers);
        let model = Model { oscillation: osc, ..self.model(Some(crop)) };
        // A candidate's score: the gauges' RSS, or with the isolated gains the joint
        // evidence's negative, −(N_eff·ln(RSS₀/RSS) + isolated gain); lower is better.
        let (rss0, neff0) = (base.rss.max(1e-300), base.effective_rows());
        let score = |r: usize, j: usize, rss: f64| match &iso {
            Some((g, _)) => -(neff0 * (rss0 / rss.max(1e-300)).ln() + g[r][j]),
            None => rss,
        };
        // A coarse search over every region (every fifth lattice point), then the lattice
        // around the best: the residual is smooth in d (the lines span the bridge). Each
        // candidate's fit is the base fit's one-axle update (`Problem::scan_added_axle`);
        // (region, lattice point, score) of those with a positive load.
        let search = |fit_at: &dyn Fn(f64) -> Option<AddedAxle>| {
            let scan = |pts: &[(usize, usize)]| -> Vec<(usize, usize, f64)> {
                let fit = |r, j| fit_at(time(r, j)).filter(|f| f.amplitude > 0.0);
                pts.iter()
                    .filter_map(|&(r, j)| fit(r, j).map(|f| (r, j, score(r, j, f.rss))))
                    .collect()
            };
            let coarse: Vec<(usize, usize)> = (0..regions.len())
                .flat_map(|r| (0..=j_max(&regions[r])).step_by(5).map(move |j| (r, j)))
                .collect();
            let mut cands = scan(&coarse);
            let &(r0, j0, _) = cands.iter().min_by(|a, b| a.2.total_cmp(&b.2))?;
            let fine: Vec<(usize, usize)> = (-4..=4_i64)
                .filter(|&i| i != 0)
                .filter_map(|i| usize::try_from(j0 as i64 + i).ok())
                .filter(|&j| j <= j_max(&regions[r0]))
                .map(|j| (r0, j))
                .collect();
            cands.extend(scan(&fine));
            Some(cands)
        };
        let mut cands = self.with_problem((ctx, basis, proj), &all, v, model, |p| {
            p.scan_added_axle(&all, 0, search).flatten()
        })?;
        // The best by the updates, confirmed by its full fit (which may, where the updates
        // cannot, give up an interferer's columns): the next best when its load is not
        // positive there.
        cands.sort_by(|a, b| a.2.total_cmp(&b.2));
        let found = cands.iter().take(3).find_map(|&(r, j, _)| {
            let (t, k) = (time(r, j), regions[r].k);
            let mut taus = veh.taus.clone();
            taus.insert(k, t);
            held(taus, osc).filter(|g| g.amplitudes[0][k] > 0.0).map(|g| (r, j, k, t, g))
        });
        let (r, j, k, t, g) = found?;
        let margin = self.gauge_gain_margin(&base, &g, 1);
        // With the isolated strains' evidence, the two looks' margins must sum above zero
        // too (the isolated one against the axle count's criterion): a phantom where both
        // have a little of the noise's gain passes neither alone.
        let joint_ok = iso.as_ref().is_none_or(|(g, bar)| margin + g[r][j] - bar > 0.0);
        let amps = &g.amplitudes[0];
        let top = amps.iter().fold(0.0, |m: f64, a| m.max(*a));
        (margin > 0.0 && joint_ok && amps[k] > s.min_relative_axle_load * top).then_some(t)
    }

    /// The isolated strains' evidence for one more axle of `veh` (speed and passage times
    /// held, with the `interferers`) at each of `times` (its passage at s_ref): N_eff·ln(RSS₀ /
    /// RSS₁) of the held fit's one-axle update ([`Problem::scan_added_axle`]) on rows that
    /// cover `veh`'s axles widened by `max_axle_spacing_m`, N_eff the held fit's effective
    /// rows; 0 where the update's load is not positive or its columns vanish. `None` when the
    /// held fit fails.
    fn isolated_added_gains(
        &self,
        ci: usize,
        run: &RunView<'_>,
        veh: &VehicleModel,
        interferers: &[VehicleModel],
        times: &[f64],
    ) -> Option<(Vec<f64>, f64)> {
        let ctx = &self.chains[ci];
        let n = run.iso_proj.first()?.len();
        let own = VehicleModel::fixed(veh.v, veh.taus.clone());
        let reach = self.settings.max_axle_spacing_m;
        let (from, to) = self.crop_for(ctx, run.iso, std::slice::from_ref(&own), veh.v, reach, n);
        let crop = Rows { from, to, block: self.fit_block(ctx, veh.v, false) };
        let all = with_interferers(own, interferers);
        let model = self.model(Some(crop));
        self.with_problem((ctx, run.iso, &run.iso_proj), &all, veh.v, model, |p| {
            let base = p.fit(&all)?;
            let (rss0, neff) = (base.rss.max(1e-300), base.effective_rows());
            let bar = self.settings.outer_axle_penalty
                * p.per_axle() as f64
                * (base.n as f64 * base.block as f64).ln();
            let gains = p.scan_added_axle(&all, 0, |one| {
                times
                    .iter()
                    .map(|&t| {
                        one(t)
                            .filter(|a| a.amplitude > 0.0)
                            .map_or(0.0, |a| neff * (rss0 / a.rss.max(1e-300)).ln().max(0.0))
                    })
                    .collect()
            })?;
            Some((gains, bar))
        })
    }

    /// The outer-axle test's criterion between two gauge fits on the same rows, `cand` with
    /// `added` more axles than `base`: how far N_eff·ln(RSS_base/RSS_cand) lies above
    /// `outer_axle_penalty` times the BIC penalty 2·ln N of each added axle's time and load
    /// (N_eff the base fit's effective residual rows, N its samples; above 0: it passes).
    fn gauge_gain_margin(&self, base: &FitResult, cand: &FitResult, added: usize) -> f64 {
        let gain = base.effective_rows() * (base.rss / cand.rss.max(1e-300)).ln();
        let bar = 2.0 * added as f64 * (base.n as f64 * base.block as f64).ln();
        gain - self.settings.outer_axle_penalty * bar
    }

    /// How far `cand`, the own vehicle of `base` with more axles (and its own speed and passage
    /// times), beats it on the chain's gauge strains with the site's influence lines by the
    /// outer-axle test's criterion ([`Self::gauge_gain_margin`]), both fits on the same rows
    /// (the crop of `cand`), the speeds held. `None` without the lines or the outer-axle test,
    /// or when `cand` has no more axles.
    fn gauge_margin(
        &self,
        ci: usize,
        run: &RunView<'_>,
        base: &VehicleModel,
        cand: &VehicleModel,
        interferers: &[VehicleModel],
    ) -> Option<f64> {
        self.cached_gauge_margin(ci, run, &mut None, base, cand, interferers)
    }

    /// [`Self::gauge_margin`] with `cache`, the gauge fit of `base` on the rows of an earlier
    /// candidate (and its vibration): taken again when `cand`'s rows are the same, replaced
    /// otherwise. The caller keeps it for one `base` and one set of `interferers`.
    fn cached_gauge_margin(
        &self,
        ci: usize,
        run: &RunView<'_>,
        cache: &mut Option<GaugeBase>,
        base: &VehicleModel,
        cand: &VehicleModel,
        interferers: &[VehicleModel],
    ) -> Option<f64> {
        let s = &self.settings;
        if !s.outer_axle_test || cand.taus.len() <= base.taus.len() {
            return None;
        }
        let crop = self.gauge_crop(ci, run, cand)?;
        let fit = |veh: &VehicleModel, osc| {
            self.gauge_fit_held(ci, run, veh.v, veh.taus.clone(), interferers, crop, osc)
        };
        if !cache.as_ref().is_some_and(|c| c.crop == crop) {
            let (fit, osc) = self.with_vibration(s.outer_axle_vibration, |osc| fit(base, osc))?;
            *cache = Some(GaugeBase { crop, fit, osc });
        }
        let b = cache.as_ref()?;
        let c = fit(cand, b.osc)?;
        Some(self.gauge_gain_margin(&b.fit, &c, cand.taus.len() - base.taus.len()))
    }

    /// The rows of a gauge fit of `veh` on chain `ci` (its axles' reach widened by
    /// `max_axle_spacing_m`, block means as the isolated fit's at its speed); `None` without
    /// the gauge basis (the site's per-channel lines of the lane).
    fn gauge_crop(&self, ci: usize, run: &RunView<'_>, veh: &VehicleModel) -> Option<Rows> {
        let ctx = &self.chains[ci];
        let (basis, proj) = (run.gauge?, run.gauge_proj.as_ref()?);
        let n = proj.first()?.len();
        let own = VehicleModel::fixed(veh.v, veh.taus.clone());
        let margin = self.settings.max_axle_spacing_m;
        let (from, to) = self.crop_for(ctx, basis, std::slice::from_ref(&own), veh.v, margin, n);
        Some(Rows { from, to, block: self.fit_block(ctx, veh.v, false) })
    }

    /// The gauge fit (Moses' model on the chain's girder, one load per axle) of an own vehicle
    /// at speed `v` and passage times `taus`, both held, with the `interferers`, on `crop`,
    /// with the bridge's vibration `oscillation` as a nuisance.
    #[allow(clippy::too_many_arguments)]
    fn gauge_fit_held(
        &self,
        ci: usize,
        run: &RunView<'_>,
        v: f64,
        taus: Vec<f64>,
        interferers: &[VehicleModel],
        crop: Rows,
        oscillation: Option<Oscillation>,
    ) -> Option<FitResult> {
        let ctx = &self.chains[ci];
        let (basis, proj) = (run.gauge?, run.gauge_proj.as_ref()?);
        let all = with_interferers(VehicleModel::fixed(v, taus), interferers);
        self.fit_signals(ctx, basis, proj, &all, v, Model { oscillation, ..self.model(Some(crop)) })
    }

    /// `fit(None)`, and when `on` the same fit with the bridge's vibration in its residual as a
    /// nuisance (`fit(Some(vibration))`, the residual's dominant frequency in
    /// `vibration_band_hz`, [`dominant_frequency`]) if that beats it by the axle count's
    /// criterion (`order_penalty`, N rows); with the vibration kept, or `None` for none (off,
    /// no peak, a failed refit or one that does not pay for its amplitudes). `None` when
    /// `fit(None)` fails.
    fn with_vibration(
        &self,
        on: bool,
        fit: impl Fn(Option<Oscillation>) -> Option<FitResult>,
    ) -> Option<(FitResult, Option<Oscillation>)> {
        let s = &self.settings;
        let base = fit(None)?;
        if !on {
            return Some((base, None));
        }
        let band = (s.vibration_band_hz[0], s.vibration_band_hz[1]);
        let Some(freq_hz) = dominant_frequency(&base.residual, base.row_rate_hz, band) else {
            return Some((base, None));
        };
        let osc = Oscillation { freq_hz, envelope_terms: s.vibration_envelope_terms };
        // The vibration is a model term like an axle: it must pay for its amplitudes by the
        // axle count's criterion, or a residual without one (a missing axle's smooth bump
        // under white noise) lends it the axle's signal.
        Some(match fit(Some(osc)) {
            Some(f) if f.criterion(s.order_penalty) < base.criterion(s.order_penalty) => {
                (f, Some(osc))
            }
            _ => (base, None),
        })
    }

    /// Whether every own axle of fit `f` is a possible axle: its load above
    /// `min_relative_axle_load` of the vehicle's largest, and consecutive axles at least
    /// `min_axle_spacing_m` apart.
    fn plausible_axles(&self, f: &FitResult) -> bool {
        let s = &self.settings;
        let (veh, amps) = (&f.vehicles[0], &f.amplitudes[0]);
        let top = amps.iter().fold(0.0, |m: f64, x| m.max(*x));
        amps.iter().all(|a| *a > s.min_relative_axle_load * top)
            && veh.taus.windows(2).all(|w| (w[1] - w[0]) * veh.v >= s.min_axle_spacing_m)
    }

    /// Whether `split`, `base` with one more sub-axle in a position, beats it by the group
    /// split's criterion ([`Self::split_margin`] above 0).
    fn split_wins(&self, split: &FitResult, base: &FitResult) -> bool {
        self.split_margin(split, base) > 0.0
    }

    /// How far `split` beats `base` by the group split's criterion: `group_split_penalty`,
    /// and the likelihood over `base`'s effective residual rows with
    /// `group_split_effective_rows`.
    fn split_margin(&self, split: &FitResult, base: &FitResult) -> f64 {
        let s = &self.settings;
        margin(split, base, s.group_split_penalty, s.group_split_effective_rows)
    }

    /// Spacing below which consecutive axles are one reported position (m).
    fn group_spacing(&self, ci: usize) -> f64 {
        self.settings.group_max_spacing_m.unwrap_or_else(|| {
            self.chains[ci].chain.s.windows(2).map(|w| w[1] - w[0]).fold(f64::MAX, f64::min)
        })
    }

    /// Time of the largest matched-filter response of the fit residual to one more axle of
    /// `veh`'s speed, within max_axle_spacing of its axles; `None` if none.
    fn matched_filter_peak(
        &self,
        ci: usize,
        run: &RunView<'_>,
        f: &FitResult,
        veh: &VehicleModel,
    ) -> Option<f64> {
        let ctx = &self.chains[ci];
        let s_ref = ctx.chain.s_ref();
        let first = *veh.taus.first()?;
        let last = *veh.taus.last()?;
        let span = 0.5 * self.settings.max_axle_spacing_m / veh.v;
        let t_len = f.residual.first()?.len();
        let rate = f.row_rate_hz;
        let t00 = f.row_time(0);
        let mut best: Option<(f64, f64)> = None;
        let step = 1.0 / rate;
        let mut t = first - span;
        while t <= last + span {
            let (mut num, mut den) = (0.0, 0.0);
            for (j, r) in run.iso.responses.iter().enumerate() {
                let (a, b) = r.support();
                let ia = (((t + (a - s_ref) / veh.v - t00) * rate).floor().max(0.0)) as usize;
                let ib = ((((t + (b - s_ref) / veh.v - t00) * rate).ceil()).max(0.0) as usize)
                    .min(t_len);
                for idx in ia..ib {
                    let tt = f.row_time(idx);
                    let (h, _) = r.eval(s_ref + veh.v * (tt - t));
                    num += h * f.residual[j][idx];
                    den += h * h;
                }
            }
            if den > 0.0 && num > 0.0 {
                let score = num * num / den;
                if best.is_none_or(|b| score > b.1) {
                    best = Some((t, score));
                }
            }
            t += step;
        }
        best.map(|b| b.0)
    }

    /// Speed refined on the chain's global strains (influence lines of the 1-D beam, each axle's
    /// load a B-spline of its position); the passage times are then refitted on the isolated
    /// signals at that speed. `None` (keep the isolated fit) when the global fit fails or moves
    /// the speed by more than 5 %.
    fn refine_global(
        &self,
        ci: usize,
        run: &RunView<'_>,
        f: &FitResult,
        interferers: &[VehicleModel],
    ) -> Option<FitResult> {
        let ctx = &self.chains[ci];
        let (basis, proj) = (ctx.global_basis.as_ref()?, run.global_proj.as_ref()?);
        let all = with_interferers(f.vehicles[0].clone(), interferers);
        let g = self.fit_signals(
            ctx,
            basis,
            proj,
            &all,
            f.vehicles[0].v,
            Model { spline: Some(self.settings.global_load_knot_s), ..self.model(None) },
        )?;
        let (v0, v1) = (f.vehicles[0].v, g.vehicles[0].v);
        if (v1 - v0).abs() > 0.05 * v0 {
            return None;
        }
        let own = VehicleModel { v: v1, free: true, speed_free: false, ..f.vehicles[0].clone() };
        let all = with_interferers(own, interferers);
        let mut h = self.fit_iso(ci, run, &all, v1)?;
        h.v_se[0] = g.v_se[0];
        Some(h)
    }

    /// The speed of the isolated fit `f` combined with a fit of the chain's gauges themselves
    /// (`identify.gauge_speed`): the gauges' strains with the site's influence lines (Moses'
    /// model on this girder, one load per axle, the axle count of `f`, speed and every passage
    /// time free, the interferers held) carry each axle's timing over the whole span, not one
    /// VSSB base. The two speeds are averaged with the inverses of their variances, each
    /// standard error inflated by √(N/N_eff) for its residual's correlation (bounce,
    /// roughness and the lines' error make the gauge fit's residual smooth, and it then counts
    /// for little); the passage times are refitted on the isolated signals at that speed.
    /// `None` (keep `f`) without the lines, when a fit fails or ends at a speed bound, or when
    /// the two speeds differ by more than `gauge_speed_max_z` combined standard errors (one of
    /// the fits has not found the vehicle: e.g. a constant-speed gauge fit of an accelerating
    /// truck).
    fn refine_gauge_speed(
        &self,
        lv: &LaneVehicle,
        run: &RunView<'_>,
        f: &FitResult,
        interferers: &[VehicleModel],
    ) -> Option<FitResult> {
        let s = &self.settings;
        if !s.gauge_speed {
            return None;
        }
        let ci = lv.chain;
        let ctx = &self.chains[ci];
        let (basis, proj) = (run.gauge?, run.gauge_proj.as_ref()?);
        let own = VehicleModel { free: true, speed_free: true, ..f.vehicles[0].clone() };
        let v_iso = own.v;
        let all = with_interferers(own, interferers);
        let (g, _) = self.with_vibration(s.gauge_speed_vibration, |oscillation| {
            let model = Model { oscillation, ..self.model(None) };
            self.fit_signals(ctx, basis, proj, &all, v_iso, model)
        })?;
        let v_gauge = g.vehicles[0].v;
        if s.at_speed_bound(v_gauge) {
            return None;
        }
        let se = |r: &FitResult| r.v_se[0] * r.se_inflation();
        let (se_gauge, se_iso) = (se(&g), se(f));
        if !(se_gauge.is_finite() && se_iso.is_finite() && se_gauge > 0.0 && se_iso > 0.0) {
            return None;
        }
        if (v_gauge - v_iso).abs() > s.gauge_speed_max_z * se_gauge.hypot(se_iso) {
            return None;
        }
        let (w_gauge, w_iso) = (se_gauge.powi(-2), se_iso.powi(-2));
        let v = (v_gauge * w_gauge + v_iso * w_iso) / (w_gauge + w_iso);
        let own = VehicleModel { v, free: true, speed_free: false, ..f.vehicles[0].clone() };
        let all = with_interferers(own, interferers);
        let mut h = self.fit_iso(ci, run, &all, v)?;
        h.v_se[0] = (w_gauge + w_iso).powf(-0.5);
        h.vehicles[0].taus.windows(2).all(|w| w[1] > w[0]).then_some(h)
    }

    /// Speed and passage times of fit `f` refitted with each axle's load a straight line in
    /// time on every VSSB (`identify.load_slope_refit`): both models on every sample of the
    /// vehicle's rows, speed and times free, the interferers held; the slope fit's speed and
    /// times are kept when it wins by `load_slope_penalty`'s criterion over the fits' N rows
    /// (over the effective rows the test refuses every noise-free case: their residual is
    /// model error), and the isolated fit is then redone at that speed (the record's
    /// loads and standard errors are the constant-load model's). `None` (keep `f`) when the
    /// test is off or the site already fits a load polynomial, when a fit fails, ends at a
    /// speed bound or disorders the axles, or when the slope does not win.
    fn refine_load_slope(
        &self,
        ci: usize,
        run: &RunView<'_>,
        f: &FitResult,
        groups: &[Vec<usize>],
        interferers: &[VehicleModel],
    ) -> Option<FitResult> {
        let s = &self.settings;
        if !s.load_slope_refit || s.load_variation_order > 0 || groups.iter().any(|g| g.len() > 1) {
            return None;
        }
        let ctx = &self.chains[ci];
        let own = VehicleModel { free: true, speed_free: true, ..f.vehicles[0].clone() };
        let v0 = own.v;
        let n = run.iso_proj.first()?.len();
        let (from, to) = self.crop_for(ctx, run.iso, std::slice::from_ref(&own), v0, 0.0, n);
        let crop = Some(Rows { from, to, block: 1 });
        let all = with_interferers(own, interferers);
        let fit = |order: usize| {
            let (b, p) = (run.iso, &run.iso_proj);
            self.fit_signals(ctx, b, p, &all, v0, Model { load_order: order, ..self.model(crop) })
        };
        let (constant, sloped) = (fit(0)?, fit(1)?);
        let veh = &sloped.vehicles[0];
        if s.at_speed_bound(veh.v)
            || !veh.taus.windows(2).all(|w| w[1] > w[0])
            || !beats(&sloped, &constant, s.load_slope_penalty, false)
        {
            return None;
        }
        let own = VehicleModel { speed_free: false, ..veh.clone() };
        let all = with_interferers(own, interferers);
        let mut h = self.fit_iso(ci, run, &all, veh.v)?;
        h.v_se[0] = sloped.v_se[0];
        h.vehicles[0].taus.windows(2).all(|w| w[1] > w[0]).then_some(h)
    }

    /// The final fit with the vehicle's acceleration free (`identify.fit_acceleration`): its
    /// speed at the first axle's passage of s_ref, its acceleration and every passage time
    /// fitted together from constant-speed fit `f`, the interferers as in `f`. `None` (keep
    /// `f`) for a vehicle of one position (its acceleration shows only over the chain's
    /// length), when the fit fails, ends at a speed or acceleration bound, or its
    /// acceleration is within `identify.accel_min_z` standard errors of 0.
    fn refine_accel(
        &self,
        ci: usize,
        run: &RunView<'_>,
        f: &FitResult,
        interferers: &[VehicleModel],
    ) -> Option<FitResult> {
        let s = &self.settings;
        let own = &f.vehicles[0];
        if !s.fit_acceleration || own.taus.len() < 2 {
            return None;
        }
        let t_ref = own.taus[0];
        let start = VehicleModel {
            free: true,
            speed_free: true,
            accel_free: true,
            a: 0.0,
            t_ref,
            ..own.clone()
        };
        let all = with_interferers(start, interferers);
        let g = self.fit_iso(ci, run, &all, own.v)?;
        // The standard error over the residual's effective rows: a misfit that is smooth in
        // time (bounce, roughness) is not credited as independent samples.
        let (veh, a_se) = (&g.vehicles[0], g.a_se[0] * g.se_inflation());
        let at_bound = s.at_speed_bound(veh.v) || veh.a.abs() >= s.max_accel_mps2 * (1.0 - 1e-6);
        let significant = veh.a.abs() >= s.accel_min_z * a_se && a_se.is_finite();
        (!at_bound && significant && veh.taus.windows(2).all(|w| w[1] > w[0])).then_some(g)
    }

    /// Whether the fitted axles `m` of one group are each a real axle: consecutive ones at least
    /// `identify.min_axle_spacing_m` apart, and each carrying at least
    /// `identify.group_axle_min_load_ratio` of the group's heaviest (the axles of a tandem or
    /// tridem share its load through the suspension; a split of one axle that only absorbs
    /// the misfit of its response, e.g. bounce, gives a light or a too close sub-axle).
    fn plausible_group(&self, veh: &VehicleModel, amps: &[f64], m: &[usize]) -> bool {
        let s = &self.settings;
        let top = m.iter().map(|&k| amps[k]).fold(0.0, f64::max);
        let spaced =
            m.windows(2).all(|w| (veh.taus[w[1]] - veh.taus[w[0]]) * veh.v >= s.min_axle_spacing_m);
        spaced && top > 0.0 && m.iter().all(|&k| amps[k] >= s.group_axle_min_load_ratio * top)
    }

    fn record_from_fit(
        &self,
        lv: &LaneVehicle,
        run: &RunView<'_>,
        f: &FitResult,
        members: &[Vec<usize>],
    ) -> Option<VehicleAxles> {
        let ctx = &self.chains[lv.chain];
        let veh = &f.vehicles[0];
        let v = veh.v;
        let traj = veh.trajectory();
        let s_ref = ctx.chain.s_ref();
        let amps = &f.amplitudes[0];
        // Reported positions: every fitted axle of a group whose axles are plausible
        // (`report_group_axles`, [`Self::plausible_group`]), else the group at its Eq. 17
        // position; `groups` partitions the positions into the axle groups.
        let mut positions: Vec<Vec<usize>> = Vec::new();
        let mut groups: Vec<Vec<usize>> = Vec::new();
        let mut in_group: Vec<bool> = Vec::new();
        for m in members {
            let first = positions.len();
            if m.len() > 1 && self.settings.report_group_axles && self.plausible_group(veh, amps, m)
            {
                positions.extend(m.iter().map(|&k| vec![k]));
            } else {
                positions.push(m.clone());
            }
            groups.push((first..positions.len()).collect());
            in_group.resize(positions.len(), m.len() > 1);
        }
        // Eq. 17 with the fitted amplitudes as weights.
        let combine = |t: &[f64]| -> Vec<f64> {
            positions
                .iter()
                .map(|m| {
                    let w: f64 = m.iter().map(|&k| amps[k].max(1e-300)).sum();
                    m.iter().map(|&k| amps[k].max(1e-300) * t[k]).sum::<f64>() / w
                })
                .collect()
        };
        let taus = combine(&veh.taus);
        // Per-VSSB passage times: each VSSB's isolated strain fitted alone at the joint speed.
        let mut vssb_times: Vec<Vec<f64>> = Vec::new();
        for (k, vb) in ctx.chain.vssbs.iter().enumerate() {
            let basis = FitBasis {
                rows: Vec::new(),
                responses: vec![vb.response.clone()],
                components: Vec::new(),
                nuisance: ctx.chain.transfer_groups(std::slice::from_ref(&vb.response)),
            };
            let proj = vec![run.iso_raw[k].clone()];
            let own =
                VehicleModel { free: true, speed_free: false, accel_free: false, ..veh.clone() };
            let times = self
                .fit_signals(ctx, &basis, &proj, std::slice::from_ref(&own), v, self.model(None))
                .map(|g| {
                    combine(&g.vehicles[0].taus)
                        .iter()
                        .map(|&t| t + traj.axle(t).time_to(vb.s_o - s_ref))
                        .collect()
                })
                .unwrap_or_else(|| vec![f64::NAN; taus.len()]);
            vssb_times.push(times);
        }
        let pos_amps: Vec<f64> =
            positions.iter().map(|m| m.iter().map(|&k| amps[k]).sum()).collect();
        let prom: Vec<f64> = positions
            .iter()
            .map(|m| {
                let a: f64 = m.iter().map(|&k| amps[k]).sum();
                let e: f64 = m.iter().map(|&k| f.amplitude_se[0][k].powi(2)).sum::<f64>().sqrt();
                a / e.max(1e-300)
            })
            .collect();
        let residual = (f.rss / f.tss.max(1e-300)).sqrt();
        Some(self.record(
            lv,
            run,
            traj,
            &taus,
            (&in_group, groups),
            &pos_amps,
            prom,
            &vssb_times,
            residual,
            f.v_se[0],
            SpeedMethod::ModelFit,
        ))
    }

    /// The record of one vehicle moving as `traj` whose reported positions pass s_ref at
    /// `taus`.
    #[allow(clippy::too_many_arguments)]
    fn record(
        &self,
        lv: &LaneVehicle,
        run: &RunView<'_>,
        traj: Trajectory,
        taus: &[f64],
        (in_group, groups): (&[bool], Vec<Vec<usize>>),
        amps: &[f64],
        prom: Vec<f64>,
        vssb_times: &[Vec<f64>],
        residual: f64,
        v_se: f64,
        method: SpeedMethod,
    ) -> VehicleAxles {
        let ctx = &self.chains[lv.chain];
        let s_ref = ctx.chain.s_ref();
        let n = taus.len();
        let passage: Vec<Vec<f64>> = taus
            .iter()
            .map(|&t| {
                ctx.chain.vssbs.iter().map(|vb| t + traj.axle(t).time_to(vb.s_o - s_ref)).collect()
            })
            .collect();
        let offsets: Vec<f64> = taus.iter().map(|&t| traj.travel(taus[0], t)).collect();
        let spacings: Vec<f64> = offsets.windows(2).map(|w| w[1] - w[0]).collect();
        // The first position at the lane's entrance: its time, and the speed then.
        let first = traj.axle(taus[0]);
        let back = first.time_to(-s_ref);
        let back = if back.is_finite() { back } else { -s_ref / first.v };
        let (t0_s, entry_speed) = (taus[0] + back, first.speed(back).max(f64::MIN_POSITIVE));
        // VSSB agreement.
        let (mut sv, mut nv, mut ss, mut ns) = (0.0, 0usize, 0.0, 0usize);
        for i in 0..n {
            let times: Vec<f64> =
                vssb_times.iter().map(|vt| vt.get(i).copied().unwrap_or(f64::NAN)).collect();
            let m = traj.axle(taus[i]);
            for k in 0..times.len().saturating_sub(1) {
                let (s0, s1) = (ctx.chain.vssbs[k].s_o, ctx.chain.vssbs[k + 1].s_o);
                let d = s1 - s0;
                let dt = times[k + 1] - times[k];
                // The model's mean speed of this axle between the two VSSBs.
                let v_pair = d / (m.time_to(s1 - s_ref) - m.time_to(s0 - s_ref));
                if dt.is_finite() && dt > 0.0 && v_pair.is_finite() && v_pair > 0.0 {
                    sv += ((d / dt - v_pair) / v_pair).powi(2);
                    nv += 1;
                }
            }
            if i > 0 {
                for vt in vssb_times {
                    let sp = traj.travel(vt[i - 1], vt[i]);
                    if sp.is_finite() {
                        ss += (sp - spacings[i - 1]).powi(2);
                        ns += 1;
                    }
                }
            }
        }
        let _ = per_axle_speed;
        let quality = Quality {
            prominence_sigma: prom,
            vssb_speed_rms_rel: if nv > 0 { (sv / nv as f64).sqrt() } else { 0.0 },
            vssb_spacing_rms_m: if ns > 0 { (ss / ns as f64).sqrt() } else { 0.0 },
            fit_residual_rel: residual,
            noise_sigma_ue: run.det.sigma,
            speed_se_mps: v_se,
            cross_lane_ratio: lv.cross_ratio,
            echo_of_lane: None,
            lateral_y_m: None,
            lateral_unplaced: false,
        };
        VehicleAxles {
            lane: ctx.chain.lane,
            speed_mps: entry_speed,
            accel_mps2: traj.a,
            t0_s,
            axle_count: n,
            passage_times_s: passage,
            offsets_m: offsets,
            spacings_m: spacings,
            groups,
            is_group: in_group.to_vec(),
            amplitudes: amps.to_vec(),
            method,
            quality,
        }
    }

    fn record_from_detection(
        &self,
        lv: &LaneVehicle,
        run: &RunView<'_>,
        ua: &[UAxle],
    ) -> Option<VehicleAxles> {
        let ctx = &self.chains[lv.chain];
        let s_ref = ctx.chain.s_ref();
        // The seed of this chain nearest to the decided axles gives the paper's figures.
        let t_first = ua[*lv.axles.first()?].t_entry;
        let seed = run.det.seeds.iter().min_by(|a, b| {
            let da = (a.taus[0] - s_ref / a.v - t_first).abs();
            let db = (b.taus[0] - s_ref / b.v - t_first).abs();
            da.total_cmp(&db)
        });
        let (v, taus, prom, vssb_times) = match (self.settings.speed_method, seed) {
            (SpeedMethod::PeakTimes, Some(sd)) => {
                let speeds: Vec<f64> =
                    sd.peak_times.iter().filter_map(|t| per_axle_speed(&ctx.chain, t)).collect();
                let v = if speeds.is_empty() {
                    sd.v
                } else {
                    speeds.iter().sum::<f64>() / speeds.len() as f64
                };
                let taus: Vec<f64> = sd
                    .peak_times
                    .iter()
                    .zip(&sd.taus)
                    .map(|(t, tau)| {
                        let ok: Vec<f64> = ctx
                            .chain
                            .vssbs
                            .iter()
                            .zip(t)
                            .filter(|(_, x)| x.is_finite())
                            .map(|(vb, x)| x - (vb.s_o - s_ref) / v)
                            .collect();
                        if ok.is_empty() { *tau } else { ok.iter().sum::<f64>() / ok.len() as f64 }
                    })
                    .collect();
                let vt: Vec<Vec<f64>> = (0..ctx.chain.vssbs.len())
                    .map(|k| sd.peak_times.iter().map(|t| t[k]).collect())
                    .collect();
                (v, taus, sd.prominence_sigma.clone(), vt)
            }
            (_, Some(sd)) => {
                let v = run.det.xcorr_speed.unwrap_or(sd.v);
                let vt: Vec<Vec<f64>> = (0..ctx.chain.vssbs.len())
                    .map(|k| sd.peak_times.iter().map(|t| t[k]).collect())
                    .collect();
                (v, sd.taus.clone(), sd.prominence_sigma.clone(), vt)
            }
            (_, None) => {
                let v = median_speed(&lv.axles, ua);
                let taus: Vec<f64> = lv.axles.iter().map(|&a| ua[a].t_entry + s_ref / v).collect();
                (v, taus, lv.axles.iter().map(|&a| ua[a].prominence).collect(), Vec::new())
            }
        };
        if taus.is_empty() {
            return None;
        }
        let in_group = vec![false; taus.len()];
        let amps = vec![0.0; taus.len()];
        Some(self.record(
            lv,
            run,
            Trajectory { v, a: 0.0, t_ref: 0.0 },
            &taus,
            (&in_group, (0..taus.len()).map(|p| vec![p]).collect()),
            &amps,
            prom,
            &vssb_times,
            0.0,
            0.0,
            self.settings.speed_method,
        ))
    }
}

/// Whether fit `cand` has a lower criterion than `base` at `penalty` ([`margin`] above 0).
fn beats(cand: &FitResult, base: &FitResult, penalty: f64, effective_rows: bool) -> bool {
    margin(cand, base, penalty, effective_rows) > 0.0
}

/// How far fit `cand`'s criterion at `penalty` ([`FitResult::criterion_with_rows`]) lies below
/// `base`'s, the likelihood over `base`'s effective residual rows when `effective_rows`, else
/// over its N rows.
fn margin(cand: &FitResult, base: &FitResult, penalty: f64, effective_rows: bool) -> f64 {
    let rows = if effective_rows { base.effective_rows() } else { base.n as f64 };
    base.criterion_with_rows(penalty, rows) - cand.criterion_with_rows(penalty, rows)
}

/// `own` (vehicle 0 of a fit) followed by the fixed `interferers`.
fn with_interferers(own: VehicleModel, interferers: &[VehicleModel]) -> Vec<VehicleModel> {
    let mut all = Vec::with_capacity(1 + interferers.len());
    all.push(own);
    all.extend(interferers.iter().cloned());
    all
}

/// Fitted axles grouped into reported positions: consecutive axles closer than `res` (m).
fn group_members(veh: &VehicleModel, res: f64) -> Vec<Vec<usize>> {
    let mut out: Vec<Vec<usize>> = Vec::new();
    for i in 0..veh.taus.len() {
        match out.last_mut() {
            Some(g) if (veh.taus[i] - veh.taus[*g.last().unwrap_or(&i)]) * veh.v < res => g.push(i),
            _ => out.push(vec![i]),
        }
    }
    out
}

/// Candidate models with one more axle in the position of fitted axles `group`: each of its
/// axles split in two, ±res/4 about its time. (Re-spreading a group read as two axles into
/// three at its mean spacing was tried as well: it changed no case of the 5-axle matrix.)
fn split_candidates(veh: &VehicleModel, group: &[usize], res: f64) -> Vec<VehicleModel> {
    let d0 = 0.25 * res / veh.v;
    group
        .iter()
        .map(|&i| {
            let mut cand = veh.clone();
            let t = cand.taus[i];
            cand.taus[i] = t - d0;
            cand.taus.insert(i + 1, t + d0);
            cand
        })
        .collect()
}

/// The largest ratio of another chain's summed amplitudes of `axles` to chain `c`'s.
fn cross_ratio(amps: &[Vec<f64>], c: usize, axles: &[usize]) -> f64 {
    let own: f64 = axles.iter().map(|&a| amps[c][a]).sum();
    (0..amps.len())
        .filter(|&o| o != c)
        .map(|o| axles.iter().map(|&a| amps[o][a]).sum::<f64>() / own.max(1e-300))
        .fold(0.0, f64::max)
}

/// The median speed of merged axles `axles`.
fn median_speed(axles: &[usize], ua: &[UAxle]) -> f64 {
    median(axles.iter().map(|&a| ua[a].v).collect())
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}
