//! The trajectory log as CSV (schema: `docs/log.md`), written with the `csv` crate.
//!
//! One header line, then one line per [`LogRow`]. Numbers are written in the shortest form that
//! reads back to the same `f64` (`ryu`: `0.1`, `1.0`, `3.58e-23`), so the file carries the full
//! precision of the log; a non-finite value is written `NaN`, `inf` or `-inf`. An absent value
//! (no estimate, no rangefinder return) is an empty cell. The phase is written as its name from
//! [`TrialLog::phase_names`] (`phase_N` for an index with no name); text cells are quoted
//! (RFC 4180) only when they must be.

use super::{create_parent_dir, OutputError};
use alight_harness::log::{LogRow, TrialLog};
use serde::Serialize;
use std::borrow::Cow;
use std::path::Path;

/// The CSV columns, in order (the header line). Units are part of the names.
pub const COLUMNS: [&str; 20] = [
    "t_s",
    "uav_x_m",
    "uav_y_m",
    "uav_z_m",
    "uav_vx_mps",
    "uav_vy_mps",
    "uav_vz_mps",
    "ref_x_m",
    "ref_y_m",
    "ref_z_m",
    "car_x_m",
    "car_y_m",
    "car_z_m",
    "car_heading_rad",
    "est_x_m",
    "est_y_m",
    "phase",
    "tracking_error_m",
    "range_m",
    "tilt_deg",
];

/// One line of the file, field by field in [`COLUMNS`] order.
#[derive(Serialize)]
struct Line<'a> {
    t_s: f64,
    uav_x_m: f64,
    uav_y_m: f64,
    uav_z_m: f64,
    uav_vx_mps: f64,
    uav_vy_mps: f64,
    uav_vz_mps: f64,
    ref_x_m: f64,
    ref_y_m: f64,
    ref_z_m: f64,
    car_x_m: f64,
    car_y_m: f64,
    car_z_m: f64,
    car_heading_rad: f64,
    est_x_m: Option<f64>,
    est_y_m: Option<f64>,
    phase: Cow<'a, str>,
    tracking_error_m: f64,
    range_m: Option<f64>,
    tilt_deg: f64,
}

