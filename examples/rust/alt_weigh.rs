//! `bwim-alt-weigh`: an alternative weighing stage, as its own process, that takes the place of
//! `bwim-weigh` (`bwim run --external weigh`). It speaks only the bus contract
//! (`bus/CONTRACT.md`): it subscribes to **event** and **axles**, joins them by event id, and
//! publishes **vehicle** records, with the end-of-stream marker at the end.
//!
//! The method is the *area method* for the gross weight, not Moses: for a vehicle crossing at
//! speed v, the lane's weighing signal (the sum of the lane's weighing channels, µε) is
//! ε(t) = Σ_a W_a · IL(v·(t − t_a)), so its time integral is ∫ε dt = GVW · A / v, with
//! A = ∫IL(x) dx (µε·m per kN) the area under the lane's influence line. Hence
//! GVW = v · ∫ε dt / A (kN). Axle weights are not estimated (0), and an event with several
//! vehicles shares its integral among them in proportion to their axle counts, flagged
//! `MULTIPLE_PRESENCE | WEIGHT_UNRELIABLE`. The event window is the baseline-removed raw
//! strain (see the contract), which is what the integral needs: the low-pass would not change
//! the area.
//!
//! Usage: `bwim-alt-weigh --site SITE.toml --prefix PREFIX`; prints `READY weigh` once its
//! ports exist; exits 0 on SIGINT/SIGTERM, or after the end of stream once its readers have
//! left (its records live in its shared memory until they are read).

use std::collections::HashMap;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use bwim_bus::iceoryx2::prelude::ipc;
use bwim_bus::linger::linger_after_end;
use bwim_bus::{
    AxlesRecord, BusConfig, EventHeader, Flow, Stage, StageSettings, Trace, VehicleRecord,
    axle_flags, clock, event_flags, on_sample, run_stage, services, vehicle_flags,
};
use bwim_site::Site;
use clap::Parser;

/// An alternative weighing stage (area method) on the bwim bus.
#[derive(Debug, Parser)]
#[command(name = "bwim-alt-weigh")]
struct Args {
    /// The site file (its influence-line file is read too).
    #[arg(long)]
    site: PathBuf,
    /// iceoryx2 prefix of the pipeline to join.
    #[arg(long, default_value = "bwim_")]
    prefix: String,
    /// Exit right after the end of stream instead of waiting for the readers to leave, as a
    /// careless plugged-in stage would (its unread records are then lost): for the test that
    /// `bwim run` still ends promptly.
    #[arg(long, hide = true)]
    no_linger: bool,
    /// Abort (as a crash would: no end of stream, no lingering) once this many vehicle
    /// records are sent: for the test that `bwim run` reports a weigher gone mid-stream.
    #[arg(long, hide = true)]
    abort_after: Option<u64>,
}

/// Per lane: the channel indices of its weighing signal and the area of its influence line.
struct LaneModel {
    lane: u32,
    channels: Vec<usize>,
    area: f64,
}

fn lane_models(site: &Site) -> Result<Vec<LaneModel>> {
    let mut out = Vec::new();
    for lane in &site.lanes {
        let channels = lane
            .weigh_channels
            .iter()
            .map(|n| {
                site.channel_index(n).with_context(|| format!("lane {}: no channel {n}", lane.id))
            })
            .collect::<Result<Vec<_>>>()?;
        let il = site
            .weigh
            .influence_lines
            .iter()
            .find(|l| l.lane == lane.id && l.channel.is_none())
            .with_context(|| format!("lane {}: no weighing influence line", lane.id))?;
        let area: f64 = il.microstrain_per_kn.iter().sum::<f64>() * il.dx_m;
        if !(area.is_finite() && area > 0.0) {
            bail!("lane {}: influence line area {area} is not positive", lane.id);
        }
        out.push(LaneModel { lane: lane.id, channels, area });
    }
    Ok(out)
}

/// What is kept of an event until its axles are complete.
struct EventSums {
    /// Per lane model: ∫ weighing signal dt (µε·s).
    integrals: Vec<f64>,
    trace: Trace,
}

struct Join {
    lanes: Vec<LaneModel>,
    events: HashMap<u64, EventSums>,
    axles: HashMap<u64, Vec<AxlesRecord>>,
    events_ended: bool,
    axles_ended: bool,
    vehicles: u64,
}

impl Join {
    fn on_event(&mut self, h: &EventHeader, values: &[f32]) {
        if h.flags & event_flags::END_OF_STREAM != 0 {
            self.events_ended = true;
            return;
        }
        let n = h.samples as usize;
        let dt = 1.0 / h.sample_rate_hz;
        let integrals = self
            .lanes
            .iter()
            .map(|l| {
                l.channels
                    .iter()
                    .filter_map(|&c| values.get(c * n..(c + 1) * n))
                    .map(|ch| ch.iter().map(|&v| f64::from(v)).sum::<f64>() * dt)
                    .sum()
            })
            .collect();
        self.events.insert(h.event_id, EventSums { integrals, trace: h.trace });
    }

