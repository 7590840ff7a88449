//! `bwim run`: the whole pipeline — source, filter, identify, weigh — as supervised processes
//! talking over iceoryx2 (or, with `--in-process`, as threads of this process, iceoryx2 between
//! the threads), then the vehicles, the latency table and the CPU time of every stage.
//!
//! With no arguments it simulates 10 vehicles of random traffic on the built-in bridge as fast
//! as the pipeline takes them (`--speed 0`) and finishes in seconds; `--speed 1` streams at
//! real time like a live DAQ. The stage executables (`bwim-acquire`, `bwim-replay`,
//! `bwim-filter`, `bwim-identify`, `bwim-weigh`) are looked up next to this executable.
//!
//! Process CLI contract (each stage): `bwim-<stage> --site SITE.toml --prefix PREFIX [stage
//! options]`, one line `READY <stage>` on stdout once its ports exist, exit 0 after the end of
//! stream or on SIGTERM/SIGINT. The run: consumers (weigh, identify, filter) start first and
//! must all be READY, then the source; the run ends when weigh exits (or, with `--external
//! weigh`, when the vehicle stream ends: an end-of-stream record or the publisher leaving; a
//! publisher that leaves without an end of stream, having sent fewer records than identify
//! found vehicles, and is not back within 3 s, fails the run: it crashed, or its unread records
//! went with it), on `--duration`, or on Ctrl-C/SIGTERM; whatever still runs gets SIGTERM, then SIGKILL after
//! 5 s; then the iceoryx2 files of the run's prefix are removed.
//!
//! Raw log: with `--source sim` or `stream`, acquire writes the raw stream to the on-disk raw
//! log (`bwim-rawlog`) unless `--no-raw-log` or the site's `raw_log.enabled = false`, in
//! `--raw-log DIR` or the site's `raw_log.dir` (relative to the site file: without `--site`,
//! in the run directory); `bwim reprocess` runs the pipeline again over it. With `--source
//! replay FILE` it is off unless `--raw-log DIR` is given: the recording already holds the
//! samples. Not written with `--in-process`.
//!
//! Every run has its own iceoryx2 prefix (default `bwim<pid>_`), so two runs never see each
//! other, and a run directory (default under the system temp dir) with the site files handed
//! to the stages and the latency histograms (`latency.json`).

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use bwim_bus::iceoryx2::prelude::{PortFactory, ServiceName, ipc};
use bwim_bus::iceoryx2::service::Service;
use bwim_bus::{AxlesRecord, BusConfig, EventHeader, RawHeader, VehicleRecord, vehicle_flags};
use bwim_site::Site;

use crate::supervise::latency::LatencyStats;
use crate::supervise::monitor::{EventSpan, Monitor, Seen, SharedProgress, Watch, with_progress};
use crate::supervise::{self, ChildSpec, CpuTime, End, Outcome, Supervisor, cleanup};

/// The stages, in pipeline order.
pub const STAGES: [&str; 4] = ["acquire", "filter", "identify", "weigh"];

/// The stages after the source: restarted on a crash, given `--stage-arg`s.
pub const CONSUMER_STAGES: [&str; 3] = ["filter", "identify", "weigh"];

/// Options of `bwim run`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Site file (with its influence lines); default: the built-in simulated bridge.
    #[arg(long)]
    pub site: Option<PathBuf>,
    /// Source: `sim` (simulated random traffic), `replay FILE` (.bwim or .csv recording),
    /// `stream PATH` (raw little-endian samples from a file, FIFO or tcp://HOST:PORT), or
    /// `rawlog DIR` (the raw log acquisition kept; `bwim reprocess` is the short form).
    #[arg(long, num_args = 1..=2, value_names = ["KIND", "FILE"], default_value = "sim")]
    pub source: Vec<String>,
    /// Vehicles to simulate (`--source sim`); default 10, or unlimited with --duration.
    #[arg(long)]
    pub vehicles: Option<u64>,
    /// Stop after this many seconds of running (wall clock).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Pace of the source: 1 = real time, 0 = as fast as the pipeline takes the samples.
    #[arg(long, default_value_t = 0.0)]
    pub speed: f64,
    /// Seed of the simulated traffic.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Earliest vehicle entry of the simulated traffic (s; default: the detector's warm-up,
    /// see `bwim-acquire sim --help`; 1 gives the stream of `bwim simulate --traffic`).
    #[arg(long)]
    pub lead_in: Option<f64>,
    /// Frames per raw block published by the source (default: the source's own).
    #[arg(long)]
    pub block_frames: Option<usize>,
    /// Sample format of `--source stream`: i16, i32 or f32.
    #[arg(long, default_value = "f32")]
    pub format: String,
    /// Write the vehicle records here (.jsonl, .csv or .sqlite by extension); repeatable.
    #[arg(long)]
    pub records: Vec<PathBuf>,
    /// Write the latency histograms here (JSON); default `latency.json` in the run directory.
    #[arg(long)]
    pub latency: Option<PathBuf>,
    /// Leave this stage out (acquire, filter, identify or weigh) so another process can take
    /// its place on the same prefix; repeatable.
    #[arg(long)]
    pub external: Vec<String>,
    /// How long to wait for an external stage to appear (s).
    #[arg(long, default_value_t = 120.0)]
    pub external_timeout: f64,
    /// iceoryx2 prefix of the run (default: unique, `bwim<pid>_`).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Directory for the site files given to the stages and the latency file.
    #[arg(long)]
    pub run_dir: Option<PathBuf>,
    /// Run the stage loops as threads of this process (iceoryx2 between the threads).
    #[arg(long)]
    pub in_process: bool,
    /// Print no per-vehicle table.
    #[arg(long)]
    pub quiet: bool,
    /// Write the raw log here (default: the site's `raw_log.dir`, relative to the site file;
    /// with `--source replay`, only if given).
    #[arg(long, conflicts_with = "no_raw_log")]
    pub raw_log: Option<PathBuf>,
    /// Do not write the raw log.
    #[arg(long)]
    pub no_raw_log: bool,
    /// With `--source rawlog DIR`: the part of the log to replay.
    #[command(flatten)]
    pub range: RawLogRange,
    /// Do not restart a filter, identify or weigh stage that crashes (the run fails instead).
    #[arg(long)]
    pub no_restart: bool,
    /// An extra argument for one consumer stage's process, `STAGE=ARG` (STAGE: filter,
    /// identify or weigh; repeatable; kept on restarts), e.g. `identify=--delay-ms=300` for an
    /// identify stage slowed by 300 ms per event, or `weigh=--log-level=debug`.
    #[arg(long, value_name = "STAGE=ARG", value_parser = parse_stage_arg)]
    pub stage_arg: Vec<(String, String)>,
    /// Print a status line on stderr this often (s; 0 = never): vehicles, gap records by
    /// reason, seconds of signal seen, events in the pipeline, a raw stream gone silent.
    #[arg(long, default_value_t = 60.0)]
    pub status_every: f64,
}

