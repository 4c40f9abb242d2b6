//! Condensed prediction X = Φ x0 + Γ U of one axis over the horizon (Eq. 11 rolled out, with the
//! move blocking of Eq. 13).

use super::model::{input, step, step_dt, transition, BLOCK_OF_STEP};
use super::{AxisState, BlockInputs, StackedStates, HORIZON_LEN, N_BLOCKS, N_STACKED};
use nalgebra::{Matrix3, SMatrix};

/// Prediction matrices of one axis: x_{k+1} = Φ_k x0 + Γ_k U for k = 0..39.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    phi: [Matrix3<f64>; HORIZON_LEN],
    gamma: [SMatrix<f64, 3, N_BLOCKS>; HORIZON_LEN],
}

impl Default for Prediction {
    fn default() -> Self {
        Self::new()
    }
}

impl Prediction {
    /// Build Φ_k and Γ_k by the recursion Φ_{k+1} = A_k Φ_k, Γ_{k+1} = A_k Γ_k + B_k e_{block(k)}ᵀ.
    pub fn new() -> Self {
        let mut phi = [Matrix3::identity(); HORIZON_LEN];
        let mut gamma = [SMatrix::<f64, 3, N_BLOCKS>::zeros(); HORIZON_LEN];
        let mut phi_k = Matrix3::identity();
        let mut gamma_k = SMatrix::<f64, 3, N_BLOCKS>::zeros();
        for k in 0..HORIZON_LEN {
            let a = transition(step_dt(k));
            let b = input(step_dt(k));
            phi_k = a * phi_k;
            gamma_k = a * gamma_k;
            let mut col = gamma_k.column_mut(BLOCK_OF_STEP[k]);
            col += b;
            phi[k] = phi_k;
            gamma[k] = gamma_k;
        }
        Prediction { phi, gamma }
    }

    /// Φ_k: how x0 maps to x_{k+1} (k = 0..39).
    pub fn phi(&self, k: usize) -> &Matrix3<f64> {
        &self.phi[k]
    }

    /// Γ_k: how the block inputs map to x_{k+1} (k = 0..39).
    pub fn gamma(&self, k: usize) -> &SMatrix<f64, 3, N_BLOCKS> {
        &self.gamma[k]
    }

    /// Stacked Φ (120×3).
    pub fn phi_stacked(&self) -> SMatrix<f64, N_STACKED, 3> {
        let mut out = SMatrix::<f64, N_STACKED, 3>::zeros();
        for k in 0..HORIZON_LEN {
            out.fixed_view_mut::<3, 3>(3 * k, 0).copy_from(&self.phi[k]);
        }
        out
    }

    /// Stacked Γ (120×11).
    pub fn gamma_stacked(&self) -> SMatrix<f64, N_STACKED, N_BLOCKS> {
        let mut out = SMatrix::<f64, N_STACKED, N_BLOCKS>::zeros();
        for k in 0..HORIZON_LEN {
            out.fixed_view_mut::<3, N_BLOCKS>(3 * k, 0)
                .copy_from(&self.gamma[k]);
        }
        out
    }

    /// Predicted states x_1..x_40 from `x0` under block inputs `u`, by simulating the exact model
    /// (cheaper than the 120×11 product and identical up to rounding).
    pub fn predict(x0: &AxisState, u: &BlockInputs) -> StackedStates {
        let mut out = StackedStates::zeros();
        let mut x = *x0;
        for k in 0..HORIZON_LEN {
            x = step(&x, u[BLOCK_OF_STEP[k]], step_dt(k));
            out.fixed_rows_mut::<3>(3 * k).copy_from(&x);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn matrices_match_simulation() {
        let p = Prediction::new();
        let x0 = AxisState::new(0.3, -1.0, 0.7);
        let u = BlockInputs::from_fn(|i, _| (i as f64 * 0.37).sin() * 2.0);
        let sim = Prediction::predict(&x0, &u);
        let lin = p.phi_stacked() * x0 + p.gamma_stacked() * u;
        assert_relative_eq!(sim, lin, epsilon = 1e-9, max_relative = 1e-12);
    }
}
