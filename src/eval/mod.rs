//! `bwim eval`: the accuracy of the whole chain, measured against the simulator's truth.
//!
//! Every scenario of a [`cases::Matrix`] is simulated once on the built-in bridge (or a site's
//! bridge model), each noise level is added, the samples go block by block through the same
//! [`crate::pipeline::Pipeline`] that the stages run, and the records are scored against the
//! truth ([`score`]). [`summary`] turns the scores into error statistics and COST 323 classes;
//! [`report`] prints them in the layout of the paper's tables, with the paper's figures
//! ([`paper`]) beside ours.

pub mod beyond;
pub mod cases;
pub mod matching;
pub mod paper;
pub mod report;
pub mod score;
pub mod summary;

use std::collections::BTreeMap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use serde::Serialize;

use cases::{Matrix, Scenario};
use score::{CaseResult, Context};
use summary::Summary;

/// Everything `bwim eval` measured.
#[derive(Debug, Clone, Serialize)]
pub struct EvalReport {
    /// The matrix run.
    pub matrix: Matrix,
    /// All single-vehicle cases.
    pub single: Summary,
    /// Single-vehicle cases per noise level (key: noise %).
    pub single_by_noise: BTreeMap<String, Summary>,
    /// Single-vehicle cases per truck.
    pub single_by_truck: BTreeMap<String, Summary>,
    /// Single-vehicle cases per road surface.
    pub single_by_road: BTreeMap<String, Summary>,
    /// The two-truck cases (Tables 6 and 7).
    pub two_trucks: Summary,
    /// The accelerating and braking trucks.
    pub accel: Summary,
    /// The trucks following in one lane.
    pub following: Summary,
    /// Issue 6's figures (groups, speed that changes, following trucks, lane, class).
    pub beyond: beyond::Beyond,
    /// Every case.
    pub cases: Vec<CaseResult>,
    /// Scenarios that could not be run, with the reason.
    pub failures: Vec<String>,
}

/// A scenario's index in the matrix and its cases, or why it could not be run.
type ScenarioOutcome = (usize, Result<Vec<CaseResult>, String>);

/// Runs every scenario of `matrix` on `threads` worker threads (results in matrix order).
pub fn run(
    ctx: &Context,
    matrix: &Matrix,
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> EvalReport {
    let scenarios = matrix.scenarios();
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results: Mutex<Vec<ScenarioOutcome>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(sc) = scenarios.get(i) else { break };
                    let r = score::run_scenario(ctx, sc, &matrix.noise_pct)
                        .map_err(|e| format!("{sc:?}: {e:#}"));
                    if let Ok(mut v) = results.lock() {
                        v.push((i, r));
                    }
                    progress(done.fetch_add(1, Ordering::Relaxed) + 1, scenarios.len());
                }
            });
        }
    });
    let mut results = results.into_inner().unwrap_or_default();
    results.sort_by_key(|(i, _)| *i);
    let mut cases = Vec::new();
    let mut failures = Vec::new();
    for (_, r) in results {
        match r {
            Ok(c) => cases.extend(c),
            Err(e) => failures.push(e),
        }
    }
    summarise(matrix.clone(), cases, failures)
}

fn summarise(matrix: Matrix, cases: Vec<CaseResult>, failures: Vec<String>) -> EvalReport {
    let single: Vec<&CaseResult> =
        cases.iter().filter(|c| matches!(c.scenario, Scenario::Single { .. })).collect();
    let mut by_noise: BTreeMap<String, Vec<&CaseResult>> = BTreeMap::new();
    let mut by_truck: BTreeMap<String, Vec<&CaseResult>> = BTreeMap::new();
    let mut by_road: BTreeMap<String, Vec<&CaseResult>> = BTreeMap::new();
    for c in &single {
        by_noise.entry(format!("{}", c.noise_pct)).or_default().push(c);
        if let Scenario::Single { truck, road, .. } = c.scenario {
            by_truck.entry(truck.name().to_string()).or_default().push(c);
            by_road.entry(road.name().to_string()).or_default().push(c);
        }
    }
    let sum = |m: BTreeMap<String, Vec<&CaseResult>>| {
        m.into_iter().map(|(k, v)| (k, Summary::of(v))).collect::<BTreeMap<_, _>>()
    };
    let single_summary = Summary::of(single.iter().copied());
    let of_kind = |f: fn(&Scenario) -> bool| Summary::of(cases.iter().filter(|c| f(&c.scenario)));
    EvalReport {
        beyond: beyond::Beyond::of(&cases, &single_summary),
        accel: of_kind(|s| matches!(s, Scenario::Accel { .. })),
        following: of_kind(|s| matches!(s, Scenario::Following { .. })),
        single: single_summary,
        single_by_noise: sum(by_noise),
        single_by_truck: sum(by_truck),
        single_by_road: sum(by_road),
        two_trucks: of_kind(Scenario::is_paper_two_truck),
        matrix,
        cases,
        failures,
    }
}
