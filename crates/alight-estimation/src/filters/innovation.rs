//! The innovation of a measurement: what gating looks at before a correction.

use nalgebra::{SMatrix, SVector};

use super::FactorPath;

/// Innovation of a measurement z against a filter's prediction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Innovation<const M: usize> {
    /// Predicted measurement ẑ (H x for the LKF, the unscented mean for the UKF).
    pub predicted: SVector<f64, M>,
    /// Residual y = z − ẑ (angle-aware for the UKF, through the model).
    pub residual: SVector<f64, M>,
    /// Innovation covariance S (symmetrised, before any regularisation).
    pub covariance: SMatrix<f64, M, M>,
    /// Squared Mahalanobis distance yᵀ S⁻¹ y (with the regularised S if a fallback was needed).
    pub mahalanobis_sq: f64,
    /// The factorisation path taken for S.
    pub factor_path: FactorPath,
}

impl<const M: usize> Innovation<M> {
    /// `true` if the squared Mahalanobis distance is at most `gate_sq` (e.g. a χ²(M) quantile).
    pub fn within_gate(&self, gate_sq: f64) -> bool {
        self.mahalanobis_sq <= gate_sq
    }
}