/// Parses `STAGE=ARG` of `--stage-arg`.
fn parse_stage_arg(s: &str) -> Result<(String, String), String> {
    let (stage, arg) = s
        .split_once('=')
        .ok_or_else(|| format!("{s:?}: expected STAGE=ARG, e.g. identify=--delay-ms=300"))?;
    if !CONSUMER_STAGES.contains(&stage) {
        return Err(format!("{stage:?}: the stage must be filter, identify or weigh"));
    }
    if arg.is_empty() {
        return Err(format!("{s:?}: the argument is empty"));
    }
    Ok((stage.to_string(), arg.to_string()))
}

/// Which part of a raw log to replay (`bwim-replay --raw-log DIR` options, as given).
#[derive(Debug, Clone, PartialEq, Default, clap::Args)]
pub struct RawLogRange {
    /// From this time (RFC 3339, ns since the Unix epoch, or +SECONDS from the start of the
    /// log). Selects part of a raw log (`--source rawlog DIR`, `bwim reprocess`).
    #[arg(long)]
    pub from: Option<String>,
    /// Up to this time (exclusive; as --from).
    #[arg(long)]
    pub to: Option<String>,
    /// From this stream sample index.
    #[arg(long)]
    pub from_sample: Option<u64>,
    /// Up to this stream sample index (exclusive).
    #[arg(long)]
    pub to_sample: Option<u64>,
}

impl RawLogRange {
    /// Whether any bound is given.
    pub fn is_some(&self) -> bool {
        *self != RawLogRange::default()
    }
}

/// Where the samples come from.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// `bwim-acquire sim`: random traffic (`None` = unlimited).
    Sim {
        /// Vehicles, then end of stream.
        vehicles: Option<u64>,
        /// Traffic seed.
        seed: u64,
        /// Earliest entry (s), `None` = the acquire default.
        lead_in: Option<f64>,
    },
    /// `bwim-replay FILE`.
    Replay(PathBuf),
    /// `bwim-acquire stream --input PATH --format F`.
    Stream {
        /// File, FIFO or tcp://HOST:PORT.
        input: String,
        /// i16, i32 or f32.
        format: String,
    },
    /// `bwim-replay --raw-log DIR …` (`bwim reprocess`).
    RawLog(RawLogSelection),
}

/// A raw log and the part of it to replay.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RawLogSelection {
    /// The log directory.
    pub dir: PathBuf,
    /// The part of it.
    pub range: RawLogRange,
}

impl Source {
    /// Whether the source can wait for a slow stage rather than lose samples: a file, or
    /// the simulator flat out (`speed` 0: "as fast as the pipeline takes them"); not a live
    /// DAQ or a paced simulation.
    pub fn can_wait(&self, speed: f64) -> bool {
        matches!(self, Source::Replay(_) | Source::RawLog(_))
            || (matches!(self, Source::Sim { .. }) && speed == 0.0)
    }

    /// The stage that runs this source.
    pub fn stage(&self) -> &'static str {
        match self {
            Source::Replay(_) | Source::RawLog(_) => "replay",
            _ => "acquire",
        }
    }
}

