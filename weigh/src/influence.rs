//! Evaluating a tabulated influence line at any x.
//!
//! Ordinates I_k at x_k = x0 + k·dx (µε per kN). Linear: I(x) = (1 − f)·I_k + f·I_{k+1} with
//! u = (x − x0)/dx, k = ⌊u⌋, f = u − k. Cubic: Hermite on [x_k, x_{k+1}] with Catmull–Rom
//! slopes (I_{k+1} − I_{k−1})/2 per spacing, the missing end neighbour extrapolated linearly
//! (2·I_0 − I_1), so straight segments stay straight. I(x) = 0 outside the table and outside
//! the bridge [0, L] (a load off the bridge gives no response).

use bwim_site::{InfluenceLine, Interpolation};

use crate::WeighError;

/// An influence line ready for evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct IlTable {
    x0: f64,
    dx: f64,
    ordinates: Vec<f64>,
    interpolation: Interpolation,
    bridge_length_m: f64,
}

impl IlTable {
    /// Prepares `il` for evaluation on a bridge of length `bridge_length_m`.
    pub fn new(
        il: &InfluenceLine,
        interpolation: Interpolation,
        bridge_length_m: f64,
    ) -> Result<Self, WeighError> {
        if !(il.dx_m.is_finite() && il.dx_m > 0.0) || il.microstrain_per_kn.len() < 2 {
            return Err(WeighError::input(
                format!("influence line of lane {} ({:?})", il.lane, il.channel),
                "needs dx_m > 0 and at least two ordinates",
            ));
        }
        if !il.x0_m.is_finite() || il.microstrain_per_kn.iter().any(|v| !v.is_finite()) {
            return Err(WeighError::input(
                format!("influence line of lane {} ({:?})", il.lane, il.channel),
                "ordinates must be finite",
            ));
        }
        if !(bridge_length_m.is_finite() && bridge_length_m > 0.0) {
            return Err(WeighError::input("bridge length", "must be positive"));
        }
        Ok(IlTable {
            x0: il.x0_m,
            dx: il.dx_m,
            ordinates: il.microstrain_per_kn.clone(),
            interpolation,
            bridge_length_m,
        })
    }

    /// The x range (m) where the line may be non-zero: the table ∩ the bridge.
    pub fn support(&self) -> (f64, f64) {
        let end = self.x0 + self.dx * (self.ordinates.len() - 1) as f64;
        (self.x0.max(0.0), end.min(self.bridge_length_m))
    }

    /// The ordinate (µε per kN) at x (m).
    pub fn eval(&self, x: f64) -> f64 {
        if !(0.0..=self.bridge_length_m).contains(&x) {
            return 0.0;
        }
        let u = (x - self.x0) / self.dx;
        let last = (self.ordinates.len() - 1) as f64;
        if !(0.0..=last).contains(&u) {
            return 0.0;
        }
        let n = self.ordinates.len();
        let k = (u.floor() as usize).min(n - 2);
        let f = u - k as f64;
        let y = &self.ordinates;
        match self.interpolation {
            Interpolation::Linear => (1.0 - f) * y[k] + f * y[k + 1],
            Interpolation::Cubic => {
                let ym1 = if k == 0 { 2.0 * y[0] - y[1] } else { y[k - 1] };
                let yp2 = if k + 2 < n { y[k + 2] } else { 2.0 * y[n - 1] - y[n - 2] };
                let m0 = 0.5 * (y[k + 1] - ym1);
                let m1 = 0.5 * (yp2 - y[k]);
                let (f2, f3) = (f * f, f * f * f);
                (2.0 * f3 - 3.0 * f2 + 1.0) * y[k]
                    + (f3 - 2.0 * f2 + f) * m0
                    + (-2.0 * f3 + 3.0 * f2) * y[k + 1]
                    + (f3 - f2) * m1
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(ords: Vec<f64>) -> InfluenceLine {
        InfluenceLine {
            lane: 1,
            channel: None,
            x0_m: 0.0,
            dx_m: 1.0,
            microstrain_per_kn: ords,
            source: String::new(),
            lateral_y_m: None,
        }
    }

    #[test]
    fn linear_interpolates_and_is_zero_outside() {
        let t = IlTable::new(&line(vec![0.0, 2.0, 4.0, 0.0]), Interpolation::Linear, 2.5)
            .expect("valid");
        assert_eq!(t.eval(0.5), 1.0);
        assert_eq!(t.eval(2.0), 4.0);
        assert_eq!(t.eval(2.25), 3.0);
        assert_eq!(t.eval(2.75), 0.0, "beyond the bridge end");
        assert_eq!(t.eval(-0.1), 0.0);
        assert_eq!(t.support(), (0.0, 2.5));
    }

    #[test]
    fn cubic_is_exact_on_straight_lines_and_passes_nodes() {
        let t = IlTable::new(&line(vec![1.0, 3.0, 5.0, 7.0]), Interpolation::Cubic, 10.0)
            .expect("valid");
        for x in [0.0, 0.3, 1.0, 1.7, 2.5, 3.0] {
            assert!((t.eval(x) - (1.0 + 2.0 * x)).abs() < 1e-14, "{x}");
        }
        let t = IlTable::new(&line(vec![0.0, 1.0, 0.0, 2.0]), Interpolation::Cubic, 10.0)
            .expect("valid");
        assert!((t.eval(1.0) - 1.0).abs() < 1e-15 && (t.eval(3.0) - 2.0).abs() < 1e-15);
    }

    #[test]
    fn bad_tables_are_errors() {
        assert!(IlTable::new(&line(vec![1.0]), Interpolation::Linear, 1.0).is_err());
        assert!(IlTable::new(&line(vec![1.0, f64::NAN]), Interpolation::Linear, 1.0).is_err());
        assert!(IlTable::new(&line(vec![1.0, 2.0]), Interpolation::Linear, 0.0).is_err());
    }
}
