//! A test-sized soak: minutes of simulated traffic through the multi-process pipeline flat
//! out, a random stage SIGKILLed every few seconds. Every vehicle that went in is a record, lies
//! in a reported gap, or is one the same traffic misses without kills too; the run ends with
//! no shared-memory file left. Runs under a watchdog with its own iceoryx2 prefixes.
#![allow(clippy::unwrap_used)]

mod pipeline_support;

use pipeline_support::{Ctx, watchdog};
use serde_json::Value;

const WATCHDOG_S: u64 = 420;

fn soak(ctx: &Ctx, tag: &str, kill_every: &str) -> Value {
    let json = ctx.path(&format!("{tag}.json"));
    let prefix = format!("{}{tag}_", ctx.prefix);
    let run_dir = ctx.path(tag);
    ctx.bwim(&[
        "soak",
        "--hours",
        "0.25",
        "--seed",
        "2",
        "--kill-every",
        kill_every,
        "--warm-up",
        "1",
        "--prefix",
        &prefix,
        "--run-dir",
        run_dir.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap()
}

fn n(v: &Value, key: &str) -> u64 {
    v[key].as_u64().unwrap_or_else(|| panic!("{key} missing in {v:#}"))
}

#[test]
fn a_soak_with_random_kills_accounts_for_every_vehicle() {
    watchdog("sok", WATCHDOG_S, |ctx| {
        let clean = soak(ctx, "clean", "0");
        let killed = soak(ctx, "killed", "3");
        for v in [&clean, &killed] {
            assert_eq!(v["outcome"], "Finished", "{v:#}");
            assert_eq!(n(v, "shm_files_left"), 0, "{v:#}");
        }
        assert_eq!(n(&clean, "vehicles_in"), n(&killed, "vehicles_in"), "the same traffic");
        assert!(n(&clean, "vehicles_in") >= 100, "{clean:#}");
        // Without kills nearly every vehicle is a record (the identification's own misses).
        assert!(n(&clean, "matched") * 10 >= n(&clean, "vehicles_in") * 9, "{clean:#}");
        assert_eq!(n(&clean, "gaps"), 0, "a clean run reports no gap: {clean:#}");
        let kills: u64 =
            killed["kills"].as_object().unwrap().values().map(|k| k.as_u64().unwrap()).sum();
        assert!(kills >= 1, "no stage was killed: {killed:#}");
        let restarts: u64 =
            killed["restarts"].as_object().unwrap().values().map(|k| k.as_u64().unwrap()).sum();
        // (A kill during the final shutdown is not restarted.)
        assert!(restarts >= 1 && restarts <= kills, "{restarts} restarts: {killed:#}");
        // What the kills cost is reported as gaps, never lost silently: outside the gaps the
        // killed run misses no vehicle the clean run finds.
        assert!(
            n(&killed, "missed") <= n(&clean, "missed"),
            "killed run misses {} vehicles outside gaps, the clean run {}:\n{killed:#}",
            n(&killed, "missed"),
            n(&clean, "missed")
        );
    });
}

#[test]
fn a_soak_refuses_a_records_file_that_exists() {
    watchdog("sokr", 60, |ctx| {
        let file = ctx.path("old.jsonl");
        std::fs::write(&file, "{}\n").unwrap();
        let mut c = ctx.command(env!("CARGO_BIN_EXE_bwim"));
        c.args(["soak", "--hours", "0.01", "--kill-every", "0", "--records"]).arg(&file);
        let out = ctx.output(&mut c);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{stderr}");
        assert!(stderr.contains("the file exists") && stderr.contains("old.jsonl"), "{stderr}");
        assert_eq!(std::fs::read_to_string(&file).unwrap(), "{}\n", "the old file untouched");
    });
}
