//! The scenario: one TOML file → typed, validated configuration (DESIGN.md §2 "Config").
//!
//! Every table is `#[serde(default, deny_unknown_fields)]`: a missing key takes the documented
//! default (the paper's values, an F550-class hexacopter), an unknown key is an error naming it.

use crate::camera_standin::CameraStandInConfig;
use crate::car::CarConfig;
use crate::contact::{ContactConfig, RangefinderConfig};
use crate::rendered_camera::VisionConfig;
use crate::vehicle::VehicleConfig;
use crate::wind::WindConfig;
use alight_control::attitude::AttitudeGains;
use alight_control::mpc::MpcConfig;
use alight_control::so3::So3Config;
use alight_estimation::car_estimator::CarEstimatorConfig;
use alight_mission::MissionConfig;
use serde::{Deserialize, Serialize};

/// What the trial does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Task {
    /// Hold a point in wind.
    Hover,
    /// A positioning move under the constraints.
    Step,
    /// Follow the car, given its true future trajectory as the setpoint.
    Follow,
    /// The landing mission: from the ground to the pad on the moving car.
    Mission,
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

/// A whole scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// Name (shown in summaries and JSON).
    pub name: String,
    /// What the trial does.
    pub task: Task,
    /// Physics (rigid body, motors, flight controller) rate, Hz. The control loop runs at 100 Hz.
    pub physics_rate_hz: f64,
    /// The multirotor.
    pub vehicle: VehicleConfig,
    /// The wind.
    pub wind: WindConfig,
    /// The car and its road.
    pub car: CarConfig,
    /// SO(3) state feedback.
    pub controller: So3Config,
    /// The flight controller's attitude loop.
    pub attitude: AttitudeGains,
    /// The MPC tracker.
    pub mpc: MpcConfig,
    /// The camera stand-in (geometric detections of the landing pattern).
    pub camera: CameraStandInConfig,
    /// The car estimator and predictor.
    pub estimator: CarEstimatorConfig,
    /// The camera in the loop: stand-in or rendered images through the detector.
    pub vision: VisionConfig,
    /// The landing mission's state machine and strategy.
    pub mission: MissionConfig,
    /// Start and time limit of the mission.
    pub arena: ArenaConfig,
    /// The car's body and the touchdown rules.
    pub contact: ContactConfig,
    /// The rangefinder.
    pub rangefinder: RangefinderConfig,
    /// Parameters of the hover task.
    pub hover: HoverConfig,
    /// Parameters of the step task.
    pub step: StepConfig,
    /// Parameters of the follow task.
    pub follow: FollowConfig,
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            name: "follow".to_string(),
            task: Task::Follow,
            physics_rate_hz: 1000.0,
            vehicle: VehicleConfig::default(),
            wind: WindConfig::default(),
            car: CarConfig::default(),
            controller: So3Config::default(),
            attitude: AttitudeGains::default(),
            mpc: MpcConfig::default(),
            camera: CameraStandInConfig::default(),
            estimator: CarEstimatorConfig::default(),
            vision: VisionConfig::default(),
            mission: MissionConfig::default(),
            arena: ArenaConfig::default(),
            contact: ContactConfig::default(),
            rangefinder: RangefinderConfig::default(),
            hover: HoverConfig::default(),
            step: StepConfig::default(),
            follow: FollowConfig::default(),
        }
    }
}

/// Why a scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario file {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// Not valid TOML, an unknown key, or a value of the wrong type.
    #[error("scenario {origin}: {message}")]
    Parse {
        /// File or built-in name.
        origin: String,
        /// The parser's message (it names the key and the line).
        message: String,
    },
    /// Values out of range.
    #[error("scenario {origin}: {}", problems.join("; "))]
    Invalid {
        /// File or built-in name.
        origin: String,
        /// One message per problem, each naming its key.
        problems: Vec<String>,
    },
    /// No built-in scenario of this name and no such file.
    #[error("unknown scenario `{0}` (built-in: {list}; or give a path to a .toml file)", list = builtin_names().join(", "))]
    Unknown(String),
}

