//! `bwim bench`: throughput and latency of the pipeline on a fixed, seeded scenario.
//!
//! The scenario — `--vehicles` (default 1,000) of mixed random traffic (2-, 3- and 5-axle
//! trucks, the simulator's default traffic) on the built-in site (its ten channels at 512 Hz),
//! seed `--seed` — is simulated once with `bwim simulate` and cached as a native recording
//! plus truth under `--cache` (default `target/bwim-bench/`). It is then replayed as fast as
//! the pipeline takes it (`--speed 0`, backpressure, nothing dropped) through the
//! multi-process pipeline and through the in-process one (the stage loops as threads).
//!
//! Per mode: throughput (samples/s per channel, vehicles/s, × real time = seconds of signal
//! per second of wall time, from the source's start to the weigher's end), the latency table
//! (per-stage compute, per-hop transport, end to end: `supervise::latency`) and CPU seconds
//! per stage (from `wait4` of each child, or `getrusage(RUSAGE_THREAD)` of each thread).
//! With `--live S`, also S seconds of live simulated traffic at real time (the latency a
//! roadside PC sees, and the CPU an almost idle pipeline uses). `--json FILE` writes every
//! figure, with `x_realtime`, `vehicles`, `e2e_p50_us`, `e2e_p99_us`, `hop_p50_us`,
//! `hop_p99_us` for each mode. Figures are measurements, never asserted.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::Parser;
use serde_json::{Value, json};

use super::run::{self, Plan, Report, Source};
use crate::supervise::latency::Metric;
use crate::supervise::{self, Outcome};

/// Options of `bwim bench`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Vehicles in the scenario.
    #[arg(long, default_value_t = 1000)]
    pub vehicles: usize,
    /// Seed of the scenario (traffic, roads, noise).
    #[arg(long, default_value_t = 42)]
    pub seed: u64,
    /// Cache directory of the simulated scenario (default: target/bwim-bench).
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// Frames per raw block in the replays.
    #[arg(long, default_value_t = 2048)]
    pub block_frames: usize,
    /// Modes to run: processes, in-process, or both.
    #[arg(long, default_value = "both")]
    pub mode: String,
    /// Also run S seconds of live simulated traffic at real time (0 = skip).
    #[arg(long, default_value_t = 0.0)]
    pub live: f64,
    /// Write the figures as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// Wrapper to parse `bwim simulate`'s options from a list (keeps this file independent of
/// that struct's fields).
#[derive(Parser)]
struct SimulateCli {
    #[command(flatten)]
    args: super::simulate::Args,
}

/// The cached scenario.
struct Scenario {
    dir: PathBuf,
    recording: PathBuf,
    frames: u64,
    fs: f64,
    channels: usize,
    truth_vehicles: usize,
}

fn default_cache() -> PathBuf {
    let target =
        std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| "target".into(), PathBuf::from);
    target.join("bwim-bench")
}

fn scenario(args: &Args) -> Result<Scenario> {
    if args.vehicles == 0 {
        bail!("--vehicles must be at least 1");
    }
    let dir = args
        .cache
        .clone()
        .unwrap_or_else(default_cache)
        .join(format!("traffic-v1-n{}-seed{}", args.vehicles, args.seed));
    let done = dir.join("complete");
    if !done.exists() {
        eprintln!(
            "bwim bench: simulating {} vehicles (seed {}) once into {} …",
            args.vehicles,
            args.seed,
            dir.display()
        );
        let t = std::time::Instant::now();
        let cli = SimulateCli::try_parse_from([
            "simulate".into(),
            "--out".into(),
            dir.as_os_str().to_owned(),
            "--traffic".into(),
            args.vehicles.to_string().into(),
            "--seed".into(),
            args.seed.to_string().into(),
            "--no-csv".into(),
        ])
        .context("building the simulate options")?;
        super::simulate::run(&cli.args)?;
        std::fs::write(&done, b"ok\n").with_context(|| format!("writing {}", done.display()))?;
        eprintln!("bwim bench: simulated in {:.1} s", t.elapsed().as_secs_f64());
    }
    let recording = dir.join("recording.bwim");
    let rec = bwim_recording::MappedRecording::open(&recording)
        .with_context(|| format!("opening {}", recording.display()))?;
    let truth: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("truth.json")).context("reading the cached truth")?,
    )
    .context("parsing the cached truth")?;
    Ok(Scenario {
        recording,
        frames: rec.sample_count(),
        fs: rec.sample_rate_hz(),
        channels: rec.channels(),
        truth_vehicles: truth["vehicles"].as_array().map_or(0, Vec::len),
        dir,
    })
}

