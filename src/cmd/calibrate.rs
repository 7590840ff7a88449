//! `bwim calibrate`: influence lines from runs of a known calibration truck (the matrix method,
//! O'Brien, Quilligan & Karoumi 2006, as `bwim_weigh::calibrate` implements it).
//!
//! `bwim calibrate --site site.toml RUN... --truth truth.json... --out il.toml`
//!
//! - **Runs** are recordings (native `.bwim` or CSV) of the site's channels. The site's event
//!   detector runs over each; every truth vehicle is matched to the event whose window overlaps
//!   its crossing (front axle on → last axle off) the most. That event's window is the run's
//!   calibration window; a window shared with another truth vehicle is refused (the matrix
//!   method here takes one truck per window), a crossing the window does not fully cover is
//!   used and reported. One recording may hold several crossings.
//! - **Truth** is `bwim simulate`'s `truth.json` format: vehicles with lane, speed,
//!   acceleration, entry time (front axle at the bridge entrance, s from the recording's first
//!   sample), axle offsets and static axle loads (kN). Give `--truth` once per run, in the
//!   order of the runs, or once for all runs: then that same truth (truck, and — unless
//!   `--identified-speed` — speed and entry time) applies to every run, which fits repeated
//!   runs whose speeds bwim identifies.
//! - **Speed and position**: by default the truth's speed, acceleration and entry time (a
//!   calibration truck's speed is measured independently in practice). With
//!   `--identified-speed` bwim's own identification of the event gives the speed,
//!   acceleration and entry time (the identified vehicle in the truth's lane; if its first
//!   reported position stands for a whole axle group, shifted to the front axle), and the
//!   truth gives only the axle offsets and loads.
//! - **Signal**: the event window low-passed as the weighing stage sees it (`--signal
//!   filtered`, default: the line then matches what Moses fits) or the baseline-removed raw
//!   window (`--signal raw`).
//! - **Lines**: for every lane with at least one run, the lane's weighing sum (`channel`
//!   absent) and each of its weighing channels, all runs of the lane stacked; grid
//!   `weigh.calibration_dx_m` (or `--dx`), smoothness `weigh.calibration_smoothness` (or
//!   `--smoothness`), supports pinned to zero per `weigh.calibration_pin_supports`. Lanes
//!   without runs get no line.
//!
//! Only the weighing signals are calibrated: the chain gauges' lines calibrated from realistic
//! runs made identification worse (ARCHITECTURE.md, "Calibration writes the weighing lines
//! only"); a site whose line file is this one is identified with the lines of its bridge
//! description's FE model (`identify.chain_lines = "auto"`) and weighed with these.
//!
//! Writes `--out` as an influence-line file (`[[influence_line]]` tables, `source =
//! "calibrated"`, for linear interpolation) and prints per line: ordinates, peak, and the fit
//! residual, the RMS over every run sample of measured − Σ W_i·I(x_i(t)) with the calibrated
//! line interpolated linearly (µε, and relative to the largest |signal|).

use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result, bail};
use bwim::plot::analysis::identify_event;
use bwim::plot::fitted::{Signal, fitted_signal};
use bwim::plot::{SiteRecording, events};
use bwim_filter::{Event, filter_event};
use bwim_sim::truth::{Truth, TruthVehicle};
use bwim_site::{InfluenceLine, InfluenceLineFile, Interpolation, Site};
use bwim_weigh::{CalibrationRun, VehicleAxles, Window};

/// Which samples the lines are fitted to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SignalKind {
    /// The event window after the site's zero-phase low-pass (what the weighing stage fits).
    Filtered,
    /// The baseline-removed raw window.
    Raw,
}

/// Options of `bwim calibrate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The site file (its influence-line file, if any, is not needed).
    #[arg(long)]
    pub site: PathBuf,
    /// Recordings of the calibration truck (native .bwim or CSV).
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// Truth of the calibration truck (bwim simulate's truth.json format: lane, speed, entry
    /// time, axle offsets and loads). Give it once per run, in the order of the runs, or once
    /// for all runs (then it applies as is to every run: same truck and, unless
    /// --identified-speed, the same speed and entry time).
    #[arg(long = "truth", required = true)]
    pub truth: Vec<PathBuf>,
    /// Output influence-line file (TOML).
    #[arg(long)]
    pub out: PathBuf,
    /// Take the speed, acceleration and entry time from bwim's own identification of each
    /// event (the identified vehicle in the truth's lane) instead of the truth; the truth then
    /// gives only the axle offsets and loads.
    #[arg(long)]
    pub identified_speed: bool,
    /// Fit the filtered (default) or the raw event windows.
    #[arg(long, value_enum, default_value = "filtered")]
    pub signal: SignalKind,
    /// Ordinate spacing (m); default the site's `weigh.calibration_dx_m`.
    #[arg(long)]
    pub dx: Option<f64>,
    /// Smoothness weight; default the site's `weigh.calibration_smoothness`.
    #[arg(long)]
    pub smoothness: Option<f64>,
}

