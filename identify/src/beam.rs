//! The site's bridge as a 1-D Euler–Bernoulli beam: moment influence lines at gauges and the
//! bending-strain shapes of its first vibration modes.
//!
//! Hermite (cubic) beam elements of uniform EI and uniform mass on a mesh that holds every
//! support and every gauge as a node, no element longer than `max_element_m`. For loads at nodes
//! the cubic elements are exact, so the moment influence line at a gauge is exact at the nodes
//! and linear in between (exact for statically determinate spans, within O(h²) otherwise).
//!
//! Sign conventions: deflection w positive upward, rotation θ = dw/dx, sagging moment
//! M = EI·w'' positive (tension in the bottom fibre, positive gauge strain), unit load acting
//! downward. The moment at gauge g for a unit load at node j is, by symmetry of K,
//! M_g = −EI · (K⁻¹ m_g)_{w_j}, with m_g the curvature operator of the element right of g: one
//! solve per gauge. Modes solve K φ = ω² M φ with the consistent mass matrix; a mode's strain
//! shape at a gauge is its curvature m_g·φ (scale arbitrary).
//!
//! Uniform EI and mass are assumed; the influence lines (not their scale) are then independent
//! of EI unless supports are elastic, which needs the site's section.

use bwim_site::{Bridge, Support};
use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

use crate::IdentifyError;

/// A meshed beam with its factorised stiffness.
pub struct BeamModel {
    nodes: Vec<f64>,
    free: Vec<usize>,
    k_free: DMatrix<f64>,
    chol: Cholesky<f64, Dyn>,
    ei: f64,
}

const MAX_ELEMENT_M: f64 = 0.1;

fn element_k(ei: f64, le: f64) -> [[f64; 4]; 4] {
    let a = ei / le.powi(3);
    [
        [12.0 * a, 6.0 * le * a, -12.0 * a, 6.0 * le * a],
        [6.0 * le * a, 4.0 * le * le * a, -6.0 * le * a, 2.0 * le * le * a],
        [-12.0 * a, -6.0 * le * a, 12.0 * a, -6.0 * le * a],
        [6.0 * le * a, 2.0 * le * le * a, -6.0 * le * a, 4.0 * le * le * a],
    ]
}

fn element_m(le: f64) -> [[f64; 4]; 4] {
    let c = le / 420.0;
    [
        [156.0 * c, 22.0 * le * c, 54.0 * c, -13.0 * le * c],
        [22.0 * le * c, 4.0 * le * le * c, 13.0 * le * c, -3.0 * le * le * c],
        [54.0 * c, 13.0 * le * c, 156.0 * c, -22.0 * le * c],
        [-13.0 * le * c, -3.0 * le * le * c, -22.0 * le * c, 4.0 * le * le * c],
    ]
}

impl BeamModel {
    /// Meshes the bridge with every position in `extra_nodes` (gauges) as a node.
    pub fn new(bridge: &Bridge, extra_nodes: &[f64]) -> Result<Self, IdentifyError> {
        let supports_x = bridge.support_x_m();
        let len = bridge.length_m();
        let mut fixed_pts: Vec<f64> = supports_x.clone();
        fixed_pts.extend(extra_nodes.iter().copied().filter(|x| *x > 0.0 && *x < len));
        fixed_pts.sort_by(f64::total_cmp);
        fixed_pts.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        let mut nodes = vec![fixed_pts[0]];
        for w in fixed_pts.windows(2) {
            let n = ((w[1] - w[0]) / MAX_ELEMENT_M).ceil().max(1.0) as usize;
            for k in 1..=n {
                nodes.push(w[0] + (w[1] - w[0]) * k as f64 / n as f64);
            }
        }
        let ei = bridge.section.map_or(1.0, |s| s.elastic_modulus_pa * s.inertia_m4);
        let ndof = 2 * nodes.len();
        let mut k = DMatrix::<f64>::zeros(ndof, ndof);
        for e in 0..nodes.len() - 1 {
            let ke = element_k(ei, nodes[e + 1] - nodes[e]);
            for (a, row) in ke.iter().enumerate() {
                for (b, v) in row.iter().enumerate() {
                    k[(2 * e + a, 2 * e + b)] += v;
                }
            }
        }
        let mut fixed = vec![false; ndof];
        for (xs, sup) in supports_x.iter().zip(&bridge.supports) {
            let node = nearest(&nodes, *xs);
            match sup {
                Support::Pinned => fixed[2 * node] = true,
                Support::Fixed => {
                    fixed[2 * node] = true;
                    fixed[2 * node + 1] = true;
                }
                Support::Elastic { vertical_n_per_m, rotational_nm_per_rad } => {
                    if bridge.section.is_none() {
                        return Err(IdentifyError::Site(
                            "elastic supports need bridge.section for influence lines".into(),
                        ));
                    }
                    k[(2 * node, 2 * node)] += vertical_n_per_m;
                    k[(2 * node + 1, 2 * node + 1)] += rotational_nm_per_rad;
                }
            }
        }
        let free: Vec<usize> = (0..ndof).filter(|d| !fixed[*d]).collect();
        let k_free = DMatrix::from_fn(free.len(), free.len(), |i, j| k[(free[i], free[j])]);
        let Some(chol) = k_free.clone().cholesky() else {
            return Err(IdentifyError::Site(
                "the supports do not hold the beam (stiffness matrix is singular)".into(),
            ));
        };
        Ok(BeamModel { nodes, free, k_free, chol, ei })
    }

