//! A case directory as `bwim simulate` writes it (site.toml + recording.csv), read by the
//! examples that take one.

/// The site and each channel's samples (µε) of case directory `dir`.
pub fn load(dir: &str) -> (bwim_site::Site, Vec<Vec<f64>>) {
    let site = bwim_site::load(std::path::Path::new(&format!("{dir}/site.toml"))).unwrap();
    let text = std::fs::read_to_string(format!("{dir}/recording.csv")).unwrap();
    let mut data: Vec<Vec<f64>> = vec![Vec::new(); site.channels.len()];
    for line in text.lines().skip(1) {
        for (c, v) in line.split(',').skip(1).enumerate() {
            data[c].push(v.parse().unwrap());
        }
    }
    (site, data)
}
