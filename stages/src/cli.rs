//! The command lines of the stage processes (`bwim-filter`, `bwim-identify`, `bwim-weigh`)
//! and what every bwim process shares: `--site`, `--prefix`, `--log-level`, the `READY` line.
//!
//! Protocol (see `/work/notes/pipeline.md`): a stage prints exactly one line `READY <stage>` on
//! stdout once its ports exist and are connected, logs on stderr, and exits 0 after the end of
//! stream or on SIGINT/SIGTERM; 1 on an error (printed on stderr).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use bwim_bus::iceoryx2::prelude::{LogLevel, ipc};
use bwim_bus::{BusConfig, StageExit, StageSettings};
use bwim_site::Site;

use crate::filter_stage::{Resume, run_filter};
use crate::identify_stage::{IdentifyResume, run_identify};
use crate::log::{self, Level};
use crate::weigh_stage::{DEFAULT_MAX_PENDING, WeighOptions, run_weigh};

/// Options every bwim process takes.
#[derive(Debug, Clone, clap::Args)]
pub struct Common {
    /// The site file (TOML; its influence-line file is read too).
    #[arg(long)]
    pub site: PathBuf,
    /// iceoryx2 prefix: only processes with the same prefix see each other.
    #[arg(long, default_value = "bwim_")]
    pub prefix: String,
    /// error, warn, info or debug.
    #[arg(long, default_value = "info")]
    pub log_level: Level,
    /// Longest one send waits for a full subscriber before the sample counts as undelivered
    /// (ms). Default: the bus's (raw 500, event 50, axles and vehicle 1000), so a live
    /// source never waits long on a slow stage; `bwim run` gives replays a long one, since a
    /// file can wait.
    #[arg(long)]
    pub send_timeout_ms: Option<u64>,
    /// Warn when the stage's main input (raw for the filter, event for identify and weigh)
    /// stays silent this long (s); 0 = never.
    #[arg(long, default_value_t = 60.0)]
    pub silence_warn_s: f64,
    /// Sleep this long after each input of the stage (a raw block for the filter, an event
    /// for identify and weigh), ms: an artificially slow stage, to test and measure
    /// back-pressure. Default 0.
    #[arg(long, default_value_t = 0)]
    pub delay_ms: u64,
}

impl Common {
    /// Sets up logging for `program` and reads the site.
    pub fn init(&self, program: &str) -> Result<(Site, BusConfig)> {
        crate::heap::one_arena();
        log::set_program(program);
        log::set_level(self.log_level);
        // iceoryx2's own log: errors only unless asked for (its default warns about the
        // missing config file, which bwim does not use).
        let iox = if self.log_level >= Level::Debug { LogLevel::Info } else { LogLevel::Error };
        bwim_bus::iceoryx2::prelude::set_log_level_from_env_or(iox);
        let site = load_site(&self.site)?;
        let mut bus = BusConfig::with_prefix(self.prefix.clone());
        if let Some(ms) = self.send_timeout_ms {
            bus = bus.with_send_timeout(std::time::Duration::from_millis(ms));
        }
        Ok((site, bus))
    }

    /// The stage loop's settings for these options.
    pub fn stage_settings(&self) -> Result<StageSettings> {
        let s = self.silence_warn_s;
        if !(s.is_finite() && s >= 0.0) {
            anyhow::bail!("--silence-warn-s must be ≥ 0 (0 = never), got {s}");
        }
        let silence_warn = (s > 0.0).then(|| std::time::Duration::from_secs_f64(s));
        Ok(StageSettings {
            silence_warn,
            work_delay: std::time::Duration::from_millis(self.delay_ms),
            ..StageSettings::default()
        })
    }
}

/// Reads and validates a site file.
pub fn load_site(path: &Path) -> Result<Site> {
    bwim_site::load(path).with_context(|| format!("reading site {}", path.display()))
}

