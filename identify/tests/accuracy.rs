//! Robustness on dynamic, noisy synthetic signals: p95 of speed and spacing errors and
//! axle-count success over trucks, speeds and seeds.
#![allow(clippy::unwrap_used)]

mod common;

use bwim_identify::{Identifier, Window};
use bwim_site::{IdentifySettings, SpeedMethod};
use common::*;

const XS: [f64; 4] = [8.0, 10.0, 12.0, 14.0];

pub struct Stats {
    pub speed: Vec<f64>,
    pub spacing: Vec<f64>,
    pub count_ok: usize,
    pub cases: usize,
}

fn p95(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    v[((v.len() as f64 * 0.95).ceil() as usize).min(v.len()) - 1]
}

fn measure(
    settings: IdentifySettings,
    noise: f64,
    seeds: u64,
    speeds: &[f64],
    dynamic: bool,
) -> Stats {
    let beam = Beam::Simple(20.0);
    let mut site = site(beam, &XS);
    site.identify = settings;
    // The generator is a 1-D beam: no transverse member passes forces at the gauges.
    site.identify.transfer_force_x_m = Some(Vec::new());
    let id = Identifier::new(&site).unwrap();
    let mut st = Stats { speed: vec![], spacing: vec![], count_ok: 0, cases: 0 };
    for (ti, truck) in
        [Truck::two_axle(), Truck::three_axle(), Truck::five_axle()].into_iter().enumerate()
    {
        let exp = expected_spacings(&truck, 2.0);
        for &v in speeds {
            for seed in 0..seeds {
                let p = vec![Passage::steady(truck.clone(), 0, v, 0.5)];
                let mut dy = if dynamic { Dynamics::rough(noise, 0) } else { Dynamics::none() };
                dy.noise = noise;
                dy.seed = seed * 1000 + ti as u64 * 100 + v as u64;
                let data = generate(beam, &site, &p, dy, duration(beam, &p));
                let out = id.identify(&Window::raw(512.0, &data)).unwrap();
                st.cases += 1;
                let Some(r) = out.iter().find(|r| r.lane == 1) else { continue };
                st.speed.push(((r.speed_mps - v) / v).abs());
                let spacings = r.group_equivalent_spacings_m();
                if out.len() == 1 && spacings.len() == exp.len() {
                    st.count_ok += 1;
                    for (a, b) in spacings.iter().zip(&exp) {
                        st.spacing.push(((a - b) / b).abs());
                    }
                }
            }
        }
    }
    st
}

fn report(name: &str, st: &Stats) -> (f64, f64, f64) {
    let (ps, pa) = (p95(&st.speed), p95(&st.spacing));
    let maxs = st.speed.iter().fold(0.0, |m: f64, x| m.max(*x));
    let ok = st.count_ok as f64 / st.cases as f64;
    eprintln!(
        "{name}: speed p95 {:.2} % max {:.2} %, spacing p95 {:.2} %, axle count {}/{} ({:.1} %)",
        100.0 * ps,
        100.0 * maxs,
        100.0 * pa,
        st.count_ok,
        st.cases,
        100.0 * ok
    );
    (ps, pa, ok)
}

#[test]
#[ignore]
fn explore() {
    let speeds = [10.0, 15.0, 20.0, 25.0, 30.0];
    for (name, s) in [
        ("model_fit", IdentifySettings::default()),
        (
            "peak_times",
            IdentifySettings { speed_method: SpeedMethod::PeakTimes, ..Default::default() },
        ),
        (
            "xcorr",
            IdentifySettings { speed_method: SpeedMethod::CrossCorrelation, ..Default::default() },
        ),
    ] {
        for noise in [0.0, 0.05, 0.10] {
            let st = measure(s.clone(), noise, 4, &speeds, true);
            report(&format!("{name} noise {noise}"), &st);
        }
    }
}

