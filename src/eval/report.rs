//! Printing the evaluation: the paper's table layouts with its figures beside ours, the error
//! statistics, the COST 323 classes, and the machine-readable summary (`--json`).

use std::fmt::Write;

use bwim_sim::road::RoadClass;
use bwim_sim::vehicle::TruckKind;
use serde_json::{Value, json};

use crate::eval::EvalReport;
use crate::eval::beyond::Beyond;
use crate::eval::cases::{Loading, Scenario};
use crate::eval::paper;
use crate::eval::score::{CaseResult, VehicleScore};
use crate::eval::summary::{ErrSummary, Summary};

fn opt(v: Option<f64>, prec: usize) -> String {
    v.map_or_else(|| "—".to_string(), |x| format!("{x:.prec$}"))
}

fn spacing_cells(v: &VehicleScore, k: usize) -> (String, String) {
    match (v.spacings_m.get(k), v.spacing_err_pct.get(k)) {
        (Some(s), Some(e)) => (format!("{s:.3}"), format!("{e:+.2}")),
        (Some(s), None) => (format!("{s:.3}"), "count".into()),
        _ => ("—".into(), "—".into()),
    }
}

/// Tables 2–4: one truck at the centre of the roadway, no noise, the first seed.
fn single_table(out: &mut String, r: &EvalReport, truck: TruckKind, number: u32) {
    let seed = r.matrix.seeds.first().copied().unwrap_or(0);
    let rows: Vec<&CaseResult> = r
        .cases
        .iter()
        .filter(|c| {
            c.noise_pct == 0.0
                && matches!(c.scenario, Scenario::Single { truck: t, loading: Loading::RoadwayCentre, seed: s, .. } if t == truck && s == seed)
        })
        .collect();
    if rows.is_empty() {
        return;
    }
    let n_sp = rows
        .iter()
        .filter_map(|c| c.vehicles.first())
        .map(|v| v.spacings_true_m.len())
        .max()
        .unwrap_or(0);
    let _ = writeln!(
        out,
        "\nTable {number} layout — {} truck, centre of roadway, no noise, seed {seed} (paper's values in [ ]):",
        truck.name()
    );
    let mut head = format!("{:<10} {:>5} {:>8} {:>7}", "road", "v0", "v1", "err%");
    for k in 0..n_sp {
        head += &format!(" {:>7} {:>7}", format!("AS{}", k + 1), "err%");
    }
    head += "   [paper: v1 err% AS… err%]";
    let _ = writeln!(out, "{head}");
    for c in rows {
        let (Scenario::Single { road, speed_mps, .. }, Some(v)) = (&c.scenario, c.vehicles.first())
        else {
            continue;
        };
        let mut line = format!(
            "{:<10} {:>5.1} {:>8} {:>7}",
            road.name(),
            speed_mps,
            opt(v.speed_mps, 3),
            v.speed_err_pct.map_or("—".into(), |e| format!("{e:+.2}"))
        );
        for k in 0..n_sp {
            let (s, e) = spacing_cells(v, k);
            line += &format!(" {s:>7} {e:>7}");
        }
        if let Some(p) = paper::single_row(truck_axles(truck), road.name(), *speed_mps) {
            line += &format!("   [{:.2} {:+.1}", p.2, (p.2 - speed_mps) / speed_mps * 100.0);
            for (k, s) in p.3.iter().enumerate() {
                let t = v.spacings_true_m.get(k).copied().unwrap_or(f64::NAN);
                line += &format!(" {s:.2} {:+.1}", (s - t) / t * 100.0);
            }
            line += "]";
        }
        let _ = writeln!(out, "{line}");
    }
}

fn truck_axles(t: TruckKind) -> usize {
    match t {
        TruckKind::TwoAxle => 2,
        TruckKind::ThreeAxle => 3,
        TruckKind::FiveAxle => 5,
    }
}

