//! `bwim plot`: one event of a recording as a figure, to see why it was read as it was.
//!
//! `bwim plot --site site.toml --recording FILE --event N --out event.png` runs the site's event
//! detector over the recording (native `.bwim` or CSV), takes event N (numbered from 0 as the
//! detector emits them, as in `bwim eval` and the stage processes), passes it through the
//! stages and draws (PNG, or SVG when `--out` ends in `.svg`): the gauges' raw and filtered
//! strains, each lane's VSSB isolated strains with the identified axle passages marked, and
//! the Moses fit of the weighing signal, under a caption with the identified speed, axles,
//! axle weights and GVW (see `bwim::plot::figure`).

use std::path::PathBuf;

use anyhow::{Context as _, Result};
use bwim::plot::{EventAnalysis, SiteRecording, events, render};

/// Options of `bwim plot`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The site file (its influence-line file is read too).
    #[arg(long)]
    pub site: PathBuf,
    /// The recording: native .bwim or CSV (time_s,<the site's channels…>).
    #[arg(long)]
    pub recording: PathBuf,
    /// Event number, from 0, in the order the event detector emits them.
    #[arg(long, default_value_t = 0)]
    pub event: u64,
    /// Output image: .png or .svg.
    #[arg(long, default_value = "event.png")]
    pub out: PathBuf,
}

/// Runs `bwim plot`.
pub fn run(args: &Args) -> Result<()> {
    bwim::plot::ImageFormat::from_path(&args.out)?;
    let mut site = bwim_site::load(&args.site)
        .with_context(|| format!("reading site {}", args.site.display()))?;
    // The lines the weigh stage would use: a lane the site has no line for is drawn with the
    // theoretical one (`weigh.theoretical_fallback`), as it is weighed.
    let (lines, fallbacks) = bwim_weigh::lines_with_fallback(&site)
        .with_context(|| format!("the influence lines of site {}", args.site.display()))?;
    for f in &fallbacks {
        eprintln!("bwim plot: {f}");
    }
    site.weigh.influence_lines = lines;
    let rec = SiteRecording::open(&args.recording, &site)?;
    let event = events::nth_event(&site, &rec, args.event)?;
    let analysis = EventAnalysis::new(&site, event);
    let file = args
        .recording
        .file_name()
        .map_or_else(|| args.recording.display().to_string(), |f| f.to_string_lossy().into_owned());
    let title = format!("Event {} of {file} — site {}", args.event, site.name);
    render(&args.out, &analysis, &site, &title)?;
    let vehicles = match &analysis.vehicles {
        Ok(v) => format!("{} vehicle(s)", v.len()),
        Err(e) => format!("no vehicle ({e})"),
    };
    eprintln!("bwim plot: event {} ({vehicles}) drawn to {}", args.event, args.out.display());
    Ok(())
}
