//! `bwim reprocess`: the raw log a `bwim run` kept, run through the pipeline again, gives the
//! same records; a range outside the log is refused with the log's extent; a damaged record in
//! the log is skipped and reported, and the rest is still processed. Multi-process, under a
//! watchdog, with the test's own prefix and directory.

mod pipeline_support;

use std::path::{Path, PathBuf};

use pipeline_support::{Ctx, assert_same_records, read_jsonl, watchdog};

const WATCHDOG_S: u64 = 180;

fn s(p: &Path) -> String {
    p.to_str().expect("utf-8 path").to_string()
}

/// `bwim run` of 3 simulated vehicles: (records file, raw log directory).
fn live_run(ctx: &Ctx) -> (PathBuf, PathBuf) {
    let records = ctx.path("live.jsonl");
    let out = ctx.run(&["--vehicles", "3", "--seed", "5", "--records", &s(&records)]);
    let log = ctx.path("run").join("bwim-raw");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains(&format!("raw log: {}", log.display())), "{stdout}");
    assert!(log.is_dir(), "no raw log at {}", log.display());
    (records, log)
}

fn reprocess(ctx: &Ctx, log: &Path, records: &Path, extra: &[&str]) -> std::process::Output {
    let run_dir = s(&ctx.path("rerun"));
    let (log, rec) = (s(log), s(records));
    let mut args =
        vec!["reprocess", &log, "--prefix", &ctx.prefix, "--run-dir", &run_dir, "--quiet"];
    args.extend(["--records", &rec]);
    args.extend_from_slice(extra);
    ctx.bwim(&args)
}

#[test]
fn reprocessing_the_raw_log_gives_the_live_records() {
    watchdog("rp", WATCHDOG_S, |ctx| {
        let (live, log) = live_run(ctx);
        let again = ctx.path("again.jsonl");
        let out = reprocess(ctx, &log, &again, &[]);
        // The damage warning ("N damaged region(s) skipped (B bytes, …)") is not given.
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("damaged region(s) skipped ("), "{err}");
        let (a, b) = (read_jsonl(&live), read_jsonl(&again));
        assert_eq!(a.len(), 3, "three vehicles live");
        assert_same_records("reprocess", &a, &b, 0.0);
        // No raw log is written when reprocessing.
        assert!(!ctx.path("rerun").join("bwim-raw").exists());
        // A range past the end of the log is refused, naming what the log holds.
        let mut c = ctx.command(env!("CARGO_BIN_EXE_bwim"));
        c.args(["reprocess", &s(&log), "--prefix", &ctx.prefix, "--quiet"]);
        c.args(["--run-dir", &s(&ctx.path("rerun2")), "--from", "+100000"]);
        let out = ctx.output(&mut c);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "a range past the end must fail");
        assert!(err.contains("no block in the range"), "{err}");
    });
}

#[test]
fn a_damaged_record_is_skipped_and_the_rest_processed() {
    watchdog("rpd", WATCHDOG_S, |ctx| {
        let (live, log) = live_run(ctx);
        let seg = std::fs::read_dir(&log)
            .expect("log dir")
            .filter_map(|e| e.ok().map(|e| e.path()))
            .find(|p| p.extension().is_some_and(|x| x == "seg"))
            .expect("a segment");
        let mut bytes = std::fs::read(&seg).expect("segment");
        let mid = bytes.len() / 2;
        for b in &mut bytes[mid..mid + 8] {
            *b ^= 0x5a;
        }
        std::fs::write(&seg, bytes).expect("damage the segment");
        let again = ctx.path("again.jsonl");
        let out = reprocess(ctx, &log, &again, &[]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("damaged region(s) skipped ("), "{err}");
        let (a, b) = (read_jsonl(&live), read_jsonl(&again));
        assert!(!b.is_empty() && b.len() <= a.len() + 1, "{} live, {} again", a.len(), b.len());
    });
}

#[test]
fn one_event_is_reprocessed_by_its_id() {
    watchdog("rpe", WATCHDOG_S, |ctx| {
        let (live, log) = live_run(ctx);
        let a = read_jsonl(&live);
        let target = a.last().expect("a live record");
        let id = target.event_id.to_string();
        let again = ctx.path("event.jsonl");
        let out = reprocess(ctx, &log, &again, &["--event", &id, "--event-records", &s(&live)]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(&format!("event {id} of")), "{err}");
        let b = read_jsonl(&again);
        // Every vehicle of that event comes out again, at the same time with the same axles.
        for v in a.iter().filter(|r| r.event_id == target.event_id) {
            assert!(
                b.iter().any(|r| (r.entry_time_s - v.entry_time_s).abs() < 0.05
                    && r.axle_count == v.axle_count
                    && r.lane == v.lane),
                "vehicle at {:.2} s of event {id} not reprocessed: {b:?}",
                v.entry_time_s
            );
        }
        // An id the file does not hold is refused, naming the ones it does.
        let mut c = ctx.command(env!("CARGO_BIN_EXE_bwim"));
        c.args(["reprocess", &s(&log), "--prefix", &ctx.prefix, "--quiet"]);
        c.args(["--run-dir", &s(&ctx.path("rerun3")), "--event", "999"]);
        c.args(["--event-records", &s(&live)]);
        let out = ctx.output(&mut c);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "an unknown event must fail");
        assert!(err.contains("event 999 is not in"), "{err}");
    });
}