/// Tables 6 and 7.
fn two_truck_tables(out: &mut String, r: &EvalReport) {
    let seed = r.matrix.seeds.first().copied().unwrap_or(0);
    let cell = |v: Option<&VehicleScore>| -> String {
        let Some(v) = v else { return "not found".into() };
        let mut s = format!(
            "{} ({})",
            opt(v.speed_mps, 2),
            v.speed_err_pct.map_or("—".into(), |e| format!("{e:+.1}"))
        );
        for k in 0..v.spacings_true_m.len() {
            let (a, e) = spacing_cells(v, k);
            s += &format!(" {a} ({e})");
        }
        s
    };
    let _ = writeln!(
        out,
        "\nTable 6 layout — 2-axle in lane 1, 3-axle in lane 2, same speed, average road, no noise, seed {seed}:"
    );
    let _ = writeln!(
        out,
        "{:>4} {:>5}  {:<28} {:<44} [paper 2-axle | 3-axle]",
        "h2h", "v0", "2-axle v1 (err%) AS (err%)", "3-axle v1 (err%) AS1 (err%) AS2 (err%)"
    );
    for c in r.cases.iter().filter(|c| c.noise_pct == 0.0) {
        if let Scenario::Table6 { head_to_head_m, speed_mps, seed: s, .. } = c.scenario {
            if s != seed {
                continue;
            }
            let p = paper::TABLE6.iter().find(|p| p.0 == head_to_head_m && p.1 == speed_mps);
            let _ = writeln!(
                out,
                "{:>4.0} {:>5.1}  {:<28} {:<44} {}",
                head_to_head_m,
                speed_mps,
                cell(c.vehicles.first()),
                cell(c.vehicles.get(1)),
                p.map_or(String::new(), |p| format!(
                    "[{:.2} {:.2} | {:.2} {:.2} {:.2}]",
                    p.2.0, p.2.1, p.3.0, p.3.1, p.3.2
                ))
            );
        }
    }
    let _ = writeln!(
        out,
        "\nTable 7 layout — 2-axle at 20 m/s in lane 1, 3-axle in lane 2, same entry, average road, no noise, seed {seed}:"
    );
    for c in r.cases.iter().filter(|c| c.noise_pct == 0.0) {
        if let Scenario::Table7 { speed_3axle_mps, seed: s, .. } = c.scenario {
            if s != seed {
                continue;
            }
            let p = paper::TABLE7.iter().find(|p| p.0 == speed_3axle_mps);
            let _ = writeln!(
                out,
                "3-axle {:>5.1}  {:<28} {:<44} {}",
                speed_3axle_mps,
                cell(c.vehicles.first()),
                cell(c.vehicles.get(1)),
                p.map_or(String::new(), |p| format!(
                    "[{:.2} {:.2} | {:.2} {:.2} {:.2}]",
                    p.1.0, p.1.1, p.2.0, p.2.1, p.2.2
                ))
            );
        }
    }
}

fn err_line(name: &str, s: &ErrSummary) -> String {
    format!(
        "  {name:<22} n {:>6}  mean {:>+7.3}  sd {:>6.3}  p95|e| {:>6.3}  max|e| {:>7.3}",
        s.n, s.mean_pct, s.sd_pct, s.p95_abs_pct, s.max_abs_pct
    )
}

fn summary_block(out: &mut String, title: &str, s: &Summary) {
    let _ = writeln!(
        out,
        "\n{title}: {} cases, {} vehicles, found {:.2} %, axle count right {:.2} %, lane right {:.2} % ({} straddling, not scored; {:.0} % of them and {:.1} % of the others flagged lane_uncertain), class right {:.2} %, phantoms {} ({} without a flag)",
        s.cases,
        s.vehicles,
        s.found_pct,
        s.axle_count_ok_pct,
        s.lane_ok_pct,
        s.lane_straddling,
        s.straddle_flagged_pct,
        s.lane_uncertain_other_pct,
        s.class_ok_pct,
        s.phantoms,
        s.phantoms_unflagged
    );
    let _ = writeln!(out, "{}", err_line("speed (%)", &s.speed));
    let _ = writeln!(out, "{}", err_line("axle spacing (%)", &s.spacing));
    if s.lateral_m.n > 0 {
        let _ = writeln!(out, "{}", err_line("lateral position (m)", &s.lateral_m));
    }
    let c = &s.classes;
    for (name, k) in
        [("GVW", &c.gvw), ("group of axles", &c.group), ("single axle", &c.single_axle)]
    {
        let _ = writeln!(
            out,
            "{}  COST 323 {} (π0 {}, δmin {})",
            err_line(&format!("{name} (%)"), &k.errors),
            k.class,
            opt(k.pi0_pct, 2),
            opt(k.delta_min_pct, 2)
        );
    }
}

fn beyond_block(out: &mut String, b: &Beyond) {
    let m = |v: Option<f64>, unit: &str| v.map_or("-".to_string(), |v| format!("{v:.3} {unit}"));
    let _ = writeln!(out, "\nBeyond the paper (issue 6):");
    let _ = writeln!(
        out,
        "  axle groups resolved      {:>6.1} % of {} trucks with a group (road good or better, noise ≤ {} %); spacing inside groups p95|e| {}",
        b.group_axles_found_pct,
        b.group_vehicles,
        crate::eval::beyond::GROUP_MAX_NOISE_PCT,
        m(b.group_spacing_abs_err_m_p95, "m")
    );
    let _ = writeln!(
        out,
        "  speed that changes        {} cases, found {:.1} %; entry speed p95|e| {}, acceleration p95|e| {}, spacing p95|e| {}",
        b.accel_cases,
        b.accel_found_pct,
        m(b.accel_speed_abs_err_pct_p95, "%"),
        m(b.accel_abs_err_p95, "m/s²"),
        m(b.accel_spacing_abs_err_pct_p95, "%")
    );
    let _ = writeln!(
        out,
        "  following trucks          {:>6.1} % of {} cases with both found and weighed",
        b.following_found_pct, b.following_cases
    );
    let _ = writeln!(
        out,
        "  lane right {:.1} %, class right {:.1} % (single-truck cases)",
        b.lane_ok_pct, b.class_ok_pct
    );
}

