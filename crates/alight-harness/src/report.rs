//! The result of a trial, as `alight sim --json` prints it and `alight campaign` writes it (one
//! JSON line per trial). Field names are an interface (scripts read them): add, never rename;
//! [`SCHEMA_VERSION`] counts the additions.

use alight_sim::contact::FallCause;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The version of every JSON document alight writes (`schema_version`). 1: the reports before it
/// had the field; 2: `schema_version`, `task`, `camera`, `phase_sequence`, `metrics`,
/// `belief_overrides`, and the `completed` outcome.
pub const SCHEMA_VERSION: u32 = 2;

/// How a trial ended.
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
    /// A task (hover, step, follow) that flew to its end.
    Completed,
}

impl Outcome {
    /// All outcomes, in report order.
    pub const ALL: [Outcome; 5] = [
        Outcome::Landed,
        Outcome::FellOff,
        Outcome::Crashed,
        Outcome::Timeout,
        Outcome::Completed,
    ];

    /// The name used in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Landed => "landed",
            Outcome::FellOff => "fell_off",
            Outcome::Crashed => "crashed",
            Outcome::Timeout => "timeout",
            Outcome::Completed => "completed",
        }
    }
}

/// One stay in a phase of the state machine, in the order they happened.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhaseSpan {
    /// The phase's name (as in `trajectory.csv`).
    pub phase: String,
    /// When it began, s.
    pub start_s: f64,
    /// How long it lasted, s.
    pub duration_s: f64,
}

fn default_state_source() -> String {
    "truth".to_string()
}

fn schema_v1() -> u32 {
    1
}

/// One trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialReport {
    /// [`SCHEMA_VERSION`] of the writer (1 for files written before the field).
    #[serde(default = "schema_v1")]
    pub schema_version: u32,
    /// Scenario name.
    pub scenario: String,
    /// Seed.
    pub seed: u64,
    /// The task (`mission`, `hover`, `step`, `follow`).
    #[serde(default)]
    pub task: String,
    /// Where the detections came from: `stand-in` or `rendered`.
    #[serde(default)]
    pub camera: String,
    /// What the stack flew on: `fused` (§7's estimate), `fc` (the flight controller's odometry
    /// as it is) or `truth` (`[estimator.uav] source`).
    #[serde(default = "default_state_source")]
    pub uav_state_source: String,
    /// How it ended.
    pub outcome: Outcome,
    /// Time from the start of the trial to touchdown, s (`null` unless landed).
    pub landing_time_s: Option<f64>,
    /// Horizontal distance of the UAV's centre from the pad centre at touchdown, m.
    pub touchdown_error_m: Option<f64>,
    /// Speed of the UAV relative to the pad at touchdown, m/s.
    pub touchdown_relative_speed_mps: Option<f64>,
    /// When the stack switched its motors off (its touchdown detection), s after the touchdown
    /// (negative: before it, the UAV dropped onto the roof); `null` unless landed and detected
    /// within the magnets' hold (`TOUCHDOWN_DETECTION_LIMIT_S`).
    #[serde(default)]
    pub touchdown_detected_after_s: Option<f64>,
    /// When it fell off: the touchdown and the limits it broke (`null` otherwise).
    #[serde(default)]
    pub fall: Option<FallCause>,
    /// Lower bound on the landing time from the same start with perfect knowledge of the car's
    /// future and the same limits, s (missions).
    pub oracle_landing_time_s: Option<f64>,
    /// Time spent in each phase of the state machine, s.
    pub phases: BTreeMap<String, f64>,
    /// The phases in the order they happened, repeats included.
    #[serde(default)]
    pub phase_sequence: Vec<PhaseSpan>,
    /// Further metrics by name (the task's, the car tracker's, the camera's; `null` when
    /// undefined, e.g. a move that never settled).
    #[serde(default)]
    pub metrics: BTreeMap<String, Option<f64>>,
    /// The stack's beliefs this scenario sets against the world (`pad.height_m` → the value).
    #[serde(default)]
    pub belief_overrides: BTreeMap<String, f64>,
    /// Simulated time, s (after a landing: until the stack switched its motors off).
    pub sim_time_s: f64,
    /// Wall-clock time of the trial, s (the only non-deterministic field).
    pub wall_time_s: f64,
}

impl TrialReport {
    /// A metric, if defined.
    pub fn metric(&self, name: &str) -> Option<f64> {
        self.metrics.get(name).copied().flatten()
    }

    /// One line: scenario, seed, outcome and, when landed, the landing time and touchdown error.
    pub fn summary_line(&self) -> String {
        let mut s = format!(
            "{} seed {}: {} after {:.2} s",
            self.scenario,
            self.seed,
            self.outcome.name(),
            self.sim_time_s
        );
        if let (Some(t), Some(e)) = (self.landing_time_s, self.touchdown_error_m) {
            s.push_str(&format!(" (landed at {t:.2} s, {e:.3} m from the centre)"));
        }
        s
    }
}
