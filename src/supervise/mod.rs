//! Supervision of the stage processes of `bwim run` and `bwim bench`.
//!
//! The life of a run:
//! 1. [`signals::block`] in `main` (SIGINT, SIGTERM, SIGCHLD are then taken by one thread and
//!    arrive as messages, [`Wake::Signal`]);
//! 2. [`Supervisor::start`] spawns the consumers, waits for each one's `READY <stage>` line
//!    (its ports exist and are connected), then the source likewise; a child that exits or
//!    stays silent before its READY fails the start, naming the stage;
//! 3. [`Supervisor::wait`] blocks (on a channel, no polling) until the end condition
//!    ([`End`]): the final stage exited, an external stage's stream ended, a deadline, a
//!    signal, or a failure (any child ending with a non-zero status);
//! 4. [`Supervisor::shutdown`] sends SIGTERM to what is still running, waits
//!    [`Settings::stop_timeout`], then SIGKILLs the rest and reaps everything;
//! 5. [`cleanup`] removes the iceoryx2 resources of the run's prefix (dead nodes through
//!    iceoryx2, then any file left in /dev/shm and /tmp/iceoryx2 once no live node remains).
//!
//! With [`Supervisor::restart_on_crash`], a consumer stage that dies (SIGKILL, panic, abort)
//! while the run goes on is started again with back-off ([`restart`]); the other stages keep
//! running (their ports never block on a dead peer: sends time out, waits are on events).
//!
//! [`latency`] turns the traces of the vehicle records into the latency table, [`monitor`]
//! subscribes to **vehicle** to count records and collect those traces for any weigher
//! (ours or an external one).

pub mod child;
pub mod cleanup;
pub mod latency;
pub mod monitor;
pub mod restart;
pub mod signals;
pub mod threads;

use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender, channel};
use std::time::{Duration, Instant};

use anyhow::{Result, bail};

pub use child::{ChildSpec, CpuTime, ExitInfo, Running};
pub use restart::Restart;
pub use signals::Signal;

/// What wakes the supervisor.
#[derive(Debug)]
pub enum Wake {
    /// A signal (see [`signals`]).
    Signal(Signal),
    /// Child `i` printed its READY line.
    Ready(usize),
    /// Child `i` closed its stdout (usually: it exited).
    Closed(usize),
    /// The stream ended as seen by someone other than a child (the vehicle monitor).
    StreamEnded(String),
    /// The stream broke as seen by the vehicle monitor (an external weigher gone before the
    /// end): the run fails with this reason.
    StreamBroken(String),
    /// A stage thread (in-process mode) returned: its index and result.
    Thread(usize, std::result::Result<CpuTime, String>),
}

/// Timeouts of the supervisor.
#[derive(Debug, Clone, Copy)]
pub struct Settings {
    /// Longest wait for a child's READY line.
    pub ready_timeout: Duration,
    /// Longest wait for children to exit after SIGTERM before SIGKILL.
    pub stop_timeout: Duration,
    /// Longest sleep without any message (a safety net: SIGCHLD normally wakes us).
    pub tick: Duration,
    /// Once a child has finished (the source, after its end of stream), the run fails as
    /// stalled if the children still running use under 1 % of a core together for this long:
    /// they all wait for input that will never come (e.g. a lost end of stream).
    /// `None` = never.
    pub stall_timeout: Option<Duration>,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            ready_timeout: Duration::from_secs(30),
            stop_timeout: Duration::from_secs(5),
            tick: Duration::from_millis(500),
            stall_timeout: Some(Duration::from_secs(60)),
        }
    }
}

/// Watches the CPU time of the children still running once one has finished.
#[derive(Debug, Default)]
struct StallWatch {
    since: Option<(Instant, f64)>,
}

