//! Bridge geometry as bwim needs to know it: spans, supports, girders and (optionally) section
//! properties for theoretical influence lines.

use serde::{Deserialize, Serialize};

use crate::SiteError;

/// Boundary condition at a support.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Support {
    /// Vertical displacement fixed, rotation free.
    Pinned,
    /// Vertical displacement and rotation fixed (a built-in end).
    Fixed,
    /// Vertical spring (N/m) and rotational spring (N·m/rad) per girder.
    Elastic {
        /// Vertical stiffness per girder (N/m).
        vertical_n_per_m: f64,
        /// Rotational stiffness about the transverse axis per girder (N·m/rad).
        rotational_nm_per_rad: f64,
    },
}

/// Section and material of the girders (identical girders).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Section {
    /// Young's modulus (Pa).
    pub elastic_modulus_pa: f64,
    /// Second moment of area of one girder, composite with its deck share (m⁴).
    pub inertia_m4: f64,
    /// Distance from the neutral axis to the bottom fibre where gauges sit (m).
    pub y_bottom_m: f64,
}

/// The bridge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bridge {
    /// Span lengths (m), in order along x; the bridge length is their sum.
    pub spans_m: Vec<f64>,
    /// Supports, one more than spans, at x = 0 and at the end of each span.
    pub supports: Vec<Support>,
    /// Deck width (m).
    pub width_m: f64,
    /// Lateral positions of the girders' centrelines (m from the left kerb), girder 1 first.
    pub girder_y_m: Vec<f64>,
    /// Girder section, if known (needed for theoretical influence lines).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub section: Option<Section>,
    /// Stations x (m) of the transverse diaphragms (cross-beams) joining the girders, if
    /// known, increasing, on the bridge. The simulator builds them there (`None`: one at
    /// every support and quarter point of every span). Identification does not read them
    /// (yet): its transfer-force stations are `identify.transfer_force_x_m`; taking these as
    /// that setting's default was measured and gave mixed results (`identify/NOTES.md`,
    /// session 11).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diaphragm_x_m: Option<Vec<f64>>,
}

impl Bridge {
    /// Total length (m).
    pub fn length_m(&self) -> f64 {
        self.spans_m.iter().sum()
    }

    /// Number of girders.
    pub fn girders(&self) -> usize {
        self.girder_y_m.len()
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

    pub(crate) fn validate(&self) -> Result<(), SiteError> {
        if self.spans_m.is_empty() {
            return Err(SiteError::invalid("bridge.spans_m", "needs at least one span"));
        }
        for (i, s) in self.spans_m.iter().enumerate() {
            if !(s.is_finite() && *s > 0.0) {
                return Err(SiteError::invalid(
                    format!("bridge.spans_m[{i}]"),
                    format!("must be a positive length, got {s}"),
                ));
            }
        }
        if self.supports.len() != self.spans_m.len() + 1 {
            return Err(SiteError::invalid(
                "bridge.supports",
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
                return Err(SiteError::invalid(
                    format!("bridge.supports[{i}]"),
                    "elastic stiffnesses must be finite and non-negative",
                ));
            }
        }
        if !(self.width_m.is_finite() && self.width_m > 0.0) {
            return Err(SiteError::invalid(
                "bridge.width_m",
                format!("must be positive, got {}", self.width_m),
            ));
        }
        if self.girder_y_m.is_empty() {
            return Err(SiteError::invalid("bridge.girder_y_m", "needs at least one girder"));
        }
        increasing_within("bridge.girder_y_m", &self.girder_y_m, "the deck", self.width_m)?;
        if let Some(xs) = &self.diaphragm_x_m {
            increasing_within("bridge.diaphragm_x_m", xs, "the bridge", self.length_m())?;
        }
        if let Some(s) = &self.section {
            for (name, v) in [
                ("elastic_modulus_pa", s.elastic_modulus_pa),
                ("inertia_m4", s.inertia_m4),
                ("y_bottom_m", s.y_bottom_m),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(SiteError::invalid(
                        format!("bridge.section.{name}"),
                        format!("must be positive, got {v}"),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Checks that `values` (m) increase strictly and lie in 0..=`max`, naming the first that does
/// not (`field[i]`, on `what`).
fn increasing_within(field: &str, values: &[f64], what: &str, max: f64) -> Result<(), SiteError> {
    for (i, v) in values.iter().enumerate() {
        if !(v.is_finite() && *v >= 0.0 && *v <= max) {
            return Err(SiteError::invalid(
                format!("{field}[{i}]"),
                format!("must lie on {what} (0..={max} m), got {v}"),
            ));
        }
        if i > 0 && *v <= values[i - 1] {
            return Err(SiteError::invalid(format!("{field}[{i}]"), "positions must increase"));
        }
    }
    Ok(())
}