    fn on_axles(&mut self, a: &AxlesRecord) {
        if a.flags & axle_flags::END_OF_STREAM != 0 {
            self.axles_ended = true;
            return;
        }
        self.axles.entry(a.event_id).or_default().push(*a);
    }

    /// Weighs every event whose event and last axles record are both there.
    fn ready(&mut self) -> Vec<VehicleRecord> {
        let complete: Vec<u64> = self
            .axles
            .iter()
            .filter(|(id, recs)| {
                self.events.contains_key(id)
                    && recs.iter().any(|r| r.flags & axle_flags::LAST_OF_EVENT != 0)
            })
            .map(|(id, _)| *id)
            .collect();
        let mut out = Vec::new();
        let t_join = clock::monotonic_ns();
        for id in complete {
            let (Some(ev), Some(recs)) = (self.events.remove(&id), self.axles.remove(&id)) else {
                continue;
            };
            let vehicles: Vec<&AxlesRecord> =
                recs.iter().filter(|r| r.flags & axle_flags::NO_VEHICLE == 0).collect();
            let total_axles: u32 = vehicles.iter().map(|v| v.axle_count.max(1)).sum();
            for v in &vehicles {
                let mut r = VehicleRecord::from_axles(v);
                let lane = self.lanes.iter().position(|l| l.lane == v.lane);
                match lane {
                    Some(li) => {
                        let gvw = v.speed_m_s.abs() * ev.integrals[li] / self.lanes[li].area;
                        if vehicles.len() == 1 {
                            r.gvw_kn = gvw;
                        } else {
                            r.gvw_kn =
                                gvw * f64::from(v.axle_count.max(1)) / f64::from(total_axles);
                            r.flags |=
                                vehicle_flags::MULTIPLE_PRESENCE | vehicle_flags::WEIGHT_UNRELIABLE;
                        }
                    }
                    None => r.flags |= vehicle_flags::WEIGHT_UNRELIABLE,
                }
                r.trace.merge(&ev.trace);
                // In: the join became complete (event and last axles record both here).
                r.trace.set_in(Stage::Weigh, t_join);
                out.push(r);
            }
        }
        out
    }

    fn ended(&self) -> bool {
        self.events_ended && self.axles_ended
    }
}

fn run(args: &Args) -> Result<()> {
    let site = bwim_site::load(&args.site)
        .with_context(|| format!("reading site {}", args.site.display()))?;
    let bus = BusConfig::with_prefix(args.prefix.clone());
    let node = bus.node::<ipc::Service>("bwim-alt-weigh")?;
    let ev = services::event(&node, &bus)?;
    let ax = services::axles(&node, &bus)?;
    let ve = services::vehicle(&node, &bus)?;
    let events = ev.subscriber()?;
    let axles = ax.subscriber()?;
    events.update_connections()?;
    axles.update_connections()?;
    let output = ve.publisher()?;
    let join = std::cell::RefCell::new(Join {
        lanes: lane_models(&site)?,
        events: HashMap::new(),
        axles: HashMap::new(),
        events_ended: false,
        axles_ended: false,
        vehicles: 0,
    });
    println!("READY weigh");
    let publish = |j: &mut Join| -> Flow {
        for mut r in j.ready() {
            r.trace.stamp_out(Stage::Weigh);
            if let Err(e) = output.send(&r) {
                eprintln!("bwim-alt-weigh: sending a vehicle record: {e}");
            }
            j.vehicles += 1;
            if args.abort_after.is_some_and(|n| j.vehicles >= n) {
                eprintln!("bwim-alt-weigh: aborting after {} vehicles (--abort-after)", j.vehicles);
                std::process::abort();
            }
        }
        if j.ended() { Flow::Stop } else { Flow::Continue }
    };
    let exit = {
        let mut on_event = on_sample(&events, |s| {
            let mut j = join.borrow_mut();
            j.on_event(s.user_header(), s.payload());
            publish(&mut j)
        });
        let mut on_axles = on_sample(&axles, |s| {
            let mut j = join.borrow_mut();
            j.on_axles(s.payload());
            publish(&mut j)
        });
        run_stage(&mut [&mut on_event, &mut on_axles], &StageSettings::default())?
    };
    let j = join.into_inner();
    if j.ended() {
        let end = VehicleRecord { flags: vehicle_flags::END_OF_STREAM, ..Default::default() };
        output.send(&end)?;
        // The records live in this publisher's shared memory: stay until every reader (the
        // `bwim run` monitor, a recorder) has taken them and left, as every bwim stage does
        // (`bus/CONTRACT.md`, "End of stream"); leaving at once loses them.
        if !args.no_linger {
            linger_after_end(&node, || ve.subscriber_count(), || output.serve_history());
        }
    }
    eprintln!(
        "bwim-alt-weigh: {exit:?}: {} vehicles; {} events and {} axle sets left unjoined",
        j.vehicles,
        j.events.len(),
        j.axles.len()
    );
    Ok(())
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bwim-alt-weigh: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
