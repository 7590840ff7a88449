//! Statistics of the evaluated cases: error summaries and COST 323 accuracy classes.
//!
//! For each quantity the summary gives n, mean and standard deviation of the signed relative
//! error (%), and the 95th percentile and maximum of its absolute value. The p95 is the
//! nearest-rank percentile (the smallest value with at least 95 % of the data at or below it).
//! COST 323 classes use full reproducibility (RR2) in environment I, the condition whose minimum
//! confidence levels are verified here (see `bwim_weigh::cost323`).

use bwim_weigh::cost323::{Criterion, Environment, ErrorStats, Reference, TestCondition, classify};
use serde::Serialize;

use crate::eval::score::CaseResult;

/// Summary of one error population (%).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct ErrSummary {
    /// Number of errors.
    pub n: usize,
    /// Mean signed error (%).
    pub mean_pct: f64,
    /// Standard deviation of the signed error (%).
    pub sd_pct: f64,
    /// 95th percentile of |error| (%).
    pub p95_abs_pct: f64,
    /// Maximum |error| (%).
    pub max_abs_pct: f64,
}

impl ErrSummary {
    /// Summarises `errors` (%).
    pub fn of(errors: &[f64]) -> Self {
        let n = errors.len();
        if n == 0 {
            return ErrSummary::default();
        }
        let mean = errors.iter().sum::<f64>() / n as f64;
        let var = if n > 1 {
            errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1) as f64
        } else {
            0.0
        };
        let mut abs: Vec<f64> = errors.iter().map(|e| e.abs()).collect();
        abs.sort_by(f64::total_cmp);
        let rank = ((0.95 * n as f64).ceil() as usize).clamp(1, n);
        ErrSummary {
            n,
            mean_pct: mean,
            sd_pct: var.sqrt(),
            p95_abs_pct: abs[rank - 1],
            max_abs_pct: abs[n - 1],
        }
    }
}

/// A COST 323 classification of one criterion.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClassSummary {
    /// The class met (`A(5)` … `D(25)`), or `none` when not even D(25), or `n/a` (fewer than
    /// [`MIN_ERRORS_FOR_CLASS`] errors).
    pub class: String,
    /// Minimum confidence π0 (%).
    pub pi0_pct: Option<f64>,
    /// Smallest tolerance δ met at π0 (%).
    pub delta_min_pct: Option<f64>,
    /// The errors' statistics.
    pub errors: ErrSummary,
}

/// Fewest errors for which a class is reported: below it the minimum confidence π0 of COST 323
/// falls towards 0 and every class would be "met" by a handful of lucky cases.
pub const MIN_ERRORS_FOR_CLASS: usize = 10;

fn class_of(errors: &[f64], criterion: Criterion) -> ClassSummary {
    let s = ErrSummary::of(errors);
    if errors.len() < MIN_ERRORS_FOR_CLASS {
        return ClassSummary { class: "n/a".into(), pi0_pct: None, delta_min_pct: None, errors: s };
    }
    let reference = Reference::Spec(TestCondition::RR2, Environment::I);
    match ErrorStats::from_errors(errors).and_then(|st| classify(&st, criterion, reference)) {
        Ok(c) => ClassSummary {
            class: c.class.map_or_else(|| "none".to_string(), |k| k.name().to_string()),
            pi0_pct: Some(c.pi0_pct),
            delta_min_pct: Some(c.delta_min_pct),
            errors: s,
        },
        Err(_) => {
            ClassSummary { class: "n/a".into(), pi0_pct: None, delta_min_pct: None, errors: s }
        }
    }
}

/// COST 323 classes of the weighing criteria for one population of cases.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Classes {
    /// Gross vehicle weight.
    pub gvw: ClassSummary,
    /// Group of axles (a reported group's weight vs the group's true load).
    pub group: ClassSummary,
    /// Single axle.
    pub single_axle: ClassSummary,
    /// Axle of a group (needs resolved groups: `n/a` while groups are reported as one).
    pub axle_of_group: ClassSummary,
}

/// `k` of `n` in %, 0 when `n` is 0.
pub(crate) fn share(k: usize, n: usize) -> f64 {
    if n == 0 { 0.0 } else { 100.0 * k as f64 / n as f64 }
}

