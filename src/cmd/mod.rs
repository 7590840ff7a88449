//! The subcommands.

pub mod bench;
pub mod calibrate;
pub mod eval;
pub mod plot;
pub mod reprocess;
pub mod run;
pub mod simulate;
pub mod soak;

use std::path::Path;

use anyhow::{Context as _, Result};
use bwim::eval::score::Context;
use bwim_sim::BridgeModel;
use bwim_site::Site;

/// The site to work on: the file given (with its influence lines), or the built-in simulated
/// site with the FE model's theoretical influence lines.
pub fn context(site: Option<&Path>) -> Result<Context> {
    let site = load_site(site)?;
    let bridge = BridgeModel::from_site(&site).context("building the bridge model")?;
    Ok(Context { site, bridge })
}

/// The site of file `site` (with its influence lines), or the built-in one.
pub fn load_site(site: Option<&Path>) -> Result<Site> {
    match site {
        Some(p) => bwim_site::load(p).with_context(|| format!("reading site {}", p.display())),
        None => builtin_site(),
    }
}

/// The built-in site with the theoretical influence lines of its FE model.
pub fn builtin_site() -> Result<Site> {
    bwim_sim::default_site_with_lines().context("the built-in site's influence lines")
}

/// Every lane's theoretical influence lines ([`bwim_sim::theoretical_lines`]).
pub fn theoretical_lines(
    bridge: &BridgeModel,
    site: &Site,
) -> Result<Vec<bwim_site::InfluenceLine>> {
    bwim_sim::theoretical_lines(bridge, site).context("theoretical influence lines")
}
