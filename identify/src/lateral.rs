//! A vehicle's lateral position from every instrumented channel: the lateral station whose
//! influence lines best reproduce the measured strains.
//!
//! The chain of one girder sees a vehicle off its lane's centre with a slightly different
//! shape: more of its load reaches the girder through the deck and the diaphragms, which
//! rounds the kinks at the gauges. A fit with the centre's lines then moves the passage times
//! (on the built-in site a vehicle on the roadway's centre, 2.1 m off both lanes' centres,
//! read −1.1 % in speed on a smooth road without noise; with the lines of where it drives,
//! −0.04 %). The lateral distribution across the girders tells where it drives.
//!
//! Model (Moses' over all channels at once): for a station y, every channel c of the window
//! (µε, baseline removed) is
//!
//! ε_c(t) = Σ_i W_i · I_{c,y}(s_i(t)) + Σ_k Σ_j W'_kj · I'_{c,k}(s_kj(t)) + b_c
//!
//! with the vehicle's axle loads W_i (kN) on the station's lines I_{c,y} (µε/kN) at travel
//! positions s_i(t) = s_ref + d_i(t − τ_i) of its fitted motion, every other vehicle k of the
//! window with free loads on its own lane's centre lines I'_{c,k}, and a constant b_c per
//! channel. The loads are linear least squares over the rows of the vehicle's crossing
//! (every `step`-th sample); the station of the smallest residual sum of squares wins, and a
//! parabola through it and its neighbours gives the position between stations. A dynamic
//! load misfits the constant loads alike at every station; the girders' shares, which set
//! the minimum, do not depend on the load.

use nalgebra::{DMatrix, DVector};

use crate::fit::VehicleModel;
use crate::pwl::Pwl;

/// One vehicle's columns: its motion and passage times (at `s_ref`) and each channel's line in
/// its travel coordinate.
pub struct LateralVehicle<'a> {
    /// The fitted vehicle.
    pub model: &'a VehicleModel,
    /// Travel position of the passage times `model.taus` (m).
    pub s_ref: f64,
    /// One line per channel of the estimate (µε per kN, of travel position).
    pub lines: &'a [Pwl],
}

