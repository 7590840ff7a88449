//! Shared helpers of the pipeline end-to-end tests: a watchdog that kills the processes of a
//! hung test, unique iceoryx2 prefixes, temp directories, clean-up of the prefix's files, and
//! reading record files.
#![allow(dead_code, clippy::unwrap_used)]

use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::Duration;

pub use bwim::record::VehicleRecord;

/// Process groups started by one test (killed by its watchdog).
#[derive(Clone, Default)]
pub struct Groups(Arc<Mutex<Vec<i32>>>);

impl Groups {
    fn add(&self, pgid: i32) {
        self.0.lock().unwrap().push(pgid);
    }
    fn kill_all(&self) {
        for &g in self.0.lock().unwrap().iter() {
            // SAFETY: kill(-pgid, SIGKILL) has no memory effects; the groups are our children's.
            unsafe {
                libc::kill(-g, libc::SIGKILL);
            }
        }
    }
}

/// One test's context: prefix, directory, processes.
pub struct Ctx {
    pub prefix: String,
    pub dir: PathBuf,
    pub groups: Groups,
}

static SEQ: AtomicU32 = AtomicU32::new(0);

impl Ctx {
    fn new(tag: &str, groups: Groups) -> Self {
        let n = SEQ.fetch_add(1, Ordering::SeqCst);
        let prefix = format!("bwt{}{tag}{n}_", std::process::id());
        let dir = std::env::temp_dir().join(format!("bwim-e2e-{}", prefix.trim_end_matches('_')));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Ctx { prefix, dir, groups }
    }

    /// A path in the test's directory.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// A command for a binary of the package, in a process group of its own (so the watchdog
    /// can kill it with everything it started).
    pub fn command(&self, exe: &str) -> Command {
        let mut c = Command::new(exe);
        c.process_group(0);
        c
    }

    /// Starts `cmd`, registering its process group.
    pub fn spawn(&self, cmd: &mut Command) -> Child {
        let child = cmd.spawn().expect("spawn");
        self.groups.add(child.id() as i32);
        child
    }

    /// Runs `cmd` to completion, capturing its output.
    pub fn output(&self, cmd: &mut Command) -> Output {
        let child = self.spawn(cmd.stdout(Stdio::piped()).stderr(Stdio::piped()));
        child.wait_with_output().expect("wait")
    }

    /// Runs `bwim ARGS` with this test's prefix; panics with its output if it fails.
    pub fn bwim(&self, args: &[&str]) -> Output {
        let mut c = self.command(env!("CARGO_BIN_EXE_bwim"));
        c.args(args);
        let out = self.output(&mut c);
        // Shown by the test harness if the test fails later.
        eprintln!("--- bwim {args:?}\n{}", String::from_utf8_lossy(&out.stderr));
        assert!(
            out.status.success(),
            "bwim {args:?} failed ({}):\n--- stdout\n{}\n--- stderr\n{}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        out
    }

    /// `bwim run` with this test's prefix and run directory, plus `args`.
    pub fn run(&self, args: &[&str]) -> Output {
        let run_dir = self.path("run");
        let mut all = vec!["run", "--prefix", &self.prefix, "--run-dir"];
        let rd = run_dir.to_str().unwrap().to_string();
        all.push(&rd);
        all.push("--quiet");
        all.extend_from_slice(args);
        self.bwim(&all)
    }
}

impl Drop for Ctx {
    fn drop(&mut self) {
        bwim_bus::leftovers::remove(&self.prefix);
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Runs `body` under a watchdog: after `secs` the test's processes are killed and it fails.
pub fn watchdog<F: FnOnce(&Ctx) + Send + 'static>(tag: &str, secs: u64, body: F) {
    let groups = Groups::default();
    let ctx = Ctx::new(tag, groups.clone());
    let (tx, rx) = mpsc::channel();
    let handle = std::thread::spawn(move || {
        body(&ctx);
        drop(ctx);
        let _ = tx.send(());
    });
    match rx.recv_timeout(Duration::from_secs(secs)) {
        Ok(()) => handle.join().expect("test body"),
        Err(mpsc::RecvTimeoutError::Disconnected) => {
            groups.kill_all();
            if let Err(panic) = handle.join() {
                std::panic::resume_unwind(panic);
            }
        }
        Err(mpsc::RecvTimeoutError::Timeout) => {
            groups.kill_all();
            panic!("watchdog: test still running after {secs} s; its processes were killed")
        }
    }
}

/// The records of a JSON-lines file.
pub fn read_jsonl(path: &Path) -> Vec<VehicleRecord> {
    let text =
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{}: {e}: {l}", path.display())))
        .collect()
}

/// Whether two floats are equal to `rel` (NaN equals NaN).
fn close(a: f64, b: f64, rel: f64) -> bool {
    (a.is_nan() && b.is_nan()) || a == b || (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-12)
}

fn close_all(a: &[f64], b: &[f64], rel: f64) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| close(*x, *y, rel))
}

/// Asserts two record lists are the same vehicles with the same values (to `rel`).
pub fn assert_same_records(what: &str, a: &[VehicleRecord], b: &[VehicleRecord], rel: f64) {
    assert_eq!(a.len(), b.len(), "{what}: {} vs {} records", a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        let ctx = format!("{what}: event {} vehicle {}", x.event_id, x.vehicle_index);
        assert_eq!(
            (x.event_id, x.vehicle_index, x.event_start_sample, x.lane, x.axle_count),
            (y.event_id, y.vehicle_index, y.event_start_sample, y.lane, y.axle_count),
            "{ctx}"
        );
        assert_eq!(x.is_group, y.is_group, "{ctx}");
        assert_eq!(x.axle_groups, y.axle_groups, "{ctx}");
        assert_eq!(x.flags, y.flags, "{ctx}");
        for (name, p, q) in [
            ("entry_time_s", x.entry_time_s, y.entry_time_s),
            ("speed_mps", x.speed_mps, y.speed_mps),
            ("accel_mps2", x.accel_mps2, y.accel_mps2),
            ("gvw_kn", x.gvw_kn, y.gvw_kn),
            ("residual", x.residual_rms_microstrain, y.residual_rms_microstrain),
            ("condition_number", x.condition_number, y.condition_number),
            ("cutoff_hz", x.cutoff_hz, y.cutoff_hz),
        ] {
            assert!(close(p, q, rel), "{ctx}: {name} {p} vs {q}");
        }
        assert!(close_all(&x.axle_offsets_m, &y.axle_offsets_m, rel), "{ctx}: offsets");
        assert!(close_all(&x.axle_weights_kn, &y.axle_weights_kn, rel), "{ctx}: weights");
    }
}
