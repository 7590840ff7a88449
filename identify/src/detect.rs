//! Axle detection on a chain's isolated strains: the seeds of the model fit, and the paper's
//! own estimators (Eq. 14 peak times; cross-correlation lag).
//!
//! 1. White-noise level σ of each isolated strain from the median absolute first difference
//!    (σ = MAD(Δe)/(0.6745·√2); an isolated triangle changes by far less than σ per sample).
//! 2. Speed seed: the lag of the cross-correlation of consecutive VSSBs, searched between
//!    ΔO/v_max and ΔO/v_min, low-passed at detect_cycles·v_max/l_PQ, then again at
//!    detect_cycles·v/l_PQ around the first estimate; pairs weighed by their correlation peak.
//! 3. Stacking: every VSSB's low-passed isolated strain shifted to the reference position at the
//!    seed speed and averaged, so an axle must be consistent across VSSBs at the expected lag
//!    to stand out.
//! 4. Peaks of the stack (scipy-equivalent `find_peaks`): at least min_axle_spacing/v apart,
//!    prominence ≥ detect_min_relative_prominence × the largest and ≥ detect_noise_sigmas × the
//!    stack's noise σ (σ of the isolated strain times the filter's white-noise gain).
//! 5. Per axle, the time of the isolated peak on each VSSB near its expected time (parabolic
//!    sub-sample vertex): the paper's Eq. 14 speed per axle, used to split peaks into vehicles
//!    of different speeds and by gaps longer than max_axle_spacing.
//! 6. A vehicle (axles cut by time gaps) whose own speed differs from the window's by more than
//!    `detect_restack_speed_ratio` is detected again at its own speed (steps 3–5), and those
//!    axles replace its own when they stand out more (`restacked`).

use bwim_site::IdentifySettings;
use sci_find_peaks::{FindPeaksOptions, find_peaks};

use crate::IdentifyError;
use crate::chain::Chain;
use crate::lowpass::Lowpass;
use crate::xcorr::xcorr_lag;

/// A detected vehicle on one chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Seed {
    /// Speed (m/s).
    pub v: f64,
    /// Window time each axle passes the chain's reference position (s).
    pub taus: Vec<f64>,
    /// Prominence of each axle's stacked peak in noise σ.
    pub prominence_sigma: Vec<f64>,
    /// Per axle, the isolated peak time on each VSSB (s; NaN where none was found).
    pub peak_times: Vec<Vec<f64>>,
}

/// What detection saw on a chain.
#[derive(Debug, Clone)]
pub struct Detection {
    /// Vehicles (clusters of axles).
    pub seeds: Vec<Seed>,
    /// White-noise σ of the isolated strains (µε, mean over VSSBs).
    pub sigma: f64,
    /// Speed seed from the cross-correlation (m/s), if any.
    pub xcorr_speed: Option<f64>,
    /// Largest prominence of the stacked signal's peaks (µε; 0 when none).
    pub max_prominence: f64,
}

/// Robust white-noise σ from first differences.
pub fn noise_sigma(x: &[f64]) -> f64 {
    if x.len() < 3 {
        return 0.0;
    }
    let mut d: Vec<f64> = x.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    let mid = d.len() / 2;
    let (_, m, _) = d.select_nth_unstable_by(mid, f64::total_cmp);
    *m / (0.6745 * std::f64::consts::SQRT_2)
}

fn interp(x: &[f64], pos: f64) -> f64 {
    if x.is_empty() || !pos.is_finite() {
        return 0.0;
    }
    if pos <= 0.0 {
        return x[0];
    }
    let i = pos.floor() as usize;
    if i + 1 >= x.len() {
        return x[x.len() - 1];
    }
    let f = pos - i as f64;
    x[i] * (1.0 - f) + x[i + 1] * f
}

