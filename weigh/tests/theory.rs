//! Theoretical influence lines against closed forms.
#![allow(clippy::unwrap_used)]

mod common;

use bwim_site::{Bridge, Section, Support};
use bwim_weigh::{BeamModel, IlTable, WeighError, moment_influence, theoretical_influence_line};

fn bridge(spans: Vec<f64>, supports: Vec<Support>) -> Bridge {
    Bridge {
        spans_m: spans,
        supports,
        width_m: 8.0,
        girder_y_m: vec![1.0, 3.0, 5.0, 7.0],
        section: Some(Section { elastic_modulus_pa: 30e9, inertia_m4: 0.2, y_bottom_m: 0.6 }),
        diaphragm_x_m: None,
    }
}

fn xs(length: f64, n: usize) -> Vec<f64> {
    (0..=n).map(|k| length * k as f64 / n as f64).chain([3.3, 7.77, 12.345]).collect()
}

#[test]
fn simply_supported_moment_is_the_closed_form() {
    let (l, c) = (20.0, 7.0);
    let b = bridge(vec![l], vec![Support::Pinned, Support::Pinned]);
    let x = xs(l, 80);
    let m = moment_influence(&b, c, &x).unwrap();
    for (xi, mi) in x.iter().zip(&m) {
        let exact = if *xi <= c { xi * (l - c) / l } else { c * (l - xi) / l };
        assert!((mi - exact).abs() < 1e-10, "x = {xi}: {mi} vs {exact}");
    }
}

#[test]
fn two_span_continuous_moment_is_the_three_moment_solution() {
    let (l1, l2, c) = (18.0, 24.0, 8.0);
    let b = bridge(vec![l1, l2], vec![Support::Pinned; 3]);
    let x = xs(l1 + l2, 120);
    let m = moment_influence(&b, c, &x).unwrap();
    for (xi, mi) in x.iter().zip(&m) {
        // Three-moment equation: 2·M_B·(L1 + L2) = −(load term); M_B hogging (negative).
        let exact = if *xi <= l1 {
            let a = *xi;
            let mb = -a * (l1 * l1 - a * a) / (2.0 * l1 * (l1 + l2));
            let ss = if a <= c { a * (l1 - c) / l1 } else { c * (l1 - a) / l1 };
            ss + mb * c / l1
        } else {
            let d = l1 + l2 - xi;
            let mb = -d * (l2 * l2 - d * d) / (2.0 * l2 * (l1 + l2));
            mb * c / l1
        };
        assert!((mi - exact).abs() < 1e-9, "x = {xi}: {mi} vs {exact}");
    }
}

#[test]
fn fixed_ends_and_cantilever() {
    // Fixed–fixed beam, load P at a: M(a) = 2·P·a²·b²/L³ under the load.
    let l = 12.0;
    let b = bridge(vec![l], vec![Support::Fixed, Support::Fixed]);
    for a in [3.0, 6.0, 8.5] {
        let m = moment_influence(&b, a, &[a]).unwrap()[0];
        let bb = l - a;
        assert!((m - 2.0 * a * a * bb * bb / l.powi(3)).abs() < 1e-10, "{a}: {m}");
    }
    // Cantilever (fixed at 0, free at L): moment at the root = −x.
    let free = Support::Elastic { vertical_n_per_m: 0.0, rotational_nm_per_rad: 0.0 };
    let b = bridge(vec![l], vec![Support::Fixed, free]);
    let m = moment_influence(&b, 0.0, &[0.0, 4.0, 12.0]).unwrap();
    for (x, mi) in [0.0, 4.0, 12.0].iter().zip(&m) {
        assert!((mi + x).abs() < 1e-9, "{x}: {mi}");
    }
}

#[test]
fn stiff_elastic_supports_approach_pinned_and_soft_middle_support_approaches_one_span() {
    let (l1, l2, c) = (15.0, 15.0, 7.5);
    let x = xs(30.0, 60);
    let stiff = Support::Elastic { vertical_n_per_m: 1e15, rotational_nm_per_rad: 0.0 };
    let a = moment_influence(&bridge(vec![l1, l2], vec![stiff; 3]), c, &x).unwrap();
    let p = moment_influence(&bridge(vec![l1, l2], vec![Support::Pinned; 3]), c, &x).unwrap();
    for (u, v) in a.iter().zip(&p) {
        assert!((u - v).abs() < 1e-5, "{u} vs {v}");
    }
    let soft = Support::Elastic { vertical_n_per_m: 0.0, rotational_nm_per_rad: 0.0 };
    let b = bridge(vec![l1, l2], vec![Support::Pinned, soft, Support::Pinned]);
    let m = moment_influence(&b, c, &x).unwrap();
    for (xi, mi) in x.iter().zip(&m) {
        let exact = if *xi <= c { xi * (30.0 - c) / 30.0 } else { c * (30.0 - xi) / 30.0 };
        assert!((mi - exact).abs() < 1e-8, "{xi}: {mi} vs {exact}");
    }
}

#[test]
fn mechanism_and_bad_section_are_errors() {
    let free = Support::Elastic { vertical_n_per_m: 0.0, rotational_nm_per_rad: 0.0 };
    let b = bridge(vec![10.0], vec![Support::Pinned, free]);
    assert!(matches!(BeamModel::new(&b, 5.0), Err(WeighError::Theory(_))));
    let b = bridge(vec![10.0], vec![Support::Pinned, Support::Pinned]);
    assert!(BeamModel::new(&b, 11.0).is_err());
    assert!(BeamModel::new(&b, f64::NAN).is_err());
}

#[test]
fn lane_line_is_total_moment_strain_in_microstrain_per_kn() {
    let site = common::site();
    let il = theoretical_influence_line(&site, 1).unwrap();
    assert_eq!(il.channel, None);
    let t = IlTable::new(&il, bwim_site::Interpolation::Linear, 20.0).unwrap();
    // Σε = M·y_b/(E·I): a 1 kN load at midspan gives M = 5 kN·m.
    let expect = 1000.0 * 5.0 * 0.6 / (30e9 * 0.2) * 1e6;
    assert!((t.eval(10.0) - expect).abs() < 1e-12 * expect, "{}", t.eval(10.0));
    for x in [0.0, 1.234, 4.0, 13.3, 19.99, 20.0] {
        let exact = if x <= 10.0 { x / 2.0 } else { (20.0 - x) / 2.0 } * expect / 5.0;
        assert!((t.eval(x) - exact).abs() < 1e-12 * expect, "x = {x}");
    }
    // Weighing channels that do not cover every girder: no theoretical sum line.
    let mut s2 = site.clone();
    s2.lanes[0].weigh_channels.pop();
    assert!(matches!(theoretical_influence_line(&s2, 1), Err(WeighError::Theory(_))));
    let mut s3 = site.clone();
    s3.bridge.section = None;
    assert!(theoretical_influence_line(&s3, 1).is_err());
    assert!(theoretical_influence_line(&site, 9).is_err());
}