/// Everything one pipeline run needs (from `bwim run`'s options or from `bwim bench`).
#[derive(Debug, Clone)]
pub struct Plan {
    /// The site file handed to the stages.
    pub site_file: PathBuf,
    /// The site (loaded from `site_file`).
    pub site: Site,
    /// The source.
    pub source: Source,
    /// Source pace (0 = flat out).
    pub speed: f64,
    /// Frames per raw block, if not the source's default.
    pub block_frames: Option<usize>,
    /// Record sinks of the weigher.
    pub records: Vec<PathBuf>,
    /// Stages left to external processes.
    pub external: Vec<String>,
    /// Wait for external stages at most this long.
    pub external_timeout: Duration,
    /// Stop after this long.
    pub duration: Option<Duration>,
    /// Bus settings (prefix).
    pub bus: BusConfig,
    /// Threads instead of processes.
    pub in_process: bool,
    /// Keep the vehicle records seen on the bus.
    pub keep_records: bool,
    /// Count the raw samples on the bus (throughput of a run whose length is not known).
    pub watch_raw: bool,
    /// Have the source write the raw log in this directory (`None`: no raw log).
    pub raw_log: Option<PathBuf>,
    /// Directory of the stage executables.
    pub bin_dir: PathBuf,
    /// Restart crashed consumer stages (`None`: a crash fails the run).
    pub restart: Option<supervise::Restart>,
    /// Extra arguments of consumer stages (stage, argument), after the common ones.
    pub stage_args: Vec<(String, String)>,
    /// Print a status line this often (`None`: never).
    pub status_every: Option<Duration>,
}

/// What a run produced.
#[derive(Debug)]
pub struct Report {
    /// How it ended.
    pub outcome: Outcome,
    /// What the vehicle monitor saw (count, latency, records, raw throughput).
    pub seen: Seen,
    /// CPU time per stage (stage name, time).
    pub cpu: Vec<(String, CpuTime)>,
    /// Wall time from the source's start to the end of the pipeline.
    pub wall: Duration,
    /// Stages that had to be killed.
    pub killed: Vec<String>,
    /// iceoryx2 files removed after the run (`None`: live nodes remained, files kept).
    pub cleaned: Option<usize>,
    /// Restarts per stage that crashed (stage, count).
    pub restarts: Vec<(String, u32)>,
    /// Events seen on **event** that got no record, gap record or `EVENT_DONE` marker on
    /// **vehicle** (e.g. published while the weigh stage was down): written to the record
    /// files as gap records (reason `NOT_WEIGHED`) at the end of the run.
    pub not_weighed: Vec<EventSpan>,
}

/// Runs `bwim run`.
pub fn run(args: &Args) -> Result<()> {
    supervise::signals::block().context("blocking signals")?;
    quiet_iceoryx();
    let prefix = args.prefix.clone().unwrap_or_else(default_prefix);
    let run_dir = args.run_dir.clone().unwrap_or_else(|| {
        std::env::temp_dir().join(format!("bwim-run-{}", prefix.trim_end_matches('_')))
    });
    std::fs::create_dir_all(&run_dir)
        .with_context(|| format!("creating run directory {}", run_dir.display()))?;
    let (site_file, site) = site_for_stages(args.site.as_deref(), &run_dir)?;
    let source = parse_source(args)?;
    for e in &args.external {
        if !STAGES.contains(&e.as_str()) {
            bail!("--external {e:?}: expected one of {}", STAGES.join(", "));
        }
    }
    if !(args.speed.is_finite() && args.speed >= 0.0) {
        bail!("--speed must be ≥ 0 (0 = as fast as possible), got {}", args.speed);
    }
    let duration = match args.duration {
        Some(d) if !(d.is_finite() && d > 0.0) => bail!("--duration must be > 0 s, got {d}"),
        Some(d) => Some(Duration::from_secs_f64(d)),
        None => None,
    };
    if !(args.status_every.is_finite() && args.status_every >= 0.0) {
        bail!("--status-every must be ≥ 0 s (0 = never), got {}", args.status_every);
    }
    if args.in_process && !args.stage_arg.is_empty() {
        bail!("--stage-arg passes arguments to stage processes: not with --in-process");
    }
    let raw_log = raw_log_choice(args, &source, &site, &site_file);
    if raw_log.is_some() && args.in_process {
        eprintln!("bwim run: --in-process writes no raw log");
    }
    let bus = bus_for(&source, args.speed, prefix);
    let plan = Plan {
        site_file,
        site,
        source,
        speed: args.speed,
        block_frames: args.block_frames,
        records: args.records.clone(),
        external: args.external.clone(),
        external_timeout: Duration::from_secs_f64(args.external_timeout.max(0.0)),
        duration,
        bus,
        in_process: args.in_process,
        keep_records: !args.quiet,
        watch_raw: true,
        raw_log: raw_log.filter(|_| !args.in_process),
        bin_dir: bin_dir()?,
        restart: (!args.no_restart).then(supervise::Restart::default),
        stage_args: args.stage_arg.clone(),
        status_every: (args.status_every > 0.0).then(|| Duration::from_secs_f64(args.status_every)),
    };
    let report = execute(&plan)?;
    let latency_file = args.latency.clone().unwrap_or_else(|| run_dir.join("latency.json"));
    write_latency(&latency_file, &report.seen.latency)?;
    print_summary(&plan, &report, !args.quiet);
    println!("latency histograms: {}", latency_file.display());
    for r in &plan.records {
        println!("records: {}", r.display());
    }
    if let Some(d) = &plan.raw_log {
        println!("raw log: {} (`bwim reprocess {}` runs it again)", d.display(), d.display());
    }
    match report.outcome {
        Outcome::Finished | Outcome::Deadline => Ok(()),
        Outcome::Stopped(sig) => {
            eprintln!("bwim run: stopped by {}", supervise::signals::name(sig));
            Ok(())
        }
        Outcome::Failed(why) => bail!("the pipeline failed: {why}"),
    }
}