/// The whole text report.
pub fn text(r: &EvalReport) -> String {
    let mut out = String::new();
    for (t, n) in [(TruckKind::TwoAxle, 2), (TruckKind::ThreeAxle, 3), (TruckKind::FiveAxle, 4)] {
        single_table(&mut out, r, t, n);
    }
    if r.matrix.two_trucks {
        two_truck_tables(&mut out, r);
    }
    summary_block(&mut out, "All single-vehicle cases", &r.single);
    for (k, s) in &r.single_by_noise {
        summary_block(&mut out, &format!("Single vehicles, noise {k} %"), s);
    }
    for (k, s) in &r.single_by_truck {
        summary_block(&mut out, &format!("Single vehicles, {k} truck"), s);
    }
    for road in RoadClass::ALL {
        if let Some(s) = r.single_by_road.get(road.name()) {
            summary_block(&mut out, &format!("Single vehicles, {} road", road.name()), s);
        }
    }
    if r.matrix.two_trucks {
        summary_block(&mut out, "Two-truck cases (Tables 6–7, all noise levels)", &r.two_trucks);
    }
    if r.accel.cases > 0 {
        let t = "Accelerating and braking trucks (entry speed scored; all noise levels)";
        summary_block(&mut out, t, &r.accel);
    }
    if r.following.cases > 0 {
        let t = "Two trucks following in one lane, 5–15 m apart (all noise levels)";
        summary_block(&mut out, t, &r.following);
    }
    beyond_block(&mut out, &r.beyond);
    if !r.failures.is_empty() {
        let _ = writeln!(out, "\n{} scenario(s) could not be run:", r.failures.len());
        for f in &r.failures {
            let _ = writeln!(out, "  {f}");
        }
    }
    out
}

/// The machine-readable summary written by `--json`.
pub fn json(r: &EvalReport) -> Value {
    let s = &r.single;
    json!({
        "speed_abs_err_pct_p95": s.speed.p95_abs_pct,
        "speed_abs_err_pct_max": s.speed.max_abs_pct,
        "spacing_abs_err_pct_p95": s.spacing.p95_abs_pct,
        "spacing_abs_err_pct_max": s.spacing.max_abs_pct,
        "axle_count_ok_pct": s.axle_count_ok_pct,
        "class_ok_pct": s.class_ok_pct,
        "lane_ok_pct": s.lane_ok_pct,
        "lateral_abs_err_m_p95": (s.lateral_m.n > 0).then_some(s.lateral_m.p95_abs_pct),
        "lane_straddling": s.lane_straddling,
        "straddle_flagged_pct": s.straddle_flagged_pct,
        "lane_uncertain_other_pct": s.lane_uncertain_other_pct,
        "vehicles_found_pct": s.found_pct,
        "phantoms": s.phantoms,
        "phantoms_unflagged": s.phantoms_unflagged,
        "gvw_class": s.classes.gvw.class,
        "gvw_class_by_noise": r.single_by_noise.iter().map(|(k, v)| (k.clone(), json!(v.classes.gvw.class))).collect::<serde_json::Map<_, _>>(),
        "cases": r.cases.len(),
        "group_axles_found_pct": r.beyond.group_axles_found_pct,
        "group_spacing_abs_err_m_p95": r.beyond.group_spacing_abs_err_m_p95,
        "accel_speed_abs_err_pct_p95": r.beyond.accel_speed_abs_err_pct_p95,
        "accel_abs_err_p95": r.beyond.accel_abs_err_p95,
        "following_found_pct": r.beyond.following_found_pct,
        "beyond": r.beyond,
        "accel_summary": r.accel,
        "following_summary": r.following,
        "two_trucks": {
            "speed_abs_err_pct_p95": r.two_trucks.speed.p95_abs_pct,
            "spacing_abs_err_pct_p95": r.two_trucks.spacing.p95_abs_pct,
            "axle_count_ok_pct": r.two_trucks.axle_count_ok_pct,
            "class_ok_pct": r.two_trucks.class_ok_pct,
            "lane_ok_pct": r.two_trucks.lane_ok_pct,
            "vehicles_found_pct": r.two_trucks.found_pct,
            "gvw_class": r.two_trucks.classes.gvw.class,
        },
        "single": s,
        "single_by_noise": r.single_by_noise,
        "single_by_truck": r.single_by_truck,
        "single_by_road": r.single_by_road,
        "two_trucks_summary": r.two_trucks,
        "matrix": r.matrix,
        "failures": r.failures,
        "case_results": r.cases,
    })
}
