//! Geometric attitude controller on SO(3) (Eq. 16, Lee et al. 2010/2013): the inner loop a flight
//! controller runs. Input: the attitude command (R_c, Ω_c, f) and the measured (R, Ω); output: body
//! moments M, N·m. Runs at the flight controller's rate (1 kHz in the simulator).

use alight_msgs::{AttitudeCommand, UavState, Vec3};
use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};

/// Gains of the attitude loop, as angular accelerations per unit error (they are multiplied by
/// the inertia, so they read as natural frequencies squared and damping terms).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AttitudeGains {
    /// k_R / J for roll and pitch, 1/s².
    pub attitude_gain_roll_pitch: f64,
    /// k_R / J for yaw, 1/s².
    pub attitude_gain_yaw: f64,
    /// k_Ω / J for roll and pitch, 1/s.
    pub rate_gain_roll_pitch: f64,
    /// k_Ω / J for yaw, 1/s.
    pub rate_gain_yaw: f64,
}

impl Default for AttitudeGains {
    fn default() -> Self {
        // ω ≈ 20 rad/s, ζ ≈ 0.8 on roll/pitch; yaw slower (drag torque is weak).
        AttitudeGains {
            attitude_gain_roll_pitch: 400.0,
            attitude_gain_yaw: 36.0,
            rate_gain_roll_pitch: 32.0,
            rate_gain_yaw: 10.0,
        }
    }
}

/// The attitude loop of Eq. (16).
#[derive(Debug, Clone)]
pub struct AttitudeController {
    inertia: Matrix3<f64>,
    k_r: Matrix3<f64>,
    k_omega: Matrix3<f64>,
}

impl AttitudeController {
    /// Gains and the body inertia J (kg·m²).
    pub fn new(gains: &AttitudeGains, inertia: Matrix3<f64>) -> Self {
        let kr = Matrix3::from_diagonal(&Vec3::new(
            gains.attitude_gain_roll_pitch,
            gains.attitude_gain_roll_pitch,
            gains.attitude_gain_yaw,
        ));
        let kw = Matrix3::from_diagonal(&Vec3::new(
            gains.rate_gain_roll_pitch,
            gains.rate_gain_roll_pitch,
            gains.rate_gain_yaw,
        ));
        AttitudeController {
            inertia,
            k_r: inertia * kr,
            k_omega: inertia * kw,
        }
    }

    /// Body moments M (Eq. 16). Ω̇_c is taken as zero (the command carries no angular
    /// acceleration).
    pub fn moments(&self, state: &UavState, command: &AttitudeCommand) -> Vec3 {
        let r = state.q_wb.to_rotation_matrix().into_inner();
        let rc = command.q_wb.to_rotation_matrix().into_inner();
        let omega = state.omega_b;
        let e_r = 0.5 * vee(&(rc.transpose() * r - r.transpose() * rc));
        let rt_rc_omega_c = r.transpose() * rc * command.omega_b;
        let e_omega = omega - rt_rc_omega_c;
        let j = &self.inertia;
        -self.k_r * e_r - self.k_omega * e_omega + omega.cross(&(j * omega))
            - j * (omega.cross(&rt_rc_omega_c))
    }
}

/// The vee map: skew-symmetric matrix → vector (inverse of the hat operator of Eq. 14).
pub fn vee(m: &Matrix3<f64>) -> Vec3 {
    Vec3::new(m[(2, 1)], m[(0, 2)], m[(1, 0)])
}

#[cfg(test)]
mod tests {
    use super::*;
    use alight_msgs::Quat;

    #[test]
    fn zero_error_gives_zero_moment_and_error_restores() {
        let c = AttitudeController::new(&AttitudeGains::default(), Matrix3::identity() * 0.05);
        let state = UavState::at_rest(Vec3::zeros());
        let m = c.moments(&state, &AttitudeCommand::level(30.0));
        assert!(m.norm() < 1e-12);
        // Rolled right (positive roll about x): the moment pushes back (negative about x).
        let mut rolled = state;
        rolled.q_wb = Quat::from_euler_angles(0.2, 0.0, 0.0);
        let m = c.moments(&rolled, &AttitudeCommand::level(30.0));
        assert!(m.x < 0.0 && m.y.abs() < 1e-12);
    }
}
