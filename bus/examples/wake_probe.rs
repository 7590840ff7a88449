//! The floor of one hop on this machine: how long a raw block takes from its publisher's `send`
//! to a subscriber in another process that waits the way every bwim stage waits (a WaitSet on
//! the service's listener, [`bwim_bus::run_stage`]), for blocks sent at a given interval.
//!
//! The pipeline's hops (`bwim bench --live`) are this floor plus what each stage does between
//! its wake-up and its `in` stamp. A process that has slept for a block interval wakes more
//! slowly than one that slept for a millisecond (the CPU's idle states, and on a virtual machine
//! the hypervisor's); `--spin` shows the transport alone (the subscriber polls, one core busy).
//!
//! ```text
//! cargo run --release -p bwim-bus --example wake_probe -- [--intervals-ms 1,10,31,100]
//!     [--count 200] [--spin]
//! ```
//! Prints, per interval, the count, p50/p90/p99/max of send → receive in µs.

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use bwim_bus::iceoryx2::prelude::ipc;
use bwim_bus::{BusConfig, Flow, RawHeader, Stage, StageSettings, clock, on_sample, run_stage};
use hdrhistogram::Histogram;

const CHANNELS: u32 = 10;
const FRAMES: u32 = 16;

fn main() {
    use bwim_bus::iceoryx2::prelude::{LogLevel, set_log_level_from_env_or};
    set_log_level_from_env_or(LogLevel::Error);
    if let Err(e) = run() {
        eprintln!("wake_probe: error: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("--subscriber") {
        let prefix = args.get(1).ok_or("--subscriber needs the prefix")?;
        let spin = args.get(2).map(String::as_str) == Some("spin");
        return subscriber(prefix, spin);
    }
    let mut intervals_ms = vec![1.0, 10.0, 31.25, 100.0];
    let mut count = 200usize;
    let mut spin = false;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--intervals-ms" => {
                let v = it.next().ok_or("--intervals-ms needs a list, e.g. 1,10,31")?;
                intervals_ms = v
                    .split(',')
                    .map(|s| match s.trim().parse::<f64>() {
                        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
                        _ => Err(format!("--intervals-ms: {s:?} is not a non-negative number")),
                    })
                    .collect::<Result<_, _>>()?;
            }
            "--count" => {
                let v = it.next().ok_or("--count needs a number")?;
                count = v.parse().ok().filter(|c| *c > 0).ok_or("--count: a positive integer")?;
            }
            "--spin" => spin = true,
            "-h" | "--help" => {
                println!(
                    "usage: wake_probe [--intervals-ms 1,10,31.25,100] [--count 200] [--spin]"
                );
                return Ok(());
            }
            other => return Err(format!("unknown argument {other:?} (see --help)")),
        }
    }
    let prefix = format!("wp{}_", std::process::id());
    let result = publisher(&prefix, &intervals_ms, count, spin);
    // What iceoryx2 leaves of a prefix once every node is gone (its global management file).
    bwim_bus::leftovers::remove(&prefix);
    result
}

