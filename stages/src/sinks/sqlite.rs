//! SQLite (rusqlite, bundled): table `vehicle`, one row per vehicle, one column per
//! [`VehicleRecord`] field (lists and flags as JSON text, `reduced_chi2` NULL when unknown,
//! non-finite numbers as text `NaN`/`inf`), and table `site` with the site's name. Rows are
//! written in a transaction committed at each [`RecordSink::flush`] (after each event) and at
//! the end; the database uses WAL journaling so readers see committed rows while it runs.

use std::path::{Path, PathBuf};

use rusqlite::{Connection, params};

use super::{RecordSink, sink_error};
use crate::error::StageError;
use crate::record::VehicleRecord;

const SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS site (name TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS vehicle (
    id INTEGER PRIMARY KEY,
    event_id INTEGER NOT NULL,
    vehicle_index INTEGER NOT NULL,
    event_start_sample INTEGER NOT NULL,
    entry_time_s REAL,
    lane INTEGER NOT NULL,
    speed_mps REAL,
    accel_mps2 REAL,
    axle_count INTEGER NOT NULL,
    axle_offsets_m TEXT NOT NULL,
    spacings_m TEXT NOT NULL,
    is_group TEXT NOT NULL,
    axle_weights_kn TEXT NOT NULL,
    gvw_kn REAL,
    residual_rms_microstrain REAL,
    reduced_chi2 REAL,
    condition_number REAL,
    cutoff_hz REAL,
    vssb_speed_rms_rel REAL,
    fit_residual_rel REAL,
    flags TEXT NOT NULL,
    class_code INTEGER NOT NULL DEFAULT 0,
    gap_end_s REAL,
    axle_groups TEXT NOT NULL DEFAULT '[]',
    lateral_y_m REAL
);
";

/// A SQLite database of one site's vehicles.
pub struct SqliteSink {
    path: PathBuf,
    conn: Connection,
    in_tx: bool,
}

/// A number as SQLite stores it: REAL when finite, else its text.
fn real(v: f64) -> rusqlite::types::Value {
    if v.is_finite() {
        rusqlite::types::Value::Real(v)
    } else {
        rusqlite::types::Value::Text(v.to_string())
    }
}

fn from_value(v: rusqlite::types::Value, col: &str) -> Result<f64, String> {
    match v {
        rusqlite::types::Value::Real(r) => Ok(r),
        rusqlite::types::Value::Integer(i) => Ok(i as f64),
        rusqlite::types::Value::Text(t) => t.parse().map_err(|e| format!("{col}: {t:?}: {e}")),
        other => Err(format!("{col}: unexpected {other:?}")),
    }
}

impl SqliteSink {
    /// Opens (creates) the database at `path` for site `site`.
    pub fn create(path: &Path, site: &str) -> Result<Self, StageError> {
        let err = |e: rusqlite::Error| sink_error(path, e);
        let conn = Connection::open(path).map_err(err)?;
        conn.pragma_update(None, "journal_mode", "WAL").map_err(err)?;
        conn.pragma_update(None, "synchronous", "NORMAL").map_err(err)?;
        conn.execute_batch(SCHEMA).map_err(err)?;
        // A database written before a column existed gains it (class 0 = unclassified; no
        // gap end = a vehicle; no group indices = every position its own group; no lateral
        // position = not estimated).
        for (name, decl) in [
            ("class_code", "INTEGER NOT NULL DEFAULT 0"),
            ("gap_end_s", "REAL"),
            ("axle_groups", "TEXT NOT NULL DEFAULT '[]'"),
            ("lateral_y_m", "REAL"),
        ] {
            let has: i64 = conn
                .query_row(
                    "SELECT count(*) FROM pragma_table_info('vehicle') WHERE name = ?1",
                    [name],
                    |r| r.get(0),
                )
                .map_err(err)?;
            if has == 0 {
                conn.execute_batch(&format!("ALTER TABLE vehicle ADD COLUMN {name} {decl}"))
                    .map_err(err)?;
            }
        }
        let known: i64 =
            conn.query_row("SELECT count(*) FROM site", [], |r| r.get(0)).map_err(err)?;
        if known == 0 {
            conn.execute("INSERT INTO site (name) VALUES (?1)", [site]).map_err(err)?;
        }
        Ok(SqliteSink { path: path.to_owned(), conn, in_tx: false })
    }

    fn commit(&mut self) -> Result<(), StageError> {
        if self.in_tx {
            self.conn.execute_batch("COMMIT").map_err(|e| sink_error(&self.path, e))?;
            self.in_tx = false;
        }
        Ok(())
    }
}

fn json<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_else(|_| "null".into())
}

