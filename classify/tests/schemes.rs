//! The built-in schemes: they parse and validate, representative vehicles of every class get
//! the right code, and boundaries fall on the documented side.

use bwim_classify::{Class, ClassTable, TableError, VehicleAxles};

fn table(name: &str) -> ClassTable {
    ClassTable::builtin(name).expect("built-in table is valid")
}

/// One vehicle: label, spacings (m), axle weights (kN), expected fhwa13 and eur13 codes.
struct Case {
    label: &'static str,
    spacings: &'static [f64],
    weights: &'static [f64],
    fhwa: u32,
    eur: u32,
}

const fn case(
    label: &'static str,
    spacings: &'static [f64],
    weights: &'static [f64],
    fhwa: u32,
    eur: u32,
) -> Case {
    Case { label, spacings, weights, fhwa, eur }
}

/// Representative vehicles (0 = the scheme has no class for it).
const CASES: &[Case] = &[
    case("motorcycle", &[1.45], &[1.2, 1.5], 1, 1),
    case("car", &[2.7], &[7.0, 6.0], 2, 1),
    case("van / pickup", &[3.6], &[12.0, 11.0], 3, 2),
    case("2-axle coach", &[7.3], &[50.0, 95.0], 4, 4),
    case("2-axle city bus 5.9 m", &[5.9], &[45.0, 85.0], 5, 4),
    case("3-axle coach with tag axle", &[7.2, 1.4], &[70.0, 110.0, 60.0], 4, 4),
    case("articulated bus", &[5.9, 6.7], &[60.0, 100.0, 90.0], 8, 4),
    case("2-axle rigid truck (brief: 4.5 m, 170 kN)", &[4.5], &[55.0, 115.0], 5, 5),
    case("3-axle rigid, tandem 1.3 m behind steer", &[4.5, 1.3], &[60.0, 90.0, 90.0], 6, 6),
    case("4-axle rigid, steer + tridem", &[4.5, 1.3, 1.3], &[60.0, 80.0, 80.0, 80.0], 7, 0),
    case("4-axle rigid 8x4 twin steer", &[1.95, 3.5, 1.35], &[70.0, 70.0, 90.0, 90.0], 7, 7),
    case("2S1 / 2+1", &[4.27, 9.0], &[40.0, 100.0, 100.0], 8, 8),
    case("2S2 / 2+2", &[3.8, 7.5, 1.3], &[55.0, 110.0, 80.0, 80.0], 8, 9),
    case("3S1", &[3.6, 1.35, 8.0], &[55.0, 80.0, 80.0, 90.0], 8, 13),
    case("2-2 truck + drawbar trailer", &[5.0, 5.5, 4.5], &[60.0, 100.0, 80.0, 80.0], 8, 13),
    case("3S2 / 3+2", &[3.6, 1.35, 7.2, 1.31], &[55.0, 80.0, 80.0, 75.0, 75.0], 9, 11),
    case("2S3 / 2+3", &[3.6, 6.5, 1.31, 1.31], &[60.0, 110.0, 75.0, 75.0, 75.0], 9, 10),
    case("3-2 truck + full trailer", &[4.5, 1.3, 5.0, 4.5], &[60.0, 85.0, 85.0, 70.0, 70.0], 9, 13),
    case("3S3 / 3+3", &[3.7, 1.35, 7.0, 1.31, 1.31], &[60.0, 80.0, 80.0, 60.0, 60.0, 60.0], 10, 12),
    case("2S1-2 double", &[3.5, 6.5, 3.0, 6.5], &[50.0, 90.0, 80.0, 80.0, 80.0], 11, 0),
    case("3S1-2 double", &[3.6, 1.3, 6.5, 3.0, 6.5], &[50.0, 70.0, 70.0, 80.0, 80.0, 80.0], 12, 0),
    case(
        "7-axle combination",
        &[3.6, 1.3, 6.0, 1.3, 3.0, 1.3],
        &[60.0, 80.0, 80.0, 70.0, 70.0, 70.0, 70.0],
        13,
        13,
    ),
    case("car + 1-axle trailer", &[2.7, 3.8], &[7.0, 6.0, 5.0], 2, 3),
    case("van + 2-axle trailer", &[3.4, 3.5, 0.8], &[10.0, 10.0, 8.0, 8.0], 3, 3),
    case("2D + 1-axle trailer", &[4.0, 5.0], &[25.0, 35.0, 10.0], 5, 8),
];

