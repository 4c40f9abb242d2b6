//! What differs between the two flight-controller stacks the bridge talks to.
//!
//! **Modes** travel as the heartbeat's `custom_mode` and are requested with
//! `MAV_CMD_DO_SET_MODE` (param1 = `MAV_MODE_FLAG_CUSTOM_MODE_ENABLED`, then the stack's numbers):
//! - PX4: `custom_mode = main_mode << 16 | sub_mode << 24`; OFFBOARD is main mode 6; the hold is
//!   AUTO (4) with sub-mode LOITER (3); LAND is AUTO/6, precision landing AUTO/PRECLAND (9). The
//!   command's param2 is the main mode, param3 the sub-mode.
//! - ArduCopter: `custom_mode` is the mode number: GUIDED_NOGPS 20 (attitude targets without a
//!   position estimate), BRAKE 17, LOITER 5, LAND 9 (a precision landing when `PLND_ENABLED`
//!   and a target arrives: it has no mode of its own); param2 is the number.
//!
//! **The attitude target** (`SET_ATTITUDE_TARGET`): PX4 uses the quaternion and, of the body
//! rates, only the yaw rate (the roll and pitch rates are marked ignored); ArduPilot uses all
//! three as feed-forward, reads `thrust` as a thrust only with `GUID_OPTIONS` bit 3 (otherwise as
//! a climb rate) and, unless `ATC_ANGLE_BOOST` is 0, scales it by 1/cos(tilt) itself.

use serde::{Deserialize, Serialize};

/// `MAV_MODE_FLAG_CUSTOM_MODE_ENABLED`.
pub const CUSTOM_MODE_ENABLED: u8 = 1;
/// `ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE`.
pub const IGNORE_ROLL_RATE: u8 = 1;
/// `ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE`.
pub const IGNORE_PITCH_RATE: u8 = 2;
/// `ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE`.
pub const IGNORE_YAW_RATE: u8 = 4;
/// `MAV_CMD_COMPONENT_ARM_DISARM` param2 that forces a disarm (the land detectors of both
/// stacks refuse a normal disarm on a moving roof).
pub const FORCE_DISARM_MAGIC: f32 = 21196.0;

const PX4_MAIN_AUTO: u32 = 4;
const PX4_MAIN_OFFBOARD: u32 = 6;
const PX4_SUB_LOITER: u32 = 3;
const PX4_SUB_LAND: u32 = 6;
const PX4_SUB_PRECLAND: u32 = 9;
const APM_LOITER: u32 = 5;
const APM_LAND: u32 = 9;
const APM_BRAKE: u32 = 17;
const APM_GUIDED_NOGPS: u32 = 20;

/// The flight-controller stack.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AutopilotKind {
    /// PX4.
    Px4,
    /// ArduPilot (ArduCopter).
    Ardupilot,
}

/// The modes the bridge cares about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlightMode {
    /// The companion commands attitude and thrust (PX4 OFFBOARD, ArduCopter GUIDED_NOGPS).
    Companion,
    /// The autopilot holds position on its own (PX4 AUTO.LOITER, ArduCopter BRAKE or LOITER).
    Hold,
    /// The autopilot lands on its own.
    Land,
    /// The autopilot lands on the target `LANDING_TARGET` reports (PX4 AUTO.PRECLAND; ArduCopter
    /// LAND, which a heartbeat reports as [`FlightMode::Land`]).
    PrecisionLand,
    /// Anything else (a pilot's mode): the companion does not command.
    Other(u32),
}

impl FlightMode {
    /// The name reports use (`companion`, `hold`, `land`, `other`).
    pub fn name(self) -> &'static str {
        match self {
            FlightMode::Companion => "companion",
            FlightMode::Hold => "hold",
            FlightMode::Land => "land",
            FlightMode::PrecisionLand => "precision_land",
            FlightMode::Other(_) => "other",
        }
    }
}

