//! The multi-process pipeline end to end: `bwim run` spawning the real stage binaries over
//! iceoryx2, each test with its own prefix, under a watchdog, cleaning its files afterwards.
//!
//! - simulated traffic of N vehicles gives N records equal to the in-process library
//!   (`bwim::pipeline::Pipeline`) on the same samples (`bwim simulate --traffic N`, same seed);
//! - replaying the recording gives the records of the live simulated source;
//! - the replay's block size does not change the records;
//! - `--in-process` (the stage loops as threads) gives the same records, and its source thread
//!   outlives its readers;
//! - `--external weigh` with the alternative weigher (`bwim-alt-weigh`) attached: its records
//!   arrive;
//! - SIGTERM to `bwim run` (processes, and in-process) leaves no process and no iceoryx2 file.

mod pipeline_support;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};

use bwim_bus::leftovers;
use pipeline_support::{Ctx, VehicleRecord, assert_same_records, read_jsonl, watchdog};

/// Vehicles per test (few: the suite stays quick in the dev profile).
const N: usize = 3;
const SEED: u64 = 11;
/// Per-test watchdog.
const WATCHDOG_S: u64 = 180;

/// `bwim simulate --traffic n --seed s` into `ctx`'s directory: (site.toml, recording.bwim).
fn simulate(ctx: &Ctx, n: usize, seed: u64) -> (PathBuf, PathBuf) {
    let out = ctx.path("sim");
    let out_s = s(&out);
    ctx.bwim(&[
        "simulate",
        "--out",
        &out_s,
        "--traffic",
        &n.to_string(),
        "--seed",
        &seed.to_string(),
        "--no-csv",
    ]);
    (out.join("site.toml"), out.join("recording.bwim"))
}

/// The in-process library's records for a recording.
fn library_records(site: &Path, recording: &Path, block: usize) -> Vec<VehicleRecord> {
    let site = bwim_site::load(site).expect("site");
    let rec = bwim_recording::MappedRecording::open(recording).expect("recording");
    let mut p = bwim::pipeline::Pipeline::new(&site).expect("pipeline");
    let outcomes = p.run_all(rec.samples(), block).expect("run_all");
    outcomes.into_iter().flat_map(|o| o.records).collect()
}

/// `--lead-in` that makes the live simulated source stream what `bwim simulate --traffic`
/// writes (the simulator's default first entry).
fn lead_in() -> String {
    bwim_sim::traffic::TrafficConfig::default().start_s.to_string()
}

fn s(p: &Path) -> String {
    p.to_str().expect("utf-8 path").to_string()
}

#[test]
fn simulated_traffic_gives_n_records_equal_to_the_library() {
    watchdog("lib", WATCHDOG_S, |ctx| {
        let (site, rec) = simulate(ctx, N, SEED);
        let lib = library_records(&site, &rec, 1024);
        let out = ctx.path("live.jsonl");
        ctx.run(&[
            "--vehicles",
            &N.to_string(),
            "--seed",
            &SEED.to_string(),
            "--lead-in",
            &lead_in(),
            "--records",
            &s(&out),
        ]);
        let live = read_jsonl(&out);
        assert_same_records("processes vs library", &live, &lib, 1e-9);
        assert_eq!(live.len(), N, "{N} vehicles simulated");
    });
}

#[test]
fn replay_gives_the_records_of_live_acquire_at_any_block_size() {
    watchdog("rep", WATCHDOG_S, |ctx| {
        let (site, rec) = simulate(ctx, N, SEED);
        let live = ctx.path("live.jsonl");
        ctx.run(&[
            "--vehicles",
            &N.to_string(),
            "--seed",
            &SEED.to_string(),
            "--lead-in",
            &lead_in(),
            "--records",
            &s(&live),
        ]);
        let live = read_jsonl(&live);
        assert!(!live.is_empty());
        for block in ["1", "37", "4096"] {
            let out = ctx.path(&format!("replay-{block}.jsonl"));
            ctx.run(&[
                "--site",
                &s(&site),
                "--source",
                "replay",
                &s(&rec),
                "--block-frames",
                block,
                "--records",
                &s(&out),
            ]);
            assert_same_records(
                &format!("replay (blocks of {block}) vs live"),
                &read_jsonl(&out),
                &live,
                1e-12,
            );
        }
    });
}

#[test]
fn in_process_gives_the_records_of_the_processes() {
    watchdog("inp", WATCHDOG_S, |ctx| {
        let (site, rec) = simulate(ctx, N, SEED);
        let a = ctx.path("proc.jsonl");
        let b = ctx.path("threads.jsonl");
        let common = ["--site", &s(&site), "--source", "replay", &s(&rec)];
        ctx.run(&[&common[..], &["--records", &s(&a)]].concat());
        ctx.run(&[&common[..], &["--in-process", "--records", &s(&b)]].concat());
        let (a, b) = (read_jsonl(&a), read_jsonl(&b));
        assert!(!a.is_empty());
        assert_same_records("in-process vs processes", &b, &a, 1e-12);
    });
}

