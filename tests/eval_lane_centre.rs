//! `bwim eval` end to end on the cases where the identification must be near exact: each of the
//! paper's trucks at 10 m/s in the centre of lane 1 on a smooth road, no noise (the FE model's
//! influence lines then describe the deck exactly and the dynamics are small).
//!
//! Bounds: speed and spacings within 0.5 %, GVW within 1 %, every axle position found, no
//! phantom, lane 1, no `lane_uncertain` flag, the class of the true axles (the 2- and 3-axle
//! trucks; the 5-axle truck's tridem is one unresolved position, so it is not classed right).
//! The same trucks at the centre of the roadway straddle both lanes: each record is flagged
//! `lane_uncertain`, and read within the same speed and spacing bounds (with the lines of its
//! lateral position; with the lane centres' −0.5 … −1.1 %). Measured with the command below (release): speed ≤ 0.07 %, spacings
//! ≤ 0.06 %, GVW ≤ 0.3 %; with the triangle responses of Eq. 11 alone (a site file with
//! `use_channel_influence_lines = false`, `--site`) the same cases read 0.7–1.7 % fast, so the
//! bounds fail if the influence-line path is lost.

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

/// Longest the evaluation may take before the test fails (debug build, 2 cores).
const WATCHDOG: Duration = Duration::from_secs(600);

struct TempDir(PathBuf);

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Whether a vehicle of the eval JSON has a flag starting with `prefix`.
fn flagged(v: &Value, prefix: &str) -> bool {
    v["flags"]
        .as_array()
        .is_some_and(|f| f.iter().any(|f| f.as_str().is_some_and(|f| f.starts_with(prefix))))
}

/// Runs `cmd` to its end under the watchdog (killed and failed past it), returning its output
/// (what `cmd` pipes).
fn bounded(cmd: &mut Command, what: &str) -> Output {
    let mut child = cmd.spawn().unwrap_or_else(|e| panic!("run {what}: {e}"));
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap_or_else(|e| panic!("wait for {what}: {e}")).is_some() {
            break;
        }
        if start.elapsed() > WATCHDOG {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what} did not finish within {WATCHDOG:?}");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    child.wait_with_output().unwrap_or_else(|e| panic!("output of {what}: {e}"))
}

/// Runs `bwim eval ARGS --json F` under the watchdog and returns F's JSON.
fn eval_json(tag: &str, args: &[&str]) -> Value {
    eval_outputs(tag, args, false).0
}

/// Runs `bwim eval ARGS --json F` (and, with `records`, `--records R`) under the watchdog and
/// returns F's JSON and R's lines.
fn eval_outputs(tag: &str, args: &[&str], records: bool) -> (Value, Vec<Value>) {
    let dir =
        TempDir(std::env::temp_dir().join(format!("bwim-test-eval-{tag}-{}", std::process::id())));
    std::fs::create_dir_all(&dir.0).expect("create temp dir");
    let (json, lines) = (dir.0.join("eval.json"), dir.0.join("records.jsonl"));
    let mut eval = Command::new(env!("CARGO_BIN_EXE_bwim"));
    eval.arg("eval").args(args).arg("--json").arg(&json).stdout(Stdio::null());
    if records {
        eval.arg("--records").arg(&lines);
    }
    let status = bounded(&mut eval, "bwim eval").status;
    assert!(status.success(), "bwim eval failed: {status}");
    let report = serde_json::from_str(&std::fs::read_to_string(&json).expect("read eval.json"))
        .expect("eval.json is JSON");
    let records = if records {
        std::fs::read_to_string(&lines)
            .expect("read records")
            .lines()
            .map(|l| serde_json::from_str(l).expect("a record line is JSON"))
            .collect()
    } else {
        Vec::new()
    };
    (report, records)
}

