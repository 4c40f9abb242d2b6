//! The trajectory log of a trial (`alight sim --out DIR`): one row per control period.
//!
//! Columns (all SI, world ENU; see `docs/log.md`): time; UAV position and velocity; the MPC
//! reference position; the true car (pad) position and heading; the car estimate (if tracking);
//! the state-machine phase; the horizontal UAV–car distance; the rangefinder reading.

/// One row of the log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogRow {
    /// Time since the start of the trial, s.
    pub t_s: f64,
    /// UAV position, m.
    pub uav_p: [f64; 3],
    /// UAV velocity, m/s.
    pub uav_v: [f64; 3],
    /// Reference position (the MPC's virtual UAV), m.
    pub ref_p: [f64; 3],
    /// True pad position, m.
    pub car_p: [f64; 3],
    /// True car heading, rad.
    pub car_heading: f64,
    /// Estimated pad position (x, y), m, when tracking.
    pub estimate_p: Option<[f64; 2]>,
    /// Index of the phase in [`TrialLog::phase_names`].
    pub phase: u8,
    /// Horizontal distance UAV–pad, m.
    pub tracking_error_m: f64,
    /// Rangefinder distance, m, when it has a return.
    pub range_m: Option<f64>,
    /// UAV tilt: the angle of its thrust axis from vertical (true), degrees.
    pub tilt_deg: f64,
}

/// The log: rows preallocated for the whole trial at start-up.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialLog {
    /// Scenario name.
    pub scenario: String,
    /// Seed.
    pub seed: u64,
    /// Names of the phases, indexed by [`LogRow::phase`].
    pub phase_names: Vec<&'static str>,
    /// The rows, in time order.
    pub rows: Vec<LogRow>,
}
