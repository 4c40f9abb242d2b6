//! The scenario: one TOML file → a stack configuration, a world configuration and a task.
//!
//! The file keeps one flat set of tables. Which belong to whom:
//!
//! | owner | tables |
//! |---|---|
//! | stack ([`StackConfig`]) | `[mission]`, `[mpc]`, `[controller]`, `[estimator]`, `[vision.detector]`, `vision.state_history_s`, `[pad]`, `[airframe]` |
//! | world ([`WorldConfig`]) | `physics_rate_hz`, `[vehicle]`, `[attitude]`, `[wind]`, `[car]`, `[contact]`, `[rangefinder]`, `[fc_odometry]`, `[rtk]`, `[camera]`, `[vision.render]`, `vision.source`, `vision.parallel_render` |
//! | trial | `name`, `task`, `[arena]`, `[hover]`, `[step]`, `[follow]` |
//!
//! The stack's camera description (intrinsics and mount) is the world's camera's; the stack's
//! road is the car's road when `car.known_in_advance`, with the rules' speed profile in the track
//! prior. Its beliefs about the pad and the airframe are copied from the world unless `[pad]` or
//! `[airframe]` give them ([`beliefs`]).
//!
//! Every table is `#[serde(default, deny_unknown_fields)]`: a missing key takes the documented
//! default (the paper's values, an F550-class hexacopter; a file without `task` flies the
//! mission), an unknown key is an error naming it, a key that stated a fact twice names where it
//! lives now ([`moved`]). An empty file (no key at all) is an error. Every value is checked: no NaN
//! or infinity anywhere, arrays as long as their key holds ([`input`]), and each key's range
//! (the `problems` of each table's struct), each message naming its dotted key.

pub mod beliefs;
pub mod builtin;
pub mod input;
pub mod moved;
pub mod road_file;
pub mod tasks;

pub use beliefs::{AirframeBelief, BeliefOverride, PadBelief};
pub use tasks::{ArenaConfig, FollowConfig, FollowSetpoint, HoverConfig, StepConfig, Task};

use alight_control::attitude::AttitudeGains;
use alight_control::mpc::MpcConfig;
use alight_control::so3::So3Config;
use alight_estimation::car_estimator::CarEstimatorConfig;
use alight_mission::{AirframeConfig, MissionConfig, PadConfig, StackConfig};
use alight_render::RenderConfig;
use alight_sim::car::CarConfig;
use alight_sim::contact::ContactConfig;
use alight_sim::sensors::{
    CameraSensorConfig, CameraSource, FcOdometryConfig, RangefinderConfig, RtkConfig,
};
use alight_sim::vehicle::VehicleConfig;
use alight_sim::wind::WindConfig;
use alight_sim::WorldConfig;
use alight_vision::{CameraConfig, DetectorConfig, PerceptionConfig};
use beliefs::believe;
use serde::{Deserialize, Serialize};

/// `[vision]`: the camera in the loop (world) and the stack's perception.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VisionTable {
    /// World: stand-in detections or rendered images.
    pub source: CameraSource,
    /// World: the rendered scene.
    pub render: RenderConfig,
    /// Stack: the landing-pattern detector.
    pub detector: DetectorConfig,
    /// Stack: how far back perception's state history reaches, s.
    pub state_history_s: f64,
    /// World: render each frame on rayon's pool (`alight sim --camera rendered` turns it on for
    /// its one trial; campaigns, which run a trial per core, leave it off; the images are the
    /// same).
    pub parallel_render: bool,
}

impl Default for VisionTable {
    fn default() -> Self {
        VisionTable {
            source: CameraSource::StandIn,
            render: RenderConfig::default(),
            detector: DetectorConfig::default(),
            state_history_s: PerceptionConfig::default().state_history_s,
            parallel_render: false,
        }
    }
}

