//! Piecewise-linear response functions of one moving unit load.
//!
//! A [`Pwl`] gives a signal's response (µε per unit amplitude) to one axle at travel position
//! `s` (m from the lane entrance). It is linear between knots and zero outside
//! `[knots[0], knots[last]]`, where its end values must be zero, so it is continuous. Isolated
//! (VSSB) responses are exactly of this form for any supports (He et al., Eq. 11/13); influence
//! lines of statically indeterminate beams are tabulated finely enough to be.

/// A continuous piecewise-linear function with compact support.
#[derive(Debug, Clone, PartialEq)]
pub struct Pwl {
    knots: Vec<f64>,
    values: Vec<f64>,
    /// `cum[k]` = ∫ from `knots[0]` to `knots[k]` (m·µε per unit amplitude).
    cum: Vec<f64>,
    /// `slopes[k]`: slope of segment k (per m), kept so a sweep does not divide per point.
    slopes: Vec<f64>,
    /// Whether every value is 0 (the response of a signal to a component it does not hold).
    zero: bool,
}

impl Pwl {
    /// Builds from increasing knots and their values (end values are forced to zero).
    pub fn new(knots: Vec<f64>, mut values: Vec<f64>) -> Option<Self> {
        if knots.len() < 2 || knots.len() != values.len() {
            return None;
        }
        if knots.windows(2).any(|w| w[1] <= w[0]) || knots.iter().any(|k| !k.is_finite()) {
            return None;
        }
        values[0] = 0.0;
        let last = values.len() - 1;
        values[last] = 0.0;
        let mut cum = Vec::with_capacity(knots.len());
        let mut acc = 0.0;
        cum.push(acc);
        for k in 1..knots.len() {
            acc += 0.5 * (values[k] + values[k - 1]) * (knots[k] - knots[k - 1]);
            cum.push(acc);
        }
        let slopes = knots
            .windows(2)
            .zip(values.windows(2))
            .map(|(x, y)| (y[1] - y[0]) / (x[1] - x[0]))
            .collect();
        let zero = values.iter().all(|v| *v == 0.0);
        Some(Pwl { knots, values, cum, slopes, zero })
    }

    /// Builds from `(knot, value)` points in any order (sorted here; see [`Pwl::new`]).
    pub fn from_points(mut pts: Vec<(f64, f64)>) -> Option<Self> {
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (knots, values) = pts.into_iter().unzip();
        Pwl::new(knots, values)
    }

    /// Support `[first knot, last knot]` (m).
    #[inline]
    pub fn support(&self) -> (f64, f64) {
        (self.knots[0], self.knots[self.knots.len() - 1])
    }

    /// Knot positions.
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// Values at the knots.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Segment index holding `s` (caller ensures `s` lies inside the support).
    #[inline]
    fn segment(&self, s: f64) -> usize {
        let k = self.knots.partition_point(|&x| x <= s);
        k.saturating_sub(1).min(self.knots.len() - 2)
    }

    /// Value and slope (per m) at `s`.
    pub fn eval(&self, s: f64) -> (f64, f64) {
        let (a, b) = self.support();
        if !(s >= a && s <= b) {
            return (0.0, 0.0);
        }
        self.on_segment(self.segment(s), s)
    }

    /// Value and slope at `s` on segment `k`.
    #[inline]
    fn on_segment(&self, k: usize, s: f64) -> (f64, f64) {
        let slope = self.slopes[k];
        (self.values[k] + slope * (s - self.knots[k]), slope)
    }

    /// As [`Pwl::eval`] for increasing `s` in a loop: `hint` (start at 0) keeps the segment
    /// of the last call, so a sweep costs O(1) per point instead of a binary search.
    #[inline]
    pub fn eval_sweep(&self, s: f64, hint: &mut usize) -> (f64, f64) {
        let (a, b) = self.support();
        if !(s >= a && s <= b) {
            return (0.0, 0.0);
        }
        let last = self.knots.len() - 2;
        if *hint > last || self.knots[*hint] > s {
            *hint = self.segment(s);
        }
        while *hint < last && self.knots[*hint + 1] <= s {
            *hint += 1;
        }
        self.on_segment(*hint, s)
    }

