//! `bwim simulate`: trucks crossing a bridge, written as a site, a recording and the truth.
//!
//! Writes into `--out DIR`:
//! - `site.toml`: the simulated bridge and its sensors as the rest of bwim reads them, naming
//! - `il.toml`: the theoretical influence lines of the FE model (each lane's weighing signal,
//!   and each weighing channel for each lane);
//! - `recording.bwim` (native format, see `recording/FORMAT.md`) and `recording.csv`
//!   (`time_s,<channels…>`), both in microstrain;
//! - `truth.json`: per vehicle id, type, lane, lateral position, speed, entry time (front axle at
//!   the bridge entrance, s from the first sample), axle offsets, static axle loads (kN),
//!   spacings, GVW, axle groups; plus the simulation settings and seed.
//!
//! The output is deterministic for a seed.

use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use bwim_recording::{CsvRecordingWriter, RecordingHeader, RecordingWriter};
use bwim_sim::measure::{Drift, NoiseLevel};
use bwim_sim::road::RoadClass;
use bwim_sim::traffic::{Scenario, TrafficConfig, TrafficGenerator, VehicleSpec};
use bwim_sim::truth::Truth;
use bwim_sim::vehicle::TruckKind;
use bwim_sim::{BridgeModel, BridgeSolver, SimSettings, Simulation};
use bwim_site::Site;

/// Where a single truck drives across the deck.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Position {
    /// The centre of its lane (the paper's "centre of lane 1" for lane 1).
    LaneCentre,
    /// The centre of the roadway (the paper's loading position 1).
    RoadwayCentre,
    /// This lateral position of the vehicle's centreline (m from the left kerb).
    Y(f64),
}

impl std::str::FromStr for Position {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "lane" | "lane-centre" | "lane-center" => Ok(Position::LaneCentre),
            "roadway" | "roadway-centre" | "roadway-center" | "centre" | "center" => {
                Ok(Position::RoadwayCentre)
            }
            other => other.parse::<f64>().map(Position::Y).map_err(|_| {
                format!("{s:?}: expected lane-centre, roadway-centre or a lateral position in m")
            }),
        }
    }
}

impl Position {
    /// The lateral position (m) on `site` for a truck in `lane`.
    pub fn y_m(&self, site: &Site, lane: u32) -> Result<f64> {
        Ok(match self {
            Position::LaneCentre => {
                site.lane(lane).with_context(|| format!("the site has no lane {lane}"))?.centre_y_m
            }
            Position::RoadwayCentre => site.bridge.width_m / 2.0,
            Position::Y(y) => *y,
        })
    }
}

/// Options of `bwim simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output directory (created if missing).
    #[arg(long, default_value = "sim-out")]
    pub out: PathBuf,
    /// Simulate this site instead of the built-in one (the paper's 20 m bridge).
    #[arg(long)]
    pub site: Option<PathBuf>,
    /// Truck of a single crossing: 2-axle, 3-axle or 5-axle.
    #[arg(long, default_value = "5-axle")]
    pub truck: TruckKind,
    /// Speed of a single crossing (m/s).
    #[arg(long, default_value_t = 20.0)]
    pub speed: f64,
    /// Constant acceleration of a single crossing (m/s², negative = braking).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub accel: f64,
    /// Lane of a single crossing.
    #[arg(long, default_value_t = 1)]
    pub lane: u32,
    /// Lateral position: lane-centre, roadway-centre, or y in m from the left kerb.
    #[arg(long, default_value = "lane-centre")]
    pub position: Position,
    /// Time the front axle reaches the bridge entrance (s from the first sample); leave the
    /// event detector a few seconds of quiet signal to learn the baseline and noise.
    #[arg(long, default_value_t = 6.0)]
    pub entry: f64,
    /// A scenario file instead of a single truck: a JSON list of vehicles
    /// (`id, truck, lane, lateral_y_m, speed_mps, accel_mps2, entry_time_s`; `truck` is
    /// 2-axle, 3-axle or 5-axle, or TwoAxle, ThreeAxle, FiveAxle as `bwim soak --truth` writes).
    #[arg(long, conflicts_with = "traffic")]
    pub scenario: Option<PathBuf>,
    /// A random traffic stream of N vehicles instead of a single truck.
    #[arg(long)]
    pub traffic: Option<usize>,
    /// Traffic flow of the random stream (vehicles per hour per lane).
    #[arg(long, default_value_t = TrafficConfig::default().flow_veh_per_h)]
    pub flow: f64,
    /// Road surface: smooth, very-good, good or average (ISO 8608, the paper's classes).
    #[arg(long, default_value = "good")]
    pub road: RoadClass,
    /// Noise, % of each channel's RMS over the passage (single crossings and scenarios).
    #[arg(long, default_value_t = 5.0)]
    pub noise: f64,
    /// Noise as an absolute standard deviation (µε); required form for --traffic.
    #[arg(long, conflicts_with = "noise")]
    pub noise_microstrain: Option<f64>,
    /// Slow baseline drift, RMS (µε); 0 = none.
    #[arg(long, default_value_t = 0.0)]
    pub drift: f64,
    /// Longest period of the drift (s).
    #[arg(long, default_value_t = 600.0)]
    pub drift_period: f64,
    /// Seed of the roads, the noise and the traffic.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Sample rate (Hz); default the site's (512 Hz for the built-in site).
    #[arg(long)]
    pub fs: Option<f64>,
    /// Solve every bridge DOF instead of the modal reduction.
    #[arg(long)]
    pub direct: bool,
    /// Skip the CSV recording (large for long traffic streams).
    #[arg(long)]
    pub no_csv: bool,
}

