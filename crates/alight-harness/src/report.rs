//! The result of a landing mission trial, as `alight sim --json` prints it and `alight campaign`
//! writes it (one JSON line per trial).

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// How a mission trial ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Touched down on the pad within the limits: the magnetic legs hold.
    Landed,
    /// Touched the pad outside its limits (off the pad's edge, too fast sideways, too tilted) and
    /// slid or tipped off.
    FellOff,
    /// Hit the ground or the car's side, or touched down far too hard.
    Crashed,
    /// No landing within the time limit (15 minutes at MBZIRC).
    Timeout,
}

impl Outcome {
    /// All outcomes, in report order.
    pub const ALL: [Outcome; 4] = [
        Outcome::Landed,
        Outcome::FellOff,
        Outcome::Crashed,
        Outcome::Timeout,
    ];

    /// The name used in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Landed => "landed",
            Outcome::FellOff => "fell_off",
            Outcome::Crashed => "crashed",
            Outcome::Timeout => "timeout",
        }
    }
}

/// One mission trial. Field names are an interface (scripts read them): add, never rename.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissionReport {
    /// Scenario name.
    pub scenario: String,
    /// Seed.
    pub seed: u64,
    /// How it ended.
    pub outcome: Outcome,
    /// Time from the start of the trial to touchdown, s (`null` unless landed).
    pub landing_time_s: Option<f64>,
    /// Horizontal distance of the UAV's centre from the pad centre at touchdown, m.
    pub touchdown_error_m: Option<f64>,
    /// Speed of the UAV relative to the pad at touchdown, m/s.
    pub touchdown_relative_speed_mps: Option<f64>,
    /// When it fell off: the touchdown and the limits it broke (`null` otherwise).
    #[serde(default)]
    pub fall: Option<crate::contact::FallCause>,
    /// Lower bound on the landing time from the same start with perfect knowledge of the car's
    /// future and the same limits, s.
    pub oracle_landing_time_s: Option<f64>,
    /// Time spent in each phase of the state machine, s.
    pub phases: BTreeMap<String, f64>,
    /// Simulated time, s.
    pub sim_time_s: f64,
    /// Wall-clock time of the trial, s (the only non-deterministic field).
    pub wall_time_s: f64,
}
