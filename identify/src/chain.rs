//! A lane's gauge chain, its virtual simply supported beams and the signals fitted on it.
//!
//! Positions are travel coordinates s (m from the lane entrance): s = x for a lane in the
//! positive direction, s = L − x otherwise; gauges are kept in increasing s.
//!
//! **Isolated strain (He et al., Eq. 13).** For consecutive gauges P, O, Q,
//! ε_O^I = ε_O − (l_OQ·ε_P + l_OP·ε_Q)/(l_OP + l_OQ). Any strain that is linear in s along the
//! chain (end forces, loads outside P..Q) cancels; one axle of load F inside gives the moment
//! at O of a simply supported beam PQ: the triangle F·(s − s_P)·l_OQ/l_PQ on P..O and
//! F·(s_Q − s)·l_OP/l_PQ on O..Q, peak F·l_OP·l_OQ/l_PQ at O, whatever the supports.
//!
//! **Fit signals.** Per sample, the chain's gauge vector ε(t) ∈ Rⁿ is projected on an
//! orthonormal basis of the complement of a nuisance space: {1, s} (the isolated signals: the
//! same space the n − 2 VSSBs span, but with white noise kept white) plus the strain shapes of
//! the first bridge modes if asked for; or the modes alone (global signals). Every gauge reads,
//! per unit axle load at s, IL_g(s) = a(s) + b(s)·s_g − (s_g − s)₊ between supports, so an
//! isolated signal's response is the piecewise-linear −Σ_g w_g·(s_g − s)₊ with kinks at the
//! gauges, and a global signal's response is Σ_g w_g·IL_g(s).
//!
//! **Measured or modelled influence lines.** On a real deck the girders share the load through
//! the deck and the cross-members, so a gauge's influence line is not the 1-D beam's and an
//! isolated signal's response is not exactly the triangle (a cross-member inside the chain adds
//! the response to its transfer force). When the site gives every gauge of the chain its own
//! influence line for a load in the lane (`weigh.influence_lines` with `channel` set: the FE
//! model's, or calibrated), the responses are the same combinations of those lines,
//! R_j(s) = Σ_g w_jg·IL_g(s) (µε per kN), which holds for any deck the lines describe.

use bwim_site::{Direction, Site};

use nalgebra::DMatrix;

use crate::IdentifyError;
use crate::beam::BeamModel;
use crate::pwl::Pwl;

/// One virtual simply supported beam: chain indices of P, O, Q and the Eq. 13 weights.
#[derive(Debug, Clone, PartialEq)]
pub struct Vssb {
    /// Chain indices of P, O, Q.
    pub idx: [usize; 3],
    /// Weights of ε_P, ε_O, ε_Q: (−l_OQ/l_PQ, 1, −l_OP/l_PQ).
    pub w: [f64; 3],
    /// Travel position of O (m).
    pub s_o: f64,
    /// Base l_PQ (m).
    pub base: f64,
    /// Response to a unit axle (the Eq. 11/13 triangle, µε per unit amplitude).
    pub response: Pwl,
}

/// Fit signals of a chain: projection rows (over the chain's gauges) and their responses.
#[derive(Debug, Clone)]
pub struct FitBasis {
    /// Each row: weights of the chain's gauges.
    pub rows: Vec<Vec<f64>>,
    /// Response of each row to a unit axle at s.
    pub responses: Vec<Pwl>,
    /// Per-VSSB amplitude components (isolated bases only): `components[k][j]` is the response
    /// of row j to a unit-peak triangle on VSSB k (row j = Σ_k T_jk·VSSB_k, T = Q·Cᵀ(C·Cᵀ)⁻¹).
    pub components: Vec<Vec<Pwl>>,
    /// Nuisance groups (isolated bases only): `nuisance[d][j]` is row j's response, per unit
    /// axle at s, to the transfer force at the chain's d-th transfer station (see
    /// [`Chain::transfer_s`]): R_j(s_d)·δ_d(s), δ_d the deflection influence line at that
    /// station normalised to a unit peak. Each axle gets one amplitude per group.
    pub nuisance: Vec<Vec<Pwl>>,
}

/// A lane's chain.
#[derive(Debug, Clone)]
pub struct Chain {
    /// Lane id.
    pub lane: u32,
    /// Site channel index of each gauge, in increasing s.
    pub channels: Vec<usize>,
    /// Travel position of each gauge (m), increasing.
    pub s: Vec<f64>,
    /// x (m) of each gauge.
    pub x: Vec<f64>,
    /// The chain's VSSBs (n − 2).
    pub vssbs: Vec<Vssb>,
    /// Bridge length (m).
    pub bridge_len: f64,
    /// Direction of travel.
    pub direction: Direction,
    /// Travel positions (m) of the transverse transfer forces strictly inside the chain
    /// (`identify.transfer_force_x_m`), increasing.
    pub transfer_s: Vec<f64>,
    /// Each transfer station's span (x of its supports, m).
    transfer_span: Vec<(f64, f64)>,
}

