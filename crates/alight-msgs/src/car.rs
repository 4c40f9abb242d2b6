//! Ground truth of the car.

use crate::Vec3;

/// State of the car as the simulator knows it (ground truth), or as an estimator outputs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CarState {
    /// Position of the landing pad centre, world frame, m (z is the pad height above ground).
    pub p_w: Vec3,
    /// Heading φ, rad, counter-clockwise from east.
    pub heading: f64,
    /// Path curvature K, 1/m (positive: turning left).
    pub curvature: f64,
    /// Speed v along the heading, m/s.
    pub speed: f64,
    /// Longitudinal acceleration a, m/s².
    pub accel: f64,
}

impl CarState {
    /// Velocity of the pad, world frame, m/s.
    pub fn v_w(&self) -> Vec3 {
        Vec3::new(
            self.speed * self.heading.cos(),
            self.speed * self.heading.sin(),
            0.0,
        )
    }

    /// Acceleration of the pad (tangential plus centripetal), world frame, m/s².
    pub fn a_w(&self) -> Vec3 {
        let (s, c) = self.heading.sin_cos();
        let a_lat = self.speed * self.speed * self.curvature;
        Vec3::new(self.accel * c - a_lat * s, self.accel * s + a_lat * c, 0.0)
    }
}
