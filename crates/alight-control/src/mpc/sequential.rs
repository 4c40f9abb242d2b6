//! The paper's sequential closed-form solver (Algorithm 1, §8).
//!
//! The gains of the unconstrained minimiser U* = −H⁻¹(F_x x0 − F_r X̃) = K_x x0 + K_r X̃ are
//! computed once from the Cholesky factor of H, so each closed-form solve is two small mat-vecs.
//! Bounds are not enforced: pre-shaping only makes violations small.

use super::config::AxisBounds;
use super::model::{step, step_dt};
use super::prediction::Prediction;
use super::problem::MpcProblem;
use super::{AxisState, BlockInputs, StackedStates, HORIZON_LEN, N_BLOCKS, N_STACKED};
use nalgebra::SMatrix;

/// Precomputed closed-form gains of the unconstrained MPC.
#[derive(Debug, Clone, PartialEq)]
pub struct SequentialSolver {
    k_x: SMatrix<f64, N_BLOCKS, 3>,
    k_r: SMatrix<f64, N_BLOCKS, N_STACKED>,
}

impl SequentialSolver {
    /// K_x = −H⁻¹F_x, K_r = H⁻¹F_r with H⁻¹ = L⁻ᵀL⁻¹ from the factor computed once.
    pub fn new(problem: &MpcProblem) -> Self {
        let l_inv = problem.cholesky_l_inv();
        let h_inv = l_inv.transpose() * l_inv;
        SequentialSolver {
            k_x: -(h_inv * problem.f_x()),
            k_r: h_inv * problem.f_r(),
        }
    }

    /// The unconstrained minimiser of Eq. (10) ("analyticMPC").
    pub fn unconstrained(&self, x0: &AxisState, setpoint: &StackedStates) -> BlockInputs {
        self.k_x * x0 + self.k_r * setpoint
    }

    /// Algorithm 1: preshapeVelocity, analytic solve, preshapeAcceleration, analytic solve.
    pub fn solve(
        &self,
        x0: &AxisState,
        setpoint: &StackedStates,
        bounds: &AxisBounds,
    ) -> BlockInputs {
        let shaped = preshape_velocity(x0, setpoint, bounds);
        let u1 = self.unconstrained(x0, &shaped);
        let trajectory = Prediction::predict(x0, &u1);
        let shaped = preshape_acceleration(x0, &trajectory, bounds);
        self.unconstrained(x0, &shaped)
    }
}

/// preshapeVelocity (Algorithm 1, line 9): the position setpoint is rate-limited, starting at the
/// current position, so consecutive setpoint positions move by at most v_max·dt (v_min·dt
/// downwards); the velocity and acceleration setpoints are clipped to their bounds.
pub fn preshape_velocity(
    x0: &AxisState,
    setpoint: &StackedStates,
    bounds: &AxisBounds,
) -> StackedStates {
    let mut out = *setpoint;
    let mut prev = x0[0];
    for k in 0..HORIZON_LEN {
        let dt = step_dt(k);
        let p = setpoint[3 * k].clamp(prev + bounds.v_min * dt, prev + bounds.v_max * dt);
        out[3 * k] = p;
        out[3 * k + 1] = setpoint[3 * k + 1].clamp(bounds.v_min, bounds.v_max);
        out[3 * k + 2] = setpoint[3 * k + 2].clamp(bounds.a_min, bounds.a_max);
        prev = p;
    }
    out
}

/// preshapeAcceleration (Algorithm 1, line 13): the trajectory's accelerations are clipped to
/// their bounds and integrated twice from the current state (through the exact model, with the
/// piecewise-constant jerk that reproduces the clipped accelerations) into a new setpoint.
pub fn preshape_acceleration(
    x0: &AxisState,
    trajectory: &StackedStates,
    bounds: &AxisBounds,
) -> StackedStates {
    let mut out = StackedStates::zeros();
    let mut x = *x0;
    for k in 0..HORIZON_LEN {
        let dt = step_dt(k);
        let a_next = trajectory[3 * k + 2].clamp(bounds.a_min, bounds.a_max);
        x = step(&x, (a_next - x[2]) / dt, dt);
        // The jerk was chosen so that x[2] == a_next up to rounding; pin it exactly.
        x[2] = a_next;
        out.fixed_rows_mut::<3>(3 * k).copy_from(&x);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mpc::MpcConfig;

    #[test]
    fn velocity_preshaping_rate_limits_from_the_current_state() {
        let b = MpcConfig::default().vertical_bounds();
        let x0 = AxisState::new(1.0, 0.0, 0.0);
        let far_up = StackedStates::from_fn(|i, _| if i % 3 == 0 { 100.0 } else { 0.0 });
        let s = preshape_velocity(&x0, &far_up, &b);
        assert!((s[0] - (1.0 + 2.0 * 0.01)).abs() < 1e-12);
        assert!((s[3] - (s[0] + 2.0 * 0.2)).abs() < 1e-12);
        let far_down = StackedStates::from_fn(|i, _| if i % 3 == 0 { -100.0 } else { 0.0 });
        let s = preshape_velocity(&x0, &far_down, &b);
        assert!((s[3] - (1.0 - 0.01 - 0.2)).abs() < 1e-12);
    }

    #[test]
    fn acceleration_preshaping_clips() {
        let b = MpcConfig::default().horizontal_bounds();
        let x0 = AxisState::new(0.0, 0.0, 0.0);
        let traj = StackedStates::from_fn(|i, _| if i % 3 == 2 { 5.0 } else { 0.0 });
        let s = preshape_acceleration(&x0, &traj, &b);
        for k in 0..HORIZON_LEN {
            assert!(s[3 * k + 2] <= b.a_max);
        }
        assert!(s[3 * 39] > 0.0);
    }
}
