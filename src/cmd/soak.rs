//! `bwim soak`: hours of simulated traffic through the multi-process pipeline as fast as it
//! goes, killing a random stage now and then, and the books at the end.
//!
//! The traffic is `bwim run --source sim`'s (the acquire simulator's generator, same seed,
//! flow and lead-in), so the soak knows every vehicle that went in without a truth file: it
//! regenerates the list here. Every `--kill-every` seconds (wall clock, ±50 % at random) a
//! thread SIGKILLs one of filter, identify and weigh, chosen at random; `bwim run`'s supervisor
//! restarts it ([`crate::supervise::restart`]). The same thread samples every stage's memory
//! (`VmRSS`, `VmHWM` in `/proc/<pid>/status`) every few seconds.
//!
//! At the end, each true vehicle is either *matched* (a vehicle record in its lane whose first
//! axle passes the lane's gauges within 2 s of the vehicle's, the `bwim eval` rule of
//! `bwim::eval::matching`: a record read fast or slow is extrapolated back to the entrance
//! with its own speed, so its entry time is off where its passage at the gauges is not),
//! *merged* (its front axle reaches the bridge while the axles of a record of its lane do:
//! two vehicles read as one, its axles in that record), *in a gap* (its crossing overlaps a
//! gap record's span, ± the detector's margins), or *missed* (so `vehicles_in = matched +
//! merged + in_gap + missed` by construction; what counts is `missed` against a run of the
//! same traffic without kills).
//! Missed vehicles are the identification's misses (vehicles merged into a neighbour's event),
//! which a clean run of the same traffic has too: compare with `--kill-every 0`.
//! Memory growth per stage is that of its longest-lived process (a restarted stage starts
//! afresh), over its samples after `--warm-up` (one every 2 s): the median of the last quarter
//! of them against the median of the first quarter (`*_start_kb`, `*_end_kb`). A leak moves
//! the whole level; a backlog (events queued in a slow stage, a heap not yet trimmed) moves a
//! few samples, and so swung the first-against-last figure (identify's private memory +62 %
//! and −30 % in two 6 h soaks of one build). With fewer than eight samples, the first and the
//! last. `rss_growth_pct` is the largest over the stages. `VmRSS` counts the touched pages of
//! iceoryx2's shared segments too (`RssShmem`, bounded by the QoS, and growing as a
//! publisher's pool is first used); `anon_growth_pct` is the growth of private memory alone
//! (`RssAnon`: the heap, where a leak would show).
//! Shared-memory files of the run's prefix left after it are counted.
//!
//! The acquire simulator writes the raw log (in the run directory, removed at the end unless
//! `--keep-raw-log`): a restarted filter reads from it what its killed predecessor had not
//! searched. Flat out (`--speed 0`) the source is paused while a stage restarts.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use bwim_bus::{VehicleRecord, vehicle_flags};
use bwim_sim::traffic::{TrafficConfig, VehicleSpec};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use serde_json::{Value, json};

use super::run::{self, Plan, Source};
use crate::supervise;
use bwim::eval::matching::{LaneGeometry, MATCH_S};

/// Options of `bwim soak`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Simulated hours of traffic (300 vehicles per hour per lane).
    #[arg(long, default_value_t = 24.0)]
    pub hours: f64,
    /// Kill a random stage (filter, identify or weigh) about every this many wall-clock
    /// seconds (±50 %); 0 = never.
    #[arg(long, default_value_t = 120.0)]
    pub kill_every: f64,
    /// Seed of the traffic and of the kills.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Pace: 0 = as fast as the pipeline goes, 1 = real time.
    #[arg(long, default_value_t = 0.0)]
    pub speed: f64,
    /// Memory is sampled from this long (s) after a stage process started.
    #[arg(long, default_value_t = 30.0)]
    pub warm_up: f64,
    /// Site file; default: the built-in simulated bridge.
    #[arg(long)]
    pub site: Option<PathBuf>,
    /// Write the records here too (.jsonl, .csv or .sqlite); a new file (the sinks append,
    /// and the records are read against this soak's truth).
    #[arg(long)]
    pub records: Vec<PathBuf>,
    /// Write the figures here (JSON).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the true vehicles here (JSON lines, `bwim_sim::traffic::VehicleSpec`), to compare
    /// with the records.
    #[arg(long)]
    pub truth: Option<PathBuf>,
    /// iceoryx2 prefix (default: unique).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Directory for the site files, the latency file and the raw log.
    #[arg(long)]
    pub run_dir: Option<PathBuf>,
    /// Write no raw log (a restarted filter then cannot catch up from it: what its dead
    /// predecessor had queued is a gap).
    #[arg(long)]
    pub no_raw_log: bool,
    /// Keep the raw log after the soak (default: removed, it holds the whole soak).
    #[arg(long)]
    pub keep_raw_log: bool,
}

