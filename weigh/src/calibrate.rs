//! Influence-line calibration from runs of a known truck (matrix method: O'Brien, Quilligan &
//! Karoumi 2006).
//!
//! The line is a piecewise-linear function with ordinates I_k at x_k = k·dx over the bridge
//! [0, L] (dx = `weigh.calibration_dx_m`, rounded down so that L is a whole number of
//! spacings; zero outside the bridge). With axle loads W_i (kN) at x_i(t) from the known
//! speed and spacings ([`VehicleAxles`]), each sample of a run gives one equation
//! ε(t) = Σ_i W_i·Σ_k N_k(x_i(t))·I_k with N_k the hat functions, i.e. ε = B I. Runs are
//! stacked. The ordinates minimise
//!
//!   ‖B I − ε‖² + μ·s·‖D₂ I‖²,  s = trace(BᵀB)/n,
//!
//! with D₂ the second-difference operator and μ = `weigh.calibration_smoothness`
//! (dimensionless thanks to s), subject, when `weigh.calibration_pin_supports` is set, to
//! I(x) = 0 at every pinned or fixed support (where a moment or strain line must vanish;
//! elastic supports are left free). The equality-constrained problem is solved through its
//! KKT system [[BᵀB + μ s D₂ᵀD₂, Cᵀ], [C, 0]]·[I; ν] = [Bᵀε; 0] (LU).
//!
//! The signal is the lane's weighing sum (`channel = None`) or one channel. The line is
//! calibrated for linear interpolation; evaluating it cubically differs slightly.

use bwim_site::{InfluenceLine, Site, Support};
use nalgebra::{DMatrix, DVector};

use crate::signal::SignalDef;
use crate::{VehicleAxles, WeighError, Window};

/// One run of the calibration truck.
#[derive(Debug, Clone)]
pub struct CalibrationRun<'a> {
    /// The measured window (every site channel).
    pub window: Window<'a>,
    /// The truck's lane, speed, entrance time and axle spacings.
    pub vehicle: VehicleAxles,
    /// Known static axle loads (kN), one per axle.
    pub axle_loads_kn: Vec<f64>,
}

fn hat(x: f64, dx: f64, nodes: usize) -> Option<(usize, f64)> {
    let u = x / dx;
    if !(0.0..=(nodes - 1) as f64).contains(&u) {
        return None;
    }
    let k = (u.floor() as usize).min(nodes - 2);
    Some((k, u - k as f64))
}

/// Calibrates the influence line of lane `lane` for its weighing sum (`channel = None`) or
/// for one channel, from runs in that lane.
pub fn calibrate(
    site: &Site,
    lane: u32,
    channel: Option<&str>,
    runs: &[CalibrationRun],
) -> Result<InfluenceLine, WeighError> {
    let settings = &site.weigh;
    let signal = match channel {
        None => SignalDef::lane_sum(site, lane)?,
        Some(name) => {
            let c = site
                .channel_index(name)
                .ok_or_else(|| WeighError::input("channel", format!("no channel {name:?}")))?;
            SignalDef::channel(site, c)
        }
    };
    let dir = site
        .lane(lane)
        .map(|l| l.direction)
        .ok_or_else(|| WeighError::input("lane", format!("no lane {lane}")))?;
    if runs.is_empty() {
        return Err(WeighError::input("runs", "no calibration runs"));
    }
    let length = site.bridge.length_m();
    let dx_set = settings.calibration_dx_m;
    if !(dx_set.is_finite() && dx_set > 0.0) {
        return Err(WeighError::input("weigh.calibration_dx_m", "must be positive"));
    }
    let intervals = ((length / dx_set) - 1e-9).ceil().max(1.0) as usize;
    let dx = length / intervals as f64;
    let nn = intervals + 1;

    let mut h = DMatrix::<f64>::zeros(nn, nn);
    let mut g = DVector::<f64>::zeros(nn);
    let mut entries: Vec<(usize, f64)> = Vec::new();
    for (r, run) in runs.iter().enumerate() {
        run.window.check_against(site)?;
        let v = &run.vehicle;
        v.validate(&format!("runs[{r}].vehicle"))?;
        if v.lane != lane {
            return Err(WeighError::input(
                format!("runs[{r}].vehicle.lane"),
                format!("is {}, calibrating lane {lane}", v.lane),
            ));
        }
        if run.axle_loads_kn.len() != v.axles()
            || run.axle_loads_kn.iter().any(|w| !(w.is_finite() && *w >= 0.0))
        {
            return Err(WeighError::input(
                format!("runs[{r}].axle_loads_kn"),
                format!("needs {} finite non-negative loads", v.axles()),
            ));
        }
        let y = signal.compute(&run.window);
        let fs = run.window.sample_rate_hz();
        for (k, &yk) in y.iter().enumerate() {
            let t = k as f64 / fs;
            entries.clear();
            for (i, &w) in run.axle_loads_kn.iter().enumerate() {
                if let Some((node, f)) = hat(v.axle_x_m(i, t, dir, length), dx, nn) {
                    entries.push((node, w * (1.0 - f)));
                    entries.push((node + 1, w * f));
                }
            }
            for &(p, a) in &entries {
                g[p] += a * yk;
                for &(q, b) in &entries {
                    h[(p, q)] += a * b;
                }
            }
        }
    }
    let scale = h.trace() / nn as f64;
    if scale <= 0.0 {
        return Err(WeighError::input("runs", "no axle is ever on the bridge"));
    }
    let mu = settings.calibration_smoothness * scale;
    if mu > 0.0 {
        for k in 1..nn - 1 {
            let d = [(k - 1, 1.0), (k, -2.0), (k + 1, 1.0)];
            for &(p, a) in &d {
                for &(q, b) in &d {
                    h[(p, q)] += mu * a * b;
                }
            }
        }
    }
    let mut constraints: Vec<(usize, f64)> = Vec::new();
    if settings.calibration_pin_supports {
        for (x, s) in site.bridge.support_x_m().iter().zip(&site.bridge.supports) {
            if matches!(s, Support::Pinned | Support::Fixed)
                && let Some((node, f)) = hat(x.clamp(0.0, length), dx, nn)
            {
                constraints.push((node, f));
            }
        }
    }
    let nc = constraints.len();
    let mut kkt = DMatrix::<f64>::zeros(nn + nc, nn + nc);
    kkt.view_mut((0, 0), (nn, nn)).copy_from(&h);
    for (c, &(node, f)) in constraints.iter().enumerate() {
        for (p, a) in [(node, 1.0 - f), (node + 1, f)] {
            kkt[(nn + c, p)] += a * scale;
            kkt[(p, nn + c)] += a * scale;
        }
    }
    let mut rhs = DVector::<f64>::zeros(nn + nc);
    rhs.rows_mut(0, nn).copy_from(&g);
    let sol =
        kkt.lu().solve(&rhs).filter(|s| s.iter().all(|v| v.is_finite())).ok_or_else(|| {
            WeighError::Singular(
            "calibration: the ordinates are not determined by the runs (add runs or smoothness)"
                .into(),
        )
        })?;
    Ok(InfluenceLine {
        lane,
        channel: channel.map(str::to_string),
        x0_m: 0.0,
        dx_m: dx,
        microstrain_per_kn: sol.rows(0, nn).iter().copied().collect(),
        source: "calibrated".into(),
        lateral_y_m: None,
    })
}