fn plan(sc: &Scenario, args: &Args, in_process: bool, tag: &str) -> Result<Plan> {
    let site_file = sc.dir.join("site.toml");
    let site = bwim_site::load(&site_file)
        .with_context(|| format!("reading site {}", site_file.display()))?;
    Ok(Plan {
        site_file,
        site,
        source: Source::Replay(sc.recording.clone()),
        speed: 0.0,
        block_frames: Some(args.block_frames),
        records: Vec::new(),
        external: Vec::new(),
        external_timeout: Duration::from_secs(10),
        duration: None,
        bus: run::bus_for(
            &Source::Replay(sc.recording.clone()),
            0.0,
            format!("bwb{}{tag}_", std::process::id()),
        ),
        in_process,
        keep_records: false,
        watch_raw: false,
        raw_log: None,
        bin_dir: run::bin_dir()?,
        // A benchmark measures a clean run: a crash fails it.
        restart: None,
        stage_args: Vec::new(),
        status_every: None,
    })
}

/// Figures of one mode.
fn figures(r: &Report, frames: u64, fs: f64) -> Value {
    let wall = r.wall.as_secs_f64();
    let t = run::Throughput { frames, signal_s: frames as f64 / fs, wall_s: wall };
    let l = &r.seen.latency;
    let q = |m, p| l.quantile_us(m, p);
    let cpu: serde_json::Map<String, Value> =
        r.cpu.iter().map(|(n, c)| (n.clone(), json!(c.total_s()))).collect();
    json!({
        "x_realtime": t.x_realtime(),
        "vehicles": r.seen.vehicles,
        "wall_s": wall,
        "samples_per_s": t.frames_per_s(),
        "vehicles_per_s": if wall > 0.0 { r.seen.vehicles as f64 / wall } else { 0.0 },
        "e2e_p50_us": q(Metric::EndToEnd, 0.5),
        "e2e_p99_us": q(Metric::EndToEnd, 0.99),
        "hop_p50_us": q(Metric::AllHops, 0.5),
        "hop_p99_us": q(Metric::AllHops, 0.99),
        "cpu_s": cpu,
        "outcome": format!("{:?}", r.outcome),
        "latency": l.to_json(),
    })
}

fn print_mode(name: &str, r: &Report, frames: u64, fs: f64, channels: usize) {
    let wall = r.wall.as_secs_f64();
    let t = run::Throughput { frames, signal_s: frames as f64 / fs, wall_s: wall };
    println!("\n== {name} ==");
    println!(
        "{} vehicles, {:.1} s of signal ({} samples × {channels} channels) in {:.2} s: \
         {:.3e} samples/s, {:.1} vehicles/s, {:.0}× real time",
        r.seen.vehicles,
        t.signal_s,
        frames,
        wall,
        t.frames_per_s(),
        if wall > 0.0 { r.seen.vehicles as f64 / wall } else { 0.0 },
        t.x_realtime()
    );
    print!("{}", r.seen.latency.table());
    let parts: Vec<String> = r.cpu.iter().map(|(n, c)| format!("{n} {:.2}", c.total_s())).collect();
    println!("CPU seconds: {}", parts.join(", "));
    if r.outcome != Outcome::Finished {
        println!("outcome: {:?}", r.outcome);
    }
}