/// The consumer stages the soak kills.
const TARGETS: [&str; 3] = super::run::CONSUMER_STAGES;

/// Pids of the live processes running `bwim-<stage>` with `--prefix prefix`.
fn stage_pids(stage: &str, prefix: &str) -> Vec<i32> {
    let exe = format!("bwim-{stage}");
    let Ok(dir) = std::fs::read_dir("/proc") else { return Vec::new() };
    let mut out = Vec::new();
    for e in dir.flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<i32>() else { continue };
        let Ok(cmd) = std::fs::read(format!("/proc/{pid}/cmdline")) else { continue };
        let mut args = cmd.split(|b| *b == 0);
        let is_stage = args.next().is_some_and(|a| a.ends_with(exe.as_bytes()));
        if is_stage && args.any(|a| a == prefix.as_bytes()) {
            out.push(pid);
        }
    }
    out
}

/// Memory of a process now (kB, from `/proc/<pid>/status`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
struct MemoryNow {
    /// `VmRSS`: resident, of every kind.
    rss: u64,
    /// `VmHWM`: the peak of `VmRSS`.
    hwm: u64,
    /// `RssAnon`: resident private memory (heap, stacks): where a leak shows.
    anon: u64,
    /// `RssShmem`: resident shared memory (iceoryx2's segments, bounded by the QoS).
    shmem: u64,
}

/// The memory of process `pid` now.
fn memory_kb(pid: i32) -> Option<MemoryNow> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let field = |name: &str| {
        status
            .lines()
            .find_map(|l| l.strip_prefix(name))
            .and_then(|v| v.split_whitespace().next())
            .and_then(|v| v.parse::<u64>().ok())
    };
    Some(MemoryNow {
        rss: field("VmRSS:")?,
        hwm: field("VmHWM:")?,
        anon: field("RssAnon:").unwrap_or(0),
        shmem: field("RssShmem:").unwrap_or(0),
    })
}

/// Memory of one process of a stage.
#[derive(Debug, Clone)]
struct ProcessMemory {
    started: Instant,
    /// The samples after the warm-up, oldest first.
    samples: Vec<MemoryNow>,
    peak_kb: u64,
    last_seen: Instant,
}

/// The level of a memory figure at the start and at the end of `samples` (kB): the medians of
/// their first and last quarters (the first and last samples when there are fewer than eight).
fn start_end_kb(samples: &[MemoryNow], kb: fn(&MemoryNow) -> u64) -> Option<(u64, u64)> {
    let median = |part: &[MemoryNow]| {
        let mut v: Vec<u64> = part.iter().map(kb).collect();
        v.sort_unstable();
        v.get(v.len() / 2).copied()
    };
    match samples.len() {
        0 => None,
        n if n < 8 => Some((kb(&samples[0]), kb(&samples[n - 1]))),
        n => Some((median(&samples[..n / 4])?, median(&samples[n - n / 4..])?)),
    }
}

/// Growth (%) from `start` to `end`; `None` from 0.
fn growth_pct((start, end): (u64, u64)) -> Option<f64> {
    (start > 0).then(|| (end as f64 - start as f64) / start as f64 * 100.0)
}

/// What the chaos thread did and saw.
#[derive(Debug, Default)]
struct Chaos {
    kills: BTreeMap<String, u64>,
    memory: BTreeMap<String, BTreeMap<i32, ProcessMemory>>,
}

