//! Theoretical influence lines from the bridge description (1-D beam theory).
//!
//! The whole deck is one Euler–Bernoulli beam over the site's spans and supports: pinned
//! (v = 0), fixed (v = 0, θ = 0) or elastic (vertical and rotational springs). A small finite
//! element model of our own solves it: nodes at every support and at the section, two-node
//! Hermite beam elements with k_e = EI/l³·[[12, 6l, −12, 6l], [6l, 4l², −6l, 2l²], [−12, −6l,
//! 12, −6l], [6l, 2l², −6l, 4l²]] (DOFs v upward, θ counter-clockwise), and a unit downward
//! load at x enters as its consistent nodal load −N(ξ) (Hermite shape functions). With point
//! loads and no distributed load this is exact beam theory: nodal displacements and the end
//! forces q = k_e·u_e − f_e are the analytic ones, so the sagging moment at the section node
//! is q₄ of the element to its left (−q₂ of the one to its right at x = 0). The stiffness is
//! factored once (Cholesky) and re-used for every load position.
//!
//! Units and assumptions of [`theoretical_influence_line`]: the moment is the total moment of
//! the cross-section; the girders are identical (E, I, y_b of [`Section`]), so the sum of the
//! bottom-fibre strains of all girders at one section is Σ_i ε_i = M_total·y_b/(E·I),
//! whatever the lateral distribution. The ordinate is that sum (times the lanes' common
//! weighing weight) in µε per kN. The beam's bending stiffness is n_girders·E·I and the
//! springs of elastic supports are per girder, so they are multiplied by n_girders too (the
//! ratio, which is all that matters, is that of one girder). For rigid supports the moment
//! does not depend on EI at all. This is a fallback and a check: the simulator's grillage
//! gives per-channel lines, which 1-D theory cannot.

use bwim_site::{Bridge, InfluenceLine, Section, Site, Support};
use nalgebra::{DMatrix, DVector};

use crate::WeighError;

/// A factored beam model of a bridge for the moment at one section.
#[derive(Debug, Clone)]
pub struct BeamModel {
    nodes: Vec<f64>,
    ei: f64,
    /// Global DOF → index in the reduced (free) system.
    free: Vec<Option<usize>>,
    chol: nalgebra::Cholesky<f64, nalgebra::Dyn>,
    section_node: usize,
}

fn element_stiffness(ei: f64, l: f64) -> [[f64; 4]; 4] {
    let c = ei / (l * l * l);
    [
        [12.0 * c, 6.0 * l * c, -12.0 * c, 6.0 * l * c],
        [6.0 * l * c, 4.0 * l * l * c, -6.0 * l * c, 2.0 * l * l * c],
        [-12.0 * c, -6.0 * l * c, 12.0 * c, -6.0 * l * c],
        [6.0 * l * c, 2.0 * l * l * c, -6.0 * l * c, 4.0 * l * l * c],
    ]
}

fn shape(r: f64, l: f64) -> [f64; 4] {
    let (r2, r3) = (r * r, r * r * r);
    [1.0 - 3.0 * r2 + 2.0 * r3, l * (r - 2.0 * r2 + r3), 3.0 * r2 - 2.0 * r3, l * (r3 - r2)]
}

