//! The `sim` source: the simulator streaming random traffic on the site's bridge.
//!
//! Traffic from [`TrafficGenerator`] (seeded; flow per lane, mixed trucks), strains from
//! [`Simulation`] block by block, written straight into the loaned raw block. With
//! `--vehicles N` the stream is the first N vehicles and ends once the last has left the
//! bridge plus the simulator's `tail_s`, exactly as `bwim simulate --traffic N` with the same
//! seed, flow, road, noise and lead-in (so a recording made by it replays into the same records);
//! without it, the traffic is endless (until SIGINT/SIGTERM). `--speed 1` streams in real
//! time, `--speed 0` as fast as the pipeline takes it. The first vehicle enters no earlier
//! than `--lead-in` (default: what the site's detector needs to warm up, see
//! [`default_lead_in`]); `bwim simulate` starts traffic at 1 s.

use anyhow::{Context, Result, anyhow, bail};
use bwim_bus::iceoryx2::prelude::ipc;
use bwim_bus::{BusConfig, clock};
use bwim_sim::measure::NoiseLevel;
use bwim_sim::road::RoadClass;
use bwim_sim::traffic::{TrafficConfig, TrafficGenerator, VehicleSpec};
use bwim_sim::{BridgeModel, SimSettings, Simulation};
use bwim_site::Site;
use bwim_stages::pacing::{Pacer, check_speed};
use bwim_stages::raw_log::RawLogTap;
use bwim_stages::source::{RawSource, SourceReport, SourceSpec};
use bwim_stages::{log_info, log_warn};

/// Options of `bwim-acquire sim`.
#[derive(Debug, Clone, clap::Args)]
pub struct SimArgs {
    /// Stream this many vehicles, then end the stream (default: endless traffic).
    #[arg(long)]
    pub vehicles: Option<usize>,
    /// Seed of the traffic, the roads and the noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Pace: 1 = real time, 10 = ten times faster, 0 = as fast as the pipeline takes it.
    #[arg(long, default_value_t = 1.0, value_parser = parse_speed)]
    pub speed: f64,
    /// Traffic flow (vehicles per hour per lane).
    #[arg(long, default_value_t = TrafficConfig::default().flow_veh_per_h)]
    pub flow: f64,
    /// Measurement noise, standard deviation (µε); 0 = none.
    #[arg(long, default_value_t = 0.5)]
    pub noise_microstrain: f64,
    /// Road surface: smooth, very-good, good or average (ISO 8608).
    #[arg(long, default_value = "good")]
    pub road: RoadClass,
    /// Earliest entry of a vehicle (s from the first sample). Default: the detector's
    /// warm-up from the site (`baseline_guard_s + warmup_s + pre_trigger_s + 1`), so that the
    /// first vehicles are detected; `--lead-in 1` gives the stream of `bwim simulate --traffic`.
    #[arg(long)]
    pub lead_in: Option<f64>,
    /// Frames per raw block (default: 16 when paced, 1024 at --speed 0).
    #[arg(long)]
    pub block_frames: Option<usize>,
    /// Stream id in the raw headers.
    #[arg(long, default_value_t = 0)]
    pub stream_id: u32,
    /// Wait after waking the subscribers, before the first block (ms).
    #[arg(long, default_value_t = 100)]
    pub connect_grace_ms: u64,
}

pub(crate) fn parse_speed(s: &str) -> Result<f64, String> {
    check_speed(s.parse::<f64>().map_err(|e| format!("{s:?}: {e}"))?)
}

/// The simulator's settings for these options (as `bwim simulate --traffic` builds them).
pub fn sim_settings(args: &SimArgs) -> Result<SimSettings> {
    let s = args.noise_microstrain;
    if !(s.is_finite() && s >= 0.0) {
        bail!("--noise-microstrain must be ≥ 0, got {s}");
    }
    let noise = if s == 0.0 { NoiseLevel::None } else { NoiseLevel::AbsoluteMicrostrain(s) };
    Ok(SimSettings { road: args.road, seed: args.seed, noise, ..SimSettings::default() })
}

/// The quiet time the site's detector needs before it can trigger: its baseline guard, its
/// noise warm-up and the pre-trigger margin, plus 1 s.
pub fn default_lead_in(site: &Site) -> f64 {
    let d = &site.detection;
    d.baseline_guard_s + d.warmup_s + d.pre_trigger_s + 1.0
}

