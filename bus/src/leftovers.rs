//! The files iceoryx2 keeps for one prefix, found and removed.
//!
//! iceoryx2 keeps a node's and a service's state in files: POSIX shared memory in `/dev/shm`
//! and sockets and static configs under its root path (`/tmp/iceoryx2/`, with `services/` and
//! one `nodes/<id>/` directory per node), every name starting with the `global.prefix` of
//! [`crate::BusConfig`]. A process that exits normally removes most of its own; a killed one
//! leaves them, and one small management file per prefix always stays. [`remove`] deletes
//! every one of them: call it only when no process of the prefix is alive (dead nodes' state
//! is better removed through iceoryx2 first, as `bwim run` does).

use std::path::{Path, PathBuf};

/// POSIX shared memory, searched flat.
const SHM: &str = "/dev/shm";
/// iceoryx2's root path, searched three levels deep (`nodes/<id>/<file>`).
const ROOT: &str = "/tmp/iceoryx2";
/// Where the node directories are (one per node id, holding only that node's files).
const NODES: &str = "/tmp/iceoryx2/nodes";

fn walk(dir: &Path, prefix: &str, depth: usize, found: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let path = e.path();
        if e.file_name().to_string_lossy().starts_with(prefix) {
            found.push(path);
        } else if depth > 0 && path.is_dir() && !path.is_symlink() {
            walk(&path, prefix, depth - 1, found);
        }
    }
}

/// Every file or directory under `/dev/shm` and `/tmp/iceoryx2` whose name starts with
/// `prefix`; none for an empty prefix (which would match everything).
pub fn find(prefix: &str) -> Vec<PathBuf> {
    let mut found = Vec::new();
    if prefix.is_empty() {
        return found;
    }
    walk(Path::new(SHM), prefix, 0, &mut found);
    walk(Path::new(ROOT), prefix, 3, &mut found);
    found
}

/// Removes [`find`]'s entries of `prefix` and the node directories this empties; returns how
/// many entries were removed.
pub fn remove(prefix: &str) -> usize {
    let mut removed = 0;
    for p in find(prefix) {
        let ok = if p.is_dir() { std::fs::remove_dir_all(&p) } else { std::fs::remove_file(&p) };
        removed += usize::from(ok.is_ok());
        if let Some(parent) = p.parent()
            && parent.parent() == Some(Path::new(NODES))
        {
            let _ = std::fs::remove_dir(parent); // only succeeds once empty
        }
    }
    removed
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn files_of_the_prefix_are_found_and_removed_and_others_kept() {
        let prefix = format!("bwu{}lo_", std::process::id());
        let mine = Path::new(SHM).join(format!("{prefix}x"));
        let other = Path::new(SHM).join(format!("bwu{}other_x", std::process::id()));
        std::fs::write(&mine, b"1").unwrap();
        std::fs::write(&other, b"1").unwrap();
        assert_eq!(find(&prefix), vec![mine.clone()]);
        assert_eq!(remove(&prefix), 1);
        assert!(!mine.exists() && other.exists());
        std::fs::remove_file(other).unwrap();
        assert!(find("").is_empty(), "an empty prefix never matches everything");
    }

    #[test]
    fn a_node_directory_emptied_by_the_removal_goes_too() {
        let prefix = format!("bwu{}nd_", std::process::id());
        let node_dir = Path::new(NODES).join(format!("bwu{}node", std::process::id()));
        std::fs::create_dir_all(&node_dir).unwrap();
        let file = node_dir.join(format!("{prefix}details"));
        std::fs::write(&file, b"1").unwrap();
        assert_eq!(find(&prefix), vec![file.clone()]);
        assert_eq!(remove(&prefix), 1);
        assert!(!node_dir.exists());
    }
}