/// iceoryx2 logs warnings only from `IOX2_LOG_LEVEL`, errors otherwise (its "no config file"
/// notice is noise here).
pub fn quiet_iceoryx() {
    use bwim_bus::iceoryx2::prelude::{LogLevel, set_log_level_from_env_or};
    set_log_level_from_env_or(LogLevel::Error);
}

/// `bwim<pid>_`: unique among the runs of this machine.
pub fn default_prefix() -> String {
    format!("bwim{}_", std::process::id())
}

/// The directory holding this executable (and the stage executables next to it).
pub fn bin_dir() -> Result<PathBuf> {
    let exe = std::env::current_exe().context("locating the bwim executable")?;
    let dir = exe.parent().context("the bwim executable has no directory")?;
    Ok(dir.to_path_buf())
}

/// Where the source writes the raw log: on by default for a live source (sim, stream), off for
/// a replay unless `--raw-log DIR` is given.
fn raw_log_choice(args: &Args, source: &Source, site: &Site, site_file: &Path) -> Option<PathBuf> {
    if args.no_raw_log {
        return None;
    }
    match (source, &args.raw_log) {
        (_, Some(d)) => Some(d.clone()),
        (Source::Replay(_) | Source::RawLog(_), None) => None,
        (_, None) if site.raw_log.enabled => Some(site.raw_log.resolve_dir(site_file)),
        (_, None) => None,
    }
}

fn parse_source(args: &Args) -> Result<Source> {
    let kind = args.source.first().map_or("sim", String::as_str);
    let file = args.source.get(1);
    if args.range.is_some() && kind != "rawlog" {
        bail!(
            "--from, --to, --from-sample and --to-sample select part of a raw log: they need --source rawlog DIR"
        );
    }
    Ok(match (kind, file) {
        ("sim", None) => Source::Sim {
            vehicles: args.vehicles.or(if args.duration.is_some() { None } else { Some(10) }),
            seed: args.seed,
            lead_in: args.lead_in,
        },
        ("replay", Some(f)) => Source::Replay(f.into()),
        ("rawlog", Some(d)) => {
            Source::RawLog(RawLogSelection { dir: d.into(), range: args.range.clone() })
        }
        ("stream", Some(f)) => Source::Stream { input: f.clone(), format: args.format.clone() },
        ("replay" | "stream", None) => bail!("--source {kind} needs a FILE"),
        ("rawlog", None) => bail!("--source rawlog needs the log's DIR"),
        ("sim", Some(f)) => bail!("--source sim takes no file (got {f:?})"),
        (other, _) => {
            bail!("--source {other:?}: expected sim, replay FILE, stream PATH or rawlog DIR")
        }
    })
}

/// The site file the stages read: the one given, or the built-in site written (with its
/// theoretical influence lines) into `dir` as site.toml + il.toml.
pub fn site_for_stages(site: Option<&Path>, dir: &Path) -> Result<(PathBuf, Site)> {
    if let Some(p) = site {
        let s = bwim_site::load(p).with_context(|| format!("reading site {}", p.display()))?;
        return Ok((p.to_path_buf(), s));
    }
    let site = super::builtin_site()?;
    let path = bwim_site::save(&site, dir).context("writing the built-in site")?;
    Ok((path, site))
}

fn common_args(plan: &Plan) -> Vec<OsString> {
    let mut args = vec![
        "--site".into(),
        plan.site_file.clone().into(),
        "--prefix".into(),
        plan.bus.prefix.clone().into(),
    ];
    if plan.source.can_wait(plan.speed) {
        args.extend([
            "--send-timeout-ms".into(),
            REPLAY_SEND_TIMEOUT.as_millis().to_string().into(),
        ]);
    }
    args
}

/// Send timeout of every stage when the source is a file (a replay or the raw log): the file
/// waits for the slowest stage instead of losing blocks or events, as long as no stage stops
/// taking samples for this long (a dead one: the run fails on its exit anyway).
pub const REPLAY_SEND_TIMEOUT: Duration = Duration::from_secs(60);

/// The bus of a run of `source` at `speed` on `prefix`: the default, with
/// [`REPLAY_SEND_TIMEOUT`] when the source can wait.
pub fn bus_for(source: &Source, speed: f64, prefix: String) -> BusConfig {
    let bus = BusConfig::with_prefix(prefix);
    if source.can_wait(speed) { bus.with_send_timeout(REPLAY_SEND_TIMEOUT) } else { bus }
}

fn stage_exe(plan: &Plan, stage: &str) -> PathBuf {
    plan.bin_dir.join(format!("bwim-{stage}"))
}

