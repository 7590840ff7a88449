//! Crashed stages are restarted by `bwim run` and lose no vehicle silently: the records of a
//! run whose filter, identify and weigh stages were SIGKILLed mid-run are those of a clean run,
//! or the missing vehicles lie inside reported gap records; and a whole tree killed with
//! SIGKILL starts again on the same prefix without manual clean-up. Every test runs under a
//! watchdog and with its own iceoryx2 prefix.
#![allow(clippy::unwrap_used)]

mod pipeline_support;

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use bwim_bus::leftovers;
use pipeline_support::{Ctx, VehicleRecord, assert_same_records, read_jsonl, watchdog};

const WATCHDOG_S: u64 = 420;

/// Pids of the live processes whose command line holds `stage`'s executable and `prefix`.
fn stage_pids(stage: &str, prefix: &str) -> Vec<i32> {
    let exe = format!("bwim-{stage}");
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<i32>() else { continue };
        let Ok(cmd) = std::fs::read(format!("/proc/{pid}/cmdline")) else { continue };
        let args: Vec<String> =
            cmd.split(|b| *b == 0).map(|a| String::from_utf8_lossy(a).into_owned()).collect();
        let is_stage = args.first().is_some_and(|a| a.ends_with(&exe));
        if is_stage && args.iter().any(|a| a == prefix) {
            out.push(pid);
        }
    }
    out
}

fn sigkill(stage: &str, prefix: &str) {
    let pids = stage_pids(stage, prefix);
    assert!(!pids.is_empty(), "no {stage} process of prefix {prefix} to kill");
    for pid in pids {
        // SAFETY: kill has no memory effects; the pid is a stage of this test's run.
        unsafe {
            libc::kill(pid, libc::SIGKILL);
        }
    }
}

/// Lines of a JSON-lines file so far (0 if it does not exist yet).
fn lines(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.lines().count())
}

