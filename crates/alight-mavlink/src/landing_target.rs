//! `LANDING_TARGET`: the target as each autopilot's precision landing takes it, both ways (the
//! companion encodes, the simulator's emulated vehicle decodes).
//!
//! - **ArduPilot** takes the *measurement*: the vector from the vehicle to the target in body
//!   FRD at the exposure (`position_valid` = 1, `MAV_FRAME_BODY_FRD`, x/y/z in metres; the
//!   angles and the distance filled from it too). `time_usec` is the exposure time, but
//!   ArduPilot does not align it with its own clock: it takes the measurement as `PLND_LAG`
//!   seconds old and looks its attitude up there, so no prediction may be added on top.
//! - **PX4** takes a *position* in its own local NED frame (`MAV_FRAME_LOCAL_NED`, the frame of
//!   its ODOMETRY, whose origin and heading are its own): alight sends its prediction of the pad
//!   for the time of sending, turned into that frame.

use crate::frames::{enu_ned, flu_frd};
use alight_msgs::Vec3;
use mavlink::dialects::common::{LandingTargetType, MavBool, MavFrame, LANDING_TARGET_DATA};

/// A target as it travels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LandingTarget {
    /// From the vehicle to the target in body FLU (the stack's axes), m, seen at the exposure.
    Body {
        /// Exposure time, µs (the sender's clock).
        time_usec: u64,
        /// The vector, body FLU, m.
        v_b: Vec3,
    },
    /// The target's position in the autopilot's local frame, ENU axes, m.
    Local {
        /// When the position holds, µs (the autopilot's clock).
        time_usec: u64,
        /// The position, local ENU, m.
        p_local: Vec3,
    },
}

impl LandingTarget {
    /// As a MAVLink message.
    pub fn to_mavlink(&self) -> LANDING_TARGET_DATA {
        let base = LANDING_TARGET_DATA {
            mavtype: LandingTargetType::LANDING_TARGET_TYPE_VISION_FIDUCIAL,
            position_valid: MavBool::MAV_BOOL_TRUE,
            q: [1.0, 0.0, 0.0, 0.0],
            ..Default::default()
        };
        match *self {
            LandingTarget::Body { time_usec, v_b } => {
                let v = flu_frd(&v_b);
                let down = v.z.max(1e-3);
                LANDING_TARGET_DATA {
                    time_usec,
                    frame: MavFrame::MAV_FRAME_BODY_FRD,
                    x: v.x as f32,
                    y: v.y as f32,
                    z: v.z as f32,
                    // The image's x axis along the body's right, y along its back.
                    angle_x: v.y.atan2(down) as f32,
                    angle_y: (-v.x).atan2(down) as f32,
                    distance: v.norm() as f32,
                    ..base
                }
            }
            LandingTarget::Local { time_usec, p_local } => {
                let p = enu_ned(&p_local);
                LANDING_TARGET_DATA {
                    time_usec,
                    frame: MavFrame::MAV_FRAME_LOCAL_NED,
                    x: p.x as f32,
                    y: p.y as f32,
                    z: p.z as f32,
                    ..base
                }
            }
        }
    }

    /// From a MAVLink message (`None`: no position, another frame, or not finite).
    pub fn from_mavlink(d: &LANDING_TARGET_DATA) -> Option<Self> {
        if !d.position_valid.as_bool() {
            return None;
        }
        let v = Vec3::new(f64::from(d.x), f64::from(d.y), f64::from(d.z));
        if !v.iter().all(|c| c.is_finite()) {
            return None;
        }
        match d.frame {
            MavFrame::MAV_FRAME_BODY_FRD => Some(LandingTarget::Body {
                time_usec: d.time_usec,
                v_b: flu_frd(&v),
            }),
            MavFrame::MAV_FRAME_LOCAL_NED => Some(LandingTarget::Local {
                time_usec: d.time_usec,
                p_local: enu_ned(&v),
            }),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_forms_round_trip_through_the_message() {
        let body = LandingTarget::Body {
            time_usec: 12_345,
            v_b: Vec3::new(0.5, -0.25, -3.0),
        };
        let m = body.to_mavlink();
        assert_eq!(m.frame, MavFrame::MAV_FRAME_BODY_FRD);
        // Ahead, to the right (FLU y < 0), below: FRD x > 0, y > 0, z > 0.
        assert!(m.x > 0.0 && m.y > 0.0 && m.z > 0.0);
        assert!((m.distance - 3.0516).abs() < 1e-3);
        assert!(m.angle_x > 0.0 && m.angle_y < 0.0);
        let back = LandingTarget::from_mavlink(&m).unwrap();
        let LandingTarget::Body { v_b, time_usec } = back else {
            panic!("{back:?}")
        };
        assert_eq!(time_usec, 12_345);
        assert!((v_b - Vec3::new(0.5, -0.25, -3.0)).norm() < 1e-6);

        let local = LandingTarget::Local {
            time_usec: 9,
            p_local: Vec3::new(10.0, 20.0, 1.5),
        };
        let m = local.to_mavlink();
        assert_eq!(m.frame, MavFrame::MAV_FRAME_LOCAL_NED);
        assert_eq!((m.x, m.y, m.z), (20.0, 10.0, -1.5), "north, east, down");
        assert_eq!(LandingTarget::from_mavlink(&m), Some(local));
    }

    #[test]
    fn no_position_another_frame_or_nan_is_no_target() {
        let mut m = LandingTarget::Local {
            time_usec: 1,
            p_local: Vec3::new(1.0, 2.0, 3.0),
        }
        .to_mavlink();
        m.position_valid = MavBool::MAV_BOOL_FALSE;
        assert_eq!(LandingTarget::from_mavlink(&m), None);
        m.position_valid = MavBool::MAV_BOOL_TRUE;
        m.frame = MavFrame::MAV_FRAME_GLOBAL;
        assert_eq!(LandingTarget::from_mavlink(&m), None);
        m.frame = MavFrame::MAV_FRAME_LOCAL_NED;
        m.x = f32::NAN;
        assert_eq!(LandingTarget::from_mavlink(&m), None);
    }
}
