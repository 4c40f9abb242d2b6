//! The command a flight controller takes.

use crate::{Quat, Vec3};

/// Attitude target: what PX4's `SET_ATTITUDE_TARGET` carries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeCommand {
    /// Desired attitude R_c, body → world.
    pub q_wb: Quat,
    /// Desired body rates Ω_c, body frame, rad/s (feed-forward).
    pub omega_b: Vec3,
    /// Collective thrust f along +b3, N.
    pub thrust_n: f64,
}

impl AttitudeCommand {
    /// Level attitude, no rates, the given thrust.
    pub fn level(thrust_n: f64) -> Self {
        AttitudeCommand {
            q_wb: Quat::identity(),
            omega_b: Vec3::zeros(),
            thrust_n,
        }
    }
}
