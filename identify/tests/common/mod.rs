//! Synthetic test signals: 1-D beams with closed-form moment influence lines, moving axles with
//! optionally varying loads, a decaying first-mode vibration and white noise.
//!
//! Independent of the library: influence lines here are written from textbook formulas
//! (simple span; two equal continuous spans by the three-moment equation; fixed–fixed span).
#![allow(dead_code, clippy::unwrap_used)]

use std::f64::consts::PI;

use bwim_site::{InfluenceLine, Site};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};

/// Supports of the synthetic beam.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Beam {
    /// One simple span of length L.
    Simple(f64),
    /// Two equal continuous spans of length L each (pinned, pinned, pinned).
    TwoSpan(f64),
    /// One span fixed at both ends.
    FixedFixed(f64),
}

impl Beam {
    pub fn length(&self) -> f64 {
        match self {
            Beam::Simple(l) | Beam::FixedFixed(l) => *l,
            Beam::TwoSpan(l) => 2.0 * l,
        }
    }

    /// Moment at `x` for a unit downward load at `a` (sagging positive).
    pub fn il(&self, x: f64, a: f64) -> f64 {
        let simple = |l: f64, x: f64, a: f64| {
            if a < 0.0 || a > l {
                0.0
            } else if x <= a {
                x * (l - a) / l
            } else {
                a * (l - x) / l
            }
        };
        match *self {
            Beam::Simple(l) => simple(l, x, a),
            Beam::FixedFixed(l) => {
                if !(0.0..=l).contains(&a) {
                    return 0.0;
                }
                let b = l - a;
                let ma = -a * b * b / (l * l);
                let mb = -a * a * b / (l * l);
                simple(l, x, a) + ma + (mb - ma) * x / l
            }
            Beam::TwoSpan(l) => {
                if !(0.0..=2.0 * l).contains(&a) {
                    return 0.0;
                }
                let d = if a <= l { a } else { 2.0 * l - a };
                let m_b = -d * (l * l - d * d) / (4.0 * l * l);
                if x <= l {
                    simple(l, x, a) + m_b * x / l
                } else {
                    simple(l, x - l, a - l) + m_b * (2.0 * l - x) / l
                }
            }
        }
    }

    /// First-mode strain shape (unnormalised).
    pub fn mode1(&self, x: f64) -> f64 {
        match *self {
            Beam::Simple(l) | Beam::FixedFixed(l) => (PI * x / l).sin(),
            Beam::TwoSpan(l) => (PI * x / l).sin(),
        }
    }
}

/// A truck.
#[derive(Debug, Clone)]
pub struct Truck {
    /// Static axle loads (kN).
    pub loads: Vec<f64>,
    /// Spacings (m).
    pub spacings: Vec<f64>,
}

impl Truck {
    pub fn two_axle() -> Self {
        Truck { loads: vec![24.5, 49.0], spacings: vec![7.9] }
    }
    pub fn three_axle() -> Self {
        Truck { loads: vec![35.6, 142.3, 142.3], spacings: vec![4.27, 4.27] }
    }
    pub fn five_axle() -> Self {
        Truck { loads: vec![53.7, 120.0, 72.9, 72.9, 72.9], spacings: vec![3.0, 5.065, 1.1, 1.1] }
    }
    pub fn offsets(&self) -> Vec<f64> {
        let mut o = vec![0.0];
        for s in &self.spacings {
            o.push(o.last().unwrap() + s);
        }
        o
    }
    pub fn length(&self) -> f64 {
        self.spacings.iter().sum()
    }
}

/// One vehicle of a scenario.
#[derive(Debug, Clone)]
pub struct Passage {
    pub truck: Truck,
    /// Lane index (0 or 1).
    pub lane: usize,
    pub speed: f64,
    /// Window time at which the first axle enters the bridge (s).
    pub t_enter: f64,
    /// Constant acceleration (m/s²) from `t_enter` on (`speed` is the speed then); the truck
    /// must not stop within the window.
    pub accel: f64,
}

impl Passage {
    /// A vehicle at constant speed.
    pub fn steady(truck: Truck, lane: usize, speed: f64, t_enter: f64) -> Self {
        Passage { truck, lane, speed, t_enter, accel: 0.0 }
    }

    /// Distance the first axle has travelled past the bridge's start at window time t (m).
    pub fn travel(&self, t: f64) -> f64 {
        let dt = t - self.t_enter;
        self.speed * dt + 0.5 * self.accel * dt * dt
    }
}