fn publisher(prefix: &str, intervals_ms: &[f64], count: usize, spin: bool) -> Result<(), String> {
    let bus = BusConfig::with_prefix(prefix);
    let node = bus.node::<ipc::Service>("wake-probe-pub").map_err(|e| e.to_string())?;
    let raw = bwim_bus::services::raw(&node, &bus).map_err(|e| e.to_string())?;
    let publisher = raw.publisher().map_err(|e| e.to_string())?;
    let exe = std::env::current_exe().map_err(|e| format!("own executable: {e}"))?;
    let mut child = Command::new(exe)
        .args(["--subscriber", prefix, if spin { "spin" } else { "wait" }])
        .stdout(Stdio::piped())
        .spawn()
        .map_err(|e| format!("starting the subscriber: {e}"))?;
    let out = child.stdout.take().ok_or("no subscriber stdout")?;
    let started = Instant::now();
    while raw.subscriber_count() == 0 {
        if started.elapsed() > Duration::from_secs(10) {
            let _ = child.kill();
            return Err("the subscriber did not connect within 10 s".into());
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    publisher.update_connections().map_err(|e| e.to_string())?;
    std::thread::sleep(Duration::from_millis(200));
    let values = vec![0.0f32; (CHANNELS * FRAMES) as usize];
    let mut seq = 0u64;
    for (tag, &ms) in intervals_ms.iter().enumerate() {
        for _ in 0..count {
            std::thread::sleep(Duration::from_secs_f64(ms / 1000.0));
            let mut h = RawHeader {
                stream_id: tag as u32,
                channels: CHANNELS,
                sequence: seq,
                samples: FRAMES,
                sample_rate_hz: 512.0,
                ..RawHeader::default()
            };
            seq += 1;
            h.trace.set_out(Stage::Acquire, clock::monotonic_ns());
            publisher.send_slice(&h, &values).map_err(|e| e.to_string())?;
        }
    }
    let eos = RawHeader { channels: CHANNELS, sequence: seq, ..RawHeader::default() };
    publisher.send_slice(&eos, &[]).map_err(|e| e.to_string())?;
    let mut lat = intervals_ms
        .iter()
        .map(|_| Histogram::<u64>::new(3).map_err(|e| format!("histogram: {e}")))
        .collect::<Result<Vec<_>, _>>()?;
    for line in BufReader::new(out).lines() {
        let line = line.map_err(|e| format!("reading the subscriber: {e}"))?;
        let mut f = line.split_whitespace();
        let (Some(tag), Some(ns)) = (f.next(), f.next()) else { continue };
        let (Ok(tag), Ok(ns)) = (tag.parse::<usize>(), ns.parse::<u64>()) else { continue };
        if let Some(h) = lat.get_mut(tag) {
            h.record(ns).map_err(|e| format!("recording {ns} ns: {e}"))?;
        }
    }
    let status = child.wait().map_err(|e| format!("waiting for the subscriber: {e}"))?;
    if !status.success() {
        return Err(format!("the subscriber failed: {status}"));
    }
    let mode = if spin { "subscriber polling (one core busy)" } else { "WaitSet (as the stages)" };
    let mut stdout = std::io::stdout().lock();
    let _ = writeln!(stdout, "send → receive, {mode}, {FRAMES}×{CHANNELS} f32 blocks (µs)");
    let _ = writeln!(
        stdout,
        "{:>12} {:>6} {:>8} {:>8} {:>8} {:>8}",
        "interval ms", "n", "p50", "p90", "p99", "max"
    );
    for (ms, h) in intervals_ms.iter().zip(&lat) {
        let us = |q: f64| {
            if h.is_empty() { f64::NAN } else { h.value_at_quantile(q) as f64 / 1000.0 }
        };
        let _ = writeln!(
            stdout,
            "{ms:>12.2} {:>6} {:>8.1} {:>8.1} {:>8.1} {:>8.1}",
            h.len(),
            us(0.5),
            us(0.9),
            us(0.99),
            us(1.0)
        );
    }
    Ok(())
}

fn subscriber(prefix: &str, spin: bool) -> Result<(), String> {
    let bus = BusConfig::with_prefix(prefix);
    let node = bus.node::<ipc::Service>("wake-probe-sub").map_err(|e| e.to_string())?;
    let raw = bwim_bus::services::raw(&node, &bus).map_err(|e| e.to_string())?;
    let input = raw.subscriber().map_err(|e| e.to_string())?;
    input.update_connections().map_err(|e| e.to_string())?;
    let mut lines = Vec::new();
    let mut on = |h: &RawHeader| {
        if h.is_end_of_stream() {
            return Flow::Stop;
        }
        let t = clock::monotonic_ns();
        lines.push(format!(
            "{} {}",
            h.stream_id,
            t.saturating_sub(h.trace.get(Stage::Acquire).out_ns)
        ));
        Flow::Continue
    };
    if spin {
        let started = Instant::now();
        loop {
            match input.receive().map_err(|e| e.to_string())? {
                Some(s) => {
                    if on(s.user_header()) == Flow::Stop {
                        break;
                    }
                }
                None if started.elapsed() > Duration::from_secs(3600) => break,
                None => std::hint::spin_loop(),
            }
        }
    } else {
        let mut inlet = on_sample(&input, |s| on(s.user_header()));
        run_stage(&mut [&mut inlet], &StageSettings::default()).map_err(|e| e.to_string())?;
    }
    let mut stdout = std::io::stdout().lock();
    for l in lines {
        let _ = writeln!(stdout, "{l}");
    }
    Ok(())
}