    /// As [`Pwl::eval_sweep`], but returns the antiderivative F(s) = ∫ from the support's start
    /// to `s` (m·µε per unit amplitude; the whole integral beyond the support) and the value.
    #[inline]
    pub fn integral_sweep(&self, s: f64, hint: &mut usize) -> (f64, f64) {
        let (a, b) = self.support();
        // Before the support, or NaN: nothing integrated yet.
        if s < a || s.is_nan() {
            return (0.0, 0.0);
        }
        if s > b {
            return (self.cum[self.cum.len() - 1], 0.0);
        }
        let (val, slope) = self.eval_sweep(s, hint);
        let k = *hint;
        let dx = s - self.knots[k];
        (self.cum[k] + self.values[k] * dx + 0.5 * slope * dx * dx, val)
    }

    /// Whether the function is 0 everywhere (model columns skip it).
    pub fn is_zero(&self) -> bool {
        self.zero
    }

    /// The factor c with `self` = c·`base` (the same knots, every value c times base's to
    /// within 1e-12 of the largest), or `None`: a transfer-force group's responses are one
    /// deflection shape scaled per signal, whose columns are then evaluated once.
    pub fn multiple_of(&self, base: &Pwl) -> Option<f64> {
        if self.zero || base.zero || self.knots != base.knots {
            return None;
        }
        let i = (0..base.values.len())
            .max_by(|&a, &b| base.values[a].abs().total_cmp(&base.values[b].abs()))?;
        let c = self.values[i] / base.values[i];
        let tol = 1e-12 * self.max_abs();
        (c.is_finite()
            && self.values.iter().zip(&base.values).all(|(v, b)| (v - c * b).abs() <= tol))
        .then_some(c)
    }

    /// Largest absolute value.
    pub fn max_abs(&self) -> f64 {
        self.values.iter().fold(0.0, |m, v| m.max(v.abs()))
    }

    /// Linear combination Σ w_k · f_k on the union of knots (all supports merged).
    pub fn combine(parts: &[(f64, &Pwl)]) -> Option<Pwl> {
        let mut knots: Vec<f64> = parts.iter().flat_map(|(_, p)| p.knots.iter().copied()).collect();
        knots.sort_by(f64::total_cmp);
        knots.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        let values =
            knots.iter().map(|&s| parts.iter().map(|(w, p)| w * p.eval(s).0).sum()).collect();
        Pwl::new(knots, values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangle_evaluates_and_combines() {
        let t = Pwl::new(vec![0.0, 1.0, 3.0], vec![0.0, 2.0, 0.0]).expect("valid");
        assert_eq!(t.eval(0.5), (1.0, 2.0));
        assert_eq!(t.eval(2.0), (1.0, -1.0));
        assert_eq!(t.eval(-1.0), (0.0, 0.0));
        assert_eq!(t.eval(3.5), (0.0, 0.0));
        let u = Pwl::new(vec![2.0, 4.0], vec![0.0, 0.0]).expect("valid");
        assert!(u.is_zero() && !t.is_zero());
        assert!(Pwl::combine(&[(0.0, &t)]).expect("valid").is_zero());
        let mut hint = 0;
        for k in 0..=40 {
            let x = -0.5 + 0.1 * k as f64;
            assert_eq!(t.eval_sweep(x, &mut hint), t.eval(x), "at {x}");
        }
        assert_eq!(t.eval_sweep(0.5, &mut hint), t.eval(0.5), "after a step back");
        // Antiderivative: ∫₀¹ 2x dx = 1, ∫₁^2.5 = 2·1.5 − 0.5·1.5² = 1.875, ∫₀³ = 3.
        let mut hint = 0;
        let f = |x: f64, h: &mut usize| t.integral_sweep(x, h).0;
        assert_eq!(f(-1.0, &mut hint), 0.0);
        assert!((f(1.0, &mut hint) - 1.0).abs() < 1e-12);
        assert!((f(2.5, &mut hint) - 2.875).abs() < 1e-12);
        assert!((f(9.0, &mut hint) - 3.0).abs() < 1e-12);
        let c = Pwl::combine(&[(2.0, &t), (1.0, &u)]).expect("valid");
        assert_eq!(c.support(), (0.0, 4.0));
        assert!((c.eval(1.0).0 - 4.0).abs() < 1e-12);
    }
}
