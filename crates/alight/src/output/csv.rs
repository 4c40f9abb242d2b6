//! The trajectory log as CSV (schema: `docs/log.md`).
//!
//! One header line, then one line per [`LogRow`]. Numbers are written in Rust's shortest
//! round-trip form (`f64` → text → `f64` is exact), so the file carries the full precision of
//! the log; a non-finite value is written `NaN`, `inf` or `-inf`. An absent value (no estimate,
//! no rangefinder return) is an empty cell. The phase is written as its name from
//! [`TrialLog::phase_names`] (`phase_N` for an index with no name).

use super::{create_parent_dir, OutputError};
use alight_harness::log::{LogRow, TrialLog};
use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// The CSV columns, in order (the header line). Units are part of the names.
pub const COLUMNS: [&str; 19] = [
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
];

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
    let file = File::create(path).map_err(write_err)?;
    let mut out = BufWriter::new(file);
    let mut line = COLUMNS.join(",");
    line.push('\n');
    out.write_all(line.as_bytes()).map_err(write_err)?;
    for row in &log.rows {
        line.clear();
        format_row(&mut line, row, &log.phase_names);
        out.write_all(line.as_bytes()).map_err(write_err)?;
    }
    out.flush().map_err(write_err)?;
    Ok(())
}

/// Appends one CSV line (with its newline) for `row` to `line`.
fn format_row(line: &mut String, row: &LogRow, phase_names: &[&str]) {
    let mut cells: Vec<Option<f64>> = Vec::with_capacity(16);
    cells.push(Some(row.t_s));
    cells.extend(row.uav_p.iter().map(|v| Some(*v)));
    cells.extend(row.uav_v.iter().map(|v| Some(*v)));
    cells.extend(row.ref_p.iter().map(|v| Some(*v)));
    cells.extend(row.car_p.iter().map(|v| Some(*v)));
    cells.push(Some(row.car_heading));
    cells.push(row.estimate_p.map(|e| e[0]));
    cells.push(row.estimate_p.map(|e| e[1]));
    for cell in cells {
        push_number(line, cell);
        line.push(',');
    }
    match phase_names.get(usize::from(row.phase)) {
        Some(name) => push_text(line, name),
        None => {
            // Writing to a String cannot fail.
            let _ = write!(line, "phase_{}", row.phase);
        }
    }
    line.push(',');
    push_number(line, Some(row.tracking_error_m));
    line.push(',');
    push_number(line, row.range_m);
    line.push('\n');
}

/// Appends a number in shortest round-trip form, or nothing for `None`.
fn push_number(line: &mut String, value: Option<f64>) {
    if let Some(v) = value {
        // Writing to a String cannot fail.
        let _ = write!(line, "{v}");
    }
}

/// Appends a text cell, quoted (RFC 4180) only when it holds a comma, a quote or a line break.
fn push_text(line: &mut String, text: &str) {
    if text.contains([',', '"', '\n', '\r']) {
        line.push('"');
        line.push_str(&text.replace('"', "\"\""));
        line.push('"');
    } else {
        line.push_str(text);
    }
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
        };
        let path = dir.path().join("one.csv");
        write_log_csv(&log, &path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let expected = format!(
            "0.5,1,-2.25,3,0,0.1,-0.5,1,-2,3.5,10,0,1.5,{},,,{},9.25,1.5",
            std::f64::consts::FRAC_PI_2,
            log.phase_names[2]
        );
        assert_eq!(text.lines().nth(1).unwrap(), expected);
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
        let mut s = String::new();
        push_text(&mut s, "a,b\"c");
        assert_eq!(s, "\"a,b\"\"c\"");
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
