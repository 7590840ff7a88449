//! Moses' algorithm: the axle weights that best reproduce the measured strain.
//!
//! For every fitted signal s (a lane's weighing sum, or one weighing channel) and sample k
//! at t_k = k/fs, the model is ε_s(t_k) = Σ_j Σ_i w_ji·I_{s,m(j)}(x_ji(t_k)), with x_ji the
//! bridge position of axle i of vehicle j ([`VehicleAxles`]) and I_{s,m} the response of
//! signal s to a unit load (1 kN) in lane m: the lane-m line with `channel = None` when s is
//! lane m's weighing sum (same channels and weights), else Σ_c w_c·I(m, c) from the per-channel
//! lines of every channel c of s. Stacking every sample of every signal gives A w ≈ ε (A: rows
//! = signals × samples, µε per kN; w in kN). The weights
//! solve
//!
//!   min ‖A w − ε‖² + λ·s·‖w − w_prior‖²  subject to w ≥ 0,
//!
//! with s = trace(AᵀA)/p (p unknowns), so the Tikhonov weight λ (`weigh.tikhonov`) is
//! dimensionless, and w_prior the caller's prior weights (e.g. a class average) or 0, which
//! gives the plain ridge penalty λ·s·‖w‖² (O'Brien et al. 2009 regularise the same way). For
//! speed the tall system is first reduced by a Householder QR, A = Q R: ‖A w − ε‖² = ‖R w −
//! c‖² + t with c = (Qᵀε)₁..ₚ and t the rest of ‖Qᵀε‖², and the non-negative problem
//! [R; √(λs)·I] w ≈ [c; √(λs)·w_prior] goes to [`nnls`] (Lawson–Hanson). The QR is built
//! block by block of rows (R, c from [R; A_block] and [c; ε_block], t summed), so only one
//! block of A is ever held: a 60 s event of fifteen vehicles is 59 unknowns × 122,880 rows.
//!
//! Signals ([`SignalMode`]): one lane → that lane's weighing sum (insensitive to lateral
//! position). Vehicles in several lanes at once → every weighing channel separately, stacked,
//! when per-channel influence lines exist for every lane involved, so that the lateral
//! distribution separates side-by-side vehicles that a single sum cannot (their columns are
//! nearly collinear); otherwise the sums. In the stacked solve a vehicle identification found
//! between two lanes ([`VehicleAxles::straddling`], `weigh.lateral_stations`) is modelled with
//! its channels' lines at its lateral position y, I(y) = (1 − f)·I(y_a) + f·I(y_b) between the
//! two lateral stations y_a ≤ y ≤ y_b of the lines, f = (y − y_a)/(y_b − y_a); that solve is
//! kept when its residual is below the centre lines' (same unknowns, another model), so a
//! position estimate pulled off by another vehicle cannot make the weights worse fitted.
//!
//! Quality figures: residual RMS over all rows; reduced chi-square RSS/((n − p)·σ²) like
//! SiWIM's, with σ² the noise variance of a fitted signal, estimated (pooled, about each
//! signal's mean) from the quiet samples when no axle is on the bridge, or given; the 2-norm
//! condition number of A (σ_max/σ_min of R). Flags mark doubtful solutions ([`WeighFlag`]).

use bwim_site::{
    Direction, InfluenceLine, LateralStations, SignalMode, Site, Unknowns, WeighSettings,
};
use nalgebra::{DMatrix, DVector};

use crate::signal::{IlSet, Response, SignalDef};
use crate::{VehicleAxles, WeighError, Window, nnls};

/// Which signals a solve fitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SignalsUsed {
    /// The lanes' weighing sums.
    Sum,
    /// Every weighing channel separately.
    Channels,
}