/// One crossing ready for calibration.
struct Crossing {
    run: usize,
    event_id: u64,
    vehicle_id: u64,
    data: Vec<f64>,
    channels: usize,
    fs: f64,
    vehicle: VehicleAxles,
    loads_kn: Vec<f64>,
}

fn read_truth(path: &Path) -> Result<Truth> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading truth {}", path.display()))?;
    let truth: Truth = serde_json::from_str(&text).with_context(|| {
        format!("truth {}: not bwim's truth format (vehicles with lane, speed_mps, entry_time_s, axle_offsets_m, axle_loads_kn…)", path.display())
    })?;
    if truth.vehicles.is_empty() {
        bail!("truth {} lists no vehicle", path.display());
    }
    Ok(truth)
}

fn read_site(path: &Path) -> Result<Site> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading site {}", path.display()))?;
    Site::from_toml_str(&text).with_context(|| format!("site {}", path.display()))
}

/// The truth vehicle's crossing, front axle on to last axle off (s from the recording start).
fn crossing_interval(v: &TruthVehicle, length: f64, what: &str) -> Result<(f64, f64)> {
    let traj = VehicleAxles {
        lane: v.lane,
        speed_mps: v.speed_mps,
        accel_mps2: v.accel_mps2,
        t0_s: v.entry_time_s,
        axle_offsets_m: v.axle_offsets_m.clone(),
        groups: Vec::new(),
        lateral_y_m: None,
        straddling: false,
    };
    traj.validate(what)?;
    let last = v.axle_offsets_m.last().copied().unwrap_or(0.0);
    let off = traj.time_at_m(length + last).unwrap_or(f64::INFINITY);
    Ok((v.entry_time_s, off))
}

fn overlap(a: (f64, f64), b: (f64, f64)) -> f64 {
    (a.1.min(b.1) - a.0.max(b.0)).max(0.0)
}

/// The calibration vehicle from bwim's identification of the event.
fn identified_vehicle(
    site: &Site,
    event: &Event,
    truth: &TruthVehicle,
    base: &VehicleAxles,
    what: &str,
) -> Result<VehicleAxles> {
    let filtered = filter_event(event, &site.filter, site.bridge.length_m())
        .with_context(|| format!("{what}: low-pass of event {}", event.id))?;
    let found = identify_event(site, event, &filtered)
        .map_err(|e| anyhow::anyhow!("{what}: event {}: {e}", event.id))?;
    let Some(v) = found
        .iter()
        .filter(|v| v.lane == truth.lane)
        .max_by(|a, b| a.amplitudes.iter().sum::<f64>().total_cmp(&b.amplitudes.iter().sum()))
    else {
        bail!(
            "{what}: bwim identified no vehicle in lane {} in event {} (found {} elsewhere); calibrate with the truth's speed instead",
            truth.lane,
            event.id,
            found.len()
        );
    };
    // A first reported position that stands for a whole group (flagged, alone in its group)
    // is at that group's load-weighted offset; a group read axle by axle starts at its first
    // axle.
    let whole_first_group =
        v.groups.first().is_some_and(|g| g.len() == 1) && v.is_group.first() == Some(&true);
    let g0 = if whole_first_group {
        truth.group_equivalents().first().map_or(0.0, |g| g.offset_m)
    } else {
        0.0
    };
    let g0 = if g0.is_finite() { g0 } else { 0.0 };
    Ok(VehicleAxles {
        speed_mps: v.speed_mps - v.accel_mps2 * g0 / v.speed_mps,
        accel_mps2: v.accel_mps2,
        t0_s: v.t0_s - g0 / v.speed_mps,
        ..base.clone()
    })
}