/// Prints `READY <stage>` on stdout and flushes it.
pub fn print_ready(stage: &str) {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "READY {stage}");
    let _ = out.flush();
}

/// Turns a result into the exit code, printing the error.
pub fn exit_code(program: &str, r: Result<()>) -> ExitCode {
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{program}: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn exit_text(exit: Option<StageExit>) -> &'static str {
    match exit {
        Some(StageExit::Terminated) => "terminated by a signal",
        Some(StageExit::Stopped) => "stopped",
        None => "ended",
    }
}

/// `bwim-filter`.
#[derive(Debug, clap::Parser)]
#[command(name = "bwim-filter", about = "bwim filter stage: raw → event")]
pub struct FilterArgs {
    #[command(flatten)]
    common: Common,
    /// Take over from a crashed filter stage: number the events from this id (one past the
    /// last event it published). `bwim run` passes it when it restarts the stage.
    #[arg(long, requires = "resume_after_sample")]
    first_event_id: Option<u64>,
    /// With --first-event-id: the stream sample the crashed stage had searched up to; a span
    /// between it and the first block this stage gets is reported as a GAP event.
    #[arg(long, requires = "first_event_id")]
    resume_after_sample: Option<u64>,
    /// With --first-event-id: the raw stream already ended (one past this sample) before
    /// this stage started; report the span after --resume-after-sample as a gap, send the
    /// end of stream and exit.
    #[arg(long, requires = "first_event_id")]
    input_ended_at: Option<u64>,
    /// With --first-event-id: the raw log the source writes; the samples after
    /// --resume-after-sample that the live stream no longer has are read from it.
    #[arg(long, requires = "first_event_id")]
    raw_log: Option<PathBuf>,
    /// With --raw-log and --input-ended-at: the stream id and epoch (`STREAM:EPOCH`) of the
    /// raw stream, which no live block tells this stage.
    #[arg(long, requires = "raw_log", value_parser = parse_stream_epoch)]
    raw_stream_epoch: Option<(u32, u32)>,
}

fn parse_stream_epoch(s: &str) -> std::result::Result<(u32, u32), String> {
    let (a, b) = s.split_once(':').ok_or_else(|| format!("{s:?}: expected STREAM:EPOCH"))?;
    let n = |v: &str| v.parse::<u32>().map_err(|e| format!("{s:?}: {v:?}: {e}"));
    Ok((n(a)?, n(b)?))
}

/// `bwim-identify`.
#[derive(Debug, clap::Parser)]
#[command(name = "bwim-identify", about = "bwim identify stage: event → axles")]
pub struct IdentifyArgs {
    #[command(flatten)]
    common: Common,
    /// The event stream already ended before this stage started (a restart after the end):
    /// send the end of stream on axles and exit.
    #[arg(long)]
    input_ended: bool,
    /// Take over from a crashed identify stage: skip the events up to this id (identified
    /// before the crash; the event service's history sends them again).
    #[arg(long)]
    skip_through_event: Option<u64>,
}

/// `bwim-weigh`.
#[derive(Debug, clap::Parser)]
#[command(name = "bwim-weigh", about = "bwim weigh stage: event + axles → vehicle, sinks")]
pub struct WeighArgs {
    #[command(flatten)]
    common: Common,
    /// A record file (.jsonl, .csv or .sqlite); repeat for several.
    #[arg(long = "records")]
    records: Vec<PathBuf>,
    /// Write the latency histograms (JSON) here at the end.
    #[arg(long)]
    latency: Option<PathBuf>,
    /// After the end of stream, wait at most this long (s) for readers of vehicle to leave.
    #[arg(long, default_value_t = 2.0)]
    linger_s: f64,
    /// Take over from a crashed weigh stage: ignore the events up to this id (they were
    /// accounted for before the crash; the event service's history sends the last ones
    /// again). `bwim run` passes it when it restarts the stage.
    #[arg(long)]
    skip_through_event: Option<u64>,
    /// The event stream already ended before this stage started (a restart): do not wait
    /// for its end of stream.
    #[arg(long)]
    event_ended: bool,
    /// The axles stream already ended before this stage started (a restart).
    #[arg(long)]
    axles_ended: bool,
    /// Give up an event whose axles have not come after this many newer events (a GAP record,
    /// reason NOT_IDENTIFIED). Default 128: identify holds at most its 32-event buffer, and
    /// a restarted one gets at most the 32 events of history, so axles still to come are
    /// within about 64 newer events.
    #[arg(long, default_value_t = DEFAULT_MAX_PENDING)]
    max_pending: usize,
}