/// Why a solution is doubtful.
#[derive(Debug, Clone, PartialEq)]
pub enum WeighFlag {
    /// The axle's weight is at the non-negativity bound (0 kN).
    AtBound {
        /// Axle index.
        axle: usize,
    },
    /// The axle never loads the influence lines inside the window: weight set to 0.
    NotObserved {
        /// Axle index.
        axle: usize,
    },
    /// Less than `weigh.min_crossing_fraction` of the axle's crossing of the influence line's
    /// range lies inside the window.
    PartialCrossing {
        /// Axle index.
        axle: usize,
        /// Fraction of the crossing inside the window.
        fraction: f64,
    },
    /// The condition number of A exceeds `weigh.max_condition_number`.
    IllConditioned {
        /// σ_max/σ_min of A.
        condition_number: f64,
    },
    /// The residual exceeds `weigh.max_reduced_chi2` or `weigh.max_residual_rms_microstrain`.
    HighResidual {
        /// Residual RMS (µε).
        residual_rms_microstrain: f64,
        /// Reduced chi-square, if the noise is known.
        reduced_chi2: Option<f64>,
    },
    /// Too few quiet samples to estimate the noise, and none given: no reduced chi-square.
    NoNoiseEstimate,
    /// NNLS reached its iteration limit.
    NotConverged,
}

/// The weighing of one vehicle. Figures of the joint fit (residual, chi-square, condition
/// number, signals) are those of the solve that weighed it, shared by the vehicles weighed
/// together.
#[derive(Debug, Clone, PartialEq)]
pub struct WeighResult {
    /// Lane id.
    pub lane: u32,
    /// Weight of each axle (kN).
    pub axle_weights_kn: Vec<f64>,
    /// Weight of each group (kN), groups as in [`VehicleAxles::groups_or_singletons`].
    pub group_weights_kn: Vec<f64>,
    /// Gross weight (kN).
    pub gvw_kn: f64,
    /// RMS of the residual over every fitted sample (µε).
    pub residual_rms_microstrain: f64,
    /// RSS/((n − p)·σ²), if σ is known.
    pub reduced_chi2: Option<f64>,
    /// Noise standard deviation used (µε), estimated or given.
    pub noise_std_microstrain: Option<f64>,
    /// 2-norm condition number of A.
    pub condition_number: f64,
    /// The signals fitted.
    pub signals: SignalsUsed,
    /// Doubts.
    pub flags: Vec<WeighFlag>,
}

/// A weighing stage for one site: settings and influence lines prepared once.
#[derive(Debug, Clone)]
pub struct Weigher {
    site: Site,
    settings: WeighSettings,
    ils: IlSet,
    fallbacks: Vec<Fallback>,
}

/// A lane whose weighing sum had no influence line when the weigher was made from the site
/// (`weigh.theoretical_fallback`).
#[derive(Debug, Clone, PartialEq)]
pub struct Fallback {
    /// Lane id.
    pub lane: u32,
    /// `Ok`: it weighs with the theoretical line of the bridge description; `Err`: why there
    /// is none (its vehicles cannot be weighed).
    pub outcome: Result<(), String>,
}

impl std::fmt::Display for Fallback {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "lane {}: no influence line for its weighing sum in the site", self.lane)?;
        match &self.outcome {
            Ok(()) => write!(
                f,
                ": weighed with the theoretical line of the bridge description (calibrate with \
                 `bwim calibrate` for right weights)"
            ),
            Err(e) => write!(f, ", and no theoretical one ({e}): its vehicles cannot be weighed"),
        }
    }
}

/// The influence lines a weigher made from `site` uses: the site's own
/// (`weigh.influence_lines`, with its influence-line file's) and, when
/// `weigh.theoretical_fallback` is on, the theoretical line of the bridge description for each
/// lane whose weighing sum they do not describe; with each such lane's [`Fallback`].
pub fn lines_with_fallback(site: &Site) -> Result<(Vec<InfluenceLine>, Vec<Fallback>), WeighError> {
    let mut lines = site.weigh.influence_lines.clone();
    let mut fallbacks = Vec::new();
    if site.weigh.theoretical_fallback {
        let given = IlSet::new(site, &lines, site.weigh.interpolation)?;
        for lane in &site.lanes {
            let sum = SignalDef::lane_sum(site, lane.id)?;
            if given.response(site, &sum, lane.id).is_some() {
                continue;
            }
            let outcome = match crate::theoretical_influence_line(site, lane.id) {
                Ok(il) => {
                    lines.push(il);
                    Ok(())
                }
                Err(e) => Err(e.to_string()),
            };
            fallbacks.push(Fallback { lane: lane.id, outcome });
        }
    }
    Ok((lines, fallbacks))
}

