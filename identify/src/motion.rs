//! One axle's travel at constant acceleration: the trajectory the model fit places each axle's
//! response on.
//!
//! A vehicle has speed V(t) = v + a·(t − t_ref) (m/s; v its speed at the reference time t_ref,
//! a its constant acceleration in m/s², positive speeding up). Its axle i passes the chain's
//! reference position s_ref at τ_i with speed v_i = v + a·(τ_i − t_ref), and dt seconds later
//! it has travelled
//!
//! d(dt) = v_i·dt + a/2·dt²  (m, along the lane's direction of travel)
//!
//! while V stays positive. Vehicles do not reverse: where v_i + a·dt would be negative (a
//! braking vehicle after it stopped, or an accelerating one before it started), d stays at its
//! extremum −v_i²/(2a), as in the weighing stage's trajectory and the simulator's.
//!
//! The derivatives the Levenberg–Marquardt Jacobian needs, with t_ref held fixed:
//! ∂d/∂τ_i = −v_i (the dt-terms cancel), ∂d/∂v = dt, ∂d/∂a = (τ_i − t_ref)·dt + dt²/2; on the
//! extremum ∂d/∂τ_i = −v_i, ∂d/∂v = −v_i/a, ∂d/∂a = −v_i·(τ_i − t_ref)/a + v_i²/(2a²).
//! The travel of the window time t is d(t − τ_i); with a = 0 it is v·(t − τ_i) exactly.

/// A vehicle's motion: speed `v` at window time `t_ref` (m/s, s) and constant acceleration `a`
/// (m/s²; 0 = constant speed, where `t_ref` does not matter).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trajectory {
    /// Speed at `t_ref` (m/s).
    pub v: f64,
    /// Acceleration (m/s²).
    pub a: f64,
    /// Reference time of `v` (s).
    pub t_ref: f64,
}

impl Trajectory {
    /// The travel of the vehicle's axle that passes the reference position at `tau`.
    pub fn axle(&self, tau: f64) -> AxleMotion {
        AxleMotion::new(self.v, self.a, tau, self.t_ref)
    }

    /// Distance the vehicle travels from window time `t1` to `t2` (m).
    pub fn travel(&self, t1: f64, t2: f64) -> f64 {
        self.axle(t1).travel(t2 - t1)
    }
}

/// An axle's travel relative to its passage of the reference position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxleMotion {
    /// Speed when the axle passes the reference position (m/s, > 0).
    pub v: f64,
    /// Acceleration (m/s²).
    pub a: f64,
    /// τ_i − t_ref (s): lever of the acceleration in the axle's speed.
    pub lever: f64,
}

impl AxleMotion {
    /// An axle of a vehicle at speed `v` at `t_ref` with acceleration `a`, passing the
    /// reference position at `tau`.
    pub fn new(v: f64, a: f64, tau: f64, t_ref: f64) -> Self {
        // The lever stays in at a = 0 (where v + 0·lever is v exactly): ∂d/∂a needs it there.
        let lever = tau - t_ref;
        AxleMotion { v: v + a * lever, a, lever }
    }

    /// The extremum of the travel (m) when the vehicle reverses speed within the window: the
    /// range of `d` is (−∞, ∞) at a = 0, [−v²/(2a), ∞) for a > 0, (−∞, −v²/(2a)] for a < 0.
    fn extremum(&self) -> f64 {
        -self.v * self.v / (2.0 * self.a)
    }

    /// Travel `dt` seconds after the passage (m).
    #[inline]
    pub fn travel(&self, dt: f64) -> f64 {
        if self.a == 0.0 {
            return self.v * dt;
        }
        if self.v + self.a * dt < 0.0 {
            return self.extremum();
        }
        dt * (self.v + 0.5 * self.a * dt)
    }