/// The command line of a consumer stage (filter, identify, weigh).
pub fn consumer_spec(plan: &Plan, stage: &str) -> ChildSpec {
    let mut args = common_args(plan);
    if stage == "weigh" {
        for r in &plan.records {
            args.push("--records".into());
            args.push(r.clone().into());
        }
    }
    args.extend(plan.stage_args.iter().filter(|(s, _)| s == stage).map(|(_, a)| a.into()));
    ChildSpec { stage: stage.into(), program: stage_exe(plan, stage), args }
}

/// The command line of the source stage.
pub fn source_spec(plan: &Plan) -> ChildSpec {
    let mut args = common_args(plan);
    let speed = format!("{}", plan.speed);
    let acquire_log = |args: &mut Vec<OsString>| match &plan.raw_log {
        Some(d) => args.extend(["--raw-log".into(), d.clone().into()]),
        None => args.push("--no-raw-log".into()),
    };
    match &plan.source {
        Source::Sim { vehicles, seed, lead_in } => {
            acquire_log(&mut args);
            args.push("sim".into());
            if let Some(n) = vehicles {
                args.extend(["--vehicles".into(), n.to_string().into()]);
            }
            if let Some(l) = lead_in {
                args.extend(["--lead-in".into(), l.to_string().into()]);
            }
            args.extend(["--seed".into(), seed.to_string().into()]);
            args.extend(["--speed".into(), speed.into()]);
            if let Some(b) = plan.block_frames {
                args.extend(["--block-frames".into(), b.to_string().into()]);
            }
        }
        Source::Replay(file) => {
            args.extend(["--speed".into(), speed.into()]);
            if let Some(b) = plan.block_frames {
                args.extend(["--block-frames".into(), b.to_string().into()]);
            }
            if let Some(d) = &plan.raw_log {
                args.extend(["--write-raw-log".into(), d.clone().into()]);
            }
            args.push(file.clone().into());
        }
        Source::RawLog(sel) => {
            args.extend(["--speed".into(), speed.into()]);
            args.extend(["--raw-log".into(), sel.dir.clone().into()]);
            for (flag, v) in [("--from", &sel.range.from), ("--to", &sel.range.to)] {
                if let Some(v) = v {
                    args.extend([flag.into(), v.into()]);
                }
            }
            for (flag, v) in
                [("--from-sample", sel.range.from_sample), ("--to-sample", sel.range.to_sample)]
            {
                if let Some(v) = v {
                    args.extend([flag.into(), v.to_string().into()]);
                }
            }
            if let Some(d) = &plan.raw_log {
                args.extend(["--write-raw-log".into(), d.clone().into()]);
            }
        }
        Source::Stream { input, format } => {
            acquire_log(&mut args);
            args.push("stream".into());
            args.extend(["--input".into(), input.into(), "--format".into(), format.into()]);
            if let Some(b) = plan.block_frames {
                args.extend(["--block-frames".into(), b.to_string().into()]);
            }
        }
    }
    let stage = plan.source.stage();
    ChildSpec { stage: stage.into(), program: stage_exe(plan, stage), args }
}

/// Number of publishers on the output service of `stage` (None if the service does not
/// exist yet).
pub fn output_publishers<S: Service>(
    node: &bwim_bus::iceoryx2::node::Node<S>,
    stage: &str,
) -> Option<usize> {
    use bwim_bus::services::{AXLES_SERVICE, EVENT_SERVICE, RAW_SERVICE, VEHICLE_SERVICE};
    let name = |n: &str| ServiceName::new(n).ok();
    match stage {
        "acquire" => node
            .service_builder(&name(RAW_SERVICE)?)
            .publish_subscribe::<[f32]>()
            .user_header::<RawHeader>()
            .open()
            .ok()
            .map(|f| f.dynamic_config().number_of_publishers()),
        "filter" => node
            .service_builder(&name(EVENT_SERVICE)?)
            .publish_subscribe::<[f32]>()
            .user_header::<EventHeader>()
            .open()
            .ok()
            .map(|f| f.dynamic_config().number_of_publishers()),
        "identify" => node
            .service_builder(&name(AXLES_SERVICE)?)
            .publish_subscribe::<AxlesRecord>()
            .open()
            .ok()
            .map(|f| f.dynamic_config().number_of_publishers()),
        "weigh" => node
            .service_builder(&name(VEHICLE_SERVICE)?)
            .publish_subscribe::<VehicleRecord>()
            .open()
            .ok()
            .map(|f| f.dynamic_config().number_of_publishers()),
        _ => None,
    }
}

/// Whether a vehicle record is the weigher's end-of-stream marker.
pub fn is_end_marker(r: &VehicleRecord) -> bool {
    r.flags & vehicle_flags::END_OF_STREAM != 0
}