impl AutopilotKind {
    /// The name used on the command line (`px4`, `ardupilot`).
    pub fn name(self) -> &'static str {
        match self {
            AutopilotKind::Px4 => "px4",
            AutopilotKind::Ardupilot => "ardupilot",
        }
    }

    /// The heartbeat's `custom_mode` of `mode` (`Other` passes its number through).
    pub fn custom_mode(self, mode: FlightMode) -> u32 {
        let px4 = |main: u32, sub: u32| (main << 16) | (sub << 24);
        match (self, mode) {
            (AutopilotKind::Px4, FlightMode::Companion) => px4(PX4_MAIN_OFFBOARD, 0),
            (AutopilotKind::Px4, FlightMode::Hold) => px4(PX4_MAIN_AUTO, PX4_SUB_LOITER),
            (AutopilotKind::Px4, FlightMode::Land) => px4(PX4_MAIN_AUTO, PX4_SUB_LAND),
            (AutopilotKind::Px4, FlightMode::PrecisionLand) => px4(PX4_MAIN_AUTO, PX4_SUB_PRECLAND),
            (AutopilotKind::Ardupilot, FlightMode::Companion) => APM_GUIDED_NOGPS,
            (AutopilotKind::Ardupilot, FlightMode::Hold) => APM_BRAKE,
            (AutopilotKind::Ardupilot, FlightMode::Land | FlightMode::PrecisionLand) => APM_LAND,
            (_, FlightMode::Other(n)) => n,
        }
    }

    /// The mode a heartbeat's `custom_mode` says.
    pub fn decode(self, custom_mode: u32) -> FlightMode {
        match self {
            AutopilotKind::Px4 => {
                let (main, sub) = ((custom_mode >> 16) & 0xff, (custom_mode >> 24) & 0xff);
                match (main, sub) {
                    (PX4_MAIN_OFFBOARD, _) => FlightMode::Companion,
                    (PX4_MAIN_AUTO, PX4_SUB_LOITER) => FlightMode::Hold,
                    (PX4_MAIN_AUTO, PX4_SUB_LAND) => FlightMode::Land,
                    (PX4_MAIN_AUTO, PX4_SUB_PRECLAND) => FlightMode::PrecisionLand,
                    _ => FlightMode::Other(custom_mode),
                }
            }
            AutopilotKind::Ardupilot => match custom_mode {
                APM_GUIDED_NOGPS => FlightMode::Companion,
                APM_BRAKE | APM_LOITER => FlightMode::Hold,
                APM_LAND => FlightMode::Land,
                n => FlightMode::Other(n),
            },
        }
    }

    /// `MAV_CMD_DO_SET_MODE`'s params 1–3 for `mode`.
    pub fn set_mode_params(self, mode: FlightMode) -> [f32; 3] {
        let custom = self.custom_mode(mode);
        let base = f32::from(CUSTOM_MODE_ENABLED);
        match self {
            AutopilotKind::Px4 => [
                base,
                ((custom >> 16) & 0xff) as f32,
                ((custom >> 24) & 0xff) as f32,
            ],
            AutopilotKind::Ardupilot => [base, custom as f32, 0.0],
        }
    }

    /// The attitude target's type mask: which body rates the autopilot is told to ignore.
    pub fn attitude_type_mask(self) -> u8 {
        match self {
            AutopilotKind::Px4 => IGNORE_ROLL_RATE | IGNORE_PITCH_RATE,
            AutopilotKind::Ardupilot => 0,
        }
    }

    /// Whether the autopilot scales the commanded thrust by 1/cos(tilt) itself (ArduPilot's
    /// angle boost, unless `ATC_ANGLE_BOOST` = 0).
    pub fn boosts_thrust_with_tilt(self, angle_boost_param: f32) -> bool {
        self == AutopilotKind::Ardupilot && angle_boost_param != 0.0
    }

    /// The parameters the bridge depends on and what they must be.
    pub fn required_parameters(self) -> &'static [RequiredParameter] {
        match self {
            AutopilotKind::Px4 => &PX4_PARAMETERS,
            AutopilotKind::Ardupilot => &ARDUPILOT_PARAMETERS,
        }
    }

    /// The parameters the field guide recommends but the bridge does not depend on: a mismatch
    /// is a warning (`alight fly --json`: `parameter_warnings`), not a refusal.
    pub fn advised_parameters(self) -> &'static [RequiredParameter] {
        match self {
            AutopilotKind::Px4 => &PX4_ADVISED,
            AutopilotKind::Ardupilot => &ARDUPILOT_ADVISED,
        }
    }

    /// The parameters a precision landing on alight's `LANDING_TARGET` depends on
    /// (`alight fly --output landing-target`).
    pub fn landing_target_parameters(self) -> &'static [RequiredParameter] {
        match self {
            // PX4 takes a LOCAL_NED position as the target's pose without a parameter to set.
            AutopilotKind::Px4 => &[],
            AutopilotKind::Ardupilot => &ARDUPILOT_PRECLAND_PARAMETERS,
        }
    }
}

