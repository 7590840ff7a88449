//! Running one scenario through the simulator and the pipeline, and scoring the records against
//! the truth.
//!
//! Errors are relative, in %, signed (identified − true) / true. Spacings are compared with the
//! truth's *group-equivalent* spacings: closely spaced axles (closer than the truth's group
//! threshold, 2.5 m) count as one position at their load-weighted centre (He et al. Eq. 17), as
//! the paper scores its 5-axle truck. Matching: each true vehicle takes the unused record whose
//! entry time is nearest (a record in another lane costs an extra 10 s when several vehicles are
//! on the bridge); records left over are phantoms.

use bwim_sim::measure::{Measurement, NoiseLevel, derive_seed, passage_rms};
use bwim_sim::traffic::{Scenario as SimScenario, VehicleSpec};
use bwim_sim::truth::TruthVehicle;
use bwim_sim::vehicle::TruckKind;
use bwim_sim::{BridgeModel, SimSettings, simulate_scenario};
use bwim_site::Site;
use bwim_stages::process::{ClassTable, class_code, class_table};
use serde::Serialize;

use crate::eval::cases::{Loading, Scenario};
use crate::eval::matching::{LaneGeometry, MATCH_S};
use crate::pipeline::Pipeline;
use crate::record::VehicleRecord;

/// Seed salt of the evaluation's noise.
const NOISE_SALT: u64 = 0x4556_414c_4e4f_4953;
/// Time the first vehicle reaches the bridge (s from the first sample).
const FIRST_ENTRY_S: f64 = 6.0;
/// Frames per block fed to the pipeline.
const BLOCK_FRAMES: usize = 256;

/// A vehicle whose distances to its two nearest lane centres differ by less than this (m)
/// straddles them (the paper's roadway-centre loading does, by construction).
pub const STRADDLE_MARGIN_M: f64 = 0.5;

/// Whether a vehicle at lateral position `y` (m) straddles two of the lanes centred at
/// `centres` (m).
pub fn straddles(y: f64, centres: &[f64]) -> bool {
    let mut d: Vec<f64> = centres.iter().map(|c| (y - c).abs()).collect();
    d.sort_by(f64::total_cmp);
    d.len() >= 2 && d[1] - d[0] < STRADDLE_MARGIN_M
}

/// How one true vehicle was read.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VehicleScore {
    /// Truth id.
    pub id: u64,
    /// Truck type.
    pub truck: String,
    /// True lane.
    pub lane: u32,
    /// Whether a record was matched to it.
    pub found: bool,
    /// Identified lane.
    pub lane_identified: Option<u32>,
    /// The true vehicle runs between two lanes (its centreline within
    /// [`STRADDLE_MARGIN_M`]/2 of the line halfway between two lane centres), so no lane is
    /// the right one and its lane is not scored.
    pub straddles: bool,
    /// True speed (m/s).
    pub speed_true_mps: f64,
    /// Identified speed (m/s).
    pub speed_mps: Option<f64>,
    /// Speed error (%).
    pub speed_err_pct: Option<f64>,
    /// True group-equivalent spacings (m).
    pub spacings_true_m: Vec<f64>,
    /// Identified group-equivalent spacings (m): the record's axle groups at their Eq. 17
    /// positions (a record whose groups are one position each gives its spacings as they are).
    pub spacings_m: Vec<f64>,
    /// Spacing errors (%), when the position counts agree.
    pub spacing_err_pct: Vec<f64>,
    /// True number of positions (groups count once).
    pub axle_count_true: usize,
    /// Identified number of positions (the record's groups count once).
    pub axle_count: Option<usize>,
    /// Identified number of axles (every reported axle of a group counted).
    pub axles: Option<usize>,
    /// True GVW (kN).
    pub gvw_true_kn: f64,
    /// Weighed GVW (kN).
    pub gvw_kn: Option<f64>,
    /// GVW error (%).
    pub gvw_err_pct: Option<f64>,
    /// Per position: (true load kN, weighed kN, error %, is a group of axles).
    pub position_weights: Vec<(f64, f64, f64, bool)>,
    /// Flags of the record.
    pub flags: Vec<String>,
    /// Class code of the true vehicle (every axle, the site's class table; 0: unclassified or
    /// no table).
    pub class_true: u32,
    /// Class code of the record.
    pub class_code: Option<u32>,
    /// True acceleration (m/s²).
    pub accel_true_mps2: f64,
    /// Identified acceleration (m/s²).
    pub accel_mps2: Option<f64>,
    /// True number of axles, every axle of a group counted.
    pub axles_true: usize,
    /// |identified − true| spacing (m) of each pair of axles inside one true group, when the
    /// record has every axle (groups resolved).
    pub group_spacing_abs_err_m: Vec<f64>,
    /// True lateral position (m from the left kerb).
    pub lateral_true_m: f64,
    /// Identified lateral position (m), when the record has one.
    pub lateral_y_m: Option<f64>,
}

