//! The evaluation matrix: which simulated scenarios `bwim eval` runs.
//!
//! The full matrix is the paper's (Table 1 and the noise study): 3 trucks × speeds 10–30 m/s ×
//! 4 road surface conditions × 2 loading positions (centre of the roadway = the paper's loading
//! position 1, centre of lane 1 = position 2) × noise 0/5/10 % × 10 seeds, plus the two-truck
//! cases of Tables 6 (head-to-head 0/5/10 m, equal speeds) and 7 (2-axle at 20 m/s, 3-axle at
//! 10–30 m/s), on the average road. Beyond the paper (its own limits: constant speed, one
//! vehicle per lane on the bridge): trucks accelerating or braking at ±0.5, ±1.0, ±1.5 m/s²
//! ([`Scenario::Accel`]) and two trucks following in one lane with a 5–15 m gap
//! ([`Scenario::Following`]), on the good road. A scenario is simulated once, clean; each
//! noise level is then added to the same clean strains, so the noise levels compare like with
//! like.

use bwim_sim::road::RoadClass;
use bwim_sim::vehicle::TruckKind;
use serde::Serialize;

/// Lateral loading position of a single truck.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Loading {
    /// Centre of the roadway (the paper's loading position 1; Tables 2–4).
    RoadwayCentre,
    /// Centre of lane 1 (the paper's loading position 2).
    Lane1Centre,
}

impl Loading {
    /// Short name.
    pub fn name(self) -> &'static str {
        match self {
            Loading::RoadwayCentre => "roadway-centre",
            Loading::Lane1Centre => "lane1-centre",
        }
    }
}

/// One simulated scenario (noise is added afterwards).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Scenario {
    /// One truck in lane 1 at a loading position.
    Single {
        /// Truck.
        truck: TruckKind,
        /// Speed (m/s).
        speed_mps: f64,
        /// Road surface.
        road: RoadClass,
        /// Loading position.
        loading: Loading,
        /// Seed of the road profile (and of the noise).
        seed: u64,
    },
    /// Table 6: 2-axle in lane 1, 3-axle in lane 2, same speed, head-to-head distance.
    Table6 {
        /// Head-to-head distance (m), the 2-axle truck ahead.
        head_to_head_m: f64,
        /// Speed of both (m/s).
        speed_mps: f64,
        /// Road surface.
        road: RoadClass,
        /// Seed.
        seed: u64,
    },
    /// Table 7: 2-axle in lane 1 at `speed_2axle_mps`, 3-axle in lane 2 at `speed_3axle_mps`.
    Table7 {
        /// 2-axle speed (m/s).
        speed_2axle_mps: f64,
        /// 3-axle speed (m/s).
        speed_3axle_mps: f64,
        /// Road surface.
        road: RoadClass,
        /// Seed.
        seed: u64,
    },
    /// One truck in the centre of lane 1 with a constant acceleration while on the bridge.
    Accel {
        /// Truck.
        truck: TruckKind,
        /// Speed when the front axle reaches the bridge (m/s).
        speed_mps: f64,
        /// Acceleration (m/s², negative = braking).
        accel_mps2: f64,
        /// Road surface.
        road: RoadClass,
        /// Seed.
        seed: u64,
    },
    /// Two trucks in the centre of lane 1 at one speed, the follower's front axle `gap_m`
    /// behind the leader's rear axle (one event: the gap is shorter than the bridge).
    Following {
        /// The truck ahead.
        lead: TruckKind,
        /// The truck behind.
        follower: TruckKind,
        /// Rear axle of the leader to front axle of the follower (m).
        gap_m: f64,
        /// Speed of both (m/s).
        speed_mps: f64,
        /// Road surface.
        road: RoadClass,
        /// Seed.
        seed: u64,
    },
}

impl Scenario {
    /// The seed of the scenario.
    pub fn seed(&self) -> u64 {
        match self {
            Scenario::Single { seed, .. }
            | Scenario::Table6 { seed, .. }
            | Scenario::Table7 { seed, .. }
            | Scenario::Accel { seed, .. }
            | Scenario::Following { seed, .. } => *seed,
        }
    }

    /// The road surface of the scenario.
    pub fn road(&self) -> RoadClass {
        match self {
            Scenario::Single { road, .. }
            | Scenario::Table6 { road, .. }
            | Scenario::Table7 { road, .. }
            | Scenario::Accel { road, .. }
            | Scenario::Following { road, .. } => *road,
        }
    }

    /// A two-truck case of the paper (Tables 6–7).
    pub fn is_paper_two_truck(&self) -> bool {
        matches!(self, Scenario::Table6 { .. } | Scenario::Table7 { .. })
    }
}

/// Road of the accelerating and following cases: the "good or better".
pub const BEYOND_ROAD: RoadClass = RoadClass::Good;