impl BeamModel {
    /// Builds and factors the beam of `bridge` for the moment at `section_x_m`.
    pub fn new(bridge: &Bridge, section_x_m: f64) -> Result<Self, WeighError> {
        let length = bridge.length_m();
        if bridge.spans_m.is_empty()
            || bridge.supports.len() != bridge.spans_m.len() + 1
            || !(length.is_finite() && length > 0.0)
        {
            return Err(WeighError::Theory("the bridge needs spans and one more support".into()));
        }
        if !(section_x_m.is_finite() && (0.0..=length).contains(&section_x_m)) {
            return Err(WeighError::input(
                "section x",
                format!("must lie on the bridge (0..={length} m), got {section_x_m}"),
            ));
        }
        let girders = bridge.girders().max(1) as f64;
        let elastic = bridge.supports.iter().any(|s| matches!(s, Support::Elastic { .. }));
        let ei = match (&bridge.section, elastic) {
            (Some(s), _) => girders * s.elastic_modulus_pa * s.inertia_m4,
            (None, false) => 1.0, // rigid supports: the moment does not depend on EI
            (None, true) => {
                return Err(WeighError::Theory(
                    "elastic supports need the girder section (E, I)".into(),
                ));
            }
        };
        let supports_x = bridge.support_x_m();
        let tol = 1e-9 * length;
        let mut nodes = supports_x.clone();
        if nodes.iter().all(|x| (x - section_x_m).abs() > tol) {
            nodes.push(section_x_m);
        }
        nodes.sort_by(f64::total_cmp);
        let section_node = nodes
            .iter()
            .position(|x| (x - section_x_m).abs() <= tol)
            .ok_or_else(|| WeighError::Theory("section node lost".into()))?;
        let ndof = 2 * nodes.len();
        let mut k = DMatrix::<f64>::zeros(ndof, ndof);
        for e in 0..nodes.len() - 1 {
            let ke = element_stiffness(ei, nodes[e + 1] - nodes[e]);
            for i in 0..4 {
                for j in 0..4 {
                    k[(2 * e + i, 2 * e + j)] += ke[i][j];
                }
            }
        }
        let mut fixed = vec![false; ndof];
        for (sx, s) in supports_x.iter().zip(&bridge.supports) {
            let n = nodes
                .iter()
                .position(|x| (x - sx).abs() <= tol)
                .ok_or_else(|| WeighError::Theory("support node lost".into()))?;
            match s {
                Support::Pinned => fixed[2 * n] = true,
                Support::Fixed => {
                    fixed[2 * n] = true;
                    fixed[2 * n + 1] = true;
                }
                Support::Elastic { vertical_n_per_m, rotational_nm_per_rad } => {
                    k[(2 * n, 2 * n)] += girders * vertical_n_per_m;
                    k[(2 * n + 1, 2 * n + 1)] += girders * rotational_nm_per_rad;
                }
            }
        }
        let mut free = vec![None; ndof];
        let mut nfree = 0;
        for (d, f) in fixed.iter().enumerate() {
            if !f {
                free[d] = Some(nfree);
                nfree += 1;
            }
        }
        let mut kr = DMatrix::<f64>::zeros(nfree, nfree);
        for i in 0..ndof {
            for j in 0..ndof {
                if let (Some(a), Some(b)) = (free[i], free[j]) {
                    kr[(a, b)] = k[(i, j)];
                }
            }
        }
        // Scale-aware positive-definiteness check: a mechanism gives a (near-)zero pivot.
        let chol = nalgebra::Cholesky::new(kr.clone())
            .filter(|c| {
                let l = c.l_dirty();
                let dmax = (0..nfree).map(|i| kr[(i, i)]).fold(0.0, f64::max);
                (0..nfree).all(|i| l[(i, i)] * l[(i, i)] > 1e-12 * dmax)
            })
            .ok_or_else(|| {
                WeighError::Theory(
                    "the beam is a mechanism: its supports cannot carry every load".into(),
                )
            })?;
        Ok(BeamModel { nodes, ei, free, chol, section_node })
    }

    /// Sagging moment (N·m) at the section due to a 1 N downward load at `x` (m); zero off
    /// the bridge.
    pub fn moment(&self, x: f64) -> f64 {
        let n = self.nodes.len();
        let (first, last) = (self.nodes[0], self.nodes[n - 1]);
        if !(first..=last).contains(&x) {
            return 0.0;
        }
        let e = self.nodes.partition_point(|&nx| nx < x).clamp(1, n - 1) - 1;
        let l = self.nodes[e + 1] - self.nodes[e];
        let fe = shape((x - self.nodes[e]) / l, l).map(|v| -v);
        let mut f = DVector::<f64>::zeros(self.chol.l_dirty().nrows());
        for (i, v) in fe.iter().enumerate() {
            if let Some(a) = self.free[2 * e + i] {
                f[a] += v;
            }
        }
        let u = self.chol.solve(&f);
        let ue = |el: usize| -> [f64; 4] {
            let mut out = [0.0; 4];
            for (i, o) in out.iter_mut().enumerate() {
                if let Some(a) = self.free[2 * el + i] {
                    *o = u[a];
                }
            }
            out
        };
        let end_forces = |el: usize| -> [f64; 4] {
            let ke = element_stiffness(self.ei, self.nodes[el + 1] - self.nodes[el]);
            let u = ue(el);
            let mut q = [0.0; 4];
            for i in 0..4 {
                q[i] = (0..4).map(|j| ke[i][j] * u[j]).sum::<f64>();
                if el == e {
                    q[i] -= fe[i];
                }
            }
            q
        };
        if self.section_node > 0 { end_forces(self.section_node - 1)[3] } else { -end_forces(0)[1] }
    }
}