/// The site to simulate: the built-in one or the file given.
fn load_site(args: &Args) -> Result<Site> {
    let mut site = match &args.site {
        Some(p) => bwim_site::load(p).with_context(|| format!("reading site {}", p.display()))?,
        None => bwim_sim::default_site(),
    };
    if let Some(fs) = args.fs {
        if !(fs.is_finite() && fs > 0.0) {
            bail!("--fs must be a positive sample rate, got {fs}");
        }
        site.sample_rate_hz = fs;
    }
    Ok(site)
}

fn settings(args: &Args) -> Result<SimSettings> {
    let noise = match (args.noise_microstrain, args.traffic) {
        (Some(s), _) if s < 0.0 || !s.is_finite() => {
            bail!("--noise-microstrain must be ≥ 0, got {s}")
        }
        (Some(0.0), _) => NoiseLevel::None,
        (Some(s), _) => NoiseLevel::AbsoluteMicrostrain(s),
        (None, Some(_)) => NoiseLevel::AbsoluteMicrostrain(0.5),
        (None, None) if !(args.noise.is_finite() && args.noise >= 0.0) => {
            bail!("--noise must be a percentage ≥ 0, got {}", args.noise)
        }
        (None, None) if args.noise == 0.0 => NoiseLevel::None,
        (None, None) => NoiseLevel::PercentOfPassageRms(args.noise),
    };
    let drift = if args.drift > 0.0 {
        Some(Drift { amplitude_microstrain: args.drift, period_s: args.drift_period })
    } else {
        None
    };
    let mut s =
        SimSettings { road: args.road, seed: args.seed, noise, drift, ..Default::default() };
    if args.direct {
        s.solver = BridgeSolver::Direct;
    }
    Ok(s)
}

/// Runs `bwim simulate`.
pub fn run(args: &Args) -> Result<()> {
    let site = load_site(args)?;
    let bridge = BridgeModel::from_site(&site).context("building the bridge model")?;
    let settings = settings(args)?;
    fs::create_dir_all(&args.out)
        .with_context(|| format!("creating output directory {}", args.out.display()))?;
    write_site(&args.out, &bridge, &site)?;

    let truth = if let Some(n) = args.traffic {
        simulate_traffic(args, &bridge, &site, &settings, n)?
    } else {
        let scenario = match &args.scenario {
            Some(p) => read_scenario(p)?,
            None => Scenario {
                vehicles: vec![VehicleSpec {
                    id: 1,
                    truck: args.truck,
                    lane: args.lane,
                    lateral_y_m: args.position.y_m(&site, args.lane)?,
                    speed_mps: args.speed,
                    accel_mps2: args.accel,
                    entry_time_s: args.entry,
                }],
            },
        };
        for v in &scenario.vehicles {
            if site.lane(v.lane).is_none() {
                bail!(
                    "scenario: vehicle {} is in lane {}, the site has no such lane",
                    v.id,
                    v.lane
                );
            }
        }
        let min_gap = TrafficConfig::default().min_gap_m;
        scenario
            .validate(min_gap, 0.0, bridge.length_m())
            .map_err(|e| anyhow::anyhow!("scenario: {}", e.0))?;
        let run = bwim_sim::simulate_scenario(&bridge, &site, &scenario, &settings)
            .context("simulating")?;
        let mut rec = Recorder::create(&args.out, &site, !args.no_csv)?;
        rec.write(&run.samples)?;
        rec.finish()?;
        run.truth
    };
    let path = args.out.join("truth.json");
    let text = serde_json::to_string_pretty(&truth).context("serialising the truth")?;
    fs::write(&path, text + "\n").with_context(|| format!("writing {}", path.display()))?;
    eprintln!(
        "bwim simulate: {} vehicle(s) written to {} (site.toml, il.toml, recording.bwim{}, truth.json)",
        truth.vehicles.len(),
        args.out.display(),
        if args.no_csv { "" } else { ", recording.csv" }
    );
    Ok(())
}

