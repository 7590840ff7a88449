//! Joint model fit of a gauge chain's signals: variable projection with Levenberg–Marquardt.
//!
//! Model of fit signal j (one row of a [`crate::chain::FitBasis`]) at window time t:
//!
//! y_j(t) = Σ_k Σ_i Σ_p α_{k,i,p} · R_j(s_ref + d_{k,i}(t − τ_{k,i})) · ((t − τ_{k,i})/T_c)^p
//!          + Σ_q β_{j,q} · P_q(t) + noise,
//!
//! for vehicles k with speed v_k (m/s) at a reference time t_ref,k and acceleration a_k (m/s²;
//! 0 unless fitted), whose axles i pass the reference position s_ref at τ_{k,i} (s) and have
//! travelled d_{k,i}(dt) = v_{k,i}·dt + a_k/2·dt² dt seconds later, v_{k,i} = v_k + a_k·(τ_{k,i}
//! − t_ref,k) ([`crate::motion`]; v·dt at constant speed); R_j is the signal's response to a unit axle (piecewise linear, exact for
//! isolated signals), p = 0..=load order models a slowly varying axle load (shared by every
//! signal of the chain, as the load is), P_q are per-signal baseline polynomials. When a
//! low-pass is given the model columns are filtered as the data were.
//!
//! The amplitudes α, β are linear: for given (v, τ) they are the least-squares solution
//! (normal equations of the unit-scaled columns, Cholesky; each column is stored as its runs
//! of nonzero rows, `SparseCol` in `sparse.rs`, and those of the vehicles held fixed are
//! built once per fit), and the cost is the projected residual ‖P⊥(v, τ) y‖². The nonlinear
//! parameters of the vehicles marked free are found by Levenberg–Marquardt with Marquardt
//! scaling on Kaufman's Jacobian J = −P⊥ (∂Φ/∂θ) α̂. Vehicles not free keep (v, τ) but their
//! amplitudes are fitted (interferers: the other lane's axles seen on this chain). Standard
//! errors come from σ̂² (ΦᵀΦ)⁻¹ and σ̂² (JᵀJ)⁻¹ with σ̂² = RSS / (N − parameters).

use std::borrow::Cow;

use nalgebra::{DMatrix, DVector};

use crate::lowpass::Lowpass;
use crate::motion::{AxleMotion, Trajectory};
use crate::pwl::Pwl;
use crate::sparse::SparseCol;

/// One vehicle of a fit: speed, acceleration and passage times at s_ref.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleModel {
    /// Speed at `t_ref` (m/s).
    pub v: f64,
    /// Window time each axle passes s_ref (s), increasing.
    pub taus: Vec<f64>,
    /// Whether (v, a, τ) are fitted (those of them marked free below, and the τ).
    pub free: bool,
    /// Whether v is fitted when the vehicle is free (false: only the τ are).
    pub speed_free: bool,
    /// Constant acceleration (m/s²; 0: constant speed).
    pub a: f64,
    /// Window time at which the vehicle's speed is `v` (s); irrelevant at a = 0.
    pub t_ref: f64,
    /// Whether a is fitted when the vehicle is free.
    pub accel_free: bool,
}

impl VehicleModel {
    /// A free vehicle at constant speed (speed and times fitted).
    pub fn free(v: f64, taus: Vec<f64>) -> Self {
        VehicleModel {
            v,
            taus,
            free: true,
            speed_free: true,
            a: 0.0,
            t_ref: 0.0,
            accel_free: false,
        }
    }

    /// A fixed vehicle at constant speed (only its amplitudes are fitted).
    pub fn fixed(v: f64, taus: Vec<f64>) -> Self {
        VehicleModel { free: false, speed_free: false, ..Self::free(v, taus) }
    }

    /// The vehicle's motion.
    pub fn trajectory(&self) -> Trajectory {
        Trajectory { v: self.v, a: self.a, t_ref: self.t_ref }
    }

    /// The travel of axle `i` ([`AxleMotion`]).
    pub fn axle_motion(&self, i: usize) -> AxleMotion {
        self.trajectory().axle(self.taus[i])
    }

    fn n_theta(&self) -> usize {
        if self.free {
            usize::from(self.speed_free) + usize::from(self.accel_free) + self.taus.len()
        } else {
            0
        }
    }
}

/// The data and the fixed parts of the model.
pub struct Problem<'a> {
    /// Sample rate (Hz).
    pub fs: f64,
    /// Window time of the first sample of `signals` (s).
    pub t0: f64,
    /// Samples averaged into one row of `signals` (≥ 1): row b is the mean of window samples
    /// t0·fs + b·block … t0·fs + (b + 1)·block − 1, and the model is the exact mean of the
    /// responses over that interval. Blocks above 1 need load order 0, no spline and no
    /// low-pass (the fit refuses otherwise).
    pub block: usize,
    /// Fit signals (already filtered if `lowpass` is given; block means), equal lengths.
    pub signals: &'a [Vec<f64>],
    /// Amplitude groups: `groups[g][j]` is signal j's response to a unit axle of group g; each
    /// axle has one amplitude (per load-polynomial term) per group (one group = an amplitude
    /// shared by all signals; one group per VSSB = per-VSSB amplitudes).
    pub groups: &'a [Vec<Pwl>],
    /// For each group and signal, the factor by which its response is the previous signal's
    /// ([`shape_multiples`] of `groups`; a transfer force's group is one deflection shape
    /// scaled per signal): its block-mean columns are then that signal's, scaled.
    pub multiples: Vec<Vec<Option<f64>>>,
    /// How many of the last `groups` are nuisance responses (transfer forces): fitted like the
    /// others but left out of the axle's load amplitude.
    pub n_nuisance: usize,
    /// Low-pass applied to the model columns.
    pub lowpass: Option<&'a Lowpass>,
    /// Reference travel position of the passage times (m).
    pub s_ref: f64,
    /// Polynomial order of each axle's load in time (ignored when `spline` is given).
    pub load_order: usize,
    /// Each axle's load as a uniform cubic B-spline of its travel position over the support
    /// `(s_a, s_b)` with this many segments (instead of the polynomial).
    pub spline: Option<(usize, (f64, f64))>,
    /// Time scale of the load polynomial (s).
    pub t_c: f64,
    /// Baseline polynomial terms per signal (1 = a constant).
    pub baseline_terms: usize,
    /// A vibration of every signal at one frequency, fitted per signal as a nuisance
    /// (`None`: none).
    pub oscillation: Option<Oscillation>,
    /// Speed bounds (m/s).
    pub v_bounds: (f64, f64),
    /// Largest |acceleration| a fit may reach (m/s²).
    pub a_max: f64,
    /// Most LM iterations.
    pub max_iterations: usize,
    /// Levenberg–Marquardt stops when an accepted step lowers the RSS by less than this
    /// fraction of it.
    pub rel_tolerance: f64,
}

/// A narrow-band vibration of the signals (the bridge's dominant mode under the vehicle), a
/// nuisance of the model: signal j gains Σ_q (c_{j,q}·cos 2πft + s_{j,q}·sin 2πft)·u^q, u the
/// row index mapped to [−1, 1] and q < `envelope_terms` (a slowly varying amplitude and
/// phase), 2·`envelope_terms` linear amplitudes per signal. The columns are evaluated at the
/// rows' centre times (a block mean of D samples of a cosine at f is attenuated by
/// sin(πfD/fs)/(D·sin(πf/fs)), negligible for blocks far shorter than its period) and are not
/// low-passed (a zero-phase filter only scales a sinusoid, which its amplitudes absorb).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Oscillation {
    /// Frequency (Hz).
    pub freq_hz: f64,
    /// Polynomial terms of the envelope (≥ 1; 1 = constant amplitude and phase).
    pub envelope_terms: usize,
}

impl Oscillation {
    fn columns_per_signal(oscillation: Option<&Oscillation>) -> usize {
        oscillation.map_or(0, |o| 2 * o.envelope_terms)
    }
}

/// A converged fit.
#[derive(Debug, Clone)]
pub struct FitResult {
    /// Vehicles with fitted parameters.
    pub vehicles: Vec<VehicleModel>,
    /// Mean load amplitude α_{k,i,0} of each axle.
    pub amplitudes: Vec<Vec<f64>>,
    /// Its standard error.
    pub amplitude_se: Vec<Vec<f64>>,
    /// Standard error of each free vehicle's speed (m/s; 0 for fixed ones).
    pub v_se: Vec<f64>,
    /// Standard error of each vehicle's acceleration (m/s²; 0 where it is not fitted).
    pub a_se: Vec<f64>,
    /// Standard error of each passage time (s; 0 for fixed vehicles).
    pub tau_se: Vec<Vec<f64>>,
    /// Residual sum of squares (of the rows).
    pub rss: f64,
    /// Number of rows (block means).
    pub n: usize,
    /// Number of parameters (linear + free nonlinear).
    pub n_params: usize,
    /// Sum of squares of the data.
    pub tss: f64,
    /// Residual per signal.
    pub residual: Vec<Vec<f64>>,
    /// Window time of the first window sample of the residual's first row (s).
    pub t0: f64,
    /// Rows of the residual per second.
    pub row_rate_hz: f64,
    /// Window samples per row.
    pub block: usize,
}