/// A whole scenario (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// Name (shown in summaries and JSON).
    pub name: String,
    /// What the trial does.
    pub task: Task,
    /// World: physics (rigid body, motors, flight controller) rate, Hz. The control loop runs at
    /// 100 Hz.
    pub physics_rate_hz: f64,
    /// World: the multirotor.
    pub vehicle: VehicleConfig,
    /// World: the wind.
    pub wind: WindConfig,
    /// World: the car, its road and the pad's height.
    pub car: CarConfig,
    /// Stack: SO(3) state feedback.
    pub controller: So3Config,
    /// World: the flight controller's attitude loop.
    pub attitude: AttitudeGains,
    /// Stack: the MPC tracker.
    pub mpc: MpcConfig,
    /// World: the camera (calibration and mount, rate, stand-in model, faults).
    pub camera: CameraSensorConfig,
    /// Stack: the car estimator and predictor.
    pub estimator: CarEstimatorConfig,
    /// The camera in the loop and the stack's perception.
    pub vision: VisionTable,
    /// Stack: the landing mission's state machine and strategy.
    pub mission: MissionConfig,
    /// Stack: beliefs about the pad (copied from the world unless given).
    pub pad: PadBelief,
    /// Stack: beliefs about the airframe (copied from the world unless given).
    pub airframe: AirframeBelief,
    /// Trial: start and time limit of the mission.
    pub arena: ArenaConfig,
    /// World: the car's body, the pad's size, the landing gear and the touchdown rules.
    pub contact: ContactConfig,
    /// World: the rangefinder.
    pub rangefinder: RangefinderConfig,
    /// World: the flight controller's odometry (§7).
    pub fc_odometry: FcOdometryConfig,
    /// World: the RTK receiver (§7).
    pub rtk: RtkConfig,
    /// Trial: parameters of the hover task.
    pub hover: HoverConfig,
    /// Trial: parameters of the step task.
    pub step: StepConfig,
    /// Trial: parameters of the follow task.
    pub follow: FollowConfig,
}

impl Default for Scenario {
    /// The MBZIRC 2017 landing mission (the built-in `mbzirc2017`).
    fn default() -> Self {
        Scenario {
            name: "mbzirc2017".to_string(),
            task: Task::Mission,
            physics_rate_hz: 1000.0,
            vehicle: VehicleConfig::default(),
            wind: WindConfig::default(),
            car: CarConfig::default(),
            controller: So3Config::default(),
            attitude: AttitudeGains::default(),
            mpc: MpcConfig::default(),
            camera: CameraSensorConfig::default(),
            estimator: CarEstimatorConfig::default(),
            vision: VisionTable::default(),
            mission: MissionConfig::default(),
            pad: PadBelief::default(),
            airframe: AirframeBelief::default(),
            arena: ArenaConfig::default(),
            contact: ContactConfig::default(),
            rangefinder: RangefinderConfig::default(),
            fc_odometry: FcOdometryConfig::default(),
            rtk: RtkConfig::default(),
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
    /// A key that stated a fact a second time.
    #[error("scenario {origin}: `{key}` is no longer a key: {message}")]
    Moved {
        /// File or built-in name.
        origin: String,
        /// The old key.
        key: &'static str,
        /// Where the fact lives now.
        message: &'static str,
    },
    /// A text without a single key (an empty or blank file): never a hidden default task.
    #[error(
        "scenario {origin} is empty: it sets no key (give at least `name` and `task`; the default \
         mission is the built-in `mbzirc2017`)"
    )]
    Empty {
        /// File or built-in name.
        origin: String,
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
    #[error("unknown scenario `{0}` (built-in: {list}; or give a path to a .toml file)", list = builtin::names().join(", "))]
    Unknown(String),
}

/// Where the road files a scenario names are found.
enum RoadFiles {
    /// Files relative to this directory (a scenario file's).
    Dir(std::path::PathBuf),
    /// The files shipped with the built-in scenarios.
    Builtin,
}

impl RoadFiles {
    /// Reads `path.file` into `path.points_m` (and empties `file`), or says why it cannot, naming
    /// the key.
    fn resolve(&self, path: &mut alight_msgs::road_spec::PathConfig) -> Result<(), String> {
        if path.file.is_empty() {
            return Ok(());
        }
        let name = path.file.clone();
        let fail = |e: String| format!("car.path.file `{name}`: {e}");
        if !path.points_m.is_empty() {
            return Err(fail(
                "give the road as a file or as car.path.points_m, not both".to_string(),
            ));
        }
        let format = road_file::RoadFormat::of_path(&name).map_err(fail)?;
        let text = match self {
            RoadFiles::Builtin => builtin::road_file(&name)
                .map(str::to_string)
                .ok_or_else(|| fail("not a road file shipped with alight".to_string()))?,
            RoadFiles::Dir(dir) => alight_msgs::check::read_text_limited(
                &dir.join(&name),
                alight_msgs::check::MAX_INPUT_FILE_BYTES,
            )
            .map_err(|e| fail(e.to_string()))?,
        };
        path.points_m = road_file::read_points(&text, format, path.origin).map_err(fail)?;
        path.file.clear();
        Ok(())
    }
}

/// Names of the built-in scenarios.
pub fn builtin_names() -> Vec<&'static str> {
    builtin::names()
}