/// Builds the stage executables when `bwim` runs under `cargo run` (which builds only the
/// binary it runs: `cargo run --release -- run` on a fresh clone would find no stage), with
/// the cargo, manifest and profile of the running `bwim` (the profile from its directory's
/// name: `debug` is the dev profile). Outside cargo it does nothing: an installed `bwim` finds
/// its stages beside it or says they are missing.
fn build_stages(bin_dir: &Path) -> Result<()> {
    let (Some(cargo), Some(manifest)) =
        (std::env::var_os("CARGO"), std::env::var_os("CARGO_MANIFEST_DIR"))
    else {
        return Ok(());
    };
    let profile = bin_dir.file_name().and_then(|n| n.to_str()).unwrap_or("debug");
    let profile = if profile == "debug" { "dev" } else { profile };
    let mut cmd = std::process::Command::new(cargo);
    cmd.arg("build").arg("--bins").arg("--profile").arg(profile);
    cmd.arg("--manifest-path").arg(Path::new(&manifest).join("Cargo.toml"));
    if let Some(target) = bin_dir.parent() {
        cmd.arg("--target-dir").arg(target);
    }
    eprintln!("bwim run: building the stage executables (cargo build --bins --profile {profile})");
    let status = cmd.status().context("running cargo to build the stage executables")?;
    if !status.success() {
        bail!("cargo could not build the stage executables ({status})");
    }
    Ok(())
}

/// Runs one pipeline as `plan` says and returns what it did. Signals must already be blocked
/// ([`supervise::signals::block`]).
pub fn execute(plan: &Plan) -> Result<Report> {
    if plan.in_process {
        return crate::supervise::threads::execute(plan);
    }
    let config = &plan.bus;
    let (cleaned_before, _) = cleanup::dead_nodes(config);
    if cleaned_before > 0 {
        eprintln!("bwim run: removed the resources of {cleaned_before} dead node(s) of the prefix");
    }
    let missing = || {
        STAGES
            .iter()
            .filter(|&&stage| !plan.external.iter().any(|e| e == stage))
            .map(|&stage| {
                stage_exe(plan, if stage == "acquire" { plan.source.stage() } else { stage })
            })
            .find(|exe| !exe.exists())
    };
    if missing().is_some() {
        build_stages(&plan.bin_dir)?;
    }
    if let Some(exe) = missing() {
        bail!(
            "stage executable {} not found (build them all with `cargo build --release --bins`)",
            exe.display()
        );
    }
    let mut sup = Supervisor::new(supervise::Settings::default())?;
    // The books of event against vehicle need our weigher (an external one sends no
    // EVENT_DONE markers).
    let books = !plan.external.iter().any(|e| e == "weigh");
    let watch = Watch {
        keep_records: plan.keep_records,
        raw: plan.watch_raw || books,
        events: books,
        status_every: plan.status_every,
        // An external weigher cannot be restarted by us: its leaving early fails the run.
        weighed_all: !books,
    };
    let monitor = Monitor::start::<ipc::Service>(config, watch, is_end_marker, sup.sender())?;
    let result = supervise_processes(plan, &mut sup, &monitor);
    let killed = sup.shutdown();
    let progress = monitor.progress();
    let mut seen = monitor.finish()?;
    let cpu = sup.cpu_times();
    let restarts = sup.restart_counts();
    drop(sup);
    let cleaned = cleanup::after_run(config);
    let (outcome, wall) = result?;
    let not_weighed =
        if books { with_progress(&progress, |p| p.unaccounted()) } else { Vec::new() };
    report_not_weighed(plan, &not_weighed, &mut seen)?;
    Ok(Report { outcome, seen, cpu, wall, killed, cleaned, restarts, not_weighed })
}

/// Writes a gap record (reason `NOT_WEIGHED`) for each of `spans` to the record files and
/// adds it to the records seen.
fn report_not_weighed(plan: &Plan, spans: &[EventSpan], seen: &mut Seen) -> Result<()> {
    if spans.is_empty() {
        return Ok(());
    }
    eprintln!(
        "bwim run: {} event(s) got no record (not weighed): written as gap records",
        spans.len()
    );
    let mut sinks = bwim_stages::sinks::open_sinks(&plan.records, &plan.site.name)
        .context("opening the record files for the gap records")?;
    for e in spans {
        let (w, rec) = bwim_stages::convert::gap_records(
            e.event_id,
            e.first_sample,
            e.samples,
            e.sample_rate_hz,
            e.wall_ns,
            bwim_bus::gap_reason::NOT_WEIGHED,
        );
        for sink in &mut sinks {
            sink.write(&rec).with_context(|| format!("gap record of event {}", e.event_id))?;
        }
        seen.gap_records += 1;
        *seen.gap_reasons.entry(bwim_bus::gap_reason::NOT_WEIGHED).or_default() += 1;
        if plan.keep_records {
            seen.records.push(w);
        }
    }
    for sink in &mut sinks {
        sink.finish().context("closing the record files")?;
    }
    Ok(())
}