impl VehicleScore {
    /// The axle count was read right.
    pub fn count_ok(&self) -> bool {
        self.axle_count == Some(self.axle_count_true)
    }

    /// The lane was read right; `None` for a vehicle straddling two lanes.
    pub fn lane_ok(&self) -> Option<bool> {
        (!self.straddles).then_some(self.lane_identified == Some(self.lane))
    }

    /// The class was read right.
    pub fn class_ok(&self) -> bool {
        self.class_code == Some(self.class_true)
    }

    /// The record has every axle, groups resolved into their axles.
    pub fn every_axle_found(&self) -> bool {
        self.axles == Some(self.axles_true)
    }

    /// The true vehicle has an axle group (axles closer than the truth's group threshold).
    pub fn has_group(&self) -> bool {
        self.axle_count_true < self.axles_true
    }
}

/// One evaluated case: a scenario at one noise level.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseResult {
    /// The scenario.
    pub scenario: Scenario,
    /// Noise (% of passage RMS).
    pub noise_pct: f64,
    /// The true vehicles and how they were read.
    pub vehicles: Vec<VehicleScore>,
    /// Records that matched no vehicle.
    pub phantoms: usize,
    /// Of them, those without a flag (a wrong vehicle reported as if sound).
    pub phantoms_unflagged: usize,
    /// What each phantom record read.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub phantom_records: Vec<PhantomScore>,
    /// Events that gave no record, with the reason.
    pub errors: Vec<String>,
    /// Every record the pipeline wrote for the case (`bwim eval --records`; not in `--json`).
    #[serde(skip)]
    pub records: Vec<VehicleRecord>,
}

/// A record that matched no true vehicle, as read.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhantomScore {
    /// Lane.
    pub lane: u32,
    /// Entry time (s).
    pub entry_time_s: f64,
    /// Speed (m/s).
    pub speed_mps: f64,
    /// Axle positions.
    pub axle_count: usize,
    /// GVW (kN; `null` unweighed).
    pub gvw_kn: f64,
    /// Its flags.
    pub flags: Vec<String>,
}

impl CaseResult {
    /// The result of `scenario` at `noise_pct` from [`score`]'s vehicles and leftover records.
    pub fn scored(
        scenario: Scenario,
        noise_pct: f64,
        (vehicles, left): (Vec<VehicleScore>, Vec<&VehicleRecord>),
        errors: Vec<String>,
    ) -> Self {
        CaseResult {
            scenario,
            noise_pct,
            vehicles,
            phantoms: left.len(),
            phantoms_unflagged: left.iter().filter(|r| r.flags.is_empty()).count(),
            phantom_records: left
                .iter()
                .map(|r| PhantomScore {
                    lane: r.lane,
                    entry_time_s: r.entry_time_s,
                    speed_mps: r.speed_mps,
                    axle_count: r.axle_count,
                    gvw_kn: r.gvw_kn,
                    flags: r.flags.clone(),
                })
                .collect(),
            errors,
            records: Vec::new(),
        }
    }
}

/// What every case needs: the site (with its influence lines) and the bridge model.
pub struct Context {
    /// The site.
    pub site: Site,
    /// The bridge model simulated.
    pub bridge: BridgeModel,
}

fn spec(id: u64, truck: TruckKind, lane: u32, y: f64, speed: f64, entry: f64) -> VehicleSpec {
    VehicleSpec {
        id,
        truck,
        lane,
        lateral_y_m: y,
        speed_mps: speed,
        accel_mps2: 0.0,
        entry_time_s: entry,
    }
}

/// The lateral position of the centre of `ctx`'s lane `id` (m).
fn lane_y(ctx: &Context, id: u32) -> anyhow::Result<f64> {
    ctx.site
        .lane(id)
        .map(|l| l.centre_y_m)
        .ok_or_else(|| anyhow::anyhow!("the site has no lane {id}"))
}

