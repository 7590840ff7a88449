//! One supervised child process: spawning, the `READY <stage>` handshake on its stdout, and
//! reaping with its CPU time.
//!
//! A child's stdout is read by a thread of its own: the first line `READY <stage>` is the
//! handshake (the stage's ports exist and are connected, see the process CLI contract in
//! `bus/CONTRACT.md` and `src/cmd/run.rs`); any other line is copied to our stderr with the
//! stage name in front. Its stderr (logs, progress bars) is inherited.
//!
//! Children start with an empty signal mask (the supervisor's blocked signals are not
//! inherited: `std::process::Command` does not reset the mask).
//! Children stay in the supervisor's process group (Ctrl-C on a terminal reaches every stage
//! at once, and a test that kills the group kills all), and each asks the kernel to send it
//! SIGTERM should the supervisor die first (`PR_SET_PDEATHSIG`), so no stage outlives a
//! SIGKILLed supervisor. Children are reaped with `wait4`, which also returns their CPU time.

use std::ffi::OsString;
use std::io::{BufRead, BufReader};
use std::os::unix::process::CommandExt;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::mpsc::Sender;
use std::time::Instant;

use anyhow::{Context, Result};

use super::Wake;

/// What to start.
#[derive(Debug, Clone)]
pub struct ChildSpec {
    /// Stage name (`filter`, `weigh`, …): the handshake line is `READY <stage>`.
    pub stage: String,
    /// The executable.
    pub program: PathBuf,
    /// Its arguments.
    pub args: Vec<OsString>,
}

impl ChildSpec {
    /// The command line, for messages.
    pub fn command_line(&self) -> String {
        let mut s = self.program.display().to_string();
        for a in &self.args {
            s.push(' ');
            s.push_str(&a.to_string_lossy());
        }
        s
    }
}

/// CPU time of a process (s).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CpuTime {
    /// User time (s).
    pub user_s: f64,
    /// System time (s).
    pub system_s: f64,
}

impl CpuTime {
    /// User plus system time (s).
    pub fn total_s(&self) -> f64 {
        self.user_s + self.system_s
    }

    fn from_rusage(r: &libc::rusage) -> Self {
        let (user_s, system_s) = bwim_stages::cpu::rusage_seconds(r);
        CpuTime { user_s, system_s }
    }

    /// The CPU time of this process so far, all threads (`getrusage(RUSAGE_SELF)`).
    pub fn this_process() -> Self {
        // SAFETY: a zeroed `rusage` is a valid value for `getrusage` to overwrite.
        let mut r: libc::rusage = unsafe { core::mem::zeroed() };
        // SAFETY: `r` is a valid, writable `rusage`.
        let rc = unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut r) };
        if rc == 0 { Self::from_rusage(&r) } else { Self::default() }
    }

    /// The CPU time of the calling thread so far (`getrusage(RUSAGE_THREAD)`).
    pub fn this_thread() -> Self {
        let (user_s, system_s) = bwim_stages::cpu::this_thread();
        CpuTime { user_s, system_s }
    }
}

/// How a child ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExitInfo {
    /// Exit code, if it exited.
    pub code: Option<i32>,
    /// The signal that killed it, if one did.
    pub signal: Option<i32>,
    /// Its CPU time.
    pub cpu: CpuTime,
    /// When it was reaped.
    pub at: Instant,
}

impl ExitInfo {
    /// Exited with code 0.
    pub fn success(&self) -> bool {
        self.code == Some(0)
    }

    /// "exit code 3", "killed by SIGKILL".
    pub fn describe(&self) -> String {
        match (self.code, self.signal) {
            (Some(c), _) => format!("exit code {c}"),
            (None, Some(s)) => format!("killed by {}", super::signals::name(s)),
            (None, None) => "ended".into(),
        }
    }
}

/// A started child.
#[derive(Debug)]
pub struct Running {
    /// The spec it was started from.
    pub spec: ChildSpec,
    /// Its process id.
    pub pid: u32,
    /// It printed its READY line.
    pub ready: bool,
    /// Set once reaped.
    pub exit: Option<ExitInfo>,
    /// When it was started.
    pub started: Instant,
    /// Kept so its pipes live as long as the child (never waited on through std: see
    /// [`Running::try_reap`]).
    _child: std::process::Child,
}

