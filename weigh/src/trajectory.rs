//! Where each axle of a vehicle is at a time: the trajectory model of the weighing stage.
//!
//! s(t) = v·τ + a/2·τ², τ = t − t0, is the distance travelled by the first axle since it
//! entered the lane at t0 (time in window seconds: t = sample index / fs). Axle i is at
//! s(t) − offset_i along the lane; in bridge x that is x = s − offset_i for a lane in the
//! positive direction and x = L − (s − offset_i) for the negative direction. Vehicles do not
//! reverse: when v + a·τ would change sign, s stays at its extremum −v²/(2a).

use bwim_site::Direction;

use crate::WeighError;

/// One vehicle as the identification stage sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleAxles {
    /// Lane id.
    pub lane: u32,
    /// Speed at t0 (m/s, > 0).
    pub speed_mps: f64,
    /// Constant acceleration (m/s²).
    pub accel_mps2: f64,
    /// Time (s, window time) at which the first axle is at the lane's entrance.
    pub t0_s: f64,
    /// Distance of each axle behind the first (m): 0 first, non-decreasing.
    pub axle_offsets_m: Vec<f64>,
    /// Axle groups (indices into the axles), a partition of the axles in order; empty = each
    /// axle its own group.
    pub groups: Vec<Vec<usize>>,
    /// Where the vehicle drives across the deck (m from the left kerb, the identification's
    /// estimate); `None`: on its lane's centre. When the per-channel influence lines hold
    /// lateral stations, the stacked per-channel solve models the vehicle with the lines
    /// interpolated to this position (`weigh.lateral_stations`).
    pub lateral_y_m: Option<f64>,
    /// Identification found the vehicle between two lanes (its record's `lane_uncertain`):
    /// with `weigh.lateral_stations = "straddling"` only such vehicles are modelled at
    /// `lateral_y_m`.
    pub straddling: bool,
}

impl VehicleAxles {
    /// Checks the fields; `what` names this vehicle in errors.
    pub fn validate(&self, what: &str) -> Result<(), WeighError> {
        if !(self.speed_mps.is_finite() && self.speed_mps > 0.0) {
            return Err(WeighError::input(
                format!("{what}.speed_mps"),
                format!("must be positive, got {}", self.speed_mps),
            ));
        }
        if !self.accel_mps2.is_finite() || !self.t0_s.is_finite() {
            return Err(WeighError::input(what, "accel_mps2 and t0_s must be finite"));
        }
        if self.axle_offsets_m.is_empty() {
            return Err(WeighError::input(format!("{what}.axle_offsets_m"), "no axles"));
        }
        let mut last = 0.0;
        for (i, o) in self.axle_offsets_m.iter().enumerate() {
            if !(o.is_finite() && *o >= last) || (i == 0 && *o != 0.0) {
                return Err(WeighError::input(
                    format!("{what}.axle_offsets_m[{i}]"),
                    format!("offsets must start at 0 and not decrease, got {o}"),
                ));
            }
            last = *o;
        }
        if !self.groups.is_empty() {
            let flat: Vec<usize> = self.groups.iter().flatten().copied().collect();
            if flat != (0..self.axle_offsets_m.len()).collect::<Vec<_>>()
                || self.groups.iter().any(|g| g.is_empty())
            {
                return Err(WeighError::input(
                    format!("{what}.groups"),
                    "must partition the axles 0..n in order, without empty groups",
                ));
            }
        }
        if let Some(y) = self.lateral_y_m
            && !y.is_finite()
        {
            return Err(WeighError::input(
                format!("{what}.lateral_y_m"),
                format!("must be finite, got {y}"),
            ));
        }
        Ok(())
    }

    /// Number of axles.
    pub fn axles(&self) -> usize {
        self.axle_offsets_m.len()
    }

    /// The groups, each axle its own group when none are given.
    pub fn groups_or_singletons(&self) -> Vec<Vec<usize>> {
        if self.groups.is_empty() {
            (0..self.axles()).map(|i| vec![i]).collect()
        } else {
            self.groups.clone()
        }
    }

    /// Distance travelled by the first axle at time t (s).
    pub fn travelled_m(&self, t: f64) -> f64 {
        let (v, a) = (self.speed_mps, self.accel_mps2);
        let mut tau = t - self.t0_s;
        if a != 0.0 {
            let stop = -v / a;
            if (a < 0.0 && tau > stop) || (a > 0.0 && tau < stop) {
                tau = stop;
            }
        }
        v * tau + 0.5 * a * tau * tau
    }

    /// Bridge x (m) of axle `axle` at time t (s), for a bridge of length `length_m`.
    pub fn axle_x_m(&self, axle: usize, t: f64, direction: Direction, length_m: f64) -> f64 {
        let s = self.travelled_m(t) - self.axle_offsets_m[axle];
        match direction {
            Direction::Positive => s,
            Direction::Negative => length_m - s,
        }
    }

    /// Time (s) at which the first axle has travelled `s` m, if it ever does.
    pub fn time_at_m(&self, s: f64) -> Option<f64> {
        let (v, a) = (self.speed_mps, self.accel_mps2);
        if a == 0.0 {
            return Some(self.t0_s + s / v);
        }
        // a/2 τ² + v τ − s = 0, the root on the forward branch (v + a τ ≥ 0).
        let disc = v * v + 2.0 * a * s;
        if disc < 0.0 {
            return None;
        }
        Some(self.t0_s + (-v + disc.sqrt()) / a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn truck() -> VehicleAxles {
        VehicleAxles {
            lane: 1,
            speed_mps: 20.0,
            accel_mps2: -2.0,
            t0_s: 1.0,
            axle_offsets_m: vec![0.0, 4.0],
            groups: vec![],
            lateral_y_m: None,
            straddling: false,
        }
    }

    #[test]
    fn positions_follow_the_kinematics_and_direction() {
        let v = truck();
        assert_eq!(v.axle_x_m(0, 1.0, Direction::Positive, 30.0), 0.0);
        assert_eq!(v.axle_x_m(1, 2.0, Direction::Positive, 30.0), 20.0 - 1.0 - 4.0);
        assert_eq!(v.axle_x_m(0, 2.0, Direction::Negative, 30.0), 30.0 - 19.0);
        // Stops after 10 s at 100 m and stays there.
        assert_eq!(v.travelled_m(11.0), 100.0);
        assert_eq!(v.travelled_m(50.0), 100.0);
        let t = v.time_at_m(19.0).expect("reached");
        assert!((t - 2.0).abs() < 1e-12);
        assert!(v.time_at_m(101.0).is_none());
    }

    #[test]
    fn invalid_vehicles_are_named() {
        let mut v = truck();
        v.axle_offsets_m = vec![0.0, -1.0];
        assert!(v.validate("v").is_err());
        let mut v = truck();
        v.groups = vec![vec![1], vec![0]];
        assert!(v.validate("v").is_err());
        let mut v = truck();
        v.speed_mps = 0.0;
        assert!(v.validate("v").is_err());
        assert!(truck().validate("v").is_ok());
    }
}