/// Runs `bwim bench`.
pub fn run(args: &Args) -> Result<()> {
    supervise::signals::block().context("blocking signals")?;
    run::quiet_iceoryx();
    let modes: Vec<(&str, bool)> = match args.mode.as_str() {
        "both" => vec![("processes", false), ("in_process", true)],
        "processes" => vec![("processes", false)],
        "in-process" | "in_process" => vec![("in_process", true)],
        other => bail!("--mode {other:?}: expected processes, in-process or both"),
    };
    let sc = scenario(args)?;
    println!(
        "scenario: {} vehicles in the truth, {} samples × {} channels at {} Hz ({:.0} s), blocks of {} frames",
        sc.truth_vehicles,
        sc.frames,
        sc.channels,
        sc.fs,
        sc.frames as f64 / sc.fs,
        args.block_frames
    );
    let mut out = serde_json::Map::new();
    for (i, (name, in_process)) in modes.iter().enumerate() {
        let p = plan(&sc, args, *in_process, &format!("m{i}"))?;
        let r = run::execute(&p)?;
        print_mode(name, &r, sc.frames, sc.fs, sc.channels);
        out.insert((*name).to_string(), figures(&r, sc.frames, sc.fs));
        if let Outcome::Failed(why) = &r.outcome {
            bail!("{name}: the pipeline failed: {why}");
        }
        if let Outcome::Stopped(_) = r.outcome {
            break;
        }
    }
    let stopped = crate::supervise::signals::stop_received().is_some();
    if args.live > 0.0 && !stopped {
        let r = live(&sc, args)?;
        out.insert("live".into(), r);
    }
    if let Some(path) = &args.json {
        let doc = json!({
            "scenario": {
                "vehicles": args.vehicles,
                "truth_vehicles": sc.truth_vehicles,
                "seed": args.seed,
                "samples": sc.frames,
                "channels": sc.channels,
                "sample_rate_hz": sc.fs,
                "signal_s": sc.frames as f64 / sc.fs,
                "block_frames": args.block_frames,
                "recording": sc.recording,
            },
            "modes": Value::Object(out),
        });
        let text = serde_json::to_string_pretty(&doc).context("serialising")?;
        std::fs::write(path, text + "\n").with_context(|| format!("writing {}", path.display()))?;
        println!("\nfigures: {}", path.display());
    }
    Ok(())
}

/// `--live S`: S seconds of simulated traffic at real time through the processes.
fn live(sc: &Scenario, args: &Args) -> Result<Value> {
    let mut p = plan(sc, args, false, "lv")?;
    p.source = Source::Sim { vehicles: None, seed: args.seed, lead_in: None };
    p.speed = 1.0;
    p.block_frames = None;
    p.duration = Some(Duration::from_secs_f64(args.live));
    let r = run::execute(&p)?;
    let wall = r.wall.as_secs_f64();
    println!("\n== live: {:.0} s of simulated traffic at real time (processes) ==", wall);
    println!("{} vehicles", r.seen.vehicles);
    print!("{}", r.seen.latency.table());
    let parts: Vec<String> = r
        .cpu
        .iter()
        .map(|(n, c)| {
            format!("{n} {:.2} s ({:.2} %)", c.total_s(), 100.0 * c.total_s() / wall.max(1e-9))
        })
        .collect();
    println!("CPU: {}", parts.join(", "));
    let l = &r.seen.latency;
    let cpu: serde_json::Map<String, Value> = r
        .cpu
        .iter()
        .map(|(n, c)| {
            (
                n.clone(),
                json!({ "cpu_s": c.total_s(), "percent": 100.0 * c.total_s() / wall.max(1e-9) }),
            )
        })
        .collect();
    Ok(json!({
        "wall_s": wall,
        "vehicles": r.seen.vehicles,
        "e2e_p50_us": l.quantile_us(Metric::EndToEnd, 0.5),
        "e2e_p99_us": l.quantile_us(Metric::EndToEnd, 0.99),
        "hop_p50_us": l.quantile_us(Metric::AllHops, 0.5),
        "hop_p99_us": l.quantile_us(Metric::AllHops, 0.99),
        "cpu": cpu,
        "latency": l.to_json(),
    }))
}