fn chaos(prefix: &str, kill_every: f64, warm_up: Duration, seed: u64, stop: &AtomicBool) -> Chaos {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_c4a0_5000_0001);
    let mut c = Chaos::default();
    let next_kill = |rng: &mut ChaCha8Rng| {
        (kill_every > 0.0).then(|| {
            Instant::now() + Duration::from_secs_f64(kill_every * rng.random_range(0.5..1.5))
        })
    };
    let mut kill_at = next_kill(&mut rng);
    let mut sampled = Instant::now() - Duration::from_secs(60);
    while !stop.load(Ordering::SeqCst) {
        std::thread::sleep(Duration::from_millis(100));
        let now = Instant::now();
        if now.duration_since(sampled) >= Duration::from_secs(2) {
            sampled = now;
            for stage in TARGETS {
                for pid in stage_pids(stage, prefix) {
                    let Some(mem) = memory_kb(pid) else { continue };
                    let m = c.memory.entry(stage.into()).or_default().entry(pid).or_insert(
                        ProcessMemory {
                            started: now,
                            samples: Vec::new(),
                            peak_kb: mem.hwm,
                            last_seen: now,
                        },
                    );
                    if now.duration_since(m.started) >= warm_up {
                        m.samples.push(mem);
                    }
                    m.peak_kb = m.peak_kb.max(mem.hwm);
                    m.last_seen = now;
                }
            }
        }
        if kill_at.is_some_and(|t| now >= t) {
            let stage = TARGETS[rng.random_range(0..TARGETS.len())];
            let pids = stage_pids(stage, prefix);
            for &pid in &pids {
                // SAFETY: kill has no memory effects; the pid runs a stage of this soak.
                unsafe {
                    libc::kill(pid, libc::SIGKILL);
                }
            }
            if !pids.is_empty() {
                eprintln!("bwim soak: SIGKILL to {stage} (pid {pids:?})");
                *c.kills.entry(stage.into()).or_default() += 1;
            }
            kill_at = next_kill(&mut rng);
        }
    }
    c
}

/// The vehicles `bwim-acquire sim --vehicles N --seed SEED` streams for `hours` of traffic.
fn traffic(site: &bwim_site::Site, seed: u64, hours: f64) -> Result<Vec<VehicleSpec>> {
    use bwim_acquire::sim_source;
    let lead_in = sim_source::default_lead_in(site);
    let flow = TrafficConfig::default().flow_veh_per_h;
    let end = lead_in + hours * 3600.0;
    Ok(sim_source::traffic(site, flow, seed, lead_in)?
        .take_while(|v| v.entry_time_s < end)
        .collect())
}

/// How the true vehicles came out.
#[derive(Debug, Default)]
struct Books {
    matched: usize,
    /// Not matched, but its front axle reaches the bridge while the axles of a record of its
    /// lane do (two vehicles read as one: its axles are in that record).
    merged: usize,
    in_gap: usize,
    /// Indices (into the truth) of the missed vehicles.
    missed_ids: Vec<usize>,
    /// The phantom records (lane, time, axles, speed, GVW, class, flags), for the JSON.
    phantom_list: Vec<Value>,
    /// Phantom records with no doubt bit ([`vehicle_flags::is_doubtful`]): a wrong vehicle
    /// reported as sound.
    phantoms_unflagged: usize,
}

/// A merged vehicle's front axle is taken to be inside a record's axles from this long (s)
/// after the record's first axle to this long after its last.
const MERGE_SLACK_S: f64 = 0.5;