impl FitResult {
    /// Window time at the centre of residual row `idx` (s).
    pub fn row_time(&self, idx: usize) -> f64 {
        let fs = self.row_rate_hz * self.block as f64;
        self.t0 + (idx as f64 * self.block as f64 + 0.5 * (self.block as f64 - 1.0)) / fs
    }

    /// BIC-like criterion N·ln(RSS/N) + penalty·k·ln(N·D), N the rows (block means of D
    /// samples each), the RSS floored at 1e-14·Σy² so that round-off on exact data does not
    /// choose the model. The likelihood term is that of the rows (a block mean carries 1/D of
    /// a sample's white-noise power, so fitting noise lowers N·ln(RSS/N) by as much per
    /// parameter as with every sample); the penalty counts the window's samples, so the same
    /// `penalty` chooses alike at any block size.
    pub fn criterion(&self, penalty: f64) -> f64 {
        self.criterion_with_rows(penalty, self.n as f64)
    }

    /// [`Self::criterion`] with the likelihood term counting `rows` independent rows instead
    /// of N (see [`Self::effective_rows`]); the penalty still counts the window's samples.
    pub fn criterion_with_rows(&self, penalty: f64, rows: f64) -> f64 {
        let n = self.n as f64;
        let rss = self.rss.max(1e-14 * self.tss).max(1e-300);
        rows * (rss / n).ln() + penalty * self.n_params as f64 * (n * self.block as f64).ln()
    }

    /// Autocorrelation of the residual rows at `lag`, pooled over the signals
    /// (Σ r_i·r_{i+lag} / Σ r_i², each signal's rows in order); 0 for an empty residual.
    pub fn residual_autocorrelation(&self, lag: usize) -> f64 {
        let (mut num, mut den) = (0.0, 0.0);
        for r in &self.residual {
            num += r.iter().zip(r.iter().skip(lag)).map(|(a, b)| a * b).sum::<f64>();
            den += r.iter().map(|x| x * x).sum::<f64>();
        }
        if den > 0.0 { num / den } else { 0.0 }
    }

    /// Effective number of independent residual rows, N·(1 − ρ)/(1 + ρ), ρ the lag-1
    /// autocorrelation of the residual rows clamped to [0, 0.99] (the variance of the mean of
    /// an AR(1) sequence; a negative ρ is not credited with more rows than N).
    pub fn effective_rows(&self) -> f64 {
        let rho = self.residual_autocorrelation(1).clamp(0.0, 0.99);
        self.n as f64 * (1.0 - rho) / (1.0 + rho)
    }

    /// √(N / N_eff) (N_eff from [`Self::effective_rows`], at least 1): the factor a standard
    /// error from this fit's covariance is inflated by when the residual is correlated.
    pub fn se_inflation(&self) -> f64 {
        (self.n as f64 / self.effective_rows().max(1.0)).sqrt()
    }
}

/// One axle's model columns, each zero outside its response's reach (one run per signal).
struct Columns {
    /// Per amplitude group and load term: the model column over all signals.
    cols: Vec<SparseCol>,
    /// The same columns' ∂/∂τ (empty without derivatives).
    dtau: Vec<SparseCol>,
    /// The same columns' ∂/∂v (empty without derivatives).
    dv: Vec<SparseCol>,
    /// The same columns' ∂/∂a (empty without derivatives or when a is not fitted).
    da: Vec<SparseCol>,
}

/// Which derivative columns an axle's columns carry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Derivs {
    None,
    /// ∂/∂τ and ∂/∂v.
    TauSpeed,
    /// ∂/∂τ, ∂/∂v and ∂/∂a.
    All,
}

/// The runs of one signal's columns to fill, each indexed by column − first column.
struct Runs<'c> {
    cols: Vec<&'c mut [f64]>,
    dtau: Vec<&'c mut [f64]>,
    dv: Vec<&'c mut [f64]>,
    da: Vec<&'c mut [f64]>,
}

impl Columns {
    /// `nc` empty columns, with the derivative columns `derivs`.
    fn new(nc: usize, derivs: Derivs) -> Self {
        let nd = if derivs == Derivs::None { 0 } else { nc };
        let na = if derivs == Derivs::All { nc } else { 0 };
        Columns {
            cols: vec![SparseCol::new(); nc],
            dtau: vec![SparseCol::new(); nd],
            dv: vec![SparseCol::new(); nd],
            da: vec![SparseCol::new(); na],
        }
    }

    /// Appends a run of `len` rows from `row` to columns `cs` (and their derivatives) and
    /// returns the new runs to fill (the derivatives' empty where the columns have none).
    fn push_runs(&mut self, cs: std::ops::Range<usize>, row: usize, len: usize) -> Runs<'_> {
        fn run(v: &mut [SparseCol], row: usize, len: usize) -> Vec<&mut [f64]> {
            v.iter_mut().map(|c| c.push_run(row, len)).collect()
        }
        let ds = if self.dtau.is_empty() { 0..0 } else { cs.clone() };
        let das = if self.da.is_empty() { 0..0 } else { cs.clone() };
        Runs {
            cols: run(&mut self.cols[cs], row, len),
            dtau: run(&mut self.dtau[ds.clone()], row, len),
            dv: run(&mut self.dv[ds], row, len),
            da: run(&mut self.da[das], row, len),
        }
    }
}

struct Fixed {
    /// The signals stacked.
    y: DVector<f64>,
    /// Per-signal baseline polynomial columns (one run: their signal).
    baseline: Vec<SparseCol>,
    /// For each vehicle that is not free, its axles' columns (they do not change within the
    /// fit: the interferers, most of the columns of a busy window); `None` for free ones.
    held: Vec<Option<Vec<SparseCol>>>,
    /// Index of each vehicle's first held column among the static columns (the held ones,
    /// vehicle by vehicle, then the baseline ones).
    held_start: Vec<usize>,
    /// Dot products of the static columns with each other (unscaled): constant in the fit.
    static_gram: DMatrix<f64>,
    /// Dot products of the static columns with `y`.
    static_ty: Vec<f64>,
    /// Norms of the static columns.
    static_norms: Vec<f64>,
}

struct Eval<'f> {
    alpha: DVector<f64>,
    resid: DVector<f64>,
    /// The kept model columns (unscaled; `scale` makes them unit columns).
    cols: Vec<Cow<'f, SparseCol>>,
    /// 1 / norm of each kept column.
    scale: Vec<f64>,
    /// Index of each kept column among all the model's columns.
    keep: Vec<usize>,
    /// Cholesky factor of the unit columns' Gram matrix.
    chol: nalgebra::linalg::Cholesky<f64, nalgebra::Dyn>,
    rss: f64,
    /// For each vehicle, each axle: (first column index, passage time τ).
    axle_cols: Vec<Vec<(usize, f64)>>,
    /// ∂/∂τ, ∂/∂v and ∂/∂a (empty unless a is fitted) of the columns of each axle of the free
    /// vehicles, vehicle by vehicle: computed with the columns (the same sweep), for the
    /// Jacobian at this point.
    derivs: Vec<[Vec<SparseCol>; 3]>,
}

impl Eval<'_> {
    /// R⁻¹ (unit columns Φ̃ = Q·R, R = Lᵀ) with its rows scaled back to Φ's amplitudes and
    /// placed at the model's column indices (one row per amplitude, zero for the columns left
    /// out): the amplitudes' covariance is σ̂²·R⁻¹R⁻ᵀ.
    fn rinv(&self) -> Option<DMatrix<f64>> {
        let (m, mk) = (self.alpha.len(), self.keep.len());
        let rinv_s =
            self.chol.l().transpose().solve_upper_triangular(&DMatrix::identity(mk, mk))?;
        let mut rinv = DMatrix::<f64>::zeros(m, mk);
        for (c, &kc) in self.keep.iter().enumerate() {
            rinv.set_row(kc, &(rinv_s.row(c) * self.scale[c]));
        }
        Some(rinv)
    }
}