/// Dynamics and noise.
#[derive(Debug, Clone, Copy)]
pub struct Dynamics {
    /// Bounce: relative amplitude (e.g. 0.1) at `bounce_hz`.
    pub bounce: f64,
    pub bounce_hz: f64,
    /// Hop: relative amplitude at `hop_hz`.
    pub hop: f64,
    pub hop_hz: f64,
    /// First mode: amplitude relative to the channel's static peak, frequency, damping ratio.
    pub mode: f64,
    pub mode_hz: f64,
    pub zeta: f64,
    /// White noise σ relative to the passage RMS of each channel.
    pub noise: f64,
    pub seed: u64,
}

impl Dynamics {
    pub fn none() -> Self {
        Dynamics {
            bounce: 0.0,
            bounce_hz: 2.0,
            hop: 0.0,
            hop_hz: 12.0,
            mode: 0.0,
            mode_hz: 5.0,
            zeta: 0.02,
            noise: 0.0,
            seed: 0,
        }
    }
    pub fn rough(noise: f64, seed: u64) -> Self {
        Dynamics {
            bounce: 0.1,
            bounce_hz: 2.0,
            hop: 0.05,
            hop_hz: 12.0,
            mode: 0.03,
            mode_hz: 5.0,
            zeta: 0.02,
            noise,
            seed,
        }
    }
}

/// The test site: girders 1..4 at y 1.0/3.1/5.4/7.5, chains on girders 2 and 3 at `xs`,
/// G1 and G4 at the middle gauge; lanes 1 and 2 over girders 2 and 3.
pub fn site(beam: Beam, xs: &[f64]) -> Site {
    let spans = match beam {
        Beam::Simple(l) | Beam::FixedFixed(l) => format!("[{l:.3}]"),
        Beam::TwoSpan(l) => format!("[{l:.3}, {l:.3}]"),
    };
    let supports = match beam {
        Beam::Simple(_) => "[{ kind = \"pinned\" }, { kind = \"pinned\" }]",
        Beam::FixedFixed(_) => "[{ kind = \"fixed\" }, { kind = \"fixed\" }]",
        Beam::TwoSpan(_) => "[{ kind = \"pinned\" }, { kind = \"pinned\" }, { kind = \"pinned\" }]",
    };
    let mut s = format!(
        "name = \"synthetic\"\nsample_rate_hz = 512.0\n[bridge]\nspans_m = {spans}\nsupports = {supports}\nwidth_m = 8.5\ngirder_y_m = [1.0, 3.1, 5.4, 7.5]\n"
    );
    for g in [2, 3] {
        for (k, x) in xs.iter().enumerate() {
            s += &format!("[[channel]]\nname = \"G{g}_{k}\"\ngirder = {g}\nx_m = {x}\n");
        }
    }
    let mid = xs[xs.len() / 2 - 1];
    for g in [1, 4] {
        s += &format!("[[channel]]\nname = \"G{g}_m\"\ngirder = {g}\nx_m = {mid}\n");
    }
    for (id, g, y) in [(1, 2, 2.2), (2, 3, 6.3)] {
        let chain: Vec<String> = (0..xs.len()).map(|k| format!("\"G{g}_{k}\"")).collect();
        s += &format!(
            "[[lane]]\nid = {id}\ncentre_y_m = {y}\nvssb_channels = [{}]\nweigh_channels = [\"G1_m\", \"G2_{}\", \"G3_{}\", \"G4_m\"]\n",
            chain.join(", "),
            xs.len() / 2 - 1,
            xs.len() / 2 - 1
        );
    }
    Site::from_toml_str(&s).unwrap()
}

/// `site` with every chain gauge's exact line for a load in its lane (the closed-form moment
/// line of a simple span of length `l` times the generator's lateral share and strain scale,
/// tabulated every 5 cm): white noise is then the only misfit.
pub fn with_exact_lines(mut site: Site, l: f64) -> Site {
    let beam = Beam::Simple(l);
    let dx = 0.05;
    let n = (l / dx).round() as usize + 1;
    for (lane_idx, lane) in site.lanes.clone().iter().enumerate() {
        for name in &lane.vssb_channels {
            let ch = site.channels.iter().find(|c| &c.name == name).unwrap().clone();
            let share = lateral(lane_idx, ch.girder - 1) * STRAIN_PER_KNM;
            site.weigh.influence_lines.push(InfluenceLine {
                lane: lane.id,
                channel: Some(ch.name.clone()),
                x0_m: 0.0,
                dx_m: dx,
                microstrain_per_kn: (0..n)
                    .map(|k| share * beam.il(ch.x_m, k as f64 * dx))
                    .collect(),
                source: "closed form".into(),
                lateral_y_m: None,
            });
        }
    }
    site
}