/// Matches the true vehicles to the vehicle records (same lane, passages at the lane's gauges
/// within [`MATCH_S`], the nearest, each record once) and to the gap spans (a crossing
/// overlapping a gap ± `margin_s`).
fn books(
    truth: &[VehicleSpec],
    lanes: &LaneGeometry,
    length_m: f64,
    records: &[VehicleRecord],
    margin_s: f64,
) -> Books {
    // Passage at the lane's gauges; at the entry time for a record without a usable speed
    // (or a vehicle that stops before the gauges), whose passage is NaN.
    let at_gauges = |lane: u32, entry: f64, v: f64, a: f64| {
        let p = lanes.passage_s(lane, entry, v, a);
        if p.is_finite() { p } else { entry }
    };
    let mut vehicles: Vec<(f64, &VehicleRecord)> = records
        .iter()
        .filter(|r| r.flags & (vehicle_flags::GAP | vehicle_flags::EVENT_DONE) == 0)
        .map(|r| (at_gauges(r.lane, r.t0_s, r.speed_m_s, r.accel_m_s2), r))
        .collect();
    vehicles.sort_by(|a, b| a.0.total_cmp(&b.0));
    let gaps: Vec<(f64, f64)> = records
        .iter()
        .filter(|r| r.flags & vehicle_flags::GAP != 0)
        .map(|r| (r.t0_s - margin_s, r.axle_times_s[0] + margin_s))
        .collect();
    let mut used = vec![false; vehicles.len()];
    let mut b = Books::default();
    for (k, t) in truth.iter().enumerate() {
        let at = at_gauges(t.lane, t.entry_time_s, t.speed_mps, t.accel_mps2);
        let lo = vehicles.partition_point(|(p, _)| *p < at - MATCH_S);
        let best = (lo..vehicles.len())
            .take_while(|&i| vehicles[i].0 <= at + MATCH_S)
            .filter(|&i| !used[i] && vehicles[i].1.lane == t.lane)
            .min_by(|&i, &j| {
                let d = |k: usize| (vehicles[k].0 - at).abs();
                d(i).total_cmp(&d(j))
            });
        if let Some(i) = best {
            used[i] = true;
            b.matched += 1;
            continue;
        }
        let inside = |r: &&VehicleRecord| {
            let n = (r.axle_count as usize).clamp(1, r.axle_times_s.len());
            r.lane == t.lane
                && t.entry_time_s > r.t0_s + MERGE_SLACK_S
                && t.entry_time_s <= r.t0_s + r.axle_times_s[n - 1] + MERGE_SLACK_S
        };
        if vehicles.iter().any(|(_, r)| inside(r)) {
            b.merged += 1;
            continue;
        }
        let exit = t.time_at_m(length_m + t.truck.model().length_m()).unwrap_or(t.entry_time_s);
        if gaps.iter().any(|&(a, z)| t.entry_time_s < z && exit > a) {
            b.in_gap += 1;
        } else {
            b.missed_ids.push(k);
        }
    }
    let phantoms: Vec<&VehicleRecord> =
        vehicles.iter().zip(&used).filter(|(_, u)| !**u).map(|((_, r), _)| *r).collect();
    b.phantoms_unflagged = phantoms.iter().filter(|r| !vehicle_flags::is_doubtful(r.flags)).count();
    b.phantom_list = phantoms
        .iter()
        .map(|r| {
            json!({"lane": r.lane, "t0_s": r.t0_s, "axles": r.axle_count,
                   "speed_mps": r.speed_m_s, "gvw_kn": r.gvw_kn, "class": r.class_code,
                   "flags": r.flags, "doubtful": vehicle_flags::is_doubtful(r.flags)})
        })
        .collect();
    b
}