/// Shape of the deflection influence line at `xd` of a simply supported span `(a, b)`: the
/// deflection at `xd` per unit load at `x` (Maxwell: symmetric in x and xd), unit peak.
fn deflection_shape(x: f64, xd: f64, (a, b): (f64, f64)) -> f64 {
    let l = b - a;
    if !(x > a && x < b) || l <= 0.0 {
        return 0.0;
    }
    let f = |x: f64| {
        let (x1, x2) = if x <= xd { (x - a, xd - a) } else { (xd - a, x - a) };
        x1 * (l - x2) * (2.0 * l * x2 - x2 * x2 - x1 * x1)
    };
    let peak = f(xd);
    if peak > 0.0 { f(x) / peak } else { 0.0 }
}

fn kink_response(s: &[f64], w: &[f64]) -> Option<Pwl> {
    let values = s
        .iter()
        .map(|&sk| -s.iter().zip(w).map(|(sg, wg)| wg * (sg - sk).max(0.0)).sum::<f64>())
        .collect();
    Pwl::new(s.to_vec(), values)
}

impl Chain {
    /// The chain of lane `lane_index` of the site.
    pub fn new(site: &Site, lane_index: usize) -> Result<Self, IdentifyError> {
        let lane = &site.lanes[lane_index];
        let len = site.bridge.length_m();
        let mut g: Vec<(f64, f64, usize)> = Vec::new();
        for name in &lane.vssb_channels {
            let c = site.channel_index(name).ok_or_else(|| {
                IdentifyError::Site(format!("lane {}: no channel {name:?}", lane.id))
            })?;
            let x = site.channels[c].x_m;
            let s = match lane.direction {
                Direction::Positive => x,
                Direction::Negative => len - x,
            };
            g.push((s, x, c));
        }
        g.sort_by(|a, b| a.0.total_cmp(&b.0));
        if g.len() < 4 {
            return Err(IdentifyError::Site(format!(
                "lane {}: a chain needs at least 4 gauges, has {}",
                lane.id,
                g.len()
            )));
        }
        if g.windows(2).any(|w| w[1].0 - w[0].0 < 1e-6) {
            return Err(IdentifyError::Site(format!("lane {}: two gauges coincide", lane.id)));
        }
        let supports = site.bridge.support_x_m();
        let (x_lo, x_hi) = (
            g.iter().map(|v| v.1).fold(f64::MAX, f64::min),
            g.iter().map(|v| v.1).fold(f64::MIN, f64::max),
        );
        if supports.iter().any(|xs| *xs > x_lo + 1e-9 && *xs < x_hi - 1e-9) {
            return Err(IdentifyError::Site(format!(
                "lane {}: a support lies inside the gauge chain (its reaction breaks Eq. 13)",
                lane.id
            )));
        }
        let s: Vec<f64> = g.iter().map(|v| v.0).collect();
        let mut vssbs = Vec::new();
        for k in 0..s.len() - 2 {
            let (sp, so, sq) = (s[k], s[k + 1], s[k + 2]);
            let (lop, loq) = (so - sp, sq - so);
            let base = lop + loq;
            let w = [-loq / base, 1.0, -lop / base];
            let mut full = vec![0.0; s.len()];
            full[k] = w[0];
            full[k + 1] = w[1];
            full[k + 2] = w[2];
            let response = kink_response(&s, &full).ok_or_else(|| {
                IdentifyError::Site(format!("lane {}: bad VSSB geometry", lane.id))
            })?;
            vssbs.push(Vssb { idx: [k, k + 1, k + 2], w, s_o: so, base, response });
        }
        let interior: Vec<f64> = g[1..g.len() - 1].iter().map(|v| v.1).collect();
        let stations = site.identify.transfer_force_x_m.clone().unwrap_or(interior);
        let (mut transfer_s, mut transfer_span) = (Vec::new(), Vec::new());
        let mut st: Vec<(f64, f64)> = stations
            .iter()
            .map(|&xd| (if lane.direction == Direction::Positive { xd } else { len - xd }, xd))
            .filter(|(sd, _)| *sd > s[0] + 1e-9 && *sd < s[s.len() - 1] - 1e-9)
            .collect();
        st.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (sd, xd) in st {
            let lo = supports.iter().copied().filter(|&a| a <= xd).fold(0.0, f64::max);
            let hi = supports.iter().copied().filter(|&b| b > xd).fold(len, f64::min);
            transfer_s.push(sd);
            transfer_span.push((lo, hi));
        }
        Ok(Chain {
            lane: lane.id,
            channels: g.iter().map(|v| v.2).collect(),
            s,
            x: g.iter().map(|v| v.1).collect(),
            vssbs,
            bridge_len: len,
            direction: lane.direction,
            transfer_s,
            transfer_span,
        })
    }