/// The random traffic of the `sim` source on `site`'s lanes: `flow` vehicles per hour per lane,
/// the first entering no earlier than `lead_in` s (`bwim soak` regenerates it as its truth).
pub fn traffic(site: &Site, flow: f64, seed: u64, lead_in: f64) -> Result<TrafficGenerator> {
    let config =
        TrafficConfig { flow_veh_per_h: flow, start_s: lead_in, ..TrafficConfig::default() };
    let lanes: Vec<(u32, f64)> = site.lanes.iter().map(|l| (l.id, l.centre_y_m)).collect();
    TrafficGenerator::new(config, &lanes, seed).map_err(|e| anyhow!("traffic: {}", e.0))
}

/// Runs the `sim` source until its vehicles have passed, or a signal; `ready` is called once
/// the publisher exists.
pub fn run_sim(
    bus: &BusConfig,
    site: &Site,
    args: &SimArgs,
    raw_log: Option<RawLogTap>,
    ready: &mut dyn FnMut(),
) -> Result<SourceReport> {
    let settings = sim_settings(args)?;
    let bridge = BridgeModel::from_site(site).context("building the bridge model")?;
    let lead_in = args.lead_in.unwrap_or_else(|| default_lead_in(site));
    if !(lead_in.is_finite() && lead_in >= 0.0) {
        bail!("--lead-in must be ≥ 0 s, got {lead_in}");
    }
    let traffic = traffic(site, args.flow, args.seed, lead_in)?;
    let (mut sim, frames_total) = match args.vehicles {
        Some(0) => bail!("--vehicles must be ≥ 1"),
        Some(n) => {
            let vehicles: Vec<VehicleSpec> = traffic.take(n).collect();
            let length = bridge.length_m();
            let end_s = vehicles
                .iter()
                .filter_map(|v| v.time_at_m(length + v.truck.model().length_m()))
                .fold(0.0_f64, f64::max)
                + settings.tail_s;
            let sim = Simulation::new(&bridge, site, vehicles.into_iter(), &settings)
                .context("starting the simulation")?;
            let frames = (end_s * sim.fs_hz()).ceil() as u64;
            (sim, Some(frames))
        }
        None => (
            Simulation::new(&bridge, site, traffic, &settings)
                .context("starting the simulation")?,
            None,
        ),
    };
    let fs = sim.fs_hz();
    let channels = sim.channels();
    let block = args.block_frames.unwrap_or(if args.speed > 0.0 { 16 } else { 1024 }).max(1);
    let mut source = RawSource::<ipc::Service>::new(
        bus,
        &SourceSpec {
            node_name: "bwim-acquire".into(),
            stream_id: args.stream_id,
            channels,
            fs,
            first_sample: 0,
            wall0_ns: clock::wall_clock_ns(),
            connect_grace: std::time::Duration::from_millis(args.connect_grace_ms),
        },
    )?;
    if let Some(tap) = raw_log {
        source.set_raw_log(tap);
    }
    ready();
    log_info!(
        "sim: {} vehicles, {channels} channels at {fs} Hz, speed {}, blocks of {block} frames",
        args.vehicles.map_or("endless".to_string(), |n| n.to_string()),
        args.speed
    );
    let pacer = Pacer::new(0, fs, args.speed);
    let pace = (args.speed > 0.0).then_some(&pacer);
    loop {
        if !source.pause(std::time::Duration::ZERO) {
            break;
        }
        let done = source.next_sample();
        let frames = match frames_total {
            Some(t) if done >= t => {
                source.finish()?;
                source.linger(bwim_stages::linger::DEFAULT_LINGER);
                break;
            }
            Some(t) => (t - done).min(block as u64) as usize,
            None => block,
        };
        source.send_with(frames, pace, None, |buf| {
            sim.next_block(buf).map_err(|e| anyhow!("simulating: {e}"))
        })?;
    }
    source.close_raw_log();
    let r = source.report().clone();
    if r.undelivered > 0 {
        log_warn!("{} raw blocks reached no subscriber", r.undelivered);
    }
    Ok(r)
}
