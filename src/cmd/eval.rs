//! `bwim eval`: the accuracy table over the paper's matrix (see `bwim::eval`).

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::{Context as _, Result, bail};
use bwim::eval::cases::{Loading, Matrix};
use bwim::eval::{report, run};
use bwim_sim::BridgeModel;
use bwim_sim::road::RoadClass;
use bwim_sim::vehicle::TruckKind;

/// Options of `bwim eval`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Run the reduced matrix (every truck; 10/20/30 m/s; smooth and average roads; both
    /// loadings; noise 0 and 10 %; one seed; the two-truck cases).
    #[arg(long)]
    pub quick: bool,
    /// Number of seeds (road profiles and noise draws) per case; default 10 (full) or 1 (quick).
    #[arg(long)]
    pub seeds: Option<u64>,
    /// Worker threads (default: the machine's cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Write the summary and every case as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write every vehicle record of every case to this file, one JSON object per line:
    /// `{"scenario": …, "noise_pct": …, "record": …}` (the record as `bwim run --records` writes
    /// it), in matrix order: what each case was read as, phantoms included.
    #[arg(long)]
    pub records: Option<PathBuf>,
    /// Evaluate on this site's bridge model instead of the built-in bridge.
    #[arg(long)]
    pub site: Option<PathBuf>,
    /// Simulate the traffic on this site's bridge description (spans, girders, diaphragms,
    /// supports, section) while identifying and weighing with `--site`'s (or the built-in
    /// site's) lines and settings: how the reading stands a bridge model that is not the real
    /// bridge. Its span lengths, deck width and girder count must be `--site`'s (the gauges,
    /// lanes and loading positions are `--site`'s).
    #[arg(long)]
    pub simulate_site: Option<PathBuf>,
    /// Only these trucks (comma-separated: 2-axle,3-axle,5-axle).
    #[arg(long, value_delimiter = ',')]
    pub trucks: Option<Vec<TruckKind>>,
    /// Only these speeds (m/s, comma-separated).
    #[arg(long, value_delimiter = ',')]
    pub speeds: Option<Vec<f64>>,
    /// Only these road surfaces (comma-separated: smooth,very-good,good,average).
    #[arg(long, value_delimiter = ',')]
    pub roads: Option<Vec<RoadClass>>,
    /// Only these noise levels (% of passage RMS, comma-separated).
    #[arg(long, value_delimiter = ',')]
    pub noise: Option<Vec<f64>>,
    /// Only these loading positions (comma-separated: roadway-centre,lane1-centre).
    #[arg(long, value_delimiter = ',')]
    pub loadings: Option<Vec<String>>,
    /// Leave out the two-truck cases of Tables 6–7.
    #[arg(long)]
    pub no_two_trucks: bool,
    /// Leave out the accelerating and braking trucks (±0.5, ±1.0, ±1.5 m/s²).
    #[arg(long)]
    pub no_accel: bool,
    /// Entry speeds of the accelerating and braking trucks (m/s, comma-separated; default
    /// 15,20,25, --quick 20). A truck braking to a stop on the bridge is a failed scenario.
    #[arg(long, value_delimiter = ',')]
    pub accel_speeds: Option<Vec<f64>>,
    /// Leave out the trucks following in one lane (5, 10, 15 m gaps).
    #[arg(long)]
    pub no_following: bool,
}

/// Runs `bwim eval`.
pub fn run_cmd(args: &Args) -> Result<()> {
    let mut matrix = if args.quick { Matrix::quick() } else { Matrix::full() };
    if let Some(n) = args.seeds {
        if n == 0 {
            bail!("--seeds must be at least 1");
        }
        matrix.seeds = (1..=n).collect();
    }
    if let Some(t) = &args.trucks {
        matrix.trucks.clone_from(t);
    }
    if let Some(v) = &args.speeds {
        matrix.speeds_mps.clone_from(v);
    }
    if let Some(r) = &args.roads {
        matrix.roads.clone_from(r);
    }
    if let Some(n) = &args.noise {
        matrix.noise_pct.clone_from(n);
    }
    if let Some(l) = &args.loadings {
        matrix.loadings = l
            .iter()
            .map(|s| match s.as_str() {
                "roadway-centre" | "roadway" => Ok(Loading::RoadwayCentre),
                "lane1-centre" | "lane" => Ok(Loading::Lane1Centre),
                other => bail!("--loadings: {other:?} is neither roadway-centre nor lane1-centre"),
            })
            .collect::<Result<_>>()?;
    }
    if args.no_two_trucks {
        matrix.two_trucks = false;
    }
    if let Some(v) = &args.accel_speeds {
        matrix.accel_speeds_mps.clone_from(v);
    }
    if args.no_accel {
        matrix.accels_mps2.clear();
    }
    if args.no_following {
        matrix.following_gaps_m.clear();
    }
    let mut ctx = super::context(args.site.as_deref())?;
    if let Some(path) = &args.simulate_site {
        ctx.bridge = simulated_bridge(&ctx.site, path)?;
    }
    let threads =
        args.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let tty = std::io::stderr().is_terminal();
    let started = std::time::Instant::now();
    let progress = |done: usize, total: usize| {
        if tty && (done.is_multiple_of(10) || done == total) {
            eprint!("\rbwim eval: {done}/{total} scenarios");
            if done == total {
                eprintln!();
            }
        }
    };
    let r = run(&ctx, &matrix, threads, &progress);
    print!("{}", report::text(&r));
    println!(
        "\n{} cases ({} scenarios) in {:.1} s on {threads} thread(s)",
        r.cases.len(),
        matrix.scenarios().len(),
        started.elapsed().as_secs_f64()
    );
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&report::json(&r)).context("serialising")?;
        std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.records {
        write_records(path, &r.cases).with_context(|| format!("writing {}", path.display()))?;
    }
    if !r.failures.is_empty() {
        bail!("{} scenario(s) failed to run", r.failures.len());
    }
    Ok(())
}

/// Writes every record of `cases` as JSON lines (`--records`).
fn write_records(path: &std::path::Path, cases: &[bwim::eval::score::CaseResult]) -> Result<()> {
    use std::io::Write as _;
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    for c in cases {
        for rec in &c.records {
            let line = serde_json::json!({
                "scenario": c.scenario,
                "noise_pct": c.noise_pct,
                "record": rec,
            });
            serde_json::to_writer(&mut out, &line)?;
            out.write_all(b"\n")?;
        }
    }
    out.flush()?;
    Ok(())
}

/// The bridge model of the site file at `path`, to simulate on in place of `site`'s: its spans,
/// deck width and girder count must be `site`'s (the gauges and lanes are `site`'s).
fn simulated_bridge(site: &bwim_site::Site, path: &std::path::Path) -> Result<BridgeModel> {
    let other = super::load_site(Some(path))?;
    let (a, b) = (&site.bridge, &other.bridge);
    if a.spans_m != b.spans_m || a.width_m != b.width_m || a.girder_y_m.len() != b.girder_y_m.len()
    {
        bail!(
            "--simulate-site {}: spans {:?} m, width {} m, {} girders differ from the evaluated \
             site's ({:?} m, {} m, {} girders); only the bridge's stiffness, supports, \
             diaphragms and girder positions may differ",
            path.display(),
            b.spans_m,
            b.width_m,
            b.girder_y_m.len(),
            a.spans_m,
            a.width_m,
            a.girder_y_m.len()
        );
    }
    BridgeModel::from_site(&other)
        .with_context(|| format!("building the bridge model of {}", path.display()))
}
