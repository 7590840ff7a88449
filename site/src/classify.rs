//! Settings of vehicle classification: which class table the weighing stage applies to every
//! record (`bwim-classify` holds the tables and the rules).
//!
//! Spacings in m, weights in kN, as in the records.

use serde::{Deserialize, Serialize};

use crate::SiteError;

/// Names of the class tables built into `bwim-classify` (and `none`: no classification).
pub const CLASS_SCHEMES: [&str; 3] = ["fhwa13", "eur13", "none"];

/// Which class table classifies the records.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClassifySettings {
    /// A built-in table: `fhwa13` (FHWA 13 classes, axle-spacing rules as in LTPP practice),
    /// `eur13` (European rigid/articulated/drawbar classes) or `none` (every record class 0).
    /// Default `fhwa13`, the most widely used WIM scheme; ignored when `table` is given.
    pub scheme: String,
    /// A class table as TOML text (`[[class]]` and `[[rule]]` entries, see `bwim-classify`),
    /// instead of a built-in one. [`crate::load`] fills it from `table_file`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub table: Option<String>,
    /// File holding the class table (relative to the site file), read by [`crate::load`] into
    /// `table` (and then cleared); not together with `table`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub table_file: Option<String>,
    /// Split a vehicle that no class matches by its spacings (unclassified, or classified by a
    /// rule on the axle count alone) into two that the table both classifies by their spacings
    /// (a truck following another closer than `identify.max_axle_spacing_m` is read as one
    /// with the axles of both); see `bwim_stages::split`. Default on; without a table,
    /// nothing.
    pub split_unclassified: bool,
    /// The split never cuts at a spacing shorter than this (m): between the last axle of one
    /// vehicle and the first of the next lie the leader's rear overhang, the gap between them
    /// and the follower's front overhang (for two cars nose to tail at a standstill already
    /// about 0.5 + 1 + 0.8 m). A spurious extra axle that a class table reads as a vehicle of
    /// its own (FHWA's class 1, a motorcycle) then stays part of its vehicle. Non-negative.
    /// Default 3 m.
    pub split_min_gap_m: f64,
    /// Each part of a split has at least this many axle groups (a group: axles closer than
    /// the VSSB resolution, read axle by axle or as one position). A lone tandem or tridem is
    /// no vehicle, its steer axle is missing: a 2S3 whose tridem was read as two axles 2 m
    /// apart (no class of a 4-axle vehicle) is not cut into a 2-axle truck and a "2-axle
    /// vehicle" of 220 kN. At least 1. Default 2.
    pub split_min_part_groups: usize,
}

impl Default for ClassifySettings {
    fn default() -> Self {
        ClassifySettings {
            scheme: "fhwa13".into(),
            table: None,
            table_file: None,
            split_unclassified: true,
            split_min_gap_m: 3.0,
            split_min_part_groups: 2,
        }
    }
}

impl ClassifySettings {
    /// Checks the scheme name (the table's own rules are checked when it is parsed).
    pub fn validate(&self) -> Result<(), SiteError> {
        if self.table.is_none() && !CLASS_SCHEMES.contains(&self.scheme.as_str()) {
            return Err(SiteError::invalid(
                "classify.scheme",
                format!("unknown scheme {:?}; one of {}", self.scheme, CLASS_SCHEMES.join(", ")),
            ));
        }
        if !(self.split_min_gap_m.is_finite() && self.split_min_gap_m >= 0.0) {
            return Err(SiteError::invalid(
                "classify.split_min_gap_m",
                format!("must be a non-negative length, got {}", self.split_min_gap_m),
            ));
        }
        if self.split_min_part_groups == 0 {
            return Err(SiteError::invalid(
                "classify.split_min_part_groups",
                "must be at least 1 (a part holds at least one axle group)",
            ));
        }
        Ok(())
    }
}
