//! The bridge as the simulator models it ([`BridgeModel`]) and the paper's default bridge.
//!
//! # Model
//! A plane grillage (Hambly, *Bridge Deck Behaviour*, ch. 3): `N` longitudinal girders at
//! lateral positions `girder_y_m`, each a chain of Euler–Bernoulli beam elements with bending
//! (`E·I`) and St-Venant torsion (`G·J`), joined at every mesh station by transverse members
//! that stand for the deck slab strip tributary to that station (bending `E·I_t`, torsion
//! `G·J_t` per metre of bridge length), plus optional diaphragms at given `x`. Supports sit
//! under every girder at `x = 0` and at the end of every span ([`bwim_site::Support`]):
//! `Pinned` fixes `w`, `Fixed` fixes `w` and the bending rotation, `Elastic` adds a vertical
//! and a rotational spring per girder. The girders carry all the mass (girder, deck share,
//! surfacing, barriers: `mass_kg_per_m`; torsional inertia `polar_mass_kgm2_per_m`); the
//! transverse members are massless. `N = 1` is the 1-D beam (torsion and lateral position
//! ignored).
//!
//! # The paper's bridge ([`BridgeModel::paper_default`])
//! He et al. (2017) give only: 20 m simply supported, 8.5 m wide, two lanes, four identical
//! T-girders. The section is chosen here (a typical precast 20 m T-beam bridge, cf. the Chinese
//! standard drawings for 20 m T-beams and the JTG 3362-2018 material values):
//! - girders at 2.125 m spacing (y = 1.0625, 3.1875, 5.3125, 7.4375 m), flange = deck slab
//!   2.125 m × 0.25 m, web 0.20 m, overall depth 1.50 m, bottom bulb 0.60 m × 0.30 m;
//! - concrete C50: `E = 3.45e10 Pa`, Poisson 0.2 (`G = E/2.4`), density 2600 kg/m³ (reinforced);
//! - superimposed mass per girder: 0.18 m of surfacing (0.10 m asphalt + 0.08 m concrete
//!   levelling layer, 2450 kg/m³) over 2.125 m = 937 kg/m, and 500 kg/m of barriers (two
//!   1000 kg/m concrete barriers shared by four girders);
//! - five diaphragms (x = 0, 5, 10, 15, 20 m), 0.16 m × 1.20 m, C50.
//!
//! From the geometry ([`TGirderGeometry::section`]): A = 0.901 m², I = 0.2328 m⁴,
//! y_b = 1.004 m, m = 3780 kg/m, so the first bending frequency (π/2L²)·√(EI/m) = 5.72 Hz (4–6
//! Hz: the usual range for 20 m concrete girder bridges), and the 40 t 5-axle truck in lane 1
//! gives 55 µε (static peak) on girder 2 at midspan (30–60 µε asked; test
//! `forty_tonne_truck_in_lane_1_gives_30_to_60_microstrain_on_girder_2`). The two constraints
//! pull against each other (ε ∝ y_b/(m f₁²) at a given moment), which is why the girder is at
//! the deep end of the usual range and the deck carries a realistic, heavy surfacing. The deck
//! strips act transversely with I_t = t³/12 and J_t = t³/6 per metre (t = 0.25 m; half the
//! slab's torsion goes to each direction, Hambly §3.5). Rayleigh damping 2 % on modes 1 and 2.

use bwim_site::Support;
use serde::{Deserialize, Serialize};

use crate::SimError;

/// Section and mass of one girder (all girders are identical).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GirderSection {
    /// Young's modulus (Pa).
    pub elastic_modulus_pa: f64,
    /// Shear modulus (Pa).
    pub shear_modulus_pa: f64,
    /// Second moment of area about the horizontal axis, composite with its deck share (m⁴).
    pub inertia_m4: f64,
    /// St-Venant torsion constant (m⁴).
    pub torsion_constant_m4: f64,
    /// Neutral axis to bottom fibre (m): strain = M·y_b/(E·I).
    pub y_bottom_m: f64,
    /// Mass per length incl. deck share, surfacing and barriers (kg/m).
    pub mass_kg_per_m: f64,
    /// Mass moment of inertia about the girder axis per length (kg·m²/m).
    pub polar_mass_kgm2_per_m: f64,
}

