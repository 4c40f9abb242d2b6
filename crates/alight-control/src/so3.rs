//! SO(3) state feedback (§9, Eq. 17–18; Lee et al. 2013, Mellinger & Kumar 2011) with a world-frame
//! and a body-frame integrator.
//!
//! Input: the UAV state (world ENU, body FLU) and the MPC tracker's [`Reference`]; output: an
//! [`AttitudeCommand`] (desired attitude R_c, feed-forward body rates Ω_c, collective thrust f in
//! newtons). Called at 100 Hz with the control period `dt`; allocation-free.
//!
//! Frames: the paper writes Eq. (14) with +mg·e3 (z down); here z is up, so gravity enters as
//! −g·e3 and the feed-forward term of Eq. (17) as +mg·e3.

use alight_msgs::{AttitudeCommand, Quat, Reference, UavState, Vec3, GRAVITY_MPS2};
use nalgebra::{Matrix3, Rotation3};
use serde::{Deserialize, Serialize};

/// Gains and limits. Position and velocity gains are mass-normalised (k/m, in 1/s² and 1/s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct So3Config {
    /// k_x/m horizontal, 1/s².
    pub position_gain_horizontal: f64,
    /// k_x/m vertical, 1/s².
    pub position_gain_vertical: f64,
    /// k_v/m horizontal, 1/s.
    pub velocity_gain_horizontal: f64,
    /// k_v/m vertical, 1/s.
    pub velocity_gain_vertical: f64,
    /// k_iw/m, world-frame integral gain (captures external disturbances such as wind), 1/s³.
    pub world_integral_gain: f64,
    /// k_ib/m, body-frame integral gain (captures internal disturbances: imbalance, a weak prop), 1/s³.
    pub body_integral_gain: f64,
    /// Anti-windup: each integrator's contribution is clamped to this acceleration per axis, m/s².
    pub integral_limit_mps2: f64,
    /// Maximum tilt of the thrust vector from vertical, degrees.
    pub max_tilt_deg: f64,
    /// Minimum collective thrust as a fraction of hover thrust (keeps b3 defined).
    pub min_thrust_ratio: f64,
}

impl Default for So3Config {
    fn default() -> Self {
        So3Config {
            position_gain_horizontal: 10.0,
            position_gain_vertical: 12.0,
            velocity_gain_horizontal: 5.5,
            velocity_gain_vertical: 6.0,
            world_integral_gain: 4.0,
            body_integral_gain: 2.0,
            integral_limit_mps2: 3.0,
            max_tilt_deg: 35.0,
            min_thrust_ratio: 0.2,
        }
    }
}

/// A bad controller configuration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum So3Error {
    /// A field is out of range.
    #[error("controller.{field} {message}")]
    OutOfRange {
        /// The offending field.
        field: &'static str,
        /// What is wrong with it.
        message: String,
    },
}

impl So3Config {
    /// Reject out-of-range values, naming the field.
    pub fn validate(&self) -> Result<(), So3Error> {
        let positive = [
            ("position_gain_horizontal", self.position_gain_horizontal),
            ("position_gain_vertical", self.position_gain_vertical),
            ("velocity_gain_horizontal", self.velocity_gain_horizontal),
            ("velocity_gain_vertical", self.velocity_gain_vertical),
        ];
        for (field, v) in positive {
            if !(v > 0.0 && v.is_finite()) {
                return Err(So3Error::OutOfRange {
                    field,
                    message: format!("must be > 0, got {v}"),
                });
            }
        }
        let non_negative = [
            ("world_integral_gain", self.world_integral_gain),
            ("body_integral_gain", self.body_integral_gain),
            ("integral_limit_mps2", self.integral_limit_mps2),
        ];
        for (field, v) in non_negative {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(So3Error::OutOfRange {
                    field,
                    message: format!("must be ≥ 0, got {v}"),
                });
            }
        }
        if !(self.max_tilt_deg > 0.0 && self.max_tilt_deg < 80.0) {
            return Err(So3Error::OutOfRange {
                field: "max_tilt_deg",
                message: format!("must be in (0, 80), got {}", self.max_tilt_deg),
            });
        }
        if !(self.min_thrust_ratio > 0.0 && self.min_thrust_ratio < 1.0) {
            return Err(So3Error::OutOfRange {
                field: "min_thrust_ratio",
                message: format!("must be in (0, 1), got {}", self.min_thrust_ratio),
            });
        }
        Ok(())
    }
}