/// The arguments of single trucks `trucks` at `speed` m/s on `road` at `loadings`, no noise,
/// `seeds` seeds, nothing else of the matrix.
fn single_trucks<'a>(
    trucks: &'a str,
    speed: &'a str,
    road: &'a str,
    loadings: &'a str,
    seeds: &'a str,
) -> [&'a str; 15] {
    single_trucks_at(trucks, speed, road, loadings, seeds, "0")
}

/// [`single_trucks`] at the noise levels `noise` (%, comma-separated). A level's noise draw
/// depends on its index in the list: to read a case of the full matrix, give all of 0,5,10.
fn single_trucks_at<'a>(
    trucks: &'a str,
    speed: &'a str,
    road: &'a str,
    loadings: &'a str,
    seeds: &'a str,
    noise: &'a str,
) -> [&'a str; 15] {
    [
        "--trucks",
        trucks,
        "--speeds",
        speed,
        "--roads",
        road,
        "--loadings",
        loadings,
        "--noise",
        noise,
        "--no-two-trucks",
        "--no-accel",
        "--no-following",
        "--seeds",
        seeds,
    ]
}

#[test]
fn lane_centre_trucks_on_a_smooth_road_read_near_exactly() {
    let report = eval_json(
        "lane-centre",
        &single_trucks("2-axle,3-axle,5-axle", "10", "smooth", "lane1-centre,roadway-centre", "1"),
    );
    let cases = report["case_results"].as_array().expect("case_results");
    assert_eq!(cases.len(), 6, "one case per truck and loading");
    for case in cases {
        let truck = &case["scenario"]["truck"];
        // Where it drives, from every girder's strains: within 0.1 m (measured ≤ 0.001 m).
        let v = &case["vehicles"][0];
        let (y, y_true) = (v["lateral_y_m"].as_f64(), v["lateral_true_m"].as_f64());
        let (y, y_true) = (y.expect("a lateral position"), y_true.expect("its truth"));
        assert!((y - y_true).abs() <= 0.1, "{truck}: lateral {y:.3} m, true {y_true:.3} m");
        if case["scenario"]["loading"] == "roadway-centre" {
            assert_eq!(v["straddles"], true, "{truck}: at the roadway centre");
            assert!(
                flagged(v, "lane_uncertain"),
                "{truck}: straddling, not flagged: {}",
                v["flags"]
            );
            // Read with the lines of where it drives (`identify.lateral_stations`): with the
            // lane centres' lines these read −0.5 … −1.1 % in speed.
            let speed = v["speed_err_pct"].as_f64().expect("speed error");
            assert!(speed.abs() <= 0.5, "{truck} at the roadway centre: speed {speed:+.3} %");
            for e in v["spacing_err_pct"].as_array().expect("spacing errors") {
                let e = e.as_f64().expect("spacing error");
                assert!(e.abs() <= 0.5, "{truck} at the roadway centre: spacing {e:+.3} %");
            }
            continue;
        }
        assert_eq!(case["phantoms"], 0, "{truck}: phantom records");
        let vehicles = case["vehicles"].as_array().expect("vehicles");
        assert_eq!(vehicles.len(), 1, "{truck}: one true vehicle");
        let v = &vehicles[0];
        assert_eq!(v["found"], true, "{truck}: not found");
        assert_eq!(v["lane_identified"], 1, "{truck}: lane");
        assert_eq!(v["axle_count"], v["axle_count_true"], "{truck}: axle positions");
        let speed = v["speed_err_pct"].as_f64().expect("speed error");
        assert!(speed.abs() <= 0.5, "{truck}: speed error {speed:+.3} %");
        let spacings = v["spacing_err_pct"].as_array().expect("spacing errors");
        assert!(!spacings.is_empty(), "{truck}: no spacing scored");
        for e in spacings {
            let e = e.as_f64().expect("spacing error");
            assert!(e.abs() <= 0.5, "{truck}: spacing error {e:+.3} %");
        }
        let gvw = v["gvw_err_pct"].as_f64().expect("GVW error");
        assert!(gvw.abs() <= 1.0, "{truck}: GVW error {gvw:+.3} %");
        assert!(!flagged(v, "lane_uncertain"), "{truck}: in its lane, flagged: {}", v["flags"]);
        if truck != "FiveAxle" {
            assert_ne!(v["class_true"], 0, "{truck}: the true axles have a class");
            assert_eq!(v["class_code"], v["class_true"], "{truck}: class");
        }
    }
}

