//! The task tables of a scenario: what a trial does (`task`), and the parameters of the mission's
//! arena and of the hover, step and follow tasks.

use serde::{Deserialize, Serialize};

/// What the trial does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Task {
    /// Hold a point in wind.
    Hover,
    /// A positioning move under the constraints.
    Step,
    /// Follow the car at a fixed altitude (its true future trajectory or the predictor's).
    Follow,
    /// The landing mission: from the ground to the pad on the moving car.
    Mission,
}

impl Task {
    /// The name used in scenario files and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Task::Hover => "hover",
            Task::Step => "step",
            Task::Follow => "follow",
            Task::Mission => "mission",
        }
    }
}

/// `[arena]`: where the mission starts and how long it may take.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArenaConfig {
    /// Start of the UAV, on the ground: 5 m inside the middle of the 90 × 60 m arena's south edge.
    pub start_m: [f64; 3],
    /// Time limit of a trial, s (MBZIRC: 15 minutes).
    pub duration_s: f64,
}

impl Default for ArenaConfig {
    fn default() -> Self {
        ArenaConfig {
            start_m: [0.0, -25.0, 0.0],
            duration_s: 900.0,
        }
    }
}

/// `[hover]`: hold `position_m`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HoverConfig {
    /// The point to hold, world ENU, m.
    pub position_m: [f64; 3],
    /// Trial length, s.
    pub duration_s: f64,
    /// Time for the integrators to settle before the error is counted, s.
    pub settle_s: f64,
}

impl Default for HoverConfig {
    fn default() -> Self {
        HoverConfig {
            position_m: [0.0, 0.0, 5.0],
            duration_s: 60.0,
            settle_s: 20.0,
        }
    }
}

/// `[step]`: start at rest at `start_m`, command `target_m` at `command_at_s`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StepConfig {
    /// Start, world ENU, m.
    pub start_m: [f64; 3],
    /// Target, world ENU, m.
    pub target_m: [f64; 3],
    /// When the move is commanded, s.
    pub command_at_s: f64,
    /// Trial length, s.
    pub duration_s: f64,
    /// Settled means within this distance of the target from then on, m.
    pub settle_band_m: f64,
}

impl Default for StepConfig {
    fn default() -> Self {
        StepConfig {
            start_m: [-15.0, 0.0, 5.0],
            target_m: [15.0, 0.0, 5.0],
            command_at_s: 1.0,
            duration_s: 20.0,
            settle_band_m: 0.1,
        }
    }
}

/// What the MPC follows in the follow task.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FollowSetpoint {
    /// The car's true future trajectory (issue 2's `follow`).
    #[default]
    Truth,
    /// The car predictor's trajectory, built from the camera stand-in's detections.
    Estimated,
}

/// `[follow]`: follow the car at `altitude_m`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FollowConfig {
    /// Flight altitude above the ground, m.
    pub altitude_m: f64,
    /// Trial length in laps of the track (closed roads) …
    pub laps: f64,
    /// … or in seconds when the road is open.
    pub duration_s: f64,
    /// The error is counted from the first time the UAV is within this horizontal distance, m.
    pub count_within_m: f64,
    /// Start above the car moving with it (`true`), or at rest above the car's start (`false`).
    pub flying_start: bool,
    /// What the MPC follows.
    pub setpoint: FollowSetpoint,
}

impl Default for FollowConfig {
    fn default() -> Self {
        FollowConfig {
            altitude_m: 8.0,
            laps: 2.0,
            duration_s: 120.0,
            count_within_m: 1.0,
            flying_start: true,
            setpoint: FollowSetpoint::Truth,
        }
    }
}

/// Problems with the task tables, each naming its key.
pub fn problems(
    arena: &ArenaConfig,
    hover: &HoverConfig,
    step: &StepConfig,
    follow: &FollowConfig,
) -> Vec<String> {
    let mut out = Vec::new();
    if !(arena.duration_s > 0.0 && arena.duration_s <= 7200.0) {
        out.push(format!(
            "arena.duration_s must be in (0, 7200], got {}",
            arena.duration_s
        ));
    }
    if arena.start_m.iter().any(|x| !x.is_finite()) || !(0.0..=50.0).contains(&arena.start_m[2]) {
        out.push(format!(
            "arena.start_m must be finite with z in [0, 50], got {:?}",
            arena.start_m
        ));
    }
    let durations = [
        ("hover.duration_s", hover.duration_s),
        ("step.duration_s", step.duration_s),
        ("follow.duration_s", follow.duration_s),
        ("follow.laps", follow.laps),
        ("step.settle_band_m", step.settle_band_m),
        ("follow.count_within_m", follow.count_within_m),
    ];
    for (k, v) in durations {
        if !(v > 0.0 && v <= 3600.0) {
            out.push(format!("{k} must be in (0, 3600], got {v}"));
        }
    }
    if !(0.0..hover.duration_s).contains(&hover.settle_s) {
        out.push(format!(
            "hover.settle_s must be in [0, hover.duration_s), got {}",
            hover.settle_s
        ));
    }
    if !(0.0..step.duration_s).contains(&step.command_at_s) {
        out.push(format!(
            "step.command_at_s must be in [0, step.duration_s), got {}",
            step.command_at_s
        ));
    }
    if !(2.0..=100.0).contains(&follow.altitude_m) {
        out.push(format!(
            "follow.altitude_m must be in [2, 100], got {}",
            follow.altitude_m
        ));
    }
    for (k, p) in [
        ("hover.position_m", hover.position_m),
        ("step.start_m", step.start_m),
        ("step.target_m", step.target_m),
    ] {
        if p.iter().any(|x| !x.is_finite()) || !(0.5..=200.0).contains(&p[2]) {
            out.push(format!(
                "{k} must be finite with z in [0.5, 200] m, got {p:?}"
            ));
        }
    }
    out
}
