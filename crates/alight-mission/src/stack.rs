//! The stack's one configuration: everything the onboard software needs and nothing of the world
//! that tests it. A field binary reads it from a TOML file ([`StackConfig::from_toml`]) without
//! linking the simulator; in simulation the scenario builds it from its stack tables, copying what
//! the stack believes about the pad, the airframe and the road from the world unless the scenario
//! overrides a belief (to test a wrong one).
//!
//! Tables: `[mission]`, `[mpc]`, `[controller]`, `[estimator]`, `[camera]` (intrinsics, mount),
//! `[vision]` (detector, state history), `[pad]` (the pad and its pattern), `[airframe]` (mass,
//! thrust, landing gear) and, when the road is known in advance, `[road]`.

use crate::config::MissionConfig;
use alight_control::mpc::MpcConfig;
use alight_control::so3::So3Config;
use alight_estimation::car_estimator::CarEstimatorConfig;
use alight_msgs::check;

use alight_vision::{CameraConfig, PatternGeometry, PerceptionConfig};
use serde::{Deserialize, Serialize};

/// What the stack believes about the landing pad and its pattern (`[pad]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PadConfig {
    /// Height of the pad above the ground, m (MBZIRC 2017: 1.5).
    pub height_m: f64,
    /// Side of the pattern's white square, m.
    pub square_side_m: f64,
    /// Outer diameter of the black ring, m.
    pub ring_outer_diameter_m: f64,
    /// Width of the ring, m.
    pub ring_width_m: f64,
    /// Width of the cross's bars, m.
    pub bar_width_m: f64,
    /// Tip-to-tip length of each bar of the cross, m.
    pub cross_length_m: f64,
}

impl Default for PadConfig {
    /// The MBZIRC 2017 pad: 1.5 m up, the pattern of [`PatternGeometry::default`].
    fn default() -> Self {
        PadConfig::from_pattern(1.5, &PatternGeometry::default())
    }
}

impl PadConfig {
    /// A pad at `height_m` carrying `pattern`.
    pub fn from_pattern(height_m: f64, pattern: &PatternGeometry) -> Self {
        PadConfig {
            height_m,
            square_side_m: pattern.square_side_m,
            ring_outer_diameter_m: pattern.ring_outer_diameter_m,
            ring_width_m: pattern.ring_width_m,
            bar_width_m: pattern.bar_width_m,
            cross_length_m: pattern.cross_length_m,
        }
    }

    /// The pattern, as the detector takes it.
    pub fn pattern(&self) -> PatternGeometry {
        PatternGeometry {
            square_side_m: self.square_side_m,
            ring_outer_diameter_m: self.ring_outer_diameter_m,
            ring_width_m: self.ring_width_m,
            bar_width_m: self.bar_width_m,
            cross_length_m: self.cross_length_m,
        }
    }
}

/// What the stack believes about its own airframe (`[airframe]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AirframeConfig {
    /// Take-off mass, kg.
    pub mass_kg: f64,
    /// Total maximum thrust of the rotors, N.
    pub max_thrust_n: f64,
    /// Distance from the centre of mass down to the bottom of the legs, m.
    pub leg_length_m: f64,
}

impl Default for AirframeConfig {
    /// The F550-class hexacopter: 3 kg, thrust-to-weight 1.7, 0.2 m legs.
    fn default() -> Self {
        AirframeConfig {
            mass_kg: 3.0,
            max_thrust_n: 1.7 * 3.0 * alight_msgs::GRAVITY_MPS2,
            leg_length_m: 0.2,
        }
    }
}

/// The road, when it is known in advance (`[road]`): the track prior uses it. The same
/// description as the world's `[car]` road keys (`track`, `straight_length_m`, `[figure8]`,
/// `[path]`), its points resolved.
pub type RoadConfig = alight_msgs::road_spec::RoadSpec;

/// The whole stack's configuration (module docs). Its default: the paper's values, the road
/// unknown.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StackConfig {
    /// The landing mission's state machine and strategy.
    pub mission: MissionConfig,
    /// The MPC tracker.
    pub mpc: MpcConfig,
    /// SO(3) state feedback.
    pub controller: So3Config,
    /// The car estimator and predictor.
    pub estimator: CarEstimatorConfig,
    /// The camera: calibration and mount.
    pub camera: CameraConfig,
    /// Perception: the detector and the state history it localises with.
    pub vision: PerceptionConfig,
    /// The pad and its pattern.
    pub pad: PadConfig,
    /// The airframe.
    pub airframe: AirframeConfig,
    /// The road, if known in advance (default: unknown, no track prior).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub road: Option<RoadConfig>,
}

