//! UAV state.

use crate::{Quat, Vec3};

/// Full rigid-body state of the UAV.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UavState {
    /// Position of the centre of mass, world frame, m.
    pub p_w: Vec3,
    /// Velocity, world frame, m/s.
    pub v_w: Vec3,
    /// Attitude: rotation body → world.
    pub q_wb: Quat,
    /// Angular velocity, body frame, rad/s.
    pub omega_b: Vec3,
}

impl UavState {
    /// At rest, level, at `p_w`.
    pub fn at_rest(p_w: Vec3) -> Self {
        UavState {
            p_w,
            v_w: Vec3::zeros(),
            q_wb: Quat::identity(),
            omega_b: Vec3::zeros(),
        }
    }

    /// Heading (yaw, rad, counter-clockwise from east) of the body x axis projected on the ground.
    pub fn heading(&self) -> f64 {
        let b1 = self.q_wb * Vec3::x();
        b1.y.atan2(b1.x)
    }

    /// Tilt: the angle of the body z axis (the thrust axis) from the world's vertical, degrees.
    pub fn tilt_deg(&self) -> f64 {
        (self.q_wb * Vec3::z())
            .z
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees()
    }
}