/// The restart hook of `bwim run`: removes the dead node's iceoryx2 resources, then gives the
/// stage's own command line plus what it needs to take over (see `bus/CONTRACT.md`, "Gaps").
fn respawn_hook(plan: &Plan, progress: SharedProgress) -> supervise::RespawnHook {
    let config = plan.bus.clone();
    let raw_log = plan.raw_log.clone();
    let base: Vec<ChildSpec> = CONSUMER_STAGES.iter().map(|s| consumer_spec(plan, s)).collect();
    Box::new(move |crashed: &ChildSpec| {
        let (removed, failed) = cleanup::dead_nodes(&config);
        if failed > 0 {
            eprintln!("bwim run: {failed} dead node(s) could not be cleaned ({removed} were)");
        }
        let mut spec =
            base.iter().find(|b| b.stage == crashed.stage).cloned().unwrap_or(crashed.clone());
        let p = with_progress(&progress, |p| p.clone_marks());
        let mut push = |a: &str, v: Option<u64>| {
            spec.args.push(a.into());
            if let Some(v) = v {
                spec.args.push(v.to_string().into());
            }
        };
        match crashed.stage.as_str() {
            "filter" => {
                let (first_id, mut after_sample) = p.filter_resume();
                if p.event_ended
                    && let Some(end) = p.raw_ended_at
                {
                    // The filter had searched the whole stream and sent its end.
                    after_sample = after_sample.max(end);
                }
                // Never reuse an id the weigher has seen, even if the monitor missed its event.
                let id = first_id.max(p.last_outcome.map_or(0, |o| o + 1));
                push("--first-event-id", Some(id));
                push("--resume-after-sample", Some(after_sample));
                if let Some(end) = p.raw_ended_at {
                    push("--input-ended-at", Some(end));
                }
                if let Some(dir) = &raw_log {
                    spec.args.extend(["--raw-log".into(), dir.clone().into()]);
                    if let Some((stream, epoch)) = p.raw_stream {
                        let ids = format!("{stream}:{epoch}");
                        spec.args.extend(["--raw-stream-epoch".into(), ids.into()]);
                    }
                }
            }
            "identify" => {
                if let Some(n) = p.last_identified {
                    push("--skip-through-event", Some(n));
                }
                if p.event_ended {
                    push("--input-ended", None);
                }
            }
            "weigh" => {
                if let Some(n) = p.last_outcome {
                    push("--skip-through-event", Some(n));
                }
                if p.event_ended {
                    push("--event-ended", None);
                }
                if p.axles_ended {
                    push("--axles-ended", None);
                }
            }
            _ => {}
        }
        spec
    })
}

fn supervise_processes(
    plan: &Plan,
    sup: &mut Supervisor,
    monitor: &Monitor,
) -> Result<(Outcome, Duration)> {
    let progress = monitor.progress();
    let external = |s: &str| plan.external.iter().any(|e| e == s);
    let consumers: Vec<ChildSpec> = ["weigh", "identify", "filter"]
        .iter()
        .filter(|s| !external(s))
        .map(|s| consumer_spec(plan, s))
        .collect();
    let ids = sup.start(consumers.clone())?;
    if let Some(policy) = plan.restart {
        let stages: Vec<&str> = consumers.iter().map(|c| c.stage.as_str()).collect();
        sup.restart_on_crash(&stages, policy, respawn_hook(plan, progress));
        // The raw service keeps no history: a source that can wait (a file, or the simulator
        // flat out) is paused while the filter restarts rather than run on into the dead
        // filter's queue. The event and axles services keep the last 32 / 64 for a restarted
        // identify or weigh, so while one of those restarts every stage upstream of it is
        // paused too: flat out, the filter would otherwise work through its buffered raw
        // blocks (up to 512, some 1,000 s of traffic) and publish past what the history holds
        // (a 24 h soak lost 120 and 60 events to one identify kill, pausing the source alone).
        // A live source keeps streaming (its samples are lost either way, or reported as gaps).
        if plan.source.can_wait(plan.speed) {
            // The restarted stages in pipeline order: each pauses the source and those before it.
            let restarted: Vec<&str> = ["filter", "identify", "weigh"]
                .into_iter()
                .filter(|s| stages.contains(s))
                .collect();
            for (k, crashed) in restarted.iter().enumerate() {
                for paused in
                    std::iter::once(plan.source.stage()).chain(restarted[..k].iter().copied())
                {
                    sup.pause_while_restarting(crashed, paused);
                }
            }
        }
    }
    let weigh_idx = consumers.iter().position(|c| c.stage == "weigh").map(|i| ids[i]);
    let others: Vec<&str> =
        ["weigh", "identify", "filter"].into_iter().filter(|s| external(s)).collect();
    if !others.is_empty() {
        let node = plan.bus.node::<ipc::Service>("bwim-run").context("supervisor node")?;
        for stage in others {
            eprintln!(
                "bwim run: waiting for an external {stage} stage on prefix {} (site: {})",
                plan.bus.prefix,
                plan.site_file.display()
            );
            sup.wait_for(
                &format!("an external {stage} stage"),
                Some(plan.external_timeout),
                Duration::from_millis(100),
                || output_publishers(&node, stage).unwrap_or(0) > 0,
            )?;
            eprintln!("bwim run: external {stage} connected");
            if stage == "weigh" {
                monitor.mark_publisher_seen();
            }
        }
    }
    let started = Instant::now();
    let source_idx = if external("acquire") {
        eprintln!("bwim run: the source is external (prefix {})", plan.bus.prefix);
        None
    } else {
        Some(sup.start(vec![source_spec(plan)])?[0])
    };
    eprintln!("bwim run: pipeline running (prefix {})", plan.bus.prefix);
    let end = match weigh_idx {
        Some(i) => End::Child(i),
        None => End::External,
    };
    let deadline = plan.duration.map(|d| started + d);
    let mut outcome = sup.wait(end, deadline);
    if outcome == Outcome::Deadline && source_idx.is_some() {
        // Stop the source; what is in flight drains through the pipeline.
        sup.signal(&[plan.source.stage()], libc::SIGTERM);
        let drain = Instant::now() + Duration::from_secs(5);
        if sup.wait(end, Some(drain)) == Outcome::Finished {
            outcome = Outcome::Deadline;
        }
    }
    Ok((outcome, started.elapsed()))
}