/// The light 2-axle truck on the average road at 15 m/s, third seed: the model fit ended at the
/// 45 m/s bound (+200 %); the detection's speed now stands in (measured over the three seeds:
/// −0.7, +22.1 and +10.4 %).
#[test]
fn a_fit_at_the_speed_bound_gives_way_to_the_detection() {
    let report =
        eval_json("speed-bound", &single_trucks("2-axle", "15", "average", "lane1-centre", "3"));
    let cases = report["case_results"].as_array().expect("case_results");
    assert_eq!(cases.len(), 3, "three seeds");
    for case in cases {
        let seed = &case["scenario"]["seed"];
        for v in case["vehicles"].as_array().expect("vehicles") {
            let speed = v["speed_mps"].as_f64().expect("found, with a speed");
            assert!(speed < 44.9, "seed {seed}: speed at the bound {speed}");
            let e = v["speed_err_pct"].as_f64().expect("speed error");
            assert!(e.abs() < 25.0, "seed {seed}: speed error {e:+.1} %");
        }
    }
}

/// Issue 6's cases are in the matrix and in the JSON: six accelerations per truck at each
/// acceleration speed, three gaps per following pair at each speed; every accelerating truck
/// on the good road without noise is found, and its acceleration is scored against the truth.
#[test]
fn accelerating_and_following_trucks_are_scored() {
    let report = eval_json(
        "beyond",
        &[
            "--trucks",
            "3-axle",
            "--speeds",
            "20",
            "--roads",
            "smooth",
            "--loadings",
            "lane1-centre",
            "--noise",
            "0",
            "--no-two-trucks",
            "--accel-speeds",
            "15",
            "--seeds",
            "1",
        ],
    );
    // At 15 m/s, +1.5 m/s² on one constant acceleration would start the 100 m approach below
    // rest: the evaluation shortens that truck's approach instead of failing the scenario.
    let b = &report["beyond"];
    assert_eq!(b["accel_cases"], 6, "±0.5, ±1.0, ±1.5 m/s² at 15 m/s: {b}");
    assert_eq!(b["following_cases"], 6, "two pairs × three gaps at 20 m/s: {b}");
    assert_eq!(b["accel_found_pct"].as_f64(), Some(100.0), "{b}");
    let a = report["accel_abs_err_p95"].as_f64().expect("acceleration error p95");
    assert!(a.is_finite() && a <= 1.5 + 1e-9, "acceleration error p95 {a}");
    for key in [
        "group_axles_found_pct",
        "accel_speed_abs_err_pct_p95",
        "following_found_pct",
        "lane_ok_pct",
        "class_ok_pct",
    ] {
        assert!(report[key].is_number(), "{key} missing: {}", report[key]);
    }
    let cases = report["case_results"].as_array().expect("case_results");
    let accel = cases.iter().filter(|c| c["scenario"]["kind"] == "accel").count();
    assert_eq!(accel, 6);
    for c in cases.iter().filter(|c| c["scenario"]["kind"] == "accel") {
        let v = &c["vehicles"][0];
        assert_eq!(v["accel_true_mps2"], c["scenario"]["accel_mps2"], "truth of {c}");
    }
}