impl RecordSink for SqliteSink {
    fn write(&mut self, r: &VehicleRecord) -> Result<(), StageError> {
        let err = |e: rusqlite::Error| sink_error(&self.path, e);
        if !self.in_tx {
            self.conn.execute_batch("BEGIN").map_err(err)?;
            self.in_tx = true;
        }
        let mut st = self
            .conn
            .prepare_cached(
                "INSERT INTO vehicle (event_id, vehicle_index, event_start_sample, entry_time_s,
                 lane, speed_mps, accel_mps2, axle_count, axle_offsets_m, spacings_m, is_group,
                 axle_weights_kn, gvw_kn, residual_rms_microstrain, reduced_chi2,
                 condition_number, cutoff_hz, vssb_speed_rms_rel, fit_residual_rel, flags,
                 class_code, gap_end_s, axle_groups, lateral_y_m)
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16,
                 ?17, ?18, ?19, ?20, ?21, ?22, ?23, ?24)",
            )
            .map_err(err)?;
        st.execute(params![
            r.event_id as i64,
            r.vehicle_index,
            r.event_start_sample as i64,
            real(r.entry_time_s),
            r.lane,
            real(r.speed_mps),
            real(r.accel_mps2),
            r.axle_count as i64,
            json(&r.axle_offsets_m),
            json(&r.spacings_m),
            json(&r.is_group),
            json(&r.axle_weights_kn),
            real(r.gvw_kn),
            real(r.residual_rms_microstrain),
            r.reduced_chi2.map(real),
            real(r.condition_number),
            real(r.cutoff_hz),
            real(r.vssb_speed_rms_rel),
            real(r.fit_residual_rel),
            json(&r.flags),
            r.class_code,
            r.gap_end_s.map(real),
            json(&r.axle_groups),
            r.lateral_y_m.map(real),
        ])
        .map_err(err)?;
        Ok(())
    }

    fn flush(&mut self) -> Result<(), StageError> {
        self.commit()
    }

    fn finish(&mut self) -> Result<(), StageError> {
        self.commit()
    }

    fn path(&self) -> &Path {
        &self.path
    }
}

/// Every record of a SQLite sink database, in insertion order.
pub fn read(path: &Path) -> Result<Vec<VehicleRecord>, StageError> {
    let err = |e: rusqlite::Error| sink_error(path, e);
    let conn = Connection::open(path).map_err(err)?;
    let mut st = conn
        .prepare(
            "SELECT event_id, vehicle_index, event_start_sample, entry_time_s, lane, speed_mps,
             accel_mps2, axle_count, axle_offsets_m, spacings_m, is_group, axle_weights_kn,
             gvw_kn, residual_rms_microstrain, reduced_chi2, condition_number, cutoff_hz,
             vssb_speed_rms_rel, fit_residual_rel, flags, class_code, gap_end_s, axle_groups,
             lateral_y_m
             FROM vehicle ORDER BY id",
        )
        .map_err(err)?;
    let rows = st
        .query_map([], |row| {
            let mut vals = Vec::with_capacity(24);
            for i in 0..24 {
                vals.push(row.get::<_, rusqlite::types::Value>(i)?);
            }
            Ok(vals)
        })
        .map_err(err)?;
    let mut out = Vec::new();
    for (k, vals) in rows.enumerate() {
        let vals = vals.map_err(err)?;
        let rec = decode(vals).map_err(|e| sink_error(path, format!("row {}: {e}", k + 1)))?;
        out.push(rec);
    }
    Ok(out)
}

fn js<T: serde::de::DeserializeOwned>(t: String, col: &str) -> Result<T, String> {
    serde_json::from_str(&t).map_err(|e| format!("{col}: {e}"))
}

fn decode(vals: Vec<rusqlite::types::Value>) -> Result<VehicleRecord, String> {
    use rusqlite::types::Value;
    let mut it = vals.into_iter();
    let mut next = || it.next().ok_or_else(|| "missing column".to_string());
    let int = |v: Value, col: &str| match v {
        Value::Integer(i) => Ok(i),
        other => Err(format!("{col}: expected an integer, got {other:?}")),
    };
    let text = |v: Value, col: &str| match v {
        Value::Text(t) => Ok(t),
        other => Err(format!("{col}: expected text, got {other:?}")),
    };
    Ok(VehicleRecord {
        event_id: int(next()?, "event_id")? as u64,
        vehicle_index: int(next()?, "vehicle_index")? as u32,
        event_start_sample: int(next()?, "event_start_sample")? as u64,
        entry_time_s: from_value(next()?, "entry_time_s")?,
        lane: int(next()?, "lane")? as u32,
        speed_mps: from_value(next()?, "speed_mps")?,
        accel_mps2: from_value(next()?, "accel_mps2")?,
        axle_count: int(next()?, "axle_count")? as usize,
        axle_offsets_m: js(text(next()?, "axle_offsets_m")?, "axle_offsets_m")?,
        spacings_m: js(text(next()?, "spacings_m")?, "spacings_m")?,
        is_group: js(text(next()?, "is_group")?, "is_group")?,
        axle_weights_kn: js(text(next()?, "axle_weights_kn")?, "axle_weights_kn")?,
        gvw_kn: from_value(next()?, "gvw_kn")?,
        residual_rms_microstrain: from_value(next()?, "residual_rms_microstrain")?,
        reduced_chi2: match next()? {
            Value::Null => None,
            v => Some(from_value(v, "reduced_chi2")?),
        },
        condition_number: from_value(next()?, "condition_number")?,
        cutoff_hz: from_value(next()?, "cutoff_hz")?,
        vssb_speed_rms_rel: from_value(next()?, "vssb_speed_rms_rel")?,
        fit_residual_rel: from_value(next()?, "fit_residual_rel")?,
        flags: js(text(next()?, "flags")?, "flags")?,
        class_code: int(next()?, "class_code")? as u32,
        gap_end_s: match next()? {
            Value::Null => None,
            v => Some(from_value(v, "gap_end_s")?),
        },
        axle_groups: js(text(next()?, "axle_groups")?, "axle_groups")?,
        lateral_y_m: match next()? {
            Value::Null => None,
            v => Some(from_value(v, "lateral_y_m")?),
        },
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn round_trip() {
        super::super::tests::round_trip("sqlite");
    }
}