/// Why a stack configuration could not be loaded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StackConfigError {
    /// Not valid TOML, an unknown key or a value of the wrong type.
    #[error("stack configuration {origin}: {message}")]
    Parse {
        /// File name.
        origin: String,
        /// The parser's message (it names the key and the line).
        message: String,
    },
    /// Values out of range.
    #[error("stack configuration {origin}: {}", problems.join("; "))]
    Invalid {
        /// File name.
        origin: String,
        /// One message per problem, each naming its key.
        problems: Vec<String>,
    },
}

impl StackConfig {
    /// Parse and validate TOML text; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, StackConfigError> {
        let config: StackConfig = toml::from_str(text).map_err(|e| StackConfigError::Parse {
            origin: origin.to_string(),
            message: e.to_string(),
        })?;
        let problems = config.problems();
        if problems.is_empty() {
            Ok(config)
        } else {
            Err(StackConfigError::Invalid {
                origin: origin.to_string(),
                problems,
            })
        }
    }

    /// As TOML (every key, the road only when known).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# cannot serialise: {e}"))
    }

    /// Every out-of-range value, each message naming its key.
    pub fn problems(&self) -> Vec<String> {
        let mut out = self.mission.problems("mission");
        if let Err(e) = self.mpc.validate() {
            out.push(e.to_string());
        }
        if let Err(e) = self.controller.validate() {
            out.push(e.to_string());
        }
        out.extend(self.estimator.problems("estimator"));
        out.extend(self.vision.problems("vision"));
        if let Err(e) = self.camera.intrinsics.to_camera() {
            out.push(match e {
                alight_vision::CameraError::Missing(k) => {
                    format!("camera.intrinsics.{k} is missing")
                }
                alight_vision::CameraError::Invalid { key, reason } => {
                    format!("camera.intrinsics.{key}: {reason}")
                }
            });
        }
        if let Some(p) = alight_vision::camera_size_problem(
            "camera.intrinsics",
            self.camera.intrinsics.image_width,
            self.camera.intrinsics.image_height,
        ) {
            out.push(p);
        }
        let o = self.camera.mount.offset_b;
        if !(o.iter().all(|c| c.is_finite()) && o.norm() <= 5.0) {
            out.push(format!(
                "camera.mount.offset_b must be finite and within 5 m of the centre of mass, got {:?}",
                [o.x, o.y, o.z]
            ));
        }
        let p = &self.pad;
        if !(0.0..=100.0).contains(&p.height_m) {
            out.push(format!(
                "pad.height_m must be in [0, 100], got {}",
                p.height_m
            ));
        }
        check::positive_at_most(
            "pad",
            &[
                ("square_side_m", p.square_side_m),
                ("ring_outer_diameter_m", p.ring_outer_diameter_m),
                ("ring_width_m", p.ring_width_m),
                ("bar_width_m", p.bar_width_m),
                ("cross_length_m", p.cross_length_m),
            ],
            alight_vision::detector::MAX_PATTERN_SIZE_M,
            &mut out,
        );
        if p.ring_outer_diameter_m > p.square_side_m
            || 2.0 * p.ring_width_m >= p.ring_outer_diameter_m
        {
            out.push(format!(
                "pad: the ring (outer diameter {} m, width {} m) must fit in the square ({} m) and \
                 be less than half as wide as it is across",
                p.ring_outer_diameter_m, p.ring_width_m, p.square_side_m
            ));
        }
        let a = &self.airframe;
        check::positive(
            "airframe",
            &[
                ("mass_kg", a.mass_kg),
                ("max_thrust_n", a.max_thrust_n),
                ("leg_length_m", a.leg_length_m),
            ],
            &mut out,
        );
        if a.max_thrust_n <= 1.05 * a.mass_kg * alight_msgs::GRAVITY_MPS2 {
            out.push(format!(
                "airframe.max_thrust_n must exceed 1.05 × the weight ({:.1} N), got {}",
                1.05 * a.mass_kg * alight_msgs::GRAVITY_MPS2,
                a.max_thrust_n
            ));
        }
        let m = &self.mission;
        if m.approach_height_m <= p.height_m + a.leg_length_m + 0.5 {
            out.push(format!(
                "mission.approach_height_m must be at least 0.5 m above the pad (pad.height_m + \
                 airframe.leg_length_m = {}), got {}",
                p.height_m + a.leg_length_m,
                m.approach_height_m
            ));
        }
        if let Some(r) = &self.road {
            if !(r.straight_length_m > 0.0 && r.straight_length_m <= 100_000.0) {
                out.push(format!(
                    "road.straight_length_m must be in (0, 100000], got {}",
                    r.straight_length_m
                ));
            } else {
                out.extend(r.problems("road"));
            }
        }
        out
    }

    /// The car tracker (estimator and predictor) of this stack: its estimator configuration on
    /// the pad's height, with the road's prior when the road is known.
    pub fn car_tracker(&self) -> alight_estimation::car_estimator::CarTracker {
        // A road that fails `problems` gives no prior (a validated configuration always has one).
        let track = self.road.as_ref().and_then(|r| r.track().ok());
        // The five curvature regions fit any figure 8 (the track carries its geometry).
        let regions = track
            .as_ref()
            .is_some_and(|t| t.figure8_geometry().is_some());
        alight_estimation::car_estimator::CarTracker::new(&self.estimator_on_pad(), track, regions)
    }

    /// The estimator configuration with the pad's height (`[pad]`) filled in.
    pub fn estimator_on_pad(&self) -> CarEstimatorConfig {
        CarEstimatorConfig {
            pad_height_m: self.pad.height_m,
            ..self.estimator.clone()
        }
    }

    /// The height of the UAV's centre of mass above the ground with its legs on the pad, m.
    pub fn touchdown_height_m(&self) -> f64 {
        self.pad.height_m + self.airframe.leg_length_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alight_msgs::road::TrackKind;

    #[test]
    fn defaults_are_valid_and_round_trip() {
        let c = StackConfig {
            road: Some(RoadConfig::of_kind(TrackKind::Mbzirc2017, 2000.0)),
            ..StackConfig::default()
        };
        assert!(c.problems().is_empty(), "{:?}", c.problems());
        let text = c.to_toml();
        assert_eq!(StackConfig::from_toml(&text, "default").expect("valid"), c);
        for table in [
            "[mission]",
            "[mpc]",
            "[controller]",
            "[estimator]",
            "[camera",
            "[vision",
            "[pad]",
            "[airframe]",
            "[road]",
        ] {
            assert!(text.contains(table), "{table} missing from\n{text}");
        }
        let no_road = StackConfig {
            road: None,
            ..StackConfig::default()
        };
        let text = no_road.to_toml();
        assert!(!text.contains("[road]"));
        assert_eq!(
            StackConfig::from_toml(&text, "t").expect("valid").road,
            None
        );
    }

    #[test]
    fn errors_name_the_key() {
        let e = StackConfig::from_toml("[pad]\nheight = 1.0\n", "f.toml").unwrap_err();
        assert!(
            e.to_string().contains("height") && e.to_string().contains("f.toml"),
            "{e}"
        );
        let e = StackConfig::from_toml("[pad]\nheight_m = 3.4\n", "f.toml").unwrap_err();
        assert!(e.to_string().contains("mission.approach_height_m"), "{e}");
        let e = StackConfig::from_toml("[airframe]\nmax_thrust_n = 20.0\n", "f").unwrap_err();
        assert!(e.to_string().contains("airframe.max_thrust_n"), "{e}");
        let e = StackConfig::from_toml("[vision]\nstate_history_s = 0.1\n", "f").unwrap_err();
        assert!(e.to_string().contains("vision.state_history_s"), "{e}");
        let e = StackConfig::from_toml("[vision.detector.pattern]\nsquare_side_m = 2\n", "f")
            .unwrap_err();
        assert!(
            e.to_string().contains("pattern"),
            "the pattern is stated in [pad]: {e}"
        );
    }

    #[test]
    fn the_pad_carries_the_pattern() {
        let pad = PadConfig {
            ring_outer_diameter_m: 0.8,
            ..PadConfig::default()
        };
        assert_eq!(pad.pattern().ring_outer_diameter_m, 0.8);
        assert_eq!(PadConfig::from_pattern(pad.height_m, &pad.pattern()), pad);
    }
}
