//! Influence-line calibration (matrix method) on noise-free and noisy runs.
#![allow(clippy::unwrap_used)]

mod common;

use bwim_site::{InfluenceLine, Interpolation};
use bwim_weigh::{CalibrationRun, IlTable, VehicleAxles, Weigher, Window, calibrate};
use common::{FS, lines, site, window};

const N: usize = 2048;

fn runs_data(
    site: &bwim_site::Site,
    ils: &[InfluenceLine],
) -> Vec<(VehicleAxles, Vec<f64>, Vec<f64>)> {
    let trucks = [
        (vec![0.0, 5.2], vec![62.0, 105.0], 15.0, 0.4),
        (vec![0.0, 3.8, 5.1], vec![58.0, 92.0, 90.0], 22.0, 0.6),
        (vec![0.0, 4.5, 10.0, 11.3], vec![50.0, 80.0, 75.0, 75.0], 18.5, 0.3),
    ];
    trucks
        .into_iter()
        .map(|(offsets, loads, speed, t0)| {
            let v = VehicleAxles {
                lane: 1,
                speed_mps: speed,
                accel_mps2: 0.0,
                t0_s: t0,
                axle_offsets_m: offsets,
                groups: vec![],
                lateral_y_m: None,
                straddling: false,
            };
            let data = window(site, ils, &[(v.clone(), loads.clone())], N);
            (v, loads, data)
        })
        .collect()
}

fn max_error(cal: &InfluenceLine, truth: &InfluenceLine) -> (f64, f64) {
    let t = IlTable::new(truth, Interpolation::Linear, 20.0).unwrap();
    let c = IlTable::new(cal, Interpolation::Linear, 20.0).unwrap();
    let xs: Vec<f64> = (0..=400).map(|k| k as f64 * 0.05).collect();
    let peak = xs.iter().map(|&x| t.eval(x).abs()).fold(0.0, f64::max);
    let err = xs.iter().map(|&x| (c.eval(x) - t.eval(x)).abs()).fold(0.0, f64::max);
    (err, peak)
}

#[test]
fn calibration_recovers_the_line_from_noise_free_runs() {
    let s = site();
    let ils = lines(&s, true);
    let data = runs_data(&s, &ils);
    let runs: Vec<CalibrationRun> = data
        .iter()
        .map(|(v, w, d)| CalibrationRun {
            window: Window::new(d, 10, FS).unwrap(),
            vehicle: v.clone(),
            axle_loads_kn: w.clone(),
        })
        .collect();
    let cal = calibrate(&s, 1, None, &runs).unwrap();
    assert_eq!(cal.source, "calibrated");
    assert!((cal.dx_m - 0.1).abs() < 1e-12 && cal.microstrain_per_kn.len() == 201);
    let truth = ils.iter().find(|l| l.lane == 1 && l.channel.is_none()).unwrap();
    let (err, peak) = max_error(&cal, truth);
    println!("sum line: max error {err:.3e} of peak {peak:.4} ({:.2e})", err / peak);
    assert!(err < 1e-3 * peak);
    assert!(
        cal.microstrain_per_kn[0].abs() < 1e-9 * peak
            && cal.microstrain_per_kn[200].abs() < 1e-9 * peak
    );

    // One channel's line.
    let cal = calibrate(&s, 1, Some("G2_x10"), &runs).unwrap();
    assert_eq!(cal.channel.as_deref(), Some("G2_x10"));
    let truth = ils.iter().find(|l| l.lane == 1 && l.channel.as_deref() == Some("G2_x10")).unwrap();
    let (err, peak) = max_error(&cal, truth);
    println!("channel line: max error {err:.3e} of peak {peak:.4} ({:.2e})", err / peak);
    assert!(err < 1e-3 * peak);
}

#[test]
fn a_calibrated_line_weighs_a_truck() {
    let s = site();
    let ils = lines(&s, true);
    let data = runs_data(&s, &ils);
    let runs: Vec<CalibrationRun> = data
        .iter()
        .map(|(v, w, d)| CalibrationRun {
            window: Window::new(d, 10, FS).unwrap(),
            vehicle: v.clone(),
            axle_loads_kn: w.clone(),
        })
        .collect();
    let cal = calibrate(&s, 1, None, &runs).unwrap();
    let v = common::truck(1, 0.5, 21.0);
    let d = window(&s, &ils, &[(v.clone(), common::WEIGHTS.to_vec())], N);
    let r = &Weigher::new(&s, &[cal])
        .unwrap()
        .weigh(&Window::new(&d, 10, FS).unwrap(), &[v], None)
        .unwrap()[0];
    let gvw: f64 = common::WEIGHTS.iter().sum();
    assert!(common::rel(r.gvw_kn, gvw) < 2e-3, "{}", r.gvw_kn);
}

#[test]
fn noisy_runs_give_a_close_line() {
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let s = site();
    let ils = lines(&s, true);
    let mut data = runs_data(&s, &ils);
    let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(5);
    let noise = Normal::new(0.0, 0.5).unwrap();
    for (_, _, d) in &mut data {
        d.iter_mut().for_each(|v| *v += noise.sample(&mut rng));
    }
    let runs: Vec<CalibrationRun> = data
        .iter()
        .map(|(v, w, d)| CalibrationRun {
            window: Window::new(d, 10, FS).unwrap(),
            vehicle: v.clone(),
            axle_loads_kn: w.clone(),
        })
        .collect();
    let cal = calibrate(&s, 1, None, &runs).unwrap();
    let truth = ils.iter().find(|l| l.lane == 1 && l.channel.is_none()).unwrap();
    let (err, peak) = max_error(&cal, truth);
    println!("noisy sum line: max error {err:.3e} of peak {peak:.4} ({:.2e})", err / peak);
    assert!(err < 0.03 * peak);
}

#[test]
fn calibration_input_errors() {
    let s = site();
    let ils = lines(&s, true);
    let data = runs_data(&s, &ils);
    let (v, w, d) = &data[0];
    let run = |v: VehicleAxles, w: Vec<f64>| CalibrationRun {
        window: Window::new(d, 10, FS).unwrap(),
        vehicle: v,
        axle_loads_kn: w,
    };
    assert!(calibrate(&s, 1, None, &[]).is_err());
    assert!(calibrate(&s, 2, None, &[run(v.clone(), w.clone())]).is_err(), "lane mismatch");
    assert!(calibrate(&s, 1, None, &[run(v.clone(), vec![1.0])]).is_err(), "loads mismatch");
    assert!(calibrate(&s, 1, Some("nope"), &[run(v.clone(), w.clone())]).is_err());
    assert!(calibrate(&s, 9, None, &[run(v.clone(), w.clone())]).is_err());
    let mut far = v.clone();
    far.t0_s = 100.0;
    assert!(calibrate(&s, 1, None, &[run(far, w.clone())]).is_err(), "never on the bridge");
}