    /// Travel position (m) of bridge station `x` (m); the map is its own inverse.
    fn travel(&self, x: f64) -> f64 {
        match self.direction {
            Direction::Positive => x,
            Direction::Negative => self.bridge_len - x,
        }
    }

    /// Whether VSSB `k`'s centre carries a transfer force (its isolated strain reads it).
    pub fn vssb_has_transfer(&self, k: usize) -> bool {
        let so = self.vssbs[k].s_o;
        self.transfer_s.iter().any(|t| (t - so).abs() < 1e-6)
    }

    /// Responses of signals with unit-axle responses `responses` to the transfer forces: one
    /// group per transfer station, `R_j(s_d)·δ_d(s)` tabulated every `TRANSFER_DS_M` over the
    /// span (zero groups are left out).
    pub fn transfer_groups(&self, responses: &[Pwl]) -> Vec<Vec<Pwl>> {
        /// Tabulation step of the (smooth, cubic) deflection shape (m).
        const TRANSFER_DS_M: f64 = 0.1;
        let mut out = Vec::new();
        for (&sd, &span) in self.transfer_s.iter().zip(&self.transfer_span) {
            let xd = self.travel(sd);
            let n = ((span.1 - span.0) / TRANSFER_DS_M).ceil().max(2.0) as usize;
            let xs: Vec<f64> =
                (0..=n).map(|i| span.0 + (span.1 - span.0) * i as f64 / n as f64).collect();
            let pts: Vec<(f64, f64)> =
                xs.iter().map(|&x| (self.travel(x), deflection_shape(x, xd, span))).collect();
            let group: Option<Vec<Pwl>> = responses
                .iter()
                .map(|r| {
                    let rd = r.eval(sd).0;
                    Pwl::from_points(pts.iter().map(|&(s, d)| (s, rd * d)).collect())
                })
                .collect();
            if let Some(g) = group
                && g.iter().any(|p| p.max_abs() > 1e-12)
            {
                out.push(g);
            }
        }
        out
    }

    /// Number of gauges.
    pub fn len(&self) -> usize {
        self.s.len()
    }

    /// Always false (a chain has at least four gauges).
    pub fn is_empty(&self) -> bool {
        self.s.is_empty()
    }

    /// Mean travel position of the VSSB centres (the reference of passage times, m).
    pub fn s_ref(&self) -> f64 {
        self.vssbs.iter().map(|v| v.s_o).sum::<f64>() / self.vssbs.len() as f64
    }

    /// Shortest VSSB base (m).
    pub fn min_base(&self) -> f64 {
        self.vssbs.iter().map(|v| v.base).fold(f64::MAX, f64::min)
    }

    /// Extent of the chain (m): first to last gauge.
    pub fn extent(&self) -> (f64, f64) {
        (self.s[0], self.s[self.s.len() - 1])
    }