/// Speed from the cross-correlation of consecutive VSSBs' (filtered) isolated strains.
pub fn xcorr_speed(chain: &Chain, iso: &[Vec<f64>], fs: f64, s: &IdentifySettings) -> Option<f64> {
    let n = iso.first()?.len();
    let (mut num, mut den) = (0.0, 0.0);
    for k in 0..chain.vssbs.len().saturating_sub(1) {
        let d = chain.vssbs[k + 1].s_o - chain.vssbs[k].s_o;
        let min_lag = ((d / s.max_speed_mps * fs).floor() as usize).max(1);
        let max_lag = ((d / s.min_speed_mps * fs).ceil() as usize).min(n.saturating_sub(4));
        if let Some((lag, c)) = xcorr_lag(&iso[k], &iso[k + 1], min_lag, max_lag)
            && lag > 0.0
            && c > 0.0
        {
            num += c * d * fs / lag;
            den += c;
        }
    }
    (den > 0.0).then(|| (num / den).clamp(s.min_speed_mps, s.max_speed_mps))
}

fn lowpass_all(lp: &Lowpass, x: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, IdentifyError> {
    x.iter().map(|c| lp.apply(c)).collect()
}

/// Local maximum of `x` near sample `centre` within ±`half` samples, parabolic vertex.
fn local_peak(x: &[f64], centre: f64, half: f64) -> Option<f64> {
    let lo = (centre - half).floor().max(1.0) as usize;
    let hi = ((centre + half).ceil() as usize).min(x.len().saturating_sub(2));
    if lo >= hi {
        return None;
    }
    let mut best = lo;
    for i in lo..=hi {
        if x[i] > x[best] {
            best = i;
        }
    }
    if best == lo || best == hi {
        return None;
    }
    let (y0, y1, y2) = (x[best - 1], x[best], x[best + 1]);
    let den = y0 - 2.0 * y1 + y2;
    let frac = if den < 0.0 { (0.5 * (y0 - y2) / den).clamp(-0.5, 0.5) } else { 0.0 };
    Some(best as f64 + frac)
}

/// One detected axle: its passage time at the chain's reference position (s), stacked
/// prominence (noise σ), isolated peak time on each VSSB (s, NaN where none) and own speed
/// (Eq. 14 over those peak times, m/s).
#[derive(Debug, Clone)]
struct Axle {
    tau: f64,
    prom: f64,
    times: Vec<f64>,
    v: f64,
}

/// One chain's isolated strains and what every stack of them shares.
struct Stacker<'a> {
    chain: &'a Chain,
    iso_raw: &'a [Vec<f64>],
    fs: f64,
    s: &'a IdentifySettings,
    /// White-noise σ of the isolated strains (µε).
    sigma: f64,
    /// The largest prominence the relative threshold applies to (µε), as [`detect`]'s
    /// `event_max_prominence` (0: the stack's own).
    ref_prominence: f64,
    /// The VSSBs stacked: those free of a transfer force when asked and when any is.
    stacked: Vec<usize>,
}

