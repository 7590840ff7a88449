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
}

impl Default for ClassifySettings {
    fn default() -> Self {
        ClassifySettings {
            scheme: "fhwa13".into(),
            table: None,
            table_file: None,
            split_unclassified: true,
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
        Ok(())
    }
}