/// The in-process source keeps its publisher after its end of stream until its readers are
/// gone. The bench's in-process run has the filter alone reading raw (it does not watch raw):
/// when the source thread returned at once, its shared-memory segment went with it, the filter
/// lost the blocks it had not mapped yet, and the run failed as stalled (3 of 6 bench runs of
/// the old build). Three runs, each of which failed with about even odds.
#[test]
fn in_process_source_outlives_its_readers() {
    watchdog("inb", 3 * 90, |ctx| {
        let cache = s(&ctx.path("cache"));
        for i in 0..3 {
            let json = ctx.path(&format!("bench{i}.json"));
            ctx.bwim(&[
                "bench",
                "--vehicles",
                "3",
                "--mode",
                "in-process",
                "--block-frames",
                "4096",
                "--cache",
                &cache,
                "--json",
                &s(&json),
            ]);
            let text = std::fs::read_to_string(&json).expect("bench json");
            let v: serde_json::Value = serde_json::from_str(&text).expect("bench json");
            let vehicles = v["modes"]["in_process"]["vehicles"].as_u64();
            assert!(vehicles.is_some_and(|n| n >= 1), "run {i}: vehicles {vehicles:?}: {text}");
        }
    });
}

/// The `N vehicle(s) weighed` count of a run's summary.
fn weighed(stdout: &str) -> Option<u64> {
    stdout.lines().find_map(|l| l.strip_prefix("bwim run: ")?.split(' ').next()?.parse().ok())
}

/// The rows of a run's vehicle table: (event, vehicle, lane, km/h to 0.1, GVW kN); the lateral
/// position's column (`y m`, a number or `-`) is skipped.
fn vehicle_rows(stdout: &str) -> Vec<(u64, u32, u32, String, f64)> {
    stdout
        .lines()
        .filter_map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            if f.len() < 7 {
                return None;
            }
            Some((
                f[0].parse().ok()?,
                f[1].parse().ok()?,
                f[2].parse().ok()?,
                f[4].to_string(),
                f[6].parse().ok()?,
            ))
        })
        .collect()
}

/// `bwim run --external weigh` on the replay of `rec` with the Rust alternative weigher
/// (`alt_args` added to its command line) attached: (bwim run's output, the weigher's).
fn run_with_alt_weigher(
    ctx: &Ctx,
    site: &Path,
    rec: &Path,
    run_dir: &str,
    alt_args: &[&str],
) -> (Output, Output) {
    let mut run = ctx.command(env!("CARGO_BIN_EXE_bwim"));
    run.args(["run", "--prefix", &ctx.prefix, "--run-dir", &s(&ctx.path(run_dir))])
        .args(["--site", &s(site), "--source", "replay", &s(rec), "--external", "weigh"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let run = ctx.spawn(&mut run);
    let mut alt = ctx.command(env!("CARGO_BIN_EXE_bwim-alt-weigh"));
    alt.args(["--site", &s(site), "--prefix", &ctx.prefix]).args(alt_args);
    let alt = ctx.output(&mut alt);
    (run.wait_with_output().expect("bwim run"), alt)
}

#[test]
fn external_weigh_is_replaced_by_the_rust_alternative() {
    watchdog("ext", WATCHDOG_S, |ctx| {
        let (site, rec) = simulate(ctx, N, SEED);
        // Our own weigher on the same replay: the vehicles the alternative must also report.
        let ours = ctx.path("ours.jsonl");
        ctx.run(&["--site", &s(&site), "--source", "replay", &s(&rec), "--records", &s(&ours)]);
        let ours = read_jsonl(&ours);
        assert!(!ours.is_empty());

        let (run, alt) = run_with_alt_weigher(ctx, &site, &rec, "run2", &[]);
        let stdout = String::from_utf8_lossy(&run.stdout);
        let stderr = String::from_utf8_lossy(&run.stderr);
        let alt_err = String::from_utf8_lossy(&alt.stderr);
        assert!(run.status.success(), "bwim run failed:\n{stdout}\n{stderr}\nalt: {alt_err}");
        assert!(alt.status.success(), "alt weigh failed: {alt_err}");
        assert_eq!(String::from_utf8_lossy(&alt.stdout).trim(), "READY weigh");
        assert_eq!(weighed(&stdout), Some(ours.len() as u64), "{stdout}\n{stderr}\nalt: {alt_err}");
        // The same vehicles (identification is shared), weighed by the area method.
        let rows = vehicle_rows(&stdout);
        let expected: Vec<(u64, u32, u32, String)> = ours
            .iter()
            .map(|r| (r.event_id, r.vehicle_index, r.lane, format!("{:.1}", r.speed_mps * 3.6)))
            .collect();
        let got: Vec<(u64, u32, u32, String)> =
            rows.iter().map(|r| (r.0, r.1, r.2, r.3.clone())).collect();
        assert_eq!(got, expected, "{stdout}");
        assert!(rows.iter().all(|r| r.4.is_finite() && r.4 >= 0.0), "{rows:?}");
    });
}

#[test]
fn an_external_weigher_that_leaves_at_once_ends_the_run() {
    watchdog("extgone", WATCHDOG_S, |ctx| {
        let (site, rec) = simulate(ctx, N, SEED);
        // It exits right after its end of stream, its records perhaps unread (lost with its
        // shared memory).
        let (run, alt) = run_with_alt_weigher(ctx, &site, &rec, "run", &["--no-linger"]);
        assert!(alt.status.success(), "alt weigh failed: {}", String::from_utf8_lossy(&alt.stderr));
        let stdout = String::from_utf8_lossy(&run.stdout);
        let stderr = String::from_utf8_lossy(&run.stderr);
        // The run ends on the publisher's leaving (or its end marker, when it was read in
        // time), not on the supervisor's idle limit, which fails the run as stalled: as a
        // success when every identified vehicle's record was read before the weigher left,
        // else as a failure that says records were lost.
        assert!(!stderr.contains("stalled"), "{stderr}");
        let n = weighed(&stdout).expect("the vehicle count line");
        assert!(n <= N as u64 + 1, "{stdout}");
        assert!(
            run.status.success() || stderr.contains("short of identify's vehicles"),
            "bwim run failed:\n{stdout}\n{stderr}"
        );
    });
}

#[test]
fn an_external_weigher_that_crashes_mid_stream_fails_the_run() {
    watchdog("extcrash", WATCHDOG_S, |ctx| {
        let (site, rec) = simulate(ctx, 6, SEED);
        // It aborts after its first vehicle, short of identify's: the run must not end as if
        // that vehicle were all there is.
        let (run, alt) = run_with_alt_weigher(ctx, &site, &rec, "run", &["--abort-after", "1"]);
        let alt_err = String::from_utf8_lossy(&alt.stderr);
        assert!(!alt.status.success(), "the weigher was to abort: {alt_err}");
        let stdout = String::from_utf8_lossy(&run.stdout);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(!run.status.success(), "bwim run succeeded:\n{stdout}\n{stderr}");
        assert!(stderr.contains("short of identify's vehicles"), "{stderr}");
        assert!(!stderr.contains("stalled"), "{stderr}");
    });
}

/// Pids of live processes in process group `pgid`.
fn group_members(pgid: u32) -> Vec<u32> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").expect("/proc").flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else { continue };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else { continue };
        // Fields after the command name (which may hold spaces) start after the last ')'.
        let Some(rest) = stat.rsplit_once(')').map(|x| x.1) else { continue };
        let f: Vec<&str> = rest.split_whitespace().collect();
        // state ppid pgrp …; a zombie still counts as left behind until reaped.
        if f.get(2).and_then(|g| g.parse::<u32>().ok()) == Some(pgid) {
            out.push(pid);
        }
    }
    out
}

