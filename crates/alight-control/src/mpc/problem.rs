//! The condensed per-axis QP of Eq. (10): ½ UᵀHU + fᵀU subject to box bounds on v and a of
//! x_1..x_40, with H = ΓᵀQ̄Γ + P̄ and f = F_x x0 − F_r X̃ (Eq. 10, 12, 13).

use super::config::{AxisBounds, MpcConfig, MpcJerkWeighting};
use super::error::MpcError;
use super::prediction::Prediction;
use super::{
    AxisState, BlockHessian, BlockInputs, StackedStates, BLOCKING, DT_FIRST_S, DT_REST_S,
    HORIZON_LEN, N_BLOCKS, N_CONSTRAINTS, N_STACKED,
};
use nalgebra::{Matrix3, SMatrix, SVector};

/// The weights and condensed matrices shared by the three axes (same Q, P).
#[derive(Debug, Clone, PartialEq)]
pub struct MpcProblem {
    prediction: Prediction,
    q: Matrix3<f64>,
    p_bar: BlockInputs,
    h: BlockHessian,
    l: BlockHessian,
    l_inv: BlockHessian,
    f_x: SMatrix<f64, N_BLOCKS, 3>,
    f_r: SMatrix<f64, N_BLOCKS, N_STACKED>,
}

/// The dense QP of one axis in the form min ½ UᵀHU + fᵀU s.t. G U ≤ g, for handing the same
/// problem to an external solver (tests, benches). Row 4k + c of G is the constraint on x_{k+1}:
/// c = 0: v ≤ v_max, 1: −v ≤ −v_min, 2: a ≤ a_max, 3: −a ≤ −a_min.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisQp {
    /// Hessian H (11×11).
    pub h: BlockHessian,
    /// Gradient f.
    pub f: BlockInputs,
    /// Constraint matrix G (160×11).
    pub g: SMatrix<f64, N_CONSTRAINTS, N_BLOCKS>,
    /// Constraint right-hand side g.
    pub g_rhs: SVector<f64, N_CONSTRAINTS>,
}

impl AxisQp {
    /// ½ UᵀHU + fᵀU (Eq. 10 up to a constant that does not depend on U).
    pub fn objective(&self, u: &BlockInputs) -> f64 {
        0.5 * u.dot(&(self.h * u)) + self.f.dot(u)
    }

    /// Largest constraint violation max(G U − g, 0).
    pub fn max_violation(&self, u: &BlockInputs) -> f64 {
        (self.g * u - self.g_rhs).max().max(0.0)
    }
}

impl MpcProblem {
    /// Build the condensed matrices from the config's weights; fails if H is not positive
    /// definite (Cholesky), naming the weights.
    pub fn new(config: &MpcConfig) -> Result<Self, MpcError> {
        config.validate_fields()?;
        let va = config.velocity_acceleration_weight;
        // Eq. (12), per axis: Q = [[q_p, 0, 0], [0, q_v, q_va], [0, q_va, q_a]].
        let q = Matrix3::new(
            config.position_weight,
            0.0,
            0.0,
            0.0,
            config.velocity_weight,
            va,
            0.0,
            va,
            config.acceleration_weight,
        );
        let prediction = Prediction::new();
        // P̄: each block variable carries P once per step input it holds (Eq. 13); with
        // time scaling, step k weighs P·dt_k/0.2 s (only the 0.01 s step 0 changes).
        let p_bar = BlockInputs::from_fn(|j, _| {
            let scale = match config.jerk_weighting {
                MpcJerkWeighting::TimeScaled if j == 0 => DT_FIRST_S / DT_REST_S,
                MpcJerkWeighting::TimeScaled | MpcJerkWeighting::PerStep => 1.0,
            };
            config.jerk_weight * BLOCKING[j] as f64 * scale
        });
        let mut h = BlockHessian::from_diagonal(&p_bar);
        let mut f_x = SMatrix::<f64, N_BLOCKS, 3>::zeros();
        let mut f_r = SMatrix::<f64, N_BLOCKS, N_STACKED>::zeros();
        for k in 0..HORIZON_LEN {
            let gq = prediction.gamma(k).transpose() * q;
            h += gq * prediction.gamma(k);
            f_x += gq * prediction.phi(k);
            f_r.fixed_view_mut::<N_BLOCKS, 3>(0, 3 * k).copy_from(&gq);
        }
        h = (h + h.transpose()) * 0.5;
        let not_pd = || MpcError::HessianNotPositiveDefinite {
            position_weight: config.position_weight,
            velocity_weight: config.velocity_weight,
            acceleration_weight: config.acceleration_weight,
            velocity_acceleration_weight: config.velocity_acceleration_weight,
            jerk_weight: config.jerk_weight,
        };
        let chol = h.cholesky().ok_or_else(not_pd)?;
        let l = chol.l();
        // Reject a numerically singular factor as well (relative pivot below 1e-12).
        let diag = l.diagonal();
        if diag.min() <= 1e-6 * diag.max() {
            return Err(not_pd());
        }
        let l_inv = l
            .solve_lower_triangular(&BlockHessian::identity())
            .ok_or_else(not_pd)?;
        Ok(MpcProblem {
            prediction,
            q,
            p_bar,
            h,
            l,
            l_inv,
            f_x,
            f_r,
        })
    }

