//! The Python alternative weigher (`examples/alt_weigh.py`, iceoryx2 0.10.0 from PyPI) in
//! place of `bwim-weigh`: `bwim run --external weigh` with it attached reports the vehicles
//! our own weigher reports, with the GVWs of the Rust alternative (`bwim-alt-weigh`, same
//! method) — a cross-language check of the wire types.
//!
//! Needs a Python with the `iceoryx2` package: set `BWIM_PYTHON` to its interpreter (e.g. a
//! venv's `bin/python`); without it the test passes without running (the Rust suite has no
//! Python dependency).

mod pipeline_support;

use std::path::Path;
use std::process::Stdio;

use pipeline_support::{Ctx, watchdog};

fn s(p: &Path) -> String {
    p.to_str().expect("utf-8 path").to_string()
}

/// `bwim run --external weigh` with `weigher` attached; returns the run's stdout.
fn run_with(
    ctx: &Ctx,
    tag: &str,
    site: &Path,
    rec: &Path,
    weigher: &mut std::process::Command,
) -> String {
    let mut run = ctx.command(env!("CARGO_BIN_EXE_bwim"));
    run.args(["run", "--prefix", &format!("{}{tag}", ctx.prefix), "--run-dir", &s(&ctx.path(tag))])
        .args(["--site", &s(site), "--source", "replay", &s(rec), "--external", "weigh"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let run = ctx.spawn(&mut run);
    weigher.args(["--site", &s(site), "--prefix", &format!("{}{tag}", ctx.prefix)]);
    let w = ctx.output(weigher);
    let out = run.wait_with_output().expect("bwim run");
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(out.status.success(), "bwim run: {stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(w.status.success(), "weigher: {}", String::from_utf8_lossy(&w.stderr));
    bwim_bus::leftovers::remove(&format!("{}{tag}", ctx.prefix));
    stdout
}

/// The vehicle table rows of a run's stdout.
fn rows(stdout: &str) -> Vec<String> {
    stdout
        .lines()
        .filter(|l| l.split_whitespace().next().is_some_and(|w| w.parse::<u64>().is_ok()))
        .map(str::to_string)
        .collect()
}

#[test]
fn python_alternative_weigher_matches_the_rust_one() {
    let Some(python) = std::env::var_os("BWIM_PYTHON") else {
        eprintln!("BWIM_PYTHON not set: skipping the Python weigher test");
        return;
    };
    watchdog("py", 180, move |ctx| {
        let out = ctx.path("sim");
        ctx.bwim(&["simulate", "--out", &s(&out), "--traffic", "2", "--seed", "5", "--no-csv"]);
        let (site, rec) = (out.join("site.toml"), out.join("recording.bwim"));
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/alt_weigh.py");
        let mut py = ctx.command(python.to_str().expect("utf-8"));
        py.arg(&script);
        let py_out = run_with(ctx, "p", &site, &rec, &mut py);
        let mut rs = ctx.command(env!("CARGO_BIN_EXE_bwim-alt-weigh"));
        let rs_out = run_with(ctx, "r", &site, &rec, &mut rs);
        assert!(!rows(&rs_out).is_empty(), "{rs_out}");
        assert_eq!(rows(&py_out), rows(&rs_out), "python:\n{py_out}\nrust:\n{rs_out}");
    });
}