/// Residual sum of squares of the model above for each of the vehicle's `stations` (one
/// line set per station), over window samples `from..to` taken every `step` (`data` is
/// channel-major, the estimate's channels only, window time 0 at sample 0, `fs` in Hz).
/// `None` when the rows are too few for the unknowns or a station's normal equations are
/// singular.
pub fn station_rss(
    data: &[&[f64]],
    fs: f64,
    (from, to, step): (usize, usize, usize),
    own: (&VehicleModel, f64),
    stations: &[&[Pwl]],
    others: &[LateralVehicle<'_>],
) -> Option<Vec<f64>> {
    let nch = data.len();
    let step = step.max(1);
    let times: Vec<usize> = (from..to.min(data.first()?.len())).step_by(step).collect();
    let nt = times.len();
    let n_own = own.0.taus.len();
    let n_other: usize = others.iter().map(|o| o.model.taus.len()).sum();
    let n_cols = n_own + n_other + nch;
    let n_rows = nt * nch;
    if n_own == 0 || n_rows <= n_cols {
        return None;
    }
    let y = DVector::from_iterator(
        n_rows,
        (0..nch).flat_map(|c| times.iter().map(move |&t| data[c][t])),
    );
    // The columns of one vehicle on its lines, written from column `col`.
    let fill = |a: &mut DMatrix<f64>, col: usize, m: &VehicleModel, s_ref: f64, lines: &[Pwl]| {
        let traj = m.trajectory();
        for (i, &tau) in m.taus.iter().enumerate() {
            let motion = traj.axle(tau);
            for (c, line) in lines.iter().enumerate() {
                let mut hint = 0;
                for (r, &t) in times.iter().enumerate() {
                    let s = s_ref + motion.travel(t as f64 / fs - tau);
                    a[(c * nt + r, col + i)] = line.eval_sweep(s, &mut hint).0;
                }
            }
        }
    };
    // The own and the other vehicles' columns; each channel's baseline indicator column is
    // not stored: its products are sums over the channel's rows (and its own Gram entry the
    // row count), so `a` holds the vehicles' columns only.
    let n_veh = n_own + n_other;
    let mut a = DMatrix::<f64>::zeros(n_rows, n_veh);
    let mut col = n_own;
    for o in others {
        fill(&mut a, col, o.model, o.s_ref, o.lines);
        col += o.model.taus.len();
    }
    // X^T [interferers | baselines] for vehicle columns X (n_rows × k): k × (n_other + nch).
    let against_fixed = |x: nalgebra::DMatrixView<'_, f64>,
                         ints: nalgebra::DMatrixView<'_, f64>| {
        let mut out = DMatrix::<f64>::zeros(x.ncols(), n_other + nch);
        out.columns_mut(0, n_other).copy_from(&x.tr_mul(&ints));
        for i in 0..x.ncols() {
            let column = x.column(i);
            for c in 0..nch {
                out[(i, n_other + c)] = column.rows(c * nt, nt).sum();
            }
        }
        out
    };
    let yy = y.norm_squared();
    // The other vehicles' and the baselines' columns are the same at every station: their
    // Gram block and right-hand side are formed once; per station only the vehicle's own.
    let ints = a.columns(n_own, n_other);
    let g_if = against_fixed(ints, ints);
    let mut g = DMatrix::<f64>::zeros(n_cols, n_cols);
    g.view_mut((n_own, n_own), (n_other, n_other + nch)).copy_from(&g_if);
    g.view_mut((n_own + n_other, n_own), (nch, n_other))
        .copy_from(&g_if.columns(n_other, nch).transpose());
    for c in 0..nch {
        g[(n_veh + c, n_veh + c)] = nt as f64;
    }
    let mut aty = DVector::<f64>::zeros(n_cols);
    aty.rows_mut(n_own, n_other).copy_from(&ints.tr_mul(&y));
    for c in 0..nch {
        aty[n_veh + c] = y.rows(c * nt, nt).sum();
    }
    let mut out = Vec::with_capacity(stations.len());
    for lines in stations {
        if lines.len() != nch {
            return None;
        }
        fill(&mut a, 0, own.0, own.1, lines);
        let own_cols = a.columns(0, n_own);
        let g_of = against_fixed(own_cols, a.columns(n_own, n_other));
        g.view_mut((0, 0), (n_own, n_own)).copy_from(&own_cols.tr_mul(&own_cols));
        g.view_mut((0, n_own), (n_own, n_cols - n_own)).copy_from(&g_of);
        g.view_mut((n_own, 0), (n_cols - n_own, n_own)).copy_from(&g_of.transpose());
        aty.rows_mut(0, n_own).copy_from(&own_cols.tr_mul(&y));
        // Normal equations with unit-scaled columns (a column of an interferer outside the
        // rows is zero: left out).
        let norms: Vec<f64> = (0..n_cols).map(|j| g[(j, j)].max(0.0).sqrt()).collect();
        let nmax = norms.iter().fold(0.0, |m: f64, x| m.max(*x));
        let keep: Vec<usize> = (0..n_cols).filter(|&j| norms[j] > 1e-9 * nmax).collect();
        let k = keep.len();
        let gs = DMatrix::from_fn(k, k, |p, q| {
            g[(keep[p], keep[q])] / (norms[keep[p]] * norms[keep[q]])
        });
        let rhs = DVector::from_fn(k, |p, _| aty[keep[p]] / norms[keep[p]]);
        let chol = gs.cholesky()?;
        let alpha = chol.solve(&rhs);
        out.push((yy - alpha.dot(&rhs)).max(0.0));
    }
    Some(out)
}