/// A MAVLink parameter id as text (its 16 bytes, NUL-padded; not UTF-8: empty).
pub fn parameter_name<const N: usize>(id: &mavlink::types::CharArray<N>) -> &str {
    id.to_str().unwrap_or_default().trim_end_matches('\0')
}

/// A parameter the bridge depends on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RequiredParameter {
    /// Its name (at most 16 characters, as MAVLink carries it).
    pub name: &'static str,
    /// What it must satisfy.
    pub rule: ParameterRule,
    /// Why.
    pub why: &'static str,
}

/// What a parameter must be.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParameterRule {
    /// Exactly this value.
    Equals(f32),
    /// At most this value.
    AtMost(f32),
    /// This bit set (an integer parameter).
    BitSet(u32),
    /// Anything but this value.
    Not(f32),
}

impl RequiredParameter {
    /// The mismatch of `value`, said in full (`None` when it satisfies the rule).
    pub fn mismatch(&self, value: f32) -> Option<String> {
        let ok = match self.rule {
            ParameterRule::Equals(v) => value == v,
            ParameterRule::AtMost(v) => value <= v,
            ParameterRule::BitSet(bit) => {
                value.is_finite() && value >= 0.0 && (value as u32) & (1 << bit) != 0
            }
            ParameterRule::Not(v) => value != v,
        };
        (!ok).then(|| {
            let want = match self.rule {
                ParameterRule::Equals(v) => format!("= {v}"),
                ParameterRule::AtMost(v) => format!("≤ {v}"),
                ParameterRule::BitSet(bit) => format!("with bit {bit} set"),
                ParameterRule::Not(v) => format!("other than {v}"),
            };
            format!("{} is {value}, must be {want}: {}", self.name, self.why)
        })
    }
}

const PX4_PARAMETERS: [RequiredParameter; 1] = [RequiredParameter {
    name: "COM_OF_LOSS_T",
    rule: ParameterRule::AtMost(1.0),
    why: "the autopilot must take over within a second when the companion's stream stops",
}];

const ARDUPILOT_PARAMETERS: [RequiredParameter; 2] = [
    RequiredParameter {
        name: "GUID_OPTIONS",
        rule: ParameterRule::BitSet(3),
        why: "without bit 3 the attitude target's thrust is read as a climb rate",
    },
    RequiredParameter {
        name: "ATC_ANGLE_BOOST",
        rule: ParameterRule::Equals(0.0),
        why: "the stack's thrust already holds the height in a tilt; a boost would add to it",
    },
];

const PX4_ADVISED: [RequiredParameter; 1] = [RequiredParameter {
    name: "COM_OBL_RC_ACT",
    rule: ParameterRule::Equals(5.0),
    why: "after the offboard loss the vehicle should hold (5) where it is, not return or land on the road",
}];

