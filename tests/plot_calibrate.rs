//! `bwim calibrate` and `bwim plot` end to end, through the built binary.
//!
//! Calibration: three noise-free crossings of the 5-axle truck in lane 1 on a smooth road at
//! different speeds must give back the FE model's theoretical lines (`il.toml` of `bwim
//! simulate`) for lane 1's weighing sum and each of its weighing channels; the error is
//! measured as the largest ordinate difference relative to the theoretical peak.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use bwim_site::{InfluenceLine, InfluenceLineFile};

/// A fresh directory under the system's temp dir, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> Self {
        let p =
            std::env::temp_dir().join(format!("bwim-plot-calibrate-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).expect("create temp dir");
        TempDir(p)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn bwim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bwim")).args(args).output().expect("run bwim")
}

/// Runs several bwim commands at once and checks that each succeeded.
fn ok_all(commands: &[Vec<String>]) {
    let children: Vec<_> = commands
        .iter()
        .map(|a| {
            let child = Command::new(env!("CARGO_BIN_EXE_bwim"))
                .args(a)
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .expect("spawn bwim");
            (a, child)
        })
        .collect();
    for (a, child) in children {
        let out = child.wait_with_output().expect("wait for bwim");
        check(a, out);
    }
}

fn check<A: std::fmt::Debug>(args: A, out: Output) -> Output {
    assert!(
        out.status.success(),
        "bwim {args:?} failed ({}):\n{}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn ok(args: &[&str]) -> Output {
    check(args, bwim(args))
}

fn p(path: &Path) -> &str {
    path.to_str().expect("utf-8 temp path")
}

fn simulate_args(dir: &Path, speed: &str, entry: &str) -> Vec<String> {
    [
        "simulate",
        "--out",
        p(dir),
        "--noise",
        "0",
        "--road",
        "smooth",
        "--truck",
        "5-axle",
        "--lane",
        "1",
        "--speed",
        speed,
        "--entry",
        entry,
        "--no-csv",
    ]
    .map(String::from)
    .to_vec()
}

fn lines(path: &Path) -> Vec<InfluenceLine> {
    let text = std::fs::read_to_string(path).expect("read influence-line file");
    InfluenceLineFile::from_toml_str(&text).expect("parse influence-line file").influence_lines
}

fn peak(il: &InfluenceLine) -> f64 {
    il.microstrain_per_kn.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// Largest and RMS |calibrated − theoretical| over the calibrated grid (µε/kN), the
/// theoretical line interpolated linearly.
fn errors(cal: &InfluenceLine, theory: &InfluenceLine) -> (f64, f64) {
    let eval = |il: &InfluenceLine, x: f64| {
        let u = (x - il.x0_m) / il.dx_m;
        let n = il.microstrain_per_kn.len();
        if u < 0.0 || u > (n - 1) as f64 {
            return 0.0;
        }
        let k = (u.floor() as usize).min(n - 2);
        let f = u - k as f64;
        (1.0 - f) * il.microstrain_per_kn[k] + f * il.microstrain_per_kn[k + 1]
    };
    let d: Vec<f64> = cal
        .microstrain_per_kn
        .iter()
        .enumerate()
        .map(|(k, v)| (v - eval(theory, cal.x0_m + k as f64 * cal.dx_m)).abs())
        .collect();
    let rms = (d.iter().map(|e| e * e).sum::<f64>() / d.len() as f64).sqrt();
    (d.iter().copied().fold(0.0, f64::max), rms)
}

#[test]
fn calibration_recovers_the_theoretical_lines_and_plot_draws_an_event() {
    let dir = TempDir::new("cal");
    let runs: Vec<PathBuf> = ["a", "b", "c"].iter().map(|n| dir.0.join(n)).collect();
    let sims: Vec<Vec<String>> = runs
        .iter()
        .zip([("12", "5"), ("20", "6"), ("27", "5.5")])
        .map(|(d, (speed, entry))| simulate_args(d, speed, entry))
        .collect();
    ok_all(&sims);
    let out = dir.0.join("cal.toml");
    let mut args: Vec<String> =
        vec!["calibrate".into(), "--site".into(), p(&runs[0].join("site.toml")).into()];
    for d in &runs {
        args.push(p(&d.join("recording.bwim")).into());
    }
    for d in &runs {
        args.push("--truth".into());
        args.push(p(&d.join("truth.json")).into());
    }
    args.extend(["--out".into(), p(&out).into()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let res = ok(&args);
    let summary = String::from_utf8_lossy(&res.stdout);
    assert!(summary.contains("lane 1 weighing sum"), "{summary}");
    assert!(summary.contains("no line written"), "lane 2 has no run: {summary}");
    assert!(summary.contains("only the weighing signals are calibrated"), "{summary}");

    let cal = lines(&out);
    let theory = lines(&runs[0].join("il.toml"));
    // Lane 1: the sum and its four weighing channels; nothing for lane 2.
    assert_eq!(cal.len(), 5, "{:?}", cal.iter().map(|l| (l.lane, &l.channel)).collect::<Vec<_>>());
    // Errors relative to the line's own peak for the weighing sum, and to the largest peak of
    // the lane's channel lines for a channel (lane 1's line on girder 4 is almost zero).
    let channel_peak =
        theory.iter().filter(|t| t.lane == 1 && t.channel.is_some()).map(peak).fold(0.0, f64::max);
    for c in &cal {
        assert_eq!(c.lane, 1);
        assert_eq!(c.source, "calibrated");
        let t = theory
            .iter()
            .find(|t| t.lane == c.lane && t.channel == c.channel)
            .expect("a theoretical line for each calibrated one");
        let scale = if c.channel.is_none() { peak(t) } else { channel_peak };
        let (max, rms) = errors(c, t);
        let (max, rms) = (100.0 * max / scale, 100.0 * rms / scale);
        eprintln!(
            "lane {} {:?}: error max {max:.2} %, rms {rms:.2} % of the peak",
            c.lane, c.channel
        );
        assert!(
            max < 6.0 && rms < 3.0,
            "lane {} {:?}: max {max:.2} %, rms {rms:.2} %",
            c.lane,
            c.channel
        );
        // The calibrated peak itself (midspan) within 4 %.
        let dp = (peak(c) - peak(t)).abs() / scale;
        assert!(dp < 0.04, "lane {} {:?}: peak off by {:.2} %", c.lane, c.channel, 100.0 * dp);
    }

    // bwim plot on the first run: PNG and SVG of event 0, a clear error for event 99.
    let site = runs[0].join("site.toml");
    let rec = runs[1].join("recording.bwim");
    let plots: Vec<Vec<String>> = ["png", "svg"]
        .iter()
        .map(|ext| {
            let img = dir.0.join(format!("event0.{ext}"));
            ["plot", "--site", p(&site), "--recording", p(&rec), "--event", "0", "--out", p(&img)]
                .map(String::from)
                .to_vec()
        })
        .collect();
    ok_all(&plots);
    for ext in ["png", "svg"] {
        let img = dir.0.join(format!("event0.{ext}"));
        let len = std::fs::metadata(&img).expect("image written").len();
        assert!(len > 10_000, "{ext}: only {len} bytes");
    }
    let png = std::fs::read(dir.0.join("event0.png")).expect("png");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let svg = std::fs::read_to_string(dir.0.join("event0.svg")).expect("svg");
    assert!(svg.contains("<svg") && svg.contains("Moses fit"), "svg content");

    let bad = bwim(&[
        "plot",
        "--site",
        p(&site),
        "--recording",
        p(&rec),
        "--event",
        "99",
        "--out",
        p(&dir.0.join("x.png")),
    ]);
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("event 99") && err.contains("has only 1 event"), "{err}");
    assert!(!dir.0.join("x.png").exists());
}

#[test]
fn plot_and_calibrate_refuse_mismatched_inputs() {
    let dir = TempDir::new("bad");
    let d = dir.0.join("a");
    ok_all(&[simulate_args(&d, "20", "6")]);
    let site = d.join("site.toml");
    // A CSV whose channels are not the site's.
    let csv = dir.0.join("wrong.csv");
    std::fs::write(&csv, "time_s,A,B\n0,1,2\n0.001953125,1,2\n").expect("write csv");
    let out = bwim(&[
        "plot",
        "--site",
        p(&site),
        "--recording",
        p(&csv),
        "--out",
        p(&dir.0.join("x.png")),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("does not match the site's channels") && err.contains("G2_x8"), "{err}");
    // An unreadable recording.
    let out = bwim(&[
        "plot",
        "--site",
        p(&site),
        "--recording",
        p(&dir.0.join("none.bwim")),
        "--out",
        p(&dir.0.join("x.png")),
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("none.bwim"));
    // Two truths for one run.
    let truth = d.join("truth.json");
    let out = bwim(&[
        "calibrate",
        "--site",
        p(&site),
        p(&d.join("recording.bwim")),
        "--truth",
        p(&truth),
        "--truth",
        p(&truth),
        "--out",
        p(&dir.0.join("il.toml")),
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("one per run"));
}
