//! `bwim-acquire`: the acquisition process. Publishes a sample stream on **raw** (see
//! `bus/CONTRACT.md`) from one of two sources:
//!
//! - `sim` ([`sim_source`]): the simulator streaming random traffic on the site's bridge, in
//!   real time or faster (`--speed`), endless or `--vehicles N` then end of stream;
//! - `stream` ([`stream_source`]): raw interleaved little-endian `i16`/`i32`/`f32` samples from
//!   a file, FIFO or TCP connection, scaled per channel by the site file ([`decode`]).
//!
//! Usage: `bwim-acquire --site SITE.toml --prefix PREFIX [--log-level L] [--raw-log DIR |
//! --no-raw-log] sim|stream …`. Prints `READY acquire` once its publisher exists, exits 0 at the
//! end of the stream or on SIGINT/SIGTERM.
//!
//! Raw log: unless `--no-raw-log` or the site's `raw_log.enabled = false`, every block
//! published (data blocks, not the end-of-stream marker; delivered or not) is also appended to
//! the on-disk raw log ([`bwim_stages::raw_log`]) in `--raw-log DIR`, default the site's
//! `raw_log.dir` (relative to the site file). Opening or writing the log never stops
//! acquisition: failures are logged and counted.

pub mod decode;
pub mod sim_source;
pub mod stream_source;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Result;
use bwim_site::Site;
use bwim_stages::cli::{Common, exit_code, print_ready};
use bwim_stages::raw_log::RawLogTap;
use bwim_stages::source::SourceReport;
use bwim_stages::{log_error, log_info};

/// `bwim-acquire`.
#[derive(Debug, clap::Parser)]
#[command(name = "bwim-acquire", about = "bwim acquisition: publish a sample stream on raw")]
pub struct Args {
    #[command(flatten)]
    common: Common,
    /// Write the raw log here (default: the site's `raw_log.dir`, relative to the site file).
    #[arg(long, conflicts_with = "no_raw_log")]
    raw_log: Option<PathBuf>,
    /// Do not write the raw log (whatever the site's `raw_log.enabled` says).
    #[arg(long)]
    no_raw_log: bool,
    #[command(subcommand)]
    source: Source,
}

/// The sources.
#[derive(Debug, clap::Subcommand)]
pub enum Source {
    /// Simulated random traffic on the site's bridge.
    Sim(sim_source::SimArgs),
    /// Raw DAQ samples from a file, FIFO or TCP connection.
    Stream(stream_source::StreamArgs),
}

fn summary(r: &SourceReport) {
    log_info!(
        "{}: {} blocks, {} samples, {} undelivered, longest send {:.1} ms",
        if r.terminated {
            "terminated by a signal"
        } else if r.end_of_stream {
            "end of stream"
        } else {
            "stopped"
        },
        r.blocks,
        r.samples,
        r.undelivered,
        r.longest_send.as_secs_f64() * 1e3
    );
}

/// Where the raw log goes: `None` if off (`no_raw_log`, or disabled in the site and no
/// `dir` given), else `dir` or the site's `raw_log.dir` resolved against `site_file`.
pub fn raw_log_dir(
    site: &Site,
    site_file: &Path,
    dir: Option<&Path>,
    no_raw_log: bool,
) -> Option<PathBuf> {
    if no_raw_log {
        return None;
    }
    match dir {
        Some(d) => Some(d.to_path_buf()),
        None if site.raw_log.enabled => Some(site.raw_log.resolve_dir(site_file)),
        None => None,
    }
}

/// Opens the raw log in `dir` with the site's policies; a failure is logged, not returned
/// (acquisition goes on without the log).
pub fn open_raw_log(site: &Site, dir: Option<&Path>) -> Option<RawLogTap> {
    let dir = dir?;
    match RawLogTap::open(dir, &site.raw_log) {
        Ok(tap) => Some(tap),
        Err(e) => {
            log_error!("raw log {}: cannot open, acquiring without it: {e}", dir.display());
            None
        }
    }
}

/// Runs `bwim-acquire` with already parsed arguments.
pub fn run(args: &Args) -> Result<()> {
    let (site, bus) = args.common.init("bwim-acquire")?;
    let dir = raw_log_dir(&site, &args.common.site, args.raw_log.as_deref(), args.no_raw_log);
    let tap = open_raw_log(&site, dir.as_deref());
    // READY once the publisher exists: RawSource prints through this hook.
    let r = match &args.source {
        Source::Sim(a) => sim_source::run_sim(&bus, &site, a, tap, &mut || print_ready("acquire"))?,
        Source::Stream(a) => {
            stream_source::run_stream(&bus, &site, a, tap, &mut || print_ready("acquire"))?
        }
    };
    summary(&r);
    Ok(())
}

/// Entry point of the `bwim-acquire` binary.
pub fn main() -> ExitCode {
    let args: Args = clap::Parser::parse();
    exit_code("bwim-acquire", run(&args))
}