    /// The prediction matrices.
    pub fn prediction(&self) -> &Prediction {
        &self.prediction
    }

    /// The per-axis state weight Q (Eq. 12).
    pub fn state_weight(&self) -> &Matrix3<f64> {
        &self.q
    }

    /// The condensed Hessian H = ΓᵀQ̄Γ + P̄.
    pub fn hessian(&self) -> &BlockHessian {
        &self.h
    }

    /// Lower Cholesky factor L of H (H = L Lᵀ), computed once.
    pub fn cholesky_l(&self) -> &BlockHessian {
        &self.l
    }

    /// L⁻¹, the inverse of the Cholesky factor (so H⁻¹ = L⁻ᵀL⁻¹), computed once.
    pub fn cholesky_l_inv(&self) -> &BlockHessian {
        &self.l_inv
    }

    /// F_x = ΓᵀQ̄Φ (11×3).
    pub fn f_x(&self) -> &SMatrix<f64, N_BLOCKS, 3> {
        &self.f_x
    }

    /// F_r = ΓᵀQ̄ (11×120).
    pub fn f_r(&self) -> &SMatrix<f64, N_BLOCKS, N_STACKED> {
        &self.f_r
    }

    /// Smallest and largest eigenvalue of H (diagnostics; allocates nothing but is not cheap).
    pub fn hessian_eigen_range(&self) -> (f64, f64) {
        let e = self.h.symmetric_eigenvalues();
        (e.min(), e.max())
    }

    /// Gradient f = F_x x0 − F_r X̃ of the condensed cost.
    pub fn gradient(&self, x0: &AxisState, setpoint: &StackedStates) -> BlockInputs {
        self.f_x * x0 - self.f_r * setpoint
    }

    /// The full cost of Eq. (10) evaluated by simulation:
    /// ½ Σ_{k=1..40} e_kᵀ Q e_k + ½ Σ_{k=0..39} P u_k².
    pub fn cost(&self, x0: &AxisState, setpoint: &StackedStates, u: &BlockInputs) -> f64 {
        let x = Prediction::predict(x0, u);
        let mut cost = 0.0;
        for k in 0..HORIZON_LEN {
            let e = x.fixed_rows::<3>(3 * k) - setpoint.fixed_rows::<3>(3 * k);
            cost += 0.5 * e.dot(&(self.q * e));
        }
        for j in 0..N_BLOCKS {
            cost += 0.5 * self.p_bar[j] * u[j] * u[j];
        }
        cost
    }

    /// The dense QP of one axis for `x0`, `setpoint` and `bounds` (see [`AxisQp`]).
    pub fn axis_qp(&self, x0: &AxisState, setpoint: &StackedStates, bounds: &AxisBounds) -> AxisQp {
        let mut g = SMatrix::<f64, N_CONSTRAINTS, N_BLOCKS>::zeros();
        let mut g_rhs = SVector::<f64, N_CONSTRAINTS>::zeros();
        for k in 0..HORIZON_LEN {
            let free = self.prediction.phi(k) * x0;
            let gamma = self.prediction.gamma(k);
            let (gv, ga) = (gamma.row(1), gamma.row(2));
            g.row_mut(4 * k).copy_from(&gv);
            g_rhs[4 * k] = bounds.v_max - free[1];
            g.row_mut(4 * k + 1).copy_from(&(-gv));
            g_rhs[4 * k + 1] = free[1] - bounds.v_min;
            g.row_mut(4 * k + 2).copy_from(&ga);
            g_rhs[4 * k + 2] = bounds.a_max - free[2];
            g.row_mut(4 * k + 3).copy_from(&(-ga));
            g_rhs[4 * k + 3] = free[2] - bounds.a_min;
        }
        AxisQp {
            h: self.h,
            f: self.gradient(x0, setpoint),
            g,
            g_rhs,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn condensed_objective_matches_simulated_cost() {
        let problem = MpcProblem::new(&MpcConfig::default()).expect("default PD");
        let x0 = AxisState::new(1.0, 2.0, -0.5);
        let setpoint = StackedStates::from_fn(|i, _| (i as f64 * 0.1).cos());
        let qp = problem.axis_qp(&x0, &setpoint, &MpcConfig::default().horizontal_bounds());
        let c0 = problem.cost(&x0, &setpoint, &BlockInputs::zeros());
        for s in 0..5 {
            let u = BlockInputs::from_fn(|i, _| ((i + 3 * s) as f64 * 0.7).sin() * 4.0);
            let direct = problem.cost(&x0, &setpoint, &u);
            assert_relative_eq!(direct, c0 + qp.objective(&u), max_relative = 1e-10);
        }
    }

    #[test]
    fn default_hessian_is_positive_definite() {
        let problem = MpcProblem::new(&MpcConfig::default()).expect("default PD");
        let (lo, hi) = problem.hessian_eigen_range();
        assert!(lo > 0.0, "min eigenvalue {lo}");
        assert!(hi > lo);
    }
}
