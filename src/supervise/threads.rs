//! `--in-process`: the same stage loops as the processes (`bwim_stages::run_filter`,
//! `run_identify`, `run_weigh`), each on a thread of this process, over iceoryx2's
//! `ipc::Service` between threads of this process (see `type L` for why not `local::Service`), generic over the service kind as in
//! iceoryx2's own benchmarks; the source (replay of a native recording, or the simulator) on
//! a thread of its own publishes **raw** through `bwim_stages::source::RawSource` exactly as
//! the source processes do.
//!
//! Ports are neither `Send` nor `Sync`: every thread creates its own node and ports. The
//! threads inherit the supervisor's blocked signal mask; a SIGINT/SIGTERM reaches the
//! supervisor, which calls `bwim_bus::request_termination` (every loop of the process exits at
//! its next wake). A deadline (`--duration`) stops the source only, which then sends the end
//! of stream, so what is in flight drains. Each thread reports its CPU time
//! (`getrusage(RUSAGE_THREAD)`).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Sender, channel};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail};
use bwim_bus::iceoryx2::prelude::ipc;
use bwim_bus::{BusConfig, StageSettings};
use bwim_site::Site;
use bwim_stages::pacing::Pacer;
use bwim_stages::source::{RawSource, SourceSpec};

use super::monitor::{Monitor, Watch};
use super::{CpuTime, End, Outcome, Settings, Supervisor, Wake, cleanup};
use crate::cmd::run::{Plan, Report, Source, is_end_marker};

// In-process threads use `ipc::Service`, as the processes do. (`local::Service` was left in
// session 2 for stalls in about one run in three, then seen with `ipc::Service` too; their
// cause was the source thread leaving at its end of stream, see [`linger`]. `local::Service`
// was not tried again.)
type L = ipc::Service;

/// Names of the threads, by index (as in [`Wake::Thread`]).
const THREADS: [&str; 4] = ["weigh", "identify", "filter", "source"];

/// Runs the pipeline of `plan` in threads.
pub fn execute(plan: &Plan) -> Result<Report> {
    if !plan.external.is_empty() {
        bail!("--external needs the multi-process pipeline (drop --in-process)");
    }
    let mut sup = Supervisor::new(Settings::default())?;
    let watch = Watch {
        keep_records: plan.keep_records,
        raw: plan.watch_raw,
        events: false,
        status_every: plan.status_every,
        weighed_all: false,
    };
    let monitor = Monitor::start::<L>(&plan.bus, watch, is_end_marker, sup.sender())?;
    let stop_all = Arc::new(AtomicBool::new(false));
    let stop_source = Arc::new(AtomicBool::new(false));
    let flags = SourceFlags { stop: stop_source.clone(), abort: stop_all.clone() };
    let (ready_tx, ready_rx) = channel::<usize>();
    let mut handles = Vec::new();
    let mut source = None;
    for (i, stage) in THREADS.iter().enumerate().take(3) {
        handles.push(spawn_consumer(plan, i, stage, &stop_all, ready_tx.clone(), sup.sender())?);
    }
    let result = (|| -> Result<(Outcome, Duration)> {
        wait_ready(&mut sup, &ready_rx, 3)?;
        let started = Instant::now();
        source = Some(spawn_source(plan, flags, ready_tx.clone(), sup.sender())?);
        wait_ready(&mut sup, &ready_rx, 1)?;
        eprintln!("bwim run: pipeline running in-process (prefix {})", plan.bus.prefix);
        let deadline = plan.duration.map(|d| started + d);
        let mut outcome = wait_threads(&mut sup, deadline);
        if outcome == Outcome::Deadline {
            stop_source.store(true, Ordering::SeqCst);
            let drain = Instant::now() + Duration::from_secs(5);
            if sup.wait(End::Threads(4), Some(drain)) != Outcome::Finished {
                stop_all.store(true, Ordering::SeqCst);
            }
        }
        if matches!(outcome, Outcome::Failed(_)) {
            stop_all.store(true, Ordering::SeqCst);
            stop_source.store(true, Ordering::SeqCst);
        }
        if outcome == Outcome::Finished && sup.stop_signal().is_some() {
            outcome = Outcome::Stopped(sup.stop_signal().unwrap_or(libc::SIGTERM));
        }
        Ok((outcome, started.elapsed()))
    })();
    if result.is_err() {
        stop_all.store(true, Ordering::SeqCst);
        stop_source.store(true, Ordering::SeqCst);
    }
    for h in handles {
        let _ = h.join();
    }
    // The source thread keeps its publisher until its last reader, the monitor, is gone.
    let seen = monitor.finish();
    if let Some(h) = source {
        let _ = h.join();
    }
    let seen = seen?;
    let cpu = sup
        .thread_results()
        .iter()
        .filter_map(|(i, r)| r.as_ref().ok().map(|c| (THREADS[*i].to_string(), *c)))
        .collect();
    drop(sup);
    let cleaned = cleanup::after_run(&plan.bus);
    let (outcome, wall) = result?;
    Ok(Report {
        outcome,
        seen,
        cpu,
        wall,
        killed: Vec::new(),
        cleaned,
        restarts: Vec::new(),
        not_weighed: Vec::new(),
    })
}