impl Stacker<'_> {
    /// The axles of the stack of the isolated strains at speed `v` (low-passed at
    /// detect_cycles · v / l_PQ), and the stack's largest prominence (µε).
    fn axles_at(&self, v: f64) -> Result<(Vec<Axle>, f64), IdentifyError> {
        let Stacker { chain, iso_raw, fs, s, sigma, ref_prominence, .. } = *self;
        let n = iso_raw.first().map_or(0, Vec::len);
        let base = chain.min_base();
        let lp = Lowpass::new(s.lowpass_order, s.detect_cycles * v / base, fs)?;
        let iso = lowpass_all(&lp, iso_raw)?;
        let s_ref = chain.s_ref();
        let stacked = &self.stacked;
        let k_n = stacked.len() as f64;
        let stack: Vec<f64> = (0..n)
            .map(|i| {
                stacked
                    .iter()
                    .map(|&k| interp(&iso[k], i as f64 + (chain.vssbs[k].s_o - s_ref) / v * fs))
                    .sum::<f64>()
                    / k_n
            })
            .collect();
        let sigma_stack = sigma * lp.white_noise_gain(n)?;
        let distance = ((s.min_axle_spacing_m / v * fs).floor() as usize).max(1);
        let all = find_peaks(
            &stack,
            &FindPeaksOptions {
                distance: Some(distance),
                prominence: Some((Some(0.0), None)),
                ..Default::default()
            },
        )
        .map_err(|e| IdentifyError::Numerics(format!("find_peaks: {e}")))?;
        let proms = all.properties.prominences.clone().unwrap_or_default();
        let max_prom = proms.iter().fold(0.0, |m: f64, p| m.max(*p));
        let thr = (s.detect_min_relative_prominence * max_prom.max(ref_prominence))
            .max(s.detect_noise_sigmas * sigma_stack);
        let mut axles: Vec<Axle> = Vec::new();
        for (&p, &pr) in all.peaks.iter().zip(&proms) {
            if pr < thr || stack[p] <= 0.0 {
                continue;
            }
            let pos = local_peak(&stack, p as f64, 1.0).unwrap_or(p as f64);
            let tau = pos / fs;
            let half = 0.5 * base / v * fs;
            let times: Vec<f64> = chain
                .vssbs
                .iter()
                .zip(&iso)
                .map(|(vb, x)| {
                    local_peak(x, (tau + (vb.s_o - s_ref) / v) * fs, half)
                        .map_or(f64::NAN, |q| q / fs)
                })
                .collect();
            let vi = per_axle_speed(chain, &times).unwrap_or(v);
            // The passage time at s_ref from the VSSB peaks at the axle's own speed.
            let own: Vec<f64> = chain
                .vssbs
                .iter()
                .zip(&times)
                .filter(|(_, t)| t.is_finite())
                .map(|(vb, t)| t - (vb.s_o - s_ref) / vi)
                .collect();
            let tau = if own.is_empty() { tau } else { own.iter().sum::<f64>() / own.len() as f64 };
            let prom = pr / sigma_stack.max(1e-300);
            let close = 0.5 * s.min_axle_spacing_m / vi;
            let axle = Axle { tau, prom, times, v: vi };
            match axles.iter_mut().find(|a| (a.tau - tau).abs() < close) {
                Some(a) if a.prom < prom => *a = axle,
                Some(_) => {}
                None => axles.push(axle),
            }
        }
        axles.sort_by(|a, b| a.tau.total_cmp(&b.tau));
        Ok((axles, max_prom))
    }

    /// Detection again at a vehicle's own speed. The window's stack is taken at one speed (the
    /// cross-correlation's, dominated by the heaviest vehicle); at another vehicle's speed the
    /// VSSBs' responses are shifted by the wrong lag (ΔO·|1/v − 1/u|, half a triangle for 2 m at
    /// 17 against 26 m/s) and low-passed for the wrong speed, so its lighter axles sink below the
    /// threshold. The axles are cut into vehicles by time (a gap longer than max_axle_spacing at
    /// the larger of the two speeds); a vehicle whose median own speed u differs from `v` by more
    /// than `detect_restack_speed_ratio` is stacked again at u, and the axles found then in its
    /// span (widened by max_axle_spacing / u, short of its neighbours) replace its own when their
    /// prominences (in noise σ) add up to more: aligned at the right lag, every axle stands out
    /// more; at a wrong one (per-axle speeds are noisy), less.
    fn restacked(&self, v: f64, axles: Vec<Axle>) -> Result<Vec<Axle>, IdentifyError> {
        let s = self.s;
        let mut vehicles: Vec<Vec<Axle>> = Vec::new();
        for a in axles {
            let last = vehicles.last_mut().filter(|g| {
                g.last().is_some_and(|l| (a.tau - l.tau) * a.v.max(l.v) <= s.max_axle_spacing_m)
            });
            match last {
                Some(g) => g.push(a),
                None => vehicles.push(vec![a]),
            }
        }
        let mut out: Vec<Axle> = Vec::new();
        for i in 0..vehicles.len() {
            let g = &vehicles[i];
            let Some(u) = median_speed(g) else {
                out.extend(g.iter().cloned());
                continue;
            };
            let u = u.clamp(s.min_speed_mps, s.max_speed_mps);
            if (u / v - 1.0).abs() <= s.detect_restack_speed_ratio {
                out.extend(g.iter().cloned());
                continue;
            }
            let reach = s.max_axle_spacing_m / u;
            let close = 0.5 * s.min_axle_spacing_m / u;
            let prev = i.checked_sub(1).and_then(|j| vehicles[j].last()).map(|a| a.tau);
            let next = vehicles.get(i + 1).and_then(|n| n.first()).map(|a| a.tau);
            let lo = (g[0].tau - reach).max(prev.map_or(f64::NEG_INFINITY, |t| t + close));
            let hi = (g[g.len() - 1].tau + reach).min(next.map_or(f64::INFINITY, |t| t - close));
            // A stack at a wrong speed gives axles whose own speeds are nearer the truth:
            // stack again at theirs, a few times, keeping the most prominent set.
            let total = |x: &[Axle]| x.iter().map(|a| a.prom).sum::<f64>();
            let mut best: Vec<Axle> = g.clone();
            let mut u = u;
            for _ in 0..RESTACKS {
                let (found, _) = self.axles_at(u)?;
                let mine: Vec<Axle> =
                    found.into_iter().filter(|a| (lo..=hi).contains(&a.tau)).collect();
                let next = median_speed(&mine).map(|n| n.clamp(s.min_speed_mps, s.max_speed_mps));
                if total(&mine) > total(&best) {
                    best = mine;
                }
                match next {
                    Some(n) if (n / u - 1.0).abs() > s.detect_restack_speed_ratio => u = n,
                    _ => break,
                }
            }
            out.extend(best);
        }
        out.sort_by(|a, b| a.tau.total_cmp(&b.tau));
        Ok(out)
    }
}