/// The crossings of one run.
fn crossings_of_run(
    site: &Site,
    args: &Args,
    run: usize,
    path: &Path,
    truth: &Truth,
    truth_path: &Path,
    notes: &mut Vec<String>,
) -> Result<Vec<Crossing>> {
    let rec = SiteRecording::open(path, site)?;
    let evs = events::all_events(site, &rec)?;
    let fs = rec.sample_rate_hz();
    let length = site.bridge.length_m();
    let windows: Vec<(f64, f64)> =
        evs.iter().map(|e| (e.start_sample as f64 / fs, e.end_sample() as f64 / fs)).collect();
    let mut intervals = Vec::new();
    for (i, v) in truth.vehicles.iter().enumerate() {
        let what = format!("truth {} vehicle {} (id {})", truth_path.display(), i, v.id);
        if site.lane(v.lane).is_none() {
            bail!("{what}: lane {} is not a lane of the site", v.lane);
        }
        if v.axle_loads_kn.len() != v.axle_offsets_m.len() {
            bail!(
                "{what}: {} axle loads for {} axles",
                v.axle_loads_kn.len(),
                v.axle_offsets_m.len()
            );
        }
        intervals.push(crossing_interval(v, length, &what)?);
    }
    let mut out = Vec::new();
    for (i, v) in truth.vehicles.iter().enumerate() {
        let what = format!("run {} ({}), vehicle id {}", run + 1, path.display(), v.id);
        let iv = intervals[i];
        let best = windows
            .iter()
            .enumerate()
            .map(|(k, w)| (k, overlap(*w, iv)))
            .filter(|(_, o)| *o > 0.0)
            .max_by(|a, b| a.1.total_cmp(&b.1));
        let Some((k, _)) = best else {
            let list: Vec<String> =
                windows.iter().map(|w| format!("{:.2}–{:.2} s", w.0, w.1)).collect();
            bail!(
                "{what}: its crossing ({:.2}–{:.2} s) is in no event; the detector found {} event(s){}{}",
                iv.0,
                iv.1,
                evs.len(),
                if list.is_empty() { "" } else { ": " },
                list.join(", ")
            );
        };
        let w = windows[k];
        if let Some(j) = (0..intervals.len()).find(|&j| j != i && overlap(w, intervals[j]) > 0.0) {
            bail!(
                "{what}: event {k} ({:.2}–{:.2} s) also holds vehicle id {}; calibration needs one truck per event",
                w.0,
                w.1,
                truth.vehicles[j].id
            );
        }
        if iv.0 < w.0 || iv.1 > w.1 {
            notes.push(format!(
                "{what}: event {k} ({:.2}–{:.2} s) covers only part of the crossing ({:.2}–{:.2} s)",
                w.0, w.1, iv.0, iv.1
            ));
        }
        let ev = &evs[k];
        let t_start = ev.start_sample as f64 / fs;
        let truth_vehicle = VehicleAxles {
            lane: v.lane,
            speed_mps: v.speed_mps,
            accel_mps2: v.accel_mps2,
            t0_s: v.entry_time_s - t_start,
            axle_offsets_m: v.axle_offsets_m.clone(),
            groups: Vec::new(),
            lateral_y_m: None,
            straddling: false,
        };
        let vehicle = if args.identified_speed {
            let id = identified_vehicle(site, ev, v, &truth_vehicle, &what)?;
            notes.push(format!(
                "{what}: identified {:.3} m/s, entry {:.3} s (truth {:.3} m/s, {:.3} s)",
                id.speed_mps,
                id.t0_s + t_start,
                v.speed_mps,
                v.entry_time_s
            ));
            id
        } else {
            truth_vehicle
        };
        let data = match args.signal {
            SignalKind::Raw => ev.data.clone(),
            SignalKind::Filtered => {
                filter_event(ev, &site.filter, length)
                    .with_context(|| format!("{what}: low-pass of event {k}"))?
                    .data
            }
        };
        out.push(Crossing {
            run,
            event_id: ev.id,
            vehicle_id: v.id,
            data,
            channels: ev.channels,
            fs,
            vehicle,
            loads_kn: v.axle_loads_kn.clone(),
        });
    }
    Ok(out)
}

/// Residual of a line over the crossings: (RMS µε, largest |signal| µε).
fn residual(site: &Site, line: &InfluenceLine, crossings: &[&Crossing]) -> Result<(f64, f64)> {
    let mut one = site.clone();
    one.weigh.influence_lines = vec![line.clone()];
    one.weigh.interpolation = Interpolation::Linear;
    let signal = match &line.channel {
        None => Signal::lane_sum(site, line.lane)?,
        Some(name) => match site.channel_index(name) {
            Some(c) => Signal::channel(c),
            None => bail!("no channel {name:?}"),
        },
    };
    let (mut ss, mut n, mut peak) = (0.0, 0usize, 0.0f64);
    for c in crossings {
        let len = c.data.len() / c.channels;
        let y = signal.compute(len, |ch| &c.data[ch * len..(ch + 1) * len]);
        let fit = fitted_signal(
            &one,
            &signal,
            std::slice::from_ref(&c.vehicle),
            std::slice::from_ref(&c.loads_kn),
            len,
            c.fs,
        )?;
        for (a, b) in y.iter().zip(&fit.fitted) {
            ss += (a - b) * (a - b);
            peak = peak.max(a.abs());
        }
        n += len;
    }
    Ok(((ss / n.max(1) as f64).sqrt(), peak))
}

