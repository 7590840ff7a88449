//! `bwim reprocess`: run the pipeline again over the raw log that acquisition kept, e.g. after
//! a recalibration or a change of settings.
//!
//! It is `bwim run --source rawlog DIR` with the options that make sense for it: the site to
//! weigh with (default: the built-in simulated site, which is where a `bwim run` without
//! `--site` logged), the part of the log (`--from`/`--to` as RFC 3339, ns since the Unix epoch
//! or `+SECONDS` from the start of the log; `--from-sample`/`--to-sample` by stream sample
//! index), where the records go, and the pace (default: as fast as the pipeline goes).
//! Damaged records of the log are skipped and counted, never published. The selection must
//! hold one acquisition run; a range over several is refused with their times.
//!
//! By event: `--event ID --event-records FILE` looks the event up in a record file of the run
//! that logged (its `event_start_sample`; a gap record works too) and reprocesses from the
//! detector's warm-up before it (`baseline_guard_s + warmup_s + pre_trigger_s + 1` s) to its
//! longest possible end (`max_event_s + post_trigger_s`). The new records number their events
//! afresh (from 0), and neighbouring events inside that span come out too.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};

use super::run;

/// Options of `bwim reprocess`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// The raw log directory (the site's `raw_log.dir`, or `bwim run --raw-log DIR`).
    pub dir: PathBuf,
    /// Site file to process with; default: the built-in simulated bridge.
    #[arg(long)]
    pub site: Option<PathBuf>,
    /// The part of the log.
    #[command(flatten)]
    pub range: run::RawLogRange,
    /// Write the vehicle records here (.jsonl, .csv or .sqlite by extension); repeatable.
    #[arg(long)]
    pub records: Vec<PathBuf>,
    /// Pace: 1 = real time, 0 = as fast as the pipeline takes the samples.
    #[arg(long, default_value_t = 0.0)]
    pub speed: f64,
    /// Write the latency histograms here (JSON); default `latency.json` in the run directory.
    #[arg(long)]
    pub latency: Option<PathBuf>,
    /// iceoryx2 prefix of the run (default: unique, `bwim<pid>_`).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Directory for the site files given to the stages and the latency file.
    #[arg(long)]
    pub run_dir: Option<PathBuf>,
    /// Print no per-vehicle table.
    #[arg(long)]
    pub quiet: bool,
    /// Reprocess the span of this event (an `event_id` of `--event-records`).
    #[arg(long, requires = "event_records", conflicts_with_all = ["from", "to", "from_sample", "to_sample"])]
    pub event: Option<u64>,
    /// The record file (.jsonl, .csv or .sqlite) that names `--event`.
    #[arg(long, requires = "event")]
    pub event_records: Option<PathBuf>,
}

/// The `bwim run` that `args` stands for.
pub fn run_args(args: &Args) -> run::Args {
    run::Args {
        site: args.site.clone(),
        source: vec!["rawlog".into(), args.dir.display().to_string()],
        vehicles: None,
        duration: None,
        speed: args.speed,
        seed: 1,
        lead_in: None,
        block_frames: None,
        format: "f32".into(),
        records: args.records.clone(),
        latency: args.latency.clone(),
        external: Vec::new(),
        external_timeout: 120.0,
        prefix: args.prefix.clone(),
        run_dir: args.run_dir.clone(),
        in_process: false,
        quiet: args.quiet,
        raw_log: None,
        no_raw_log: true,
        range: args.range.clone(),
        no_restart: false,
        stage_arg: Vec::new(),
        status_every: 60.0,
    }
}

/// Runs `bwim reprocess`.
pub fn run(args: &Args) -> Result<()> {
    let mut a = run_args(args);
    if let (Some(id), Some(file)) = (args.event, &args.event_records) {
        let site = super::load_site(args.site.as_deref())?;
        let (from, to) = event_span(&site, id, file)?;
        eprintln!("bwim reprocess: event {id} of {}: samples {from}..{to}", file.display());
        a.range.from_sample = Some(from);
        a.range.to_sample = Some(to);
    }
    run::run(&a)
}

/// The stream samples to reprocess for event `id` of record file `file`.
fn event_span(site: &bwim_site::Site, id: u64, file: &std::path::Path) -> Result<(u64, u64)> {
    let records = bwim_stages::sinks::read_records(file)
        .with_context(|| format!("reading the records {}", file.display()))?;
    let Some(start) = records.iter().find(|r| r.event_id == id).map(|r| r.event_start_sample)
    else {
        let ids = records.iter().map(|r| r.event_id);
        let (lo, hi) = (ids.clone().min(), ids.max());
        match (lo, hi) {
            (Some(lo), Some(hi)) => {
                bail!("event {id} is not in {} (its events: {lo}..={hi})", file.display())
            }
            _ => bail!("event {id} is not in {}: it holds no record", file.display()),
        }
    };
    let d = &site.detection;
    let fs = site.sample_rate_hz;
    let samples = |s: f64| (s * fs).ceil() as u64;
    let lead = samples(d.baseline_guard_s + d.warmup_s + d.pre_trigger_s + 1.0);
    let tail = samples(d.max_event_s + d.post_trigger_s);
    Ok((start.saturating_sub(lead), start + tail))
}