/// Runs `bwim soak`.
pub fn run(args: &Args) -> Result<()> {
    if !(args.hours.is_finite() && args.hours > 0.0) {
        bail!("--hours must be > 0, got {}", args.hours);
    }
    if !(args.kill_every.is_finite() && args.kill_every >= 0.0) {
        bail!("--kill-every must be ≥ 0 s (0 = never), got {}", args.kill_every);
    }
    if !(args.warm_up.is_finite() && args.warm_up >= 0.0) {
        bail!("--warm-up must be ≥ 0 s, got {}", args.warm_up);
    }
    // The record sinks append (a site's log); a soak's records are read against its truth, so
    // two soaks in one file would not match it.
    if let Some(p) = args.records.iter().find(|p| p.exists()) {
        bail!(
            "--records {}: the file exists, and the sinks append to it; give a new file, or \
             remove it first",
            p.display()
        );
    }
    supervise::signals::block().context("blocking signals")?;
    run::quiet_iceoryx();
    let prefix = args.prefix.clone().unwrap_or_else(|| format!("bws{}_", std::process::id()));
    let run_dir = args.run_dir.clone().unwrap_or_else(|| {
        std::env::temp_dir().join(format!("bwim-soak-{}", prefix.trim_end_matches('_')))
    });
    std::fs::create_dir_all(&run_dir)
        .with_context(|| format!("creating run directory {}", run_dir.display()))?;
    let (site_file, site) = run::site_for_stages(args.site.as_deref(), &run_dir)?;
    let truth = traffic(&site, args.seed, args.hours)?;
    if truth.is_empty() {
        bail!("{} h of traffic hold no vehicle", args.hours);
    }
    if let Some(path) = &args.truth {
        let mut text = String::new();
        for v in &truth {
            text += &serde_json::to_string(v).context("serialising a true vehicle")?;
            text.push('\n');
        }
        std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
    }
    let length_m = bwim_sim::BridgeModel::from_site(&site).context("bridge model")?.length_m();
    let source = Source::Sim { vehicles: Some(truth.len() as u64), seed: args.seed, lead_in: None };
    eprintln!(
        "bwim soak: {} vehicles, {:.1} h of traffic, a random stage killed about every {} s",
        truth.len(),
        args.hours,
        args.kill_every
    );
    let plan = Plan {
        site_file,
        site: site.clone(),
        bus: run::bus_for(&source, args.speed, prefix.clone()),
        source,
        speed: args.speed,
        block_frames: None,
        records: args.records.clone(),
        external: Vec::new(),
        external_timeout: Duration::from_secs(10),
        duration: None,
        in_process: false,
        keep_records: true,
        watch_raw: true,
        raw_log: (!args.no_raw_log).then(|| run_dir.join("bwim-raw")),
        bin_dir: run::bin_dir()?,
        restart: Some(supervise::Restart::default()),
        stage_args: Vec::new(),
        status_every: None,
    };
    let stop = Arc::new(AtomicBool::new(false));
    let thread = {
        let (prefix, stop) = (prefix.clone(), stop.clone());
        let (every, warm_up, seed) =
            (args.kill_every, Duration::from_secs_f64(args.warm_up), args.seed);
        std::thread::Builder::new()
            .name("bwim-soak-chaos".into())
            .spawn(move || chaos(&prefix, every, warm_up, seed, &stop))
            .context("starting the chaos thread")?
    };
    let t0 = Instant::now();
    let report = run::execute(&plan);
    stop.store(true, Ordering::SeqCst);
    let chaos = thread.join().map_err(|_| anyhow::anyhow!("the chaos thread panicked"))?;
    if let Some(dir) = plan.raw_log.as_ref().filter(|_| !args.keep_raw_log)
        && let Err(e) = std::fs::remove_dir_all(dir)
    {
        eprintln!("bwim soak: could not remove the raw log {}: {e}", dir.display());
    }
    // A run directory of its own making holds only the site files now: it goes too.
    if args.run_dir.is_none()
        && !args.keep_raw_log
        && let Err(e) = std::fs::remove_dir_all(&run_dir)
    {
        eprintln!("bwim soak: could not remove {}: {e}", run_dir.display());
    }
    let report = report?;
    let wall = t0.elapsed().as_secs_f64();
    let shm_left = bwim_bus::leftovers::find(&prefix).len();
    let margin = site.detection.pre_trigger_s.max(site.detection.post_trigger_s) + 1.0;
    let b = books(&truth, &LaneGeometry::of(&site), length_m, &report.seen.records, margin);
    let figures = summary(args, &truth, &report, &chaos, &b, wall, shm_left);
    println!("{}", serde_json::to_string_pretty(&figures).context("serialising the figures")?);
    if let Some(path) = &args.json {
        std::fs::write(path, serde_json::to_string_pretty(&figures)? + "\n")
            .with_context(|| format!("writing {}", path.display()))?;
    }
    match report.outcome {
        supervise::Outcome::Failed(why) => bail!("the pipeline failed: {why}"),
        _ => Ok(()),
    }
}

