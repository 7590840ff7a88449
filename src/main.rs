//! `bwim`: the one command users meet.
//!
//! `main` only parses the command line and turns errors into an exit code; each subcommand
//! lives in its own module under `cmd/`.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cmd;
mod supervise;

/// Nothing-on-road bridge weigh-in-motion: VSSB axle identification and Moses weighing.
#[derive(Debug, Parser)]
#[command(name = "bwim", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Simulate trucks crossing a bridge; write site.toml, the recording and the ground truth.
    Simulate(cmd::simulate::Args),
    /// Measure speed, axle and weight accuracy over the paper's test matrix.
    Eval(cmd::eval::Args),
    /// Draw one event: raw and filtered strains, VSSB isolated strains, axles, Moses fit.
    Plot(cmd::plot::Args),
    /// Calibrate influence lines from runs of a known truck (matrix method).
    Calibrate(cmd::calibrate::Args),
    /// Run the whole pipeline (source, filter, identify, weigh) as supervised processes.
    Run(cmd::run::Args),
    /// Run the pipeline again over the raw log acquisition kept (`bwim run --source rawlog`).
    Reprocess(cmd::reprocess::Args),
    /// Throughput and latency of the pipeline on a fixed, cached traffic scenario.
    Bench(cmd::bench::Args),
    /// Hours of simulated traffic with random stage kills; the books at the end.
    Soak(cmd::soak::Args),
}

// mimalloc: no lock between threads, flat memory over a day (bwim_stages::heap says why).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Simulate(args) => cmd::simulate::run(&args),
        Command::Eval(args) => cmd::eval::run_cmd(&args),
        Command::Plot(args) => cmd::plot::run(&args),
        Command::Calibrate(args) => cmd::calibrate::run(&args),
        Command::Run(args) => cmd::run::run(&args),
        Command::Reprocess(args) => cmd::reprocess::run(&args),
        Command::Bench(args) => cmd::bench::run(&args),
        Command::Soak(args) => cmd::soak::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bwim: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