/// The scenarios shipped with alight (the files in `scenarios/`, embedded at build time).
const BUILTIN: &[(&str, &str)] = &[
    ("hover", include_str!("../../../scenarios/hover.toml")),
    ("step", include_str!("../../../scenarios/step.toml")),
    ("follow", include_str!("../../../scenarios/follow.toml")),
    (
        "follow-wind",
        include_str!("../../../scenarios/follow-wind.toml"),
    ),
    (
        "follow-estimated",
        include_str!("../../../scenarios/follow-estimated.toml"),
    ),
    (
        "spline-road",
        include_str!("../../../scenarios/spline-road.toml"),
    ),
    (
        "mbzirc2017",
        include_str!("../../../scenarios/mbzirc2017.toml"),
    ),
    (
        "mbzirc2017-wind",
        include_str!("../../../scenarios/mbzirc2017-wind.toml"),
    ),
    (
        "mbzirc2017-gantry",
        include_str!("../../../scenarios/mbzirc2017-gantry.toml"),
    ),
    (
        "mbzirc2017-baseline",
        include_str!("../../../scenarios/mbzirc2017-baseline.toml"),
    ),
    (
        "straight-road-50kmh",
        include_str!("../../../scenarios/straight-road-50kmh.toml"),
    ),
    (
        "unknown-road",
        include_str!("../../../scenarios/unknown-road.toml"),
    ),
];

/// Names of the built-in scenarios.
pub fn builtin_names() -> Vec<&'static str> {
    BUILTIN.iter().map(|(n, _)| *n).collect()
}