/// Transverse deck strips, one at every mesh station, width = the station's tributary length.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeckStrips {
    /// Young's modulus (Pa).
    pub elastic_modulus_pa: f64,
    /// Shear modulus (Pa).
    pub shear_modulus_pa: f64,
    /// Bending second moment per metre of bridge length (m⁴/m), t³/12 for a slab.
    pub inertia_m4_per_m: f64,
    /// Torsion constant per metre of bridge length (m⁴/m), t³/6 for a slab in a grillage.
    pub torsion_m4_per_m: f64,
}

/// A transverse diaphragm at one station (joins every pair of neighbouring girders).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Diaphragm {
    /// Longitudinal position (m).
    pub x_m: f64,
    /// Young's modulus (Pa).
    pub elastic_modulus_pa: f64,
    /// Shear modulus (Pa).
    pub shear_modulus_pa: f64,
    /// Bending second moment (m⁴).
    pub inertia_m4: f64,
    /// Torsion constant (m⁴).
    pub torsion_constant_m4: f64,
}

impl Diaphragm {
    /// A rectangular diaphragm `thickness × depth` (m) at `x_m`: `I = t d³/12`,
    /// `J = (1 − 0.63 t/d) d t³/3`.
    pub fn rectangular(x_m: f64, thickness_m: f64, depth_m: f64, e: f64, nu: f64) -> Self {
        let (t, d) = (thickness_m.min(depth_m), thickness_m.max(depth_m));
        Diaphragm {
            x_m,
            elastic_modulus_pa: e,
            shear_modulus_pa: e / (2.0 * (1.0 + nu)),
            inertia_m4: thickness_m * depth_m.powi(3) / 12.0,
            torsion_constant_m4: (1.0 - 0.63 * t / d).max(0.0) * d * t.powi(3) / 3.0,
        }
    }

    /// The paper bridge's diaphragm (0.16 m × 1.20 m, C50 concrete) at `x_m`.
    pub fn paper(x_m: f64) -> Self {
        Self::rectangular(x_m, 0.16, 1.20, DEFAULT_CONCRETE_E_PA, DEFAULT_CONCRETE_POISSON)
    }

    /// Stations (m) at every support and quarter point of spans `spans_m` (the paper's
    /// 20 m bridge: 0, 5, 10, 15, 20).
    pub fn quarter_point_stations(spans_m: &[f64]) -> Vec<f64> {
        let mut xs = vec![0.0];
        let mut x0 = 0.0;
        for s in spans_m {
            xs.extend([0.25, 0.5, 0.75, 1.0].iter().map(|q| x0 + q * s));
            x0 += s;
        }
        xs
    }
}

/// Rayleigh damping `C = α M + β K` with the ratio `ratio` at modes `mode_a` and `mode_b`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RayleighDamping {
    /// Damping ratio at both modes (0.02 = 2 %).
    pub ratio: f64,
    /// First mode (1-based).
    pub mode_a: usize,
    /// Second mode (1-based, different from `mode_a`).
    pub mode_b: usize,
}

impl Default for RayleighDamping {
    fn default() -> Self {
        RayleighDamping { ratio: 0.02, mode_a: 1, mode_b: 2 }
    }
}

impl RayleighDamping {
    /// `(α, β)` for the circular frequencies `wa`, `wb` (rad/s).
    pub fn coefficients(&self, wa: f64, wb: f64) -> (f64, f64) {
        if (wa - wb).abs() <= 1e-12 * wa.abs().max(1.0) {
            // One frequency: split equally between mass and stiffness parts.
            return (self.ratio * wa, self.ratio / wa);
        }
        let alpha = 2.0 * self.ratio * wa * wb / (wa + wb);
        let beta = 2.0 * self.ratio / (wa + wb);
        (alpha, beta)
    }
}

/// Geometry of a T-girder with a bottom bulb, for deriving a [`GirderSection`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TGirderGeometry {
    /// Flange (deck share) width (m) = girder spacing.
    pub flange_width_m: f64,
    /// Flange (deck) thickness (m).
    pub flange_thickness_m: f64,
    /// Web thickness (m).
    pub web_thickness_m: f64,
    /// Overall depth (m).
    pub depth_m: f64,
    /// Bottom bulb width (m); equal to the web for a plain T.
    pub bulb_width_m: f64,
    /// Bottom bulb depth (m); 0 for a plain T.
    pub bulb_depth_m: f64,
}