/// Lateral share of girder g (0-based 0..4) for a vehicle in lane 0 or 1, or (2) on the
/// roadway's centre line.
pub fn lateral(lane: usize, girder: usize) -> f64 {
    let l1 = [0.3, 0.4, 0.2, 0.1];
    match lane {
        0 => l1[girder],
        1 => l1[3 - girder],
        _ => [0.15, 0.35, 0.35, 0.15][girder],
    }
}

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random_range(1e-12..1.0);
    let u2: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
}

/// µε per kN·m of girder moment share.
pub const STRAIN_PER_KNM: f64 = 0.15;

/// Generates the channel-major window (site channel order) for the passages.
pub fn generate(
    beam: Beam,
    site: &Site,
    passages: &[Passage],
    dy: Dynamics,
    duration: f64,
) -> Vec<Vec<f64>> {
    let fs = site.sample_rate_hz;
    let n = (duration * fs).round() as usize;
    let len = beam.length();
    let mut rng = ChaCha8Rng::seed_from_u64(dy.seed);
    let phases: Vec<Vec<(f64, f64)>> = passages
        .iter()
        .map(|p| {
            p.truck
                .loads
                .iter()
                .map(|_| (rng.random_range(0.0..2.0 * PI), rng.random_range(0.0..2.0 * PI)))
                .collect()
        })
        .collect();
    let mut out = Vec::new();
    for ch in &site.channels {
        let g = ch.girder - 1;
        let mut sig = vec![0.0; n];
        let mut peak: f64 = 0.0;
        for (p, ph) in passages.iter().zip(&phases) {
            let share = lateral(p.lane, g) * STRAIN_PER_KNM;
            let offs = p.truck.offsets();
            for (i, s) in sig.iter_mut().enumerate() {
                let t = i as f64 / fs;
                let mut stat = 0.0;
                let mut dynv = 0.0;
                for (k, (load, off)) in p.truck.loads.iter().zip(&offs).enumerate() {
                    let a = p.travel(t) - off;
                    let il = beam.il(ch.x_m, a);
                    if il == 0.0 {
                        continue;
                    }
                    let f = 1.0
                        + dy.bounce * (2.0 * PI * dy.bounce_hz * t + ph[k].0).sin()
                        + dy.hop * (2.0 * PI * dy.hop_hz * t + ph[k].1).sin();
                    stat += load * il;
                    dynv += load * f * il;
                }
                peak = peak.max(stat.abs() * share);
                *s += dynv * share;
            }
        }
        // First mode: excited at the first entry, decaying.
        if dy.mode > 0.0 {
            let t_e = passages.iter().map(|p| p.t_enter).fold(f64::MAX, f64::min);
            let w = 2.0 * PI * dy.mode_hz;
            let shape =
                beam.mode1(ch.x_m) / beam.mode1(len / 4.0).abs().max(beam.mode1(len / 2.0).abs());
            for (i, s) in sig.iter_mut().enumerate() {
                let t = i as f64 / fs - t_e;
                if t > 0.0 {
                    *s += dy.mode * peak * shape * (-dy.zeta * w * t).exp() * (w * t).sin();
                }
            }
        }
        if dy.noise > 0.0 {
            let active: Vec<f64> = sig.iter().copied().filter(|v| v.abs() > 1e-9).collect();
            let rms =
                (active.iter().map(|v| v * v).sum::<f64>() / active.len().max(1) as f64).sqrt();
            for s in sig.iter_mut() {
                *s += dy.noise * rms * gauss(&mut rng);
            }
        }
        out.push(sig);
    }
    out
}

/// Window duration covering the passages with margins.
pub fn duration(beam: Beam, passages: &[Passage]) -> f64 {
    passages
        .iter()
        .map(|p| {
            let d = beam.length() + p.truck.length();
            // Time to travel d at constant acceleration (the slower root of the travel).
            let t = if p.accel == 0.0 {
                d / p.speed
            } else {
                2.0 * d / (p.speed + (p.speed * p.speed + 2.0 * p.accel * d).sqrt())
            };
            p.t_enter + t + 0.5
        })
        .fold(0.0, f64::max)
}

/// Reported spacings expected for a truck: groups (spacings < `res`) at their load-weighted
/// position (Eq. 17).
pub fn expected_spacings(t: &Truck, res: f64) -> Vec<f64> {
    let offs = t.offsets();
    let mut pos: Vec<(f64, f64)> = Vec::new(); // (weighted offset sum, load)
    let mut last_off = f64::NEG_INFINITY;
    for (o, l) in offs.iter().zip(&t.loads) {
        if o - last_off < res
            && let Some(p) = pos.last_mut()
        {
            p.0 += o * l;
            p.1 += l;
        } else {
            pos.push((o * l, *l));
        }
        last_off = *o;
    }
    let c: Vec<f64> = pos.iter().map(|p| p.0 / p.1).collect();
    c.windows(2).map(|w| w[1] - w[0]).collect()
}