impl Problem<'_> {
    fn len(&self) -> usize {
        self.signals.first().map_or(0, Vec::len)
    }

    fn rows(&self) -> usize {
        self.len() * self.signals.len()
    }

    fn n_lin(&self, vehicles: &[VehicleModel]) -> usize {
        let axles: usize = vehicles.iter().map(|v| v.taus.len()).sum();
        axles * self.per_axle()
            + self.signals.len()
                * (self.baseline_terms + Oscillation::columns_per_signal(self.oscillation.as_ref()))
    }

    /// Load terms per group.
    fn terms(&self) -> usize {
        match self.spline {
            Some((n, _)) => n + 3,
            None => self.load_order + 1,
        }
    }

    /// Linear parameters per axle.
    pub(crate) fn per_axle(&self) -> usize {
        self.groups.len() * self.terms()
    }

    /// Weights turning an axle's coefficients into its mean load amplitude.
    fn amp_weights(&self) -> Vec<f64> {
        let (ng, nt) = (self.groups.len(), self.terms());
        let nl = ng.saturating_sub(self.n_nuisance).max(1);
        let mut w = vec![0.0; ng * nt];
        for g in 0..nl.min(ng) {
            match self.spline {
                Some(_) => (0..nt).for_each(|k| w[g * nt + k] = 1.0 / (nl * nt) as f64),
                None => w[g * nt] = 1.0 / nl as f64,
            }
        }
        w
    }

    /// Window times (s) at which an axle moving as `m`, past s_ref at `tau`, enters and leaves
    /// the support `(a, b)` (travel positions, m) of a response (±∞ where it never does).
    fn reach(&self, m: &AxleMotion, tau: f64, (a, b): (f64, f64)) -> (f64, f64) {
        (tau + m.time_to(a - self.s_ref), tau + m.time_to(b - self.s_ref))
    }

    /// The model columns of one axle (of a vehicle moving as `m`, passing s_ref at `tau`) and
    /// their derivatives `derivs` (only the Jacobian needs them).
    fn axle_columns(&self, m: &AxleMotion, tau: f64, derivs: Derivs) -> Columns {
        if self.block > 1 {
            return self.axle_block_columns(m, tau, derivs);
        }
        let t_len = self.len();
        let np = self.load_order + 1;
        let nt = self.terms();
        let with_d = derivs != Derivs::None;
        let with_a = derivs == Derivs::All;
        let mut out = Columns::new(self.per_axle(), derivs);
        for (g, group) in self.groups.iter().enumerate() {
            for (j, r) in group.iter().enumerate() {
                if r.is_zero() {
                    continue;
                }
                let (ta, tb) = self.reach(m, tau, r.support());
                let ia = (((ta - self.t0) * self.fs).floor().max(0.0)) as usize;
                let ib = ((((tb - self.t0) * self.fs).ceil() + 1.0).max(0.0) as usize).min(t_len);
                if ia >= ib {
                    continue;
                }
                let mut runs = out.push_runs(g * nt..(g + 1) * nt, j * t_len + ia, ib - ia);
                let mut hint = 0;
                for idx in ia..ib {
                    let t = self.t0 + idx as f64 / self.fs;
                    let dt = t - tau;
                    let (d, [d_tau, d_v, d_a]) = m.travel_with_derivatives(dt);
                    let (val, slope) = r.eval_sweep(self.s_ref + d, &mut hint);
                    if val == 0.0 && slope == 0.0 {
                        continue;
                    }
                    let i = idx - ia;
                    if let Some((nseg, (sa, sb))) = self.spline {
                        let scale = nseg as f64 / (sb - sa);
                        let u = (self.s_ref + d - sa) * scale;
                        for k in 0..nt {
                            let (b, db) = cubic_bspline(u - k as f64 + 3.0);
                            if b == 0.0 && db == 0.0 {
                                continue;
                            }
                            let gval = val * b;
                            let gder = slope * b + val * db * scale; // d/ds
                            runs.cols[k][i] = gval;
                            if with_d {
                                runs.dtau[k][i] = gder * d_tau;
                                runs.dv[k][i] = gder * d_v;
                            }
                            if with_a {
                                runs.da[k][i] = gder * d_a;
                            }
                        }
                        continue;
                    }
                    let u = dt / self.t_c;
                    let mut up = 1.0; // u^p
                    let mut upm1 = 0.0; // u^(p-1)
                    for p in 0..np {
                        runs.cols[p][i] = val * up;
                        if with_d {
                            runs.dtau[p][i] = slope * d_tau * up - val * p as f64 * upm1 / self.t_c;
                            runs.dv[p][i] = slope * d_v * up;
                        }
                        if with_a {
                            runs.da[p][i] = slope * d_a * up;
                        }
                        upm1 = up;
                        up *= u;
                    }
                }
            }
        }
        if let Some(lp) = self.lowpass {
            for c in out.cols.iter_mut().chain(&mut out.dtau).chain(&mut out.dv).chain(&mut out.da)
            {
                filter_runs(lp, c, t_len);
            }
        }
        out
    }

    /// [`Self::axle_columns`] for rows that are block means: with F the antiderivative of R in
    /// s, block edges t_b, t_{b+1} and the travel positions s_x = s_ref + d(t_x − τ) there,
    /// A = (F(s_{b+1}) − F(s_b)) / (s_{b+1} − s_b) and, for each parameter θ,
    /// ∂A/∂θ = (R(s_{b+1})·∂s_{b+1}/∂θ − R(s_b)·∂s_b/∂θ − A·(∂s_{b+1}/∂θ − ∂s_b/∂θ))
    /// / (s_{b+1} − s_b). At constant speed s_{b+1} − s_b = vΔ and A is the exact mean over
    /// the block; with an acceleration it is the mean over the block's travel, which differs
    /// from the time mean by the relative change of speed within a block (a·Δ/v, ~1e-3 at
    /// 1.5 m/s², Δ = 16 ms, 20 m/s). (The mean of D samples of a linear piece equals its mean
    /// over the D sample periods centred on them, so the edges sit half a sample before each
    /// block's first sample.) A block over which the vehicle stands still reads R there.
    fn axle_block_columns(&self, m: &AxleMotion, tau: f64, derivs: Derivs) -> Columns {
        let t_len = self.len();
        let mut out = Columns::new(self.per_axle(), derivs);
        let with_d = derivs != Derivs::None;
        let with_a = derivs == Derivs::All;
        let d = self.block as f64;
        let edge = |b: usize| self.t0 + (b as f64 * d - 0.5) / self.fs;
        // At constant speed (and no ∂/∂a wanted) every block's travel is v·Δ: one reciprocal
        // for all rows, and the derivatives in their constant-speed form.
        let const_inv_span = (m.a == 0.0 && !with_a).then(|| self.fs / (m.v * d));
        for (g, group) in self.groups.iter().enumerate() {
            let c = g * self.terms();
            // The last signal whose run was built (a multiple of it is then copied).
            let mut last_built = None;
            for (j, r) in group.iter().enumerate() {
                if r.is_zero() {
                    continue;
                }
                let (ta, tb) = self.reach(m, tau, r.support());
                let ia = (((ta - self.t0) * self.fs + 0.5) / d).floor().max(0.0) as usize;
                let ib =
                    ((((tb - self.t0) * self.fs + 0.5) / d).ceil().max(0.0) as usize).min(t_len);
                if ia >= ib {
                    continue;
                }
                let after_built = j.checked_sub(1).is_some_and(|p| last_built == Some(p));
                last_built = Some(j);
                // The same support, so the same rows: the previous signal's runs scaled.
                let multiple = self.multiples.get(g).and_then(|m| m.get(j).copied().flatten());
                if let Some(k) = multiple.filter(|_| after_built) {
                    let row = j * t_len + ia;
                    out.cols[c].push_scaled_last(row, k);
                    for v in [&mut out.dtau, &mut out.dv, &mut out.da] {
                        if let Some(col) = v.get_mut(c) {
                            col.push_scaled_last(row, k);
                        }
                    }
                    continue;
                }
                let mut runs = out.push_runs(c..c + 1, j * t_len + ia, ib - ia);
                let mut hint = 0;
                // At a block edge t: the travel (m), the time since the passage, F and R.
                let at = |t: f64, hint: &mut usize| {
                    let dt = t - tau;
                    let x = m.travel(dt);
                    let (f, r) = r.integral_sweep(self.s_ref + x, hint);
                    (x, dt, f, r)
                };
                let mut prev = at(edge(ia), &mut hint);
                for idx in ia..ib {
                    let next = at(edge(idx + 1), &mut hint);
                    let (x0, dt0, f0, r0) = prev;
                    let (x1, dt1, f1, r1) = next;
                    prev = next;
                    let i = idx - ia;
                    if let Some(inv) = const_inv_span {
                        // ∂s/∂τ = −v at both edges, ∂s/∂v = t − τ.
                        let val = (f1 - f0) * inv;
                        runs.cols[0][i] = val;
                        if with_d {
                            runs.dtau[0][i] = (r0 - r1) * m.v * inv;
                            runs.dv[0][i] = (r1 * dt1 - r0 * dt0 - val * (dt1 - dt0)) * inv;
                        }
                        continue;
                    }
                    let span = x1 - x0;
                    if span.abs() <= 1e-12 * (x0.abs() + x1.abs()).max(1e-9) {
                        runs.cols[0][i] = r0;
                        continue;
                    }
                    let inv = 1.0 / span;
                    let val = (f1 - f0) * inv;
                    runs.cols[0][i] = val;
                    if with_d {
                        // Each inner edge's travel derivatives are computed for both blocks it
                        // bounds: carrying them in `at` cost the constant-speed default 0.6 %
                        // of identify's instructions, this only the acceleration fit.
                        let ds0 = m.travel_with_derivatives(dt0).1;
                        let ds1 = m.travel_with_derivatives(dt1).1;
                        let der =
                            |k: usize| (r1 * ds1[k] - r0 * ds0[k] - val * (ds1[k] - ds0[k])) * inv;
                        runs.dtau[0][i] = der(0);
                        runs.dv[0][i] = der(1);
                        if with_a {
                            runs.da[0][i] = der(2);
                        }
                    }
                }
            }
        }
        out
    }

    /// What does not change within a fit of `vehicles`: the stacked data, the baseline
    /// columns and the columns of the vehicles that are not free.
    fn fixed(&self, vehicles: &[VehicleModel]) -> Fixed {
        let (n, t_len) = (self.rows(), self.len());
        let y = DVector::from_iterator(n, self.signals.iter().flatten().copied());
        let mut baseline = Vec::new();
        // cos and sin of 2πf·t at the rows' centre times, by rotation (one complex product
        // per row, the same for every signal).
        let waves = self.oscillation.as_ref().map_or((Vec::new(), Vec::new()), |o| {
            let (d, fs) = (self.block as f64, self.fs);
            let step = 2.0 * std::f64::consts::PI * o.freq_hz * d / fs;
            let start = 2.0 * std::f64::consts::PI * o.freq_hz * 0.5 * (d - 1.0) / fs;
            let (c1, s1) = (step.cos(), step.sin());
            let (mut c, mut s) = (start.cos(), start.sin());
            let (mut cos, mut sin) = (Vec::with_capacity(t_len), Vec::with_capacity(t_len));
            for _ in 0..t_len {
                cos.push(c);
                sin.push(s);
                (c, s) = (c * c1 - s * s1, s * c1 + c * s1);
            }
            (cos, sin)
        });
        // u^q, u the row index mapped to [−1, 1]: the baseline polynomials and the vibration's
        // envelope, the same for every signal.
        let envelope_terms = self.oscillation.as_ref().map_or(0, |o| o.envelope_terms);
        let powers: Vec<Vec<f64>> = (0..self.baseline_terms.max(envelope_terms))
            .map(|q| {
                (0..t_len)
                    .map(|idx| (2.0 * idx as f64 / (t_len.max(2) - 1) as f64 - 1.0).powi(q as i32))
                    .collect()
            })
            .collect();
        let mut push = |j: usize, values: &mut dyn Iterator<Item = f64>| {
            let mut c = SparseCol::new();
            c.push_run(j * t_len, t_len).iter_mut().zip(values).for_each(|(x, v)| *x = v);
            baseline.push(c);
        };
        for j in 0..self.signals.len() {
            for u_q in &powers[..self.baseline_terms] {
                push(j, &mut u_q.iter().copied());
            }
            for u_q in &powers[..envelope_terms] {
                for wave in [&waves.0, &waves.1] {
                    push(j, &mut u_q.iter().zip(wave).map(|(u, w)| u * w));
                }
            }
        }
        let held: Vec<Option<Vec<SparseCol>>> = vehicles
            .iter()
            .map(|veh| {
                (!veh.free).then(|| {
                    (0..veh.taus.len())
                        .flat_map(|i| {
                            self.axle_columns(&veh.axle_motion(i), veh.taus[i], Derivs::None).cols
                        })
                        .collect()
                })
            })
            .collect();
        let mut held_start = Vec::with_capacity(held.len());
        let mut statics: Vec<&SparseCol> = Vec::new();
        for h in &held {
            held_start.push(statics.len());
            statics.extend(h.iter().flatten());
        }
        statics.extend(&baseline);
        let ns = statics.len();
        let mut static_gram = DMatrix::<f64>::zeros(ns, ns);
        for a in 0..ns {
            for b in 0..=a {
                let g = statics[a].dot(statics[b]);
                static_gram[(a, b)] = g;
                static_gram[(b, a)] = g;
            }
        }
        let static_ty = statics.iter().map(|c| c.dot_dense(y.as_slice())).collect();
        let static_norms = statics.iter().map(|c| c.norm_squared().sqrt()).collect();
        Fixed { y, baseline, held, held_start, static_gram, static_ty, static_norms }
    }

    fn evaluate<'f>(&self, vehicles: &[VehicleModel], fixed: &'f Fixed) -> Option<Eval<'f>> {
        let n = self.rows();
        let m = self.n_lin(vehicles);
        if m == 0 || m >= n {
            return None;
        }
        // A vehicle whose acceleration would stop an axle before or at its own passage has
        // left the model's domain.
        let v_min = self.v_bounds.0;
        if vehicles.iter().any(|veh| {
            veh.a != 0.0
                && (0..veh.taus.len())
                    .any(|i| veh.axle_motion(i).v.is_nan() || veh.axle_motion(i).v < v_min)
        }) {
            return None;
        }
        let mut columns: Vec<Cow<'f, SparseCol>> = Vec::with_capacity(m);
        // Index of each static column (held or baseline) among `fixed`'s static columns.
        let mut src: Vec<Option<usize>> = Vec::with_capacity(m);
        let mut axle_cols = Vec::new();
        // Columns of fixed vehicles (interferers): the ones that may be given up below.
        let mut of_fixed: Vec<bool> = Vec::with_capacity(m);
        let mut derivs = Vec::new();
        let pa = self.per_axle();
        for (k, veh) in vehicles.iter().enumerate() {
            let mut per = Vec::new();
            // Held iff not free: `fixed` was built from these vehicles, and a step moves only
            // the free ones.
            let held = fixed.held.get(k).and_then(Option::as_ref);
            for (i, &tau) in veh.taus.iter().enumerate() {
                per.push((columns.len(), tau));
                match held {
                    Some(h) => {
                        columns.extend(h[i * pa..(i + 1) * pa].iter().map(Cow::Borrowed));
                        let s0 = fixed.held_start[k] + i * pa;
                        src.extend((s0..s0 + pa).map(Some));
                    }
                    None => {
                        let want = match (veh.free, veh.accel_free) {
                            (false, _) => Derivs::None,
                            (true, false) => Derivs::TauSpeed,
                            (true, true) => Derivs::All,
                        };
                        let c = self.axle_columns(&veh.axle_motion(i), tau, want);
                        src.extend(std::iter::repeat_n(None, c.cols.len()));
                        columns.extend(c.cols.into_iter().map(Cow::Owned));
                        if veh.free {
                            derivs.push([c.dtau, c.dv, c.da]);
                        }
                    }
                }
                of_fixed.extend(std::iter::repeat_n(!veh.free, pa));
            }
            axle_cols.push(per);
        }
        let b0 = fixed.static_ty.len() - fixed.baseline.len();
        src.extend((b0..b0 + fixed.baseline.len()).map(Some));
        columns.extend(fixed.baseline.iter().map(Cow::Borrowed));
        of_fixed.resize(m, false);
        let y = &fixed.y;
        // Columns that vanish on this crop (an interferer outside it) carry no information:
        // they are left out and their amplitudes are zero.
        let norms: Vec<f64> = columns
            .iter()
            .zip(&src)
            .map(|(c, s)| s.map_or_else(|| c.norm_squared().sqrt(), |i| fixed.static_norms[i]))
            .collect();
        let nmax = norms.iter().fold(0.0, |a: f64, b| a.max(*b));
        let mut keep: Vec<usize> = (0..m).filter(|&c| norms[c] > 1e-12 * nmax).collect();
        if keep.is_empty() || keep.len() >= n {
            return None;
        }
        // Normal equations with column scaling: Φ̃ = Φ·S (unit columns), G = Φ̃ᵀΦ̃ = L·Lᵀ.
        // Cheaper than a Householder QR of the tall Φ by a factor of ~4 and no explicit Q, and
        // G's entries are the overlaps of local columns (`SparseCol::dot`); the columns are
        // smooth, local responses, and a pivot below MIN_PIVOT of the largest (a condition
        // number of Φ̃ above ~1e7) is refused as singular, as the QR refused 1e-9.
        let factor = |keep: &[usize]| {
            let k = keep.len();
            let mut gram = DMatrix::<f64>::zeros(k, k);
            for a in 0..k {
                let sa = 1.0 / norms[keep[a]];
                for b in 0..=a {
                    let dot = match (src[keep[a]], src[keep[b]]) {
                        (Some(i), Some(j)) => fixed.static_gram[(i, j)],
                        _ => columns[keep[a]].dot(&columns[keep[b]]),
                    };
                    let g = dot * sa / norms[keep[b]];
                    gram[(a, b)] = g;
                    gram[(b, a)] = g;
                }
            }
            let chol = gram.cholesky()?;
            let l = chol.l();
            let dmax = (0..k).map(|i| l[(i, i)].abs()).fold(0.0, f64::max);
            let ok = dmax.is_finite()
                && dmax > 0.0
                && (0..k).all(|i| l[(i, i)].abs() >= MIN_PIVOT * dmax);
            ok.then_some(chol)
        };
        let mut chol = factor(&keep);
        if chol.is_none() && keep.iter().any(|&c| of_fixed[c]) {
            // An interferer that barely reaches into the crop has its per-VSSB columns on the
            // same few edge rows: nearly collinear, and the fit of the vehicle being fitted
            // would be refused for it. Its dependent columns are given up instead.
            let mut phis = DMatrix::<f64>::zeros(n, keep.len());
            for (c, &kc) in keep.iter().enumerate() {
                let sc = 1.0 / norms[kc];
                let d = columns[kc].to_dense(n);
                phis.column_mut(c).iter_mut().zip(d).for_each(|(p, x)| *p = x * sc);
            }
            keep = independent_columns(&phis, &keep, &of_fixed)?;
            chol = factor(&keep);
        }
        let chol = chol?;
        let scale: Vec<f64> = keep.iter().map(|&c| 1.0 / norms[c]).collect();
        let rhs = DVector::from_iterator(
            keep.len(),
            keep.iter().zip(&scale).map(|(&c, sc)| {
                src[c].map_or_else(|| columns[c].dot_dense(y.as_slice()), |i| fixed.static_ty[i])
                    * sc
            }),
        );
        // `keep` is increasing: the kept columns in order.
        let mut kept = keep.iter().peekable();
        let cols: Vec<Cow<'f, SparseCol>> = columns
            .into_iter()
            .enumerate()
            .filter_map(|(c, col)| kept.next_if_eq(&&c).map(|_| col))
            .collect();
        let alpha_s = chol.solve(&rhs);
        let mut alpha = DVector::<f64>::zeros(m);
        let mut resid = y.clone();
        for (c, &kc) in keep.iter().enumerate() {
            alpha[kc] = alpha_s[c] * scale[c];
            cols[c].axpy_into(-alpha[kc], resid.as_mut_slice());
        }
        let rss = resid.norm_squared();
        Some(Eval { alpha, resid, cols, scale, keep, chol, rss, axle_cols, derivs })
    }

    fn free_count(vehicles: &[VehicleModel]) -> usize {
        vehicles.iter().map(VehicleModel::n_theta).sum()
    }

    fn jacobian(&self, vehicles: &[VehicleModel], ev: &Eval) -> DMatrix<f64> {
        let n = self.rows();
        let nt = Self::free_count(vehicles);
        let mut d = DMatrix::<f64>::zeros(n, nt);
        let np = self.per_axle();
        let mut k = 0;
        let mut derivs = ev.derivs.iter();
        for (veh, per) in vehicles.iter().zip(&ev.axle_cols) {
            if !veh.free {
                continue;
            }
            let kv = veh.speed_free.then_some(k);
            k += usize::from(veh.speed_free);
            let ka = veh.accel_free.then_some(k);
            k += usize::from(veh.accel_free);
            for &(first, _) in per {
                let Some([dtau, dv, da]) = derivs.next() else { break };
                let ds = d.as_mut_slice();
                for p in 0..np {
                    let a = ev.alpha[first + p];
                    if let Some(kv) = kv {
                        dv[p].axpy_into(a, &mut ds[kv * n..(kv + 1) * n]);
                    }
                    if let (Some(ka), Some(dap)) = (ka, da.get(p)) {
                        dap.axpy_into(a, &mut ds[ka * n..(ka + 1) * n]);
                    }
                    dtau[p].axpy_into(a, &mut ds[k * n..(k + 1) * n]);
                }
                k += 1;
            }
        }
        // P⊥·D = D − Φ̃·G⁻¹·Φ̃ᵀ·D, with Φ̃ᵀ·D and Φ̃·C over the columns' runs.
        let mk = ev.cols.len();
        let mut ptd = DMatrix::<f64>::zeros(mk, nt);
        for k in 0..nt {
            let dk = &d.as_slice()[k * n..(k + 1) * n];
            for (c, col) in ev.cols.iter().enumerate() {
                ptd[(c, k)] = col.dot_dense(dk) * ev.scale[c];
            }
        }
        let coef = ev.chol.solve(&ptd);
        let ds = d.as_mut_slice();
        for k in 0..nt {
            let dk = &mut ds[k * n..(k + 1) * n];
            for (c, col) in ev.cols.iter().enumerate() {
                col.axpy_into(-coef[(c, k)] * ev.scale[c], dk);
            }
        }
        -d
    }

    fn apply_step(&self, vehicles: &[VehicleModel], step: &DVector<f64>) -> Vec<VehicleModel> {
        let mut out = vehicles.to_vec();
        let mut k = 0;
        for veh in out.iter_mut().filter(|v| v.free) {
            if veh.speed_free {
                veh.v = (veh.v + step[k]).clamp(self.v_bounds.0, self.v_bounds.1);
                k += 1;
            }
            if veh.accel_free {
                veh.a = (veh.a + step[k]).clamp(-self.a_max, self.a_max);
                k += 1;
            }
            for t in veh.taus.iter_mut() {
                *t += step[k];
                k += 1;
            }
        }
        out
    }

    /// Fits from the initial `vehicles`; `None` if the model is singular at the start.
    pub fn fit(&self, vehicles: &[VehicleModel]) -> Option<FitResult> {
        if self.block == 0
            || (self.block > 1
                && (self.load_order > 0 || self.spline.is_some() || self.lowpass.is_some()))
        {
            return None;
        }
        let mut cur = vehicles.to_vec();
        let fixed = self.fixed(vehicles);
        let mut ev = self.evaluate(&cur, &fixed)?;
        let nt = Self::free_count(&cur);
        let mut lambda = 1e-3;
        let mut jtj = DMatrix::<f64>::zeros(nt, nt);
        if nt > 0 {
            for _ in 0..self.max_iterations {
                let j = self.jacobian(&cur, &ev);
                jtj = j.transpose() * &j;
                let g = j.transpose() * &ev.resid;
                let mut improved = false;
                while lambda < 1e12 {
                    let mut a = jtj.clone();
                    for i in 0..nt {
                        a[(i, i)] += lambda * jtj[(i, i)].max(1e-30);
                    }
                    let Some(step) = a.cholesky().map(|c| c.solve(&(-&g))) else {
                        lambda *= 10.0;
                        continue;
                    };
                    let cand = self.apply_step(&cur, &step);
                    match self.evaluate(&cand, &fixed) {
                        Some(e) if e.rss < ev.rss => {
                            let rel = (ev.rss - e.rss) / ev.rss.max(1e-300);
                            cur = cand;
                            ev = e;
                            lambda = (lambda / 3.0).max(1e-9);
                            improved = rel > self.rel_tolerance;
                            break;
                        }
                        _ => lambda *= 4.0,
                    }
                }
                if !improved {
                    break;
                }
            }
            let j = self.jacobian(&cur, &ev);
            jtj = j.transpose() * &j;
        }
        let n = self.rows();
        let n_params = self.n_lin(&cur) + nt;
        let sigma2 = ev.rss / (n.saturating_sub(n_params)).max(1) as f64;
        let cov_t = if nt > 0 { jtj.try_inverse() } else { Some(DMatrix::zeros(0, 0)) };
        let mut amplitudes = Vec::new();
        let mut amplitude_se = Vec::new();
        let mut v_se = Vec::new();
        let mut a_se = Vec::new();
        let mut tau_se = Vec::new();
        let mut k = 0;
        let rinv = ev.rinv()?;
        for (veh, per) in cur.iter().zip(&ev.axle_cols) {
            // Mean load amplitude of each axle, and its standard error.
            let w = self.amp_weights();
            amplitudes.push(
                per.iter()
                    .map(|(c, _)| w.iter().enumerate().map(|(k, wk)| wk * ev.alpha[c + k]).sum())
                    .collect(),
            );
            amplitude_se.push(
                per.iter()
                    .map(|(c, _)| {
                        let mut row = DVector::<f64>::zeros(rinv.ncols());
                        for (k, wk) in w.iter().enumerate() {
                            if *wk != 0.0 {
                                row += rinv.row(c + k).transpose() * *wk;
                            }
                        }
                        (sigma2 * row.norm_squared()).sqrt()
                    })
                    .collect(),
            );
            if veh.free {
                let se = |i: usize| {
                    cov_t.as_ref().map_or(f64::INFINITY, |c| (sigma2 * c[(i, i)].max(0.0)).sqrt())
                };
                let sv = usize::from(veh.speed_free);
                let sa = usize::from(veh.accel_free);
                v_se.push(if veh.speed_free { se(k) } else { 0.0 });
                a_se.push(if veh.accel_free { se(k + sv) } else { 0.0 });
                tau_se.push((0..veh.taus.len()).map(|i| se(k + sv + sa + i)).collect());
                k += veh.n_theta();
            } else {
                v_se.push(0.0);
                a_se.push(0.0);
                tau_se.push(vec![0.0; veh.taus.len()]);
            }
        }
        let t_len = self.len();
        let residual = (0..self.signals.len())
            .map(|j| ev.resid.as_slice()[j * t_len..(j + 1) * t_len].to_vec())
            .collect();
        let d = self.block as f64;
        let tss: f64 = self.signals.iter().flatten().map(|v| v * v).sum();
        Some(FitResult {
            vehicles: cur,
            amplitudes,
            amplitude_se,
            v_se,
            a_se,
            tau_se,
            rss: ev.rss,
            n,
            n_params,
            tss,
            residual,
            t0: self.t0,
            row_rate_hz: self.fs / d,
            block: self.block,
        })
    }
}