/// Entry point of `bwim-filter`.
pub fn filter_main() -> ExitCode {
    let args: FilterArgs = clap::Parser::parse();
    exit_code(
        "bwim-filter",
        (|| {
            let (site, bus) = args.common.init("bwim-filter")?;
            let resume = match (args.first_event_id, args.resume_after_sample) {
                (Some(first_event_id), Some(after_sample)) => Some(Resume {
                    first_event_id,
                    after_sample,
                    input_ended_at: args.input_ended_at,
                    raw_log: args.raw_log.clone(),
                    raw_stream_epoch: args.raw_stream_epoch,
                }),
                _ => None,
            };
            let r = run_filter::<ipc::Service>(
                &bus,
                &site,
                resume,
                &args.common.stage_settings()?,
                &mut || print_ready("filter"),
            )?;
            log::emit(
                Level::Info,
                format_args!(
                    "{}: {} blocks, {} events, {} gap events, {} sequence gaps, {} rejected blocks, {} undelivered",
                    exit_text(r.exit),
                    r.blocks,
                    r.events,
                    r.gaps,
                    r.sequence_gaps,
                    r.rejected_blocks,
                    r.undelivered
                ),
            );
            Ok(())
        })(),
    )
}

/// Entry point of `bwim-identify`.
pub fn identify_main() -> ExitCode {
    let args: IdentifyArgs = clap::Parser::parse();
    exit_code(
        "bwim-identify",
        (|| {
            let (site, bus) = args.common.init("bwim-identify")?;
            let r = run_identify::<ipc::Service>(
                &bus,
                &site,
                IdentifyResume {
                    skip_through_event: args.skip_through_event,
                    input_ended: args.input_ended,
                },
                &args.common.stage_settings()?,
                &mut || print_ready("identify"),
            )?;
            log::emit(
                Level::Info,
                format_args!(
                    "{}: {} events, {} vehicles, {} without vehicle, {} failures",
                    exit_text(r.exit),
                    r.events,
                    r.vehicles,
                    r.no_vehicle,
                    r.failures
                ),
            );
            Ok(())
        })(),
    )
}

/// Entry point of `bwim-weigh`.
pub fn weigh_main() -> ExitCode {
    let args: WeighArgs = clap::Parser::parse();
    exit_code(
        "bwim-weigh",
        (|| {
            let (site, bus) = args.common.init("bwim-weigh")?;
            let options = WeighOptions {
                records: args.records.clone(),
                latency: args.latency.clone(),
                linger: std::time::Duration::from_secs_f64(args.linger_s.max(0.0)),
                skip_through_event: args.skip_through_event,
                inputs_ended: (args.event_ended, args.axles_ended),
                max_pending: args.max_pending,
                ..WeighOptions::default()
            };
            let r = run_weigh::<ipc::Service>(
                &bus,
                &site,
                &options,
                &args.common.stage_settings()?,
                &mut || print_ready("weigh"),
            )?;
            log::emit(
                Level::Info,
                format_args!(
                    "{}: {} vehicles from {} events, {} gap records",
                    exit_text(r.exit),
                    r.vehicles,
                    r.events,
                    r.gaps
                ),
            );
            if r.sink_failures > 0 {
                anyhow::bail!("{} record writes failed", r.sink_failures);
            }
            Ok(())
        })(),
    )
}
