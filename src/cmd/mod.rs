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
use bwim_sim::{BridgeModel, InfluenceLineSettings};
use bwim_site::Site;

/// The site to work on: the file given (with its influence lines), or the built-in simulated
/// site with the FE model's theoretical influence lines.
pub fn context(site: Option<&Path>) -> Result<Context> {
    let site = match site {
        Some(p) => bwim_site::load(p).with_context(|| format!("reading site {}", p.display()))?,
        None => builtin_site()?,
    };
    let bridge = BridgeModel::from_site(&site).context("building the bridge model")?;
    Ok(Context { site, bridge })
}

/// The built-in site with the theoretical influence lines of its FE model.
pub fn builtin_site() -> Result<Site> {
    let mut site = bwim_sim::default_site();
    let bridge = BridgeModel::from_site(&site).context("building the bridge model")?;
    site.weigh.influence_lines = theoretical_lines(&bridge, &site)?;
    Ok(site)
}

/// Every lane's weighing-signal influence line and, for a load in that lane, the line of each of
/// its weighing and identification (VSSB chain) channels, from the FE model.
pub fn theoretical_lines(
    bridge: &BridgeModel,
    site: &Site,
) -> Result<Vec<bwim_site::InfluenceLine>> {
    let settings = InfluenceLineSettings::default();
    let mut lines = Vec::new();
    for lane in &site.lanes {
        lines.push(
            bwim_sim::theoretical_influence_line(bridge, site, lane.id, &settings)
                .with_context(|| format!("influence line of lane {}", lane.id))?,
        );
        let mut channels: Vec<&String> = lane.weigh_channels.iter().collect();
        for ch in &lane.vssb_channels {
            if !channels.contains(&ch) {
                channels.push(ch);
            }
        }
        for ch in channels {
            lines.push(
                bwim_sim::theoretical_channel_influence_line(bridge, site, lane.id, ch, &settings)
                    .with_context(|| format!("influence line of lane {} on {ch}", lane.id))?,
            );
        }
    }
    Ok(lines)
}