/// The HS20 truck's light steer (35.6 kN of 320) under 10 % noise on a smooth road, lane 1,
/// 10/20/30 m/s, four seeds: every axle found in at least 10 of the 12 runs (measured: 11, the
/// miss at 30 m/s), the steer's spacing within 12 % where found (measured: ≤ 8.6 %). The
/// isolated signals alone (`outer_axle_test = false` in a `--site` file) find every axle in 1
/// of the 12; the outer-axle test on the gauges' own strains finds the steer
/// (`identify.outer_axle_test`, `identify/NOTES.md` session 17).
#[test]
fn a_light_steer_axle_is_found_under_noise() {
    let report = eval_json(
        "steer",
        &[
            "--trucks",
            "3-axle",
            "--speeds",
            "10,20,30",
            "--roads",
            "smooth",
            "--loadings",
            "lane1-centre",
            "--noise",
            "10",
            "--no-two-trucks",
            "--no-accel",
            "--no-following",
            "--seeds",
            "4",
        ],
    );
    let cases = report["case_results"].as_array().expect("case_results");
    assert_eq!(cases.len(), 12, "three speeds, four seeds");
    let mut found = 0;
    for case in cases {
        let scenario = &case["scenario"];
        let v = &case["vehicles"][0];
        if v["axle_count"] != 3 {
            continue;
        }
        found += 1;
        let e = v["spacing_err_pct"][0].as_f64().expect("steer spacing error");
        assert!(e.abs() < 12.0, "{scenario}: steer spacing error {e:+.1} %");
    }
    assert!(found >= 10, "every axle found in {found} of 12 runs");
}

/// The 3-axle truck on the roadway's centre at 30 m/s, smooth and very good roads, noise
/// 0/5/10 %, two seeds (12 runs, the matrix's own noise draws): the steer (8 % of the GVW)
/// crosses a VSSB in 0.13 s and the gauges' fit without it leaves mostly the bridge's
/// vibration (about 5.9 Hz) in the residual, which hid it in all four runs at 10 % noise.
/// With the vibration fitted as a nuisance in the outer-axle test
/// (`identify.outer_axle_vibration`) every axle is found in all eight runs at 0–5 % and in at
/// least three of the four at 10 % (measured: 3; off in a `--site` file: 0; `identify/NOTES.md`
/// session 24), the steer's spacing within 12 % (measured: ≤ 4.9 %).
#[test]
fn a_steer_hidden_by_the_bridges_vibration_is_found() {
    let args =
        single_trucks_at("3-axle", "30", "smooth,very-good", "roadway-centre", "2", "0,5,10");
    let report = eval_json("vibration", &args);
    let cases = report["case_results"].as_array().expect("case_results");
    assert_eq!(cases.len(), 12, "two roads, three noise levels, two seeds");
    let mut found_at_10 = 0;
    for case in cases {
        let scenario = &case["scenario"];
        let noise = case["noise_pct"].as_f64().expect("noise");
        let v = &case["vehicles"][0];
        if v["axle_count"] != 3 {
            assert!(noise > 5.0, "{scenario} at {noise} % noise: {} axles", v["axle_count"]);
            continue;
        }
        found_at_10 += usize::from(noise > 5.0);
        let e = v["spacing_err_pct"][0].as_f64().expect("steer spacing error");
        assert!(e.abs() < 12.0, "{scenario} at {noise} %: steer spacing error {e:+.1} %");
    }
    assert!(found_at_10 >= 3, "every axle found in {found_at_10} of 4 runs at 10 % noise");
}