impl Scenario {
    /// Parse and validate TOML text; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, ScenarioError> {
        let scenario: Scenario = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            origin: origin.to_string(),
            message: e.to_string(),
        })?;
        let problems = scenario.problems();
        if problems.is_empty() {
            Ok(scenario)
        } else {
            Err(ScenarioError::Invalid {
                origin: origin.to_string(),
                problems,
            })
        }
    }

    /// A built-in scenario by name, or a TOML file by path.
    pub fn load(name_or_path: &str) -> Result<Self, ScenarioError> {
        if let Some((name, text)) = BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
            return Scenario::from_toml(text, name);
        }
        let path = std::path::Path::new(name_or_path);
        if path.extension().is_some_and(|e| e == "toml") || path.exists() {
            let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
                path: name_or_path.to_string(),
                source,
            })?;
            return Scenario::from_toml(&text, name_or_path);
        }
        Err(ScenarioError::Unknown(name_or_path.to_string()))
    }

    /// The estimator configuration the UAV flies with: when the road is known in advance, the
    /// rules' speed profile joins the track prior (unless the scenario gives one itself).
    pub fn estimator_for_flight(&self) -> CarEstimatorConfig {
        let mut e = self.estimator.clone();
        if self.car.known_in_advance && e.predictor.prior.speed_profile.is_empty() {
            e.predictor.prior.speed_profile = self
                .car
                .speed_profile
                .iter()
                .map(|s| [s.from_s, s.speed_kmh / 3.6])
                .collect();
        }
        e
    }

    /// The full default configuration as TOML.
    pub fn default_toml() -> String {
        toml::to_string(&Scenario::default()).unwrap_or_else(|e| format!("# cannot serialise: {e}"))
    }

    /// Every out-of-range value, each message naming its key.
    pub fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        if !(200.0..=10_000.0).contains(&self.physics_rate_hz)
            || (1e9 / self.physics_rate_hz).round() as i64 % 1_000 != 0
            || (1e7 as i64) % ((1e9 / self.physics_rate_hz).round() as i64) != 0
        {
            out.push(format!(
                "physics_rate_hz must be in [200, 10000] and divide the 100 Hz control period evenly, got {}",
                self.physics_rate_hz
            ));
        }
        out.extend(self.vehicle.problems());
        out.extend(self.wind.problems());
        out.extend(self.car.problems());
        out.extend(self.camera.problems());
        out.extend(self.estimator.problems("estimator"));
        out.extend(self.mission.problems("mission"));
        if let Err(e) = self.vision.render.validate() {
            out.push(format!("vision.render: {e}"));
        }
        if let Err(e) = self.vision.detector.validate() {
            out.push(format!("vision.detector: {e}"));
        }
        out.extend(self.contact.problems());
        if !(self.arena.duration_s > 0.0 && self.arena.duration_s <= 7200.0) {
            out.push(format!(
                "arena.duration_s must be in (0, 7200], got {}",
                self.arena.duration_s
            ));
        }
        if self.arena.start_m.iter().any(|x| !x.is_finite())
            || !(0.0..=50.0).contains(&self.arena.start_m[2])
        {
            out.push(format!(
                "arena.start_m must be finite with z in [0, 50], got {:?}",
                self.arena.start_m
            ));
        }
        if !(self.rangefinder.max_range_m > 0.0 && self.rangefinder.offset_m >= 0.0) {
            out.push(
                "rangefinder.max_range_m must be > 0 and rangefinder.offset_m ≥ 0".to_string(),
            );
        }
        if let Err(e) = self.controller.validate() {
            out.push(e.to_string());
        }
        if let Err(e) = self.mpc.validate() {
            out.push(e.to_string());
        }
        let attitude = [
            (
                "attitude_gain_roll_pitch",
                self.attitude.attitude_gain_roll_pitch,
            ),
            ("attitude_gain_yaw", self.attitude.attitude_gain_yaw),
            ("rate_gain_roll_pitch", self.attitude.rate_gain_roll_pitch),
            ("rate_gain_yaw", self.attitude.rate_gain_yaw),
        ];
        for (k, v) in attitude {
            if !(v > 0.0 && v.is_finite()) {
                out.push(format!("attitude.{k} must be > 0, got {v}"));
            }
        }
        let durations = [
            ("hover.duration_s", self.hover.duration_s),
            ("step.duration_s", self.step.duration_s),
            ("follow.duration_s", self.follow.duration_s),
            ("follow.laps", self.follow.laps),
            ("step.settle_band_m", self.step.settle_band_m),
            ("follow.count_within_m", self.follow.count_within_m),
        ];
        for (k, v) in durations {
            if !(v > 0.0 && v <= 3600.0) {
                out.push(format!("{k} must be in (0, 3600], got {v}"));
            }
        }
        if !(0.0..self.hover.duration_s).contains(&self.hover.settle_s) {
            out.push(format!(
                "hover.settle_s must be in [0, hover.duration_s), got {}",
                self.hover.settle_s
            ));
        }
        if !(0.0..self.step.duration_s).contains(&self.step.command_at_s) {
            out.push(format!(
                "step.command_at_s must be in [0, step.duration_s), got {}",
                self.step.command_at_s
            ));
        }
        if !(2.0..=100.0).contains(&self.follow.altitude_m) {
            out.push(format!(
                "follow.altitude_m must be in [2, 100], got {}",
                self.follow.altitude_m
            ));
        }
        for (k, p) in [
            ("hover.position_m", self.hover.position_m),
            ("step.start_m", self.step.start_m),
            ("step.target_m", self.step.target_m),
        ] {
            if p.iter().any(|x| !x.is_finite()) || !(0.5..=200.0).contains(&p[2]) {
                out.push(format!(
                    "{k} must be finite with z in [0.5, 200] m, got {p:?}"
                ));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_load_and_defaults_roundtrip() {
        for name in builtin_names() {
            Scenario::load(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
        let text = Scenario::default_toml();
        assert_eq!(
            Scenario::from_toml(&text, "default").expect("roundtrip"),
            Scenario::default()
        );
    }

    #[test]
    fn errors_name_the_key() {
        let e = Scenario::from_toml("[vehicle]\nmass_kgg = 3.0\n", "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains("mass_kgg"), "{e}");
        let e = Scenario::from_toml("[vehicle]\nmass_kg = -3.0\n", "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains("vehicle.mass_kg"), "{e}");
        let e = Scenario::from_toml("task = \"dance\"\n", "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains("dance"), "{e}");
        let e = Scenario::from_toml("[wind]\nmean_speed_mps = \"fast\"\n", "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains("mean_speed_mps"), "{e}");
        assert!(matches!(
            Scenario::load("no-such-scenario"),
            Err(ScenarioError::Unknown(_))
        ));
    }
}
