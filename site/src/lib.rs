//! `bwim-site`: the one description of a BWIM site, read by every stage.
//!
//! A site file (TOML) says what is installed on a bridge and how each stage should treat it:
//! the bridge geometry and supports ([`Bridge`]), the strain channels ([`Channel`]: girder,
//! longitudinal position, scale and offset from raw DAQ units to microstrain), the lanes with the
//! chain of gauges that identifies their vehicles and the channels that weigh them ([`Lane`]),
//! the settings of the filter, identification and weighing stages, and the raw log kept by
//! acquisition ([`RawLogSettings`]).
//!
//! # Coordinates and sign conventions
//! - `x` (m): longitudinal, from the bridge entrance (the first support) in the direction of
//!   travel of a lane whose `direction` is `Positive`.
//! - `y` (m): lateral, from the left kerb (the edge next to girder 1), towards girder N.
//! - Strain: microstrain (µε), positive in tension. Sagging moment gives positive strain at a
//!   girder's bottom fibre, so a vehicle on a simply supported span reads positive.
//! - Time: seconds; sample indices count from the first sample of a stream (u64).
//!
//! Parsing is pure: [`Site::from_toml_str`] takes the file's text; reading the file is the
//! caller's business. [`Site::validate`] checks every cross-reference and names what is wrong.

mod bridge;
mod channel;
mod classify;
mod error;
mod filter;
mod identify;
mod lane;
mod load;
mod raw_log;
mod weigh;

pub use bridge::{Bridge, Section, Support};
pub use channel::Channel;
pub use classify::{CLASS_SCHEMES, ClassifySettings};
pub use error::SiteError;
pub use filter::{CutoffRule, DetectionSettings, FilterSettings, HealthSettings, TriggerPolarity};
pub use identify::{ChainLines, FitSignal, IdentifySettings, SpeedMethod};
pub use lane::{Direction, Lane};
pub use load::{InfluenceLineFile, load, save};
pub use raw_log::{MIN_SEGMENT_BYTES, RawLogSettings, RawLogSync};
pub use weigh::{
    InfluenceLine, Interpolation, LateralStations, SignalMode, Unknowns, WeighSettings,
};

use serde::{Deserialize, Serialize};

/// Highest sample rate a site may declare (Hz). Strain DAQs for weigh-in-motion run at
/// hundreds of Hz to a few kHz; every stage sizes buffers as seconds × rate, so an absurd rate
/// (1e308 parses as a finite number) would ask for impossible allocations instead of failing
/// here.
pub const MAX_SAMPLE_RATE_HZ: f64 = 1e6;

/// A whole site: bridge, channels, lanes and stage settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Site {
    /// Human-readable name of the site.
    pub name: String,
    /// Sample rate of every channel (Hz), positive and at most [`MAX_SAMPLE_RATE_HZ`].
    pub sample_rate_hz: f64,
    /// Bridge geometry and (optionally) section properties.
    pub bridge: Bridge,
    /// Strain channels, in the order of the interleaved sample stream.
    #[serde(rename = "channel")]
    pub channels: Vec<Channel>,
    /// Traffic lanes and their gauges.
    #[serde(rename = "lane")]
    pub lanes: Vec<Lane>,
    /// Low-pass filter of event windows.
    #[serde(default)]
    pub filter: FilterSettings,
    /// Baseline tracking and event detection on the raw stream.
    #[serde(default)]
    pub detection: DetectionSettings,
    /// Axle identification (VSSB).
    #[serde(default)]
    pub identify: IdentifySettings,
    /// Weighing (Moses).
    #[serde(default)]
    pub weigh: WeighSettings,
    /// Vehicle classification of the records.
    #[serde(default)]
    pub classify: ClassifySettings,
    /// The on-disk log of the raw stream kept by acquisition (`[raw_log]`).
    #[serde(default)]
    pub raw_log: RawLogSettings,
}

impl Site {
    /// Parses a site from TOML text and validates it.
    pub fn from_toml_str(text: &str) -> Result<Self, SiteError> {
        let site: Site = toml::from_str(text).map_err(|e| SiteError::Parse(e.to_string()))?;
        site.validate()?;
        Ok(site)
    }

    /// Serialises the site as TOML.
    pub fn to_toml_string(&self) -> Result<String, SiteError> {
        toml::to_string_pretty(self).map_err(|e| SiteError::Serialize(e.to_string()))
    }

    /// Index of the channel called `name`.
    pub fn channel_index(&self, name: &str) -> Option<usize> {
        self.channels.iter().position(|c| c.name == name)
    }

    /// The lane with id `id`.
    pub fn lane(&self, id: u32) -> Option<&Lane> {
        self.lanes.iter().find(|l| l.id == id)
    }

    /// Checks every value and cross-reference; the error names the offending entry.
    pub fn validate(&self) -> Result<(), SiteError> {
        if !(self.sample_rate_hz > 0.0 && self.sample_rate_hz <= MAX_SAMPLE_RATE_HZ) {
            return Err(SiteError::invalid(
                "sample_rate_hz",
                format!(
                    "must be a positive number up to {MAX_SAMPLE_RATE_HZ} Hz, got {}",
                    self.sample_rate_hz
                ),
            ));
        }
        self.bridge.validate()?;
        if self.channels.is_empty() {
            return Err(SiteError::invalid("channel", "a site needs at least one channel"));
        }
        for (i, c) in self.channels.iter().enumerate() {
            c.validate(i, &self.bridge)?;
            if self.channels[..i].iter().any(|o| o.name == c.name) {
                return Err(SiteError::invalid(
                    format!("channel[{i}].name"),
                    format!("duplicate channel name {:?}", c.name),
                ));
            }
        }
        if self.lanes.is_empty() {
            return Err(SiteError::invalid("lane", "a site needs at least one lane"));
        }
        for (i, l) in self.lanes.iter().enumerate() {
            l.validate(i, self)?;
            if self.lanes[..i].iter().any(|o| o.id == l.id) {
                return Err(SiteError::invalid(
                    format!("lane[{i}].id"),
                    format!("duplicate lane id {}", l.id),
                ));
            }
        }
        self.filter.validate()?;
        self.detection.validate(self)?;
        self.identify.validate()?;
        self.weigh.validate(self)?;
        self.classify.validate()?;
        self.raw_log.validate()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests;