/// [`Problem::multiples`] of amplitude groups `groups`: for each group and signal j, the
/// factor c with response j = c·response j − 1 ([`Pwl::multiple_of`]), `None` for the first
/// signal and where it is not such a multiple.
pub fn shape_multiples(groups: &[Vec<Pwl>]) -> Vec<Vec<Option<f64>>> {
    groups
        .iter()
        .map(|g| {
            (0..g.len()).map(|j| j.checked_sub(1).and_then(|p| g[j].multiple_of(&g[p]))).collect()
        })
        .collect()
}

/// The fit with one more axle, as [`Problem::scan_added_axle`] gives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AddedAxle {
    /// Residual sum of squares with the axle.
    pub rss: f64,
    /// The added axle's mean load amplitude (as [`FitResult::amplitudes`]).
    pub amplitude: f64,
}

impl Problem<'_> {
    /// `search`'s answer, given the fits of `vehicles` (all held: none free) with one more
    /// axle of vehicle `k` at any passage time it asks for, without refitting the rest (the
    /// base fit is made once for all of them): by Frisch–Waugh–Lovell, with Φ the
    /// base fit's columns, r its residual and X the new axle's columns, the added axle's
    /// coefficients are β = (XᵀP⊥X)⁻¹Xᵀr and RSS₊ = RSS − (Xᵀr)ᵀβ, P⊥X = X − Φ̃G⁻¹Φ̃ᵀX from
    /// the base fit's Cholesky factor. Each candidate costs its own columns and their overlaps
    /// with the base's, not a fit. `None` for a candidate whose columns vanish on the rows or
    /// that the base's columns nearly span (the pivot test of the fit); the whole answer
    /// `None` when the base fit fails or a vehicle is free. The base fit's own decisions
    /// (columns it gives up) are kept, so a candidate's full fit ([`Self::fit`]) can differ
    /// where it would have made others.
    pub fn scan_added_axle<R>(
        &self,
        vehicles: &[VehicleModel],
        k: usize,
        search: impl FnOnce(&dyn Fn(f64) -> Option<AddedAxle>) -> R,
    ) -> Option<R> {
        let veh = vehicles.get(k)?;
        if vehicles.iter().any(|v| v.free) {
            return None;
        }
        let fixed = self.fixed(vehicles);
        let ev = self.evaluate(vehicles, &fixed)?;
        let (n, pa) = (self.rows(), self.per_axle());
        if self.n_lin(vehicles) + pa >= n {
            return Some(search(&|_| None));
        }
        let l = ev.chol.l();
        let dmax = (0..l.nrows()).map(|i| l[(i, i)].abs()).fold(0.0, f64::max);
        let nmax = ev.cols.iter().map(|c| c.norm_squared().sqrt()).fold(0.0, f64::max);
        let w = self.amp_weights();
        let one = |tau: f64| -> Option<AddedAxle> {
            let x = self.axle_columns(&veh.trajectory().axle(tau), tau, Derivs::None).cols;
            let norms: Vec<f64> = x.iter().map(|c| c.norm_squared().sqrt()).collect();
            // The columns the full fit would keep (it leaves out vanishing ones).
            let q: Vec<usize> = (0..pa).filter(|&i| norms[i] > 1e-12 * nmax).collect();
            if q.is_empty() {
                return None;
            }
            let nq = q.len();
            // Z = L⁻¹·Φ̃ᵀX̃ (unit columns), C = X̃ᵀX̃ − ZᵀZ = X̃ᵀP⊥X̃.
            let mut p = DMatrix::<f64>::zeros(ev.cols.len(), nq);
            for (c, col) in ev.cols.iter().enumerate() {
                for (b, &i) in q.iter().enumerate() {
                    p[(c, b)] = col.dot(&x[i]) * ev.scale[c] / norms[i];
                }
            }
            let z = l.solve_lower_triangular(&p)?;
            let mut cm = DMatrix::<f64>::zeros(nq, nq);
            for a in 0..nq {
                for b in 0..=a {
                    let xx = x[q[a]].dot(&x[q[b]]) / (norms[q[a]] * norms[q[b]]);
                    let v = xx - z.column(a).dot(&z.column(b));
                    cm[(a, b)] = v;
                    cm[(b, a)] = v;
                }
            }
            let chol = cm.cholesky()?;
            let lc = chol.l();
            let dm = (0..nq).map(|i| lc[(i, i)].abs()).fold(dmax, f64::max);
            if !(0..nq).all(|i| lc[(i, i)].abs() >= MIN_PIVOT * dm) {
                return None;
            }
            let b = DVector::from_iterator(
                nq,
                q.iter().map(|&i| x[i].dot_dense(ev.resid.as_slice()) / norms[i]),
            );
            let beta = chol.solve(&b);
            let rss = (ev.rss - b.dot(&beta)).max(0.0);
            let amplitude = q.iter().zip(beta.iter()).map(|(&i, bi)| w[i] * bi / norms[i]).sum();
            Some(AddedAxle { rss, amplitude })
        };
        Some(search(&one))
    }
}