impl StallWatch {
    /// Whether the live children have been idle for `timeout` (after a child finished).
    fn stalled(&mut self, children: &[Running], timeout: Duration) -> Option<String> {
        let finished = children.iter().any(|c| c.exit.is_some_and(|e| e.success()));
        let live: Vec<&Running> = children.iter().filter(|c| c.alive()).collect();
        if !finished || live.is_empty() {
            self.since = None;
            return None;
        }
        let cpu: f64 = live.iter().filter_map(|c| c.cpu_so_far()).map(|t| t.total_s()).sum();
        let now = Instant::now();
        match self.since {
            // Idle: under 1 % of one core (a stage loop's timed wakes cost ~0.1 %).
            Some((t0, c0)) if cpu - c0 < 0.01 * now.duration_since(t0).as_secs_f64() => {
                if now.duration_since(t0) >= timeout {
                    let names: Vec<&str> = live.iter().map(|c| c.spec.stage.as_str()).collect();
                    return Some(format!(
                        "stalled: {} idle for {:.0} s after the source ended (an end of \
                         stream lost upstream?)",
                        names.join(", "),
                        timeout.as_secs_f64()
                    ));
                }
            }
            _ => self.since = Some((now, cpu)),
        }
        None
    }
}

/// When [`Supervisor::wait`] returns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum End {
    /// When child `i` (the final stage) has exited successfully.
    Child(usize),
    /// When a [`Wake::StreamEnded`] arrives (an external final stage).
    External,
    /// When every thread reported [`Wake::Thread`] (in-process mode), `n` threads.
    Threads(usize),
}

/// Why [`Supervisor::wait`] returned.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Outcome {
    /// The end condition was met.
    Finished,
    /// SIGINT/SIGTERM arrived (the signal number).
    Stopped(i32),
    /// The deadline passed.
    Deadline,
    /// A child or thread failed (what happened).
    Failed(String),
}

/// Makes the spec of a restart from the spec of the child that crashed (e.g. adds the
/// arguments that let it take over), after whatever clean-up it needs.
pub type RespawnHook = Box<dyn FnMut(&ChildSpec) -> ChildSpec>;

/// What the supervisor restarts and how.
struct Restarts {
    policy: Restart,
    stages: Vec<String>,
    hook: RespawnHook,
    /// (crashed stage, stage to pause): while the first is down, the second is stopped
    /// (SIGSTOP) until the restart is READY (SIGCONT).
    pause: Vec<(String, String)>,
}

/// The supervisor: children, their messages and the stop request.
pub struct Supervisor {
    settings: Settings,
    tx: Sender<Wake>,
    rx: Receiver<Wake>,
    children: Vec<Running>,
    /// Per child index: its back-off and the ends of its earlier incarnations.
    backoff: Vec<restart::BackOff>,
    past: Vec<Vec<ExitInfo>>,
    /// Per child index: stopped by [`Supervisor::pause_while_restarting`].
    paused: Vec<bool>,
    restarts: Option<Restarts>,
    /// A restart gave up, or failed to start: why.
    restart_failure: Option<String>,
    /// Shutting down: nothing is restarted.
    stopping: bool,
    threads_done: Vec<(usize, std::result::Result<CpuTime, String>)>,
    stop: Option<i32>,
    stream_ended: Option<String>,
    stream_broken: Option<String>,
}

impl Supervisor {
    /// A supervisor whose signal thread forwards the signals blocked by [`signals::block`].
    pub fn new(settings: Settings) -> Result<Self> {
        let (tx, rx) = channel();
        let (sig_tx, sig_rx) = channel();
        signals::subscribe(sig_tx)?;
        let fwd = tx.clone();
        std::thread::Builder::new().name("bwim-sigfwd".into()).spawn(move || {
            for s in sig_rx {
                if fwd.send(Wake::Signal(s)).is_err() {
                    return;
                }
            }
        })?;
        Ok(Supervisor {
            settings,
            tx,
            rx,
            children: Vec::new(),
            backoff: Vec::new(),
            past: Vec::new(),
            paused: Vec::new(),
            restarts: None,
            restart_failure: None,
            stopping: false,
            threads_done: Vec::new(),
            // A signal that arrived before this supervisor existed still stops it.
            stop: signals::stop_received(),
            stream_ended: None,
            stream_broken: None,
        })
    }

    /// Where others (monitor, stage threads) send their messages.
    pub fn sender(&self) -> Sender<Wake> {
        self.tx.clone()
    }

    /// The children started so far (a restarted one: its latest incarnation).
    #[cfg(test)]
    pub fn children(&self) -> &[Running] {
        &self.children
    }

