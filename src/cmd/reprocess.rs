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

use std::path::PathBuf;

use anyhow::Result;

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
    }
}

/// Runs `bwim reprocess`.
pub fn run(args: &Args) -> Result<()> {
    run::run(&run_args(args))
}