/// [`Supervisor::wait`] for the four threads, failing as stalled when, once the source has
/// reported (at its end of stream), the process uses under 1 % of a core for 60 s: the stage
/// threads all wait for input that will not come. (Seen in one run in four before the source
/// thread kept its publisher after its end of stream, see [`linger`]: a reader lost the blocks
/// queued in a segment that was gone. Kept so that any stall fails the run, not hangs it.)
fn wait_threads(sup: &mut Supervisor, deadline: Option<Instant>) -> Outcome {
    const STALL: Duration = Duration::from_secs(60);
    let mut since: Option<(Instant, f64)> = None;
    loop {
        let step = Instant::now() + Duration::from_secs(1);
        let until = deadline.map_or(step, |d| d.min(step));
        match sup.wait(End::Threads(4), Some(until)) {
            Outcome::Deadline if deadline.is_none_or(|d| Instant::now() < d) => {}
            other => return other,
        }
        if !sup.thread_results().iter().any(|(i, _)| *i == 3) {
            continue; // the source still sends
        }
        let cpu = CpuTime::this_process().total_s();
        match since {
            // Idle: under 1 % of one core (the loops' timed wakes cost ~0.1 %).
            Some((t0, c0)) if cpu - c0 < 0.01 * t0.elapsed().as_secs_f64() => {
                if t0.elapsed() >= STALL {
                    let done: Vec<usize> = sup.thread_results().iter().map(|r| r.0).collect();
                    let waiting: Vec<&str> =
                        (0..3).filter(|i| !done.contains(i)).map(|i| THREADS[i]).collect();
                    return Outcome::Failed(format!(
                        "stalled: {} idle for {} s after the source ended (in-process; see \
                         supervise/threads.rs)",
                        waiting.join(", "),
                        STALL.as_secs()
                    ));
                }
            }
            _ => since = Some((Instant::now(), cpu)),
        }
    }
}

fn wait_ready(
    sup: &mut Supervisor,
    ready: &std::sync::mpsc::Receiver<usize>,
    n: usize,
) -> Result<()> {
    let mut got = 0;
    sup.wait_for(
        "the stage threads",
        Some(Duration::from_secs(30)),
        Duration::from_millis(20),
        || {
            while ready.try_recv().is_ok() {
                got += 1;
            }
            got >= n
        },
    )?;
    if let Some((i, Err(e))) = sup.thread_results().iter().find(|r| r.1.is_err()) {
        bail!("{} thread: {e}", THREADS[*i]);
    }
    Ok(())
}

fn report(tx: &Sender<Wake>, i: usize, r: Result<()>) {
    report_with(tx, i, r.map(|()| CpuTime::default()));
}

/// Reports thread `i`'s end: its own CPU time plus `r`'s, that of the threads it started.
fn report_with(tx: &Sender<Wake>, i: usize, r: Result<CpuTime>) {
    let r = r
        .map(|extra| {
            let own = CpuTime::this_thread();
            CpuTime { user_s: own.user_s + extra.user_s, system_s: own.system_s + extra.system_s }
        })
        .map_err(|e| format!("{e:#}"));
    let _ = tx.send(Wake::Thread(i, r));
}

