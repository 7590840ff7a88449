//! Where records and true vehicles are compared in time: each lane's instrumented section.
//!
//! A record's entry time (its first axle at the lane's entrance) is not measured: it is the
//! first axle's passage over the lane's gauges extrapolated back with the record's own speed
//! (and acceleration). A record read 27 % fast thus enters 0.13 s early on the built-in 20 m
//! bridge (gauges at 8–14 m) while its passage at the gauges is right to 0.01 s, and a
//! phantom of the other lane whose entry happens to lie nearer took its place in the
//! matching. Records are therefore matched to the truth by the time the first axle passes the
//! lane's instrumented section: the mean x (m) of the lane's VSSB gauges, at a distance
//! `d = x` from the entrance of a lane driven towards +x and `d = L − x` of one driven towards
//! −x (L the bridge's length). A vehicle at entry speed v (m/s) and constant acceleration a
//! (m/s²) covers d in `t = 2d / (v + √(v² + 2ad))` s (d/v at a = 0; the form has no
//! cancellation at small a).

use bwim_site::{Direction, Site};

/// Largest difference (s) between a record's passage at its lane's instrumented section and
/// its true vehicle's for the two to be matched (`bwim eval`, `bwim soak`).
pub const MATCH_S: f64 = 2.0;

/// The lanes' centres and instrumented sections, for matching records to true vehicles.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LaneGeometry {
    /// Lateral position of each lane's centreline (m from the left kerb).
    pub centres_m: Vec<f64>,
    /// (lane id, distance from the lane's entrance to its instrumented section along the
    /// direction of travel, m).
    pub sections_m: Vec<(u32, f64)>,
}

impl LaneGeometry {
    /// The geometry of `site`'s lanes; a lane whose VSSB channels are not all on the site's
    /// channel list has no section (it is matched at its entrance).
    pub fn of(site: &Site) -> Self {
        let length = site.bridge.length_m();
        let sections_m = site
            .lanes
            .iter()
            .filter_map(|lane| {
                let xs: Option<Vec<f64>> = lane
                    .vssb_channels
                    .iter()
                    .map(|name| site.channels.iter().find(|c| &c.name == name).map(|c| c.x_m))
                    .collect();
                let xs = xs.filter(|xs| !xs.is_empty())?;
                let x = xs.iter().sum::<f64>() / xs.len() as f64;
                let d = match lane.direction {
                    Direction::Positive => x,
                    Direction::Negative => length - x,
                };
                Some((lane.id, d))
            })
            .collect();
        LaneGeometry { centres_m: site.lanes.iter().map(|l| l.centre_y_m).collect(), sections_m }
    }

    /// Lanes at these centres, every one matched at its entrance (no sections).
    pub fn centres(centres_m: &[f64]) -> Self {
        LaneGeometry { centres_m: centres_m.to_vec(), sections_m: Vec::new() }
    }

    /// Distance from lane `lane`'s entrance to its instrumented section (m; 0 when it has
    /// none).
    pub fn section_m(&self, lane: u32) -> f64 {
        self.sections_m.iter().find(|(id, _)| *id == lane).map_or(0.0, |(_, d)| *d)
    }

    /// Time (s) a vehicle of lane `lane` entering at `entry_s` at `speed_mps` and
    /// `accel_mps2` passes the lane's instrumented section; the entry time itself when the
    /// lane has no section, and NaN when the vehicle never gets there (it stops first) or its
    /// speed is not a positive number.
    pub fn passage_s(&self, lane: u32, entry_s: f64, speed_mps: f64, accel_mps2: f64) -> f64 {
        let d = self.section_m(lane);
        if d == 0.0 {
            return entry_s;
        }
        let a = if accel_mps2.is_finite() { accel_mps2 } else { 0.0 };
        let disc = speed_mps * speed_mps + 2.0 * a * d;
        if !(speed_mps > 0.0 && disc >= 0.0) {
            return f64::NAN;
        }
        entry_s + 2.0 * d / (speed_mps + disc.sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_section_is_the_mean_of_the_lanes_gauges_in_its_direction_of_travel() {
        let mut site = bwim_sim::default_site();
        let g = LaneGeometry::of(&site);
        // The built-in lanes: gauges at 8, 10, 12 and 14 m, both driven towards +x.
        assert_eq!(g.sections_m, vec![(1, 11.0), (2, 11.0)]);
        assert_eq!(g.centres_m, vec![2.125, 6.375]);
        site.lanes[1].direction = Direction::Negative;
        let g = LaneGeometry::of(&site);
        assert_eq!(g.section_m(2), site.bridge.length_m() - 11.0);
        assert_eq!(g.section_m(7), 0.0);
        site.lanes[0].vssb_channels.push("no such channel".into());
        assert_eq!(LaneGeometry::of(&site).sections_m, vec![(2, site.bridge.length_m() - 11.0)]);
    }

    #[test]
    fn the_passage_time_follows_the_vehicles_motion() {
        let g = LaneGeometry { centres_m: vec![2.0], sections_m: vec![(1, 11.0)] };
        assert!((g.passage_s(1, 6.0, 20.0, 0.0) - 6.55).abs() < 1e-12);
        // x = v t + a t²/2 at the passage time, braking and accelerating.
        for a in [-1.5, 1.0] {
            let t = g.passage_s(1, 6.0, 20.0, a) - 6.0;
            assert!((20.0 * t + 0.5 * a * t * t - 11.0).abs() < 1e-12, "a {a}: t {t}");
        }
        // A vehicle that stops before the section never passes it; a lane without a section
        // passes at its entrance.
        assert!(g.passage_s(1, 6.0, 5.0, -1.5).is_nan());
        assert!(g.passage_s(1, 6.0, f64::NAN, 0.0).is_nan());
        assert_eq!(g.passage_s(2, 6.0, 20.0, 0.0), 6.0);
        assert_eq!(LaneGeometry::centres(&[2.0]).passage_s(1, 6.0, 20.0, 0.0), 6.0);
    }
}