/// The SO(3) state-feedback controller.
#[derive(Debug, Clone)]
pub struct So3Controller {
    config: So3Config,
    mass_kg: f64,
    max_thrust_n: f64,
    k_x: Matrix3<f64>,
    k_v: Matrix3<f64>,
    tan_max_tilt: f64,
    /// ∫ e_x dτ, world frame (Eq. 17, k_iw term).
    integral_world: Vec3,
    /// ∫ Rᵀ e_x dτ, body frame (Eq. 17, k_ib term).
    integral_body: Vec3,
}

impl So3Controller {
    /// `mass_kg`: vehicle mass; `max_thrust_n`: total thrust at full throttle.
    pub fn new(config: &So3Config, mass_kg: f64, max_thrust_n: f64) -> Result<Self, So3Error> {
        config.validate()?;
        let diag = |h: f64, v: f64| Matrix3::from_diagonal(&Vec3::new(h, h, v));
        Ok(So3Controller {
            k_x: diag(
                config.position_gain_horizontal,
                config.position_gain_vertical,
            ),
            k_v: diag(
                config.velocity_gain_horizontal,
                config.velocity_gain_vertical,
            ),
            tan_max_tilt: config.max_tilt_deg.to_radians().tan(),
            config: config.clone(),
            mass_kg,
            max_thrust_n,
            integral_world: Vec3::zeros(),
            integral_body: Vec3::zeros(),
        })
    }

    /// Limit the thrust vector's tilt to `limit_deg` from this step on, never above the
    /// configured `max_tilt_deg` (in the last metre above a roof, where the legs need the roof
    /// within their limit); `None` restores the configured limit.
    pub fn set_tilt_limit_deg(&mut self, limit_deg: Option<f64>) {
        let max = self.config.max_tilt_deg;
        let deg = limit_deg.map_or(max, |l| l.clamp(0.0, max));
        self.tan_max_tilt = deg.to_radians().tan();
    }

    /// Forget the integrators (e.g. on the ground, before takeoff).
    pub fn reset(&mut self) {
        self.integral_world = Vec3::zeros();
        self.integral_body = Vec3::zeros();
    }

    /// The integrators' current acceleration contributions (world, body), m/s².
    pub fn integral_terms(&self) -> (Vec3, Vec3) {
        (
            self.integral_world * self.config.world_integral_gain,
            self.integral_body * self.config.body_integral_gain,
        )
    }

    /// One control step (Eq. 17–18).
    pub fn update(&mut self, state: &UavState, reference: &Reference, dt: f64) -> AttitudeCommand {
        let r = state.q_wb.to_rotation_matrix().into_inner();
        let e_x = state.p_w - reference.p_w;
        let e_v = state.v_w - reference.v_w;
        let lim = self.config.integral_limit_mps2;
        let clamp = |v: Vec3| v.map(|x| x.clamp(-lim, lim));
        let i_w = clamp(self.integral_world * self.config.world_integral_gain);
        let i_b = clamp(self.integral_body * self.config.body_integral_gain);

        // Eq. (17): desired force, mass-normalised.
        let a_des = -self.k_x * e_x - self.k_v * e_v - i_w - r * i_b
            + Vec3::new(0.0, 0.0, GRAVITY_MPS2)
            + reference.a_w;
        let (a_des, saturated) = self.limit(a_des);
        let f_des = a_des * self.mass_kg;

        // Conditional integration (anti-windup): integrate only while the output is not limited.
        if !saturated {
            self.integral_world = self.integrate(
                self.integral_world,
                e_x,
                dt,
                self.config.world_integral_gain,
            );
            self.integral_body = self.integrate(
                self.integral_body,
                r.transpose() * e_x,
                dt,
                self.config.body_integral_gain,
            );
        }

        let b3 = state.q_wb * Vec3::z();
        let thrust_n = f_des.dot(&b3).clamp(self.min_thrust_n(), self.max_thrust_n);

        // Eq. (18): R_c from b3,c = f/‖f‖ and the heading, Ω_c from the jerk and the heading rate.
        let f_dot = reference.j_w * self.mass_kg;
        let (rc, omega_c) =
            desired_attitude(&f_des, &f_dot, reference.heading, reference.heading_rate);
        AttitudeCommand {
            q_wb: Quat::from_rotation_matrix(&Rotation3::from_matrix_unchecked(rc)),
            omega_b: omega_c,
            thrust_n,
        }
    }