/// The simulator's scenario for one of ours.
fn vehicles(ctx: &Context, scenario: &Scenario) -> anyhow::Result<Vec<VehicleSpec>> {
    let lane_y = |id: u32| lane_y(ctx, id);
    Ok(match *scenario {
        Scenario::Single { truck, speed_mps, loading, .. } => {
            let y = match loading {
                Loading::RoadwayCentre => ctx.site.bridge.width_m / 2.0,
                Loading::Lane1Centre => lane_y(1)?,
            };
            vec![spec(1, truck, 1, y, speed_mps, FIRST_ENTRY_S)]
        }
        Scenario::Table6 { head_to_head_m, speed_mps, .. } => {
            let lag = head_to_head_m / speed_mps;
            vec![
                spec(1, TruckKind::TwoAxle, 1, lane_y(1)?, speed_mps, FIRST_ENTRY_S),
                spec(2, TruckKind::ThreeAxle, 2, lane_y(2)?, speed_mps, FIRST_ENTRY_S + lag),
            ]
        }
        Scenario::Table7 { speed_2axle_mps, speed_3axle_mps, .. } => vec![
            spec(1, TruckKind::TwoAxle, 1, lane_y(1)?, speed_2axle_mps, FIRST_ENTRY_S),
            spec(2, TruckKind::ThreeAxle, 2, lane_y(2)?, speed_3axle_mps, FIRST_ENTRY_S),
        ],
        Scenario::Accel { truck, speed_mps, accel_mps2, .. } => {
            let mut s = spec(1, truck, 1, lane_y(1)?, speed_mps, FIRST_ENTRY_S);
            s.accel_mps2 = accel_mps2;
            let off = ctx.bridge.length_m() + truck.model().length_m();
            if s.time_at_m(off).is_none() {
                anyhow::bail!(
                    "at {accel_mps2} m/s² from {speed_mps} m/s the truck stops on the bridge"
                );
            }
            vec![s]
        }
        Scenario::Following { lead, follower, gap_m, speed_mps, .. } => {
            let lag = (lead.model().length_m() + gap_m) / speed_mps;
            vec![
                spec(1, lead, 1, lane_y(1)?, speed_mps, FIRST_ENTRY_S),
                spec(2, follower, 1, lane_y(1)?, speed_mps, FIRST_ENTRY_S + lag),
            ]
        }
    })
}

/// Simulates `scenario` once and evaluates it at every noise level.
pub fn run_scenario(
    ctx: &Context,
    scenario: &Scenario,
    noise_levels: &[f64],
) -> anyhow::Result<Vec<CaseResult>> {
    let specs = vehicles(ctx, scenario)?;
    // The passage: first front axle at the entrance to the last rear axle at the exit.
    let length = ctx.bridge.length_m();
    let (mut a, mut b) = (f64::INFINITY, 0.0_f64);
    for v in &specs {
        a = a.min(v.entry_time_s);
        let out = v.time_at_m(length + v.truck.model().length_m());
        b = b.max(out.ok_or_else(|| anyhow::anyhow!("vehicle {} never leaves the bridge", v.id))?);
    }
    let mut settings =
        SimSettings { road: scenario.road(), seed: scenario.seed(), ..SimSettings::default() };
    // A truck accelerating on the bridge accelerates on its approach too (one constant a):
    // the approach is shortened so that it starts at twice the simulator's slowest speed
    // (+1.5 m/s² reaching 15 m/s at the entrance started from rest 75 m before it).
    for v in &specs {
        if v.accel_mps2 > 0.0 {
            let slowest = 2.0 * settings.min_speed_mps;
            let room = (v.speed_mps.powi(2) - slowest.powi(2)) / (2.0 * v.accel_mps2);
            settings.approach_m = settings.approach_m.min(room.max(0.0));
        }
    }
    let run =
        simulate_scenario(&ctx.bridge, &ctx.site, &SimScenario { vehicles: specs }, &settings)
            .map_err(|e| anyhow::anyhow!("simulating {scenario:?}: {e}"))?;
    let channels = run.channel_names.len();
    let frames = run.frames();
    let a = ((a * run.fs).floor().max(0.0) as usize).min(frames);
    let b = ((b * run.fs).ceil() as usize + 1).clamp(a, frames);
    let rms = passage_rms(&run.samples[a * channels..b * channels], channels);

    let classes = class_table(&ctx.site)?;
    let lanes = LaneGeometry::of(&ctx.site);
    let mut out = Vec::with_capacity(noise_levels.len());
    for (k, &noise_pct) in noise_levels.iter().enumerate() {
        let mut samples = run.samples.clone();
        if noise_pct > 0.0 {
            let sigmas = NoiseLevel::PercentOfPassageRms(noise_pct).sigmas(&rms);
            let seed = derive_seed(scenario.seed() ^ NOISE_SALT, k as u64);
            Measurement::new(sigmas, None, seed).apply(&mut samples, 0, channels, run.fs);
        }
        let mut pipeline = Pipeline::new(&ctx.site)?;
        let outcomes = pipeline.run_all(&samples, BLOCK_FRAMES)?;
        let errors = outcomes.iter().filter_map(|o| o.error.clone()).collect();
        let records: Vec<VehicleRecord> = outcomes.into_iter().flat_map(|o| o.records).collect();
        let scores = score(&run.truth.vehicles, &records, classes.as_ref(), &lanes);
        let mut case = CaseResult::scored(scenario.clone(), noise_pct, scores, errors);
        case.records = records;
        out.push(case);
    }
    Ok(out)
}