fn sigterm_leaves_nothing(ctx: &Ctx, extra: &[&str]) {
    let mut cmd = ctx.command(env!("CARGO_BIN_EXE_bwim"));
    cmd.args(["run", "--prefix", &ctx.prefix, "--run-dir", &s(&ctx.path("run")), "--quiet"])
        .args(["--speed", "1", "--duration", "600"])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let mut child = ctx.spawn(&mut cmd);
    let pid = child.id();
    // Wait for the pipeline to run (the line bwim run prints once every stage is READY).
    let stderr = child.stderr.take().expect("stderr");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut seen = Vec::new();
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if line.contains("pipeline running") {
                let _ = tx.send(Ok(()));
            }
            seen.push(line);
        }
        let _ = tx.send(Err(seen.join("\n")));
    });
    match rx.recv_timeout(Duration::from_secs(60)) {
        Ok(Ok(())) => {}
        other => panic!("the pipeline did not start: {other:?}"),
    }
    if extra.is_empty() {
        // (local::Service of --in-process lives in process memory: no files there.)
        assert!(!leftovers::find(&ctx.prefix).is_empty(), "a running pipeline has iceoryx2 files");
    }
    std::thread::sleep(Duration::from_millis(700)); // samples flowing
    // SAFETY: kill with our child's pid has no memory effects.
    unsafe {
        libc::kill(pid as i32, libc::SIGTERM);
    }
    let status = child.wait().expect("wait bwim run");
    assert!(status.success(), "bwim run after SIGTERM: {status}");
    // Every stage was reaped by bwim run before it exited; nothing else is left in the group.
    let t = Instant::now();
    while !group_members(pid).is_empty() && t.elapsed() < Duration::from_secs(5) {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert_eq!(group_members(pid), Vec::<u32>::new(), "processes left behind");
    assert_eq!(leftovers::find(&ctx.prefix), Vec::<PathBuf>::new(), "iceoryx2 files left behind");
}

#[test]
fn sigterm_to_bwim_run_leaves_no_process_and_no_shared_memory() {
    watchdog("sig", WATCHDOG_S, |ctx| sigterm_leaves_nothing(ctx, &[]));
}

#[test]
fn sigterm_to_an_in_process_run_leaves_no_shared_memory() {
    watchdog("sgi", WATCHDOG_S, |ctx| sigterm_leaves_nothing(ctx, &["--in-process"]));
}
