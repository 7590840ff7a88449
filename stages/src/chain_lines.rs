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

use bwim_identify::chain::Chain;
use bwim_site::{ChainLines, Site};

use crate::process::PipelineError;

/// Whether `site`'s lines hold a usable line of every chain gauge for a load at the centre of
/// every lane: the identifier's own test ([`Chain::gauge_lines`]) of whether it fits a chain
/// with lines at all. A lane whose chain cannot be built counts as without (the identifier
/// then refuses the site with the reason).
pub fn has_chain_lines(site: &Site) -> bool {
    (0..site.lanes.len())
        .all(|li| Chain::new(site, li).is_ok_and(|chain| chain.gauge_lines(site).is_some()))
}

/// The site identification is set up with: `site`, or (`bridge_model`, or `auto` without
/// [`has_chain_lines`]) `site` with its lines replaced by its bridge description's. `auto`
/// keeps `site` as it is when the site does not describe its girders' section (the model
/// would be the paper's bridge with this one's geometry) or the model cannot be built (both
/// logged as a warning): its chains are then fitted with the 1-D triangles, as before.
pub fn identify_site(site: &Site) -> Result<Cow<'_, Site>, PipelineError> {
    if !site.identify.use_channel_influence_lines {
        return Ok(Cow::Borrowed(site));
    }
    let auto = match site.identify.chain_lines {
        ChainLines::Site => return Ok(Cow::Borrowed(site)),
        ChainLines::BridgeModel => false,
        ChainLines::Auto if has_chain_lines(site) => return Ok(Cow::Borrowed(site)),
        ChainLines::Auto => true,
    };
    if auto && site.bridge.section.is_none() {
        crate::log_warn!(
            "identify.chain_lines = \"auto\": the site has no line of every chain gauge and no \
             bridge.section to model them; its chains are fitted with the 1-D triangles"
        );
        return Ok(Cow::Borrowed(site));
    }
    let lines = bwim_sim::BridgeModel::from_site(site)
        .and_then(|bridge| bwim_sim::theoretical_lines(&bridge, site));
    match lines {
        Ok(lines) => {
            let mut own = site.clone();
            own.weigh.influence_lines = lines;
            Ok(Cow::Owned(own))
        }
        Err(e) if auto => {
            crate::log_warn!(
                "identify.chain_lines = \"auto\": the bridge model's lines failed ({e}); the \
                 chains are fitted with the 1-D triangles"
            );
            Ok(Cow::Borrowed(site))
        }
        Err(e) => Err(e.into()),
    }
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
        // Auto without a section to model: the site as it is.
        let mut unknown = cal.clone();
        unknown.bridge.section = None;
        assert!(matches!(identify_site(&unknown).expect("auto"), Cow::Borrowed(_)));
        // Always the model's, even over complete lines of the site's own.
        let mut model = full.clone();
        model.identify.chain_lines = ChainLines::BridgeModel;
        model.weigh.influence_lines.iter_mut().for_each(|il| il.source = "calibrated".into());
        let id = identify_site(&model).expect("bridge_model");
        assert!(id.weigh.influence_lines.iter().all(|il| il.source == "theoretical"));
    }
}
