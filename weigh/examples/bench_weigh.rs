//! Times one weighing: a 5-axle truck, a 10-channel site, 512 Hz, a 4 s window; and a 40 s
//! window of twelve trucks in two lanes (60 unknowns: the dense traffic of `bwim soak`).
//! `cargo run --release -p bwim-weigh --example bench_weigh`. Prints µs per vehicle; asserts
//! nothing about time. Peak memory: `/usr/bin/time -v target/release/examples/bench_weigh`.

use std::time::Instant;

use bwim_site::{Interpolation, SignalMode, Site};
use bwim_weigh::{IlTable, VehicleAxles, Weigher, Window, theoretical_influence_line};

fn site() -> Result<Site, Box<dyn std::error::Error>> {
    let mut s = String::from(
        "name = \"bench\"\nsample_rate_hz = 512.0\n[bridge]\nspans_m = [20.0]\n\
         supports = [{ kind = \"pinned\" }, { kind = \"pinned\" }]\nwidth_m = 8.5\n\
         girder_y_m = [1.0, 3.1, 5.4, 7.5]\n\
         section = { elastic_modulus_pa = 30.0e9, inertia_m4 = 0.2, y_bottom_m = 0.6 }\n",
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
            "[[lane]]\nid = {id}\ncentre_y_m = {y}\nvssb_channels = [\"G{g}_x8\", \"G{g}_x10\", \
             \"G{g}_x12\", \"G{g}_x14\"]\nweigh_channels = [\"G1_x10\", \"G2_x10\", \"G3_x10\", \
             \"G4_x10\"]\n"
        );
    }
    Ok(Site::from_toml_str(&s)?)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let site = site()?;
    let shares = [[0.38, 0.34, 0.19, 0.09], [0.08, 0.2, 0.35, 0.37]];
    let mut lines = Vec::new();
    for lane in [1u32, 2] {
        let sum = theoretical_influence_line(&site, lane)?;
        for g in 1..=4 {
            let mut il = sum.clone();
            il.channel = Some(format!("G{g}_x10"));
            il.microstrain_per_kn.iter_mut().for_each(|v| *v *= shares[lane as usize - 1][g - 1]);
            lines.push(il);
        }
        lines.push(sum);
    }
    let truck = |lane, t0| VehicleAxles {
        lane,
        speed_mps: 20.0,
        accel_mps2: 0.0,
        t0_s: t0,
        axle_offsets_m: vec![0.0, 3.6, 4.9, 11.2, 12.5],
        groups: vec![vec![0], vec![1, 2], vec![3, 4]],
        lateral_y_m: None,
        straddling: false,
    };
    let weights = [55.0, 85.0, 80.0, 72.0, 68.0];
    let n = 2048;
    let nc = site.channels.len();
    let build = |vehicles: &[VehicleAxles],
                 n: usize|
     -> Result<Vec<f64>, Box<dyn std::error::Error>> {
        let mut data = vec![0.0; nc * n];
        for (c, ch) in site.channels.iter().enumerate() {
            for v in vehicles {
                let Some(il) = lines
                    .iter()
                    .find(|l| l.lane == v.lane && l.channel.as_deref() == Some(&ch.name))
                else {
                    continue;
                };
                let t = IlTable::new(il, Interpolation::Linear, 20.0)?;
                for k in 0..n {
                    for (i, w) in weights.iter().enumerate() {
                        data[c * n + k] +=
                            w * t.eval(v.axle_x_m(i, k as f64 / 512.0, Default::default(), 20.0));
                    }
                }
            }
        }
        Ok(data)
    };
    let one = [truck(1, 0.5)];
    let two = [truck(1, 0.5), truck(2, 0.9)];
    let d1 = build(&one, n)?;
    let d2 = build(&two, n)?;
    let many: Vec<VehicleAxles> = (0..12).map(|k| truck(1 + k % 2, 0.5 + 3.0 * k as f64)).collect();
    let d_many = build(&many, 40 * 512)?;
    let mut forced = site.clone();
    forced.weigh.signal_mode = SignalMode::Channels;
    let cases: [(&str, Weigher, &[f64], &[VehicleAxles]); 4] = [
        ("1 truck, weighing sum", Weigher::new(&site, &lines)?, &d1, &one),
        ("1 truck, 4 channels stacked", Weigher::new(&forced, &lines)?, &d1, &one),
        ("2 trucks (2 lanes), 4 channels stacked", Weigher::new(&site, &lines)?, &d2, &two),
        (
            "12 trucks (2 lanes) in 40 s, 4 channels stacked",
            Weigher::new(&site, &lines)?,
            &d_many,
            &many,
        ),
    ];
    for (name, w, data, vehicles) in cases {
        let win = Window::new(data, nc, 512.0)?;
        let reps = if vehicles.len() > 2 { 10 } else { 300 };
        let mut gvw = 0.0;
        let start = Instant::now();
        for _ in 0..reps {
            gvw = w.weigh(&win, vehicles, None)?[0].gvw_kn;
        }
        let us = start.elapsed().as_secs_f64() * 1e6 / (reps * vehicles.len()) as f64;
        println!("{name}: {us:.0} µs per vehicle (GVW of the first {gvw:.3} kN)");
    }
    Ok(())
}