    /// The chain's gauge signals from a channel-major window.
    pub fn gauges<'a>(&self, data: &'a [Vec<f64>]) -> Vec<&'a [f64]> {
        self.channels.iter().map(|c| data[*c].as_slice()).collect()
    }

    /// Isolated strain of every VSSB (Eq. 13).
    pub fn isolated(&self, data: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let g = self.gauges(data);
        self.vssbs
            .iter()
            .map(|v| {
                let (p, o, q) = (g[v.idx[0]], g[v.idx[1]], g[v.idx[2]]);
                (0..o.len()).map(|t| v.w[0] * p[t] + v.w[1] * o[t] + v.w[2] * q[t]).collect()
            })
            .collect()
    }

    /// Orthonormal basis of the complement of span(`nuisance`) in Rⁿ (Gram–Schmidt).
    fn complement(n: usize, nuisance: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let mut basis: Vec<Vec<f64>> = Vec::new();
        let ortho = |v: &mut Vec<f64>, against: &[Vec<f64>]| {
            for b in against {
                let d: f64 = v.iter().zip(b).map(|(x, y)| x * y).sum();
                v.iter_mut().zip(b).for_each(|(x, y)| *x -= d * y);
            }
            let nrm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            if nrm > 1e-8 {
                v.iter_mut().for_each(|x| *x /= nrm);
                true
            } else {
                false
            }
        };
        let mut nb: Vec<Vec<f64>> = Vec::new();
        for v in nuisance {
            let mut v = v.clone();
            let prev = nb.clone();
            if ortho(&mut v, &prev) {
                nb.push(v);
            }
        }
        for k in 0..n {
            let mut e = vec![0.0; n];
            e[k] = 1.0;
            let mut against = nb.clone();
            against.extend(basis.iter().cloned());
            if ortho(&mut e, &against) {
                basis.push(e);
            }
            if nb.len() + basis.len() == n {
                break;
            }
        }
        basis
    }

    /// Each gauge's influence line for a load in this lane as a function of travel position
    /// (µε per kN, linear between the ordinates), from the site's per-channel lines; `None`
    /// unless every gauge of the chain has one.
    pub fn gauge_lines(&self, site: &Site) -> Option<Vec<Pwl>> {
        self.lines_for(site, &self.channels, None)
    }

    /// The influence lines of site channels `channels` for a load in this lane at lateral
    /// station `lateral_y_m` (`None`: the lane's centre line), as functions of this chain's
    /// travel position (µε per kN); `None` unless every channel has one there.
    pub fn lines_for(
        &self,
        site: &Site,
        channels: &[usize],
        lateral_y_m: Option<f64>,
    ) -> Option<Vec<Pwl>> {
        channels
            .iter()
            .map(|&c| {
                let il = self.line_of(site, c, lateral_y_m)?;
                let n = il.microstrain_per_kn.len();
                if n < 2 || il.dx_m.is_nan() || il.dx_m <= 0.0 {
                    return None;
                }
                // One zero ordinate beyond each end: the line is zero outside its table.
                Pwl::from_points(
                    (0..n + 2)
                        .map(|k| {
                            let x = il.x0_m + (k as f64 - 1.0) * il.dx_m;
                            let inside = k > 0 && k <= n;
                            (
                                self.travel(x),
                                if inside { il.microstrain_per_kn[k - 1] } else { 0.0 },
                            )
                        })
                        .collect(),
                )
            })
            .collect()
    }

    /// The site's line of channel `c` for a load in this lane at lateral station `lateral_y_m`
    /// (`None`: the lane's centre), if it has one.
    pub fn line_of<'a>(
        &self,
        site: &'a Site,
        c: usize,
        lateral_y_m: Option<f64>,
    ) -> Option<&'a bwim_site::InfluenceLine> {
        let name = &site.channels[c].name;
        site.weigh.influence_lines.iter().find(|il| {
            il.lane == self.lane
                && il.channel.as_deref() == Some(name)
                && il.lateral_y_m == lateral_y_m
        })
    }

    /// The lateral stations of this lane's lines (`lateral_y_m` of the site's per-channel
    /// lines, m from the left kerb) at which every gauge of the chain has a line, increasing.
    pub fn lateral_stations(&self, site: &Site) -> Vec<f64> {
        let mut ys: Vec<f64> = site
            .weigh
            .influence_lines
            .iter()
            .filter(|il| il.lane == self.lane && il.channel.is_some())
            .filter_map(|il| il.lateral_y_m)
            .collect();
        ys.sort_by(f64::total_cmp);
        ys.dedup();
        ys.retain(|&y| self.channels.iter().all(|&c| self.line_of(site, c, Some(y)).is_some()));
        ys
    }

    /// Fit signals that cancel what is linear along the chain and the given mode shapes, with
    /// the triangles' (kinks at the gauges) responses and the transfer-force nuisance groups.
    pub fn isolated_basis(&self, modes: &[Vec<f64>]) -> Result<FitBasis, IdentifyError> {
        self.isolated_basis_with(modes, None, true)
    }

    /// As [`Chain::isolated_basis`]; with `lines` (every gauge's influence line for a load in
    /// the chain's lane, see [`Chain::gauge_lines`]) the responses and the per-VSSB components
    /// are the lines' combinations; with `transfer` the transfer-force groups are added.
    pub fn isolated_basis_with(
        &self,
        modes: &[Vec<f64>],
        lines: Option<&[Pwl]>,
        transfer: bool,
    ) -> Result<FitBasis, IdentifyError> {
        let n = self.len();
        let mut nuis = vec![vec![1.0; n], self.s.clone()];
        nuis.extend(modes.iter().cloned());
        let rows = Self::complement(n, &nuis);
        if rows.is_empty() {
            return Err(IdentifyError::Site(format!(
                "lane {}: {} gauges leave no isolated signal after {} mode(s)",
                self.lane,
                n,
                modes.len()
            )));
        }
        let combine = |w: &[f64]| match lines {
            Some(ls) => Pwl::combine(&w.iter().zip(ls).map(|(wg, l)| (*wg, l)).collect::<Vec<_>>()),
            None => kink_response(&self.s, w),
        };
        let responses = rows
            .iter()
            .map(|w| combine(w))
            .collect::<Option<Vec<_>>>()
            .ok_or_else(|| IdentifyError::Site("bad isolated response".into()))?;
        let k = self.vssbs.len();
        let c = DMatrix::from_fn(k, n, |i, g| {
            let v = &self.vssbs[i];
            v.idx.iter().position(|&x| x == g).map_or(0.0, |p| v.w[p])
        });
        let q = DMatrix::from_fn(rows.len(), n, |j, g| rows[j][g]);
        let cct = (&c * c.transpose())
            .try_inverse()
            .ok_or_else(|| IdentifyError::Site("VSSB combinations are dependent".into()))?;
        let t = q * c.transpose() * cct;
        let mut components = Vec::new();
        for (kk, v) in self.vssbs.iter().enumerate() {
            let own = match lines {
                Some(_) => {
                    let mut w = vec![0.0; n];
                    v.idx.iter().zip(&v.w).for_each(|(&g, &wg)| w[g] = wg);
                    combine(&w).ok_or_else(|| IdentifyError::Site("bad VSSB response".into()))?
                }
                None => v.response.clone(),
            };
            let peak = own.max_abs().max(1e-300);
            // A row that does not hold this VSSB has T_jk at round-off (e.g. 2e-16 of the
            // row that does): exactly 0, so the fit does not sweep a column of noise.
            let t_max = (0..rows.len()).map(|j| t[(j, kk)].abs()).fold(0.0, f64::max);
            let weight = |j: usize| {
                let w = t[(j, kk)];
                if w.abs() <= 1e-12 * t_max { 0.0 } else { w / peak }
            };
            let per: Vec<Pwl> = (0..rows.len())
                .map(|j| Pwl::combine(&[(weight(j), &own)]))
                .collect::<Option<Vec<_>>>()
                .ok_or_else(|| IdentifyError::Site("bad VSSB component".into()))?;
            components.push(per);
        }
        let nuisance = if transfer { self.transfer_groups(&responses) } else { Vec::new() };
        Ok(FitBasis { rows, responses, components, nuisance })
    }

    /// Fit signals for the global strains: the gauges with the mode shapes projected out; the
    /// responses from the beam's influence lines (travel coordinates).
    pub fn global_basis(
        &self,
        beam: &BeamModel,
        modes: &[Vec<f64>],
    ) -> Result<FitBasis, IdentifyError> {
        let rows = Self::complement(self.len(), modes);
        let nodes = beam.nodes();
        let mut ils = Vec::new();
        for &x in &self.x {
            ils.push(beam.moment_influence(x)?);
        }
        let mut responses = Vec::new();
        for w in &rows {
            let pts = nodes
                .iter()
                .enumerate()
                .map(|(j, xn)| {
                    (self.travel(*xn), w.iter().zip(&ils).map(|(wg, il)| wg * il[j]).sum())
                })
                .collect();
            let r = Pwl::from_points(pts)
                .ok_or_else(|| IdentifyError::Site("bad influence line".into()))?;
            responses.push(r);
        }
        Ok(FitBasis { rows, responses, components: Vec::new(), nuisance: Vec::new() })
    }

    /// Fit signals that are the chain's gauges themselves (one row per gauge), with `lines`
    /// (each gauge's influence line for a load in the chain's lane, [`Chain::gauge_lines`]) as
    /// their responses: Moses' model on this girder.
    pub fn gauge_basis(&self, lines: Vec<Pwl>) -> FitBasis {
        let n = self.len();
        let rows =
            (0..n).map(|g| (0..n).map(|k| if k == g { 1.0 } else { 0.0 }).collect()).collect();
        FitBasis { rows, responses: lines, components: Vec::new(), nuisance: Vec::new() }
    }

    /// Projects the chain's gauges of a window on the basis rows, over samples `from..to`.
    pub fn project(
        &self,
        basis: &FitBasis,
        data: &[Vec<f64>],
        from: usize,
        to: usize,
    ) -> Vec<Vec<f64>> {
        let g = self.gauges(data);
        basis
            .rows
            .iter()
            .map(|w| (from..to).map(|t| w.iter().zip(&g).map(|(wg, x)| wg * x[t]).sum()).collect())
            .collect()
    }
}