#[test]
fn builtin_schemes_parse_and_validate() {
    for name in ["fhwa13", "eur13"] {
        let t = table(name);
        assert_eq!(t.name(), name);
        assert_eq!(t.classes().len(), 13, "{name}");
        assert_eq!(t.validate(), Ok(()));
        // Every class is reachable by at least one rule.
        for c in t.classes() {
            assert!(t.rules().iter().any(|r| r.code == c.code), "{name}: class {}", c.code);
        }
        // Serialised and parsed back, the table is unchanged.
        let text = t.to_toml_string().expect("serialises");
        assert_eq!(ClassTable::from_toml_str(&text), Ok(t), "{name}");
    }
    assert!(matches!(ClassTable::builtin("swiss10"), Err(TableError::UnknownBuiltin(..))));
}

#[test]
fn representative_vehicles_get_their_class() {
    let (fhwa, eur) = (table("fhwa13"), table("eur13"));
    let mut fhwa_seen = [false; 14];
    let mut eur_seen = [false; 14];
    for c in CASES {
        let v = VehicleAxles::new(c.spacings).with_axle_weights(c.weights);
        assert_eq!(fhwa.classify(&v).code(), c.fhwa, "fhwa13: {}", c.label);
        assert_eq!(eur.classify(&v).code(), c.eur, "eur13: {}", c.label);
        fhwa_seen[c.fhwa as usize] = true;
        eur_seen[c.eur as usize] = true;
    }
    assert!(fhwa_seen[1..].iter().all(|&s| s), "a FHWA class without a case: {fhwa_seen:?}");
    assert!(eur_seen[1..].iter().all(|&s| s), "an EUR class without a case: {eur_seen:?}");
}

#[test]
fn class_names_come_from_the_table() {
    let t = table("fhwa13");
    let class = t.classify(&VehicleAxles::new(&[3.8, 1.3, 9.5, 1.3]).with_gvw(300.0));
    assert_eq!(class, Class::Classified { code: 9, name: "Five-axle single-trailer trucks" });
    assert_eq!(
        t.matching_rule(&VehicleAxles::new(&[3.8, 1.3, 9.5, 1.3]).with_gvw(300.0))
            .map(|(_, r)| r.label.as_str()),
        Some("3S2")
    );
}

fn fhwa2(spacing: f64, gvw: Option<f64>) -> u32 {
    let t = table("fhwa13");
    let s = [spacing];
    let v = VehicleAxles::new(&s);
    t.classify(&gvw.map_or(v, |g| v.with_gvw(g))).code()
}

#[test]
fn fhwa_two_axle_boundaries() {
    assert_eq!(fhwa2(1.83, Some(10.0)), 1, "shared boundary goes to the motorcycle rule");
    assert_eq!(fhwa2(1.83, None), 0, "an unweighed vehicle reaches no weighed rule");
    assert_eq!(fhwa2(1.84, Some(4.0)), 2, "the lightest car");
    assert_eq!(fhwa2(7.1, Some(3.9)), 0, "lighter than any four-wheeled vehicle");
    assert_eq!(fhwa2(1.2, Some(10.1)), 0, "heavier than any motorcycle, shorter than any car");
    assert_eq!(fhwa2(1.84, Some(10.0)), 2);
    assert_eq!(fhwa2(3.08, Some(10.0)), 2);
    assert_eq!(fhwa2(3.09, Some(10.0)), 3);
    assert_eq!(fhwa2(12.19, Some(10.0)), 3);
    assert_eq!(fhwa2(12.20, Some(10.0)), 0, "longer than any 2-axle vehicle");
    assert_eq!(fhwa2(4.0, Some(35.6)), 5, "8 kips is a truck");
    assert_eq!(fhwa2(4.0, Some(35.5)), 3);
    assert_eq!(fhwa2(7.04, Some(89.0)), 4, "bus: wheelbase and GVW both at their minimum");
    assert_eq!(fhwa2(7.04, Some(88.9)), 5);
    assert_eq!(fhwa2(7.03, Some(150.0)), 5);
}