    /// Node positions (m).
    pub fn nodes(&self) -> &[f64] {
        &self.nodes
    }

    /// Curvature operator (over all DOFs) at node `n`, from the element on its right (or left
    /// at the last node).
    fn curvature_row(&self, x: f64) -> Vec<(usize, f64)> {
        let n = nearest(&self.nodes, x);
        if n + 1 < self.nodes.len() {
            let le = self.nodes[n + 1] - self.nodes[n];
            vec![
                (2 * n, -6.0 / (le * le)),
                (2 * n + 1, -4.0 / le),
                (2 * n + 2, 6.0 / (le * le)),
                (2 * n + 3, -2.0 / le),
            ]
        } else {
            let le = self.nodes[n] - self.nodes[n - 1];
            vec![
                (2 * n - 2, 6.0 / (le * le)),
                (2 * n - 1, 2.0 / le),
                (2 * n, -6.0 / (le * le)),
                (2 * n + 1, 4.0 / le),
            ]
        }
    }

    /// Moment influence line at `x` (N·m per N of downward load) at every node.
    pub fn moment_influence(&self, x: f64) -> Result<Vec<f64>, IdentifyError> {
        let mut rhs = DVector::<f64>::zeros(self.free.len());
        for (dof, c) in self.curvature_row(x) {
            if let Some(i) = self.free.iter().position(|d| *d == dof) {
                rhs[i] = c;
            }
        }
        let z = self.chol.solve(&rhs);
        let mut full = vec![0.0; 2 * self.nodes.len()];
        for (i, d) in self.free.iter().enumerate() {
            full[*d] = z[i];
        }
        Ok((0..self.nodes.len()).map(|j| -self.ei * full[2 * j]).collect())
    }

