//! Settings of the weighing stage (Moses) and tabulated influence lines.
//!
//! Owned by the weighing library (`bwim-weigh`); every default here is a setting, and each
//! field's documentation states its default.

use serde::{Deserialize, Serialize};

use crate::{Site, SiteError};

/// An influence line: the response (µε) per kN of a single axle load at x in one lane,
/// tabulated at `x0_m + k · dx_m` (x along the bridge, as in the site). Between ordinates it is
/// interpolated ([`Interpolation`]); outside the table and outside the bridge it is zero.
///
/// `channel = None`: the response of the lane's weighing signal (the weighted sum of its
/// `weigh_channels`). `channel = Some(name)`: the response of that one channel to a load in
/// this lane (used by the multi-channel Moses solve that separates side-by-side vehicles).
///
/// `lateral_y_m = None`: a load on the lane's centre line (the line weighing uses).
/// `Some(y)`: a load at y m from the left kerb (a lateral station): identification models a
/// vehicle off its lane's centre with the stations' lines of its chain's gauges
/// (`identify.lateral_stations`), and the stacked per-channel weighing solve with those of
/// the weighing channels (`weigh.lateral_stations`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InfluenceLine {
    /// The lane in which the load travels.
    pub lane: u32,
    /// `None` (default): the lane's weighing sum; `Some(name)`: that channel alone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub channel: Option<String>,
    /// x of the first ordinate (m).
    pub x0_m: f64,
    /// Spacing of the ordinates (m).
    pub dx_m: f64,
    /// Ordinates (µε per kN).
    pub microstrain_per_kn: Vec<f64>,
    /// Where it came from: `theoretical`, `calibrated`, or a free text.
    #[serde(default)]
    pub source: String,
    /// Lateral position of the load (m from the left kerb); `None`: the lane's centre.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lateral_y_m: Option<f64>,
}

/// Which signals the Moses least squares fits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SignalMode {
    /// One vehicle, or all vehicles in one lane: the lanes' weighing sums. Vehicles in several
    /// lanes at once: every weighing channel separately (stacked) when per-channel influence
    /// lines exist for every lane involved, else the sums.
    #[default]
    Auto,
    /// Always the weighing sums (insensitive to the lateral position of the vehicles).
    Sum,
    /// Always the weighing channels separately; needs per-channel influence lines.
    Channels,
}

/// Which vehicles the stacked per-channel weighing solve models with the lines at their
/// lateral position (`weigh.lateral_stations`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LateralStations {
    /// None: every vehicle on its lane's centre lines.
    Off,
    /// The vehicles identification found between two lanes (flagged `lane_uncertain`) and
    /// placed (default). A vehicle on its lane wanders less than the estimate errs when
    /// another vehicle is on the bridge beside it (the estimate models the others on their
    /// lanes' centres): `bwim eval`'s side-by-side trucks read 0.5–1.7 m off and weighed
    /// worse with the lines of where they were read.
    #[default]
    Straddling,
    /// Every vehicle with a lateral position.
    All,
}

/// What the least squares solves for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Unknowns {
    /// One weight per axle, also for the axles of a closely spaced group (their columns are
    /// nearly collinear: the group's weight is sound, its axles' split is not).
    Axles,
    /// One weight per axle group, shared equally by its axles (default). The groups are the
    /// identification's: axles closer than the VSSB resolution (a tandem, a tridem, whose
    /// individual weights are ill-conditioned and whose suspensions share the load); every
    /// other axle is a group of its own.
    #[default]
    Groups,
}

/// Interpolation of tabulated influence-line ordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Interpolation {
    /// Piecewise linear (default; keeps the kink of a moment influence line).
    #[default]
    Linear,
    /// Cubic Hermite with Catmull–Rom slopes (C¹, exact for linear data).
    Cubic,
}