/// Writes the histograms as JSON.
pub fn write_latency(path: &Path, latency: &LatencyStats) -> Result<()> {
    let text = serde_json::to_string_pretty(&latency.to_json()).context("serialising latency")?;
    std::fs::write(path, text + "\n").with_context(|| format!("writing {}", path.display()))
}

/// Throughput figures of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Throughput {
    /// Frames (samples per channel) through the pipeline.
    pub frames: u64,
    /// Seconds of signal.
    pub signal_s: f64,
    /// Wall seconds.
    pub wall_s: f64,
}

impl Throughput {
    /// Frames per second of wall time.
    pub fn frames_per_s(&self) -> f64 {
        if self.wall_s > 0.0 { self.frames as f64 / self.wall_s } else { 0.0 }
    }
    /// Seconds of signal per second of wall time.
    pub fn x_realtime(&self) -> f64 {
        if self.wall_s > 0.0 { self.signal_s / self.wall_s } else { 0.0 }
    }
}

/// Short name of a gap reason code (`bwim_bus::gap_reason`) for the summary.
pub fn gap_reason_name(code: u32) -> &'static str {
    use bwim_bus::gap_reason as g;
    match code {
        g::NOT_FILTERED => "not searched",
        g::NOT_IDENTIFIED => "not identified",
        g::NOT_WEIGHED => "not weighed",
        g::SAMPLES_MISSING => "samples missing",
        _ => "other",
    }
}

/// The gap records of `seen` per reason, as `not identified 3, not weighed 1`.
pub fn gap_reasons_text(seen: &Seen) -> String {
    let parts: Vec<String> =
        seen.gap_reasons.iter().map(|(&c, n)| format!("{} {n}", gap_reason_name(c))).collect();
    parts.join(", ")
}

fn print_summary(plan: &Plan, r: &Report, vehicles_table: bool) {
    let s = &r.seen;
    if vehicles_table && !s.records.is_empty() {
        println!(
            "{:>6} {:>3} {:>5} {:>6} {:>8} {:>6} {:>9}  flags",
            "event", "veh", "lane", "y m", "km/h", "axles", "GVW kN"
        );
        for v in &s.records {
            // The lateral position (m from the deck's left edge) where identification read one.
            let y = bwim_stages::convert::lateral_y_m(&v.quality)
                .map_or_else(|| "-".to_string(), |y| format!("{y:.2}"));
            println!(
                "{:>6} {:>3} {:>5} {:>6} {:>8.1} {:>6} {:>9.1}  {:#x}",
                v.event_id,
                v.vehicle_index,
                v.lane,
                y,
                v.speed_m_s * 3.6,
                v.axle_count,
                v.gvw_kn,
                v.flags
            );
        }
    }
    let mode = if plan.in_process { "in-process (threads, ipc)" } else { "processes (ipc)" };
    println!(
        "\nbwim run: {} vehicle(s) weighed in {:.2} s, {mode}, prefix {}",
        s.vehicles,
        r.wall.as_secs_f64(),
        plan.bus.prefix
    );
    if s.raw_frames > 0 && s.raw_rate_hz > 0.0 {
        let t = Throughput {
            frames: s.raw_frames,
            signal_s: s.raw_frames as f64 / s.raw_rate_hz,
            wall_s: r.wall.as_secs_f64(),
        };
        println!(
            "stream: {} samples × {} channels ({:.1} s of signal) in {} blocks: {:.0} samples/s, {:.1}× real time",
            t.frames,
            plan.site.channels.len(),
            t.signal_s,
            s.raw_blocks,
            t.frames_per_s(),
            t.x_realtime()
        );
    }
    println!("\n{}", s.latency.table());
    if !r.cpu.is_empty() {
        let parts: Vec<String> =
            r.cpu.iter().map(|(n, c)| format!("{n} {:.2}", c.total_s())).collect();
        println!("CPU seconds per stage: {}", parts.join(", "));
    }
    if !r.killed.is_empty() {
        println!("killed after the stop timeout: {}", r.killed.join(", "));
    }
    if !r.restarts.is_empty() {
        let parts: Vec<String> = r.restarts.iter().map(|(n, k)| format!("{n} {k}")).collect();
        println!("stages restarted after a crash: {}", parts.join(", "));
    }
    if s.gap_records > 0 {
        println!(
            "gaps: {} gap record(s) (spans or events not weighed: vehicles may be missing there): {}; {} found at the end",
            s.gap_records,
            gap_reasons_text(s),
            r.not_weighed.len()
        );
    }
    if r.cleaned.is_none() {
        println!("iceoryx2 files of prefix {} kept: live nodes remain", plan.bus.prefix);
    }
}