    fn min_thrust_n(&self) -> f64 {
        self.config.min_thrust_ratio * self.mass_kg * GRAVITY_MPS2
    }

    fn integrate(&self, integral: Vec3, error: Vec3, dt: f64, gain: f64) -> Vec3 {
        let next = integral + error * dt;
        if gain > 0.0 {
            let cap = self.config.integral_limit_mps2 / gain;
            next.map(|x| x.clamp(-cap, cap))
        } else {
            next
        }
    }

    /// Tilt and thrust limits on the desired acceleration; returns whether a limit acted.
    fn limit(&self, a: Vec3) -> (Vec3, bool) {
        let mut out = a;
        let mut saturated = false;
        let a_z_min = self.min_thrust_n() / self.mass_kg;
        if out.z < a_z_min {
            out.z = a_z_min;
            saturated = true;
        }
        let horizontal = out.xy().norm();
        let horizontal_max = out.z * self.tan_max_tilt;
        if horizontal > horizontal_max {
            let s = horizontal_max / horizontal;
            out.x *= s;
            out.y *= s;
            saturated = true;
        }
        let a_max = self.max_thrust_n / self.mass_kg;
        let norm = out.norm();
        if norm > a_max {
            out *= a_max / norm;
            saturated = true;
        }
        (out, saturated)
    }
}