/// The paper's 5-axle truck in lane 1 at 20 and 30 m/s, all four roads, noise 0/5/10 %, two
/// seeds (48 runs, the matrix's own noise draws): under 10 % noise the isolated fit often reads
/// the steer merged with the tandem behind it (two positions, the speed low); the split of that
/// merged axle then moves apart by more than the VSSB resolution, and
/// `identify.split_new_position` keeps it as a position of its own. Every position found in
/// all 16 noise-free runs and in at least 8 of the 16 at 10 % (measured: 16 and 10; with
/// `split_new_position = false` in a `--site` file 16 and 2; `identify/NOTES.md` session 18).
#[test]
fn a_steer_read_merged_with_the_tandem_is_split_off() {
    let report = eval_json(
        "merged-steer",
        &[
            "--trucks",
            "5-axle",
            "--speeds",
            "20,30",
            "--loadings",
            "lane1-centre",
            "--noise",
            "0,5,10",
            "--no-two-trucks",
            "--no-accel",
            "--no-following",
            "--seeds",
            "2",
        ],
    );
    let cases = report["case_results"].as_array().expect("case_results");
    assert_eq!(cases.len(), 48, "two speeds, four roads, three noise levels, two seeds");
    let found = |noise: f64| {
        let runs: Vec<_> = cases.iter().filter(|c| c["noise_pct"] == noise).collect();
        let ok = runs
            .iter()
            .filter(|c| {
                let v = &c["vehicles"][0];
                v["found"] == true && v["axle_count"] == v["axle_count_true"]
            })
            .count();
        (ok, runs.len())
    };
    assert_eq!(found(0.0), (16, 16), "noise-free runs with every position");
    let (ok, n) = found(10.0);
    assert_eq!(n, 16);
    assert!(ok >= 8, "every position found in {ok} of {n} runs at 10 % noise");
}

/// A 3-axle truck at 10 m/s on the very good road under 10 % noise (the matrix's seed 5 at its
/// third noise level): the step-2 fits read its steer axle at 6.8 m/s, the clustering started a
/// vehicle at the tandem, and the front part's final fit took a tandem axle at that speed — two
/// records, 35 kN and 284 kN, the heavy one an unflagged phantom. The final fits now join two
/// vehicles of one chain that overlap (`Identifier::join_cut_vehicles`): one record of its
/// three positions and its weight.
#[test]
fn a_truck_cut_in_two_by_the_clustering_is_one_record() {
    let report = eval_json(
        "cut",
        &[
            "--trucks",
            "3-axle",
            "--speeds",
            "10",
            "--roads",
            "very-good",
            "--loadings",
            "lane1-centre",
            "--seeds",
            "5",
            "--no-two-trucks",
            "--no-accel",
            "--no-following",
        ],
    );
    let cases = report["case_results"].as_array().expect("case_results");
    let case = cases
        .iter()
        .find(|c| c["scenario"]["seed"] == 5 && c["noise_pct"] == 10.0)
        .expect("seed 5 at 10 % noise");
    assert_eq!(case["phantoms"], 0, "{case:#}");
    let v = &case["vehicles"][0];
    assert_eq!(v["axle_count"], 3, "{v:#}");
    let gvw = v["gvw_kn"].as_f64().expect("weighed");
    let truth = v["gvw_true_kn"].as_f64().expect("true GVW");
    assert!((gvw / truth - 1.0).abs() < 0.1, "GVW {gvw} kN of {truth}");
}

