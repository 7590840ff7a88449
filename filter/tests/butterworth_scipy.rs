//! Golden tests against scipy 1.17 (`fixtures/butterworth.txt`, generated once by
//! `fixtures/gen.py`): `butter(N, fc, output='sos', fs=fs)`, `sosfilt_zi`, `sosfiltfilt`
//! (default odd padding) and `sosfilt` from a zero and a steady state. Also: scipy's
//! short-signal rule and sci-rs's own `sosfiltfilt_dyn` as a second reference.
#![allow(clippy::unwrap_used)]

use std::collections::HashMap;

use bwim_filter::{FilterError, Lowpass, Sosfilt};

struct Case {
    signal: String,
    order: usize,
    cutoff: f64,
    fs: f64,
    rows: HashMap<String, Vec<f64>>,
}

fn parse() -> (HashMap<String, Vec<f64>>, Vec<Case>) {
    let text = include_str!("fixtures/butterworth.txt");
    let mut signals = HashMap::new();
    let mut cases: Vec<Case> = Vec::new();
    let mut current_signal: Option<String> = None;
    for line in text.lines() {
        if line.starts_with('#') || line.trim().is_empty() {
            continue;
        }
        let mut it = line.split_whitespace();
        let key = it.next().unwrap();
        match key {
            "signal" => current_signal = Some(it.next().unwrap().to_string()),
            "x" => {
                let v: Vec<f64> = it.map(|t| t.parse().unwrap()).collect();
                signals.insert(current_signal.take().unwrap(), v);
            }
            "case" => {
                let f: Vec<&str> = it.collect();
                cases.push(Case {
                    signal: f[0].to_string(),
                    order: f[1].parse().unwrap(),
                    cutoff: f[2].parse().unwrap(),
                    fs: f[3].parse().unwrap(),
                    rows: HashMap::new(),
                });
            }
            _ => {
                let v: Vec<f64> = it.map(|t| t.parse().unwrap()).collect();
                cases.last_mut().unwrap().rows.insert(key.to_string(), v);
            }
        }
    }
    (signals, cases)
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

fn peak(a: &[f64]) -> f64 {
    a.iter().map(|v| v.abs()).fold(0.0, f64::max)
}

#[test]
fn fixture_has_the_expected_cases() {
    let (signals, cases) = parse();
    assert_eq!(signals.len(), 5);
    assert_eq!(cases.len(), 14);
}

#[test]
fn coefficients_and_steady_state_match_scipy() {
    let (_, cases) = parse();
    let mut worst: f64 = 0.0;
    for c in &cases {
        let lp = Lowpass::design(c.order, c.cutoff, c.fs).unwrap();
        let sos = &c.rows["sos"];
        assert_eq!(lp.sections().len() * 6, sos.len(), "{} order {}", c.signal, c.order);
        for (k, s) in lp.sections().iter().enumerate() {
            let r = &sos[6 * k..6 * k + 6];
            assert_eq!(r[3], 1.0);
            let ours = [s.b[0], s.b[1], s.b[2], s.a[0], s.a[1]];
            let theirs = [r[0], r[1], r[2], r[4], r[5]];
            for (a, b) in ours.iter().zip(theirs) {
                // Relative to the section's largest coefficient (b2 or a2 may be exactly 0).
                let scale = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let rel = (a - b).abs() / scale;
                worst = worst.max(rel);
                assert!(rel <= 1e-13, "{} order {}: {a} vs {b}", c.signal, c.order);
            }
        }
        let zi = &c.rows["zi"];
        for (k, z) in lp.steady_state().iter().enumerate() {
            for j in 0..2 {
                let t = zi[2 * k + j];
                assert!((z[j] - t).abs() <= 1e-12 * t.abs().max(1.0), "zi {} vs {t}", z[j]);
            }
        }
    }
    eprintln!("worst relative coefficient difference: {worst:e}");
}

#[test]
fn filtfilt_matches_scipy_sosfiltfilt() {
    let (signals, cases) = parse();
    let mut worst: f64 = 0.0;
    for c in &cases {
        let x = &signals[&c.signal];
        let mut lp = Lowpass::design(c.order, c.cutoff, c.fs).unwrap();
        let mut y = vec![0.0; x.len()];
        lp.filtfilt(x, &mut y).unwrap();
        let expect = &c.rows["filtfilt"];
        let rel = max_abs_diff(&y, expect) / peak(x);
        worst = worst.max(rel);
        eprintln!("{} order {} fc {} fs {}: {rel:e}", c.signal, c.order, c.cutoff, c.fs);
        assert!(rel <= 1e-10, "{} order {} fc {}: {rel:e}", c.signal, c.order, c.cutoff);
        // In place gives the same.
        let mut z = x.clone();
        lp.filtfilt_in_place(&mut z).unwrap();
        assert_eq!(z, y);
        // So does the shared (`&self`) form, in a scratch buffer left dirty by a longer
        // signal: to the bit.
        let mut scratch = vec![f64::NAN; 2 * x.len() + 100];
        assert_eq!(lp.filtfilt_shared(x, &mut scratch).unwrap(), &y[..]);
    }
    eprintln!("worst filtfilt difference / peak: {worst:e}");
}

#[test]
fn sosfilt_matches_scipy_from_zero_and_steady_state_in_any_blocks() {
    let (signals, cases) = parse();
    let mut n = 0;
    for c in cases.iter().filter(|c| c.rows.contains_key("sosfilt_zero")) {
        n += 1;
        let x = &signals[&c.signal];
        let lp = Lowpass::design(c.order, c.cutoff, c.fs).unwrap();
        for (key, steady) in [("sosfilt_zero", false), ("sosfilt_steady", true)] {
            for block in [1usize, 7, 64, x.len()] {
                let mut f = Sosfilt::new(&lp);
                if steady {
                    f.reset_steady(x[0]);
                }
                let mut y = vec![0.0; x.len()];
                for (xb, yb) in x.chunks(block).zip(y.chunks_mut(block)) {
                    f.process(xb, yb).unwrap();
                }
                let rel = max_abs_diff(&y, &c.rows[key]) / peak(x);
                assert!(rel <= 1e-10, "{key} {} order {}: {rel:e}", c.signal, c.order);
            }
        }
    }
    assert_eq!(n, 3);
}

#[test]
fn short_signals_follow_scipys_rule() {
    // scipy: len must exceed padlen = 3·ntaps; ntaps = 2·n_sections + 1 − (odd order ? 1 : 0).
    for (order, pad) in [(1, 6), (2, 9), (3, 12), (4, 15), (5, 18), (8, 27)] {
        let mut lp = Lowpass::design(order, 6.0, 512.0).unwrap();
        assert_eq!(lp.pad_len(), pad, "order {order}");
        let x = vec![1.0; pad];
        let mut y = vec![0.0; pad];
        assert_eq!(
            lp.filtfilt(&x, &mut y),
            Err(FilterError::SignalTooShort { len: pad, pad_len: pad })
        );
        let x = vec![1.0; pad + 1];
        let mut y = vec![0.0; pad + 1];
        lp.filtfilt(&x, &mut y).unwrap();
    }
    let mut lp = Lowpass::design(4, 6.0, 512.0).unwrap();
    assert!(lp.filtfilt(&[], &mut []).is_err());
    assert_eq!(
        lp.filtfilt_shared(&[1.0; 15], &mut Vec::new()),
        Err(FilterError::SignalTooShort { len: 15, pad_len: 15 })
    );
}

#[test]
fn filtfilt_matches_sci_rs_sosfiltfilt_dyn() {
    use sci_rs::signal::filter::design::Sos;
    use sci_rs::signal::filter::sosfiltfilt_dyn;
    let (signals, cases) = parse();
    for c in &cases {
        let x = &signals[&c.signal];
        let mut lp = Lowpass::design(c.order, c.cutoff, c.fs).unwrap();
        let sos: Vec<Sos<f64>> =
            lp.sections().iter().map(|s| Sos::new(s.b, [1.0, s.a[0], s.a[1]])).collect();
        let theirs = sosfiltfilt_dyn(x.iter(), &sos);
        let mut y = vec![0.0; x.len()];
        lp.filtfilt(x, &mut y).unwrap();
        assert!(max_abs_diff(&y, &theirs) <= 1e-12 * peak(x));
    }
}

#[test]
fn design_rejects_impossible_parameters() {
    for (o, fc, fs) in [
        (0, 5.0, 512.0),
        (40, 5.0, 512.0),
        (4, 0.0, 512.0),
        (4, -1.0, 512.0),
        (4, 256.0, 512.0),
        (4, f64::NAN, 512.0),
        (4, 5.0, 0.0),
        (4, 5.0, f64::INFINITY),
    ] {
        assert!(matches!(Lowpass::design(o, fc, fs), Err(FilterError::Design(_))), "{o} {fc} {fs}");
    }
}