impl TGirderGeometry {
    /// Area (m²), second moment (m⁴), neutral axis to bottom (m), torsion constant (m⁴) and
    /// the polar second moment of area about the centroid (m⁴) of the three rectangles. The
    /// flange's torsion is halved (the other half acts transversely in a grillage).
    pub fn properties(&self) -> (f64, f64, f64, f64, f64) {
        let g = self;
        let web_h = g.depth_m - g.flange_thickness_m - g.bulb_depth_m;
        // (width, height, centroid depth from the top)
        let rects = [
            (g.flange_width_m, g.flange_thickness_m, g.flange_thickness_m / 2.0),
            (g.web_thickness_m, web_h, g.flange_thickness_m + web_h / 2.0),
            (g.bulb_width_m, g.bulb_depth_m, g.depth_m - g.bulb_depth_m / 2.0),
        ];
        let area: f64 = rects.iter().map(|(b, h, _)| b * h).sum();
        let y_top = rects.iter().map(|(b, h, c)| b * h * c).sum::<f64>() / area;
        let inertia: f64 =
            rects.iter().map(|(b, h, c)| b * h.powi(3) / 12.0 + b * h * (c - y_top).powi(2)).sum();
        let lateral: f64 = rects.iter().map(|(b, h, _)| h * b.powi(3) / 12.0).sum();
        // St-Venant constant of a thin-ish rectangle: (1/3)(1 − 0.63 t/b) b t³, t ≤ b.
        let rect_j = |b: f64, h: f64| {
            let (long, thin) = if b >= h { (b, h) } else { (h, b) };
            if thin <= 0.0 {
                return 0.0;
            }
            (1.0 - 0.63 * thin / long).max(0.0) * long * thin.powi(3) / 3.0
        };
        let torsion = 0.5 * g.flange_width_m * g.flange_thickness_m.powi(3) / 3.0
            + rect_j(g.web_thickness_m, web_h)
            + rect_j(g.bulb_width_m, g.bulb_depth_m);
        (area, inertia, g.depth_m - y_top, torsion, inertia + lateral)
    }

    /// The girder section for a material (`E`, Poisson's ratio, density) and a superimposed
    /// mass per length (surfacing, barriers; kg/m) spread over the flange width.
    pub fn section(
        &self,
        elastic_modulus_pa: f64,
        poisson: f64,
        density_kg_m3: f64,
        superimposed_kg_per_m: f64,
    ) -> GirderSection {
        let (area, inertia, y_b, torsion, polar) = self.properties();
        GirderSection {
            elastic_modulus_pa,
            shear_modulus_pa: elastic_modulus_pa / (2.0 * (1.0 + poisson)),
            inertia_m4: inertia,
            torsion_constant_m4: torsion,
            y_bottom_m: y_b,
            mass_kg_per_m: density_kg_m3 * area + superimposed_kg_per_m,
            polar_mass_kgm2_per_m: density_kg_m3 * polar
                + superimposed_kg_per_m * self.flange_width_m.powi(2) / 12.0,
        }
    }
}

/// The bridge: geometry, supports, girders, transverse members, mesh and damping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BridgeModel {
    /// Span lengths (m), in order along x.
    pub spans_m: Vec<f64>,
    /// Supports at x = 0 and at the end of every span (one more than spans).
    pub supports: Vec<Support>,
    /// Deck width (m).
    pub width_m: f64,
    /// Lateral positions of the girders (m from the left kerb), increasing.
    pub girder_y_m: Vec<f64>,
    /// Girder section (identical girders).
    pub girder: GirderSection,
    /// Transverse deck strips at every station (ignored for one girder).
    pub deck: Option<DeckStrips>,
    /// Diaphragms (ignored for one girder).
    pub diaphragms: Vec<Diaphragm>,
    /// Longest beam element (m); stations are also put at supports, diaphragms and gauges.
    pub max_element_m: f64,
    /// Rayleigh damping.
    pub damping: RayleighDamping,
}

/// Concrete of the default bridge: Young's modulus of C50 (Pa), JTG 3362-2018.
pub const DEFAULT_CONCRETE_E_PA: f64 = 3.45e10;
/// Poisson's ratio of concrete.
pub const DEFAULT_CONCRETE_POISSON: f64 = 0.2;
/// Density of reinforced concrete (kg/m³).
pub const DEFAULT_CONCRETE_DENSITY: f64 = 2600.0;

impl BridgeModel {
    /// The T-girder of the default bridge.
    pub fn paper_girder_geometry() -> TGirderGeometry {
        TGirderGeometry {
            flange_width_m: 2.125,
            flange_thickness_m: 0.25,
            web_thickness_m: 0.20,
            depth_m: 1.50,
            bulb_width_m: 0.60,
            bulb_depth_m: 0.30,
        }
    }