/// `--simulate-site`: the traffic crosses a bridge 20 % stiffer than the site file says (girder
/// inertia × 1.2), read with the nominal bridge's lines. Identification stands it (the lines'
/// shapes hardly change; measured: speed within 0.13 %), weighing does not (every strain is
/// 1/1.2 of the nominal: GVW −16.67 %, what calibrating the weighing lines is for). A bridge of
/// another span is refused.
#[test]
fn a_stiffer_bridge_than_the_site_says_is_read_alike_and_weighed_light() {
    let dir = TempDir(
        std::env::temp_dir().join(format!("bwim-test-eval-stiff-site-{}", std::process::id())),
    );
    let mut sim = Command::new(env!("CARGO_BIN_EXE_bwim"));
    sim.args(["simulate", "--no-csv", "--out"]).arg(&dir.0).stdout(Stdio::null());
    assert!(bounded(&mut sim, "bwim simulate").status.success(), "bwim simulate failed");
    let site = std::fs::read_to_string(dir.0.join("site.toml")).expect("site.toml");
    let replace = |s: &str, a: &str, b: &str| -> String {
        assert!(s.contains(a), "site.toml has no {a:?}");
        s.replacen(a, b, 1)
    };
    let line = site
        .lines()
        .find(|l| l.starts_with("inertia_m4 = "))
        .expect("the site's girder inertia")
        .to_string();
    let inertia: f64 =
        line["inertia_m4 = ".len()..].trim().parse().expect("the inertia is a number");
    let stiff = replace(&site, &line, &format!("inertia_m4 = {}", 1.2 * inertia));
    let stiff_path = dir.0.join("stiff.toml");
    std::fs::write(&stiff_path, stiff).expect("write stiff.toml");
    let stiff_arg = stiff_path.to_str().expect("utf-8 path");
    let report = eval_json(
        "stiff",
        &[
            &single_trucks("3-axle", "10", "smooth", "lane1-centre", "1")[..],
            &["--simulate-site", stiff_arg],
        ]
        .concat(),
    );
    let v = &report["case_results"][0]["vehicles"][0];
    assert_eq!(v["found"], true, "not found: {v}");
    assert_eq!(v["axle_count"], v["axle_count_true"], "axle positions: {v}");
    let speed = v["speed_err_pct"].as_f64().expect("speed error");
    assert!(speed.abs() <= 0.5, "speed error {speed:+.3} %");
    let gvw = v["gvw_err_pct"].as_f64().expect("GVW error");
    let expected = 100.0 * (1.0 / 1.2 - 1.0);
    assert!((gvw - expected).abs() <= 1.0, "GVW error {gvw:+.2} %, expected {expected:+.2} %");

    let long = replace(&site, "spans_m = [20.0]", "spans_m = [22.0]");
    let long_path = dir.0.join("long.toml");
    std::fs::write(&long_path, long).expect("write long.toml");
    let mut refused = Command::new(env!("CARGO_BIN_EXE_bwim"));
    refused
        .args(["eval", "--quick", "--simulate-site"])
        .arg(&long_path)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    let out = bounded(&mut refused, "bwim eval --simulate-site (another span)");
    assert!(!out.status.success(), "another span was accepted");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--simulate-site") && err.contains("[22.0]"), "{err}");
}

/// `--records` writes every record of every case, and its records are those the JSON scores.
/// The case is session 23's: the 5-axle truck on the roadway's centre at 15 m/s (smooth road,
/// seed 1) under 10 % noise, where a one-axle phantom of noise in lane 2 took 50 kN of the
/// truck in the per-channel weighing (GVW −39.7 %) until the straddling truck was weighed with
/// the lines of where it drives (`weigh.lateral_stations`): now +0.2 %, the phantom weighed at
/// 0 and dropped. The noise draw depends on the level's index, so all three levels are run.
#[test]
fn eval_records_are_the_scored_records_and_a_straddling_truck_is_weighed_where_it_drives() {
    let args = single_trucks_at("5-axle", "15", "smooth", "roadway-centre", "1", "0,5,10");
    let (j, lines) = eval_outputs("records", &args, true);
    let cases = j["case_results"].as_array().expect("case_results");
    assert_eq!(cases.len(), 3);
    for c in cases {
        let noise = c["noise_pct"].as_f64().expect("noise");
        let mine: Vec<&Value> =
            lines.iter().filter(|l| l["noise_pct"].as_f64() == Some(noise)).collect();
        let vehicles = c["vehicles"].as_array().expect("vehicles");
        let phantoms = c["phantoms"].as_u64().expect("phantoms") as usize;
        assert_eq!(mine.len(), vehicles.len() + phantoms, "noise {noise}: {mine:?}");
        assert!(mine.iter().all(|l| l["scenario"]["kind"] == "single"));
        let v = &vehicles[0];
        let gvw = v["gvw_kn"].as_f64().expect("weighed");
        assert!(
            mine.iter().any(|l| l["record"]["gvw_kn"].as_f64() == Some(gvw)),
            "noise {noise}: no record weighs {gvw} kN"
        );
        let e = v["gvw_err_pct"].as_f64().expect("gvw error");
        assert!(e.abs() < 2.0, "noise {noise}: GVW {e:+.2} %");
        assert_eq!(phantoms, 0, "noise {noise}: {:?}", c["phantom_records"]);
    }
}