/// Uniform cubic B-spline on [0, 4) and its derivative.
fn cubic_bspline(x: f64) -> (f64, f64) {
    if !(0.0..4.0).contains(&x) {
        return (0.0, 0.0);
    }
    if x < 1.0 {
        (x * x * x / 6.0, x * x / 2.0)
    } else if x < 2.0 {
        (
            (-3.0 * x * x * x + 12.0 * x * x - 12.0 * x + 4.0) / 6.0,
            (-9.0 * x * x + 24.0 * x - 12.0) / 6.0,
        )
    } else if x < 3.0 {
        (
            (3.0 * x * x * x - 24.0 * x * x + 60.0 * x - 44.0) / 6.0,
            (9.0 * x * x - 48.0 * x + 60.0) / 6.0,
        )
    } else {
        let y = 4.0 - x;
        (y * y * y / 6.0, -y * y / 2.0)
    }
}

/// Filters each run of `c` (one per signal of `t_len` rows) as the data were: the run is
/// spread over its whole signal first, as the filter's response is; a run the filter refuses
/// is kept as it is.
fn filter_runs(lp: &Lowpass, c: &mut SparseCol, t_len: usize) {
    let runs: Vec<(usize, Vec<f64>)> = c
        .runs()
        .map(|(row, v)| {
            if v.iter().all(|x| *x == 0.0) {
                return (row, v.to_vec());
            }
            let start = row - row % t_len;
            let mut block = vec![0.0; t_len];
            block[row - start..row - start + v.len()].copy_from_slice(v);
            match lp.apply(&block) {
                Ok(f) => (start, f),
                Err(_) => (row, v.to_vec()),
            }
        })
        .collect();
    c.replace_runs(runs);
}

