//! Configuration of the MPC tracker (paper §8, Eq. 12 and the team's bounds).

use super::error::MpcError;
use super::problem::MpcProblem;
use serde::{Deserialize, Serialize};

/// Which solver the tracker runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MpcSolverKind {
    /// The paper's Algorithm 1: velocity pre-shaping, closed-form solve, acceleration pre-shaping,
    /// closed-form solve. Bounds hold only approximately.
    Sequential,
    /// The constrained QP of Eq. (10) solved exactly (dual active set, Goldfarb–Idnani).
    #[default]
    Exact,
}

/// How the jerk weight P enters the cost of each prediction step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MpcJerkWeighting {
    /// P on every step input alike, as Eq. (10) is printed. With the 0.01 s first step the
    /// applied input u_0 is then 400× dearer per unit of effect than u_1, the tracker keeps
    /// postponing its jerk and the 100 Hz closed loop oscillates and diverges (docs/mpc.md).
    PerStep,
    /// P·dt_k / 0.2 s on step k: P holds per 0.2 s step (the paper's value applies to steps
    /// 1..39 unchanged) and the 0.01 s first step gets P/20, i.e. the cost is ∫ u² dt.
    #[default]
    TimeScaled,
}

/// What the positioning mode hands the MPC as its setpoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PositioningSetpoint {
    /// The target at every horizon step (v = a = 0): the literal form; it overshoots.
    Step,
    /// The time-optimal bang–coast–bang motion toward the target (`mpc::profile`).
    #[default]
    Profile,
}

/// MPC tracker configuration. `Default` holds the paper's values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MpcConfig {
    /// Solver to run.
    pub solver: MpcSolverKind,
    /// Q entry on position error (Eq. 12: 5000).
    pub position_weight: f64,
    /// Q entry on velocity error (Eq. 12: 0).
    pub velocity_weight: f64,
    /// Q entry on acceleration error (Eq. 12: 0).
    pub acceleration_weight: f64,
    /// Q entry on the velocity–acceleration cross terms (Eq. 12: 800; see `docs/mpc.md`).
    pub velocity_acceleration_weight: f64,
    /// P entry per 0.2 s step jerk input (Eq. 12: 500).
    pub jerk_weight: f64,
    /// How P is applied to the 0.01 s first step (see [`MpcJerkWeighting`]).
    pub jerk_weighting: MpcJerkWeighting,
    /// Horizontal (x, y) speed bound, m/s.
    pub horizontal_max_speed_mps: f64,
    /// Horizontal (x, y) acceleration bound, m/s².
    pub horizontal_max_accel_mps2: f64,
    /// Upward speed bound, m/s.
    pub max_ascent_speed_mps: f64,
    /// Upward acceleration bound, m/s².
    pub max_ascent_accel_mps2: f64,
    /// Downward speed bound (positive number), m/s.
    pub max_descent_speed_mps: f64,
    /// Downward acceleration bound (positive number), m/s².
    pub max_descent_accel_mps2: f64,
    /// Heading rate bound of the virtual UAV, rad/s.
    pub max_heading_rate_radps: f64,
    /// Setpoint of the positioning mode.
    pub positioning_setpoint: PositioningSetpoint,
    /// The positioning profile accelerates and brakes at this fraction of the bounds, (0, 1].
    pub positioning_accel_margin: f64,
}

impl Default for MpcConfig {
    fn default() -> Self {
        MpcConfig {
            solver: MpcSolverKind::Exact,
            position_weight: 5000.0,
            velocity_weight: 0.0,
            acceleration_weight: 0.0,
            velocity_acceleration_weight: 800.0,
            jerk_weight: 500.0,
            jerk_weighting: MpcJerkWeighting::TimeScaled,
            horizontal_max_speed_mps: 7.0,
            horizontal_max_accel_mps2: 1.65,
            max_ascent_speed_mps: 2.0,
            max_ascent_accel_mps2: 1.0,
            max_descent_speed_mps: 1.0,
            max_descent_accel_mps2: 2.0,
            max_heading_rate_radps: 1.0,
            positioning_setpoint: PositioningSetpoint::Profile,
            positioning_accel_margin: 0.9,
        }
    }
}

/// Box bounds of one axis on velocity and acceleration (min < 0 < max).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisBounds {
    /// Lowest velocity, m/s.
    pub v_min: f64,
    /// Highest velocity, m/s.
    pub v_max: f64,
    /// Lowest acceleration, m/s².
    pub a_min: f64,
    /// Highest acceleration, m/s².
    pub a_max: f64,
}