fn spawn_consumer(
    plan: &Plan,
    i: usize,
    stage: &'static str,
    stop: &Arc<AtomicBool>,
    ready: Sender<usize>,
    tx: Sender<Wake>,
) -> Result<std::thread::JoinHandle<()>> {
    let (bus, site, records) = (plan.bus.clone(), plan.site.clone(), plan.records.clone());
    let settings = StageSettings { stop: Some(stop.clone()), ..StageSettings::default() };
    std::thread::Builder::new()
        .name(format!("bwim-{stage}"))
        .spawn(move || {
            let mut on_ready = || {
                let _ = ready.send(i);
            };
            // The CPU time of threads the stage starts itself (identify's workers), beside
            // this thread's own.
            let r: Result<CpuTime> = match stage {
                "filter" => {
                    bwim_stages::run_filter::<L>(&bus, &site, None, &settings, &mut on_ready)
                        .map(|_| CpuTime::default())
                        .map_err(anyhow::Error::from)
                }
                "identify" => bwim_stages::run_identify::<L>(
                    &bus,
                    &site,
                    Default::default(),
                    &settings,
                    &mut on_ready,
                )
                .map(|r| CpuTime { user_s: r.worker_cpu_s.0, system_s: r.worker_cpu_s.1 })
                .map_err(anyhow::Error::from),
                _ => {
                    let options = bwim_stages::WeighOptions { records, ..Default::default() };
                    bwim_stages::run_weigh::<L>(&bus, &site, &options, &settings, &mut on_ready)
                        .map_err(anyhow::Error::from)
                        .and_then(|r| {
                            if r.sink_failures > 0 {
                                Err(anyhow!("{} record writes failed", r.sink_failures))
                            } else {
                                Ok(CpuTime::default())
                            }
                        })
                }
            };
            report_with(&tx, i, r);
        })
        .with_context(|| format!("starting the {stage} thread"))
}

/// What the source thread is told.
struct SourceFlags {
    /// Stop sending (the deadline, or a failure): send the end of stream.
    stop: Arc<AtomicBool>,
    /// Every thread is told to stop: do not wait for the readers either.
    abort: Arc<AtomicBool>,
}

fn spawn_source(
    plan: &Plan,
    flags: SourceFlags,
    ready: Sender<usize>,
    tx: Sender<Wake>,
) -> Result<std::thread::JoinHandle<()>> {
    let (bus, site, source) = (plan.bus.clone(), plan.site.clone(), plan.source.clone());
    let (speed, block) = (plan.speed, plan.block_frames);
    std::thread::Builder::new()
        .name("bwim-source".into())
        .spawn(move || {
            let mut on_ready = || {
                let _ = ready.send(3);
            };
            let sent = match &source {
                Source::Replay(file) => {
                    replay(&bus, &site, file, speed, block, &flags, &mut on_ready)
                }
                Source::Sim { vehicles, seed, lead_in } => {
                    let o = SimOptions {
                        vehicles: *vehicles,
                        seed: *seed,
                        lead_in: *lead_in,
                        speed,
                        block,
                    };
                    sim(&bus, &site, &o, &flags, &mut on_ready)
                }
                Source::Stream { .. } => {
                    Err(anyhow!("--source stream needs the multi-process pipeline"))
                }
                Source::RawLog(_) => {
                    Err(anyhow!("a replay of the raw log needs the multi-process pipeline"))
                }
            };
            let (r, src) = match sent {
                Ok(src) => (Ok(()), src),
                Err(e) => (Err(e), None),
            };
            report(&tx, 3, r);
            if let Some(src) = src {
                linger(&src, &flags);
            }
        })
        .context("starting the source thread")
}

fn source_spec(name: &str, channels: usize, fs: f64) -> SourceSpec {
    SourceSpec {
        node_name: name.into(),
        stream_id: 0,
        channels,
        fs,
        first_sample: 0,
        wall0_ns: bwim_bus::clock::wall_clock_ns(),
        connect_grace: Duration::from_millis(500),
    }
}

/// Replays a native recording on raw (as `bwim-replay` does); gives back the source after its
/// end of stream (`None` when terminated before).
fn replay(
    bus: &BusConfig,
    site: &Site,
    file: &std::path::Path,
    speed: f64,
    block: Option<usize>,
    flags: &SourceFlags,
    ready: &mut dyn FnMut(),
) -> Result<Option<RawSource<L>>> {
    let rec = bwim_recording::MappedRecording::open(file).with_context(|| {
        format!("opening recording {} (in-process: native .bwim only)", file.display())
    })?;
    if rec.channels() != site.channels.len() || rec.sample_rate_hz() != site.sample_rate_hz {
        bail!(
            "recording {}: {} channels at {} Hz, the site has {} at {} Hz",
            file.display(),
            rec.channels(),
            rec.sample_rate_hz(),
            site.channels.len(),
            site.sample_rate_hz
        );
    }
    let c = rec.channels();
    let mut src = RawSource::<L>::new(bus, &source_spec("bwim-replay", c, rec.sample_rate_hz()))?;
    ready();
    let block = block.unwrap_or(if speed > 0.0 { 16 } else { 4096 }).max(1);
    let pacer = Pacer::new(0, rec.sample_rate_hz(), speed);
    let pace = (speed > 0.0).then_some(&pacer);
    for chunk in rec.samples().chunks(block * c) {
        if flags.stop.load(Ordering::SeqCst) {
            break;
        }
        if !src.pause(Duration::ZERO) {
            return Ok(None); // terminated
        }
        src.send_copy(chunk, pace, None);
    }
    src.end_of_stream()?;
    let r = src.report();
    if r.undelivered > 0 {
        eprintln!(
            "bwim run: replay: {} of {} raw blocks reached no subscriber",
            r.undelivered,
            r.blocks + 1
        );
    }
    Ok(Some(src))
}