/// Smallest pivot of the unit-column factor, relative to the largest, that is not singular.
const MIN_PIVOT: f64 = 1e-7;

/// Written out rather than nalgebra's QR: a Householder QR without pivoting stops reporting
/// the orthogonal residual of the columns after a dependent one, and the column-pivoted QR
/// does not keep the order (fitted columns first) that decides which column is given up.
///
/// Greedy Gram–Schmidt over the unit columns `phis` (model columns `keep`): the columns that
/// are not a fixed vehicle's are taken first, in order, then the fixed vehicles' ones; a
/// column whose part orthogonal to those taken is below [`MIN_PIVOT`] is dependent. `None`
/// when a column of a fitted vehicle or of the baseline is dependent (the model itself is
/// singular); otherwise the model columns to use, the dependent fixed ones left out.
fn independent_columns(
    phis: &DMatrix<f64>,
    keep: &[usize],
    of_fixed: &[bool],
) -> Option<Vec<usize>> {
    let order = (0..keep.len())
        .filter(|&c| !of_fixed[keep[c]])
        .chain((0..keep.len()).filter(|&c| of_fixed[keep[c]]));
    let mut basis: Vec<DVector<f64>> = Vec::new();
    let mut taken = Vec::new();
    for c in order {
        let mut q: DVector<f64> = phis.column(c).into_owned();
        // Twice: classical Gram–Schmidt re-orthogonalised is as accurate as the modified one.
        for _ in 0..2 {
            for b in &basis {
                let d = b.dot(&q);
                q.axpy(-d, b, 1.0);
            }
        }
        let r = q.norm();
        if r < MIN_PIVOT {
            if !of_fixed[keep[c]] {
                return None;
            }
            continue;
        }
        basis.push(q / r);
        taken.push(keep[c]);
    }
    taken.sort_unstable();
    Some(taken)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A problem of `signals` (every sample a row, s_ref = 10 m, one baseline constant per
    /// signal, no filter) with `oscillation`, fitted to convergence.
    fn problem<'a>(
        signals: &'a [Vec<f64>],
        groups: &'a [Vec<Pwl>],
        fs: f64,
        oscillation: Option<Oscillation>,
    ) -> Problem<'a> {
        Problem {
            fs,
            t0: 0.0,
            block: 1,
            signals,
            groups,
            multiples: shape_multiples(groups),
            n_nuisance: 0,
            lowpass: None,
            s_ref: 10.0,
            load_order: 0,
            spline: None,
            t_c: 1.0,
            baseline_terms: 1,
            oscillation,
            v_bounds: (1.0, 50.0),
            a_max: 4.0,
            max_iterations: 60,
            rel_tolerance: 1e-12,
        }
    }

    fn result_with(residual: Vec<Vec<f64>>) -> FitResult {
        let n = residual.iter().map(Vec::len).sum();
        let rss = residual.iter().flatten().map(|x| x * x).sum();
        FitResult {
            vehicles: Vec::new(),
            amplitudes: Vec::new(),
            amplitude_se: Vec::new(),
            v_se: Vec::new(),
            a_se: Vec::new(),
            tau_se: Vec::new(),
            rss,
            n,
            n_params: 3,
            tss: 100.0,
            residual,
            t0: 0.0,
            row_rate_hz: 100.0,
            block: 4,
        }
    }

    /// Every column derivative (∂/∂τ, ∂/∂v, ∂/∂a) of an accelerating axle against central
    /// differences of the columns themselves, on samples and on block means.
    #[test]
    fn axle_column_derivatives_match_central_differences_with_an_acceleration() {
        let r =
            Pwl::new(vec![8.0, 9.1, 10.0, 11.3, 12.0], vec![0.0, 0.7, 1.0, 0.4, 0.0]).expect("pwl");
        let groups = vec![vec![r]];
        let (fs, n) = (512.0, 512);
        for block in [1, 8] {
            let signals = vec![vec![0.0; n / block]];
            let rows = n / block;
            let p = Problem { block, max_iterations: 1, ..problem(&signals, &groups, fs, None) };
            let t_ref = 0.3;
            // ∂/∂τ and ∂/∂v as the fit of a constant-speed vehicle builds them (at a = 0 the
            // constant-speed form), ∂/∂a as that of a vehicle whose acceleration is fitted.
            let col = |v: f64, a: f64, tau: f64, d: usize| {
                let want = if d == 3 { Derivs::All } else { Derivs::TauSpeed };
                let c = p.axle_columns(&AxleMotion::new(v, a, tau, t_ref), tau, want);
                [&c.cols, &c.dtau, &c.dv, &c.da][d][0].to_dense(rows)
            };
            for a in [-1.2, 0.0] {
                let (v, tau) = (18.0, 0.4123);
                let h = 1e-6;
                let numeric = [
                    (col(v, a, tau + h, 0), col(v, a, tau - h, 0)),
                    (col(v + h, a, tau, 0), col(v - h, a, tau, 0)),
                    (col(v, a + h, tau, 0), col(v, a - h, tau, 0)),
                ];
                for (k, (up, down)) in numeric.iter().enumerate() {
                    let analytic = col(v, a, tau, k + 1);
                    let top = analytic.iter().fold(0.0, |m: f64, x| m.max(x.abs()));
                    assert!(top > 0.0, "block {block}, parameter {k}: empty derivative");
                    for (i, an) in analytic.iter().enumerate() {
                        let nu = (up[i] - down[i]) / (2.0 * h);
                        assert!(
                            (an - nu).abs() <= 1e-5 * top,
                            "block {block}, a {a}, parameter {k}, row {i}: {an} vs {nu}"
                        );
                    }
                }
            }
        }
    }

    /// Two axles on two signals with a vibration whose amplitude grows along the window:
    /// fitted with the vibration as a nuisance (its frequency given) the speed and times are
    /// exact and the residual vanishes; without it the static model misses them.
    #[test]
    fn a_vibration_fitted_as_a_nuisance_leaves_the_axles_exact() {
        let r1 = Pwl::new(vec![8.0, 10.0, 12.0], vec![0.0, 1.0, 0.0]).expect("pwl");
        let r2 = Pwl::new(vec![6.0, 10.0, 14.0], vec![0.0, 0.6, 0.0]).expect("pwl");
        let groups = vec![vec![r1, r2]];
        let (fs, n) = (256.0, 384);
        let (v, taus, loads) = (17.0, [0.55, 0.78], [3.0, 5.0]);
        let (f_vib, omega) = (5.9, 2.0 * std::f64::consts::PI * 5.9);
        let zero = vec![vec![0.0; n]; 2];
        let p0 = problem(&zero, &groups, fs, None);
        let mut data = vec![vec![0.0; n]; 2];
        for (tau, load) in taus.iter().zip(loads) {
            let c = p0.axle_columns(&AxleMotion::new(v, 0.0, *tau, 0.0), *tau, Derivs::None);
            let col = c.cols[0].to_dense(2 * n);
            for (j, sig) in data.iter_mut().enumerate() {
                for (k, x) in sig.iter_mut().enumerate() {
                    *x += load * col[j * n + k];
                }
            }
        }
        for (j, sig) in data.iter_mut().enumerate() {
            for (k, x) in sig.iter_mut().enumerate() {
                let t = k as f64 / fs;
                *x += (0.4 + 0.3 * t) * (1.0 + j as f64) * (omega * t + 0.7 * j as f64).cos();
            }
        }
        let start = [VehicleModel::free(16.2, vec![0.56, 0.77])];
        let osc = Oscillation { freq_hz: f_vib, envelope_terms: 2 };
        let with =
            problem(&data, &groups, fs, Some(osc)).fit(&start).expect("fit with the vibration");
        assert!((with.vehicles[0].v - v).abs() < 1e-6, "speed {}", with.vehicles[0].v);
        for (got, want) in with.vehicles[0].taus.iter().zip(taus) {
            assert!((got - want).abs() < 1e-7, "time {got} for {want}");
        }
        assert!(with.rss < 1e-12 * with.tss, "rss {} of {}", with.rss, with.tss);
        // Per signal: one baseline term and cos/sin × two envelope terms; one load per axle
        // (one amplitude group); speed and two times.
        assert_eq!(with.n_params, 2 * (1 + 4) + 2 + 3);
        let without = problem(&data, &groups, fs, None).fit(&start).expect("fit without");
        assert!(without.rss > 1e-3 * without.tss, "rss {} of {}", without.rss, without.tss);
    }

    /// A group whose responses are one shape scaled per signal (a transfer force's) has its
    /// block-mean columns copied from the first signal's, scaled: equal, with every
    /// derivative, to the same responses built apart (the second with an extra knot on a
    /// straight piece, the same function, which `multiple_of` does not take for a multiple).
    #[test]
    fn a_scaled_shapes_columns_equal_those_built_apart() {
        let knots = vec![6.0, 8.5, 10.0, 11.0, 14.0];
        let vals = [0.0, 0.8, 1.0, 0.3, 0.0];
        let shape = Pwl::new(knots.clone(), vals.to_vec()).expect("pwl");
        let scaled = |c: f64| Pwl::new(knots.clone(), vals.iter().map(|v| c * v).collect());
        let (k2, k3) = (scaled(-0.4).expect("pwl"), scaled(2.5).expect("pwl"));
        assert_eq!(k2.multiple_of(&shape), Some(-0.4));
        // 2.5·shape with a knot at 12.5 m, halfway down its last piece.
        let apart =
            Pwl::new(vec![6.0, 8.5, 10.0, 11.0, 12.5, 14.0], vec![0.0, 2.0, 2.5, 0.75, 0.375, 0.0])
                .expect("pwl");
        assert_eq!(apart.multiple_of(&k2), None);
        let (fs, n, block) = (512.0, 256, 8);
        let signals = vec![vec![0.0; n / block]; 3];
        let copied = vec![vec![shape.clone(), k2.clone(), k3]];
        let built = vec![vec![shape, k2, apart]];
        let rows = 3 * n / block;
        for a in [0.0, 1.1] {
            let m = AxleMotion::new(17.0, a, 0.21, 0.1);
            let cols = |groups: &[Vec<Pwl>]| {
                let p = Problem { block, ..problem(&signals, groups, fs, None) };
                let c = p.axle_columns(&m, 0.21, Derivs::All);
                [c.cols, c.dtau, c.dv, c.da].map(|v| v[0].to_dense(rows))
            };
            let (x, y) = (cols(&copied), cols(&built));
            for (d, (cx, cy)) in x.iter().zip(&y).enumerate() {
                let top = cy.iter().fold(0.0, |t: f64, v| t.max(v.abs()));
                assert!(top > 0.0, "a {a}, column {d}: empty");
                for (i, (u, v)) in cx.iter().zip(cy).enumerate() {
                    assert!((u - v).abs() <= 1e-12 * top, "a {a}, column {d}, row {i}: {u} vs {v}");
                }
            }
        }
    }

    /// The one-axle updates of `scan_added_axle` against full fits with the axle added, on
    /// data that no model holds exactly (three true axles, noise, a vibration): with two
    /// amplitude groups and a load slope (two coefficients per group), on samples and on
    /// block means, beside a held interferer; an axle beyond the rows vanishes.
    #[test]
    fn added_axle_updates_equal_the_full_fits() {
        let r1 = Pwl::new(vec![8.0, 10.0, 12.0], vec![0.0, 1.0, 0.0]).expect("pwl");
        let r2 = Pwl::new(vec![6.0, 10.0, 14.0], vec![0.0, 0.6, 0.0]).expect("pwl");
        let groups = vec![vec![r1.clone(), r2.clone()], vec![r2, r1]];
        let (fs, n) = (256.0, 512);
        let v = 15.0;
        let mut data = vec![vec![0.0; n]; 2];
        let zero = vec![vec![0.0; n]; 2];
        let p0 = problem(&zero, &groups, fs, None);
        for (tau, load) in [(0.5, 3.0), (0.9, 5.0), (1.3, 2.0)] {
            let c = p0.axle_columns(&AxleMotion::new(v, 0.0, tau, 0.0), tau, Derivs::None);
            let col = c.cols[0].to_dense(2 * n);
            for (j, sig) in data.iter_mut().enumerate() {
                for (k, x) in sig.iter_mut().enumerate() {
                    *x += load * col[j * n + k];
                }
            }
        }
        let mut seed = 7u64;
        for (j, sig) in data.iter_mut().enumerate() {
            for (k, x) in sig.iter_mut().enumerate() {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let u = (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                let t = k as f64 / fs;
                *x += 0.05 * u
                    + 0.1 * (1.0 + j as f64) * (2.0 * std::f64::consts::PI * 6.1 * t).cos();
            }
        }
        let osc = Oscillation { freq_hz: 6.1, envelope_terms: 2 };
        for (block, load_order) in [(1, 1), (4, 0)] {
            let rows = n / block;
            let means: Vec<Vec<f64>> = data
                .iter()
                .map(|x| {
                    x.chunks_exact(block).map(|c| c.iter().sum::<f64>() / block as f64).collect()
                })
                .collect();
            let p = Problem { block, load_order, ..problem(&means, &groups, fs, Some(osc)) };
            let held =
                vec![VehicleModel::fixed(v, vec![0.9, 1.3]), VehicleModel::fixed(21.0, vec![1.6])];
            // Ahead, between, behind, on the interferer, and far beyond the window.
            let taus = [0.2, 0.5, 0.7, 1.1, 1.6, 1.9, 40.0];
            let all_at = |at: &dyn Fn(f64) -> Option<AddedAxle>| taus.map(at);
            let scan = p.scan_added_axle(&held, 0, all_at).expect("scan");
            assert!(scan[..6].iter().all(Option::is_some), "block {block}: {scan:?}");
            assert_eq!(scan[6], None, "block {block}: an axle beyond the rows");
            for (&t, got) in taus.iter().zip(&scan).take(6) {
                let got = got.expect("candidate");
                let mut veh = held.clone();
                veh[0].taus.push(t);
                veh[0].taus.sort_by(f64::total_cmp);
                let k = veh[0].taus.iter().position(|x| *x == t).expect("the new axle");
                let full = p.fit(&veh).expect("full fit");
                assert_eq!(full.n, rows * 2);
                let rel = (got.rss - full.rss).abs() / full.rss;
                assert!(rel < 1e-9, "block {block}, τ {t}: RSS {} vs {}", got.rss, full.rss);
                let a = full.amplitudes[0][k];
                assert!(
                    (got.amplitude - a).abs() < 1e-8 * a.abs().max(1.0),
                    "block {block}, τ {t}: amplitude {} vs {a}",
                    got.amplitude
                );
            }
            // Against the base: no candidate is worse, and the true middle axle wins.
            let base = p.fit(&held).expect("base").rss;
            assert!(scan.iter().flatten().all(|f| f.rss <= base));
            let best =
                (0..6).min_by(|&a, &b| scan[a].expect("a").rss.total_cmp(&scan[b].expect("b").rss));
            assert_eq!(best, Some(1), "block {block}: {scan:?}");
            assert!(p.scan_added_axle(&[VehicleModel::free(v, vec![0.9])], 0, all_at).is_none());
        }
    }

    #[test]
    fn effective_rows_follow_the_residuals_lag_one_correlation() {
        // A constant residual of 4 rows: ρ1 = 3/4, N·(1 − ρ)/(1 + ρ) = 4/7.
        let f = result_with(vec![vec![1.0; 4]]);
        assert!((f.residual_autocorrelation(1) - 0.75).abs() < 1e-15);
        assert!((f.effective_rows() - 4.0 / 7.0).abs() < 1e-12);
        // Pooled over signals, never across them: two signals [1, 2] and [3, −1]:
        // (1·2 + 3·(−1)) / (1 + 4 + 9 + 1) = −1/15, clamped to 0: N rows.
        let g = result_with(vec![vec![1.0, 2.0], vec![3.0, -1.0]]);
        assert!((g.residual_autocorrelation(1) + 1.0 / 15.0).abs() < 1e-15);
        assert_eq!(g.effective_rows(), 4.0);
        // With N rows the criterion is the plain one; fewer rows weigh the likelihood less.
        let n = g.n as f64;
        assert_eq!(g.criterion_with_rows(1.0, n), g.criterion(1.0));
        let lik = n * (g.rss / n).ln();
        let pen = 3.0 * (n * 4.0).ln();
        assert!((g.criterion_with_rows(0.5, 2.0) - (0.5 * lik + 0.5 * pen)).abs() < 1e-12);
        // An empty residual has no correlation.
        assert_eq!(result_with(vec![Vec::new()]).residual_autocorrelation(1), 0.0);
    }

    #[test]
    fn dependent_fixed_columns_are_given_up_and_dependent_fitted_ones_refuse() {
        // Columns 0, 1 fitted; 2 a fixed copy of 0 (dependent), 3 a fixed independent one.
        let phis = DMatrix::from_column_slice(
            4,
            4,
            &[1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0],
        );
        let keep = [0, 1, 2, 3];
        let of_fixed = [false, false, true, true];
        assert_eq!(independent_columns(&phis, &keep, &of_fixed), Some(vec![0, 1, 3]));
        // The same dependence between two fitted columns is a singular model.
        assert_eq!(independent_columns(&phis, &keep, &[false, false, false, true]), None);
        // A fixed column taken before a fitted one it duplicates is still the one dropped.
        assert_eq!(
            independent_columns(&phis, &keep, &[true, false, false, false]),
            Some(vec![1, 2, 3])
        );
    }
}
