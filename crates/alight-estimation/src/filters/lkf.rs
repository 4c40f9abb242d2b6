//! Linear Kalman filter with a Joseph-form covariance update (§6.1, Eq. 1–2; §7, Eq. 6).

use nalgebra::{SMatrix, SVector};

use super::linalg::{check_finite, checked_state, symmetric_part, symmetrize};
use super::{FactorStats, FilterError, Innovation, SpdFactor};

/// Linear Kalman filter with N states and M-dimensional measurements.
///
/// Prediction x ← F x (+ B u), P ← F P Fᵀ + Q; correction with the Joseph form
/// P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ, which stays positive semi-definite for any gain K and
/// is insensitive to first-order errors in K. P is symmetrised after every step. No allocation.
#[derive(Debug, Clone, PartialEq)]
pub struct Lkf<const N: usize, const M: usize> {
    x: SVector<f64, N>,
    p: SMatrix<f64, N, N>,
    stats: FactorStats,
}

impl<const N: usize, const M: usize> Lkf<N, M> {
    /// A filter at state `x0` with covariance `p0` (symmetrised).
    ///
    /// # Errors
    /// [`FilterError::NonFinite`] if `x0` or `p0` is not finite.
    pub fn new(x0: SVector<f64, N>, p0: SMatrix<f64, N, N>) -> Result<Self, FilterError> {
        check_finite(&x0, "initial state")?;
        check_finite(&p0, "initial covariance")?;
        Ok(Self {
            x: x0,
            p: symmetric_part(&p0),
            stats: FactorStats::default(),
        })
    }

    /// The state estimate x.
    pub fn state(&self) -> &SVector<f64, N> {
        &self.x
    }

    /// The covariance P (exactly symmetric).
    pub fn covariance(&self) -> &SMatrix<f64, N, N> {
        &self.p
    }

    /// Re-initialises the filter (keeps the factorisation counters).
    ///
    /// # Errors
    /// [`FilterError::NonFinite`]; the filter is unchanged on error.
    pub fn set_state(
        &mut self,
        x: SVector<f64, N>,
        p: SMatrix<f64, N, N>,
    ) -> Result<(), FilterError> {
        (self.x, self.p) = checked_state(x, &p)?;
        Ok(())
    }

    /// Counts of the factorisation paths taken for S so far.
    pub fn factor_stats(&self) -> FactorStats {
        self.stats
    }

    /// Prediction x ← F x, P ← F P Fᵀ + Q.
    ///
    /// # Errors
    /// [`FilterError::NonFinite`] for non-finite F, Q or a non-finite result (state unchanged).
    pub fn predict(
        &mut self,
        f: &SMatrix<f64, N, N>,
        q: &SMatrix<f64, N, N>,
    ) -> Result<(), FilterError> {
        check_finite(f, "transition matrix F")?;
        check_finite(q, "process noise Q")?;
        self.commit_prediction(f * self.x, f, q)
    }

    /// Prediction with a control input: x ← F x + B u, P ← F P Fᵀ + Q.
    ///
    /// # Errors
    /// As [`Lkf::predict`], also for non-finite B or u.
    pub fn predict_with_control<const K: usize>(
        &mut self,
        f: &SMatrix<f64, N, N>,
        b: &SMatrix<f64, N, K>,
        u: &SVector<f64, K>,
        q: &SMatrix<f64, N, N>,
    ) -> Result<(), FilterError> {
        check_finite(f, "transition matrix F")?;
        check_finite(b, "input matrix B")?;
        check_finite(u, "input u")?;
        check_finite(q, "process noise Q")?;
        self.commit_prediction(f * self.x + b * u, f, q)
    }

    fn commit_prediction(
        &mut self,
        x: SVector<f64, N>,
        f: &SMatrix<f64, N, N>,
        q: &SMatrix<f64, N, N>,
    ) -> Result<(), FilterError> {
        let mut p = f * self.p * f.transpose() + q;
        symmetrize(&mut p);
        check_finite(&x, "predicted state")?;
        check_finite(&p, "predicted covariance")?;
        self.x = x;
        self.p = p;
        Ok(())
    }