const ARDUPILOT_ADVISED: [RequiredParameter; 2] = [
    RequiredParameter {
        name: "GUID_TIMEOUT",
        rule: ParameterRule::AtMost(3.0),
        why: "after it the copter levels and holds its height but drifts with the wind: keep it short",
    },
    RequiredParameter {
        name: "SYSID_MYGCS",
        rule: ParameterRule::Not(1.0),
        why: "the GCS failsafe watches only this system: it must be the ground station, not the companion (system 1)",
    },
];

const ARDUPILOT_PRECLAND_PARAMETERS: [RequiredParameter; 3] = [
    RequiredParameter {
        name: "PLND_ENABLED",
        rule: ParameterRule::Equals(1.0),
        why: "precision landing must be on for LAND to use the target",
    },
    RequiredParameter {
        name: "PLND_TYPE",
        rule: ParameterRule::Equals(1.0),
        why: "the target comes as MAVLink LANDING_TARGET (type 1)",
    },
    RequiredParameter {
        name: "PLND_OPTIONS",
        rule: ParameterRule::BitSet(0),
        why: "bit 0 (moving target) makes the landing follow the car's velocity",
    },
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modes_round_trip_through_custom_mode() {
        for kind in [AutopilotKind::Px4, AutopilotKind::Ardupilot] {
            for mode in [FlightMode::Companion, FlightMode::Hold, FlightMode::Land] {
                assert_eq!(
                    kind.decode(kind.custom_mode(mode)),
                    mode,
                    "{kind:?} {mode:?}"
                );
            }
        }
        // The published numbers.
        assert_eq!(
            AutopilotKind::Px4.custom_mode(FlightMode::Companion),
            6 << 16
        );
        assert_eq!(
            AutopilotKind::Px4.custom_mode(FlightMode::Hold),
            (4 << 16) | (3 << 24)
        );
        assert_eq!(
            AutopilotKind::Ardupilot.custom_mode(FlightMode::Companion),
            20
        );
        // PX4 POSCTL (main 3) and ArduCopter STABILIZE (0) are a pilot's modes.
        assert_eq!(
            AutopilotKind::Px4.decode(3 << 16),
            FlightMode::Other(3 << 16)
        );
        assert_eq!(AutopilotKind::Ardupilot.decode(0), FlightMode::Other(0));
    }

    #[test]
    fn set_mode_params_carry_the_stacks_numbers() {
        assert_eq!(
            AutopilotKind::Px4.set_mode_params(FlightMode::Hold),
            [1.0, 4.0, 3.0]
        );
        assert_eq!(
            AutopilotKind::Ardupilot.set_mode_params(FlightMode::Companion),
            [1.0, 20.0, 0.0]
        );
    }

    #[test]
    fn parameter_rules_say_what_is_wrong_and_why() {
        let [guid, boost] = ARDUPILOT_PARAMETERS;
        assert!(guid.mismatch(8.0).is_none());
        assert!(guid.mismatch(9.0).is_none());
        let m = guid.mismatch(1.0).expect("bit 3 missing");
        assert!(
            m.contains("GUID_OPTIONS") && m.contains("climb rate"),
            "{m}"
        );
        assert!(boost.mismatch(0.0).is_none());
        assert!(boost.mismatch(1.0).is_some());
        assert!(PX4_PARAMETERS[0].mismatch(0.5).is_none());
        assert!(PX4_PARAMETERS[0].mismatch(5.0).is_some());
    }

    #[test]
    fn px4_ignores_roll_and_pitch_rates_ardupilot_takes_all() {
        assert_eq!(AutopilotKind::Px4.attitude_type_mask(), 3);
        assert_eq!(AutopilotKind::Ardupilot.attitude_type_mask(), 0);
        assert!(AutopilotKind::Ardupilot.boosts_thrust_with_tilt(1.0));
        assert!(!AutopilotKind::Ardupilot.boosts_thrust_with_tilt(0.0));
        assert!(!AutopilotKind::Px4.boosts_thrust_with_tilt(1.0));
    }
}
