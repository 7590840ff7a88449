//! Record sinks of the weigh stage: one file per site, one row (line) per vehicle, every field
//! of [`VehicleRecord`]. The kind follows the file's extension:
//!
//! | extension | format |
//! |---|---|
//! | `.jsonl`, `.ndjson`, `.json` | JSON lines: one `VehicleRecord` object per line ([`jsonl`]) |
//! | `.csv` | CSV with a header line; lists `;`-separated, flags `|`-separated ([`csv`]) |
//! | `.sqlite`, `.sqlite3`, `.db` | SQLite table `vehicle`, lists as JSON text ([`sqlite`]) |
//!
//! Files are appended to when they exist (JSON lines, CSV without a second header, SQLite
//! rows), so a restarted weigher keeps the site's history. [`read_records`] reads any of them
//! back.

pub mod csv;
pub mod jsonl;
pub mod sqlite;

use std::path::{Path, PathBuf};

use crate::error::StageError;
use crate::record::VehicleRecord;

/// A destination of vehicle records.
pub trait RecordSink {
    /// Writes one record.
    fn write(&mut self, record: &VehicleRecord) -> Result<(), StageError>;
    /// Makes what was written durable enough to be read by others (after each event).
    fn flush(&mut self) -> Result<(), StageError>;
    /// Completes the file (end of stream).
    fn finish(&mut self) -> Result<(), StageError>;
    /// The file.
    fn path(&self) -> &Path;
}

/// The sink kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SinkKind {
    /// JSON lines.
    JsonLines,
    /// CSV.
    Csv,
    /// SQLite.
    Sqlite,
}

impl SinkKind {
    /// The kind of `path` from its extension.
    pub fn of(path: &Path) -> Result<Self, StageError> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        match ext.as_str() {
            "jsonl" | "ndjson" | "json" => Ok(SinkKind::JsonLines),
            "csv" => Ok(SinkKind::Csv),
            "sqlite" | "sqlite3" | "db" => Ok(SinkKind::Sqlite),
            _ => Err(sink_error(path, "unknown extension: use .jsonl, .csv or .sqlite")),
        }
    }
}

pub(crate) fn sink_error(path: &Path, reason: impl std::fmt::Display) -> StageError {
    StageError::Sink { path: path.display().to_string(), reason: reason.to_string() }
}

/// Opens the sink for `path` (kind from the extension); `site` names the site (SQLite keeps it).
pub fn open_sink(path: &Path, site: &str) -> Result<Box<dyn RecordSink>, StageError> {
    Ok(match SinkKind::of(path)? {
        SinkKind::JsonLines => Box::new(jsonl::JsonLinesSink::create(path)?),
        SinkKind::Csv => Box::new(csv::CsvSink::create(path)?),
        SinkKind::Sqlite => Box::new(sqlite::SqliteSink::create(path, site)?),
    })
}

/// Reads every record of a sink file (kind from the extension).
pub fn read_records(path: &Path) -> Result<Vec<VehicleRecord>, StageError> {
    match SinkKind::of(path)? {
        SinkKind::JsonLines => jsonl::read(path),
        SinkKind::Csv => csv::read(path),
        SinkKind::Sqlite => sqlite::read(path),
    }
}

/// Sinks opened for a list of files.
pub fn open_sinks(paths: &[PathBuf], site: &str) -> Result<Vec<Box<dyn RecordSink>>, StageError> {
    paths.iter().map(|p| open_sink(p, site)).collect()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Records with every kind of value: lists, groups, flags with separators' neighbours,
    /// missing chi-square, non-finite numbers.
    pub fn sample_records() -> Vec<VehicleRecord> {
        let a = VehicleRecord {
            event_id: 7,
            vehicle_index: 0,
            event_start_sample: 123_456,
            entry_time_s: 241.125_000_000_1,
            lane: 1,
            speed_mps: 19.873_215_9,
            accel_mps2: -0.25,
            axle_count: 3,
            axle_offsets_m: vec![0.0, 3.6, 0.1 + 4.8],
            spacings_m: vec![3.6, 1.3000000000000003],
            is_group: vec![false, true, true],
            axle_groups: vec![0, 1, 1],
            class_code: 9,
            axle_weights_kn: vec![52.1, 141.7, 139.999_999_999_9],
            gvw_kn: 333.8,
            residual_rms_microstrain: 0.412,
            reduced_chi2: Some(1.07),
            condition_number: 12.5e3,
            cutoff_hz: 8.75,
            vssb_speed_rms_rel: 0.001_234_5,
            fit_residual_rel: 0.031,
            lateral_y_m: Some(2.137_5),
            flags: vec![
                "high_residual: rms 0.412 µε, reduced chi2 1.07".into(),
                "partial_crossing: axle 2, 35 % in the window; \"quoted\"".into(),
            ],
            gap_end_s: None,
        };
        let b = VehicleRecord {
            event_id: 8,
            vehicle_index: 1,
            axle_count: 1,
            axle_offsets_m: vec![0.0],
            spacings_m: vec![],
            is_group: vec![false],
            axle_groups: vec![],
            axle_weights_kn: vec![f64::MAX],
            reduced_chi2: None,
            condition_number: f64::INFINITY,
            flags: vec![],
            gap_end_s: Some(250.062_5),
            lateral_y_m: None,
            ..a.clone()
        };
        vec![a, b]
    }

    pub fn round_trip(ext: &str) {
        let dir = std::env::temp_dir().join(format!("bwim-sinks-{}-{ext}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join(format!("records.{ext}"));
        let recs = sample_records();
        {
            let mut sink = open_sink(&path, "test site").expect("open");
            sink.write(&recs[0]).expect("write");
            sink.flush().expect("flush");
            sink.finish().expect("finish");
        }
        {
            // Appending to an existing file.
            let mut sink = open_sink(&path, "test site").expect("reopen");
            sink.write(&recs[1]).expect("write");
            sink.finish().expect("finish");
        }
        let back = read_records(&path).expect("read back");
        assert_eq!(back.len(), 2);
        assert_eq!(back[0], recs[0]);
        // Infinity survives (JSON: read back as NaN); compare it apart from the rest.
        if ext == "jsonl" {
            assert!(back[1].condition_number.is_nan());
        } else {
            assert_eq!(back[1].condition_number, f64::INFINITY);
        }
        let mut b = back[1].clone();
        b.condition_number = recs[1].condition_number;
        assert_eq!(b, recs[1]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn unknown_extension_is_refused() {
        assert!(SinkKind::of(Path::new("x.txt")).is_err());
        assert_eq!(SinkKind::of(Path::new("x.SQLite")).expect("kind"), SinkKind::Sqlite);
    }
}
