//! The stack's attitude command as the fields of MAVLink's `SET_ATTITUDE_TARGET`.
//!
//! - **Against the autopilot's yaw.** The stack's attitude is in its own world frame (the RTK
//!   frame); the autopilot's is rotated by its compass offset. A commanded tilt sent in the wrong
//!   frame would be rotated by that offset, so the target is turned into the autopilot's frame:
//!   q_fc = R_z(δ) · q_stack with δ the autopilot's yaw less the stack's for the same body
//!   (§7's estimator measures it).
//! - **Frames** at this edge only: ENU/FLU → NED/FRD ([`crate::frames`]).
//! - **Thrust** in newtons → the normalised command ([`crate::thrust`]); where the autopilot
//!   boosts thrust by 1/cos(tilt) itself (ArduPilot with `ATC_ANGLE_BOOST` on) the command is
//!   scaled by cos(tilt) first so the two do not add up.
//! - **Body rates** FLU → FRD; the type mask says which the autopilot ignores
//!   ([`crate::profile`]).

use crate::frames::{attitude_enu_ned, flu_frd, to_wxyz};
use crate::profile::AutopilotKind;
use crate::thrust::ThrustModel;
use alight_msgs::{AttitudeCommand, Quat, Vec3};

/// The fields of `SET_ATTITUDE_TARGET` (MAVLink's frames and units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeTarget {
    /// Attitude body FRD → local NED, [w, x, y, z], normalised.
    pub q: [f32; 4],
    /// Body rates, FRD, rad/s.
    pub body_rates: [f32; 3],
    /// Normalised thrust in [0, 1].
    pub thrust: f32,
    /// `ATTITUDE_TARGET_TYPEMASK` bits.
    pub type_mask: u8,
}

/// How to turn the stack's commands into the autopilot's targets.
#[derive(Debug, Clone, PartialEq)]
pub struct CommandEncoder {
    /// The autopilot.
    pub kind: AutopilotKind,
    /// The autopilot boosts thrust with tilt itself.
    pub autopilot_boosts: bool,
    /// Newtons ↔ command.
    pub thrust: ThrustModel,
}

impl CommandEncoder {
    /// The target for `command`; `yaw_offset_rad` is the autopilot's yaw less the stack's,
    /// `voltage_v` the battery's (if known).
    pub fn encode(
        &self,
        command: &AttitudeCommand,
        yaw_offset_rad: f64,
        voltage_v: Option<f64>,
    ) -> AttitudeTarget {
        let in_fc_frame = Quat::from_axis_angle(&Vec3::z_axis(), yaw_offset_rad) * command.q_wb;
        let mut thrust_n = command.thrust_n;
        if self.autopilot_boosts {
            let cos_tilt = (command.q_wb * Vec3::z()).z.clamp(0.5, 1.0);
            thrust_n *= cos_tilt;
        }
        let rates = flu_frd(&command.omega_b);
        AttitudeTarget {
            q: to_wxyz(&attitude_enu_ned(&in_fc_frame)),
            body_rates: [rates.x as f32, rates.y as f32, rates.z as f32],
            thrust: self.thrust.command(thrust_n, voltage_v),
            type_mask: self.kind.attitude_type_mask(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frames::{from_wxyz, yaw_of};
    use crate::thrust::ThrustModelConfig;
    use approx::assert_relative_eq;

    fn encoder(kind: AutopilotKind, boosts: bool) -> CommandEncoder {
        CommandEncoder {
            kind,
            autopilot_boosts: boosts,
            thrust: ThrustModel::new(&ThrustModelConfig::default()),
        }
    }

    #[test]
    fn a_tilt_towards_east_stays_towards_east_in_the_autopilots_frame() {
        // Pitch the thrust towards east (ENU x): rotate about −y... i.e. about the north axis.
        let cmd = AttitudeCommand {
            q_wb: Quat::from_axis_angle(&Vec3::y_axis(), 0.2),
            omega_b: Vec3::new(0.0, 0.0, 0.3),
            thrust_n: 25.0,
        };
        for offset_deg in [0.0f64, 5.0, -30.0] {
            let e = encoder(AutopilotKind::Px4, false);
            let t = e.encode(&cmd, offset_deg.to_radians(), None);
            let q = from_wxyz(t.q).unwrap();
            // The autopilot's frame is rotated by the offset: its "east" is the world's east
            // rotated too, so the thrust direction in its NED frame is turned by the offset.
            let up_ned = q * Vec3::new(0.0, 0.0, -1.0);
            let bearing = up_ned.y.atan2(up_ned.x); // from north, clockwise
            let expected = std::f64::consts::FRAC_PI_2 - offset_deg.to_radians();
            assert_relative_eq!(bearing, expected, epsilon = 1e-5);
            assert_relative_eq!(q.into_inner().norm(), 1.0, epsilon = 1e-6);
            // FLU yaw rate +0.3 (counter-clockwise seen from above) is FRD −0.3.
            assert_relative_eq!(t.body_rates[2], -0.3, epsilon = 1e-6);
        }
        let level_east =
            encoder(AutopilotKind::Px4, false).encode(&AttitudeCommand::level(20.0), 0.0, None);
        assert_relative_eq!(
            yaw_of(&from_wxyz(level_east.q).unwrap()),
            std::f64::consts::FRAC_PI_2,
            epsilon = 1e-6
        );
    }

    #[test]
    fn thrust_is_in_zero_one_and_the_autopilots_boost_is_compensated() {
        let cmd = AttitudeCommand {
            q_wb: Quat::from_axis_angle(&Vec3::x_axis(), 0.5),
            omega_b: Vec3::zeros(),
            thrust_n: 30.0,
        };
        let plain = encoder(AutopilotKind::Ardupilot, false).encode(&cmd, 0.0, None);
        let boosted = encoder(AutopilotKind::Ardupilot, true).encode(&cmd, 0.0, None);
        assert!((0.0..=1.0).contains(&plain.thrust));
        assert!(boosted.thrust < plain.thrust);
        let m = ThrustModel::new(&ThrustModelConfig::default());
        let given = m.thrust_n(f64::from(boosted.thrust), None) / 0.5f64.cos();
        assert_relative_eq!(given, 30.0, epsilon = 0.01);
        let huge = AttitudeCommand::level(1e9);
        assert_eq!(
            encoder(AutopilotKind::Px4, false)
                .encode(&huge, 0.0, None)
                .thrust,
            1.0
        );
        assert_eq!(plain.type_mask, 0);
    }
}
