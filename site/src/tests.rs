use super::*;

pub(crate) fn paper_site_toml() -> String {
    let mut s = String::from(
        r#"name = "test"
sample_rate_hz = 512.0
[bridge]
spans_m = [20.0]
supports = [{ kind = "pinned" }, { kind = "pinned" }]
width_m = 8.5
girder_y_m = [1.0, 3.1, 5.4, 7.5]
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
    s
}

#[test]
fn paper_site_parses_and_round_trips() {
    let site = Site::from_toml_str(&paper_site_toml()).expect("valid site");
    assert_eq!(site.channels.len(), 10);
    assert_eq!(site.bridge.length_m(), 20.0);
    let again = Site::from_toml_str(&site.to_toml_string().expect("serialise")).expect("reparse");
    assert_eq!(site, again);
}

fn err_of(text: &str) -> String {
    match Site::from_toml_str(text) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn unknown_key_is_rejected() {
    let e = err_of(&(paper_site_toml().replacen("width_m", "colour = 1\nwidth_m", 1)));
    assert!(e.contains("colour"), "{e}");
}

#[test]
fn zero_sample_rate_is_rejected() {
    let e = err_of(&paper_site_toml().replace("sample_rate_hz = 512.0", "sample_rate_hz = 0.0"));
    assert!(e.contains("sample_rate_hz"), "{e}");
}

#[test]
fn missing_vssb_channel_is_named() {
    let e = err_of(&paper_site_toml().replacen("\"G2_x14\"]", "\"G2_x99\"]", 1));
    assert!(e.contains("lane[0].vssb_channels[3]") && e.contains("G2_x99"), "{e}");
}

#[test]
fn decreasing_positions_are_rejected() {
    let e = err_of(&paper_site_toml().replacen(
        "[\"G2_x8\", \"G2_x10\", \"G2_x12\", \"G2_x14\"]",
        "[\"G2_x8\", \"G2_x12\", \"G2_x10\", \"G2_x14\"]",
        1,
    ));
    assert!(e.contains("must increase"), "{e}");
}

#[test]
fn diaphragm_stations_parse_and_bad_ones_are_named() {
    let with = |xs: &str| {
        paper_site_toml().replacen("width_m", &format!("diaphragm_x_m = {xs}\nwidth_m"), 1)
    };
    let site = Site::from_toml_str(&with("[0.0, 10.0, 20.0]")).expect("valid site");
    assert_eq!(site.bridge.diaphragm_x_m, Some(vec![0.0, 10.0, 20.0]));
    let again = Site::from_toml_str(&site.to_toml_string().expect("serialise")).expect("reparse");
    assert_eq!(site, again);
    let e = err_of(&with("[0.0, 10.0, 10.0]"));
    assert!(e.contains("bridge.diaphragm_x_m[2]") && e.contains("increase"), "{e}");
    let e = err_of(&with("[0.0, 25.0]"));
    assert!(e.contains("bridge.diaphragm_x_m[1]") && e.contains("on the bridge"), "{e}");
}

#[test]
fn chain_on_two_girders_is_rejected() {
    let e = err_of(&paper_site_toml().replacen("\"G2_x14\"]", "\"G3_x14\"]", 1));
    assert!(e.contains("one girder"), "{e}");
}

#[test]
fn channel_off_the_bridge_is_rejected() {
    let e = err_of(&paper_site_toml().replacen("x_m = 8.0", "x_m = 28.0", 1));
    assert!(e.contains("channel[0].x_m"), "{e}");
}

// Regressions found by tests/never_panics.rs (mutations of the paper site that were accepted).

#[test]
fn absurd_sample_rate_is_rejected() {
    for fs in ["1e308", "9223372036854775807", "2e6"] {
        let e = err_of(
            &paper_site_toml().replace("sample_rate_hz = 512.0", &format!("sample_rate_hz = {fs}")),
        );
        assert!(e.contains("sample_rate_hz"), "{e}");
    }
    let ok = paper_site_toml().replace("sample_rate_hz = 512.0", "sample_rate_hz = 1e6");
    assert!(Site::from_toml_str(&ok).is_ok());
}

#[test]
fn lane_id_zero_is_rejected() {
    let e = err_of(&paper_site_toml().replacen("id = 1", "id = 0", 1));
    assert!(e.contains("lane[0].id"), "{e}");
}

#[test]
fn a_negative_split_gap_is_rejected() {
    let e = err_of(&format!("{}\n[classify]\nsplit_min_gap_m = -1.0\n", paper_site_toml()));
    assert!(e.contains("classify.split_min_gap_m"), "{e}");
    let ok = format!("{}\n[classify]\nsplit_min_gap_m = 0.0\n", paper_site_toml());
    assert_eq!(
        Site::from_toml_str(&ok).expect("a zero gap is valid").classify.split_min_gap_m,
        0.0
    );
}

#[test]
fn identify_counts_are_bounded() {
    // (key, values refused, a value taken, the default)
    let cases = [
        ("interferer_passes", [0, 11], 3, 2),
        ("stage_threads", [0, 9], 4, 2),
        ("group_max_axles", [0, 65], 4, 3),
    ];
    for (key, bad, good, default) in cases {
        let with = |n: i64| format!("{}\n[identify]\n{key} = {n}\n", paper_site_toml());
        for b in bad {
            let e = err_of(&with(b));
            assert!(e.contains(&format!("identify.{key}")), "{key} = {b}: {e}");
        }
        let read = |text: &str| {
            let site = Site::from_toml_str(text).expect("valid");
            match key {
                "interferer_passes" => site.identify.interferer_passes,
                "group_max_axles" => site.identify.group_max_axles,
                _ => site.identify.stage_threads,
            }
        };
        assert_eq!(read(&with(good)), good as usize, "{key}");
        assert_eq!(read(&paper_site_toml()), default, "{key}: the default");
    }
}

#[test]
fn the_vibration_band_and_envelope_are_checked() {
    let with = |line: &str| format!("{}\n[identify]\n{line}\n", paper_site_toml());
    for bad in ["vibration_band_hz = [0.0, 15.0]", "vibration_band_hz = [8.0, 4.0]"] {
        let e = err_of(&with(bad));
        assert!(e.contains("identify.vibration_band_hz"), "{bad}: {e}");
    }
    for bad in ["vibration_envelope_terms = 0", "vibration_envelope_terms = 7"] {
        let e = err_of(&with(bad));
        assert!(e.contains("identify.vibration_envelope_terms"), "{bad}: {e}");
    }
    let site = Site::from_toml_str(&with("vibration_band_hz = [2.0, 9.5]")).expect("valid");
    assert_eq!(site.identify.vibration_band_hz, [2.0, 9.5]);
    let default = Site::from_toml_str(&paper_site_toml()).expect("valid");
    assert!(default.identify.outer_axle_vibration && !default.identify.gauge_speed_vibration);
}

#[test]
fn classify_scheme_is_checked_and_a_table_file_is_read() {
    let site = Site::from_toml_str(&paper_site_toml()).expect("valid site");
    assert_eq!(site.classify.scheme, "fhwa13");
    let e = err_of(&format!("{}\n[classify]\nscheme = \"fhwa-13\"\n", paper_site_toml()));
    assert!(e.contains("classify.scheme") && e.contains("fhwa-13"), "{e}");
    let eur =
        Site::from_toml_str(&format!("{}\n[classify]\nscheme = \"eur13\"\n", paper_site_toml()))
            .expect("eur13 is a scheme");
    assert_eq!(eur.classify.scheme, "eur13");
    // A table file next to the site file is read into `classify.table`.
    let dir = std::env::temp_dir().join(format!("bwim-site-classify-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::fs::write(dir.join("classes.toml"), "# my table\n").expect("write table");
    let text = format!("{}\n[classify]\ntable_file = \"classes.toml\"\n", paper_site_toml());
    std::fs::write(dir.join("site.toml"), text).expect("write site");
    let loaded = crate::load(&dir.join("site.toml"));
    let both =
        format!("{}\n[classify]\ntable = \"\"\ntable_file = \"classes.toml\"\n", paper_site_toml());
    std::fs::write(dir.join("both.toml"), both).expect("write site");
    let both = crate::load(&dir.join("both.toml"));
    std::fs::remove_dir_all(&dir).ok();
    let loaded = loaded.expect("loads");
    assert_eq!(loaded.classify.table.as_deref(), Some("# my table\n"));
    assert_eq!(loaded.classify.table_file, None, "read, then cleared");
    let e = both.expect_err("inline and file").to_string();
    assert!(e.contains("classify.table_file"), "{e}");
}

#[test]
fn raw_log_defaults_and_round_trip() {
    let site = Site::from_toml_str(&paper_site_toml()).expect("valid site");
    assert_eq!(site.raw_log, RawLogSettings::default());
    assert!(site.raw_log.enabled);
    assert_eq!(site.raw_log.max_bytes, 2 << 30);
    let text = paper_site_toml()
        + "[raw_log]\nenabled = false\ndir = \"/var/lib/bwim/raw\"\nmax_bytes = 1000000\n\
           max_age_s = 3600.0\nsegment_bytes = 100000\nsegment_s = 60.0\n\
           sync = \"every_blocks\"\nsync_every_blocks = 8\n";
    let site = Site::from_toml_str(&text).expect("valid raw_log");
    let want = RawLogSettings {
        enabled: false,
        dir: "/var/lib/bwim/raw".into(),
        max_bytes: 1_000_000,
        max_age_s: 3600.0,
        segment_bytes: 100_000,
        segment_s: 60.0,
        sync: RawLogSync::EveryBlocks,
        sync_every_blocks: 8,
    };
    assert_eq!(site.raw_log, want);
    let again = Site::from_toml_str(&site.to_toml_string().expect("serialise")).expect("reparse");
    assert_eq!(site, again);
}

#[test]
fn raw_log_errors_name_the_key() {
    for (table, key) in [
        ("dir = \"\"", "raw_log.dir"),
        ("segment_bytes = 100", "raw_log.segment_bytes"),
        ("max_bytes = 4096\nsegment_bytes = 8192", "raw_log.max_bytes"),
        ("max_age_s = 0.0", "raw_log.max_age_s"),
        ("segment_s = -1.0", "raw_log.segment_s"),
        ("segment_s = 1e300", "raw_log.segment_s"),
        ("sync = \"every_blocks\"\nsync_every_blocks = 0", "raw_log.sync_every_blocks"),
        ("colour = 1", "colour"),
        ("sync = \"sometimes\"", "sometimes"),
    ] {
        let e = err_of(&(paper_site_toml() + "[raw_log]\n" + table + "\n"));
        assert!(e.contains(key), "{table}: {e}");
    }
}

#[test]
fn raw_log_dir_is_relative_to_the_site_file() {
    use std::path::Path;
    let s = RawLogSettings::default();
    assert_eq!(s.resolve_dir(Path::new("/srv/site/site.toml")), Path::new("/srv/site/bwim-raw"));
    assert_eq!(s.resolve_dir(Path::new("site.toml")), Path::new("bwim-raw"));
    let abs = RawLogSettings { dir: "/data/raw".into(), ..s };
    assert_eq!(abs.resolve_dir(Path::new("/srv/site/site.toml")), Path::new("/data/raw"));
}

#[test]
fn a_speed_at_either_bound_is_at_the_bound() {
    let s =
        crate::IdentifySettings { min_speed_mps: 2.0, max_speed_mps: 45.0, ..Default::default() };
    assert!(s.at_speed_bound(45.0));
    assert!(s.at_speed_bound(2.0005));
    assert!(!s.at_speed_bound(44.0));
    assert!(!s.at_speed_bound(20.0));
}

#[test]
fn lateral_station_lines_are_checked_and_may_share_a_channel() {
    let line = |y: Option<f64>| {
        let y = y.map_or(String::new(), |y| format!("lateral_y_m = {y}\n"));
        format!(
            "[[weigh.influence_line]]\nlane = 1\nchannel = \"G2_x10\"\nx0_m = 0.0\ndx_m = 10.0\n\
             microstrain_per_kn = [0.0, 1.0, 0.0]\n{y}"
        )
    };
    // The centre line and two stations of one lane and channel: three lines.
    let ok = paper_site_toml() + &line(None) + &line(Some(3.0)) + &line(Some(3.5));
    let site = Site::from_toml_str(&ok).expect("stations beside the centre line");
    let ys: Vec<_> = site.weigh.influence_lines.iter().map(|l| l.lateral_y_m).collect();
    assert_eq!(ys, [None, Some(3.0), Some(3.5)]);
    // The same station twice, and a station off the deck (8.5 m wide), are named.
    let e = err_of(&(paper_site_toml() + &line(Some(3.0)) + &line(Some(3.0))));
    assert!(e.contains("influence_line[1]") && e.contains("lateral position"), "{e}");
    let e = err_of(&(paper_site_toml() + &line(Some(9.0))));
    assert!(e.contains("influence_line[0].lateral_y_m") && e.contains("deck"), "{e}");
}
