//! Model columns that are zero outside a few runs of rows.
//!
//! A fit's rows are the signals of a chain stacked (signal j's sample i is row j·T + i), and an
//! axle's model column is nonzero only where its response reaches: one run of rows per signal,
//! one VSSB base long (≈ 100 of a signal's thousands of rows at 20 m/s and 512 Hz). Storing
//! the runs alone makes the column's dot products, norms and updates cost its support rather
//! than the window, which is what the fit spends its time on. Sums run over the rows in
//! increasing order, as a dense loop would, so a norm is the dense one to the last bit.

/// A column of `rows` stacked rows, nonzero only on its runs.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SparseCol {
    /// (first row, offset of its first value in `vals`, length), in increasing row order and
    /// not overlapping.
    runs: Vec<(usize, usize, usize)>,
    /// The values of every run, one after the other.
    vals: Vec<f64>,
}

impl SparseCol {
    /// An empty (all-zero) column.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends a run of `len` zero rows from `row` (after every run already there) and returns
    /// its values to fill.
    ///
    /// # Panics
    /// If the run starts before the end of the last one (a bug of the caller, not of input).
    pub fn push_run(&mut self, row: usize, len: usize) -> &mut [f64] {
        if let Some(&(r, _, l)) = self.runs.last() {
            assert!(row >= r + l, "sparse column runs must be appended in row order");
        }
        let off = self.vals.len();
        self.runs.push((row, off, len));
        self.vals.resize(off + len, 0.0);
        &mut self.vals[off..]
    }

    /// Appends a run from `row` holding the last run's values times `c` (after every run
    /// already there); nothing when the column has no run.
    pub fn push_scaled_last(&mut self, row: usize, c: f64) {
        let Some(&(_, off, len)) = self.runs.last() else { return };
        self.push_run(row, len);
        let (head, tail) = self.vals.split_at_mut(off + len);
        tail.iter_mut().zip(&head[off..]).for_each(|(t, v)| *t = c * v);
    }

    /// The runs as (first row, values).
    pub fn runs(&self) -> impl Iterator<Item = (usize, &[f64])> {
        self.runs.iter().map(|&(r, o, l)| (r, &self.vals[o..o + l]))
    }

    /// Replaces every run by `runs` (first row, values; in increasing row order, not
    /// overlapping): what a filter does when it spreads a run over its whole signal.
    pub fn replace_runs(&mut self, runs: Vec<(usize, Vec<f64>)>) {
        self.runs.clear();
        self.vals.clear();
        for (row, v) in runs {
            self.push_run(row, v.len()).copy_from_slice(&v);
        }
    }

    /// Σ x², over the rows in order.
    pub fn norm_squared(&self) -> f64 {
        self.vals.iter().map(|x| x * x).sum()
    }

    /// Σ x·d over the column's rows, `d` a dense column of the stacked rows.
    pub fn dot_dense(&self, d: &[f64]) -> f64 {
        self.runs()
            .map(|(r, v)| v.iter().zip(&d[r..r + v.len()]).map(|(a, b)| a * b).sum::<f64>())
            .sum()
    }

    /// Σ x·y over the rows both columns have.
    pub fn dot(&self, other: &SparseCol) -> f64 {
        let mut sum = 0.0;
        let (mut i, mut k) = (0, 0);
        while i < self.runs.len() && k < other.runs.len() {
            let (ra, oa, la) = self.runs[i];
            let (rb, ob, lb) = other.runs[k];
            let lo = ra.max(rb);
            let hi = (ra + la).min(rb + lb);
            if lo < hi {
                let a = &self.vals[oa + lo - ra..oa + hi - ra];
                let b = &other.vals[ob + lo - rb..ob + hi - rb];
                sum += a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
            }
            if ra + la <= rb + lb {
                i += 1;
            } else {
                k += 1;
            }
        }
        sum
    }

    /// d += a·x, `d` a dense column of the stacked rows.
    pub fn axpy_into(&self, a: f64, d: &mut [f64]) {
        for (r, v) in self.runs() {
            d[r..r + v.len()].iter_mut().zip(v).for_each(|(y, x)| *y += a * x);
        }
    }

    /// The dense column of `rows` rows.
    pub fn to_dense(&self, rows: usize) -> Vec<f64> {
        let mut d = vec![0.0; rows];
        for (r, v) in self.runs() {
            d[r..r + v.len()].copy_from_slice(v);
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn col(runs: &[(usize, &[f64])]) -> SparseCol {
        let mut c = SparseCol::new();
        for &(r, v) in runs {
            c.push_run(r, v.len()).copy_from_slice(v);
        }
        c
    }

    #[test]
    fn products_equal_the_dense_ones() {
        let a = col(&[(1, &[1.0, 2.0, 3.0]), (7, &[4.0, -1.0])]);
        let b = col(&[(0, &[5.0, 6.0]), (3, &[2.0]), (6, &[1.0, 1.0, 1.0, 1.0])]);
        let (da, db) = (a.to_dense(10), b.to_dense(10));
        assert_eq!(da, vec![0.0, 1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 4.0, -1.0, 0.0]);
        let dense: f64 = da.iter().zip(&db).map(|(x, y)| x * y).sum();
        // Overlaps: row 1 (1·6), row 3 (3·2), rows 7, 8 (4·1 − 1·1).
        assert_eq!(dense, 15.0);
        assert_eq!(a.dot(&b), 15.0);
        assert_eq!(b.dot(&a), 15.0);
        assert_eq!(a.dot_dense(&db), 15.0);
        assert_eq!(a.norm_squared(), 31.0);
        let mut d = db.clone();
        a.axpy_into(2.0, &mut d);
        assert_eq!(d, vec![5.0, 8.0, 4.0, 8.0, 0.0, 0.0, 1.0, 9.0, -1.0, 1.0]);
        assert_eq!(SparseCol::new().dot(&a), 0.0);
    }

    #[test]
    fn runs_are_filled_and_replaced_in_order() {
        let mut a = col(&[(2, &[1.0, 2.0])]);
        a.push_run(5, 1)[0] = 8.0;
        assert_eq!(a.to_dense(6), vec![0.0, 0.0, 1.0, 2.0, 0.0, 8.0]);
        assert_eq!(a.runs().map(|(r, v)| (r, v.len())).collect::<Vec<_>>(), [(2, 2), (5, 1)]);
        a.replace_runs(vec![(0, vec![1.0; 3]), (4, vec![2.0; 2])]);
        assert_eq!(a.to_dense(6), vec![1.0, 1.0, 1.0, 0.0, 2.0, 2.0]);
    }

    #[test]
    #[should_panic(expected = "row order")]
    fn overlapping_runs_are_refused() {
        let mut a = col(&[(2, &[1.0, 2.0])]);
        a.push_run(3, 1);
    }
}