fn read_scenario(path: &Path) -> Result<Scenario> {
    let text =
        fs::read_to_string(path).with_context(|| format!("reading scenario {}", path.display()))?;
    let vehicles: Vec<VehicleSpec> = serde_json::from_str(&text).with_context(|| {
        format!("scenario {}: expected a JSON list of vehicles", path.display())
    })?;
    Ok(Scenario { vehicles })
}

/// Writes `site.toml` and `il.toml` (theoretical influence lines of the FE model).
fn write_site(dir: &Path, bridge: &BridgeModel, site: &Site) -> Result<()> {
    let mut out = site.clone();
    out.weigh.influence_lines = super::theoretical_lines(bridge, site)?;
    bwim_site::save(&out, dir)
        .with_context(|| format!("writing the site into {}", dir.display()))?;
    Ok(())
}

/// The recording writers (native, and CSV unless disabled).
struct Recorder {
    native: RecordingWriter<BufWriter<File>>,
    csv: Option<CsvRecordingWriter<BufWriter<File>>>,
}

impl Recorder {
    fn create(dir: &Path, site: &Site, csv: bool) -> Result<Self> {
        let names: Vec<String> = site.channels.iter().map(|c| c.name.clone()).collect();
        let mut header = RecordingHeader::new(site.sample_rate_hz, names.clone());
        header.site = Some(site.name.clone());
        let path = dir.join("recording.bwim");
        let file = File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        let native = RecordingWriter::create(BufWriter::new(file), &header)
            .with_context(|| format!("writing {}", path.display()))?;
        let csv = if csv {
            let path = dir.join("recording.csv");
            let file =
                File::create(&path).with_context(|| format!("creating {}", path.display()))?;
            Some(
                CsvRecordingWriter::new(BufWriter::new(file), &names, site.sample_rate_hz)
                    .with_context(|| format!("writing {}", path.display()))?,
            )
        } else {
            None
        };
        Ok(Recorder { native, csv })
    }

    fn write(&mut self, block: &[f32]) -> Result<()> {
        self.native.write_block(block).context("writing recording.bwim")?;
        if let Some(c) = &mut self.csv {
            c.write_block(block).context("writing recording.csv")?;
        }
        Ok(())
    }

    fn finish(self) -> Result<()> {
        self.native.finish().context("finishing recording.bwim")?.flush()?;
        if let Some(c) = self.csv {
            c.finish().context("finishing recording.csv")?.flush()?;
        }
        Ok(())
    }
}

/// Streams `n` vehicles of random traffic block by block into the recording.
fn simulate_traffic(
    args: &Args,
    bridge: &BridgeModel,
    site: &Site,
    settings: &SimSettings,
    n: usize,
) -> Result<Truth> {
    if n == 0 {
        bail!("--traffic needs at least one vehicle");
    }
    let config = TrafficConfig { flow_veh_per_h: args.flow, ..Default::default() };
    let lanes: Vec<(u32, f64)> = site.lanes.iter().map(|l| (l.id, l.centre_y_m)).collect();
    let vehicles: Vec<VehicleSpec> = TrafficGenerator::new(config, &lanes, args.seed)
        .map_err(|e| anyhow::anyhow!("traffic: {}", e.0))?
        .take(n)
        .collect();
    let length = bridge.length_m();
    let end_s = vehicles
        .iter()
        .filter_map(|v| v.time_at_m(length + v.truck.model().length_m()))
        .fold(0.0_f64, f64::max)
        + settings.tail_s;
    let mut sim = Simulation::new(bridge, site, vehicles.into_iter(), settings)
        .context("starting the simulation")?;
    let mut rec = Recorder::create(&args.out, site, !args.no_csv)?;
    let channels = sim.channels();
    let frames_total = (end_s * sim.fs_hz()).ceil() as u64;
    let block_frames = 4096u64;
    let mut block = vec![0.0f32; block_frames as usize * channels];
    let mut done = 0u64;
    while done < frames_total {
        let frames = block_frames.min(frames_total - done) as usize;
        let buf = &mut block[..frames * channels];
        sim.next_block(buf).context("simulating")?;
        rec.write(buf)?;
        done += frames as u64;
    }
    rec.finish()?;
    Ok(Truth {
        vehicles: sim.truth_so_far().to_vec(),
        settings: serde_json::json!({ "sim": settings, "traffic": { "vehicles": n, "flow_veh_per_h": args.flow } }),
        seed: args.seed,
    })
}
