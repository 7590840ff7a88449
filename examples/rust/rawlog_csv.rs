//! A span of a raw log as a CSV recording, to look at a vehicle the pipeline missed with the
//! tools that read recordings (`bwim plot`, `identify/examples/probe.rs`).
//!
//! `cargo run --release --example rawlog_csv -- LOG SITE FROM_S TO_S OUT_DIR`: LOG is a raw
//! log directory (`bwim soak --keep-raw-log --run-dir D` keeps `D/bwim-raw`), SITE the site
//! file it was recorded with, FROM_S..TO_S the span in seconds of stream time (sample index /
//! sample rate, the records' `entry_time_s` clock; leave the detector ~20 s before the vehicle
//! to learn its baseline). OUT_DIR gets `recording.csv` (time from 0 at the first written
//! sample; the offset is printed) and the site (`site.toml` with `il.toml`, whole).
//! Whole blocks are written: the span is widened to the blocks it touches.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use bwim_rawlog::RawLogReader;
use bwim_recording::CsvRecordingWriter;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [log, site_file, from, to, out] = args.as_slice() else {
        bail!("usage: rawlog_csv LOG SITE FROM_S TO_S OUT_DIR");
    };
    let (from, to): (f64, f64) = (
        from.parse().with_context(|| format!("FROM_S {from:?}"))?,
        to.parse().with_context(|| format!("TO_S {to:?}"))?,
    );
    if !(from.is_finite() && to.is_finite() && 0.0 <= from && from < to) {
        bail!("the span {from}..{to} s is empty or negative");
    }
    let site = bwim_site::load(Path::new(site_file))?;
    let fs = site.sample_rate_hz;
    let names: Vec<String> = site.channels.iter().map(|c| c.name.clone()).collect();
    let out = PathBuf::from(out);
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    bwim_site::save(&site, &out)?;
    let reader = RawLogReader::open(log).with_context(|| format!("opening raw log {log}"))?;
    let (a, b) = ((from * fs).floor() as u64, (to * fs).ceil() as u64);
    let csv = out.join("recording.csv");
    let file =
        std::fs::File::create(&csv).with_context(|| format!("creating {}", csv.display()))?;
    let mut writer = CsvRecordingWriter::new(std::io::BufWriter::new(file), &names, fs)?;
    let (mut first, mut next, mut written) = (None, None, 0u64);
    let mut blocks = reader.sample_range(a, b);
    for block in &mut blocks {
        let m = block.meta;
        if m.channels as usize != names.len() {
            bail!(
                "block at sample {}: {} channels, the site has {}",
                m.first_sample,
                m.channels,
                names.len()
            );
        }
        if next.is_some_and(|n| n != m.first_sample) {
            bail!("the log has a gap or overlap at sample {} (expected {next:?})", m.first_sample);
        }
        first.get_or_insert(m.first_sample);
        next = Some(m.first_sample + u64::from(m.samples));
        writer.write_block(&block.samples)?;
        written += u64::from(m.samples);
    }
    writer.finish()?;
    let report = blocks.into_report();
    if report.skipped_corrupt > 0 {
        eprintln!(
            "rawlog_csv: {} damaged region(s) skipped: {:?}",
            report.skipped_corrupt, report.damage
        );
    }
    let Some(first) = first else { bail!("the log holds no sample in {from}..{to} s") };
    println!(
        "{}: {written} samples from sample {first} (stream time {:.3} s = time 0 of the CSV)",
        csv.display(),
        first as f64 / fs
    );
    Ok(())
}