fn pct(id: f64, truth: f64) -> f64 {
    (id - truth) / truth * 100.0
}

/// Matches records to true vehicles and scores each; the true class is that `classes` gives
/// the true axles (every axle, groups resolved); `lanes` give the sections where passages are
/// compared and the centres that decide which vehicles straddle two lanes.
pub fn score<'a>(
    truth: &[TruthVehicle],
    records: &'a [VehicleRecord],
    classes: Option<&ClassTable>,
    lanes: &LaneGeometry,
) -> (Vec<VehicleScore>, Vec<&'a VehicleRecord>) {
    let mut used = vec![false; records.len()];
    let several = truth.len() > 1;
    let mut scores = Vec::with_capacity(truth.len());
    let passages: Vec<f64> = records
        .iter()
        .map(|r| lanes.passage_s(r.lane, r.entry_time_s, r.speed_mps, r.accel_mps2))
        .collect();
    for t in truth {
        let passage = lanes.passage_s(t.lane, t.entry_time_s, t.speed_mps, t.accel_mps2);
        let best = records
            .iter()
            .enumerate()
            .filter(|(i, _)| !used[*i])
            .map(|(i, r)| {
                let cost = (passages[i] - passage).abs()
                    + if several && r.lane != t.lane { 10.0 } else { 0.0 };
                (i, cost)
            })
            .filter(|(_, cost)| *cost < MATCH_S)
            .min_by(|x, y| x.1.total_cmp(&y.1));
        let groups = t.group_equivalents();
        let spacings_true = t.group_spacings_m();
        let mut s = VehicleScore {
            id: t.id,
            truck: t.truck.clone(),
            lane: t.lane,
            found: best.is_some(),
            lane_identified: None,
            straddles: straddles(t.lateral_y_m, &lanes.centres_m),
            speed_true_mps: t.speed_mps,
            speed_mps: None,
            speed_err_pct: None,
            spacings_true_m: spacings_true.clone(),
            spacings_m: Vec::new(),
            spacing_err_pct: Vec::new(),
            axle_count_true: groups.len(),
            axle_count: None,
            axles: None,
            gvw_true_kn: t.gvw_kn,
            gvw_kn: None,
            gvw_err_pct: None,
            position_weights: Vec::new(),
            flags: Vec::new(),
            class_true: classes
                .map_or(0, |c| class_code(c, &t.spacings_m, &t.axle_loads_kn, t.gvw_kn)),
            class_code: None,
            accel_true_mps2: t.accel_mps2,
            accel_mps2: None,
            axles_true: t.axle_offsets_m.len(),
            group_spacing_abs_err_m: Vec::new(),
            lateral_true_m: t.lateral_y_m,
            lateral_y_m: None,
        };
        if let Some((i, _)) = best {
            used[i] = true;
            let r = &records[i];
            s.lane_identified = Some(r.lane);
            s.speed_mps = Some(r.speed_mps);
            s.speed_err_pct = Some(pct(r.speed_mps, t.speed_mps));
            let equivalent = r.group_equivalent();
            s.spacings_m = equivalent.windows(2).map(|w| w[1].0 - w[0].0).collect();
            s.axle_count = Some(equivalent.len());
            s.axles = Some(r.axle_count);
            // An unweighed vehicle (`weigh_failed`: NaN weights) is found but not weighed.
            s.gvw_kn = Some(r.gvw_kn).filter(|g| g.is_finite());
            s.gvw_err_pct = s.gvw_kn.map(|g| pct(g, t.gvw_kn));
            s.flags = r.flags.clone();
            s.class_code = Some(r.class_code);
            s.accel_mps2 = Some(r.accel_mps2);
            s.lateral_y_m = r.lateral_y_m;
            if r.axle_count == t.axle_offsets_m.len() {
                let in_group =
                    |k: usize| t.axle_groups.iter().any(|g| g.contains(&k) && g.contains(&(k + 1)));
                s.group_spacing_abs_err_m = (0..t.spacings_m.len())
                    .filter(|&k| in_group(k))
                    .filter_map(|k| Some((r.spacings_m.get(k)? - t.spacings_m[k]).abs()))
                    .collect();
            }
            if equivalent.len() == groups.len() && s.gvw_kn.is_some() {
                s.position_weights = groups
                    .iter()
                    .zip(&equivalent)
                    .map(|(g, (_, w))| (g.load_kn, *w, pct(*w, g.load_kn), g.axles.len() > 1))
                    .collect();
            }
            if equivalent.len() == groups.len() {
                s.spacing_err_pct =
                    s.spacings_m.iter().zip(&spacings_true).map(|(a, b)| pct(*a, *b)).collect();
            }
        }
        scores.push(s);
    }
    let phantoms = records.iter().zip(&used).filter(|(_, u)| !**u).map(|(r, _)| r).collect();
    (scores, phantoms)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn truth(id: u64, lane: u32, entry: f64) -> TruthVehicle {
        TruthVehicle {
            id,
            truck: "2-axle".into(),
            lane,
            lateral_y_m: 2.2,
            speed_mps: 20.0,
            accel_mps2: 0.0,
            entry_time_s: entry,
            axle_offsets_m: vec![0.0, 5.0],
            axle_loads_kn: vec![40.0, 80.0],
            spacings_m: vec![5.0],
            gvw_kn: 120.0,
            axle_groups: vec![vec![0], vec![1]],
        }
    }

    fn record(lane: u32, entry: f64, class_code: u32) -> VehicleRecord {
        VehicleRecord {
            event_id: 1,
            vehicle_index: 0,
            event_start_sample: 0,
            entry_time_s: entry,
            lane,
            speed_mps: 20.2,
            accel_mps2: 0.0,
            axle_count: 2,
            axle_offsets_m: vec![0.0, 5.1],
            spacings_m: vec![5.1],
            is_group: vec![false, false],
            axle_groups: vec![0, 1],
            class_code,
            axle_weights_kn: vec![41.0, 79.0],
            gvw_kn: 120.0,
            residual_rms_microstrain: 0.1,
            reduced_chi2: None,
            condition_number: 1.0,
            cutoff_hz: 10.0,
            vssb_speed_rms_rel: 0.0,
            fit_residual_rel: 0.0,
            lateral_y_m: None,
            flags: Vec::new(),
            gap_end_s: None,
        }
    }

    #[test]
    fn lane_and_class_are_scored_against_the_truth() {
        let table = ClassTable::builtin("fhwa13").expect("fhwa13");
        let want = class_code(&table, &[5.0], &[40.0, 80.0], 120.0);
        assert_ne!(want, 0, "a 5 m two-axle truck has an FHWA class");
        let t = [truth(1, 1, 6.0), truth(2, 2, 20.0), truth(3, 1, 40.0)];
        // Right lane and class; right lane, wrong class; no record.
        let r = [record(1, 6.01, want), record(2, 20.02, want + 1)];
        let centres = [2.2, 6.3];
        let lanes = LaneGeometry::centres(&centres);
        let (s, phantoms) = score(&t, &r, Some(&table), &lanes);
        assert!(phantoms.is_empty());
        // A record left over is a phantom; this one carries no flag, the same flagged does.
        let single = Scenario::Single {
            truck: TruckKind::TwoAxle,
            speed_mps: 20.0,
            road: bwim_sim::road::RoadClass::Smooth,
            loading: Loading::Lane1Centre,
            seed: 1,
        };
        let c = CaseResult::scored(single.clone(), 0.0, score(&t[..1], &r, None, &lanes), vec![]);
        assert_eq!((c.phantoms, c.phantoms_unflagged), (1, 1));
        let mut doubted = r.clone();
        doubted[1].flags.push("unclassified: no class".into());
        let c = CaseResult::scored(single, 0.0, score(&t[..1], &doubted, None, &lanes), vec![]);
        assert_eq!((c.phantoms, c.phantoms_unflagged), (1, 0));
        assert!(s.iter().all(|v| v.class_true == want));
        assert!(s[0].found && s[0].lane_ok() == Some(true) && s[0].class_ok());
        assert!(s[1].found && s[1].lane_ok() == Some(true) && !s[1].class_ok());
        assert!(!s[2].found && s[2].lane_ok() == Some(false) && !s[2].class_ok());
        let sum = crate::eval::summary::Summary::of(&[CaseResult {
            scenario: Scenario::Single {
                truck: TruckKind::TwoAxle,
                speed_mps: 20.0,
                road: bwim_sim::road::RoadClass::Smooth,
                loading: Loading::Lane1Centre,
                seed: 1,
            },
            noise_pct: 0.0,
            vehicles: s,
            phantoms: 0,
            phantoms_unflagged: 0,
            phantom_records: Vec::new(),
            errors: Vec::new(),
            records: Vec::new(),
        }]);
        assert!((sum.lane_ok_pct - 200.0 / 3.0).abs() < 1e-9, "{}", sum.lane_ok_pct);
        assert_eq!(sum.lane_straddling, 0);
        assert_eq!((sum.straddle_flagged_pct, sum.lane_uncertain_other_pct), (0.0, 0.0));
        assert!((sum.class_ok_pct - 100.0 / 3.0).abs() < 1e-9, "{}", sum.class_ok_pct);
        // One vehicle alone is matched in any lane: a wrong lane is scored as such.
        let (s, _) = score(&[truth(1, 2, 6.0)], &[record(1, 6.01, want)], Some(&table), &lanes);
        assert!(s[0].found && s[0].lane_ok() == Some(false) && s[0].class_ok());
        // At the roadway centre (4.25 m) a vehicle straddles both lanes: its lane is not scored.
        let mut mid = truth(1, 1, 6.0);
        mid.lateral_y_m = 4.25;
        let mut flagged = record(2, 6.01, want);
        flagged.flags.push("lane_uncertain: …".into());
        let (s, _) = score(&[mid], &[flagged], Some(&table), &lanes);
        assert!(s[0].straddles && s[0].lane_ok().is_none());
        let sum = crate::eval::summary::Summary::of(&[CaseResult {
            scenario: Scenario::Single {
                truck: TruckKind::TwoAxle,
                speed_mps: 20.0,
                road: bwim_sim::road::RoadClass::Smooth,
                loading: Loading::RoadwayCentre,
                seed: 1,
            },
            noise_pct: 0.0,
            vehicles: s,
            phantoms: 0,
            phantoms_unflagged: 0,
            phantom_records: Vec::new(),
            errors: Vec::new(),
            records: Vec::new(),
        }]);
        assert_eq!((sum.lane_straddling, sum.straddle_flagged_pct), (1, 100.0));
        assert!(!straddles(3.9, &centres) && straddles(4.4, &centres) && !straddles(4.25, &[2.2]));
        // Without a table every true class is 0.
        let (s, _) = score(&t, &r, None, &lanes);
        assert!(s.iter().all(|v| v.class_true == 0));
    }

    /// The built-in bridge's seed-4 case of `bwim eval --trucks 2-axle --speeds 20 --roads
    /// average --noise 0 --loadings lane1-centre`: the truck read 27 % fast enters 0.13 s early
    /// by its own speed, and a light phantom of lane 2 enters nearer the truth. At the gauges
    /// (11 m from the entrance) the truck's record passes within 0.011 s, the phantom 0.09 s.
    #[test]
    fn records_are_matched_where_the_gauges_see_them() {
        let t = truth(1, 1, 6.0);
        let mut fast = record(1, 6.129, 0);
        fast.speed_mps = 25.49;
        let mut phantom = record(2, 5.979, 0);
        (phantom.speed_mps, phantom.gvw_kn) = (16.58, 1.5);
        let records = [fast, phantom];
        let at_gauges =
            LaneGeometry { centres_m: vec![2.125, 6.375], sections_m: vec![(1, 11.0), (2, 11.0)] };
        let (s, left) = score(std::slice::from_ref(&t), &records, None, &at_gauges);
        assert_eq!((s[0].lane_identified, s[0].gvw_kn), (Some(1), Some(120.0)));
        assert_eq!(left.len(), 1);
        assert_eq!(left[0].lane, 2);
        // At the entrance the phantom would have been taken.
        let (s, _) = score(&[t], &records, None, &LaneGeometry::centres(&[2.125, 6.375]));
        assert_eq!(s[0].lane_identified, Some(2));
    }
}