impl Scenario {
    /// Parse and validate TOML text; `origin` names it in errors.
    ///
    /// In order: TOML syntax (the message gives the line and column); an empty text (no key at
    /// all) is an error, not a hidden default; keys that moved; types and unknown keys (line and
    /// column again); then every value: no NaN or infinity anywhere, arrays exactly as long as
    /// their key holds, and each key's range ([`Scenario::problems`]).
    ///
    /// A road file (`car.path.file`) is read relative to the current directory; see
    /// [`Scenario::load`] for files relative to the scenario's.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, ScenarioError> {
        Scenario::from_toml_with_roads(text, origin, &RoadFiles::Dir(std::path::PathBuf::new()))
    }

    fn from_toml_with_roads(
        text: &str,
        origin: &str,
        roads: &RoadFiles,
    ) -> Result<Self, ScenarioError> {
        let parse_error = |message: String| ScenarioError::Parse {
            origin: origin.to_string(),
            message,
        };
        if text.len() as u64 > alight_msgs::check::MAX_INPUT_FILE_BYTES {
            return Err(parse_error(format!(
                "{} bytes, more than the {}-byte limit of a scenario",
                text.len(),
                alight_msgs::check::MAX_INPUT_FILE_BYTES
            )));
        }
        let table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| parse_error(e.to_string().trim_end().to_string()))?;
        if table.is_empty() {
            return Err(ScenarioError::Empty {
                origin: origin.to_string(),
            });
        }
        if let Some((key, message)) = moved::find_moved_key(&table) {
            return Err(ScenarioError::Moved {
                origin: origin.to_string(),
                key,
                message,
            });
        }
        let too_large = input::magnitude_problems(&table);
        if !too_large.is_empty() {
            return Err(ScenarioError::Invalid {
                origin: origin.to_string(),
                problems: too_large,
            });
        }
        let mut scenario: Scenario = toml::from_str(text)
            .map_err(|e: toml::de::Error| parse_error(e.to_string().trim_end().to_string()))?;
        let mut problems = input::problems(&table, &scenario);
        if problems.is_empty() {
            if let Err(p) = roads.resolve(&mut scenario.car.path) {
                problems.push(p);
            }
        }
        if problems.is_empty() {
            problems = scenario.problems();
        }
        if problems.is_empty() {
            Ok(scenario)
        } else {
            Err(ScenarioError::Invalid {
                origin: origin.to_string(),
                problems,
            })
        }
    }

    /// A built-in scenario by name, or a TOML file by path (at most
    /// [`alight_msgs::check::MAX_INPUT_FILE_BYTES`], read through `Read::take`).
    pub fn load(name_or_path: &str) -> Result<Self, ScenarioError> {
        if let Some(text) = builtin::text(name_or_path) {
            return Scenario::from_toml_with_roads(text, name_or_path, &RoadFiles::Builtin);
        }
        let path = std::path::Path::new(name_or_path);
        if path.extension().is_some_and(|e| e == "toml") || path.exists() {
            let text = alight_msgs::check::read_text_limited(
                path,
                alight_msgs::check::MAX_INPUT_FILE_BYTES,
            )
            .map_err(|source| ScenarioError::Io {
                path: name_or_path.to_string(),
                source,
            })?;
            let dir = path.parent().map(std::path::Path::to_path_buf);
            return Scenario::from_toml_with_roads(
                &text,
                name_or_path,
                &RoadFiles::Dir(dir.unwrap_or_default()),
            );
        }
        Err(ScenarioError::Unknown(name_or_path.to_string()))
    }

    /// The scenario as TOML (every key; the belief tables only where the scenario gives them).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# cannot serialise: {e}"))
    }

    /// The world this scenario describes.
    pub fn world(&self) -> WorldConfig {
        WorldConfig {
            physics_rate_hz: self.physics_rate_hz,
            vehicle: self.vehicle.clone(),
            attitude: self.attitude.clone(),
            wind: self.wind.clone(),
            car: self.car.clone(),
            contact: self.contact.clone(),
            rangefinder: self.rangefinder.clone(),
            camera: self.camera.clone(),
            render: self.vision.render.clone(),
            camera_source: self.vision.source,
            parallel_render: self.vision.parallel_render,
            fc_odometry: self.fc_odometry.clone(),
            rtk: self.rtk.clone(),
        }
    }

    /// The stack this scenario flies.
    pub fn stack(&self) -> StackConfig {
        self.stack_and_overrides().0
    }

    /// The beliefs this scenario sets against the world.
    pub fn belief_overrides(&self) -> Vec<BeliefOverride> {
        self.stack_and_overrides().1
    }

    fn stack_and_overrides(&self) -> (StackConfig, Vec<BeliefOverride>) {
        let mut o = Vec::new();
        let (p, pattern) = (&self.pad, &self.vision.render.pattern);
        let pad = PadConfig {
            height_m: believe(
                p.height_m,
                "pad.height_m",
                "car.pad_height_m",
                self.car.pad_height_m,
                &mut o,
            ),
            square_side_m: believe(
                p.square_side_m,
                "pad.square_side_m",
                "contact.pad_size_m",
                self.contact.pad_size_m,
                &mut o,
            ),
            ring_outer_diameter_m: believe(
                p.ring_outer_diameter_m,
                "pad.ring_outer_diameter_m",
                "vision.render.pattern.ring_outer_diameter_m",
                pattern.ring_outer_diameter_m,
                &mut o,
            ),
            ring_width_m: believe(
                p.ring_width_m,
                "pad.ring_width_m",
                "vision.render.pattern.ring_width_m",
                pattern.ring_width_m,
                &mut o,
            ),
            bar_width_m: believe(
                p.bar_width_m,
                "pad.bar_width_m",
                "vision.render.pattern.cross_width_m",
                pattern.cross_width_m,
                &mut o,
            ),
            cross_length_m: believe(
                p.cross_length_m,
                "pad.cross_length_m",
                "vision.render.pattern.cross_length_m",
                pattern.cross_length_m,
                &mut o,
            ),
        };
        let a = &self.airframe;
        let airframe = AirframeConfig {
            mass_kg: believe(
                a.mass_kg,
                "airframe.mass_kg",
                "vehicle.mass_kg",
                self.vehicle.mass_kg,
                &mut o,
            ),
            max_thrust_n: believe(
                a.max_thrust_n,
                "airframe.max_thrust_n",
                "vehicle.thrust_to_weight × weight",
                self.vehicle.max_thrust_n(),
                &mut o,
            ),
            leg_length_m: believe(
                a.leg_length_m,
                "airframe.leg_length_m",
                "contact.leg_length_m",
                self.contact.leg_length_m,
                &mut o,
            ),
        };
        let stack = StackConfig {
            mission: self.mission.clone(),
            mpc: self.mpc.clone(),
            controller: self.controller.clone(),
            estimator: self.estimator_for_flight(),
            camera: CameraConfig {
                intrinsics: self.camera.intrinsics.clone(),
                mount: self.camera.mount,
            },
            vision: PerceptionConfig {
                detector: self.vision.detector,
                state_history_s: self.vision.state_history_s,
            },
            pad,
            airframe,
            road: self.car.known_in_advance.then(|| self.car.road()),
        };
        (stack, o)
    }

    /// The estimator configuration the UAV flies with: when the road is known in advance, the
    /// rules' speed profile joins the track prior (unless the scenario gives one itself).
    fn estimator_for_flight(&self) -> CarEstimatorConfig {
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

    /// Every out-of-range value, each message naming its key: the world's, the stack's, the
    /// trial's.
    pub fn problems(&self) -> Vec<String> {
        let mut out = self.world().problems();
        out.extend(self.stack().problems());
        out.extend(tasks::problems(
            &self.arena,
            &self.hover,
            &self.step,
            &self.follow,
        ));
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
        let text = Scenario::default().to_toml();
        assert_eq!(
            Scenario::from_toml(&text, "default").expect("roundtrip"),
            Scenario::default()
        );
        for blank in ["", "\n  \n", "# only a comment\n"] {
            let e = Scenario::from_toml(blank, "empty.toml").expect_err("no hidden default");
            assert!(
                matches!(e, ScenarioError::Empty { .. }) && e.to_string().contains("is empty"),
                "{e}"
            );
        }
        assert_eq!(
            Scenario::from_toml("task = \"mission\"\n", "t").expect("the default mission"),
            Scenario::default()
        );
        assert_eq!(
            Scenario::load("mbzirc2017").expect("built-in"),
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

    #[test]
    fn a_fact_is_stated_once_and_believed_unless_overridden() {
        let s = Scenario::from_toml("[car]\npad_height_m = 1.2\n", "t").expect("valid");
        assert_eq!(s.world().pad().height_m, 1.2);
        assert_eq!(s.stack().pad.height_m, 1.2, "the belief follows the world");
        assert_eq!(s.stack().estimator_on_pad().pad_height_m, 1.2);
        assert!(s.belief_overrides().is_empty());
        let s = Scenario::from_toml("[contact]\nleg_length_m = 0.3\npad_size_m = 1.4\n", "t")
            .expect("valid");
        assert_eq!(s.stack().airframe.leg_length_m, 0.3);
        assert_eq!(s.stack().pad.square_side_m, 1.4);
        assert_eq!(s.world().render_config().pattern.square_m, 1.4);
        // A wrong belief, on purpose: recorded.
        let s = Scenario::from_toml("[pad]\nheight_m = 1.3\n", "t").expect("valid");
        assert_eq!(
            (s.world().pad().height_m, s.stack().pad.height_m),
            (1.5, 1.3)
        );
        let o = s.belief_overrides();
        assert_eq!(o.len(), 1);
        assert_eq!(
            (o[0].key, o[0].value, o[0].world_value),
            ("pad.height_m", 1.3, 1.5)
        );
        // The old second statements say where the fact lives now.
        for (text, key) in [
            ("[mission]\npad_height_m = 1.2\n", "mission.pad_height_m"),
            (
                "[estimator]\npad_height_m = 1.2\n",
                "estimator.pad_height_m",
            ),
            ("[camera]\npad_height_m = 1.2\n", "camera.pad_height_m"),
            ("[camera]\npad_size_m = 1.2\n", "camera.pad_size_m"),
            (
                "[vision.render.pattern]\nsquare_m = 1.2\n",
                "vision.render.pattern.square_m",
            ),
            (
                "[vision.detector.pattern]\nring_width_m = 0.2\n",
                "vision.detector.pattern",
            ),
        ] {
            let e = Scenario::from_toml(text, "t").unwrap_err();
            assert!(
                matches!(e, ScenarioError::Moved { key: k, .. } if k == key),
                "{text}: {e}"
            );
        }
    }

    #[test]
    fn the_stack_copies_the_camera_and_the_known_road() {
        let s = Scenario::load("unknown-road").expect("built-in");
        assert_eq!(s.stack().road, None);
        let s = Scenario::default();
        let stack = s.stack();
        assert_eq!(stack.road.as_ref().map(|r| r.track), Some(s.car.track));
        assert_eq!(stack.camera.intrinsics, s.camera.intrinsics);
        assert_eq!(
            stack.estimator.predictor.prior.speed_profile.len(),
            s.car.speed_profile.len()
        );
        let toml = stack.to_toml();
        assert_eq!(
            StackConfig::from_toml(&toml, "stack").expect("valid"),
            stack
        );
    }
}