/// The position (m) at the minimum of `rss` over stations `ys` (increasing): the vertex of the
/// parabola through the smallest and its neighbours, kept between those neighbours. `None`
/// when the smallest is at an end of the list: the minimum is not bracketed, so the vehicle
/// lies beyond the stations (or another vehicle's strain, not modelled, pulls it there: a
/// truck beside one the identification missed read 2.5 m off, the stations' reach).
pub fn minimum(ys: &[f64], rss: &[f64]) -> Option<f64> {
    let k = (0..rss.len().min(ys.len())).min_by(|&a, &b| rss[a].total_cmp(&rss[b]))?;
    if k == 0 || k + 1 >= ys.len().min(rss.len()) {
        return None;
    }
    let (x0, x1, x2) = (ys[k - 1], ys[k], ys[k + 1]);
    let (f0, f1, f2) = (rss[k - 1], rss[k], rss[k + 1]);
    // Vertex of the parabola through the three points (Lagrange form).
    let d1 = (f1 - f0) / (x1 - x0);
    let d2 = (f2 - f1) / (x2 - x1);
    let curv = (d2 - d1) / (x2 - x0);
    if !(curv.is_finite() && curv > 0.0) {
        return Some(x1);
    }
    let x = 0.5 * (x0 + x1) - d1 / (2.0 * curv);
    Some(x.clamp(x0, x2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_parabola_vertex_is_found_between_stations() {
        let ys = [0.0, 1.0, 2.0, 3.0];
        let f = |x: f64| (x - 1.3) * (x - 1.3) + 2.0;
        let rss: Vec<f64> = ys.iter().map(|&x| f(x)).collect();
        let m = minimum(&ys, &rss).expect("a minimum");
        assert!((m - 1.3).abs() < 1e-12, "{m}");
        // At an end: not bracketed, no position.
        let rss: Vec<f64> = ys.iter().map(|&x| (x + 1.0).powi(2)).collect();
        assert_eq!(minimum(&ys, &rss), None);
        let rss: Vec<f64> = ys.iter().map(|&x| -x).collect();
        assert_eq!(minimum(&ys, &rss), None);
    }

    /// Two channels whose lines differ between two stations in their lateral share: the
    /// strains of a vehicle made on the second station's lines are reproduced there exactly
    /// (RSS 0), and not on the first.
    #[test]
    fn the_station_whose_lines_made_the_strains_has_zero_residual() {
        let tri = |peak: f64| {
            Pwl::from_points(vec![(0.0, 0.0), (10.0, peak), (20.0, 0.0)]).expect("a line")
        };
        let st_a = [tri(1.0), tri(0.2)];
        let st_b = [tri(0.7), tri(0.5)];
        let veh = VehicleModel::fixed(20.0, vec![1.0, 1.3]);
        let fs = 100.0;
        let n = 300;
        let loads = [50.0, 120.0];
        let data: Vec<Vec<f64>> = st_b
            .iter()
            .enumerate()
            .map(|(c, line)| {
                (0..n)
                    .map(|t| {
                        let tt = t as f64 / fs;
                        let strain: f64 = veh
                            .taus
                            .iter()
                            .zip(loads)
                            .map(|(tau, w)| w * line.eval(10.0 + 20.0 * (tt - tau)).0)
                            .sum();
                        strain + 0.3 * c as f64
                    })
                    .collect()
            })
            .collect();
        let refs: Vec<&[f64]> = data.iter().map(Vec::as_slice).collect();
        let rss =
            station_rss(&refs, fs, (0, n, 2), (&veh, 10.0), &[&st_a, &st_b], &[]).expect("rss");
        assert!(rss[1] < 1e-9 * rss[0], "{rss:?}");
        assert!(rss[0] > 1.0, "{rss:?}");
    }

    /// With another vehicle of other lines beside it and strains that no station explains
    /// exactly, each station's RSS is that of the dense least-squares fit of every column
    /// (own axles, the other's axles, one baseline per channel) solved by SVD.
    #[test]
    fn each_stations_residual_is_that_of_the_dense_least_squares_fit() {
        let tri = |peak: f64, len: f64| {
            Pwl::from_points(vec![(0.0, 0.0), (0.5 * len, peak), (len, 0.0)]).expect("a line")
        };
        let stations = [[tri(1.0, 20.0), tri(0.2, 20.0)], [tri(0.7, 20.0), tri(0.5, 20.0)]];
        let other_lines = [tri(0.3, 20.0), tri(0.9, 20.0)];
        let veh = VehicleModel::fixed(20.0, vec![1.0, 1.3]);
        let other = VehicleModel::fixed(15.0, vec![1.4, 1.7, 1.8]);
        let (fs, n, step, s_ref) = (100.0, 300, 3, 10.0);
        // Strains of loads that no station's columns span, with a pseudo-random ripple.
        let data: Vec<Vec<f64>> = (0..2)
            .map(|c| {
                (0..n)
                    .map(|t| {
                        let tt = t as f64 / fs;
                        let bump = (-((tt - 1.6) / 0.3).powi(2)).exp() * (3.0 + c as f64);
                        bump + 0.05 * ((t * 7919 + c * 104729) % 97) as f64 / 97.0
                    })
                    .collect()
            })
            .collect();
        let refs: Vec<&[f64]> = data.iter().map(Vec::as_slice).collect();
        let others = [LateralVehicle { model: &other, s_ref, lines: &other_lines }];
        let st: Vec<&[Pwl]> = stations.iter().map(|l| l.as_slice()).collect();
        let rss = station_rss(&refs, fs, (0, n, step), (&veh, s_ref), &st, &others).expect("rss");
        let times: Vec<usize> = (0..n).step_by(step).collect();
        let nt = times.len();
        for (k, lines) in stations.iter().enumerate() {
            let mut a = DMatrix::<f64>::zeros(2 * nt, 2 + 3 + 2);
            let y = DVector::from_fn(2 * nt, |r, _| data[r / nt][times[r % nt]]);
            for c in 0..2 {
                for (r, &t) in times.iter().enumerate() {
                    let tt = t as f64 / fs;
                    for (i, tau) in veh.taus.iter().enumerate() {
                        a[(c * nt + r, i)] = lines[c].eval(s_ref + veh.v * (tt - tau)).0;
                    }
                    for (i, tau) in other.taus.iter().enumerate() {
                        let line = &other_lines[c];
                        a[(c * nt + r, 2 + i)] = line.eval(s_ref + other.v * (tt - tau)).0;
                    }
                    a[(c * nt + r, 5 + c)] = 1.0;
                }
            }
            let x = a.clone().svd(true, true).solve(&y, 1e-12).expect("a solution");
            let want = (y - a * x).norm_squared();
            assert!(
                (rss[k] - want).abs() < 1e-9 * want.max(1.0),
                "station {k}: {} vs {want}",
                rss[k]
            );
            assert!(want > 1e-3, "the strains are not explained exactly: {want}");
        }
    }
}