/// The signals of a solve and each one's response to each involved lane.
type ChosenSignals = (SignalsUsed, Vec<SignalDef>, Vec<Vec<Response>>);

/// Rows of A built at a time (per fitted signal): the solve's memory is this many rows of A,
/// not the window's (4 channels × 60 s × 512 Hz × 59 unknowns of the soak's longest event
/// would be 58 MB, three copies of it in the whole-matrix QR). Each block's QR costs p extra
/// rows, 6 % more work at 59 unknowns; 4096 rows held 4 MB for such an event, and glibc
/// keeps freed buffers of that size resident.
const CHUNK_ROWS: usize = 1024;

/// One unknown: (vehicle, [(axle, share of the unknown carried by that axle)]).
type Unknown = (usize, Vec<(usize, f64)>);

/// One least-squares solve of a window: every unknown's weight (0 where not `included`, the
/// unknowns whose columns see a load), the solver's figures and the quiet samples (no axle on
/// the bridge).
struct Solved {
    w_all: Vec<f64>,
    included: Vec<usize>,
    converged: bool,
    condition_number: f64,
    rss: f64,
    quiet: Vec<usize>,
}

/// Signal `s`'s response to vehicle `j`: at the vehicle's lateral position where `at` places
/// it, else its lane's (`by_lane[s][lane_of[j]]`).
fn response_of<'a>(
    by_lane: &'a [Vec<Response>],
    lane_of: &[usize],
    at: Option<&'a [Vec<Option<Response>>]>,
    s: usize,
    j: usize,
) -> &'a Response {
    at.and_then(|a| a[s][j].as_ref()).unwrap_or(&by_lane[s][lane_of[j]])
}

impl Weigher {
    /// A weigher with the given influence lines (e.g. those of the site and its
    /// influence-line file) and the site's `weigh` settings.
    pub fn new(site: &Site, lines: &[InfluenceLine]) -> Result<Self, WeighError> {
        let settings = site.weigh.clone();
        let ils = IlSet::new(site, lines, settings.interpolation)?;
        Ok(Weigher { site: site.clone(), settings, ils, fallbacks: Vec::new() })
    }

    /// A weigher with the site's own `weigh.influence_lines` and, for a lane whose weighing
    /// sum they do not describe, the theoretical line of the bridge description when
    /// `weigh.theoretical_fallback` is on ([`Weigher::fallbacks`] says which).
    pub fn from_site(site: &Site) -> Result<Self, WeighError> {
        let (lines, fallbacks) = lines_with_fallback(site)?;
        let mut w = Weigher::new(site, &lines)?;
        w.fallbacks = fallbacks;
        Ok(w)
    }

    /// The lanes [`Weigher::from_site`] found without an influence line for their weighing
    /// sum, and whether the theoretical line took its place.
    pub fn fallbacks(&self) -> &[Fallback] {
        &self.fallbacks
    }

    /// The settings in use.
    pub fn settings(&self) -> &WeighSettings {
        &self.settings
    }

    /// Site indices of the channels a weighing may read, increasing: every lane's weighing
    /// channels (its weighing sum, or each of them stacked). A window's other channels are
    /// never read.
    pub fn channels_read(&self) -> Vec<usize> {
        let mut channels: Vec<usize> = self
            .site
            .lanes
            .iter()
            .filter_map(|l| SignalDef::lane_sum(&self.site, l.id).ok())
            .flat_map(|sum| sum.terms.into_iter().map(|(c, _)| c))
            .collect();
        channels.sort_unstable();
        channels.dedup();
        channels
    }

    fn resolve(
        &self,
        signals: &[SignalDef],
        lanes: &[u32],
    ) -> Result<Vec<Vec<Response>>, WeighError> {
        signals
            .iter()
            .map(|s| {
                lanes
                    .iter()
                    .map(|&l| {
                        self.ils.response(&self.site, s, l).ok_or_else(|| {
                            WeighError::MissingInfluenceLine { lane: l, signal: s.label.clone() }
                        })
                    })
                    .collect()
            })
            .collect()
    }