/// What the simulated source streams.
struct SimOptions {
    vehicles: Option<u64>,
    seed: u64,
    lead_in: Option<f64>,
    speed: f64,
    block: Option<usize>,
}

/// Streams simulated traffic on raw as `bwim-acquire sim` does: its options and defaults
/// (noise, road, flow, lead-in), the same traffic and the same end of stream; gives back the
/// source as [`replay`] does.
fn sim(
    bus: &BusConfig,
    site: &Site,
    o: &SimOptions,
    flags: &SourceFlags,
    ready: &mut dyn FnMut(),
) -> Result<Option<RawSource<L>>> {
    use bwim_acquire::sim_source::{SimArgs, default_lead_in, sim_settings};
    use bwim_sim::traffic::{TrafficConfig, TrafficGenerator, VehicleSpec};
    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        a: SimArgs,
    }
    let mut argv = vec!["sim".to_string(), "--seed".into(), o.seed.to_string()];
    argv.extend(["--speed".into(), o.speed.to_string()]);
    if let Some(l) = o.lead_in {
        argv.extend(["--lead-in".into(), l.to_string()]);
    }
    let args = <Cli as clap::Parser>::try_parse_from(argv).context("sim options")?.a;
    let (vehicles, seed, speed, block) = (o.vehicles, o.seed, o.speed, o.block);
    let settings = sim_settings(&args)?;
    let lead_in = args.lead_in.unwrap_or_else(|| default_lead_in(site));
    let bridge = bwim_sim::BridgeModel::from_site(site).context("building the bridge model")?;
    let lanes: Vec<(u32, f64)> = site.lanes.iter().map(|l| (l.id, l.centre_y_m)).collect();
    let config =
        TrafficConfig { flow_veh_per_h: args.flow, start_s: lead_in, ..TrafficConfig::default() };
    let traffic =
        TrafficGenerator::new(config, &lanes, seed).map_err(|e| anyhow!("traffic: {}", e.0))?;
    let (mut simulation, total) = match vehicles {
        Some(n) => {
            let list: Vec<VehicleSpec> = traffic.take(n as usize).collect();
            let length = bridge.length_m();
            let end_s = list
                .iter()
                .filter_map(|v| v.time_at_m(length + v.truck.model().length_m()))
                .fold(0.0_f64, f64::max)
                + settings.tail_s;
            let s = bwim_sim::Simulation::new(&bridge, site, list.into_iter(), &settings)?;
            let frames = (end_s * s.fs_hz()).ceil() as u64;
            (s, Some(frames))
        }
        None => (bwim_sim::Simulation::new(&bridge, site, traffic, &settings)?, None),
    };
    let (fs, c) = (simulation.fs_hz(), simulation.channels());
    let mut src = RawSource::<L>::new(bus, &source_spec("bwim-acquire", c, fs))?;
    ready();
    let block = block.unwrap_or(if speed > 0.0 { 16 } else { 1024 }).max(1) as u64;
    let pacer = Pacer::new(0, fs, speed);
    let pace = (speed > 0.0).then_some(&pacer);
    loop {
        if !src.pause(Duration::ZERO) {
            return Ok(None);
        }
        let done = src.next_sample();
        let frames = match total {
            Some(t) if done >= t => break,
            Some(t) => (t - done).min(block),
            None => block,
        } as usize;
        if flags.stop.load(Ordering::SeqCst) {
            break;
        }
        src.send_with(frames, pace, None, |buf| {
            simulation.next_block(buf).map_err(|e| anyhow!("simulating: {e}"))
        })?;
    }
    src.end_of_stream()?;
    Ok(Some(src))
}

/// Keeps the source's ports after its end of stream until its readers (the filter thread,
/// the monitor) are gone, as the source processes do ([`bwim_stages::linger`]): a thread that
/// returned at once dropped its publisher, whose shared-memory segment went with it, and a
/// reader that had not mapped it yet lost every block still queued ("lost chunk" in
/// iceoryx2's log) and waited for ever; in 27 of 30 runs when only the filter read raw.
/// Gives up when every thread is told to stop.
fn linger(src: &RawSource<L>, flags: &SourceFlags) {
    src.linger_unless(bwim_stages::linger::DEFAULT_LINGER, || flags.abort.load(Ordering::SeqCst));
}
