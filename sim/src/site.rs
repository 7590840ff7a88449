//! The simulated bridge as the rest of bwim reads it: the default site, a bridge model from a
//! site, and theoretical influence lines of the lanes' weighing signals.
//!
//! # Default site ([`default_site`])
//! The paper's bridge ([`BridgeModel::paper_default`]) sampled at 512 Hz with 10 gauges at the
//! bottom fibre: `G2_x8, G2_x10, G2_x12, G2_x14, G3_x8, G3_x10, G3_x12, G3_x14, G1_x10, G4_x10`
//! (`G{girder}_x{metres}`). Lane 1 (centre y = 2.125 m, between girders 1 and 2, i.e. the
//! "centre of the left traffic lane" loading position) identifies with the four G2 gauges, lane
//! 2 (y = 6.375 m) with the four G3 gauges; both weigh with `G1_x10 … G4_x10`, whose sum is the
//! total midspan moment (identical girders, He et al. Eq. 16). The paper's other loading
//! position, "centre of roadway", is a vehicle at y = [`CENTRE_OF_ROADWAY_Y_M`] = 4.25 m
//! (the deck's centreline, between girders 2 and 3); it is a lateral position, not a lane.
//!
//! # Influence lines ([`theoretical_influence_line`])
//! The static FE response of the lane's weighing signal `Σ_i w_i ε_i` (µε) to one axle of
//! 1 kN, i.e. two wheels of 0.5 kN at the lane centre ± track/2, at `x = x0 + k·dx`
//! (`x0 = 0`, `dx = 0.1 m` by default, up to the bridge length), from the gauges' influence
//! surfaces (exact at the gauges for static loads; see [`crate::statics`]).

use bwim_site::{Bridge, Channel, Direction, InfluenceLine, Lane, Section, Site};
use serde::{Deserialize, Serialize};

use crate::SimError;
use crate::bridge::{BridgeModel, Diaphragm};
use crate::fe::load::WheelShape;
use crate::statics::StaticModel;
use crate::stream::site_gauges;
use crate::vehicle::LIBRARY_TRACK_M;

/// Lateral position of the paper's "centre of roadway" loading position (m).
pub const CENTRE_OF_ROADWAY_Y_M: f64 = 4.25;
/// Lane 1 centre of the default site (m).
pub const LANE_1_Y_M: f64 = 2.125;
/// Lane 2 centre of the default site (m).
pub const LANE_2_Y_M: f64 = 6.375;

/// The default site: the paper's bridge, 10 gauges, two lanes (see the module doc).
pub fn default_site() -> Site {
    let b = BridgeModel::paper_default();
    let ch = |g: usize, x: f64| Channel {
        name: format!("G{g}_x{}", x as i64),
        girder: g,
        x_m: x,
        scale: 1.0,
        offset: 0.0,
    };
    let mut channels = Vec::new();
    for g in [2, 3] {
        for x in [8.0, 10.0, 12.0, 14.0] {
            channels.push(ch(g, x));
        }
    }
    channels.push(ch(1, 10.0));
    channels.push(ch(4, 10.0));
    let weigh: Vec<String> = (1..=4).map(|g| format!("G{g}_x10")).collect();
    let lane = |id: u32, y: f64, g: usize| Lane {
        id,
        centre_y_m: y,
        direction: Direction::Positive,
        vssb_channels: [8, 10, 12, 14].iter().map(|x| format!("G{g}_x{x}")).collect(),
        weigh_channels: weigh.clone(),
        weigh_weights: None,
    };
    Site {
        name: "paper-20m-four-T-girders (He et al. 2017, simulated)".into(),
        sample_rate_hz: 512.0,
        bridge: Bridge {
            spans_m: b.spans_m.clone(),
            supports: b.supports.clone(),
            width_m: b.width_m,
            girder_y_m: b.girder_y_m.clone(),
            section: Some(Section {
                elastic_modulus_pa: b.girder.elastic_modulus_pa,
                inertia_m4: b.girder.inertia_m4,
                y_bottom_m: b.girder.y_bottom_m,
            }),
            diaphragm_x_m: Some(b.diaphragms.iter().map(|d| d.x_m).collect()),
        },
        channels,
        lanes: vec![lane(1, LANE_1_Y_M, 2), lane(2, LANE_2_Y_M, 3)],
        filter: Default::default(),
        detection: Default::default(),
        identify: Default::default(),
        weigh: Default::default(),
        classify: Default::default(),
        raw_log: Default::default(),
    }
}