fn measure_dy(settings: IdentifySettings, dy0: Dynamics, seeds: u64, speeds: &[f64]) -> Stats {
    let beam = Beam::Simple(20.0);
    let mut site = site(beam, &XS);
    site.identify = settings;
    // The generator is a 1-D beam: no transverse member passes forces at the gauges.
    site.identify.transfer_force_x_m = Some(Vec::new());
    let id = Identifier::new(&site).unwrap();
    let mut st = Stats { speed: vec![], spacing: vec![], count_ok: 0, cases: 0 };
    for (ti, truck) in
        [Truck::two_axle(), Truck::three_axle(), Truck::five_axle()].into_iter().enumerate()
    {
        let exp = expected_spacings(&truck, 2.0);
        for &v in speeds {
            for seed in 0..seeds {
                let p = vec![Passage::steady(truck.clone(), 0, v, 0.5)];
                let mut dy = dy0;
                dy.seed = seed * 1000 + ti as u64 * 100 + v as u64;
                let data = generate(beam, &site, &p, dy, duration(beam, &p));
                let out = id.identify(&Window::raw(512.0, &data)).unwrap();
                st.cases += 1;
                let Some(r) = out.iter().find(|r| r.lane == 1) else { continue };
                st.speed.push(((r.speed_mps - v) / v).abs());
                if std::env::var("SHOW").is_ok() {
                    eprintln!(
                        "truck {ti} v {v} seed {seed}: n {} v {:.3} sp {:?} grp {:?} amps {:?}",
                        out.len(),
                        r.speed_mps,
                        r.spacings_m,
                        r.is_group,
                        r.amplitudes
                    );
                }
                let spacings = r.group_equivalent_spacings_m();
                if out.len() == 1 && spacings.len() == exp.len() {
                    st.count_ok += 1;
                    for (a, b) in spacings.iter().zip(&exp) {
                        st.spacing.push(((a - b) / b).abs());
                    }
                }
            }
        }
    }
    st
}

#[test]
#[ignore]
fn explore_effects() {
    let speeds = [10.0, 20.0, 30.0];
    let base = Dynamics::none();
    let mut s = IdentifySettings::default();
    if std::env::var("GLOBAL").is_ok() {
        s.fit_signal = bwim_site::FitSignal::IsolatedThenGlobal;
    }
    if let Ok(o) = std::env::var("GMODES") {
        s.global_nuisance_modes = o.parse().unwrap();
    }
    if let Ok(o) = std::env::var("KNOT") {
        s.global_load_knot_s = o.parse().unwrap();
    }
    if let Ok(o) = std::env::var("LOADORDER") {
        s.load_variation_order = o.parse().unwrap();
    }
    if let Ok(o) = std::env::var("MODES") {
        s.nuisance_modes = o.parse().unwrap();
    }
    if let Ok(o) = std::env::var("LOWPASS") {
        s.fit_lowpass_cycles = Some(o.parse().unwrap());
    }
    let only = std::env::var("ONLY").unwrap_or_default();
    for (name, dy) in [
        ("mode", Dynamics { mode: 0.03, ..base }),
        ("bounce", Dynamics { bounce: 0.1, ..base }),
        ("hop", Dynamics { hop: 0.05, ..base }),
        ("noise5", Dynamics { noise: 0.05, ..base }),
    ] {
        if !only.is_empty() && only != name {
            continue;
        }
        let st = measure_dy(s.clone(), dy, 2, &speeds);
        report(name, &st);
    }
}

/// Dynamic signals (bounce ±10 % at 2 Hz, hop ±5 % at 12 Hz, first mode 3 % at 5 Hz), no
/// noise: bounds reached on this generator (the targets, 1 % / 2 %, are not met: see the
/// crate's notes).
#[test]
fn dynamic_without_noise() {
    let st = measure(IdentifySettings::default(), 0.0, 1, &[10.0, 20.0, 30.0], true);
    let (ps, pa, ok) = report("dynamic, no noise", &st);
    assert!(ok >= 1.0, "axle count success {ok}");
    assert!(ps < 0.04, "speed p95 {ps}");
    assert!(pa < 0.05, "spacing p95 {pa}");
}

/// Dynamic signals with 5 % white noise: the model fit counts axles far better than the
/// paper's peak-time method, at a speed error of the same order (noise-limited).
#[test]
fn dynamic_with_noise_beats_peak_times_on_axle_count() {
    let speeds = [10.0, 20.0, 30.0];
    let fit = measure(IdentifySettings::default(), 0.05, 1, &speeds, true);
    let (ps, pa, ok) = report("model fit, 5 % noise", &fit);
    let paper = measure(
        IdentifySettings { speed_method: SpeedMethod::PeakTimes, ..Default::default() },
        0.05,
        1,
        &speeds,
        true,
    );
    let (_, _, ok_paper) = report("peak times, 5 % noise", &paper);
    assert!(ok >= 0.85, "axle count success {ok}");
    assert!(ok > ok_paper + 0.2, "model fit {ok} vs peak times {ok_paper}");
    assert!(ps < 0.12, "speed p95 {ps}");
    assert!(pa < 0.15, "spacing p95 {pa}");
}
