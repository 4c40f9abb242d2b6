//! What `alight sim --out DIR` writes: the trajectory log as CSV ([`write_log_csv`], schema in
//! `docs/log.md`) and the plots of the trial ([`write_plots`]: top view, height and phase,
//! tracking error — after Figs. 17–19 of the paper), each as PNG and SVG.
//!
//! Nothing here panics on bad input: every failure is an [`OutputError`] naming the file or
//! directory concerned.

// Not yet called from `main` (the `--out` flag is wired separately); remove once it is.

pub mod csv;
pub mod plots;

pub use csv::write_log_csv;
pub use plots::write_plots;

use alight_harness::log::TrialLog;
use alight_msgs::road::Track;
use std::path::{Path, PathBuf};

/// File name of the CSV log inside the output directory.
pub const LOG_CSV_NAME: &str = "trajectory.csv";

/// A failure while writing the trial's outputs.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// A directory could not be created.
    #[error("cannot create directory {}: {source}", path.display())]
    CreateDir {
        /// The directory.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A file could not be created or written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The plotting library failed to draw or to save a plot (this includes an unwritable file).
    #[error("cannot draw plot {}: {message}", path.display())]
    Plot {
        /// The plot file.
        path: PathBuf,
        /// What the plotting library reported.
        message: String,
    },
    /// The bundled font could not be loaded.
    #[error("cannot load the bundled plot font (assets/DejaVuSans.ttf)")]
    Font,
    /// The log has no rows, so there is nothing to plot.
    #[error("cannot plot the log of scenario '{scenario}' (seed {seed}): it has no rows")]
    EmptyLog {
        /// The scenario of the log.
        scenario: String,
        /// The seed of the log.
        seed: u64,
    },
}

/// Writes everything for one trial into `dir` (created if needed): the CSV log
/// ([`LOG_CSV_NAME`]) and the plots of [`write_plots`]. Returns the files written, CSV first.
///
/// # Errors
/// As [`write_log_csv`] and [`write_plots`]; an empty log gives [`OutputError::EmptyLog`] after
/// the (header-only) CSV is written.
pub fn write_trial_outputs(
    log: &TrialLog,
    track: Option<&Track>,
    dir: &Path,
) -> Result<Vec<PathBuf>, OutputError> {
    let csv_path = dir.join(LOG_CSV_NAME);
    write_log_csv(log, &csv_path)?;
    let mut files = vec![csv_path];
    files.extend(write_plots(log, track, dir)?);
    Ok(files)
}

/// Creates `dir` and its parents.
fn create_dir(dir: &Path) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(|source| OutputError::CreateDir {
        path: dir.to_path_buf(),
        source,
    })
}

/// Creates the parent directory of the file `path`, if it has one.
fn create_parent_dir(path: &Path) -> Result<(), OutputError> {
    match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => create_dir(parent),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::test_support::{synthetic_log, TestDir};
    use super::*;

    #[test]
    fn trial_outputs_are_the_csv_and_six_plots() {
        let dir = TestDir::new("all");
        let out = dir.path().join("a").join("b");
        let files =
            write_trial_outputs(&synthetic_log(), Some(&Track::mbzirc2017()), &out).unwrap();
        assert_eq!(files.len(), 7);
        assert_eq!(files[0], out.join(LOG_CSV_NAME));
        assert!(files.iter().all(|f| f.is_file() && f.starts_with(&out)));
    }
}

/// Shared by the tests of the output modules: a synthetic trial and temporary directories.
#[cfg(test)]
pub(crate) mod test_support {
    use alight_harness::log::{LogRow, TrialLog};
    use alight_msgs::road::Track;
    use std::path::{Path, PathBuf};

    /// The phase names, as the mission's state machine names them.
    pub const PHASES: [&str; 10] = [
        "takeoff",
        "fly_to_waiting_point",
        "wait",
        "align_horizontally",
        "descend",
        "align_for_landing",
        "land",
        "ascend_and_repeat",
        "failsafe",
        "landed",
    ];

    /// A temporary directory, removed on drop unless `ALIGHT_KEEP_TEST_OUTPUT` is set.
    pub struct TestDir(PathBuf);

    impl TestDir {
        pub fn new(name: &str) -> Self {
            let dir = std::env::temp_dir()
                .join(format!("alight-output-test-{}-{name}", std::process::id()));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            TestDir(dir)
        }

        pub fn path(&self) -> &Path {
            &self.0
        }
    }

    impl Drop for TestDir {
        fn drop(&mut self) {
            if std::env::var_os("ALIGHT_KEEP_TEST_OUTPUT").is_none() {
                let _ = std::fs::remove_dir_all(&self.0);
            }
        }
    }

    /// A UAV that takes off at the arena's south edge, flies to a waiting point, waits for the car
    /// on the MBZIRC figure 8, follows it and lands on it; logged at 20 Hz.
    pub fn synthetic_log() -> TrialLog {
        let track = Track::mbzirc2017();
        let car_speed = 15.0 / 3.6;
        let pad_z = 1.5;
        let dt = 0.05;
        let n = 1700;
        let start = [-10.0, -25.0, 0.0];
        let wait_p = [0.0, 0.0, 8.0];
        let mut rows = Vec::with_capacity(n);
        let mut uav = start;
        for i in 0..n {
            let t = i as f64 * dt;
            let s = car_speed * t + 60.0;
            let cp = track.point(s);
            let car = [cp.x, cp.y, pad_z];
            let phase: u8 = match t {
                t if t < 6.0 => 0,
                t if t < 18.0 => 1,
                t if t < 24.0 => 2,
                t if t < 34.0 => 3,
                t if t < 46.0 => 4,
                t if t < 60.0 => 5,
                t if t < 66.0 => 6,
                _ => 9,
            };
            let target = match phase {
                0 => [start[0], start[1], 8.0 * (t / 6.0)],
                1 | 2 => wait_p,
                3 => [car[0], car[1], 8.0],
                4 => [car[0], car[1], 8.0 - 4.0 * (t - 34.0) / 12.0],
                5 => [car[0], car[1], 4.0],
                6 => [car[0], car[1], 4.0 - (4.0 - pad_z) * (t - 60.0) / 6.0],
                _ => car,
            };
            let gain = if phase >= 6 { 1.0 } else { 0.08 };
            let prev = uav;
            for k in 0..3 {
                uav[k] += gain * (target[k] - uav[k]);
            }
            let vel = [
                (uav[0] - prev[0]) / dt,
                (uav[1] - prev[1]) / dt,
                (uav[2] - prev[2]) / dt,
            ];
            let tracking = (uav[0] - car[0]).hypot(uav[1] - car[1]);
            let estimate = (phase >= 2).then(|| {
                let wobble = 0.3 * (t * 1.3).sin();
                [car[0] + wobble, car[1] - 0.5 * wobble]
            });
            let over_car = tracking < 2.0;
            rows.push(LogRow {
                t_s: t,
                uav_p: uav,
                uav_v: vel,
                ref_p: target,
                car_p: car,
                car_heading: cp.heading,
                estimate_p: estimate,
                phase,
                tracking_error_m: tracking,
                range_m: Some(if over_car { uav[2] - pad_z } else { uav[2] }).filter(|r| *r < 10.0),
                tilt_deg: 5.0 * (t * 0.7).sin().abs(),
            });
        }
        TrialLog {
            scenario: "follow".to_string(),
            seed: 7,
            phase_names: PHASES.to_vec(),
            rows,
        }
    }
}