impl BridgeModel {
    /// A bridge model from a site: spans, supports, width, girders, diaphragm stations and
    /// (if given) the section (E, I, y_b) from `site.bridge`; mass, torsion, deck strips,
    /// the diaphragms' section, mesh and damping from [`BridgeModel::paper_default`] (mass
    /// scaled with I so a given section keeps the default's ratio EI/m, hence a similar first
    /// frequency per span length). Without diaphragm stations in the site, one at every
    /// support and quarter point of every span (the paper's bridge has them so); before this,
    /// the paper's five stations were kept whatever the length, which a bridge shorter than
    /// 20 m failed to validate.
    pub fn from_site(site: &Site) -> Result<Self, SimError> {
        let sb = &site.bridge;
        let mut b = BridgeModel::paper_default();
        b.spans_m = sb.spans_m.clone();
        b.supports = sb.supports.clone();
        b.width_m = sb.width_m;
        b.girder_y_m = sb.girder_y_m.clone();
        if let Some(s) = &sb.section {
            let d = b.girder;
            let ratio = s.inertia_m4 / d.inertia_m4;
            b.girder.elastic_modulus_pa = s.elastic_modulus_pa;
            b.girder.shear_modulus_pa =
                d.shear_modulus_pa * s.elastic_modulus_pa / d.elastic_modulus_pa;
            b.girder.inertia_m4 = s.inertia_m4;
            b.girder.y_bottom_m = s.y_bottom_m;
            b.girder.mass_kg_per_m = d.mass_kg_per_m * ratio;
            b.girder.torsion_constant_m4 = d.torsion_constant_m4 * ratio;
            b.girder.polar_mass_kgm2_per_m = d.polar_mass_kgm2_per_m * ratio;
        }
        // The paper's diaphragm at the site's stations, else at every support and quarter
        // point of every span.
        let stations = (sb.diaphragm_x_m.clone())
            .unwrap_or_else(|| Diaphragm::quarter_point_stations(&sb.spans_m));
        b.diaphragms = stations.into_iter().map(Diaphragm::paper).collect();
        if b.girder_y_m.len() == 1 {
            b.deck = None;
        }
        b.validate()?;
        Ok(b)
    }
}

/// Settings of [`theoretical_influence_line`] and [`theoretical_lines`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InfluenceLineSettings {
    /// Ordinate spacing (m).
    pub dx_m: f64,
    /// Distance between the two wheels of the axle (m).
    pub track_m: f64,
    /// Spacing of the lateral stations of [`theoretical_lines`] (m; default 0.5): lines of a
    /// load off each lane's centre by ±k·step, for identification to model a vehicle where it
    /// drives (`bwim_site::InfluenceLine::lateral_y_m`). 0 = none.
    pub lateral_step_m: f64,
    /// Largest offset of a lateral station from its lane's centre (m; default 2.5, half a
    /// wide lane); stations whose wheels would leave the deck are left out.
    pub lateral_reach_m: f64,
}

impl Default for InfluenceLineSettings {
    fn default() -> Self {
        InfluenceLineSettings {
            dx_m: 0.1,
            track_m: LIBRARY_TRACK_M,
            lateral_step_m: 0.125,
            lateral_reach_m: 2.5,
        }
    }
}

impl InfluenceLineSettings {
    /// The lateral positions (m from the left kerb) of `lane_centre_m`'s stations on a deck
    /// `width_m` wide, in increasing order, the centre itself left out.
    pub fn lateral_stations(&self, lane_centre_m: f64, width_m: f64) -> Vec<f64> {
        if !(self.lateral_step_m.is_finite() && self.lateral_step_m > 0.0) {
            return Vec::new();
        }
        let k_max = (self.lateral_reach_m / self.lateral_step_m + 1e-9).floor() as i64;
        let half = 0.5 * self.track_m;
        (-k_max..=k_max)
            .filter(|&k| k != 0)
            .map(|k| lane_centre_m + k as f64 * self.lateral_step_m)
            .filter(|y| *y - half >= 0.0 && *y + half <= width_m)
            .collect()
    }
}

