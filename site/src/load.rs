//! Reading a site file from disk: the one place in this crate that does I/O.
//!
//! A site may keep its influence lines in a separate file (`weigh.influence_line_file`, a path
//! relative to the site file) holding `[[influence_line]]` tables, as `bwim calibrate` writes
//! them. [`load`] reads both and returns one validated [`Site`] whose `weigh.influence_lines`
//! holds the inline lines followed by the file's. Likewise a class table file
//! (`classify.table_file`) is read into `classify.table`, and `table_file` is cleared so that the
//! loaded site, written out again, is whole wherever it is written.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::{InfluenceLine, Site, SiteError};

/// The content of an influence-line file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct InfluenceLineFile {
    /// The lines.
    #[serde(rename = "influence_line", default)]
    pub influence_lines: Vec<InfluenceLine>,
}

impl InfluenceLineFile {
    /// Parses an influence-line file's text.
    pub fn from_toml_str(text: &str) -> Result<Self, SiteError> {
        toml::from_str(text).map_err(|e| SiteError::Parse(e.to_string()))
    }

    /// Serialises as TOML.
    pub fn to_toml_string(&self) -> Result<String, SiteError> {
        toml::to_string_pretty(self).map_err(|e| SiteError::Serialize(e.to_string()))
    }
}

fn read(path: &Path) -> Result<String, SiteError> {
    std::fs::read_to_string(path)
        .map_err(|e| SiteError::Io { path: path.display().to_string(), reason: e.to_string() })
}

/// Reads, merges and validates a site file and its influence-line file.
pub fn load(path: &Path) -> Result<Site, SiteError> {
    let text = read(path)?;
    let mut site: Site =
        toml::from_str(&text).map_err(|e| SiteError::Parse(format!("{}: {e}", path.display())))?;
    if let Some(file) = &site.weigh.influence_line_file {
        let il_path = path.parent().unwrap_or(Path::new(".")).join(file);
        let lines = InfluenceLineFile::from_toml_str(&read(&il_path)?).map_err(|e| match e {
            SiteError::Parse(m) => SiteError::Parse(format!("{}: {m}", il_path.display())),
            other => other,
        })?;
        site.weigh.influence_lines.extend(lines.influence_lines);
    }
    if let Some(file) = site.classify.table_file.take() {
        if site.classify.table.is_some() {
            return Err(SiteError::invalid(
                "classify.table_file",
                "give the class table inline (classify.table) or in a file, not both",
            ));
        }
        let table_path = path.parent().unwrap_or(Path::new(".")).join(file);
        site.classify.table = Some(read(&table_path)?);
    }
    site.validate()?;
    Ok(site)
}

/// Writes `site` into `dir` as `site.toml` with its influence lines in `il.toml` beside it
/// (`weigh.influence_line_file = "il.toml"`), as [`load`] reads them back; returns the site
/// file's path. A loaded site (lines merged inline) is written whole.
pub fn save(site: &Site, dir: &Path) -> Result<PathBuf, SiteError> {
    let write = |path: PathBuf, text: String| {
        std::fs::write(&path, text)
            .map_err(|e| SiteError::Io { path: path.display().to_string(), reason: e.to_string() })
            .map(|()| path)
    };
    let lines = InfluenceLineFile { influence_lines: site.weigh.influence_lines.clone() };
    let mut out = site.clone();
    out.weigh.influence_lines.clear();
    out.weigh.influence_line_file = Some("il.toml".into());
    write(dir.join("il.toml"), lines.to_toml_string()?)?;
    write(dir.join("site.toml"), out.to_toml_string()?)
}