    /// The signals to fit and each one's response to each involved lane.
    fn choose_signals(&self, lanes: &[u32]) -> Result<ChosenSignals, WeighError> {
        let mut sums: Vec<SignalDef> = Vec::new();
        let mut channels: Vec<usize> = Vec::new();
        for &l in lanes {
            let s = SignalDef::lane_sum(&self.site, l)?;
            channels.extend(s.terms.iter().map(|t| t.0));
            if !sums.iter().any(|o| o.same_terms(&s)) {
                sums.push(s);
            }
        }
        channels.sort_unstable();
        channels.dedup();
        let chans: Vec<SignalDef> =
            channels.iter().map(|&c| SignalDef::channel(&self.site, c)).collect();
        let try_sum = || self.resolve(&sums, lanes).map(|r| (SignalsUsed::Sum, sums.clone(), r));
        let try_ch =
            || self.resolve(&chans, lanes).map(|r| (SignalsUsed::Channels, chans.clone(), r));
        match self.settings.signal_mode {
            SignalMode::Sum => try_sum(),
            SignalMode::Channels => try_ch(),
            SignalMode::Auto if lanes.len() == 1 => try_sum(),
            SignalMode::Auto => try_ch().or_else(|_| try_sum()),
        }
    }

    /// Weighs the vehicles of one window together. `priors` (kN per axle, one vector per
    /// vehicle) is the Tikhonov target; without it the target is 0. One result per vehicle, in
    /// the order given.
    pub fn weigh(
        &self,
        window: &Window,
        vehicles: &[VehicleAxles],
        priors: Option<&[Vec<f64>]>,
    ) -> Result<Vec<WeighResult>, WeighError> {
        window.check_against(&self.site)?;
        if vehicles.is_empty() {
            return Err(WeighError::input("vehicles", "none to weigh"));
        }
        let mut lanes: Vec<u32> = Vec::new();
        for (j, v) in vehicles.iter().enumerate() {
            v.validate(&format!("vehicles[{j}]"))?;
            if self.site.lane(v.lane).is_none() {
                return Err(WeighError::input(
                    format!("vehicles[{j}].lane"),
                    format!("no lane {}", v.lane),
                ));
            }
            if !lanes.contains(&v.lane) {
                lanes.push(v.lane);
            }
        }
        if let Some(p) = priors {
            if p.len() != vehicles.len() {
                return Err(WeighError::input(
                    "priors",
                    format!("{} vectors for {} vehicles", p.len(), vehicles.len()),
                ));
            }
            for (j, (pv, v)) in p.iter().zip(vehicles).enumerate() {
                if pv.len() != v.axles() || pv.iter().any(|w| !w.is_finite()) {
                    return Err(WeighError::input(
                        format!("priors[{j}]"),
                        format!("needs {} finite weights, got {}", v.axles(), pv.len()),
                    ));
                }
            }
        }
        let (used, signals, responses) = self.choose_signals(&lanes)?;
        let n = window.samples();
        let fs = window.sample_rate_hz();
        let length = self.site.bridge.length_m();
        let lane_of: Vec<usize> =
            vehicles.iter().map(|v| lanes.iter().position(|&l| l == v.lane).unwrap_or(0)).collect();
        // Each vehicle's response of each signal: its lane's, or, per channel with
        // `weigh.lateral_stations`, the lines at the vehicle's lateral position where the
        // stations reach it (`at_y[s][j]`; `None` when no vehicle is placed).
        let placed = |v: &VehicleAxles| match self.settings.lateral_stations {
            LateralStations::Off => None,
            LateralStations::Straddling => v.lateral_y_m.filter(|_| v.straddling),
            LateralStations::All => v.lateral_y_m,
        };
        let at_y: Option<Vec<Vec<Option<Response>>>> = (used == SignalsUsed::Channels)
            .then(|| {
                signals
                    .iter()
                    .map(|sig| {
                        vehicles
                            .iter()
                            .map(|v| placed(v).and_then(|y| self.ils.response_at(sig, v.lane, y)))
                            .collect()
                    })
                    .collect()
            })
            .filter(|r: &Vec<Vec<Option<Response>>>| r.iter().flatten().any(Option::is_some));
        let direction: Vec<Direction> = vehicles
            .iter()
            .map(|v| self.site.lane(v.lane).map(|l| l.direction).unwrap_or(Direction::Positive))
            .collect();

        // Unknowns.
        let mut unknowns: Vec<Unknown> = Vec::new();
        for (j, v) in vehicles.iter().enumerate() {
            match self.settings.unknowns {
                Unknowns::Axles => unknowns.extend((0..v.axles()).map(|i| (j, vec![(i, 1.0)]))),
                Unknowns::Groups => {
                    unknowns.extend(v.groups_or_singletons().into_iter().map(|g| {
                        let share = 1.0 / g.len() as f64;
                        (j, g.into_iter().map(|i| (i, share)).collect())
                    }))
                }
            }
        }

        // The measured signals (the right-hand side, signal-major).
        let b: Vec<Vec<f64>> = signals.iter().map(|sig| sig.compute(window)).collect();
        let rows = signals.len() * n;

        // Axle positions block by block of `CHUNK_ROWS` samples (a long event of many vehicles
        // would hold samples × axles of them): axle i of vehicle j at row `first_axle[j] + i`
        // of `x`, sample k0 + r in column r.
        let first_axle: Vec<usize> = vehicles
            .iter()
            .scan(0, |acc, v| {
                let f = *acc;
                *acc += v.axles();
                Some(f)
            })
            .collect();
        let n_axles: usize = vehicles.iter().map(VehicleAxles::axles).sum();
        // One solve with the responses [`response_of`] `at` the vehicles' positions or not.
        let solve = |at: Option<&[Vec<Option<Response>>]>| -> Result<Solved, WeighError> {
            let mut x = vec![0.0; n_axles * CHUNK_ROWS];
            let positions = |x: &mut [f64], k0: usize, m: usize| {
                for (j, v) in vehicles.iter().enumerate() {
                    for i in 0..v.axles() {
                        let row = &mut x[(first_axle[j] + i) * CHUNK_ROWS..][..m];
                        for (r, xv) in row.iter_mut().enumerate() {
                            *xv = v.axle_x_m(i, (k0 + r) as f64 / fs, direction[j], length);
                        }
                    }
                }
            };
            // Entry (signal s, block row r) of the column of unknown u, from the block's positions.
            let entry = |x: &[f64], s: usize, u: usize, r: usize| {
                let (j, parts) = &unknowns[u];
                let resp = response_of(&responses, &lane_of, at, s, *j);
                parts
                    .iter()
                    .map(|&(i, share)| {
                        share * self.ils.eval(resp, x[(first_axle[*j] + i) * CHUNK_ROWS + r])
                    })
                    .sum::<f64>()
            };

            // First pass: the quiet samples (no axle on the bridge: the noise estimate) and the
            // columns that ever see a load (the others are left out: weight 0, flagged).
            let mut quiet: Vec<usize> = Vec::new();
            let mut seen = vec![false; unknowns.len()];
            for k0 in (0..n).step_by(CHUNK_ROWS) {
                let m = CHUNK_ROWS.min(n - k0);
                positions(&mut x, k0, m);
                quiet.extend(
                    (0..m)
                        .filter(|&r| {
                            (0..n_axles).all(|a| !(0.0..=length).contains(&x[a * CHUNK_ROWS + r]))
                        })
                        .map(|r| k0 + r),
                );
                for (u, seen) in seen.iter_mut().enumerate().filter(|(_, s)| !**s) {
                    *seen = (0..signals.len()).any(|s| (0..m).any(|r| entry(&x, s, u, r) != 0.0));
                }
            }
            let included: Vec<usize> = (0..unknowns.len()).filter(|&u| seen[u]).collect();
            let mut w_all = vec![0.0; unknowns.len()];
            let mut converged = true;
            let mut condition_number = f64::INFINITY;
            let p = included.len();
            // ‖A w − b‖² = ‖R w − c‖² + tail, with A = Q R; without columns, ‖b‖².
            let (mut r, mut c, mut tail) =
                (DMatrix::<f64>::zeros(p, p), DVector::<f64>::zeros(p), 0.0f64);
            if p == 0 {
                tail = b.iter().flatten().map(|v| v * v).sum();
            } else {
                // Second pass: the tall system reduced block by block, [R; A_block] = Q' R', so
                // only one block of rows of A is ever held, whatever the event's length.
                let mut col_sq = 0.0;
                for k0 in (0..n).step_by(CHUNK_ROWS) {
                    let m = CHUNK_ROWS.min(n - k0);
                    positions(&mut x, k0, m);
                    for (s, y) in b.iter().enumerate() {
                        let mut stacked = DMatrix::<f64>::zeros(p + m, p);
                        stacked.rows_mut(0, p).copy_from(&r);
                        for (col, &u) in included.iter().enumerate() {
                            for row in 0..m {
                                stacked[(p + row, col)] = entry(&x, s, u, row);
                            }
                        }
                        col_sq += stacked.rows(p, m).norm_squared();
                        let mut rhs = DVector::<f64>::zeros(p + m);
                        rhs.rows_mut(0, p).copy_from(&c);
                        rhs.rows_mut(p, m).copy_from_slice(&y[k0..k0 + m]);
                        let qr = stacked.qr();
                        qr.q_tr_mul(&mut rhs);
                        r = qr.r();
                        c = rhs.rows(0, p).into_owned();
                        tail += rhs.rows(p, m).norm_squared();
                    }
                }
                let sv = r.singular_values();
                let (smax, smin) =
                    sv.iter().fold((0.0f64, f64::INFINITY), |(a, b), &s| (a.max(s), b.min(s)));
                condition_number = if smin > 0.0 { smax / smin } else { f64::INFINITY };
                let prior: DVector<f64> = DVector::from_iterator(
                    p,
                    included.iter().map(|&u| {
                        let (j, axles) = &unknowns[u];
                        // The prior of an unknown is the sum of its axles' priors.
                        priors.map_or(0.0, |pr| axles.iter().map(|&(i, _)| pr[*j][i]).sum::<f64>())
                    }),
                );
                let lambda = self.settings.tikhonov * col_sq / p as f64;
                let (m_sys, rhs) = if lambda > 0.0 {
                    let sq = lambda.sqrt();
                    let mut m = DMatrix::<f64>::zeros(2 * p, p);
                    m.rows_mut(0, p).copy_from(&r);
                    for i in 0..p {
                        m[(p + i, i)] = sq;
                    }
                    let mut v = DVector::<f64>::zeros(2 * p);
                    v.rows_mut(0, p).copy_from(&c);
                    v.rows_mut(p, p).copy_from(&(prior * sq));
                    (m, v)
                } else {
                    (r.clone(), c.clone())
                };
                let sol = nnls(&m_sys, &rhs, None)?;
                converged = sol.converged;
                for (k, &u) in included.iter().enumerate() {
                    w_all[u] = sol.x[k];
                }
            }
            let w_in = DVector::from_iterator(p, included.iter().map(|&u| w_all[u]));
            let rss = if p == 0 { tail } else { (&r * &w_in - &c).norm_squared() + tail };
            Ok(Solved { w_all, included, converged, condition_number, rss, quiet })
        };
        // The lines at the vehicles' lateral positions stand against the centre lines on the
        // residual (the same unknowns, another model): an estimate of the position pulled
        // off by another vehicle of the window misfits the girders' shares, and the centre
        // lines then win.
        let centre = solve(None)?;
        let (at, solved) = match at_y.as_deref() {
            Some(at) => {
                let lateral = solve(Some(at))?;
                if lateral.rss < centre.rss { (Some(at), lateral) } else { (None, centre) }
            }
            None => (None, centre),
        };
        let Solved { w_all, included, converged, condition_number, rss, quiet } = solved;
        let p = included.len();
        let rms = (rss / rows as f64).sqrt();

        // Noise from the quiet samples.
        let sigma2 = match self.settings.noise_std_microstrain {
            Some(s) => Some(s * s),
            None if quiet.len() * signals.len() >= self.settings.min_quiet_samples.max(2)
                && quiet.len() >= 2 =>
            {
                let (mut ss, mut dof) = (0.0, 0usize);
                for y in &b {
                    let vals: Vec<f64> = quiet.iter().map(|&k| y[k]).collect();
                    let mean = vals.iter().sum::<f64>() / vals.len() as f64;
                    ss += vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>();
                    dof += vals.len() - 1;
                }
                Some(ss / dof as f64)
            }
            None => None,
        };
        let reduced_chi2 = match sigma2 {
            Some(s2) if s2 > 0.0 && rows > p => Some(rss / ((rows - p) as f64 * s2)),
            _ => None,
        };

        // Joint flags.
        let mut joint = Vec::new();
        if condition_number > self.settings.max_condition_number {
            joint.push(WeighFlag::IllConditioned { condition_number });
        }
        let chi_high = reduced_chi2.is_some_and(|c| c > self.settings.max_reduced_chi2);
        let rms_high = self.settings.max_residual_rms_microstrain.is_some_and(|m| rms > m);
        if chi_high || rms_high {
            joint.push(WeighFlag::HighResidual { residual_rms_microstrain: rms, reduced_chi2 });
        }
        if sigma2.is_none() {
            joint.push(WeighFlag::NoNoiseEstimate);
        }
        if !converged {
            joint.push(WeighFlag::NotConverged);
        }

        let t_end = (n - 1) as f64 / fs;
        let mut results = Vec::with_capacity(vehicles.len());
        for (j, v) in vehicles.iter().enumerate() {
            let mut flags = Vec::new();
            let mut axle_w = vec![0.0; v.axles()];
            for (u, (ju, axles)) in unknowns.iter().enumerate() {
                if *ju != j {
                    continue;
                }
                for &(i, share) in axles {
                    axle_w[i] += w_all[u] * share;
                    if !included.contains(&u) {
                        flags.push(WeighFlag::NotObserved { axle: i });
                    } else if w_all[u] <= 0.0 {
                        flags.push(WeighFlag::AtBound { axle: i });
                    }
                }
            }
            // Crossing of the lane's response range.
            let (lo, hi) = (0..signals.len()).fold((f64::INFINITY, f64::NEG_INFINITY), |acc, s| {
                let (a, e) = self.ils.support(response_of(&responses, &lane_of, at, s, j));
                (acc.0.min(a), acc.1.max(e))
            });
            for (i, off) in v.axle_offsets_m.iter().enumerate() {
                let (s_in, s_out) = match direction[j] {
                    Direction::Positive => (lo + off, hi + off),
                    Direction::Negative => (length - hi + off, length - lo + off),
                };
                let fraction = match (v.time_at_m(s_in), v.time_at_m(s_out)) {
                    (Some(t_in), Some(t_out)) if t_out > t_in => {
                        ((t_out.min(t_end) - t_in.max(0.0)) / (t_out - t_in)).clamp(0.0, 1.0)
                    }
                    _ => 0.0,
                };
                if fraction < self.settings.min_crossing_fraction {
                    flags.push(WeighFlag::PartialCrossing { axle: i, fraction });
                }
            }
            flags.extend(joint.iter().cloned());
            let group_w: Vec<f64> = v
                .groups_or_singletons()
                .iter()
                .map(|g| g.iter().map(|&i| axle_w[i]).sum())
                .collect();
            results.push(WeighResult {
                lane: v.lane,
                gvw_kn: axle_w.iter().sum(),
                axle_weights_kn: axle_w,
                group_weights_kn: group_w,
                residual_rms_microstrain: rms,
                reduced_chi2,
                noise_std_microstrain: sigma2.map(f64::sqrt),
                condition_number,
                signals: used,
                flags,
            });
        }
        Ok(results)
    }
}