impl Running {
    /// Starts `spec`; its stdout lines go to `tx` as [`Wake::Ready`] / are echoed, tagged with
    /// `index`.
    pub fn spawn(spec: ChildSpec, index: usize, tx: Sender<Wake>) -> Result<Self> {
        let mut cmd = Command::new(&spec.program);
        cmd.args(&spec.args).stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::inherit());
        // SAFETY: the closure runs in the child between fork and exec and only calls the
        // async-signal-safe `sigemptyset`, `pthread_sigmask`, `prctl`, `getppid` and `_exit` on
        // a local signal set; it touches no memory of the parent.
        unsafe {
            let parent = std::process::id();
            cmd.pre_exec(move || {
                // The supervisor blocks SIGINT/SIGTERM/SIGCHLD (see `signals`); a child starts
                // with none blocked.
                let mut empty: libc::sigset_t = core::mem::zeroed();
                libc::sigemptyset(&mut empty);
                libc::pthread_sigmask(libc::SIG_SETMASK, &empty, core::ptr::null_mut());
                libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM as libc::c_ulong, 0, 0, 0);
                // The supervisor may have died before the prctl: then nobody would signal us.
                if libc::getppid() as u32 != parent {
                    libc::_exit(1);
                }
                Ok(())
            });
        }
        let mut child = cmd
            .spawn()
            .with_context(|| format!("starting {} ({})", spec.stage, spec.command_line()))?;
        let pid = child.id();
        let stdout = child.stdout.take().context("child stdout was not captured")?;
        let stage = spec.stage.clone();
        std::thread::Builder::new()
            .name(format!("bwim-out-{stage}"))
            .spawn(move || read_stdout(stdout, &stage, index, &tx))
            .context("starting a stdout reader thread")?;
        Ok(Running { spec, pid, ready: false, exit: None, started: Instant::now(), _child: child })
    }

    /// Still running (not reaped).
    pub fn alive(&self) -> bool {
        self.exit.is_none()
    }

    /// Reaps the child if it has ended (`wait4` with `WNOHANG`); returns whether it has.
    pub fn try_reap(&mut self) -> bool {
        if self.exit.is_some() {
            return true;
        }
        let Ok(pid) = libc::pid_t::try_from(self.pid) else { return false };
        let mut status: libc::c_int = 0;
        // SAFETY: a zeroed `rusage` is a valid value for `wait4` to overwrite.
        let mut usage: libc::rusage = unsafe { core::mem::zeroed() };
        // SAFETY: `pid` is our own unreaped child; `status` and `usage` are valid out-pointers.
        let rc = unsafe { libc::wait4(pid, &mut status, libc::WNOHANG, &mut usage) };
        if rc != pid {
            return false;
        }
        let (code, signal) = if libc::WIFEXITED(status) {
            (Some(libc::WEXITSTATUS(status)), None)
        } else if libc::WIFSIGNALED(status) {
            (None, Some(libc::WTERMSIG(status)))
        } else {
            return false; // stopped or continued: still there
        };
        self.exit =
            Some(ExitInfo { code, signal, cpu: CpuTime::from_rusage(&usage), at: Instant::now() });
        true
    }

    /// CPU time used so far (from `/proc/<pid>/stat`; `None` once reaped or unreadable).
    pub fn cpu_so_far(&self) -> Option<CpuTime> {
        if self.exit.is_some() {
            return None;
        }
        let stat = std::fs::read_to_string(format!("/proc/{}/stat", self.pid)).ok()?;
        // Fields after the command name (which may contain spaces) follow the last ')'.
        let f: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
        // SAFETY: sysconf has no memory effects.
        let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) }.max(1) as f64;
        let ticks = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok());
        // utime and stime are fields 14 and 15 of the line, 12 and 13 after the ')'.
        Some(CpuTime { user_s: ticks(11)? / hz, system_s: ticks(12)? / hz })
    }

    /// Sends `sig` if the child has not been reaped (so its pid cannot have been reused).
    pub fn signal(&self, sig: i32) {
        if self.exit.is_none() {
            super::signals::send(self.pid, sig);
        }
    }
}

fn read_stdout(stdout: std::process::ChildStdout, stage: &str, index: usize, tx: &Sender<Wake>) {
    let expected = format!("READY {stage}");
    let mut ready = false;
    for line in BufReader::new(stdout).lines() {
        let Ok(line) = line else { break };
        if !ready && line.trim() == expected {
            ready = true;
            if tx.send(Wake::Ready(index)).is_err() {
                return;
            }
        } else {
            eprintln!("[{stage}] {line}");
        }
    }
    let _ = tx.send(Wake::Closed(index));
}