/// Weighing settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WeighSettings {
    /// Tikhonov regularisation weight λ (default 0 = plain non-negative least squares). The
    /// solve minimises ‖A w − ε‖² + λ·s·‖w − w_prior‖² with s = trace(AᵀA)/p the mean diagonal
    /// of the normal matrix, so λ is dimensionless; w_prior is given per vehicle, else 0.
    pub tikhonov: f64,
    /// Which signals are fitted (default `auto`).
    pub signal_mode: SignalMode,
    /// One weight per axle or per group (default `groups`).
    pub unknowns: Unknowns,
    /// Interpolation of influence-line ordinates (default `linear`).
    pub interpolation: Interpolation,
    /// Noise standard deviation of one fitted signal (µε) for the reduced chi-square; default
    /// none = estimated from the quiet part of the window (no axle on the bridge).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_std_microstrain: Option<f64>,
    /// Fewest quiet samples (over all fitted signals) to estimate the noise (default 64).
    pub min_quiet_samples: usize,
    /// Flag the solution when the condition number of A exceeds this (default 1000).
    pub max_condition_number: f64,
    /// Flag the solution when the reduced chi-square exceeds this (default 4).
    pub max_reduced_chi2: f64,
    /// Flag the solution when the residual RMS (µε) exceeds this (default none: no check).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_residual_rms_microstrain: Option<f64>,
    /// Flag an axle when less than this fraction of its crossing of the influence line's range
    /// lies inside the window (default 0.9).
    pub min_crossing_fraction: f64,
    /// Ordinate spacing of theoretical influence lines (m, default 0.05).
    pub theoretical_dx_m: f64,
    /// Weigh a lane whose weighing sum has no influence line (none inline, none in
    /// `influence_line_file`, no per-channel lines for all its weighing channels) with the
    /// theoretical line of the bridge description (1-D beam over the site's spans and
    /// supports, `bridge.section` needed; `bwim_weigh::theoretical_influence_line`) instead
    /// of failing every vehicle of that lane (default true). A calibration
    /// (`bwim calibrate`) is still what makes weights right on a real bridge: the weigh stage
    /// says at start which lanes weigh with the theoretical line.
    pub theoretical_fallback: bool,
    /// A vehicle weighed together with heavier ones (one event) whose GVW is below this
    /// fraction of the heaviest of them is not recorded (default 0.01; 0 = keep every one):
    /// the Moses fit finds no load of its own in the weighing signals, so what identification
    /// read as its axles was the heavier vehicle's strain on another lane's chain or the
    /// bridge ringing after it (`bwim eval`: such records weigh 0–1 % of the vehicle beside
    /// them, the lightest true vehicle read 4 %; a 10 kN car beside a 44 t truck is 2.3 %).
    /// The weigh stage counts them (`echoes_dropped`).
    pub min_relative_gvw: f64,
    /// A vehicle's last axles that the weighing holds at 0 kN (the non-negativity bound: the
    /// least squares wanted a negative load there) are no axles of it and are removed from
    /// its record, whole groups only, never below two axles (default true; the weights stay
    /// as they are: a column at its zero bound does not change the solution). A vehicle rests
    /// on its rear axles; what identification read there was the bounce of the axle before,
    /// or noise (`bwim eval`, whole matrix: 65 of 80 records with such an axle had too many
    /// axles; the 2-axle truck's wheel-hop phantoms 2–3 m behind it on rough roads). The
    /// record says so (`unloaded_axles_dropped`).
    pub drop_unloaded_last_axles: bool,
    /// Which vehicles the stacked per-channel solve models with their channels' lines at the
    /// lateral position identification estimated (`lateral_y_m` of the record), interpolated
    /// linearly between the two nearest lateral stations of the influence lines
    /// (`lateral_y_m` of a line) when the lines hold stations on both sides of it (default
    /// `straddling`; without stations, or a position outside them, the lane's centre lines).
    /// A vehicle between two lanes loads the girders as where it drives, not as its lane's
    /// centre: with the centre lines the per-channel fit lacks load on the far girder and
    /// lets any other vehicle of the window (a phantom of noise in the other lane) carry
    /// it. The lanes' weighing sums hardly depend on the lateral position and always use the
    /// centre lines.
    pub lateral_stations: LateralStations,
    /// Ordinate spacing of calibrated influence lines (m, default 0.1; rounded down so that
    /// the bridge length is a whole number of spacings).
    pub calibration_dx_m: f64,
    /// Smoothness weight μ of the calibration (default 1e-4): the penalty μ·s·‖D₂ I‖² on the
    /// second differences of the ordinates, s = trace(BᵀB)/n the mean diagonal of the data's
    /// normal matrix, so μ is dimensionless.
    pub calibration_smoothness: f64,
    /// Pin calibrated influence lines to zero at rigid (pinned or fixed) supports (default
    /// true).
    pub calibration_pin_supports: bool,
    /// File holding the influence lines (relative to the site file), if not inline.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub influence_line_file: Option<String>,
    /// Influence lines given inline.
    #[serde(rename = "influence_line")]
    pub influence_lines: Vec<InfluenceLine>,
}