    /// Restarts the children of `stages` when they crash, as `policy` says; `hook` makes each
    /// restart's spec.
    pub fn restart_on_crash(&mut self, stages: &[&str], policy: Restart, hook: RespawnHook) {
        let stages = stages.iter().map(|s| (*s).to_string()).collect();
        self.restarts = Some(Restarts { policy, stages, hook, pause: Vec::new() });
    }

    /// While `crashed` is down and until its restart is READY, stop `paused` (SIGSTOP, then
    /// SIGCONT): a source that can wait then does not run on into a dead reader's queue.
    /// Needs [`Supervisor::restart_on_crash`] first.
    pub fn pause_while_restarting(&mut self, crashed: &str, paused: &str) {
        if let Some(r) = self.restarts.as_mut() {
            r.pause.push((crashed.to_string(), paused.to_string()));
        }
    }

    /// The stages to keep stopped now: those paired with a crashed stage not yet READY again.
    fn paused_stages(&self) -> Vec<String> {
        let Some(r) = &self.restarts else { return Vec::new() };
        r.pause
            .iter()
            .filter(|(crashed, _)| {
                self.children.iter().enumerate().any(|(i, c)| {
                    &c.spec.stage == crashed && (self.crashed(i) || (!c.ready && c.alive()))
                })
            })
            .map(|(_, p)| p.clone())
            .collect()
    }

    /// Stops or continues the paused stages as [`Supervisor::paused_stages`] says.
    fn apply_pauses(&mut self) {
        if self.restarts.as_ref().is_none_or(|r| r.pause.is_empty()) {
            return;
        }
        let want = if self.stopping { Vec::new() } else { self.paused_stages() };
        for i in 0..self.children.len() {
            let c = &self.children[i];
            let stop = want.contains(&c.spec.stage);
            if stop != self.paused[i] && c.alive() {
                c.signal(if stop { libc::SIGSTOP } else { libc::SIGCONT });
                if stop {
                    eprintln!("bwim: {} paused while a stage restarts", c.spec.stage);
                }
                self.paused[i] = stop;
            }
        }
    }

    /// Restarts so far, per stage that had any (stage, count).
    pub fn restart_counts(&self) -> Vec<(String, u32)> {
        self.children
            .iter()
            .zip(&self.backoff)
            .filter(|(_, b)| b.restarts > 0)
            .map(|(c, b)| (c.spec.stage.clone(), b.restarts))
            .collect()
    }

    /// CPU time per child, all its incarnations together (children that have ended).
    pub fn cpu_times(&self) -> Vec<(String, CpuTime)> {
        self.children
            .iter()
            .zip(&self.past)
            .filter_map(|(c, past)| {
                let mut t = c.exit.map(|e| e.cpu)?;
                for e in past {
                    t.user_s += e.cpu.user_s;
                    t.system_s += e.cpu.system_s;
                }
                Some((c.spec.stage.clone(), t))
            })
            .collect()
    }

    /// Whether child `i` is restartable and crashed (ended other than with exit 0).
    fn crashed(&self, i: usize) -> bool {
        let c = &self.children[i];
        !self.stopping
            && self.stop.is_none()
            && c.exit.is_some_and(|e| !e.success())
            && self.restarts.as_ref().is_some_and(|r| r.stages.contains(&c.spec.stage))
    }

    /// Schedules the restart of every newly crashed child and starts those that are due.
    fn restart_crashed(&mut self) {
        let now = Instant::now();
        for i in 0..self.children.len() {
            if !self.crashed(i) || self.restart_failure.is_some() {
                continue;
            }
            let Some(policy) = self.restarts.as_ref().map(|r| r.policy) else { return };
            let (c, b) = (&self.children[i], &mut self.backoff[i]);
            let Some(exit) = c.exit else { continue };
            if b.due.is_none() {
                match b.crashed(&policy, c.started, exit.at) {
                    Some(d) => eprintln!(
                        "bwim: {} {} (pid {}); restarting it in {:.1} s",
                        c.spec.stage,
                        exit.describe(),
                        c.pid,
                        d.as_secs_f64()
                    ),
                    None => {
                        self.restart_failure = Some(format!(
                            "{} crashed {} times in a row ({}); not restarted again",
                            c.spec.stage,
                            b.consecutive,
                            exit.describe()
                        ));
                        return;
                    }
                }
            }
            if b.due.is_some_and(|t| t <= now) {
                b.due = None;
                b.restarts += 1;
                let Some(r) = self.restarts.as_mut() else { return };
                let spec = (r.hook)(&self.children[i].spec);
                match Running::spawn(spec, i, self.tx.clone()) {
                    Ok(new) => {
                        let old = std::mem::replace(&mut self.children[i], new);
                        if let Some(e) = old.exit {
                            self.past[i].push(e);
                        }
                        eprintln!(
                            "bwim: {} restarted (pid {}, restart {})",
                            self.children[i].spec.stage,
                            self.children[i].pid,
                            self.backoff[i].restarts
                        );
                    }
                    Err(e) => {
                        self.restart_failure = Some(format!("restarting a stage: {e:#}"));
                        return;
                    }
                }
            }
        }
    }

