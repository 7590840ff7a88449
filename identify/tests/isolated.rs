//! Property: the isolated strain (Eq. 13) of a single moving load equals the triangle of
//! Eq. 11 (the moment at O of a simply supported beam PQ) for any supports and unequal spacings.
#![allow(clippy::unwrap_used)]

mod common;

use bwim_identify::chain::Chain;
use common::*;

fn triangle(sp: f64, so: f64, sq: f64, a: f64) -> f64 {
    if a <= sp || a >= sq {
        0.0
    } else if a <= so {
        (a - sp) * (sq - so) / (sq - sp)
    } else {
        (sq - a) * (so - sp) / (sq - sp)
    }
}

#[test]
fn isolated_strain_is_the_eq11_triangle_for_any_supports() {
    for (beam, xs) in [
        (Beam::Simple(20.0), vec![8.0, 10.0, 12.0, 14.0]),
        (Beam::Simple(20.0), vec![7.0, 8.5, 11.5, 12.0, 14.5]),
        (Beam::TwoSpan(15.0), vec![4.0, 6.0, 7.0, 10.0]),
        (Beam::TwoSpan(15.0), vec![17.0, 19.5, 21.0, 22.0]),
        (Beam::FixedFixed(20.0), vec![3.0, 5.0, 8.0, 9.0]),
    ] {
        let site = site(beam, &xs);
        let chain = Chain::new(&site, 0).unwrap();
        let v = 10.0;
        let p = [Passage::steady(Truck { loads: vec![100.0], spacings: vec![] }, 0, v, 0.1)];
        let data = generate(beam, &site, &p, Dynamics::none(), duration(beam, &p));
        let iso = chain.isolated(&data);
        let share = lateral(0, 1) * STRAIN_PER_KNM * 100.0;
        let mut max_err: f64 = 0.0;
        for (k, vb) in chain.vssbs.iter().enumerate() {
            let (sp, so, sq) = (chain.s[vb.idx[0]], chain.s[vb.idx[1]], chain.s[vb.idx[2]]);
            for (i, e) in iso[k].iter().enumerate() {
                let a = v * (i as f64 / 512.0 - 0.1);
                let expect = share * triangle(sp, so, sq, a);
                max_err = max_err.max((e - expect).abs());
                // The library's own response agrees with the closed form too.
                let model = share * vb.response.eval(a).0 / 1.0;
                assert!(
                    (model - expect).abs() < 1e-9,
                    "{beam:?} {xs:?}: response {model} vs {expect}"
                );
            }
        }
        assert!(max_err < 1e-9, "{beam:?} {xs:?}: max error {max_err}");
    }
}

/// Closed-form moment influence line at `xg` of a simply supported span `l`, load at `x`.
fn ss_moment(l: f64, xg: f64, x: f64) -> f64 {
    if x <= 0.0 || x >= l {
        0.0
    } else if x <= xg {
        x * (l - xg) / l
    } else {
        xg * (l - x) / l
    }
}

/// Responses built from per-channel influence lines equal the triangles when the lines are the
/// 1-D beam's (so the line path adds nothing but the deck's own load sharing), and a chain with
/// a line missing falls back to the triangles.
#[test]
fn responses_from_channel_lines_equal_the_triangles_on_a_beam() {
    let l = 20.0;
    let xs = [7.0, 8.5, 11.5, 12.0, 14.5];
    let mut site = site(Beam::Simple(l), &xs);
    let chain = Chain::new(&site, 0).unwrap();
    assert!(chain.gauge_lines(&site).is_none(), "no lines yet");
    let dx = 0.05;
    let n = (l / dx).round() as usize + 1;
    for &c in &chain.channels {
        let ch = &site.channels[c];
        site.weigh.influence_lines.push(bwim_site::InfluenceLine {
            lane: chain.lane,
            channel: Some(ch.name.clone()),
            x0_m: 0.0,
            dx_m: dx,
            microstrain_per_kn: (0..n).map(|k| ss_moment(l, ch.x_m, k as f64 * dx)).collect(),
            source: "closed form".into(),
            lateral_y_m: None,
        });
    }
    let lines = chain.gauge_lines(&site).expect("every gauge has a line");
    let tri = chain.isolated_basis(&[]).unwrap();
    let from_lines = chain.isolated_basis_with(&[], Some(&lines), false).unwrap();
    assert!(from_lines.nuisance.is_empty());
    assert!(!tri.nuisance.is_empty(), "the triangles carry the transfer-force groups");
    assert_eq!(tri.components.len(), from_lines.components.len());
    let mut worst: f64 = 0.0;
    for k in 0..=400 {
        let s = k as f64 * 0.05;
        for (a, b) in tri.responses.iter().zip(&from_lines.responses) {
            worst = worst.max((a.eval(s).0 - b.eval(s).0).abs() / a.max_abs());
        }
        for (ca, cb) in tri.components.iter().zip(&from_lines.components) {
            for (a, b) in ca.iter().zip(cb) {
                worst = worst.max((a.eval(s).0 - b.eval(s).0).abs() / a.max_abs().max(1e-12));
            }
        }
    }
    assert!(worst < 1e-9, "largest relative difference {worst:e}");
}
