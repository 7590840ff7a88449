//! The library of trucks used in the paper's numerical simulations (parameters and the design
//! choices are in the [module documentation](super)).

use super::{AxleParams, BodyParams, TruckParams, VehicleModel};
use std::fmt;
use std::str::FromStr;

/// The paper's three trucks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum TruckKind {
    /// Rigid 2-axle truck, GVW 73.5 kN, axle spacing 7.90 m.
    #[serde(alias = "2-axle")]
    TwoAxle,
    /// HS20-44 tractor–semitrailer, 35.6 + 142.3 + 142.3 kN, spacings 4.27 / 4.27 m.
    #[serde(alias = "3-axle")]
    ThreeAxle,
    /// 5-axle tractor–semitrailer with a rear tridem, GVW 392.4 kN, spacings 3.0/5.065/1.1/1.1 m.
    #[serde(alias = "5-axle")]
    FiveAxle,
}

const KN: f64 = 1e3;
/// Suspension damping of every library axle (N·s/m).
const SUSPENSION_DAMPING: f64 = 1.0 * KN;
/// Tyre damping of every library axle (N·s/m).
const TYRE_DAMPING: f64 = 10.0 * KN;
/// Distance between the two wheel lines of every library truck (m).
pub const LIBRARY_TRACK_M: f64 = 1.80;

fn axle(offset_m: f64, mass_kg: f64, body: usize, ks_kn: f64, kt_kn: f64) -> AxleParams {
    AxleParams {
        offset_m,
        mass_kg,
        body,
        suspension_stiffness_n_per_m: ks_kn * KN,
        suspension_damping_ns_per_m: SUSPENSION_DAMPING,
        tyre_stiffness_n_per_m: kt_kn * KN,
        tyre_damping_ns_per_m: TYRE_DAMPING,
    }
}

fn body(mass_kg: f64, pitch_inertia_kg_m2: f64, cg_offset_m: f64) -> BodyParams {
    BodyParams { mass_kg, pitch_inertia_kg_m2, cg_offset_m }
}

impl TruckKind {
    /// All library trucks.
    pub const ALL: [TruckKind; 3] = [TruckKind::TwoAxle, TruckKind::ThreeAxle, TruckKind::FiveAxle];

    /// Name used in records and settings ("2-axle", "3-axle", "5-axle").
    pub fn name(&self) -> &'static str {
        match self {
            TruckKind::TwoAxle => "2-axle",
            TruckKind::ThreeAxle => "3-axle",
            TruckKind::FiveAxle => "5-axle",
        }
    }

    /// Physical parameters of the truck.
    pub fn params(&self) -> TruckParams {
        match self {
            TruckKind::TwoAxle => TruckParams {
                name: self.name().to_string(),
                bodies: vec![body(5692.35, 40000.0, 5.4054)],
                axles: vec![
                    axle(0.0, 700.0, 0, 400.0, 1750.0),
                    axle(7.90, 1100.0, 0, 1000.0, 3500.0),
                ],
                hitches_m: vec![],
                track_m: LIBRARY_TRACK_M,
            },
            TruckKind::ThreeAxle => TruckParams {
                name: self.name().to_string(),
                bodies: vec![body(4500.0, 4604.0, 1.4908), body(25240.16, 13083.0, 6.5379)],
                axles: vec![
                    axle(0.0, 700.0, 0, 400.0, 1750.0),
                    axle(4.27, 1100.0, 0, 1000.0, 3500.0),
                    axle(8.54, 1100.0, 1, 1000.0, 3500.0),
                ],
                hitches_m: vec![4.27],
                track_m: LIBRARY_TRACK_M,
            },
            TruckKind::FiveAxle => TruckParams {
                name: self.name().to_string(),
                bodies: vec![body(4500.0, 8000.0, 0.8516), body(31450.0, 16302.0, 6.7840)],
                axles: vec![
                    axle(0.0, 700.0, 0, 400.0, 1750.0),
                    axle(3.0, 1100.0, 0, 1000.0, 3500.0),
                    axle(8.065, 750.0, 1, 530.93, 3500.0),
                    axle(9.165, 750.0, 1, 530.93, 3500.0),
                    axle(10.265, 750.0, 1, 530.93, 3500.0),
                ],
                hitches_m: vec![2.6],
                track_m: LIBRARY_TRACK_M,
            },
        }
    }

    /// The assembled model (the library parameters are valid: checked by the tests).
    pub fn model(&self) -> VehicleModel {
        self.params().assemble()
    }
}

impl fmt::Display for TruckKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Error for an unknown truck name.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown truck `{0}` (expected 2-axle, 3-axle or 5-axle)")]
pub struct UnknownTruck(pub String);

impl FromStr for TruckKind {
    type Err = UnknownTruck;

    /// Accepts "2-axle", "2", "two-axle", "2axle", "2_axle", "TwoAxle" (any case), and likewise for
    /// 3 and 5.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let norm: String = s
            .trim()
            .chars()
            .filter(|c| !matches!(c, '-' | '_' | ' '))
            .flat_map(char::to_lowercase)
            .collect();
        match norm.as_str() {
            "2" | "2axle" | "two" | "twoaxle" => Ok(TruckKind::TwoAxle),
            "3" | "3axle" | "three" | "threeaxle" => Ok(TruckKind::ThreeAxle),
            "5" | "5axle" | "five" | "fiveaxle" => Ok(TruckKind::FiveAxle),
            _ => Err(UnknownTruck(s.to_string())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::TruckKind;

    #[test]
    fn scenario_files_may_name_trucks_as_the_command_line_does() {
        for (text, kind) in [
            ("\"2-axle\"", TruckKind::TwoAxle),
            ("\"TwoAxle\"", TruckKind::TwoAxle),
            ("\"3-axle\"", TruckKind::ThreeAxle),
            ("\"5-axle\"", TruckKind::FiveAxle),
        ] {
            assert_eq!(serde_json::from_str::<TruckKind>(text).ok(), Some(kind), "{text}");
        }
        assert!(serde_json::from_str::<TruckKind>("\"4-axle\"").is_err());
    }
}
