//! Feasible translational reference, the output of the MPC tracker.

use crate::Vec3;

/// Reference for the SO(3) state feedback: all states of the translational dynamics plus heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    /// Position, world frame, m.
    pub p_w: Vec3,
    /// Velocity, world frame, m/s.
    pub v_w: Vec3,
    /// Acceleration, world frame, m/s².
    pub a_w: Vec3,
    /// Jerk, world frame, m/s³.
    pub j_w: Vec3,
    /// Heading (yaw), rad.
    pub heading: f64,
    /// Heading rate, rad/s.
    pub heading_rate: f64,
}

impl Reference {
    /// Hold still at `p_w` with `heading`.
    pub fn hold(p_w: Vec3, heading: f64) -> Self {
        Reference {
            p_w,
            v_w: Vec3::zeros(),
            a_w: Vec3::zeros(),
            j_w: Vec3::zeros(),
            heading,
            heading_rate: 0.0,
        }
    }
}
