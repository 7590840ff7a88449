//! Removal of the iceoryx2 resources of one prefix.
//!
//! iceoryx2 keeps a node's and a service's state in files: POSIX shared memory in `/dev/shm`
//! and sockets/static configs under its root path (`/tmp/iceoryx2/`), every name starting with
//! the `global.prefix`. A process that exits normally removes most of its own; a killed one
//! leaves them, and one small management file per prefix always stays. [`dead_nodes`] lets
//! iceoryx2 remove the resources of dead nodes (what a restarted pipeline with the same prefix
//! needs), [`bwim_bus::leftovers::remove`] deletes every file left with the prefix — only call
//! it when no process of the prefix is alive ([`alive_nodes`] = 0).

use bwim_bus::BusConfig;
use bwim_bus::iceoryx2::node::{NodeCleanupFailure, NodeState, NodeView};
use bwim_bus::iceoryx2::prelude::{CallbackProgression, Node, ipc};

/// Number of live iceoryx2 nodes of the prefix (0 if they cannot be listed).
pub fn alive_nodes(config: &BusConfig) -> usize {
    let Ok(iox) = config.iceoryx_config() else { return 0 };
    let mut n = 0;
    let _ = Node::<ipc::Service>::list(&iox, |state| {
        if let NodeState::Alive(_) = state {
            n += 1;
        }
        CallbackProgression::Continue
    });
    n
}

/// Removes the resources of every dead node of the prefix; returns (removed, failed). A node
/// that another process is cleaning up, or has cleaned up, at the same moment (every stage
/// cleans dead nodes of its prefix too) counts as neither: its resources are being removed.
pub fn dead_nodes(config: &BusConfig) -> (usize, usize) {
    let Ok(iox) = config.iceoryx_config() else { return (0, 0) };
    let mut dead = Vec::new();
    let _ = Node::<ipc::Service>::list(&iox, |state| {
        if let NodeState::Dead(view) = state {
            dead.push(view);
        }
        CallbackProgression::Continue
    });
    let (mut ok, mut failed) = (0, 0);
    for view in dead {
        let name = view.details().as_ref().map(|d| format!("{:?}", d.name())).unwrap_or_default();
        match view.try_remove_stale_resources() {
            Ok(()) => ok += 1,
            Err(
                NodeCleanupFailure::AnotherInstanceIsCleaningUpTheNode
                | NodeCleanupFailure::ResourcesAlreadyCleanedUp,
            ) => {}
            Err(e) => {
                failed += 1;
                eprintln!("bwim: could not remove the resources of dead node {name}: {e:?}");
            }
        }
    }
    (ok, failed)
}

/// Everything after a run: dead nodes first, then — if no process of the prefix is alive —
/// every file of the prefix. Returns the files removed, or `None` if live nodes remain (their
/// files were kept).
pub fn after_run(config: &BusConfig) -> Option<usize> {
    dead_nodes(config);
    if alive_nodes(config) > 0 {
        return None;
    }
    Some(bwim_bus::leftovers::remove(&config.prefix))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn a_node_leaves_files_that_after_run_removes() {
        let config = BusConfig::with_prefix(format!("bwu{}nd_", std::process::id()));
        {
            let node = config.node::<ipc::Service>("t").unwrap();
            let _ch = bwim_bus::services::vehicle(&node, &config).unwrap();
            assert_eq!(alive_nodes(&config), 1);
            assert!(!bwim_bus::leftovers::find(&config.prefix).is_empty());
            assert_eq!(after_run(&config), None, "a live node keeps its files");
        }
        assert_eq!(alive_nodes(&config), 0);
        after_run(&config).unwrap();
        assert!(
            bwim_bus::leftovers::find(&config.prefix).is_empty(),
            "{:?}",
            bwim_bus::leftovers::find(&config.prefix)
        );
    }
}