/// R_c and Ω_c from the desired force f, its derivative ḟ, the heading ψ and its rate (Eq. 18):
/// b2,des = (−sin ψ, cos ψ, 0), b3 = f/‖f‖, b1 = b2,des × b3 / ‖·‖, b2 = b3 × b1, Ω̂_c = R_cᵀ Ṙ_c.
pub fn desired_attitude(
    f: &Vec3,
    f_dot: &Vec3,
    heading: f64,
    heading_rate: f64,
) -> (Matrix3<f64>, Vec3) {
    let f_norm = f.norm();
    let b3 = f / f_norm;
    let b3_dot = (f_dot - b3 * b3.dot(f_dot)) / f_norm;
    let (s, c) = heading.sin_cos();
    let b2_des = Vec3::new(-s, c, 0.0);
    let b2_des_dot = Vec3::new(-c * heading_rate, -s * heading_rate, 0.0);
    let cross = b2_des.cross(&b3);
    let cross_norm = cross.norm();
    let b1 = cross / cross_norm;
    let cross_dot = b2_des_dot.cross(&b3) + b2_des.cross(&b3_dot);
    let b1_dot = (cross_dot - b1 * b1.dot(&cross_dot)) / cross_norm;
    let b2 = b3.cross(&b1);
    let b2_dot = b3_dot.cross(&b1) + b3.cross(&b1_dot);
    let rc = Matrix3::from_columns(&[b1, b2, b3]);
    // Ω̂_c = R_cᵀ Ṙ_c: ω1 = b3·ḃ2, ω2 = b1·ḃ3, ω3 = b2·ḃ1.
    let omega_c = Vec3::new(b3.dot(&b2_dot), b1.dot(&b3_dot), b2.dot(&b1_dot));
    (rc, omega_c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn controller() -> So3Controller {
        So3Controller::new(&So3Config::default(), 3.0, 50.0).expect("valid")
    }

    #[test]
    fn hover_needs_weight_and_level_attitude() {
        let mut c = controller();
        let s = UavState::at_rest(Vec3::new(1.0, 2.0, 8.0));
        let cmd = c.update(&s, &Reference::hold(s.p_w, 0.0), 0.01);
        assert_relative_eq!(cmd.thrust_n, 3.0 * GRAVITY_MPS2, epsilon = 1e-9);
        assert!(cmd.q_wb.angle() < 1e-9);
        assert!(cmd.omega_b.norm() < 1e-12);
    }

    #[test]
    fn heading_sets_the_yaw_of_the_command() {
        let mut c = controller();
        let s = UavState::at_rest(Vec3::zeros());
        let cmd = c.update(&s, &Reference::hold(Vec3::zeros(), 1.0), 0.01);
        let b1 = cmd.q_wb * Vec3::x();
        assert_relative_eq!(b1.y.atan2(b1.x), 1.0, epsilon = 1e-9);
    }

    #[test]
    fn tilt_limit_holds_for_large_errors() {
        let mut c = controller();
        let s = UavState::at_rest(Vec3::new(-100.0, 0.0, 5.0));
        let cmd = c.update(&s, &Reference::hold(Vec3::new(0.0, 0.0, 5.0), 0.0), 0.01);
        let b3 = cmd.q_wb * Vec3::z();
        assert!(b3.z.acos().to_degrees() <= 35.0 + 1e-9);
        // Saturated: the integrators did not wind up.
        assert_eq!(c.integral_terms().0, Vec3::zeros());
    }

    #[test]
    fn a_lower_tilt_limit_holds_until_restored_and_never_raises_the_configured_one() {
        let mut c = controller();
        let s = UavState::at_rest(Vec3::new(-100.0, 0.0, 5.0));
        let hold = Reference::hold(Vec3::new(0.0, 0.0, 5.0), 0.0);
        let tilt = |c: &mut So3Controller| {
            let b3 = c.update(&s, &hold, 0.01).q_wb * Vec3::z();
            b3.z.acos().to_degrees()
        };
        c.set_tilt_limit_deg(Some(22.0));
        assert_relative_eq!(tilt(&mut c), 22.0, epsilon = 1e-6);
        c.set_tilt_limit_deg(Some(60.0));
        assert_relative_eq!(tilt(&mut c), 35.0, epsilon = 1e-6);
        c.set_tilt_limit_deg(Some(22.0));
        c.set_tilt_limit_deg(None);
        assert_relative_eq!(tilt(&mut c), 35.0, epsilon = 1e-6);
    }

    #[test]
    fn body_rates_match_a_finite_difference_of_the_attitude() {
        let f = |t: f64| Vec3::new(3.0 * t.sin(), -2.0 * t, 30.0 + t);
        let f_dot = |t: f64| Vec3::new(3.0 * t.cos(), -2.0, 1.0);
        let (t, h) = (0.7, 1e-6);
        let psi = |t: f64| 0.3 + 0.5 * t;
        let (r0, omega) = desired_attitude(&f(t), &f_dot(t), psi(t), 0.5);
        let (r1, _) = desired_attitude(&f(t + h), &f_dot(t + h), psi(t + h), 0.5);
        let r_dot = (r1 - r0) / h;
        let omega_fd = crate::attitude::vee(&(r0.transpose() * r_dot));
        assert_relative_eq!(omega, omega_fd, epsilon = 1e-4);
    }

    #[test]
    fn validate_names_the_field() {
        let cfg = So3Config {
            max_tilt_deg: 95.0,
            ..So3Config::default()
        };
        let err = So3Controller::new(&cfg, 3.0, 50.0)
            .expect_err("rejected")
            .to_string();
        assert!(err.contains("max_tilt_deg"), "{err}");
    }
}