/// Waits until `ok()` or panics after `secs`, naming `what`.
fn wait_until(what: &str, secs: u64, mut ok: impl FnMut() -> bool) {
    let t = Instant::now();
    while !ok() {
        assert!(t.elapsed() < Duration::from_secs(secs), "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn start_run(ctx: &Ctx, records: &Path, args: &[&str]) -> Child {
    let mut cmd = ctx.command(env!("CARGO_BIN_EXE_bwim"));
    cmd.args(["run", "--prefix", &ctx.prefix, "--quiet", "--no-raw-log"])
        .args(["--run-dir", ctx.path("run").to_str().unwrap()])
        .args(["--records", records.to_str().unwrap()])
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    ctx.spawn(&mut cmd)
}

fn finish(child: Child) -> String {
    finish_followed(child, None)
}

/// [`finish`] for a run whose stderr [`follow_stderr`] took.
fn finish_followed(child: Child, log: Option<std::thread::JoinHandle<String>>) -> String {
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let mut stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    if let Some(log) = log {
        stderr.push_str(&log.join().unwrap_or_default());
    }
    eprintln!("--- bwim run\n{stdout}\n{stderr}");
    assert!(out.status.success(), "bwim run failed ({}):\n{stdout}\n{stderr}", out.status);
    stdout
}

/// Reads `child`'s stderr as it comes: the receiver hears once per line starting with
/// `prefix`; the handle gives the whole text once the stream closes.
fn follow_stderr(
    child: &mut Child,
    prefix: &'static str,
) -> (std::sync::mpsc::Receiver<()>, std::thread::JoinHandle<String>) {
    let (tx, rx) = std::sync::mpsc::channel::<()>();
    let stderr = child.stderr.take().expect("piped stderr");
    let log = std::thread::spawn(move || {
        let mut all = String::new();
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if line.starts_with(prefix) {
                let _ = tx.send(());
            }
            all.push_str(&line);
            all.push('\n');
        }
        all
    });
    (rx, log)
}

fn vehicles(records: &[VehicleRecord]) -> Vec<VehicleRecord> {
    records.iter().filter(|r| !r.is_gap()).cloned().collect()
}

fn sorted(mut r: Vec<VehicleRecord>) -> Vec<VehicleRecord> {
    r.sort_by_key(|r| (r.event_id, r.vehicle_index));
    r
}

#[test]
fn sigkilled_stages_are_restarted_and_give_the_records_of_a_clean_run() {
    watchdog("rsk", WATCHDOG_S, |ctx| {
        let args = ["--vehicles", "30", "--seed", "1"];
        let clean = ctx.path("clean.jsonl");
        finish(start_run(ctx, &clean, &args));
        let clean = read_jsonl(&clean);
        assert!(clean.len() >= 10, "{} records", clean.len());

        // The same traffic (flat out: the source ends in a second, identification is the
        // bottleneck): identify is killed once the first records are out, weigh once its
        // successor has delivered more, the filter (lingering after its end of stream) once
        // the new weigher has and the filter has said its end of stream (the source pauses
        // while a stage restarts, so the filter may still be reading then; killed there, with
        // no raw log, its queued samples are a gap, which the next test is about).
        let killed = ctx.path("killed.jsonl");
        let mut child = start_run(ctx, &killed, &args);
        let (ended, log) = follow_stderr(&mut child, "bwim-filter: info: end of stream");
        wait_until("the first record", 120, || lines(&killed) >= 1);
        sigkill("identify", &ctx.prefix);
        let n = lines(&killed);
        wait_until("a record after the identify restart", 120, || lines(&killed) > n);
        sigkill("weigh", &ctx.prefix);
        let n = lines(&killed);
        wait_until("a record after the weigh restart", 120, || lines(&killed) > n);
        ended.recv_timeout(Duration::from_secs(120)).expect("the filter's end of stream");
        sigkill("filter", &ctx.prefix);
        let stdout = finish_followed(child, Some(log));
        assert!(stdout.contains("stages restarted after a crash:"), "{stdout}");
        for stage in ["identify 1", "weigh 1", "filter 1"] {
            assert!(stdout.contains(stage), "{stage} restart not reported:\n{stdout}");
        }
        let got = read_jsonl(&killed);
        let gaps: Vec<&VehicleRecord> = got.iter().filter(|r| r.is_gap()).collect();
        // The event service's history hands the restarted stages what their predecessors had
        // queued; each skips what was done before the crash: nothing lost, nothing doubled.
        assert!(gaps.is_empty(), "gap records: {gaps:?}");
        assert_same_records(
            "killed vs clean",
            &sorted(vehicles(&got)),
            &sorted(clean.clone()),
            1e-9,
        );
        assert!(leftovers::find(&ctx.prefix).is_empty(), "{:?}", leftovers::find(&ctx.prefix));
    });
}

#[test]
fn a_filter_killed_mid_stream_reports_the_span_it_missed_as_a_gap() {
    watchdog("rsf", WATCHDOG_S, |ctx| {
        // Paced at 20× real time (about 8 s): while the filter is down, live samples pass.
        let args = ["--vehicles", "16", "--seed", "6", "--speed", "20"];
        let clean = ctx.path("clean.jsonl");
        finish(start_run(ctx, &clean, &args));
        let clean = read_jsonl(&clean);

        let killed = ctx.path("killed.jsonl");
        let child = start_run(ctx, &killed, &args);
        wait_until("the first record", 120, || lines(&killed) >= 2);
        sigkill("filter", &ctx.prefix);
        let stdout = finish(child);
        assert!(stdout.contains("filter 1"), "{stdout}");
        let got = read_jsonl(&killed);
        let gaps: Vec<(f64, f64)> = got
            .iter()
            .filter(|r| r.is_gap())
            .map(|r| (r.entry_time_s, r.gap_end_s.unwrap()))
            .collect();
        assert!(!gaps.is_empty(), "no gap reported for the filter's downtime");
        for g in &got {
            if g.is_gap() {
                assert!(g.flags.iter().any(|f| f.contains("filter stage was down")), "{g:?}");
            }
        }
        // Every vehicle of the clean run is a record of this one (same entry time, axle groups
        // and lane) or overlaps a reported gap (its event window: the vehicle's entry ± 6 s).
        // Groups, not axles: after the restart the events' windows are not the clean run's,
        // and how many axles of a tandem or tridem the sub-axle fit reads can change with the
        // window; the groups it reads them in do not.
        let found = vehicles(&got);
        for v in &clean {
            let matched = found.iter().any(|r| {
                (r.entry_time_s - v.entry_time_s).abs() < 0.25
                    && r.groups().len() == v.groups().len()
                    && r.lane == v.lane
            });
            let in_gap =
                gaps.iter().any(|(a, b)| v.entry_time_s > a - 6.0 && v.entry_time_s < b + 6.0);
            let near: Vec<(f64, u32, usize, usize)> = found
                .iter()
                .filter(|r| (r.entry_time_s - v.entry_time_s).abs() < 2.0)
                .map(|r| (r.entry_time_s, r.lane, r.axle_count, r.groups().len()))
                .collect();
            assert!(
                matched || in_gap,
                "vehicle at {:.2} s (event {}, lane {}, {} axles in {} groups) neither recorded \
                 nor in a gap {gaps:?}; records within 2 s (entry, lane, axles, groups): {near:?}",
                v.entry_time_s,
                v.event_id,
                v.lane,
                v.axle_count,
                v.groups().len()
            );
        }
    });
}

#[test]
fn a_tree_killed_with_sigkill_starts_again_on_the_same_prefix() {
    watchdog("rst", WATCHDOG_S, |ctx| {
        let records = ctx.path("first.jsonl");
        let mut child = start_run(ctx, &records, &["--speed", "1", "--duration", "600"]);
        wait_until("the stages", 60, || {
            ["acquire", "filter", "identify", "weigh"]
                .iter()
                .all(|s| !stage_pids(s, &ctx.prefix).is_empty())
        });
        std::thread::sleep(Duration::from_millis(500));
        let pgid = child.id() as i32;
        // SAFETY: kill(-pgid) has no memory effects; the group is this test's bwim run.
        unsafe {
            libc::kill(-pgid, libc::SIGKILL);
        }
        let _ = child.wait();
        wait_until("the stages to die", 30, || {
            ["acquire", "filter", "identify", "weigh"]
                .iter()
                .all(|s| stage_pids(s, &ctx.prefix).is_empty())
        });
        assert!(!leftovers::find(&ctx.prefix).is_empty(), "a killed tree leaves iceoryx2 files");
        // No manual clean-up: the next run removes the dead nodes' resources and runs.
        let again = ctx.path("again.jsonl");
        let stdout = finish(start_run(ctx, &again, &["--vehicles", "3"]));
        assert!(stdout.contains("vehicle(s) weighed"), "{stdout}");
        let got = read_jsonl(&again);
        assert!(!got.is_empty() && got.iter().all(|r| !r.is_gap()), "{got:?}");
        assert!(leftovers::find(&ctx.prefix).is_empty(), "{:?}", leftovers::find(&ctx.prefix));
    });
}

#[test]
fn a_stage_whose_upstream_is_silent_says_so() {
    use std::io::{BufRead, BufReader};
    watchdog("rss", WATCHDOG_S, |ctx| {
        let out = ctx.path("sim");
        ctx.bwim(&["simulate", "--out", out.to_str().unwrap(), "--traffic", "1", "--no-csv"]);
        let site = out.join("site.toml");
        // A filter with no source: its raw input stays silent.
        let mut cmd = ctx.command(env!("CARGO_BIN_EXE_bwim-filter"));
        cmd.args(["--site", site.to_str().unwrap(), "--prefix", &ctx.prefix])
            .args(["--silence-warn-s", "0.3"])
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        let mut child = ctx.spawn(&mut cmd);
        let stderr = child.stderr.take().unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        // Read to the end (a closed pipe would fail the stage's next log line).
        let reader = std::thread::spawn(move || {
            let mut seen = Vec::new();
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                if line.contains("upstream stage is silent or gone") {
                    let _ = tx.send(());
                }
                seen.push(line);
            }
            seen
        });
        let warned = rx.recv_timeout(Duration::from_secs(60)).is_ok();
        // SAFETY: kill has no memory effects; the pid is this test's child.
        unsafe {
            libc::kill(child.id() as i32, libc::SIGTERM);
        }
        let status = child.wait().unwrap();
        let seen = reader.join().unwrap();
        assert!(warned, "no silence warning: {seen:?}");
        assert!(seen.iter().any(|l| l.contains("no raw samples for 0 s")), "{seen:?}");
        assert!(status.success(), "{status}");
    });
}
