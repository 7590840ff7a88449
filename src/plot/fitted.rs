//! A weighing signal and its Moses fit, rebuilt from the weights, the trajectories and the
//! influence lines.
//!
//! A lane's weighing signal is y(t) = Σ_c w_c·ε_c(t) over its `weigh_channels` with
//! `weigh_weights` (µε). Its model is the one `bwim_weigh::Weigher` fits:
//!
//!   ŷ(t) = Σ_j Σ_i W_ji · I_{y,m(j)}(x_ji(t)),
//!
//! W_ji the weight (kN) of axle i of vehicle j, x_ji(t) its bridge position
//! ([`bwim_weigh::VehicleAxles::axle_x_m`]), I_{y,m} the response of y to 1 kN in lane m (µε/kN):
//! the lane-m line of the weighing sum (`channel = None`) when y is lane m's sum, else
//! Σ_c w_c·I(m, c) from the per-channel lines of every channel of y; a vehicle whose lane has
//! neither is left out of ŷ and named in [`Fit::unmodelled_lanes`]. Lines are evaluated with
//! the site's `weigh.interpolation` ([`bwim_weigh::IlTable`]). Time t_k = k/fs window seconds.

use anyhow::{Result, bail};
use bwim_site::{Direction, Interpolation, Site};
use bwim_weigh::{IlTable, VehicleAxles};

/// A signal: Σ weight·channel over (site channel index, weight).
#[derive(Debug, Clone, PartialEq)]
pub struct Signal {
    /// The terms, sorted by channel index.
    pub terms: Vec<(usize, f64)>,
}

impl Signal {
    /// Lane `lane`'s weighing sum.
    pub fn lane_sum(site: &Site, lane: u32) -> Result<Self> {
        let Some(l) = site.lane(lane) else { bail!("the site has no lane {lane}") };
        let mut terms = Vec::new();
        for (name, w) in l.weigh_channels.iter().zip(l.weigh_weights()) {
            let Some(c) = site.channel_index(name) else {
                bail!("lane {lane}: weighing channel {name:?} is not a site channel")
            };
            terms.push((c, w));
        }
        terms.sort_by_key(|t| t.0);
        Ok(Signal { terms })
    }

    /// One channel alone.
    pub fn channel(c: usize) -> Self {
        Signal { terms: vec![(c, 1.0)] }
    }

    /// The signal's samples from per-channel sample vectors (`channel(c)` gives channel c).
    pub fn compute<'a>(&self, n: usize, channel: impl Fn(usize) -> &'a [f64]) -> Vec<f64> {
        let mut out = vec![0.0; n];
        for &(c, w) in &self.terms {
            for (o, v) in out.iter_mut().zip(channel(c)) {
                *o += w * v;
            }
        }
        out
    }
}

/// The response of a signal to a unit load in one lane: Σ coef·line.
#[derive(Debug, Clone)]
pub struct Response {
    parts: Vec<(f64, IlTable)>,
}

impl Response {
    /// How `signal` responds to 1 kN in `lane`, from the site's influence lines (see the module
    /// documentation for the rule); `None` if the lines do not say.
    pub fn find(site: &Site, signal: &Signal, lane: u32) -> Result<Option<Self>> {
        Self::find_with(site, signal, lane, site.weigh.interpolation)
    }

    /// As [`Response::find`] with an explicit interpolation.
    pub fn find_with(
        site: &Site,
        signal: &Signal,
        lane: u32,
        interpolation: Interpolation,
    ) -> Result<Option<Self>> {
        let length = site.bridge.length_m();
        let lines = &site.weigh.influence_lines;
        let table = |il| IlTable::new(il, interpolation, length).map_err(anyhow::Error::from);
        if let Ok(sum) = Signal::lane_sum(site, lane)
            && sum.terms == signal.terms
            && let Some(il) = lines.iter().find(|l| l.lane == lane && l.channel.is_none())
        {
            return Ok(Some(Response { parts: vec![(1.0, table(il)?)] }));
        }
        let mut parts = Vec::new();
        for &(c, w) in &signal.terms {
            let name = &site.channels[c].name;
            match lines.iter().find(|l| l.lane == lane && l.channel.as_deref() == Some(name)) {
                Some(il) => parts.push((w, table(il)?)),
                None => return Ok(None),
            }
        }
        Ok(Some(Response { parts }))
    }