/// The static influence line of lane `lane_id`'s weighing signal (µε per kN of one axle), from
/// the FE model of `bridge` with `site`'s gauges (`channel: None`).
pub fn theoretical_influence_line(
    bridge: &BridgeModel,
    site: &Site,
    lane_id: u32,
    settings: &InfluenceLineSettings,
) -> Result<InfluenceLine, SimError> {
    let lane = site.lane(lane_id).ok_or_else(|| SimError::Site(format!("no lane {lane_id}")))?;
    let terms: Vec<(String, f64)> =
        lane.weigh_channels.iter().cloned().zip(lane.weigh_weights()).collect();
    influence_line(bridge, site, lane, &terms, None, None, settings)
}

/// The static influence line of one channel for an axle travelling in lane `lane_id`
/// (`channel: Some(name)`), µε per kN.
pub fn theoretical_channel_influence_line(
    bridge: &BridgeModel,
    site: &Site,
    lane_id: u32,
    channel: &str,
    settings: &InfluenceLineSettings,
) -> Result<InfluenceLine, SimError> {
    let lane = site.lane(lane_id).ok_or_else(|| SimError::Site(format!("no lane {lane_id}")))?;
    influence_line(
        bridge,
        site,
        lane,
        &[(channel.to_string(), 1.0)],
        Some(channel.to_string()),
        None,
        settings,
    )
}

/// Every lane's weighing-signal influence line and, for a load in that lane, the line of every
/// channel any lane weighs with or identifies from (its VSSB chain), from the FE model of
/// `bridge` (what a site needs in `weigh.influence_lines` to be weighed with theory); and the
/// same channels' lines for a load at each of the lane's lateral stations
/// ([`InfluenceLineSettings::lateral_stations`]), which identification uses for a vehicle
/// off the lane's centre.
pub fn theoretical_lines(
    bridge: &BridgeModel,
    site: &Site,
) -> Result<Vec<InfluenceLine>, SimError> {
    let settings = InfluenceLineSettings::default();
    let mut channels: Vec<&String> = Vec::new();
    for lane in &site.lanes {
        for ch in lane.weigh_channels.iter().chain(&lane.vssb_channels) {
            if !channels.contains(&ch) {
                channels.push(ch);
            }
        }
    }
    // One static model for every line; at each station one wheel shape per ordinate serves all
    // channels (the lines differ only in the gauge they read).
    let sm = static_model(bridge, site, &settings)?;
    let per_channel: Vec<(Signal, Option<String>)> = channels
        .iter()
        .map(|ch| Ok((signal(site, &[(ch.to_string(), 1.0)])?, Some(ch.to_string()))))
        .collect::<Result<_, SimError>>()?;
    let mut lines = Vec::new();
    for lane in &site.lanes {
        let weigh: Vec<(String, f64)> =
            lane.weigh_channels.iter().cloned().zip(lane.weigh_weights()).collect();
        let sum = [(signal(site, &weigh)?, None)];
        lines.extend(lines_at(&sm, bridge, lane, &sum, None, &settings));
        let stations = settings.lateral_stations(lane.centre_y_m, site.bridge.width_m);
        for y in std::iter::once(None).chain(stations.into_iter().map(Some)) {
            lines.extend(lines_at(&sm, bridge, lane, &per_channel, y, &settings));
        }
    }
    Ok(lines)
}

/// The built-in site ([`default_site`]) with the theoretical influence lines of its FE model
/// ([`theoretical_lines`]): what `bwim run` uses without a site file.
pub fn default_site_with_lines() -> Result<Site, SimError> {
    let mut site = default_site();
    let bridge = BridgeModel::from_site(&site)?;
    site.weigh.influence_lines = theoretical_lines(&bridge, &site)?;
    Ok(site)
}

/// A weighted sum of channels `Σ w_i ε_i` as (channel index, weight) pairs.
type Signal = Vec<(usize, f64)>;

fn signal(site: &Site, terms: &[(String, f64)]) -> Result<Signal, SimError> {
    terms
        .iter()
        .map(|(name, w)| {
            site.channel_index(name)
                .map(|c| (c, *w))
                .ok_or_else(|| SimError::Site(format!("no channel {name:?}")))
        })
        .collect()
}