    /// The earliest pending restart.
    fn next_restart(&self) -> Option<Instant> {
        self.backoff.iter().filter_map(|b| b.due).min()
    }

    /// The signal that asked us to stop, if any.
    pub fn stop_signal(&self) -> Option<i32> {
        self.stop
    }

    /// The results of the stage threads that have returned (index, CPU time or error).
    pub fn thread_results(&self) -> &[(usize, std::result::Result<CpuTime, String>)] {
        &self.threads_done
    }

    fn handle(&mut self, wake: Wake) {
        match wake {
            Wake::Signal(Signal::Stop(s)) => {
                if self.stop.is_none() {
                    eprintln!("bwim: {} received, stopping the pipeline", signals::name(s));
                    // Stage threads of this process (in-process mode) watch this flag.
                    bwim_bus::request_termination();
                }
                self.stop.get_or_insert(s);
            }
            Wake::Signal(Signal::Child) => {}
            Wake::Closed(i) => {
                if let Some(c) = self.children.get_mut(i) {
                    c.try_reap();
                }
            }
            Wake::Ready(i) => {
                if let Some(c) = self.children.get_mut(i) {
                    c.ready = true;
                }
            }
            Wake::StreamEnded(why) => {
                self.stream_ended.get_or_insert(why);
            }
            Wake::StreamBroken(why) => {
                self.stream_broken.get_or_insert(why);
            }
            Wake::Thread(i, r) => self.threads_done.push((i, r)),
        }
        for c in &mut self.children {
            c.try_reap();
        }
    }

    /// Blocks for the next message until `until` (or a tick), then handles it and everything
    /// else pending.
    fn pump(&mut self, until: Option<Instant>) {
        let until = match (until, self.next_restart()) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        let timeout = until
            .map_or(self.settings.tick, |t| t.saturating_duration_since(Instant::now()))
            .min(self.settings.tick);
        match self.rx.recv_timeout(timeout) {
            Ok(w) => self.handle(w),
            Err(RecvTimeoutError::Timeout | RecvTimeoutError::Disconnected) => {}
        }
        while let Ok(w) = self.rx.try_recv() {
            self.handle(w);
        }
        for c in &mut self.children {
            c.try_reap();
        }
        self.restart_crashed();
        self.apply_pauses();
    }

    /// A failed child, described.
    fn failure(&self) -> Option<String> {
        if let Some((i, Err(e))) = self.threads_done.iter().find(|t| t.1.is_err()) {
            return Some(format!("stage thread {i} failed: {e}"));
        }
        if let Some(f) = self.restart_failure.as_ref().or(self.stream_broken.as_ref()) {
            return Some(f.clone());
        }
        self.children.iter().enumerate().find_map(|(i, c)| {
            let e = c.exit?;
            if self.crashed(i) {
                return None; // restarted (or about to be)
            }
            // Exit 0 is never a failure (a short stream may end before its READY was read).
            if e.success() {
                None
            } else if !c.ready {
                Some(format!("{} exited before it was ready ({})", c.spec.stage, e.describe()))
            } else {
                Some(format!("{} failed ({})", c.spec.stage, e.describe()))
            }
        })
    }