/// Sagging moment (N·m per N) at `section_x_m` for a unit load at each of `load_x_m`.
pub fn moment_influence(
    bridge: &Bridge,
    section_x_m: f64,
    load_x_m: &[f64],
) -> Result<Vec<f64>, WeighError> {
    let model = BeamModel::new(bridge, section_x_m)?;
    Ok(load_x_m.iter().map(|&x| model.moment(x)).collect())
}

/// The theoretical influence line of a lane's weighing sum (µε per kN; see the module doc for
/// the assumptions), tabulated every `weigh.theoretical_dx_m` with a node at the section.
pub fn theoretical_influence_line(site: &Site, lane: u32) -> Result<InfluenceLine, WeighError> {
    let l = site.lane(lane).ok_or_else(|| WeighError::input("lane", format!("no lane {lane}")))?;
    let Some(Section { elastic_modulus_pa, inertia_m4, y_bottom_m }) = site.bridge.section else {
        return Err(WeighError::Theory("the bridge has no section (E, I, y_b)".into()));
    };
    let length = site.bridge.length_m();
    let mut xs = Vec::new();
    let mut girders = Vec::new();
    for name in &l.weigh_channels {
        let c = site
            .channel_index(name)
            .map(|i| &site.channels[i])
            .ok_or_else(|| WeighError::input("weigh_channels", format!("no channel {name:?}")))?;
        xs.push(c.x_m);
        girders.push(c.girder);
    }
    let section = xs[0];
    if xs.iter().any(|x| (x - section).abs() > 1e-9 * length) {
        return Err(WeighError::Theory(format!(
            "lane {lane}'s weighing channels are not at one section (x = {xs:?})"
        )));
    }
    girders.sort_unstable();
    if girders != (1..=site.bridge.girders()).collect::<Vec<_>>() {
        return Err(WeighError::Theory(format!(
            "lane {lane}'s weighing channels must cover every girder once, got girders {girders:?}"
        )));
    }
    let weights = l.weigh_weights();
    let w = weights[0];
    if weights.iter().any(|v| (v - w).abs() > 1e-12 * w.abs()) {
        return Err(WeighError::Theory(format!(
            "lane {lane}'s weighing weights differ ({weights:?}): identical girders assumed"
        )));
    }
    let dx = site.weigh.theoretical_dx_m;
    if !(dx.is_finite() && dx > 0.0) {
        return Err(WeighError::input("weigh.theoretical_dx_m", "must be positive"));
    }
    let model = BeamModel::new(&site.bridge, section)?;
    // Nodes k·dx from the section, covering [0, L]; ordinates beyond the ends continue the
    // chord from the end to the first inner node, so interpolation inside is unaffected.
    let before = (section / dx - 1e-9).ceil().max(0.0) as usize;
    let after = ((length - section) / dx - 1e-9).ceil().max(0.0) as usize;
    let x0 = section - before as f64 * dx;
    let count = before + after + 1;
    let scale = 1e9 * y_bottom_m / (elastic_modulus_pa * inertia_m4) * w;
    let mut ords: Vec<f64> = (0..count)
        .map(|k| {
            let x = x0 + k as f64 * dx;
            if (0.0..=length).contains(&x) { model.moment(x) } else { 0.0 }
        })
        .collect();
    if count >= 2 && x0 < 0.0 {
        let (m0, x1) = (model.moment(0.0), x0 + dx);
        ords[0] = m0 + (m0 - ords[1]) * (-x0) / x1;
    }
    let x_last = x0 + (count - 1) as f64 * dx;
    if count >= 2 && x_last > length {
        let (ml, xp) = (model.moment(length), x_last - dx);
        ords[count - 1] = ml + (ml - ords[count - 2]) * (x_last - length) / (length - xp);
    }
    if count < 2 {
        return Err(WeighError::Theory("the bridge is shorter than one ordinate spacing".into()));
    }
    Ok(InfluenceLine {
        lane,
        channel: None,
        x0_m: x0,
        dx_m: dx,
        microstrain_per_kn: ords.iter().map(|m| m * scale).collect(),
        source: "theoretical".into(),
        lateral_y_m: None,
    })
}