fn check(
    field: &'static str,
    value: f64,
    ok: bool,
    requirement: &'static str,
) -> Result<(), MpcError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(MpcError::InvalidField {
            field,
            requirement,
            value,
        })
    }
}

impl MpcConfig {
    /// Reject inconsistent values, naming the field; also checks that the condensed Hessian built
    /// from the weights is positive definite.
    pub fn validate(&self) -> Result<(), MpcError> {
        self.validate_fields()?;
        MpcProblem::new(self).map(|_| ())
    }

    pub(crate) fn validate_fields(&self) -> Result<(), MpcError> {
        let weight = "in [0, 1e7]";
        for (field, value) in [
            ("mpc.position_weight", self.position_weight),
            ("mpc.velocity_weight", self.velocity_weight),
            ("mpc.acceleration_weight", self.acceleration_weight),
            // The cross term: the paper's 800; a negative one would reward velocity and
            // acceleration errors of opposite signs.
            (
                "mpc.velocity_acceleration_weight",
                self.velocity_acceleration_weight,
            ),
        ] {
            check(field, value, (0.0..=1e7).contains(&value), weight)?;
        }
        check(
            "mpc.jerk_weight",
            self.jerk_weight,
            self.jerk_weight > 0.0 && self.jerk_weight <= 1e7,
            "in (0, 1e7]",
        )?;
        let bounds = [
            (
                "mpc.horizontal_max_speed_mps",
                self.horizontal_max_speed_mps,
            ),
            (
                "mpc.horizontal_max_accel_mps2",
                self.horizontal_max_accel_mps2,
            ),
            ("mpc.max_ascent_speed_mps", self.max_ascent_speed_mps),
            ("mpc.max_ascent_accel_mps2", self.max_ascent_accel_mps2),
            ("mpc.max_descent_speed_mps", self.max_descent_speed_mps),
            ("mpc.max_descent_accel_mps2", self.max_descent_accel_mps2),
        ];
        for (field, value) in bounds {
            check(field, value, value > 0.0 && value <= 50.0, "in (0, 50]")?;
        }
        check(
            "mpc.max_heading_rate_radps",
            self.max_heading_rate_radps,
            self.max_heading_rate_radps > 0.0 && self.max_heading_rate_radps <= 20.0,
            "in (0, 20]",
        )?;
        check(
            "mpc.positioning_accel_margin",
            self.positioning_accel_margin,
            self.positioning_accel_margin > 0.0 && self.positioning_accel_margin <= 1.0,
            "in (0, 1]",
        )?;
        Ok(())
    }

    /// Bounds of the horizontal axes (x, y).
    pub fn horizontal_bounds(&self) -> AxisBounds {
        AxisBounds {
            v_min: -self.horizontal_max_speed_mps,
            v_max: self.horizontal_max_speed_mps,
            a_min: -self.horizontal_max_accel_mps2,
            a_max: self.horizontal_max_accel_mps2,
        }
    }

    /// Bounds of the vertical axis (z, up positive).
    pub fn vertical_bounds(&self) -> AxisBounds {
        AxisBounds {
            v_min: -self.max_descent_speed_mps,
            v_max: self.max_ascent_speed_mps,
            a_min: -self.max_descent_accel_mps2,
            a_max: self.max_ascent_accel_mps2,
        }
    }

    /// Bounds of x, y, z in that order.
    pub fn axis_bounds(&self) -> [AxisBounds; 3] {
        let h = self.horizontal_bounds();
        [h, h, self.vertical_bounds()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid_and_paper_values() {
        let c = MpcConfig::default();
        c.validate().expect("default config must validate");
        assert_eq!(c.solver, MpcSolverKind::Exact);
        let z = c.vertical_bounds();
        assert_eq!((z.v_min, z.v_max, z.a_min, z.a_max), (-1.0, 2.0, -2.0, 1.0));
    }

    #[test]
    fn negative_speed_is_named() {
        let c = MpcConfig {
            horizontal_max_speed_mps: -1.0,
            ..MpcConfig::default()
        };
        let msg = c.validate().expect_err("must fail").to_string();
        assert_eq!(
            msg,
            "mpc.horizontal_max_speed_mps must be in (0, 50], got -1"
        );
        let c = MpcConfig {
            jerk_weight: f64::NAN,
            ..MpcConfig::default()
        };
        assert!(c
            .validate()
            .expect_err("must fail")
            .to_string()
            .contains("mpc.jerk_weight"));
    }
}