fn summary(
    args: &Args,
    truth: &[VehicleSpec],
    report: &run::Report,
    chaos: &Chaos,
    b: &Books,
    wall: f64,
    shm_left: usize,
) -> Value {
    let seen = &report.seen;
    let reasons: BTreeMap<&str, u64> =
        seen.gap_reasons.iter().map(|(&code, &n)| (super::run::gap_reason_name(code), n)).collect();
    let mut memory = serde_json::Map::new();
    let mut growth_max: Option<f64> = None;
    let mut anon_max: Option<f64> = None;
    for (stage, procs) in &chaos.memory {
        let longest = procs
            .values()
            .filter(|m| !m.samples.is_empty())
            .max_by_key(|m| m.last_seen.duration_since(m.started));
        let peak = procs.values().map(|m| m.peak_kb).max().unwrap_or(0);
        let level = |kb: fn(&MemoryNow) -> u64| longest.and_then(|m| start_end_kb(&m.samples, kb));
        let (rss, anon, shmem) = (level(|m| m.rss), level(|m| m.anon), level(|m| m.shmem));
        let (growth, anon_growth) = (rss.and_then(growth_pct), anon.and_then(growth_pct));
        let larger = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) => Some(a.max(b)),
            (a, b) => a.or(b),
        };
        growth_max = larger(growth_max, growth);
        anon_max = larger(anon_max, anon_growth);
        memory.insert(
            stage.clone(),
            json!({
                "processes": procs.len(),
                "rss_start_kb": rss.map(|r| r.0),
                "rss_end_kb": rss.map(|r| r.1),
                "peak_rss_kb": peak,
                "rss_growth_pct": growth,
                "anon_start_kb": anon.map(|r| r.0),
                "anon_end_kb": anon.map(|r| r.1),
                "anon_growth_pct": anon_growth,
                "shmem_end_kb": shmem.map(|r| r.1),
                "samples": longest.map(|m| m.samples.len()),
                "longest_process_s": longest.map(|m| m.last_seen.duration_since(m.started).as_secs_f64()),
            }),
        );
    }
    let signal_s =
        if seen.raw_rate_hz > 0.0 { seen.raw_frames as f64 / seen.raw_rate_hz } else { 0.0 };
    json!({
        "hours": args.hours,
        "seed": args.seed,
        "kill_every_s": args.kill_every,
        "outcome": format!("{:?}", report.outcome),
        "wall_s": wall,
        "signal_s": signal_s,
        "x_realtime": if wall > 0.0 { signal_s / wall } else { 0.0 },
        "vehicles_in": truth.len(),
        "records_out": seen.vehicles,
        "gaps": seen.gap_records,
        "gap_reasons": reasons,
        "events_not_weighed_found_at_end": report.not_weighed.len(),
        "events_done_without_vehicle": seen.events_done,
        "matched": b.matched,
        "merged": b.merged,
        "in_gap": b.in_gap,
        "missed": b.missed_ids.len(),
        "phantom_records": b.phantom_list.len(),
        // A wrong vehicle must carry a flag: the phantoms that do not.
        "phantoms_unflagged": b.phantoms_unflagged,
        "missed_vehicles": b.missed_ids.iter().map(|&k| {
            let t = &truth[k];
            json!({"id": t.id, "truck": t.truck.name(), "lane": t.lane, "lateral_y_m": t.lateral_y_m,
                   "speed_mps": t.speed_mps, "accel_mps2": t.accel_mps2, "entry_time_s": t.entry_time_s})
        }).collect::<Vec<_>>(),
        "phantom_list": b.phantom_list,
        "kills": chaos.kills,
        "restarts": report.restarts.iter().cloned().collect::<BTreeMap<String, u32>>(),
        "memory": memory,
        "rss_growth_pct": growth_max,
        "anon_growth_pct": anon_max,
        "shm_files_left": shm_left,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use bwim_sim::vehicle::TruckKind;

    fn spec(entry: f64, lane: u32) -> VehicleSpec {
        VehicleSpec {
            id: 0,
            truck: TruckKind::TwoAxle,
            lane,
            lateral_y_m: 0.0,
            speed_mps: 20.0,
            accel_mps2: 0.0,
            entry_time_s: entry,
        }
    }

    fn record(t0: f64, lane: u32, flags: u32, end: f64) -> VehicleRecord {
        let mut r = VehicleRecord { t0_s: t0, lane, flags, ..VehicleRecord::default() };
        r.axle_times_s[0] = end;
        r
    }

    /// A vehicle record whose axles pass `times` s after `t0`.
    fn axles(t0: f64, lane: u32, times: &[f64]) -> VehicleRecord {
        let mut r = record(t0, lane, 0, 0.0);
        r.axle_count = times.len() as u32;
        r.axle_times_s[..times.len()].copy_from_slice(times);
        r
    }

    /// The built-in site's two lanes, matched at their entrances.
    fn at_entrance() -> LaneGeometry {
        LaneGeometry::centres(&[2.125, 6.375])
    }

    /// matched, merged, in gap, missed, phantoms.
    fn counts(b: &Books) -> (usize, usize, usize, usize, usize) {
        (b.matched, b.merged, b.in_gap, b.missed_ids.len(), b.phantom_list.len())
    }

    #[test]
    fn memory_growth_is_that_of_the_level_not_of_a_backlog_at_either_end() {
        let at = |rss: u64| MemoryNow { rss, ..MemoryNow::default() };
        // A flat 100 MB with backlogs of 180 MB, one of them at the very end.
        let mut flat: Vec<MemoryNow> =
            (0..40).map(|i| at(if i % 7 == 3 { 180 } else { 100 })).collect();
        flat.push(at(180));
        let level = start_end_kb(&flat, |m| m.rss).expect("a level");
        assert_eq!(level, (100, 100));
        assert_eq!(growth_pct(level), Some(0.0));
        // A leak of 1 MB per sample moves both quarters' medians.
        let leak: Vec<MemoryNow> = (0..40).map(|i| at(100 + i)).collect();
        let (s, e) = start_end_kb(&leak, |m| m.rss).expect("a level");
        assert!(e - s >= 25, "{s} -> {e}");
        // Few samples: the first and the last.
        assert_eq!(start_end_kb(&[at(10), at(30), at(20)], |m| m.rss), Some((10, 20)));
        assert_eq!(start_end_kb(&[], |m| m.rss), None);
        assert_eq!(growth_pct((0, 5)), None);
    }

    #[test]
    fn every_true_vehicle_is_matched_in_a_gap_or_missed_once() {
        let truth = [spec(10.0, 1), spec(10.5, 2), spec(50.0, 1), spec(90.0, 1), spec(200.0, 2)];
        let records = [
            record(10.2, 1, 0, 0.0),
            record(10.4, 2, 0, 0.0),
            // The same vehicle twice: one match, one phantom.
            record(199.5, 2, 0, 0.0),
            record(200.3, 2, 0, 0.0),
            // A gap from 45 to 48 s: the vehicle entering at 50 s is still on the bridge
            // within the margin; the one at 90 s is missed.
            record(45.0, 0, vehicle_flags::GAP, 48.0),
            record(300.0, 0, vehicle_flags::EVENT_DONE, 0.0),
        ];
        let b = books(&truth, &at_entrance(), 30.0, &records, 3.0);
        assert_eq!(counts(&b), (3, 0, 1, 1, 1));
        assert_eq!(b.missed_ids, [3]);
        assert_eq!(b.phantom_list[0]["t0_s"], 199.5);
        assert_eq!(b.phantom_list[0]["doubtful"], false, "a phantom without a flag is counted");
        assert_eq!(b.phantoms_unflagged, 1);
        // A phantom with a doubt bit (a poor fit) is a flagged one.
        let mut flagged = records.to_vec();
        flagged[2].flags = vehicle_flags::POOR_FIT;
        let b = books(&truth, &at_entrance(), 30.0, &flagged, 3.0);
        assert_eq!((b.phantom_list.len(), b.phantoms_unflagged), (1, 0));
    }

    #[test]
    fn a_follower_inside_its_leaders_record_is_merged_not_missed() {
        // One 6-axle record for trucks entering at 10 s and 10.9 s (axles up to 1.3 s after
        // the first); a truck at 13 s in the same lane and one at 10.9 s in the other lane
        // are not in it.
        let truth = [spec(10.0, 1), spec(10.9, 1), spec(13.0, 1), spec(10.9, 2)];
        let records = [axles(10.0, 1, &[0.0, 0.3, 0.6, 0.9, 1.1, 1.3])];
        let b = books(&truth, &at_entrance(), 30.0, &records, 3.0);
        assert_eq!(counts(&b), (1, 1, 0, 2, 0));
        assert_eq!(b.missed_ids, [2, 3]);
    }

    #[test]
    fn records_are_matched_where_the_gauges_see_them() {
        // Lane 1's gauges 11 m from its entrance. The truck enters at 10 s at 20 m/s and
        // passes them at 10.55 s. Its record, read at 16 m/s, passes them at 10.56 s, so its
        // entry extrapolated back comes 0.13 s early; a slow phantom entering 0.01 s from the
        // truck passes the gauges 0.54 s late.
        let lanes = LaneGeometry { centres_m: vec![2.125, 6.375], sections_m: vec![(1, 11.0)] };
        let truth = [spec(10.0, 1)];
        let mut truck = record(10.56 - 11.0 / 16.0, 1, 0, 0.0);
        truck.speed_m_s = 16.0;
        let mut phantom = record(9.99, 1, 0, 0.0);
        phantom.speed_m_s = 10.0;
        let records = [phantom, truck];
        let b = books(&truth, &lanes, 30.0, &records, 3.0);
        assert_eq!(counts(&b), (1, 0, 0, 0, 1));
        assert_eq!(b.phantom_list[0]["t0_s"], 9.99, "the phantom is the one left over");
        // Matched at the entrance instead, the phantom takes the truck's place.
        let b = books(&truth, &at_entrance(), 30.0, &records, 3.0);
        assert_eq!(b.phantom_list[0]["t0_s"], truck.t0_s);
    }
}