    /// The response (µε per kN) to a load at x (m).
    pub fn eval(&self, x: f64) -> f64 {
        self.parts.iter().map(|(w, t)| w * t.eval(x)).sum()
    }
}

/// The modelled signal of a fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// ŷ at each sample (µε).
    pub fitted: Vec<f64>,
    /// Lanes whose vehicles are missing from ŷ (no influence line describes them).
    pub unmodelled_lanes: Vec<u32>,
}

/// The lane's direction (positive if the lane is unknown, which validation excludes).
fn direction(site: &Site, lane: u32) -> Direction {
    site.lane(lane).map_or(Direction::Positive, |l| l.direction)
}

/// ŷ of `signal` over `n` samples at `fs` for `vehicles` with axle weights `weights_kn`
/// (one vector per vehicle, one weight per axle).
pub fn fitted_signal(
    site: &Site,
    signal: &Signal,
    vehicles: &[VehicleAxles],
    weights_kn: &[Vec<f64>],
    n: usize,
    fs: f64,
) -> Result<Fit> {
    if vehicles.len() != weights_kn.len() {
        bail!("{} weight vectors for {} vehicles", weights_kn.len(), vehicles.len());
    }
    let length = site.bridge.length_m();
    let mut fitted = vec![0.0; n];
    let mut unmodelled_lanes = Vec::new();
    for (v, w) in vehicles.iter().zip(weights_kn) {
        if w.len() != v.axles() {
            bail!("lane {} vehicle: {} weights for {} axles", v.lane, w.len(), v.axles());
        }
        let Some(resp) = Response::find(site, signal, v.lane)? else {
            if !unmodelled_lanes.contains(&v.lane) {
                unmodelled_lanes.push(v.lane);
            }
            continue;
        };
        let dir = direction(site, v.lane);
        for (k, y) in fitted.iter_mut().enumerate() {
            let t = k as f64 / fs;
            *y += w
                .iter()
                .enumerate()
                .map(|(i, wi)| wi * resp.eval(v.axle_x_m(i, t, dir, length)))
                .sum::<f64>();
        }
    }
    Ok(Fit { fitted, unmodelled_lanes })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use bwim_site::InfluenceLine;

    fn site_with_triangle() -> Site {
        let mut site = bwim_sim::default_site();
        let l = site.bridge.length_m();
        // A triangle with peak 1 µε/kN at midspan, for lane 1's sum.
        let n = 201;
        let dx = l / (n - 1) as f64;
        let ords = (0..n)
            .map(|k| {
                let x = k as f64 * dx;
                if x <= l / 2.0 { 2.0 * x / l } else { 2.0 * (l - x) / l }
            })
            .collect();
        site.weigh.influence_lines = vec![InfluenceLine {
            lane: 1,
            channel: None,
            x0_m: 0.0,
            dx_m: dx,
            microstrain_per_kn: ords,
            source: "test".into(),
            lateral_y_m: None,
        }];
        site.weigh.interpolation = Interpolation::Linear;
        site
    }

    #[test]
    fn one_axle_traces_the_line_and_other_lanes_are_named() {
        let site = site_with_triangle();
        let l = site.bridge.length_m();
        let sig = Signal::lane_sum(&site, 1).unwrap();
        let v = VehicleAxles {
            lane: 1,
            speed_mps: 10.0,
            accel_mps2: 0.0,
            t0_s: 0.5,
            axle_offsets_m: vec![0.0],
            groups: vec![],
            lateral_y_m: None,
            straddling: false,
        };
        let fs = 100.0;
        let n = ((0.5 + l / 10.0 + 0.5) * fs) as usize;
        let fit =
            fitted_signal(&site, &sig, std::slice::from_ref(&v), &[vec![100.0]], n, fs).unwrap();
        // At midspan (t = 0.5 + L/20) the axle gives 100 kN · 1 µε/kN.
        let k_mid = ((0.5 + l / 20.0) * fs).round() as usize;
        assert!((fit.fitted[k_mid] - 100.0).abs() < 1e-9, "{}", fit.fitted[k_mid]);
        assert_eq!(fit.fitted[10], 0.0, "before entry");
        assert!(fit.unmodelled_lanes.is_empty());
        let v2 = VehicleAxles { lane: 2, ..v };
        let fit = fitted_signal(&site, &sig, &[v2], &[vec![100.0]], n, fs).unwrap();
        assert_eq!(fit.unmodelled_lanes, vec![2]);
        assert!(fit.fitted.iter().all(|y| *y == 0.0));
    }
}