/// Most stacks [`Stacker::restacked`] takes for one vehicle.
const RESTACKS: usize = 3;

/// The median own speed of `axles` (the upper one of an even count), if any is finite.
fn median_speed(axles: &[Axle]) -> Option<f64> {
    let mut speeds: Vec<f64> = axles.iter().map(|a| a.v).filter(|u| u.is_finite()).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.get(speeds.len() / 2).copied()
}

/// Detects vehicles on a chain from its raw isolated strains. `event_max_prominence` is the
/// largest stacked prominence over every chain of the event (µε; 0 = this chain's own): the
/// relative prominence threshold applies to it, so that a chain far from every vehicle does not
/// raise its near-zero residue to axles (the chains' VSSBs have the same geometry, so one axle
/// gives comparable isolated peaks on the chain of its own girder).
pub fn detect(
    chain: &Chain,
    iso_raw: &[Vec<f64>],
    fs: f64,
    s: &IdentifySettings,
    event_max_prominence: f64,
) -> Result<Detection, IdentifyError> {
    let n = iso_raw.first().map_or(0, Vec::len);
    let sigma = iso_raw.iter().map(|x| noise_sigma(x)).sum::<f64>() / iso_raw.len().max(1) as f64;
    let base = chain.min_base();
    let lp0 = Lowpass::new(s.lowpass_order, s.detect_cycles * s.max_speed_mps / base, fs)?;
    if n < lp0.min_len() {
        return Err(IdentifyError::Window(format!(
            "{n} samples are too few (the detection low-pass needs {})",
            lp0.min_len()
        )));
    }
    let empty = Detection { seeds: Vec::new(), sigma, xcorr_speed: None, max_prominence: 0.0 };
    let Some(v0) = xcorr_speed(chain, &lowpass_all(&lp0, iso_raw)?, fs, s) else {
        return Ok(empty);
    };
    let lp1 = Lowpass::new(s.lowpass_order, s.detect_cycles * v0 / base, fs)?;
    let iso = lowpass_all(&lp1, iso_raw)?;
    let v = xcorr_speed(chain, &iso, fs, s).unwrap_or(v0);
    let clean: Vec<usize> =
        (0..chain.vssbs.len()).filter(|&k| !chain.vssb_has_transfer(k)).collect();
    let stacked: Vec<usize> = if s.detect_skip_transfer_vssbs && !clean.is_empty() {
        clean
    } else {
        (0..chain.vssbs.len()).collect()
    };
    let mut stacker =
        Stacker { chain, iso_raw, fs, s, sigma, ref_prominence: event_max_prominence, stacked };
    let (mut axles, max_prom) = stacker.axles_at(v)?;
    if s.detect_restack_speed_ratio > 0.0 {
        stacker.ref_prominence = max_prom.max(event_max_prominence);
        axles = stacker.restacked(v, axles)?;
    }
    // Split into vehicles: by per-axle speed (a ratio above SPEED_SPLIT between consecutive
    // speeds, both sides with at least two axles), then by gaps longer than max_axle_spacing.
    const SPEED_SPLIT: f64 = 1.2;
    let mut order: Vec<usize> = (0..axles.len()).collect();
    order.sort_by(|&a, &b| axles[a].v.total_cmp(&axles[b].v));
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for &i in &order {
        match groups.last_mut() {
            Some(g) if axles[i].v <= SPEED_SPLIT * axles[*g.last().unwrap_or(&i)].v => g.push(i),
            _ => groups.push(vec![i]),
        }
    }
    let mut k = 0;
    while groups.len() > 1 && k < groups.len() {
        if groups[k].len() < 2 {
            let g = groups.remove(k);
            let j = if k == 0 { 0 } else { k - 1 };
            groups[j].extend(g);
            k = 0;
        } else {
            k += 1;
        }
    }
    let mut seeds: Vec<Seed> = Vec::new();
    for mut g in groups {
        g.sort_by(|&a, &b| axles[a].tau.total_cmp(&axles[b].tau));
        let mut speeds: Vec<f64> = g.iter().map(|&i| axles[i].v).collect();
        speeds.sort_by(f64::total_cmp);
        let vm = if speeds.len() >= 2 { speeds[speeds.len() / 2] } else { v };
        let mut cur: Vec<usize> = Vec::new();
        for (n_i, &i) in g.iter().enumerate() {
            cur.push(i);
            let end = n_i + 1 == g.len()
                || (axles[g[n_i + 1]].tau - axles[i].tau) * vm > s.max_axle_spacing_m;
            if end {
                seeds.push(Seed {
                    v: vm,
                    taus: cur.iter().map(|&i| axles[i].tau).collect(),
                    prominence_sigma: cur.iter().map(|&i| axles[i].prom).collect(),
                    peak_times: cur.iter().map(|&i| axles[i].times.clone()).collect(),
                });
                cur.clear();
            }
        }
    }
    seeds.sort_by(|a, b| a.taus[0].total_cmp(&b.taus[0]));
    Ok(Detection { seeds, sigma, xcorr_speed: Some(v), max_prominence: max_prom })
}

/// Eq. 14 for one axle: least-squares slope of VSSB centre position against peak time.
pub fn per_axle_speed(chain: &Chain, times: &[f64]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = chain
        .vssbs
        .iter()
        .zip(times)
        .filter(|(_, t)| t.is_finite())
        .map(|(vb, t)| (*t, vb.s_o))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let mt = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let ms = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let stt: f64 = pts.iter().map(|p| (p.0 - mt).powi(2)).sum();
    let sts: f64 = pts.iter().map(|p| (p.0 - mt) * (p.1 - ms)).sum();
    let v = sts / stt;
    (stt > 0.0 && v.is_finite() && v > 0.0).then_some(v)
}
