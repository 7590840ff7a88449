//! Back-pressure: an identify stage slower than the input (slowed on purpose,
//! `--stage-arg identify=--delay-ms=500`) never holds acquisition back. The control is the
//! same traffic flat out (`--speed 0`: the simulator then waits for the slowest stage). The live source (the
//! simulator paced at 100× real time) keeps its pace; the events identify cannot take while
//! its buffer is full are dropped for it at once, counted by the filter, and every one of
//! them comes out as a gap record (`not identified`) in the record file, in `bwim run`'s
//! status lines and in its summary, as soon as identify sees the event ids jump; every other
//! event gives the records it gives without the delay.

mod pipeline_support;

use std::collections::BTreeSet;

use pipeline_support::{VehicleRecord, read_jsonl, watchdog};

/// `N` in the first line of `stderr` containing `tag` that has `N <word>` in it.
fn count_before(stderr: &str, tag: &str, word: &str) -> Option<u64> {
    let line = stderr.lines().find(|l| l.contains(tag) && l.contains(word))?;
    let at = line.find(word)?;
    line[..at].split_whitespace().last()?.trim_matches(',').parse().ok()
}

fn event_ids(records: &[VehicleRecord], gaps: bool) -> BTreeSet<u64> {
    records.iter().filter(|r| r.is_gap() == gaps).map(|r| r.event_id).collect()
}

#[test]
fn a_slow_identify_never_holds_acquisition_back_and_its_dropped_events_are_gaps() {
    watchdog("bp", 420, |ctx| {
        // The control: the same traffic flat out (a source that can wait: nothing dropped).
        let common = ["--vehicles", "150", "--no-raw-log"];
        let clean_file = ctx.path("clean.jsonl");
        let mut args = common.to_vec();
        args.extend(["--speed", "0", "--records", clean_file.to_str().expect("utf-8 path")]);
        ctx.run(&args);
        let clean = read_jsonl(&clean_file);
        assert!(clean.iter().all(|r| !r.is_gap()), "no gap when the source waits");

        let slow_file = ctx.path("slow.jsonl");
        let mut args = common.to_vec();
        args.extend(["--speed", "100", "--records", slow_file.to_str().expect("utf-8 path")]);
        args.extend(["--stage-arg", "identify=--delay-ms=500", "--status-every", "1"]);
        let out = ctx.run(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        let stdout = String::from_utf8_lossy(&out.stdout);

        // Acquisition was never held back: every block delivered, no send waited.
        let acquire = stderr
            .lines()
            .find(|l| l.starts_with("bwim-acquire") && l.contains("end of stream"))
            .expect("acquire's summary");
        assert!(acquire.contains(" 0 undelivered"), "{acquire}");
        let longest: f64 = acquire
            .rsplit("longest send ")
            .next()
            .and_then(|s| s.trim_end_matches(" ms").parse().ok())
            .expect("longest send");
        assert!(longest < 100.0, "acquire waited {longest} ms on a send (raw timeout 500 ms)");

        // The overload happened and was counted where it happened.
        let dropped = count_before(&stderr, "bwim-filter", "undelivered").expect("filter's count");
        assert!(dropped > 0, "identify was not overloaded: no event was dropped\n{stderr}");

        // Every dropped event is a gap record, and said so at the end of the run.
        let slow = read_jsonl(&slow_file);
        let gaps: Vec<&VehicleRecord> = slow.iter().filter(|r| r.is_gap()).collect();
        assert_eq!(gaps.len() as u64, dropped, "one gap record per dropped event");
        for g in &gaps {
            assert!(g.flags.iter().any(|f| f.starts_with("gap: not identified")), "{:?}", g.flags);
        }
        assert!(
            stderr
                .lines()
                .any(|l| l.starts_with("bwim run: status:") && l.contains("not identified")),
            "the running status shows the gaps as they come\n{stderr}"
        );
        // Reported when identify saw the ids jump, not given up later by the weigher.
        let never = count_before(&stderr, "bwim-identify", "never received").expect("identify's");
        assert_eq!(never, dropped, "identify names every event shed for it\n{stderr}");
        for late in ["events without axles", "its axles never came"] {
            assert!(!stderr.contains(late), "a gap waited for the weigher to give up\n{stderr}");
        }
        let summary = format!("gaps: {dropped} gap record(s)");
        assert!(stdout.contains(&summary), "{summary:?} in\n{stdout}");
        assert!(stdout.contains(&format!("not identified {dropped}")), "{stdout}");

        // Nothing lost silently: every event weighed without the delay is weighed or a gap.
        let weighed = event_ids(&slow, false);
        let gapped = event_ids(&slow, true);
        assert!(weighed.is_disjoint(&gapped));
        for id in event_ids(&clean, false) {
            assert!(weighed.contains(&id) || gapped.contains(&id), "event {id} lost silently");
        }
        for r in slow.iter().filter(|r| !r.is_gap()) {
            let same = clean
                .iter()
                .find(|c| c.event_id == r.event_id && c.vehicle_index == r.vehicle_index);
            let c = same.unwrap_or_else(|| {
                panic!("event {} vehicle {} is new", r.event_id, r.vehicle_index)
            });
            assert_eq!((c.axle_count, c.lane), (r.axle_count, r.lane), "event {}", r.event_id);
            assert!(
                (c.gvw_kn - r.gvw_kn).abs() < 1e-6 * c.gvw_kn.abs().max(1.0),
                "event {}",
                r.event_id
            );
        }
    });
}