    /// The default girder section (see the module doc).
    pub fn paper_girder_section() -> GirderSection {
        let geo = Self::paper_girder_geometry();
        let surfacing = 0.18 * geo.flange_width_m * 2450.0;
        let barriers = 2.0 * 1000.0 / 4.0;
        geo.section(
            DEFAULT_CONCRETE_E_PA,
            DEFAULT_CONCRETE_POISSON,
            DEFAULT_CONCRETE_DENSITY,
            surfacing + barriers,
        )
    }

    /// Deck strips of a slab of thickness `t` (m) in concrete with modulus `e` and Poisson `nu`.
    pub fn slab_strips(t: f64, e: f64, nu: f64) -> DeckStrips {
        DeckStrips {
            elastic_modulus_pa: e,
            shear_modulus_pa: e / (2.0 * (1.0 + nu)),
            inertia_m4_per_m: t.powi(3) / 12.0,
            torsion_m4_per_m: t.powi(3) / 6.0,
        }
    }

    /// The paper's bridge: 20 m simply supported, 8.5 m wide, four T-girders at 2.125 m.
    pub fn paper_default() -> Self {
        let geo = Self::paper_girder_geometry();
        BridgeModel {
            spans_m: vec![20.0],
            supports: vec![Support::Pinned, Support::Pinned],
            width_m: 8.5,
            girder_y_m: vec![1.0625, 3.1875, 5.3125, 7.4375],
            girder: Self::paper_girder_section(),
            deck: Some(Self::slab_strips(
                geo.flange_thickness_m,
                DEFAULT_CONCRETE_E_PA,
                DEFAULT_CONCRETE_POISSON,
            )),
            diaphragms: Diaphragm::quarter_point_stations(&[20.0])
                .into_iter()
                .map(Diaphragm::paper)
                .collect(),
            max_element_m: 0.5,
            damping: RayleighDamping::default(),
        }
    }

    /// A single girder (the 1-D beam) on the given spans and supports; lateral positions of
    /// loads are ignored. Width 1 m, girder at y = 0.5 m.
    pub fn single_beam(spans_m: Vec<f64>, supports: Vec<Support>, girder: GirderSection) -> Self {
        BridgeModel {
            spans_m,
            supports,
            width_m: 1.0,
            girder_y_m: vec![0.5],
            girder,
            deck: None,
            diaphragms: Vec::new(),
            max_element_m: 0.5,
            damping: RayleighDamping::default(),
        }
    }

    /// Total length (m).
    pub fn length_m(&self) -> f64 {
        self.spans_m.iter().sum()
    }

    /// x of every support (m).
    pub fn support_x_m(&self) -> Vec<f64> {
        let mut x = vec![0.0];
        let mut acc = 0.0;
        for s in &self.spans_m {
            acc += s;
            x.push(acc);
        }
        x
    }