    /// Bending-strain shapes (curvatures) at `xs` of the first `n` modes, each normalised to
    /// unit Euclidean norm over `xs`, lowest frequency first.
    pub fn mode_strain_shapes(&self, xs: &[f64], n: usize) -> Result<Vec<Vec<f64>>, IdentifyError> {
        if n == 0 {
            return Ok(Vec::new());
        }
        let ndof = 2 * self.nodes.len();
        let mut m = DMatrix::<f64>::zeros(ndof, ndof);
        for e in 0..self.nodes.len() - 1 {
            let me = element_m(self.nodes[e + 1] - self.nodes[e]);
            for (a, row) in me.iter().enumerate() {
                for (b, v) in row.iter().enumerate() {
                    m[(2 * e + a, 2 * e + b)] += v;
                }
            }
        }
        let f = &self.free;
        let m_free = DMatrix::from_fn(f.len(), f.len(), |i, j| m[(f[i], f[j])]);
        let l = m_free
            .cholesky()
            .ok_or_else(|| IdentifyError::Numerics("beam mass factorisation".into()))?
            .l();
        let linv = l
            .clone()
            .try_inverse()
            .ok_or_else(|| IdentifyError::Numerics("beam mass inverse".into()))?;
        let a = &linv * &self.k_free * linv.transpose();
        let a = (&a + a.transpose()) * 0.5;
        let eig = a.symmetric_eigen();
        let mut order: Vec<usize> = (0..eig.eigenvalues.len()).collect();
        order.sort_by(|i, j| eig.eigenvalues[*i].total_cmp(&eig.eigenvalues[*j]));
        let mut out = Vec::new();
        for &k in order.iter().take(n) {
            let y = eig.eigenvectors.column(k).into_owned();
            let phi_free = linv.transpose() * y;
            let mut phi = vec![0.0; ndof];
            for (i, d) in f.iter().enumerate() {
                phi[*d] = phi_free[i];
            }
            let shape: Vec<f64> = xs
                .iter()
                .map(|x| self.curvature_row(*x).iter().map(|(d, c)| c * phi[*d]).sum())
                .collect();
            let norm = shape.iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(norm.is_finite() && norm > 0.0) {
                return Err(IdentifyError::Numerics(format!(
                    "mode {} has no strain at the gauges",
                    out.len() + 1
                )));
            }
            out.push(shape.iter().map(|v| v / norm).collect());
        }
        Ok(out)
    }
}

fn nearest(nodes: &[f64], x: f64) -> usize {
    let mut best = 0;
    for (i, n) in nodes.iter().enumerate() {
        if (n - x).abs() < (nodes[best] - x).abs() {
            best = i;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bridge(spans: Vec<f64>, supports: Vec<Support>) -> Bridge {
        Bridge {
            spans_m: spans,
            supports,
            width_m: 8.0,
            girder_y_m: vec![1.0],
            section: None,
            diaphragm_x_m: None,
        }
    }

    #[test]
    fn simply_supported_influence_line_is_closed_form() {
        let b = bridge(vec![20.0], vec![Support::Pinned, Support::Pinned]);
        let m = BeamModel::new(&b, &[8.0]).expect("beam");
        let il = m.moment_influence(8.0).expect("il");
        for (x, v) in m.nodes().iter().zip(&il) {
            let exact = if *x <= 8.0 { x * 12.0 / 20.0 } else { 8.0 * (20.0 - x) / 20.0 };
            assert!((v - exact).abs() < 1e-6, "x={x}: {v} vs {exact}");
        }
    }

    #[test]
    fn two_span_influence_line_matches_three_moment_solution() {
        // Two equal spans L, pinned: load P at a in span 1 gives the middle-support moment
        // M_B = −P a (L² − a²) / (4 L²); the moment at x in span 1 is then the simple-span
        // moment plus M_B·x/L.
        let l = 15.0;
        let b = bridge(vec![l, l], vec![Support::Pinned; 3]);
        let xg = 6.0;
        let m = BeamModel::new(&b, &[xg]).expect("beam");
        let il = m.moment_influence(xg).expect("il");
        for (a, v) in m.nodes().iter().zip(&il) {
            if *a > l {
                continue;
            }
            let simple = if *a <= xg { a * (l - xg) / l } else { xg * (l - a) / l };
            let mb = -a * (l * l - a * a) / (4.0 * l * l);
            let exact = simple + mb * xg / l;
            assert!((v - exact).abs() < 1e-6, "a={a}: {v} vs {exact}");
        }
    }

    #[test]
    fn first_mode_of_a_simple_span_is_a_half_sine() {
        let b = bridge(vec![20.0], vec![Support::Pinned, Support::Pinned]);
        let xs = [8.0, 10.0, 12.0, 14.0];
        let m = BeamModel::new(&b, &xs).expect("beam");
        let shapes = m.mode_strain_shapes(&xs, 1).expect("modes");
        let exact: Vec<f64> = xs.iter().map(|x| (std::f64::consts::PI * x / 20.0).sin()).collect();
        let n = exact.iter().map(|v| v * v).sum::<f64>().sqrt();
        let sign = shapes[0][0].signum();
        for (s, e) in shapes[0].iter().zip(&exact) {
            assert!((s * sign - e / n).abs() < 1e-4, "{s} vs {}", e / n);
        }
    }
}
