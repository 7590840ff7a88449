//! `bwim simulate` end to end: the files it writes, their agreement, and determinism.

use std::path::{Path, PathBuf};
use std::process::Command;

use bwim_recording::{CsvOptions, MappedRecording, read_csv_file};

/// A fresh directory under the system's temp dir, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> Self {
        let p = std::env::temp_dir().join(format!("bwim-test-{tag}-{}", std::process::id()));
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

fn simulate(out: &Path, extra: &[&str]) {
    let status = Command::new(env!("CARGO_BIN_EXE_bwim"))
        .arg("simulate")
        .arg("--out")
        .arg(out)
        .args(extra)
        .status()
        .expect("run bwim simulate");
    assert!(status.success(), "bwim simulate {extra:?} failed");
}

#[test]
fn simulate_writes_consistent_site_recordings_and_truth() {
    let dir = TempDir::new("sim-files");
    let out = dir.0.join("a");
    simulate(&out, &["--truck", "3-axle", "--speed", "15", "--road", "average", "--seed", "7"]);

    let site = bwim_site::load(&out.join("site.toml")).expect("site.toml loads with il.toml");
    assert_eq!(site.channels.len(), 10);
    assert_eq!(site.sample_rate_hz, 512.0);
    // Per lane at its centre: the weighing sum and one line per channel any lane weighs with
    // or identifies from (the four midspan gauges and both chains' other three gauges); and
    // the same ten channels at each of its lateral stations.
    let centre = |l: &&bwim_site::InfluenceLine| l.lateral_y_m.is_none();
    assert_eq!(site.weigh.influence_lines.iter().filter(centre).count(), 2 * (1 + 10));
    let settings = bwim_sim::InfluenceLineSettings::default();
    for lane in &site.lanes {
        let stations = settings.lateral_stations(lane.centre_y_m, site.bridge.width_m);
        assert!(stations.len() >= 20, "lane {}: {stations:?}", lane.id);
        for y in &stations {
            let at: Vec<_> = site
                .weigh
                .influence_lines
                .iter()
                .filter(|l| l.lane == lane.id && l.lateral_y_m == Some(*y))
                .collect();
            assert_eq!(at.len(), 10, "lane {} station {y}", lane.id);
            assert!(at.iter().all(|l| l.channel.is_some()), "a station's lines are channels'");
        }
    }
    for lane in &site.lanes {
        assert!(
            site.weigh.influence_lines.iter().any(|l| l.lane == lane.id && l.channel.is_none())
        );
        for ch in lane.weigh_channels.iter().chain(&lane.vssb_channels) {
            assert!(
                site.weigh
                    .influence_lines
                    .iter()
                    .any(|l| l.lane == lane.id && l.channel.as_deref() == Some(ch.as_str())),
                "lane {}: no line for {ch}",
                lane.id
            );
        }
    }

    let rec = MappedRecording::open(out.join("recording.bwim")).expect("native recording");
    assert_eq!(rec.channels(), 10);
    assert_eq!(rec.names(), site.channels.iter().map(|c| c.name.clone()).collect::<Vec<_>>());
    let csv = read_csv_file(out.join("recording.csv"), &CsvOptions::default()).expect("csv");
    assert_eq!(csv.sample_count() as u64, rec.sample_count());
    assert!((csv.header.sample_rate_hz - 512.0).abs() < 1e-6);
    // The CSV holds the same samples (printed with enough digits to round-trip f32).
    for (a, b) in csv.samples.iter().zip(rec.samples()) {
        assert!((a - b).abs() <= 1e-6 * b.abs().max(1.0), "{a} vs {b}");
    }

    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("truth.json")).expect("truth.json"))
            .expect("truth is JSON");
    let v = &truth["vehicles"][0];
    assert_eq!(v["truck"], "3-axle");
    assert_eq!(v["speed_mps"], 15.0);
    let gvw = v["gvw_kn"].as_f64().expect("gvw");
    assert!((gvw - 320.1).abs() / 320.1 < 1e-3, "GVW {gvw}");
    assert_eq!(truth["seed"], 7);

    // The strain at midspan of girder 2 peaks while the truck is on the bridge, and positive
    // (tension under sagging).
    let g2 = site.channel_index("G2_x10").expect("G2_x10");
    let fs = rec.sample_rate_hz();
    let entry = v["entry_time_s"].as_f64().expect("entry");
    let (mut peak, mut t_peak) = (f32::MIN, 0.0);
    for (i, frame) in rec.samples().chunks_exact(rec.channels()).enumerate() {
        if frame[g2] > peak {
            peak = frame[g2];
            t_peak = i as f64 / fs;
        }
    }
    let on_bridge = entry..entry + (20.0 + 8.54) / 15.0;
    assert!(on_bridge.contains(&t_peak), "peak at {t_peak} s, on bridge {on_bridge:?}");
    assert!(peak > 20.0, "peak {peak} µε");
}

#[test]
fn simulate_is_deterministic_for_a_seed() {
    let dir = TempDir::new("sim-seed");
    let args = ["--truck", "2-axle", "--no-csv", "--road", "good"];
    let (a, b, c) = (dir.0.join("a"), dir.0.join("b"), dir.0.join("c"));
    simulate(&a, &[&args[..], &["--seed", "3"]].concat());
    simulate(&b, &[&args[..], &["--seed", "3"]].concat());
    simulate(&c, &[&args[..], &["--seed", "4"]].concat());
    let read = |d: &Path, f: &str| std::fs::read(d.join(f)).expect("read output");
    for f in ["recording.bwim", "truth.json", "site.toml", "il.toml"] {
        assert_eq!(read(&a, f), read(&b, f), "{f} differs for the same seed");
    }
    assert_ne!(read(&a, "recording.bwim"), read(&c, "recording.bwim"), "seeds 3 and 4 agree");
}

#[test]
fn simulate_rejects_bad_options_with_a_message() {
    let dir = TempDir::new("sim-bad");
    for (args, needle) in [
        (vec!["--truck", "7-axle"], "7-axle"),
        (vec!["--road", "bumpy"], "bumpy"),
        (vec!["--lane", "9"], "lane 9"),
        (vec!["--fs", "0"], "--fs"),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_bwim"))
            .arg("simulate")
            .arg("--out")
            .arg(dir.0.join("x"))
            .args(&args)
            .output()
            .expect("run bwim");
        assert!(!out.status.success(), "{args:?} should fail");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: stderr does not name {needle:?}: {err}");
    }
}