/// Runs `bwim calibrate`.
pub fn run(args: &Args) -> Result<()> {
    let mut site = read_site(&args.site)?;
    if let Some(dx) = args.dx {
        if !(dx.is_finite() && dx > 0.0) {
            bail!("--dx must be a positive spacing in m, got {dx}");
        }
        site.weigh.calibration_dx_m = dx;
    }
    if let Some(mu) = args.smoothness {
        if !(mu.is_finite() && mu >= 0.0) {
            bail!("--smoothness must be ≥ 0, got {mu}");
        }
        site.weigh.calibration_smoothness = mu;
    }
    let truths: Vec<(PathBuf, Truth)> =
        args.truth.iter().map(|p| read_truth(p).map(|t| (p.clone(), t))).collect::<Result<_>>()?;
    if truths.len() != 1 && truths.len() != args.runs.len() {
        bail!(
            "{} --truth file(s) for {} run(s): give one per run (in order) or one for all",
            truths.len(),
            args.runs.len()
        );
    }
    let mut notes = Vec::new();
    let mut crossings = Vec::new();
    for (r, path) in args.runs.iter().enumerate() {
        let (tp, truth) = &truths[if truths.len() == 1 { 0 } else { r }];
        crossings.extend(crossings_of_run(&site, args, r, path, truth, tp, &mut notes)?);
    }

    let mut lines = Vec::new();
    let mut report = Vec::new();
    let mut uncalibrated = Vec::new();
    for lane in &site.lanes {
        let mine: Vec<&Crossing> = crossings.iter().filter(|c| c.vehicle.lane == lane.id).collect();
        if mine.is_empty() {
            uncalibrated.push(lane.id);
            continue;
        }
        let runs: Vec<CalibrationRun> = mine
            .iter()
            .map(|c| {
                Ok(CalibrationRun {
                    window: Window::new(&c.data, c.channels, c.fs)?,
                    vehicle: c.vehicle.clone(),
                    axle_loads_kn: c.loads_kn.clone(),
                })
            })
            .collect::<Result<_, bwim_weigh::WeighError>>()
            .context("preparing the calibration windows")?;
        let signals: Vec<Option<&str>> = std::iter::once(None)
            .chain(lane.weigh_channels.iter().map(|c| Some(c.as_str())))
            .collect();
        for ch in signals {
            let what = match ch {
                None => format!("lane {} weighing sum", lane.id),
                Some(c) => format!("lane {} channel {c}", lane.id),
            };
            let il = bwim_weigh::calibrate(&site, lane.id, ch, &runs)
                .with_context(|| format!("calibrating the {what}"))?;
            let (rms, peak_signal) = residual(&site, &il, &mine)?;
            let (k_peak, peak) = il
                .microstrain_per_kn
                .iter()
                .copied()
                .enumerate()
                .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
                .unwrap_or((0, 0.0));
            report.push(format!(
                "{what:<28} {} ordinates at {:.3} m, peak {:.5} µε/kN at x = {:.2} m, fit residual {:.4} µε rms ({:.2} % of the largest signal, {:.1} µε)",
                il.microstrain_per_kn.len(),
                il.dx_m,
                peak,
                il.x0_m + k_peak as f64 * il.dx_m,
                rms,
                100.0 * rms / peak_signal.max(f64::MIN_POSITIVE),
                peak_signal
            ));
            lines.push(il);
        }
    }
    let text = InfluenceLineFile { influence_lines: lines }
        .to_toml_string()
        .context("serialising the influence lines")?;
    std::fs::write(&args.out, text).with_context(|| format!("writing {}", args.out.display()))?;

    let speed = if args.identified_speed { "identified speed" } else { "truth speed" };
    let signal = match args.signal {
        SignalKind::Filtered => "filtered",
        SignalKind::Raw => "raw",
    };
    println!(
        "bwim calibrate: {} crossing(s) from {} run(s) ({speed}, {signal} windows):",
        crossings.len(),
        args.runs.len()
    );
    for c in &crossings {
        println!(
            "  run {} event {}: vehicle id {} in lane {}, {:.3} m/s",
            c.run + 1,
            c.event_id,
            c.vehicle_id,
            c.vehicle.lane,
            c.vehicle.speed_mps
        );
    }
    for n in &notes {
        println!("  note: {n}");
    }
    for r in &report {
        println!("{r}");
    }
    if !uncalibrated.is_empty() {
        println!("no run in lane(s) {uncalibrated:?}: no line written for them");
    }
    println!(
        "note: only the weighing signals are calibrated; a site whose line file is this one \
         is identified with its bridge description's FE lines (identify.chain_lines = \"auto\"; \
         lines of the chain gauges calibrated from realistic runs read worse: ARCHITECTURE.md, \
         \"Calibration writes the weighing lines only\")"
    );
    println!("written {}", args.out.display());
    Ok(())
}
