//! The site the identification is set up with (`identify.chain_lines`).
//!
//! Identification fits each lane's gauge chain with the per-channel influence lines of its
//! gauges when the site holds them (`weigh.influence_lines`, `channel` set). A calibrated
//! site holds only the weighing signals' lines (`bwim calibrate`), so it was identified on the
//! 1-D triangles (Eq. 11), which cost far more than the lines of an imperfect bridge model
//! (ARCHITECTURE.md, "A bridge that is not the site's description"). Here the identification
//! gets, per [`ChainLines`], the site itself or a copy whose lines are those of the site's
//! bridge description (the simulator's FE model, [`bwim_sim::theoretical_lines`]: every
//! channel a lane weighs with or identifies from, at each lane's centre and its lateral
//! stations). The weighing keeps the site's own lines.

use std::borrow::Cow;

use bwim_site::{ChainLines, Site};

use crate::process::PipelineError;

/// Whether `site`'s lines hold a line of every chain gauge for a load at the centre of every
/// lane (what identification needs to use lines at all).
pub fn has_chain_lines(site: &Site) -> bool {
    site.lanes.iter().all(|lane| {
        lane.vssb_channels.iter().all(|ch| {
            site.weigh.influence_lines.iter().any(|il| {
                il.lane == lane.id && il.channel.as_deref() == Some(ch) && il.lateral_y_m.is_none()
            })
        })
    })
}

/// The site identification is set up with: `site`, or (`bridge_model`, or `auto` without
/// [`has_chain_lines`]) `site` with its lines replaced by its bridge description's.
pub fn identify_site(site: &Site) -> Result<Cow<'_, Site>, PipelineError> {
    let model = match site.identify.chain_lines {
        ChainLines::Site => false,
        ChainLines::BridgeModel => true,
        ChainLines::Auto => !has_chain_lines(site),
    };
    if !model || !site.identify.use_channel_influence_lines {
        return Ok(Cow::Borrowed(site));
    }
    let bridge = bwim_sim::BridgeModel::from_site(site)?;
    let mut own = site.clone();
    own.weigh.influence_lines = bwim_sim::theoretical_lines(&bridge, site)?;
    Ok(Cow::Owned(own))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The built-in site with only its weighing signals' lines, as `bwim calibrate` writes.
    fn weighing_lines_only() -> Site {
        let mut site = bwim_sim::default_site_with_lines().expect("built-in site");
        let weigh: Vec<String> =
            site.lanes.iter().flat_map(|l| l.weigh_channels.iter().cloned()).collect();
        site.weigh.influence_lines.retain(|il| {
            il.lateral_y_m.is_none() && il.channel.as_ref().is_none_or(|c| weigh.contains(c))
        });
        site
    }

    #[test]
    fn a_site_without_chain_lines_is_identified_with_its_bridge_models() {
        let full = bwim_sim::default_site_with_lines().expect("built-in site");
        assert!(has_chain_lines(&full));
        // Complete lines: auto keeps the site's (no copy).
        assert!(matches!(identify_site(&full).expect("auto"), Cow::Borrowed(_)));

        let cal = weighing_lines_only();
        assert!(!has_chain_lines(&cal));
        let id = identify_site(&cal).expect("auto");
        assert!(matches!(id, Cow::Owned(_)));
        // The model's lines: the built-in site's own theoretical ones, stations included.
        assert_eq!(id.weigh.influence_lines, full.weigh.influence_lines);

        let mut only_site = cal.clone();
        only_site.identify.chain_lines = ChainLines::Site;
        assert_eq!(identify_site(&only_site).expect("site").weigh.influence_lines.len(), 10);
        let mut no_lines = cal.clone();
        no_lines.identify.use_channel_influence_lines = false;
        assert!(matches!(identify_site(&no_lines).expect("off"), Cow::Borrowed(_)));
        // Always the model's, even over complete lines of the site's own.
        let mut model = full.clone();
        model.identify.chain_lines = ChainLines::BridgeModel;
        model.weigh.influence_lines.iter_mut().for_each(|il| il.source = "calibrated".into());
        let id = identify_site(&model).expect("bridge_model");
        assert!(id.weigh.influence_lines.iter().all(|il| il.source == "theoretical"));
    }
}