impl<'a> Line<'a> {
    fn of(row: &LogRow, phase_names: &[&'a str]) -> Self {
        let phase = match phase_names.get(usize::from(row.phase)) {
            Some(name) => Cow::Borrowed(*name),
            None => Cow::Owned(format!("phase_{}", row.phase)),
        };
        Line {
            t_s: row.t_s,
            uav_x_m: row.uav_p[0],
            uav_y_m: row.uav_p[1],
            uav_z_m: row.uav_p[2],
            uav_vx_mps: row.uav_v[0],
            uav_vy_mps: row.uav_v[1],
            uav_vz_mps: row.uav_v[2],
            ref_x_m: row.ref_p[0],
            ref_y_m: row.ref_p[1],
            ref_z_m: row.ref_p[2],
            car_x_m: row.car_p[0],
            car_y_m: row.car_p[1],
            car_z_m: row.car_p[2],
            car_heading_rad: row.car_heading,
            est_x_m: row.estimate_p.map(|e| e[0]),
            est_y_m: row.estimate_p.map(|e| e[1]),
            phase,
            tracking_error_m: row.tracking_error_m,
            range_m: row.range_m,
            tilt_deg: row.tilt_deg,
        }
    }
}

/// Writes `log` as CSV to `path` (creating its parent directory if needed), replacing any file
/// there. An empty log gives a file with the header line only.
///
/// # Errors
/// [`OutputError::CreateDir`] or [`OutputError::Write`], naming the path, when the directory or
/// the file cannot be created or written.
pub fn write_log_csv(log: &TrialLog, path: &Path) -> Result<(), OutputError> {
    create_parent_dir(path)?;
    let write_err = |source| OutputError::Write {
        path: path.to_path_buf(),
        source,
    };
    let csv_err = |e: csv::Error| write_err(std::io::Error::other(e.to_string()));
    let mut out = csv::WriterBuilder::new()
        .has_headers(false)
        .from_path(path)
        .map_err(csv_err)?;
    out.write_record(COLUMNS).map_err(csv_err)?;
    for row in &log.rows {
        out.serialize(Line::of(row, &log.phase_names))
            .map_err(csv_err)?;
    }
    out.flush().map_err(write_err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::test_support::{synthetic_log, TestDir};

    #[test]
    fn csv_has_header_and_one_line_per_row_that_parse_back() {
        let dir = TestDir::new("csv_roundtrip");
        let log = synthetic_log();
        let path = dir.path().join("trajectory.csv");
        write_log_csv(&log, &path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), log.rows.len() + 1);
        let header: Vec<&str> = lines[0].split(',').collect();
        assert_eq!(header, COLUMNS);
        let col = |name: &str| COLUMNS.iter().position(|c| *c == name).unwrap();
        for (line, row) in lines[1..].iter().zip(&log.rows) {
            let cells: Vec<&str> = line.split(',').collect();
            assert_eq!(cells.len(), COLUMNS.len(), "{line}");
            assert_eq!(cells[col("t_s")].parse::<f64>().unwrap(), row.t_s);
            assert_eq!(cells[col("uav_z_m")].parse::<f64>().unwrap(), row.uav_p[2]);
            assert_eq!(
                cells[col("car_heading_rad")].parse::<f64>().unwrap(),
                row.car_heading
            );
            assert_eq!(cells[col("phase")], log.phase_names[usize::from(row.phase)]);
            assert_eq!(
                cells[col("tracking_error_m")].parse::<f64>().unwrap(),
                row.tracking_error_m
            );
            match row.estimate_p {
                Some(e) => assert_eq!(cells[col("est_y_m")].parse::<f64>().unwrap(), e[1]),
                None => assert_eq!(cells[col("est_x_m")], ""),
            }
            match row.range_m {
                Some(r) => assert_eq!(cells[col("range_m")].parse::<f64>().unwrap(), r),
                None => assert_eq!(cells[col("range_m")], ""),
            }
        }
        // The synthetic log has rows both with and without an estimate.
        assert!(log.rows.iter().any(|r| r.estimate_p.is_none()));
        assert!(log.rows.iter().any(|r| r.estimate_p.is_some()));
    }

    #[test]
    fn known_row_is_written_exactly() {
        let dir = TestDir::new("csv_known_row");
        let mut log = synthetic_log();
        log.rows.truncate(1);
        log.rows[0] = LogRow {
            t_s: 0.5,
            uav_p: [1.0, -2.25, 3.0],
            uav_v: [0.0, 0.1, -0.5],
            ref_p: [1.0, -2.0, 3.5],
            car_p: [10.0, 0.0, 1.5],
            car_heading: std::f64::consts::FRAC_PI_2,
            estimate_p: None,
            phase: 2,
            tracking_error_m: 9.25,
            range_m: Some(1.5),
            tilt_deg: 12.5,
        };
        let path = dir.path().join("one.csv");
        write_log_csv(&log, &path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let expected = format!(
            "0.5,1.0,-2.25,3.0,0.0,0.1,-0.5,1.0,-2.0,3.5,10.0,0.0,1.5,{},,,{},9.25,1.5,12.5",
            std::f64::consts::FRAC_PI_2,
            log.phase_names[2]
        );
        assert_eq!(text.lines().nth(1).unwrap(), expected);
    }

    #[test]
    fn tiny_and_huge_numbers_have_exponents_and_read_back() {
        let dir = TestDir::new("csv_exponents");
        let mut log = synthetic_log();
        log.rows.truncate(1);
        log.rows[0].uav_v = [3.5817e-23, -1.25e300, f64::NAN];
        log.rows[0].range_m = Some(f64::INFINITY);
        let path = dir.path().join("e.csv");
        write_log_csv(&log, &path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let line = text.lines().nth(1).unwrap();
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells[4], "3.5817e-23");
        assert_eq!(cells[5].parse::<f64>().unwrap(), -1.25e300);
        assert!(cells[5].len() < 12, "{}", cells[5]);
        assert_eq!(cells[6], "NaN");
        assert_eq!(cells[18], "inf");
    }

    #[test]
    fn unknown_phase_index_and_empty_log() {
        let dir = TestDir::new("csv_edge");
        let mut log = synthetic_log();
        log.rows.truncate(1);
        log.rows[0].phase = 200;
        let path = dir.path().join("edge.csv");
        write_log_csv(&log, &path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.lines().nth(1).unwrap().contains(",phase_200,"));

        log.rows.clear();
        write_log_csv(&log, &path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text, format!("{}\n", COLUMNS.join(",")));
    }

    #[test]
    fn quoting_of_text_cells() {
        let dir = TestDir::new("csv_quoting");
        let mut log = synthetic_log();
        log.rows.truncate(1);
        log.rows[0].phase = 0;
        log.phase_names = vec!["a,b\"c"];
        let path = dir.path().join("q.csv");
        write_log_csv(&log, &path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains(",\"a,b\"\"c\","), "{text}");
    }

    #[test]
    fn unwritable_path_names_the_path() {
        let dir = TestDir::new("csv_unwritable");
        let blocker = dir.path().join("not_a_dir");
        std::fs::write(&blocker, b"x").unwrap();
        let path = blocker.join("sub").join("trajectory.csv");
        let err = write_log_csv(&synthetic_log(), &path).unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("not_a_dir"), "{msg}");
    }
}