    /// Checks every value; the error names the offending field.
    pub fn validate(&self) -> Result<(), SimError> {
        if self.spans_m.is_empty() {
            return Err(SimError::bridge("spans_m", "needs at least one span"));
        }
        for (i, s) in self.spans_m.iter().enumerate() {
            if !(s.is_finite() && *s > 0.0) {
                return Err(SimError::bridge(
                    format!("spans_m[{i}]"),
                    format!("must be > 0, got {s}"),
                ));
            }
        }
        if self.supports.len() != self.spans_m.len() + 1 {
            return Err(SimError::bridge(
                "supports",
                format!(
                    "{} spans need {} supports, got {}",
                    self.spans_m.len(),
                    self.spans_m.len() + 1,
                    self.supports.len()
                ),
            ));
        }
        for (i, s) in self.supports.iter().enumerate() {
            if let Support::Elastic { vertical_n_per_m, rotational_nm_per_rad } = s
                && !(vertical_n_per_m.is_finite()
                    && *vertical_n_per_m >= 0.0
                    && rotational_nm_per_rad.is_finite()
                    && *rotational_nm_per_rad >= 0.0)
            {
                return Err(SimError::bridge(
                    format!("supports[{i}]"),
                    "elastic stiffnesses must be finite and ≥ 0",
                ));
            }
        }
        if !(self.width_m.is_finite() && self.width_m > 0.0) {
            return Err(SimError::bridge("width_m", format!("must be > 0, got {}", self.width_m)));
        }
        if self.girder_y_m.is_empty() {
            return Err(SimError::bridge("girder_y_m", "needs at least one girder"));
        }
        for (i, y) in self.girder_y_m.iter().enumerate() {
            if !y.is_finite() || (i > 0 && *y <= self.girder_y_m[i - 1]) {
                return Err(SimError::bridge(
                    format!("girder_y_m[{i}]"),
                    "positions must be finite and increase",
                ));
            }
        }
        let g = &self.girder;
        for (name, v, strict) in [
            ("elastic_modulus_pa", g.elastic_modulus_pa, true),
            ("inertia_m4", g.inertia_m4, true),
            ("y_bottom_m", g.y_bottom_m, true),
            ("mass_kg_per_m", g.mass_kg_per_m, true),
            ("shear_modulus_pa", g.shear_modulus_pa, false),
            ("torsion_constant_m4", g.torsion_constant_m4, false),
            ("polar_mass_kgm2_per_m", g.polar_mass_kgm2_per_m, false),
        ] {
            if !v.is_finite() || v < 0.0 || (strict && v == 0.0) {
                return Err(SimError::bridge(
                    format!("girder.{name}"),
                    format!("must be {}, got {v}", if strict { "> 0" } else { "≥ 0" }),
                ));
            }
        }
        if self.girder_y_m.len() > 1 && g.polar_mass_kgm2_per_m <= 0.0 {
            return Err(SimError::bridge(
                "girder.polar_mass_kgm2_per_m",
                "must be > 0 for a grillage (torsional inertia)",
            ));
        }
        if let Some(d) = &self.deck {
            for (name, v) in [
                ("elastic_modulus_pa", d.elastic_modulus_pa),
                ("shear_modulus_pa", d.shear_modulus_pa),
                ("inertia_m4_per_m", d.inertia_m4_per_m),
                ("torsion_m4_per_m", d.torsion_m4_per_m),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(SimError::bridge(
                        format!("deck.{name}"),
                        format!("must be ≥ 0, got {v}"),
                    ));
                }
            }
        }
        let len = self.length_m();
        for (i, d) in self.diaphragms.iter().enumerate() {
            if !(d.x_m.is_finite() && d.x_m >= 0.0 && d.x_m <= len) {
                return Err(SimError::bridge(
                    format!("diaphragms[{i}].x_m"),
                    format!("must lie on the bridge (0..={len}), got {}", d.x_m),
                ));
            }
            for (name, v) in [
                ("elastic_modulus_pa", d.elastic_modulus_pa),
                ("shear_modulus_pa", d.shear_modulus_pa),
                ("inertia_m4", d.inertia_m4),
                ("torsion_constant_m4", d.torsion_constant_m4),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(SimError::bridge(
                        format!("diaphragms[{i}].{name}"),
                        format!("must be ≥ 0, got {v}"),
                    ));
                }
            }
        }
        if !(self.max_element_m.is_finite() && self.max_element_m > 0.0) {
            return Err(SimError::bridge(
                "max_element_m",
                format!("must be > 0, got {}", self.max_element_m),
            ));
        }
        let d = &self.damping;
        if !(d.ratio.is_finite() && (0.0..1.0).contains(&d.ratio)) {
            return Err(SimError::bridge(
                "damping.ratio",
                format!("must be in [0, 1), got {}", d.ratio),
            ));
        }
        if d.mode_a == 0 || d.mode_b == 0 {
            return Err(SimError::bridge("damping.mode_a/mode_b", "modes are 1-based"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_section_of_a_plain_rectangle_is_bh3_over_12() {
        // Flange only (web and bulb of zero size): a rectangle 2 × 0.5.
        let g = TGirderGeometry {
            flange_width_m: 2.0,
            flange_thickness_m: 0.5,
            web_thickness_m: 0.0,
            depth_m: 0.5,
            bulb_width_m: 0.0,
            bulb_depth_m: 0.0,
        };
        let (a, i, yb, _, _) = g.properties();
        assert!((a - 1.0).abs() < 1e-12);
        assert!((i - 2.0 * 0.125 / 12.0).abs() < 1e-12);
        assert!((yb - 0.25).abs() < 1e-12);
    }

    #[test]
    fn paper_section_values_are_as_documented() {
        let (a, i, yb, _, _) = BridgeModel::paper_girder_geometry().properties();
        let s = BridgeModel::paper_girder_section();
        assert!((a - 0.901).abs() < 5e-4, "A = {a}");
        assert!((i - 0.2328).abs() < 5e-5, "I = {i}");
        assert!((yb - 1.004).abs() < 5e-4, "y_b = {yb}");
        assert!((s.mass_kg_per_m - 3780.0).abs() < 1.0, "m = {}", s.mass_kg_per_m);
        BridgeModel::paper_default().validate().expect("valid default");
    }
}