/// The matrix to evaluate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Matrix {
    /// Trucks of the single-vehicle cases.
    pub trucks: Vec<TruckKind>,
    /// Speeds (m/s).
    pub speeds_mps: Vec<f64>,
    /// Road surfaces.
    pub roads: Vec<RoadClass>,
    /// Loading positions.
    pub loadings: Vec<Loading>,
    /// Noise levels (% of each channel's passage RMS).
    pub noise_pct: Vec<f64>,
    /// Seeds (one road profile and one noise draw each).
    pub seeds: Vec<u64>,
    /// Run the two-truck cases of Tables 6 and 7.
    pub two_trucks: bool,
    /// Accelerations of the accelerating/braking cases (m/s²; empty: none), every truck.
    pub accels_mps2: Vec<f64>,
    /// Entry speeds of the accelerating/braking cases (m/s).
    pub accel_speeds_mps: Vec<f64>,
    /// Gaps of the following-truck cases (m; empty: none), at the matrix's speeds.
    pub following_gaps_m: Vec<f64>,
}

/// The accelerations of issue 6's cases (m/s²).
const ACCELS: [f64; 6] = [-1.5, -1.0, -0.5, 0.5, 1.0, 1.5];
/// The gaps of issue 6's following trucks (m).
const GAPS: [f64; 3] = [5.0, 10.0, 15.0];
/// The truck pairs of the following cases (leader, follower).
const FOLLOWING: [(TruckKind, TruckKind); 2] =
    [(TruckKind::ThreeAxle, TruckKind::TwoAxle), (TruckKind::FiveAxle, TruckKind::ThreeAxle)];

impl Matrix {
    /// The paper's whole matrix.
    pub fn full() -> Self {
        Matrix {
            trucks: TruckKind::ALL.to_vec(),
            speeds_mps: vec![10.0, 15.0, 20.0, 25.0, 30.0],
            roads: RoadClass::ALL.to_vec(),
            loadings: vec![Loading::RoadwayCentre, Loading::Lane1Centre],
            noise_pct: vec![0.0, 5.0, 10.0],
            seeds: (1..=10).collect(),
            two_trucks: true,
            accels_mps2: ACCELS.to_vec(),
            // Braking at 1.5 m/s² from 15 m/s, the 5-axle truck's rear axle leaves the 20 m bridge
            // at 11.6 m/s.
            accel_speeds_mps: vec![15.0, 20.0, 25.0],
            following_gaps_m: GAPS.to_vec(),
        }
    }

    /// A reduced matrix for tests: every truck, the extreme and middle speeds, the smoothest
    /// and roughest roads, both loadings, noise 0 and 10 %, one seed.
    pub fn quick() -> Self {
        Matrix {
            trucks: TruckKind::ALL.to_vec(),
            speeds_mps: vec![10.0, 20.0, 30.0],
            roads: vec![RoadClass::Smooth, RoadClass::Average],
            loadings: vec![Loading::RoadwayCentre, Loading::Lane1Centre],
            noise_pct: vec![0.0, 10.0],
            seeds: vec![1],
            two_trucks: true,
            accels_mps2: ACCELS.to_vec(),
            accel_speeds_mps: vec![20.0],
            following_gaps_m: GAPS.to_vec(),
        }
    }

    /// Every scenario of the matrix.
    pub fn scenarios(&self) -> Vec<Scenario> {
        let mut out = Vec::new();
        for &seed in &self.seeds {
            for &truck in &self.trucks {
                for &road in &self.roads {
                    for &speed_mps in &self.speeds_mps {
                        for &loading in &self.loadings {
                            out.push(Scenario::Single { truck, speed_mps, road, loading, seed });
                        }
                    }
                }
            }
            if self.two_trucks {
                for head_to_head_m in [0.0, 5.0, 10.0] {
                    for &speed_mps in &self.speeds_mps {
                        out.push(Scenario::Table6 {
                            head_to_head_m,
                            speed_mps,
                            road: RoadClass::Average,
                            seed,
                        });
                    }
                }
                for &speed_3axle_mps in &self.speeds_mps {
                    out.push(Scenario::Table7 {
                        speed_2axle_mps: 20.0,
                        speed_3axle_mps,
                        road: RoadClass::Average,
                        seed,
                    });
                }
            }
            for &truck in &self.trucks {
                for &speed_mps in &self.accel_speeds_mps {
                    for &accel_mps2 in &self.accels_mps2 {
                        let road = BEYOND_ROAD;
                        out.push(Scenario::Accel { truck, speed_mps, accel_mps2, road, seed });
                    }
                }
            }
            for (lead, follower) in FOLLOWING {
                for &gap_m in &self.following_gaps_m {
                    for &speed_mps in &self.speeds_mps {
                        let road = BEYOND_ROAD;
                        out.push(Scenario::Following {
                            lead,
                            follower,
                            gap_m,
                            speed_mps,
                            road,
                            seed,
                        });
                    }
                }
            }
        }
        out
    }
}
