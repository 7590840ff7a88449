//! Shared helpers of the integration tests: a test site, synthetic signals from influence
//! lines, trucks.
#![allow(dead_code, clippy::unwrap_used)]

use bwim_site::{InfluenceLine, Interpolation, Site};
use bwim_weigh::{IlTable, VehicleAxles, theoretical_influence_line};

pub const FS: f64 = 512.0;

/// The paper's 20 m, 4-girder site with 10 channels and a girder section.
pub fn site_toml(extra: &str) -> String {
    let mut s = String::from(
        r#"name = "test"
sample_rate_hz = 512.0
[bridge]
spans_m = [20.0]
supports = [{ kind = "pinned" }, { kind = "pinned" }]
width_m = 8.5
girder_y_m = [1.0, 3.1, 5.4, 7.5]
section = { elastic_modulus_pa = 30.0e9, inertia_m4 = 0.2, y_bottom_m = 0.6 }
"#,
    );
    for g in [2, 3] {
        for x in [8, 10, 12, 14] {
            s += &format!("[[channel]]\nname = \"G{g}_x{x}\"\ngirder = {g}\nx_m = {x}.0\n");
        }
    }
    for g in [1, 4] {
        s += &format!("[[channel]]\nname = \"G{g}_x10\"\ngirder = {g}\nx_m = 10.0\n");
    }
    for (id, g, y) in [(1, 2, 2.2), (2, 3, 6.3)] {
        s += &format!(
            "[[lane]]\nid = {id}\ncentre_y_m = {y}\nvssb_channels = [\"G{g}_x8\", \"G{g}_x10\", \"G{g}_x12\", \"G{g}_x14\"]\nweigh_channels = [\"G1_x10\", \"G2_x10\", \"G3_x10\", \"G4_x10\"]\n"
        );
    }
    s + extra
}

/// The test site, solving one weight per axle (`weigh.unknowns = "axles"`): the synthetic
/// trucks' group axles carry unequal weights that the tests recover one by one.
pub fn site() -> Site {
    let mut s = Site::from_toml_str(&site_toml("")).expect("test site is valid");
    s.weigh.unknowns = bwim_site::Unknowns::Axles;
    s
}

/// Lateral share of each girder (1..4) for a load in lane 1 or 2 (sums to 1).
pub fn share(lane: u32, girder: usize) -> f64 {
    let l1 = [0.38, 0.34, 0.19, 0.09];
    let l2 = [0.08, 0.2, 0.35, 0.37];
    if lane == 1 { l1[girder - 1] } else { l2[girder - 1] }
}

/// Theoretical sum lines of both lanes plus per-channel lines (sum line × lateral share).
pub fn lines(site: &Site, per_channel: bool) -> Vec<InfluenceLine> {
    let mut out = Vec::new();
    for lane in [1, 2] {
        let sum = theoretical_influence_line(site, lane).expect("theory");
        if per_channel {
            for g in 1..=4 {
                let mut il = sum.clone();
                il.channel = Some(format!("G{g}_x10"));
                il.microstrain_per_kn.iter_mut().for_each(|v| *v *= share(lane, g));
                out.push(il);
            }
        }
        out.push(sum);
    }
    out
}

pub fn truck(lane: u32, t0: f64, speed: f64) -> VehicleAxles {
    VehicleAxles {
        lane,
        speed_mps: speed,
        accel_mps2: 0.0,
        t0_s: t0,
        axle_offsets_m: vec![0.0, 3.6, 4.9, 11.2, 12.5],
        groups: vec![vec![0], vec![1, 2], vec![3, 4]],
        lateral_y_m: None,
        straddling: false,
    }
}

pub const WEIGHTS: [f64; 5] = [55.0, 85.0, 80.0, 72.0, 68.0];

/// Channel-major window of `samples` samples: each weighing channel's response to the
/// vehicles (per-channel lines), other channels zero.
pub fn window(
    site: &Site,
    lines: &[InfluenceLine],
    vehicles: &[(VehicleAxles, Vec<f64>)],
    samples: usize,
) -> Vec<f64> {
    let length = site.bridge.length_m();
    let nc = site.channels.len();
    let mut data = vec![0.0; nc * samples];
    for (c, ch) in site.channels.iter().enumerate() {
        for (v, w) in vehicles {
            let lane = site.lane(v.lane).unwrap();
            let Some(il) =
                lines.iter().find(|l| l.lane == v.lane && l.channel.as_deref() == Some(&ch.name))
            else {
                continue;
            };
            let t = IlTable::new(il, Interpolation::Linear, length).unwrap();
            for k in 0..samples {
                let time = k as f64 / FS;
                for (i, wi) in w.iter().enumerate() {
                    data[c * samples + k] +=
                        wi * t.eval(v.axle_x_m(i, time, lane.direction, length));
                }
            }
        }
    }
    data
}

pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}