/// The settings checked and the static model of `bridge` with the site's gauges.
fn static_model(
    bridge: &BridgeModel,
    site: &Site,
    settings: &InfluenceLineSettings,
) -> Result<StaticModel, SimError> {
    if !(settings.dx_m.is_finite() && settings.dx_m > 0.0) {
        return Err(SimError::settings("dx_m", format!("must be > 0, got {}", settings.dx_m)));
    }
    if !(settings.track_m.is_finite() && settings.track_m >= 0.0) {
        return Err(SimError::settings(
            "track_m",
            format!("must be ≥ 0, got {}", settings.track_m),
        ));
    }
    StaticModel::new(bridge, &site_gauges(site)?)
}

fn influence_line(
    bridge: &BridgeModel,
    site: &Site,
    lane: &Lane,
    terms: &[(String, f64)],
    channel: Option<String>,
    lateral_y_m: Option<f64>,
    settings: &InfluenceLineSettings,
) -> Result<InfluenceLine, SimError> {
    let sm = static_model(bridge, site, settings)?;
    let sets = [(signal(site, terms)?, channel)];
    let mut lines = lines_at(&sm, bridge, lane, &sets, lateral_y_m, settings);
    Ok(lines.remove(0))
}

/// The lines of every signal in `sets` (with the channel each line names) for a 1 kN axle
/// driving at `lateral_y_m` (the lane's centre for `None`, and the line then carries no
/// station): one wheel shape per ordinate, read by every signal.
fn lines_at(
    sm: &StaticModel,
    bridge: &BridgeModel,
    lane: &Lane,
    sets: &[(Signal, Option<String>)],
    lateral_y_m: Option<f64>,
    settings: &InfluenceLineSettings,
) -> Vec<InfluenceLine> {
    let y = lateral_y_m.unwrap_or(lane.centre_y_m);
    let length = bridge.length_m();
    let n = (length / settings.dx_m + 1e-9).floor() as usize + 1;
    let mut shape = WheelShape::default();
    let mut ordinates = vec![Vec::with_capacity(n); sets.len()];
    for k in 0..n {
        let x = (k as f64 * settings.dx_m).min(length);
        shape.clear();
        // 1 kN = 1000 N on two wheels.
        sm.fe.wheel_shape(x, y - 0.5 * settings.track_m, 500.0, &mut shape);
        sm.fe.wheel_shape(x, y + 0.5 * settings.track_m, 500.0, &mut shape);
        for ((idx, _), out) in sets.iter().zip(&mut ordinates) {
            let v: f64 = idx
                .iter()
                .map(|&(c, w)| w * sm.gauges.strain_per_unit_down(c, &shape, &sm.fe.stations))
                .sum();
            out.push(v);
        }
    }
    sets.iter()
        .zip(ordinates)
        .map(|((_, channel), microstrain_per_kn)| InfluenceLine {
            lane: lane.id,
            channel: channel.clone(),
            x0_m: 0.0,
            dx_m: settings.dx_m,
            microstrain_per_kn,
            source: "theoretical".into(),
            lateral_y_m,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use bwim_site::Support;

    fn stations(b: &BridgeModel) -> Vec<f64> {
        b.diaphragms.iter().map(|d| d.x_m).collect()
    }

    #[test]
    fn lateral_stations_keep_the_wheels_on_the_deck_and_leave_out_the_centre() {
        let s = InfluenceLineSettings {
            track_m: 2.0,
            lateral_step_m: 0.5,
            lateral_reach_m: 1.6,
            ..Default::default()
        };
        // Centre 1.5 on a 4 m deck: 0.0 and 0.5 would put a wheel off the kerb.
        assert_eq!(s.lateral_stations(1.5, 4.0), [1.0, 2.0, 2.5, 3.0]);
        let none = InfluenceLineSettings { lateral_step_m: 0.0, ..s };
        assert!(none.lateral_stations(1.5, 4.0).is_empty());
        // The built-in site: every 0.125 m to +2.5 m of lane 1's centre (2.125 m) and down to
        // 1.0 m (a wheel 0.9 m off the centre of an axle 1.8 m wide), the centre left out.
        let site = default_site();
        let d = InfluenceLineSettings::default();
        let ys = d.lateral_stations(site.lanes[0].centre_y_m, site.bridge.width_m);
        assert_eq!((ys.len(), ys[0], ys[ys.len() - 1]), (9 + 20, 1.0, 4.625));
        assert!(!ys.contains(&2.125));
    }

    #[test]
    fn diaphragms_follow_the_site() {
        let mut site = default_site();
        assert_eq!(site.bridge.diaphragm_x_m, Some(vec![0.0, 5.0, 10.0, 15.0, 20.0]));
        assert_eq!(
            stations(&BridgeModel::from_site(&site).expect("paper")),
            [0.0, 5.0, 10.0, 15.0, 20.0]
        );
        // A 15 m bridge without stations: supports and quarter points (the paper's five
        // stations did not fit on it).
        site.bridge.spans_m = vec![15.0];
        site.bridge.diaphragm_x_m = None;
        let b = BridgeModel::from_site(&site).expect("15 m bridge");
        assert_eq!(stations(&b), [0.0, 3.75, 7.5, 11.25, 15.0]);
        // Two spans: every support and every span's quarter points, once each.
        site.bridge.spans_m = vec![10.0, 12.0];
        site.bridge.supports = vec![Support::Pinned; 3];
        let b = BridgeModel::from_site(&site).expect("two spans");
        assert_eq!(stations(&b), [0.0, 2.5, 5.0, 7.5, 10.0, 13.0, 16.0, 19.0, 22.0]);
        // Stations given: those, with the paper's diaphragm section.
        site.bridge.diaphragm_x_m = Some(vec![0.0, 11.0, 22.0]);
        let b = BridgeModel::from_site(&site).expect("stations given");
        assert_eq!(stations(&b), [0.0, 11.0, 22.0]);
        let paper = BridgeModel::paper_default().diaphragms[0];
        assert_eq!(b.diaphragms[1], Diaphragm { x_m: 11.0, ..paper });
        assert_eq!(paper, Diaphragm::paper(0.0));
    }

    #[test]
    fn the_site_lines_equal_each_line_built_alone() {
        // `theoretical_lines` builds one static model and reads every channel from one wheel
        // shape per ordinate; each of its lines must equal the line built on its own.
        let site = default_site();
        let bridge = BridgeModel::from_site(&site).expect("paper");
        let lines = theoretical_lines(&bridge, &site).expect("lines");
        let s = InfluenceLineSettings::default();
        let stations = s.lateral_stations(site.lanes[0].centre_y_m, site.bridge.width_m).len()
            + s.lateral_stations(site.lanes[1].centre_y_m, site.bridge.width_m).len();
        // Per lane: the weighing line and ten channels at the centre; ten per station.
        assert_eq!(lines.len(), 2 * 11 + 10 * stations);
        for lane in &site.lanes {
            let alone = theoretical_influence_line(&bridge, &site, lane.id, &s).expect("lane");
            let l = lines.iter().find(|l| l.lane == lane.id && l.channel.is_none()).expect("w");
            assert_eq!(l.microstrain_per_kn, alone.microstrain_per_kn);
            for ch in ["G2_x8", "G3_x14", "G4_x10"] {
                let alone = theoretical_channel_influence_line(&bridge, &site, lane.id, ch, &s)
                    .expect("channel");
                let l = lines
                    .iter()
                    .find(|l| {
                        l.lane == lane.id
                            && l.channel.as_deref() == Some(ch)
                            && l.lateral_y_m.is_none()
                    })
                    .expect("centre line");
                assert_eq!(l.microstrain_per_kn, alone.microstrain_per_kn, "{ch}");
                assert!(l.microstrain_per_kn.iter().any(|&v| v != 0.0), "{ch}");
            }
        }
        // A station's line is the channel's line for a load there: off the centre towards
        // girder 3, lane 1's load strains G3 more than at the centre.
        let at = |y: Option<f64>| {
            let l = lines
                .iter()
                .find(|l| {
                    l.lane == 1 && l.channel.as_deref() == Some("G3_x10") && l.lateral_y_m == y
                })
                .expect("line");
            l.microstrain_per_kn.iter().cloned().fold(f64::MIN, f64::max)
        };
        assert!(at(Some(3.125)) > 1.2 * at(None), "{} vs {}", at(Some(3.125)), at(None));
    }
}
