//! CSV: a header line of the [`VehicleRecord`] field names, one row per vehicle. Numbers in
//! Rust's shortest round-trip form (`NaN`, `inf` included); lists (`axle_offsets_m`,
//! `spacings_m`, `is_group`, `axle_weights_kn`, `axle_groups`) `;`-separated; `flags`
//! `|`-separated; `reduced_chi2` and `lateral_y_m` empty when unknown. Files written before
//! `gap_end_s`, `axle_groups` or `lateral_y_m` existed (the last columns) are read with them
//! empty.

use std::fs::{File, OpenOptions};
use std::path::{Path, PathBuf};

use super::{RecordSink, sink_error};
use crate::error::StageError;
use crate::record::VehicleRecord;

/// The columns, in order.
pub const COLUMNS: [&str; 24] = [
    "event_id",
    "vehicle_index",
    "event_start_sample",
    "entry_time_s",
    "lane",
    "speed_mps",
    "accel_mps2",
    "axle_count",
    "axle_offsets_m",
    "spacings_m",
    "is_group",
    "axle_weights_kn",
    "gvw_kn",
    "residual_rms_microstrain",
    "reduced_chi2",
    "condition_number",
    "cutoff_hz",
    "vssb_speed_rms_rel",
    "fit_residual_rel",
    "flags",
    "class_code",
    "gap_end_s",
    "axle_groups",
    "lateral_y_m",
];

fn list<T: ToString>(v: &[T]) -> String {
    v.iter().map(ToString::to_string).collect::<Vec<_>>().join(";")
}

/// One record as CSV cells.
pub fn row(r: &VehicleRecord) -> [String; 24] {
    [
        r.event_id.to_string(),
        r.vehicle_index.to_string(),
        r.event_start_sample.to_string(),
        r.entry_time_s.to_string(),
        r.lane.to_string(),
        r.speed_mps.to_string(),
        r.accel_mps2.to_string(),
        r.axle_count.to_string(),
        list(&r.axle_offsets_m),
        list(&r.spacings_m),
        list(&r.is_group),
        list(&r.axle_weights_kn),
        r.gvw_kn.to_string(),
        r.residual_rms_microstrain.to_string(),
        r.reduced_chi2.map_or(String::new(), |c| c.to_string()),
        r.condition_number.to_string(),
        r.cutoff_hz.to_string(),
        r.vssb_speed_rms_rel.to_string(),
        r.fit_residual_rel.to_string(),
        r.flags.join("|"),
        r.class_code.to_string(),
        r.gap_end_s.map_or(String::new(), |t| t.to_string()),
        list(&r.axle_groups),
        r.lateral_y_m.map_or(String::new(), |y| y.to_string()),
    ]
}

/// A CSV file, appended to (the header only when it is new or empty).
pub struct CsvSink {
    path: PathBuf,
    out: ::csv::Writer<File>,
}

impl CsvSink {
    /// Opens (creates or appends to) `path`.
    pub fn create(path: &Path) -> Result<Self, StageError> {
        let fresh = std::fs::metadata(path).map_or(true, |m| m.len() == 0);
        let f = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(|e| sink_error(path, e))?;
        let mut out = ::csv::WriterBuilder::new().has_headers(false).from_writer(f);
        if fresh {
            out.write_record(COLUMNS).map_err(|e| sink_error(path, e))?;
        }
        Ok(CsvSink { path: path.to_owned(), out })
    }
}

impl RecordSink for CsvSink {
    fn write(&mut self, record: &VehicleRecord) -> Result<(), StageError> {
        self.out.write_record(row(record)).map_err(|e| sink_error(&self.path, e))
    }

    fn flush(&mut self) -> Result<(), StageError> {
        self.out.flush().map_err(|e| sink_error(&self.path, e))
    }

    fn finish(&mut self) -> Result<(), StageError> {
        self.flush()
    }