#[test]
fn fhwa_combination_boundaries() {
    let t = table("fhwa13");
    let code = |s: &[f64], gvw: f64| t.classify(&VehicleAxles::new(s).with_gvw(gvw)).code();
    // 2S1 needs 20 kips; lighter, the same geometry is a 2-axle truck with a trailer.
    assert_eq!(code(&[4.27, 4.27], 89.0), 8);
    assert_eq!(code(&[4.27, 4.27], 88.9), 5);
    assert_eq!(code(&[4.27, 4.27], 53.4), 3, "shared boundary: the pickup rule is listed first");
    // Tandem spacing limit 1.92 m: a 3S2 whose drive tandem is spread further is no 3S2.
    assert_eq!(code(&[3.8, 1.92, 9.5, 1.3], 300.0), 9);
    assert_eq!(code(&[3.8, 1.93, 9.5, 1.3], 300.0), 0);
    // 2S3 vs 2S1-2: the third spacing decides (tridem axle vs. dolly).
    assert_eq!(code(&[3.6, 6.5, 1.82, 1.3], 300.0), 9);
    assert_eq!(code(&[3.6, 6.5, 1.93, 6.5], 300.0), 11);
}

#[test]
fn eur_boundaries() {
    let t = table("eur13");
    let code = |s: &[f64], w: &[f64]| t.classify(&VehicleAxles::new(s).with_axle_weights(w)).code();
    // Tractor vs rigid truck with trailer: the first spacing 4.6 m.
    assert_eq!(code(&[4.6, 6.0], &[50.0, 100.0, 80.0]), 8);
    assert_eq!(code(&[4.61, 6.0], &[50.0, 100.0, 80.0]), 13);
    // Bus needs first axle >= 35 kN and GVW >= 100 kN.
    assert_eq!(code(&[6.5], &[35.0, 65.0]), 4);
    assert_eq!(code(&[6.5], &[34.9, 70.0]), 5);
    assert_eq!(code(&[6.5], &[40.0, 59.9]), 5);
    // Semi-trailer group spacing: up to 1.8 m.
    assert_eq!(code(&[3.0, 5.0, 1.8, 1.8], &[50.0, 110.0, 70.0, 70.0, 70.0]), 10);
    assert_eq!(code(&[3.0, 5.0, 1.81, 1.8], &[50.0, 110.0, 70.0, 70.0, 70.0]), 0);
    // Articulated vehicles are at most 15.5 m from first to last axle.
    assert_eq!(code(&[3.5, 9.0, 1.5, 1.5], &[50.0, 110.0, 70.0, 70.0, 70.0]), 10);
    assert_eq!(code(&[4.0, 10.0, 1.5, 1.5], &[50.0, 110.0, 70.0, 70.0, 70.0]), 0);
    // Light vehicle with trailer: GVW below 60 kN; from 60 kN (the shared boundary goes to the
    // rule listed first) the same geometry reads as a 2+1 tractor semi-trailer.
    assert_eq!(code(&[2.7, 3.8], &[20.0, 20.0, 19.9]), 3);
    assert_eq!(code(&[2.7, 3.8], &[20.0, 20.0, 20.0]), 8);
    // Motorcycle: wheelbase up to 1.8 m and GVW up to 10 kN; nothing else is that short.
    assert_eq!(code(&[1.5], &[4.0, 6.0]), 1);
    assert_eq!(code(&[1.5], &[4.0, 6.1]), 0);
    assert_eq!(code(&[1.81], &[15.0, 15.0]), 1, "a car");
}

#[test]
fn unweighed_vehicles_reach_only_weight_free_rules() {
    for name in ["fhwa13", "eur13"] {
        let t = table(name);
        // A heavy 2-axle truck without weights cannot be told from a van in either scheme.
        assert_ne!(t.classify(&VehicleAxles::new(&[4.5])).code(), 5, "{name}");
        // Seven axles need no weight.
        assert_eq!(t.classify(&VehicleAxles::new(&[3.6, 1.3, 6.0, 1.3, 3.0, 1.3])).code(), 13);
    }
}