    /// Innovation of z = H x + v, v ~ N(0, R), without changing the filter (for gating).
    ///
    /// # Errors
    /// [`FilterError::NonFinite`] for non-finite H, z, R; [`FilterError::NotPositiveDefinite`] if
    /// S cannot be factorised.
    pub fn innovation(
        &self,
        h: &SMatrix<f64, M, N>,
        z: &SVector<f64, M>,
        r: &SMatrix<f64, M, M>,
    ) -> Result<Innovation<M>, FilterError> {
        Ok(self.innovation_factor(h, z, r)?.0)
    }

    fn innovation_factor(
        &self,
        h: &SMatrix<f64, M, N>,
        z: &SVector<f64, M>,
        r: &SMatrix<f64, M, M>,
    ) -> Result<(Innovation<M>, SpdFactor<M>), FilterError> {
        check_finite(h, "measurement matrix H")?;
        check_finite(z, "measurement z")?;
        check_finite(r, "measurement noise R")?;
        let predicted = h * self.x;
        let residual = z - predicted;
        let mut s = h * self.p * h.transpose() + r;
        symmetrize(&mut s);
        let factor = SpdFactor::new(&s, "innovation covariance S")?;
        let innovation = Innovation {
            predicted,
            residual,
            covariance: s,
            mahalanobis_sq: factor.inv_quadratic(&residual),
            factor_path: factor.path(),
        };
        Ok((innovation, factor))
    }

    /// Correction with the optimal gain K = P Hᵀ S⁻¹ and the Joseph-form covariance update.
    /// Returns the innovation that was applied.
    ///
    /// # Errors
    /// As [`Lkf::innovation`]; the filter is unchanged on error.
    pub fn correct(
        &mut self,
        h: &SMatrix<f64, M, N>,
        z: &SVector<f64, M>,
        r: &SMatrix<f64, M, M>,
    ) -> Result<Innovation<M>, FilterError> {
        let (innovation, factor) = self.innovation_factor(h, z, r)?;
        // Kᵀ = S⁻¹ H P (P symmetric).
        let k = factor.solve(&(h * self.p)).transpose();
        self.stats.record(innovation.factor_path);
        self.apply_gain(h, r, &k, &innovation.residual)?;
        Ok(innovation)
    }

    /// Correction with a caller-supplied gain `k` (e.g. a scaled or partial-update gain). The
    /// Joseph form keeps P positive semi-definite for any K.
    ///
    /// # Errors
    /// As [`Lkf::innovation`], also for a non-finite gain; the filter is unchanged on error.
    pub fn correct_with_gain(
        &mut self,
        h: &SMatrix<f64, M, N>,
        z: &SVector<f64, M>,
        r: &SMatrix<f64, M, M>,
        k: &SMatrix<f64, N, M>,
    ) -> Result<Innovation<M>, FilterError> {
        check_finite(k, "gain K")?;
        let (innovation, _) = self.innovation_factor(h, z, r)?;
        self.stats.record(innovation.factor_path);
        self.apply_gain(h, r, k, &innovation.residual)?;
        Ok(innovation)
    }

    fn apply_gain(
        &mut self,
        h: &SMatrix<f64, M, N>,
        r: &SMatrix<f64, M, M>,
        k: &SMatrix<f64, N, M>,
        residual: &SVector<f64, M>,
    ) -> Result<(), FilterError> {
        let x = self.x + k * residual;
        let p = joseph_update(&self.p, k, h, r);
        check_finite(&x, "corrected state")?;
        check_finite(&p, "corrected covariance")?;
        self.x = x;
        self.p = p;
        Ok(())
    }
}

/// Joseph-form covariance update (I − K H) P (I − K H)ᵀ + K R Kᵀ, symmetrised.
pub fn joseph_update<const N: usize, const M: usize>(
    p: &SMatrix<f64, N, N>,
    k: &SMatrix<f64, N, M>,
    h: &SMatrix<f64, M, N>,
    r: &SMatrix<f64, M, M>,
) -> SMatrix<f64, N, N> {
    let a = SMatrix::<f64, N, N>::identity() - k * h;
    let mut out = a * p * a.transpose() + k * symmetric_part(r) * k.transpose();
    symmetrize(&mut out);
    out
}