impl Default for WeighSettings {
    fn default() -> Self {
        WeighSettings {
            tikhonov: 0.0,
            signal_mode: SignalMode::Auto,
            unknowns: Unknowns::Groups,
            interpolation: Interpolation::Linear,
            noise_std_microstrain: None,
            min_quiet_samples: 64,
            max_condition_number: 1000.0,
            max_reduced_chi2: 4.0,
            max_residual_rms_microstrain: None,
            min_crossing_fraction: 0.9,
            theoretical_dx_m: 0.05,
            theoretical_fallback: true,
            min_relative_gvw: 0.01,
            drop_unloaded_last_axles: true,
            lateral_stations: LateralStations::Straddling,
            calibration_dx_m: 0.1,
            calibration_smoothness: 1e-4,
            calibration_pin_supports: true,
            influence_line_file: None,
            influence_lines: Vec::new(),
        }
    }
}

fn positive(field: &str, v: f64) -> Result<(), SiteError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SiteError::invalid(format!("weigh.{field}"), format!("must be positive, got {v}")))
    }
}

impl InfluenceLine {
    /// Checks the table; `field` names it in errors.
    pub fn validate(&self, field: &str, site: &Site) -> Result<(), SiteError> {
        if site.lane(self.lane).is_none() {
            return Err(SiteError::invalid(
                format!("{field}.lane"),
                format!("no lane {}", self.lane),
            ));
        }
        if let Some(c) = &self.channel
            && site.channel_index(c).is_none()
        {
            return Err(SiteError::invalid(
                format!("{field}.channel"),
                format!("no channel named {c:?}"),
            ));
        }
        if !(self.dx_m.is_finite() && self.dx_m > 0.0) || self.microstrain_per_kn.len() < 2 {
            return Err(SiteError::invalid(
                field.to_string(),
                "needs dx_m > 0 and at least two ordinates",
            ));
        }
        if self.microstrain_per_kn.iter().any(|v| !v.is_finite()) || !self.x0_m.is_finite() {
            return Err(SiteError::invalid(field.to_string(), "ordinates must be finite"));
        }
        if let Some(y) = self.lateral_y_m
            && !(y.is_finite() && (0.0..=site.bridge.width_m).contains(&y))
        {
            return Err(SiteError::invalid(
                format!("{field}.lateral_y_m"),
                format!("must lie on the deck (0..={} m), got {y}", site.bridge.width_m),
            ));
        }
        Ok(())
    }
}

impl WeighSettings {
    pub(crate) fn validate(&self, site: &Site) -> Result<(), SiteError> {
        if !(self.tikhonov.is_finite() && self.tikhonov >= 0.0) {
            return Err(SiteError::invalid("weigh.tikhonov", "must be non-negative"));
        }
        if let Some(s) = self.noise_std_microstrain {
            positive("noise_std_microstrain", s)?;
        }
        if let Some(s) = self.max_residual_rms_microstrain {
            positive("max_residual_rms_microstrain", s)?;
        }
        positive("max_condition_number", self.max_condition_number)?;
        positive("max_reduced_chi2", self.max_reduced_chi2)?;
        positive("theoretical_dx_m", self.theoretical_dx_m)?;
        if !(self.min_relative_gvw.is_finite() && (0.0..1.0).contains(&self.min_relative_gvw)) {
            return Err(SiteError::invalid("weigh.min_relative_gvw", "must lie in [0, 1)"));
        }
        positive("calibration_dx_m", self.calibration_dx_m)?;
        if !(self.min_crossing_fraction.is_finite()
            && (0.0..=1.0).contains(&self.min_crossing_fraction))
        {
            return Err(SiteError::invalid("weigh.min_crossing_fraction", "must lie in 0..=1"));
        }
        if !(self.calibration_smoothness.is_finite() && self.calibration_smoothness >= 0.0) {
            return Err(SiteError::invalid("weigh.calibration_smoothness", "must be non-negative"));
        }
        for (i, il) in self.influence_lines.iter().enumerate() {
            il.validate(&format!("weigh.influence_line[{i}]"), site)?;
            if self.influence_lines[..i].iter().any(|o| {
                o.lane == il.lane && o.channel == il.channel && o.lateral_y_m == il.lateral_y_m
            }) {
                return Err(SiteError::invalid(
                    format!("weigh.influence_line[{i}]"),
                    format!(
                        "a second influence line for lane {}, channel {:?} and lateral position {:?}",
                        il.lane, il.channel, il.lateral_y_m
                    ),
                ));
            }
        }
        Ok(())
    }
}