    fn path(&self) -> &Path {
        &self.path
    }
}

fn parse<T: std::str::FromStr>(cell: &str, col: &str, line: u64) -> Result<T, String>
where
    T::Err: std::fmt::Display,
{
    cell.parse().map_err(|e| format!("line {line}, column {col}: {cell:?}: {e}"))
}

fn parse_list<T: std::str::FromStr>(cell: &str, col: &str, line: u64) -> Result<Vec<T>, String>
where
    T::Err: std::fmt::Display,
{
    if cell.is_empty() {
        return Ok(Vec::new());
    }
    cell.split(';').map(|c| parse(c, col, line)).collect()
}

/// One CSV row back as a record.
pub fn parse_row(cells: &::csv::StringRecord, line: u64) -> Result<VehicleRecord, String> {
    // A file written before `gap_end_s` (`axle_groups`, `lateral_y_m`) existed has three (two,
    // one) columns less.
    if !(COLUMNS.len() - 3..=COLUMNS.len()).contains(&cells.len()) {
        return Err(format!("line {line}: {} columns, expected {}", cells.len(), COLUMNS.len()));
    }
    let c = |i: usize| &cells[i];
    Ok(VehicleRecord {
        event_id: parse(c(0), COLUMNS[0], line)?,
        vehicle_index: parse(c(1), COLUMNS[1], line)?,
        event_start_sample: parse(c(2), COLUMNS[2], line)?,
        entry_time_s: parse(c(3), COLUMNS[3], line)?,
        lane: parse(c(4), COLUMNS[4], line)?,
        speed_mps: parse(c(5), COLUMNS[5], line)?,
        accel_mps2: parse(c(6), COLUMNS[6], line)?,
        axle_count: parse(c(7), COLUMNS[7], line)?,
        axle_offsets_m: parse_list(c(8), COLUMNS[8], line)?,
        spacings_m: parse_list(c(9), COLUMNS[9], line)?,
        is_group: parse_list(c(10), COLUMNS[10], line)?,
        axle_weights_kn: parse_list(c(11), COLUMNS[11], line)?,
        gvw_kn: parse(c(12), COLUMNS[12], line)?,
        residual_rms_microstrain: parse(c(13), COLUMNS[13], line)?,
        reduced_chi2: if c(14).is_empty() { None } else { Some(parse(c(14), COLUMNS[14], line)?) },
        condition_number: parse(c(15), COLUMNS[15], line)?,
        cutoff_hz: parse(c(16), COLUMNS[16], line)?,
        vssb_speed_rms_rel: parse(c(17), COLUMNS[17], line)?,
        fit_residual_rel: parse(c(18), COLUMNS[18], line)?,
        flags: if c(19).is_empty() {
            Vec::new()
        } else {
            c(19).split('|').map(str::to_string).collect()
        },
        class_code: parse(c(20), COLUMNS[20], line)?,
        gap_end_s: match cells.get(21) {
            None | Some("") => None,
            Some(t) => Some(parse(t, COLUMNS[21], line)?),
        },
        axle_groups: match cells.get(22) {
            None => Vec::new(),
            Some(t) => parse_list(t, COLUMNS[22], line)?,
        },
        lateral_y_m: match cells.get(23) {
            None | Some("") => None,
            Some(t) => Some(parse(t, COLUMNS[23], line)?),
        },
    })
}

/// Every record of a CSV sink file.
pub fn read(path: &Path) -> Result<Vec<VehicleRecord>, StageError> {
    let mut r = ::csv::ReaderBuilder::new()
        .has_headers(true)
        .from_path(path)
        .map_err(|e| sink_error(path, e))?;
    let mut out = Vec::new();
    for (i, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| sink_error(path, e))?;
        out.push(parse_row(&rec, i as u64 + 2).map_err(|e| sink_error(path, e))?);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    #[test]
    fn round_trip() {
        super::super::tests::round_trip("csv");
    }
}
