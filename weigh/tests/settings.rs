//! The weighing settings and influence lines in a site file (bwim-site's weigh.rs).
#![allow(clippy::unwrap_used)]

mod common;

use bwim_site::{Interpolation, SignalMode, Site, Unknowns, WeighSettings};

const WEIGH: &str = r#"
[weigh]
tikhonov = 0.01
signal_mode = "channels"
unknowns = "axles"
interpolation = "cubic"
noise_std_microstrain = 0.8
max_condition_number = 500.0
[[weigh.influence_line]]
lane = 1
channel = "G2_x10"
x0_m = 0.0
dx_m = 10.0
microstrain_per_kn = [0.0, 0.2, 0.0]
[[weigh.influence_line]]
lane = 1
x0_m = 0.0
dx_m = 10.0
microstrain_per_kn = [0.0, 0.5, 0.0]
"#;

#[test]
fn settings_parse_validate_and_round_trip() {
    let site = Site::from_toml_str(&common::site_toml(WEIGH)).unwrap();
    let w = &site.weigh;
    assert_eq!(w.signal_mode, SignalMode::Channels);
    assert_eq!(w.unknowns, Unknowns::Axles);
    assert_eq!(w.interpolation, Interpolation::Cubic);
    assert_eq!(w.noise_std_microstrain, Some(0.8));
    assert_eq!(w.min_quiet_samples, WeighSettings::default().min_quiet_samples);
    assert_eq!(w.influence_lines[0].channel.as_deref(), Some("G2_x10"));
    assert_eq!(w.influence_lines[1].channel, None);
    let again = Site::from_toml_str(&site.to_toml_string().unwrap()).unwrap();
    assert_eq!(site, again);
    // Defaults when [weigh] is absent.
    let plain = Site::from_toml_str(&common::site_toml("")).unwrap();
    assert_eq!(plain.weigh, WeighSettings::default());
    assert_eq!(plain.weigh.unknowns, Unknowns::Groups);
}

fn err_of(extra: &str) -> String {
    Site::from_toml_str(&common::site_toml(extra)).unwrap_err().to_string()
}

#[test]
fn bad_settings_are_named() {
    let e = err_of(&WEIGH.replace("\"G2_x10\"", "\"G9_x10\""));
    assert!(e.contains("weigh.influence_line[0].channel"), "{e}");
    let e = err_of(&WEIGH.replace("channel = \"G2_x10\"\n", ""));
    assert!(e.contains("second influence line"), "{e}");
    let e = err_of(&WEIGH.replace("max_condition_number = 500.0", "max_condition_number = -1.0"));
    assert!(e.contains("weigh.max_condition_number"), "{e}");
    let e = err_of("[weigh]\nmin_crossing_fraction = 1.5\n");
    assert!(e.contains("min_crossing_fraction"), "{e}");
    let e = err_of("[weigh]\nsignal_mode = \"both\"\n");
    assert!(e.contains("signal_mode") || e.contains("both"), "{e}");
}
