//! Debug: identify one simulated case directory (site.toml + recording.csv, as `bwim simulate`
//! writes them) as one window. `probe DIR detect` also prints each chain's detection seeds.
#![allow(clippy::unwrap_used)]

mod case;
use bwim_identify::chain::Chain;
use bwim_identify::detect::detect;
use bwim_identify::{Identifier, Window};
fn main() {
    let dir = std::env::args().nth(1).unwrap();
    let seeds = std::env::args().nth(2).as_deref() == Some("detect");
    let (site, data) = case::load(&dir);
    if seeds {
        for li in 0..site.lanes.len() {
            let chain = Chain::new(&site, li).unwrap();
            let iso = chain.isolated(&data);
            let d = detect(&chain, &iso, site.sample_rate_hz, &site.identify, 0.0).unwrap();
            println!("chain {li}: σ {:.4} µε, xcorr speed {:?}", d.sigma, d.xcorr_speed);
            for s in &d.seeds {
                println!(
                    "  seed v {:.2} τ {:?} prominence/σ {:?}",
                    s.v, s.taus, s.prominence_sigma
                );
            }
        }
    }
    let id = Identifier::new(&site).unwrap();
    let w = Window::raw(site.sample_rate_hz, &data);
    for v in id.identify(&w).unwrap() {
        println!(
            "lane {} v {:.3} n {} sp {:?} amps {:?} cross {:.3} y {:?}",
            v.lane,
            v.speed_mps,
            v.axle_count,
            v.spacings_m,
            v.amplitudes,
            v.quality.cross_lane_ratio,
            v.quality.lateral_y_m
        );
    }
}