/// The summary of a set of cases.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Cases (scenario × noise level).
    pub cases: usize,
    /// True vehicles.
    pub vehicles: usize,
    /// Vehicles with a matched record (%).
    pub found_pct: f64,
    /// Vehicles whose number of axle positions was right (%).
    pub axle_count_ok_pct: f64,
    /// Vehicles whose lane was right (%), of those not straddling two lanes.
    pub lane_ok_pct: f64,
    /// Vehicles straddling two lanes (their lane is not scored).
    pub lane_straddling: usize,
    /// Straddling vehicles whose record is flagged `lane_uncertain` (%; 0 when none straddle).
    pub straddle_flagged_pct: f64,
    /// Other found vehicles whose record is flagged `lane_uncertain` (%; false alarms, though
    /// side-by-side vehicles may earn it).
    pub lane_uncertain_other_pct: f64,
    /// Vehicles whose class (the site's class table) was right (%).
    pub class_ok_pct: f64,
    /// Records matching no vehicle.
    pub phantoms: usize,
    /// Of them, those without a flag.
    pub phantoms_unflagged: usize,
    /// Speed errors.
    pub speed: ErrSummary,
    /// Spacing errors (every spacing of every vehicle whose count was right).
    pub spacing: ErrSummary,
    /// Lateral position errors of the found vehicles with one, in **m** (not %: the fields
    /// named `_pct` hold metres here).
    pub lateral_m: ErrSummary,
    /// COST 323 classes.
    pub classes: Classes,
}

impl Summary {
    /// Summarises `cases`.
    pub fn of<'a>(cases: impl IntoIterator<Item = &'a CaseResult>) -> Self {
        let (mut n_cases, mut n_veh, mut found, mut count_ok, mut phantoms) = (0, 0, 0, 0, 0);
        let (mut class_ok, mut lane_ok, mut lane_scored, mut phantoms_unflagged) = (0, 0, 0, 0);
        let (mut straddle_flagged, mut other_found, mut other_flagged) = (0, 0, 0);
        let (mut speed, mut spacing, mut gvw, mut group, mut single) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut lateral = Vec::new();
        for c in cases {
            n_cases += 1;
            phantoms += c.phantoms;
            phantoms_unflagged += c.phantoms_unflagged;
            for v in &c.vehicles {
                n_veh += 1;
                found += usize::from(v.found);
                count_ok += usize::from(v.count_ok());
                class_ok += usize::from(v.class_ok());
                let flagged = v.flags.iter().any(|f| f.starts_with("lane_uncertain"));
                if v.straddles {
                    straddle_flagged += usize::from(flagged);
                } else if v.found {
                    other_found += 1;
                    other_flagged += usize::from(flagged);
                }
                if let Some(ok) = v.lane_ok() {
                    lane_scored += 1;
                    lane_ok += usize::from(ok);
                }
                speed.extend(v.speed_err_pct);
                spacing.extend(&v.spacing_err_pct);
                lateral.extend(v.lateral_y_m.map(|y| y - v.lateral_true_m));
                gvw.extend(v.gvw_err_pct);
                for &(_, _, e, is_group) in &v.position_weights {
                    if is_group { group.push(e) } else { single.push(e) }
                }
            }
        }
        let pct = |k: usize| share(k, n_veh);
        Summary {
            cases: n_cases,
            vehicles: n_veh,
            found_pct: pct(found),
            axle_count_ok_pct: pct(count_ok),
            lane_ok_pct: share(lane_ok, lane_scored),
            lane_straddling: n_veh - lane_scored,
            straddle_flagged_pct: share(straddle_flagged, n_veh - lane_scored),
            lane_uncertain_other_pct: share(other_flagged, other_found),
            class_ok_pct: pct(class_ok),
            phantoms,
            phantoms_unflagged,
            speed: ErrSummary::of(&speed),
            spacing: ErrSummary::of(&spacing),
            lateral_m: ErrSummary::of(&lateral),
            classes: Classes {
                gvw: class_of(&gvw, Criterion::GrossWeight),
                group: class_of(&group, Criterion::GroupOfAxles),
                single_axle: class_of(&single, Criterion::SingleAxle),
                axle_of_group: class_of(&[], Criterion::AxleOfGroup),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn p95_is_nearest_rank() {
        let e: Vec<f64> = (1..=100).map(f64::from).collect();
        let s = ErrSummary::of(&e);
        assert_eq!(s.p95_abs_pct, 95.0);
        assert_eq!(s.max_abs_pct, 100.0);
        assert!((s.mean_pct - 50.5).abs() < 1e-12);
        let neg: Vec<f64> = e.iter().map(|x| -x).collect();
        assert_eq!(ErrSummary::of(&neg).p95_abs_pct, 95.0);
    }

    #[test]
    fn cost323_reference_case_through_the_summary() {
        // n = 15, mean 1.3817 %, sd 3.4284 % → B(10) for GVW (the test vector): build
        // 15 errors with exactly that mean and standard deviation.
        let base: Vec<f64> = (0..15).map(|i| f64::from(i) - 7.0).collect();
        let sd0 = (base.iter().map(|x| x * x).sum::<f64>() / 14.0).sqrt();
        let e: Vec<f64> = base.iter().map(|x| 1.3817 + x / sd0 * 3.4284).collect();
        let c = class_of(&e, Criterion::GrossWeight);
        assert_eq!(c.class, "B(10)");
        assert_eq!(class_of(&e[..5], Criterion::GrossWeight).class, "n/a");
        assert!((c.pi0_pct.expect("pi0") - 85.188).abs() < 1e-3);
    }
}