    /// Starts `specs` all at once and waits until each has printed its READY line. Returns
    /// their indices.
    pub fn start(&mut self, specs: Vec<ChildSpec>) -> Result<Vec<usize>> {
        let mut started = Vec::new();
        for spec in specs {
            let i = self.children.len();
            self.children.push(Running::spawn(spec, i, self.tx.clone())?);
            self.backoff.push(restart::BackOff::default());
            self.past.push(Vec::new());
            self.paused.push(false);
            started.push(i);
        }
        let deadline = Instant::now() + self.settings.ready_timeout;
        loop {
            if let Some(s) = self.stop {
                bail!("stopped by {} while starting the stages", signals::name(s));
            }
            if let Some(f) = self.failure() {
                bail!("{f}");
            }
            if started.iter().all(|&i| self.children[i].ready) {
                return Ok(started);
            }
            if Instant::now() >= deadline {
                let waiting: Vec<&str> = started
                    .iter()
                    .map(|&i| &self.children[i])
                    .filter(|c| !c.ready)
                    .map(|c| c.spec.stage.as_str())
                    .collect();
                bail!(
                    "no READY line from {} within {:.0} s",
                    waiting.join(", "),
                    self.settings.ready_timeout.as_secs_f64()
                );
            }
            self.pump(Some(deadline));
        }
    }

    /// Waits until `ready()` holds (checked at every message and every `poll`), a signal, a
    /// failed child or `timeout`; `what` names the condition in errors.
    pub fn wait_for(
        &mut self,
        what: &str,
        timeout: Option<Duration>,
        poll: Duration,
        mut ready: impl FnMut() -> bool,
    ) -> Result<()> {
        let deadline = timeout.map(|t| Instant::now() + t);
        loop {
            if let Some(s) = self.stop {
                bail!("stopped by {} while waiting for {what}", signals::name(s));
            }
            if let Some(f) = self.failure() {
                bail!("{f}");
            }
            if ready() {
                return Ok(());
            }
            if deadline.is_some_and(|d| Instant::now() >= d) {
                bail!("timed out waiting for {what}");
            }
            let next = Instant::now() + poll;
            self.pump(Some(deadline.map_or(next, |d| d.min(next))));
        }
    }

    /// Waits for `end`, a signal, a failure, a stall ([`Settings::stall_timeout`]) or
    /// `deadline`.
    pub fn wait(&mut self, end: End, deadline: Option<Instant>) -> Outcome {
        let mut stall = StallWatch::default();
        loop {
            if let Some(t) = self.settings.stall_timeout
                && let Some(why) = stall.stalled(&self.children, t)
            {
                return Outcome::Failed(why);
            }
            match end {
                End::Child(i) => {
                    if let Some(e) = self.children.get(i).and_then(|c| c.exit)
                        && e.success()
                    {
                        return Outcome::Finished;
                    }
                }
                End::External => {
                    if self.stream_ended.is_some() {
                        return Outcome::Finished;
                    }
                }
                End::Threads(n) => {
                    if let Some((i, Err(e))) = self.threads_done.iter().find(|t| t.1.is_err()) {
                        return Outcome::Failed(format!("stage thread {i}: {e}"));
                    }
                    if self.threads_done.len() >= n {
                        return Outcome::Finished;
                    }
                }
            }
            if let Some(f) = self.failure() {
                return Outcome::Failed(f);
            }
            if let Some(s) = self.stop {
                return Outcome::Stopped(s);
            }
            if deadline.is_some_and(|d| Instant::now() >= d) {
                return Outcome::Deadline;
            }
            self.pump(deadline);
        }
    }

    /// Sends `sig` to every child still running whose stage is in `stages` (all if empty).
    pub fn signal(&self, stages: &[&str], sig: i32) {
        for c in &self.children {
            if stages.is_empty() || stages.contains(&c.spec.stage.as_str()) {
                c.signal(sig);
            }
        }
    }

    /// Waits up to `timeout` until no child is running.
    pub fn wait_exit(&mut self, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        loop {
            if self.children.iter().all(|c| !c.alive()) {
                return true;
            }
            if Instant::now() >= deadline {
                return false;
            }
            self.pump(Some(deadline));
        }
    }