    /// Travel `dt` seconds after the passage (m) and its derivatives in (τ_i, v, a).
    #[inline]
    pub fn travel_with_derivatives(&self, dt: f64) -> (f64, [f64; 3]) {
        let (v, a) = (self.v, self.a);
        if a != 0.0 && v + a * dt < 0.0 {
            let d_a = -v * self.lever / a + v * v / (2.0 * a * a);
            return (self.extremum(), [-v, -v / a, d_a]);
        }
        (dt * (v + 0.5 * a * dt), [-v, dt, self.lever * dt + 0.5 * dt * dt])
    }

    /// Seconds after the passage at which the travel is `d` (m): −∞ or +∞ when `d` lies beyond
    /// the extremum on the side of the past or of the future (never reached, the vehicle was
    /// or stays on the other side).
    pub fn time_to(&self, d: f64) -> f64 {
        let (v, a) = (self.v, self.a);
        if a == 0.0 {
            return d / v;
        }
        let disc = v * v + 2.0 * a * d;
        if disc <= 0.0 {
            // Beyond the extremum: behind where a starting vehicle was at rest, or ahead of
            // where a braking one stops.
            return if a > 0.0 { f64::NEG_INFINITY } else { f64::INFINITY };
        }
        // The root where V = v + a·dt = sqrt(disc) ≥ 0, in the form without cancellation.
        2.0 * d / (v + disc.sqrt())
    }

    /// Speed `dt` seconds after the passage (m/s, ≥ 0).
    pub fn speed(&self, dt: f64) -> f64 {
        (self.v + self.a * dt).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn travel_and_time_are_inverse_and_constant_speed_is_exact() {
        let m = AxleMotion::new(20.0, 0.0, 3.0, 1.0);
        assert_eq!((m.v, m.lever), (20.0, 2.0));
        assert_eq!(m.travel(0.25), 5.0);
        assert_eq!(m.time_to(5.0), 0.25);
        // Braking at 2 m/s² from 20 m/s at t_ref, passage 1 s later: 18 m/s, stops 9 s later
        // after 81 m.
        let b = AxleMotion::new(20.0, -2.0, 2.0, 1.0);
        assert_eq!((b.v, b.lever), (18.0, 1.0));
        for d in [-30.0, -1.0, 0.0, 10.0, 80.0] {
            let t = b.time_to(d);
            assert!((b.travel(t) - d).abs() < 1e-12, "d {d}: t {t}");
            assert!(b.speed(t) > 0.0);
        }
        assert_eq!(b.travel(9.0), 81.0);
        assert_eq!(b.travel(20.0), 81.0);
        assert_eq!(b.time_to(82.0), f64::INFINITY);
        // Accelerating at 2 m/s² from 4 m/s: was at rest 2 s before, 4 m behind.
        let s = AxleMotion::new(4.0, 2.0, 0.0, 0.0);
        assert_eq!(s.travel(-5.0), -4.0);
        assert_eq!(s.time_to(-5.0), f64::NEG_INFINITY);
        assert!((s.time_to(-3.0) - (-1.0)).abs() < 1e-12);
    }

    #[test]
    fn derivatives_match_central_differences() {
        let (v, a, tau, t_ref) = (17.0, -1.3, 2.4, 1.9);
        for dt in [-0.7, -0.1, 0.0, 0.3, 1.1, 14.0] {
            let d =
                |v: f64, a: f64, tau: f64| AxleMotion::new(v, a, tau, t_ref).travel(dt + 2.4 - tau);
            let (x, g) = AxleMotion::new(v, a, tau, t_ref).travel_with_derivatives(dt);
            assert!((x - d(v, a, tau)).abs() < 1e-12);
            let h = 1e-6;
            let num = [
                (d(v, a, tau + h) - d(v, a, tau - h)) / (2.0 * h),
                (d(v + h, a, tau) - d(v - h, a, tau)) / (2.0 * h),
                (d(v, a + h, tau) - d(v, a - h, tau)) / (2.0 * h),
            ];
            // ∂/∂τ is at a fixed window time t = τ + dt (the model's column at a sample).
            for k in 0..3 {
                assert!((g[k] - num[k]).abs() < 1e-6, "dt {dt} k {k}: {} vs {}", g[k], num[k]);
            }
        }
    }
}