/// Session 23: the 3-axle truck on the roadway's centre (20 m/s, smooth road, seed 4 of 4) under
/// 10 % noise was read as two records, one per lane, both straddling; weighed together each
/// was half the truck (the one matched −89.5 %, a 2-axle phantom beside it). Joined as one
/// vehicle (`identify.join_straddling_speed_ratio`): three axles, GVW +1.1 %, no phantom.
/// The noise draw depends on the level's index, so all three levels are run.
#[test]
fn a_straddling_truck_read_on_both_chains_is_one_vehicle() {
    let args = single_trucks_at("3-axle", "20", "smooth", "roadway-centre", "4", "0,5,10");
    let j = eval_json("straddling-join", &args);
    let cases: Vec<&Value> = j["case_results"]
        .as_array()
        .expect("case_results")
        .iter()
        .filter(|c| c["scenario"]["seed"] == 4)
        .collect();
    assert_eq!(cases.len(), 3);
    for c in cases {
        let noise = c["noise_pct"].as_f64().expect("noise");
        let v = &c["vehicles"][0];
        assert_eq!(v["axle_count"], 3, "noise {noise}: {v}");
        let e = v["gvw_err_pct"].as_f64().expect("weighed");
        assert!(e.abs() < 3.0, "noise {noise}: GVW {e:+.2} %");
        assert_eq!(c["phantoms"], 0, "noise {noise}: {}", c["phantom_records"]);
        assert!(flagged(v, "lane_uncertain"), "noise {noise}: straddling, flagged: {v}");
    }
}

/// The case of seed `seed` in an eval report.
fn seed_case(report: &Value, seed: u64) -> &Value {
    report["case_results"]
        .as_array()
        .expect("case_results")
        .iter()
        .find(|c| c["scenario"]["seed"] == seed)
        .unwrap_or_else(|| panic!("no case of seed {seed}"))
}

/// Session 23: the 2-axle truck at 15 m/s in lane 1 on the good road (seed 2 of 2, no noise)
/// was read with a third axle 2.8 m behind its rear one (its bounce), which the weighing held
/// at 0 kN: a record of three axles no class matched. The unloaded last axle is removed
/// (`weigh.drop_unloaded_last_axles`): two axles, FHWA class 5, and the record says so.
#[test]
fn an_axle_the_weighing_holds_at_zero_behind_the_truck_is_no_axle() {
    let j = eval_json("unloaded-tail", &single_trucks("2-axle", "15", "good", "lane1-centre", "2"));
    let c = seed_case(&j, 2);
    let v = &c["vehicles"][0];
    assert_eq!((v["axle_count"].as_u64(), v["class_code"].as_u64()), (Some(2), Some(5)), "{v}");
    assert!(flagged(v, "unloaded_axles_dropped"), "{v}");
    assert_eq!(c["phantoms"], 0, "{}", c["phantom_records"]);
}

/// Session 25: the 2-axle truck at 25 m/s in lane 1 on the average road (seed 2 of 2, no
/// noise) was read with a third axle 2.3 m behind its rear one at +25 % in speed: the bounce
/// of the rear axle's load, its peaks at the two VSSBs 2 m apart read as two axles at a wrong
/// speed. The add step now judges a new axle at the vehicle's fitted speed
/// (`identify.add_axle_speed_held`): two axles, speed within 12 % (measured +9.1 %; off in a
/// `--site` file: three axles, +25.0 %).
#[test]
fn an_axle_that_buys_its_gain_with_a_speed_change_is_not_added() {
    let j =
        eval_json("speed-held-add", &single_trucks("2-axle", "25", "average", "lane1-centre", "2"));
    let c = seed_case(&j, 2);
    let v = &c["vehicles"][0];
    assert_eq!(v["axle_count"].as_u64(), Some(2), "{v}");
    let e = v["speed_err_pct"].as_f64().expect("speed error");
    assert!(e.abs() < 12.0, "speed error {e} %: {v}");
}