    /// Stops every child still running: SIGTERM, then SIGKILL after
    /// [`Settings::stop_timeout`]; reaps them all. Returns the stages that had to be killed.
    pub fn shutdown(&mut self) -> Vec<String> {
        self.stopping = true;
        for b in &mut self.backoff {
            b.due = None;
        }
        self.apply_pauses(); // a stopped child would not act on SIGTERM
        self.signal(&[], libc::SIGTERM);
        if self.wait_exit(self.settings.stop_timeout) {
            return Vec::new();
        }
        let killed: Vec<String> =
            self.children.iter().filter(|c| c.alive()).map(|c| c.spec.stage.clone()).collect();
        for name in &killed {
            eprintln!("bwim: {name} did not stop within the timeout: SIGKILL");
        }
        self.signal(&[], libc::SIGKILL);
        // A SIGKILLed child is reaped almost at once; bound the wait all the same.
        self.wait_exit(Duration::from_secs(5));
        killed
    }
}

impl Drop for Supervisor {
    fn drop(&mut self) {
        if self.children.iter().any(Running::alive) {
            self.shutdown();
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn sh(stage: &str, script: &str) -> ChildSpec {
        ChildSpec {
            stage: stage.into(),
            program: "/bin/sh".into(),
            args: vec!["-c".into(), script.into()],
        }
    }

    fn quick() -> Settings {
        Settings {
            ready_timeout: Duration::from_secs(10),
            stop_timeout: Duration::from_secs(5),
            tick: Duration::from_millis(50),
            stall_timeout: None,
        }
    }

    #[test]
    fn ready_handshake_then_final_child_exit_finishes() {
        let mut s = Supervisor::new(quick()).unwrap();
        let ids = s
            .start(vec![
                sh("a", "echo READY a; exec sleep 30"),
                sh("b", "echo READY b; sleep 0.2; exit 0"),
            ])
            .unwrap();
        assert_eq!(s.wait(End::Child(ids[1]), None), Outcome::Finished);
        assert!(s.children()[0].alive());
        assert!(s.shutdown().is_empty(), "sleep stops on SIGTERM");
        let a = s.children()[0].exit.unwrap();
        assert_eq!(a.signal, Some(libc::SIGTERM));
        assert!(!a.success());
    }

    #[test]
    fn a_child_exiting_before_ready_fails_the_start_naming_it() {
        let mut s = Supervisor::new(quick()).unwrap();
        let e = s.start(vec![sh("filter", "echo oops; exit 3")]).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("filter") && msg.contains("exit code 3"), "{msg}");
    }

    #[test]
    fn a_failing_stage_ends_the_wait_with_a_failure() {
        let mut s = Supervisor::new(quick()).unwrap();
        let ids = s
            .start(vec![
                sh("weigh", "echo READY weigh; exec sleep 30"),
                sh("identify", "echo READY identify; sleep 0.1; exit 2"),
            ])
            .unwrap();
        match s.wait(End::Child(ids[0]), None) {
            Outcome::Failed(m) => assert!(m.contains("identify") && m.contains("exit code 2")),
            other => panic!("expected a failure, got {other:?}"),
        }
        s.shutdown();
        assert!(s.children().iter().all(|c| !c.alive()));
    }

    fn fast_restarts() -> Restart {
        Restart {
            first_delay: Duration::from_millis(50),
            max_delay: Duration::from_millis(200),
            healthy_after: Duration::from_secs(30),
            max_consecutive: 3,
        }
    }

    #[test]
    fn a_crashed_stage_is_restarted_with_the_hook_spec_and_the_run_goes_on() {
        let mut s = Supervisor::new(quick()).unwrap();
        // The first incarnation SIGKILLs itself; the restart (the hook's spec) finishes
        // normally.
        let ids = s
            .start(vec![
                sh("weigh", "echo READY weigh; sleep 0.1; kill -9 $$"),
                sh("identify", "echo READY identify; exec sleep 30"),
            ])
            .unwrap();
        let hook: RespawnHook = Box::new(|spec: &ChildSpec| {
            assert_eq!(spec.stage, "weigh");
            sh("weigh", "echo READY weigh; sleep 0.1; exit 0")
        });
        s.restart_on_crash(&["weigh"], fast_restarts(), hook);
        let t0 = Instant::now();
        assert_eq!(s.wait(End::Child(ids[0]), None), Outcome::Finished);
        assert!(t0.elapsed() < Duration::from_secs(5), "{:?}", t0.elapsed());
        assert_eq!(s.restart_counts(), vec![("weigh".to_string(), 1)]);
        assert!(s.children()[1].alive(), "the other stage kept running");
        s.shutdown();
        assert_eq!(s.cpu_times().len(), 2);
    }

    #[test]
    fn a_stage_that_crashes_every_time_is_given_up() {
        let mut s = Supervisor::new(quick()).unwrap();
        let ids = s.start(vec![sh("filter", "echo READY filter; sleep 0.2; exit 7")]).unwrap();
        let hook: RespawnHook = Box::new(|spec: &ChildSpec| spec.clone());
        s.restart_on_crash(&["filter"], fast_restarts(), hook);
        match s.wait(End::Child(ids[0]), Some(Instant::now() + Duration::from_secs(20))) {
            Outcome::Failed(m) => {
                assert!(m.contains("filter crashed 3 times in a row"), "{m}");
                assert!(m.contains("exit code 7"), "{m}");
            }
            other => panic!("expected a failure, got {other:?}"),
        }
        assert_eq!(s.restart_counts(), vec![("filter".to_string(), 3)]);
    }

    #[test]
    fn a_stage_not_named_restartable_still_fails_the_run() {
        let mut s = Supervisor::new(quick()).unwrap();
        let ids = s
            .start(vec![
                sh("weigh", "echo READY weigh; exec sleep 30"),
                sh("acquire", "echo READY acquire; sleep 0.1; kill -9 $$"),
            ])
            .unwrap();
        let hook: RespawnHook = Box::new(|spec: &ChildSpec| spec.clone());
        s.restart_on_crash(&["weigh"], fast_restarts(), hook);
        match s.wait(End::Child(ids[0]), None) {
            Outcome::Failed(m) => assert!(m.contains("acquire") && m.contains("SIGKILL"), "{m}"),
            other => panic!("expected a failure, got {other:?}"),
        }
        s.shutdown();
    }

    #[test]
    fn a_child_ignoring_sigterm_is_killed() {
        let settings = Settings { stop_timeout: Duration::from_millis(300), ..quick() };
        let mut s = Supervisor::new(settings).unwrap();
        s.start(vec![sh(
            "stubborn",
            "trap '' TERM; echo READY stubborn; while :; do sleep 1; done",
        )])
        .unwrap();
        assert_eq!(s.shutdown(), vec!["stubborn".to_string()]);
        assert_eq!(s.children()[0].exit.unwrap().signal, Some(libc::SIGKILL));
    }

    #[test]
    fn deadline_and_missing_ready_are_reported() {
        let mut s =
            Supervisor::new(Settings { ready_timeout: Duration::from_millis(200), ..quick() })
                .unwrap();
        let e = s.start(vec![sh("mute", "exec sleep 30")]).unwrap_err();
        assert!(e.to_string().contains("no READY line from mute"), "{e}");
        s.shutdown();
        let mut s = Supervisor::new(quick()).unwrap();
        let ids = s.start(vec![sh("x", "echo READY x; exec sleep 30")]).unwrap();
        let t = Instant::now() + Duration::from_millis(100);
        assert_eq!(s.wait(End::Child(ids[0]), Some(t)), Outcome::Deadline);
    }

    #[test]
    fn idle_stages_after_the_source_ended_are_a_stall() {
        let settings = Settings { stall_timeout: Some(Duration::from_millis(300)), ..quick() };
        let mut s = Supervisor::new(settings).unwrap();
        let ids = s
            .start(vec![
                sh("weigh", "echo READY weigh; exec sleep 30"),
                sh("acquire", "echo READY acquire; exit 0"),
            ])
            .unwrap();
        match s.wait(End::Child(ids[0]), None) {
            Outcome::Failed(m) => assert!(m.contains("stalled: weigh"), "{m}"),
            other => panic!("expected a stall, got {other:?}"),
        }
        s.shutdown();
    }

    #[test]
    fn cpu_time_of_a_busy_child_is_measured() {
        let mut s = Supervisor::new(quick()).unwrap();
        let ids = s
            .start(vec![sh(
                "busy",
                "echo READY busy; i=0; while [ $i -lt 200000 ]; do i=$((i+1)); done",
            )])
            .unwrap();
        assert_eq!(s.wait(End::Child(ids[0]), None), Outcome::Finished);
        let cpu = s.children()[0].exit.unwrap().cpu;
        assert!(cpu.total_s() > 0.0, "{cpu:?}");
    }
}
