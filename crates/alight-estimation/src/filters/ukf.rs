//! Unscented Kalman filter (§6.2; Wan & van der Merwe 2000) over a user model.

use nalgebra::{SMatrix, SVector};

use super::angle::wrap_angle;
use super::linalg::{check_finite, checked_state, symmetric_part, symmetrize};
use super::{
    FactorPath, FactorStats, FilterError, Innovation, SigmaPoints, SpdFactor, UkfParams, UtWeights,
};

/// A process and measurement model for [`Ukf`]: N states, M-dimensional measurements.
///
/// Angles: list the state components that are angles in [`UkfModel::angle_components`] (and the
/// measurement's in [`UkfModel::measurement_angle_components`]); the default residuals then wrap
/// them to (−π, π], the default means take their circular mean, and the default
/// [`UkfModel::normalize_state`] wraps them. With no angle components the defaults are plain
/// vector arithmetic. Any default can be overridden (e.g. with
/// [`SigmaPoints::tangent_angle_mean`]). Indices ≥ the dimension are ignored.
pub trait UkfModel<const N: usize, const M: usize> {
    /// State after `dt` seconds, x_{k+1} = f(x_k, dt).
    fn transition(&self, x: &SVector<f64, N>, dt: f64) -> SVector<f64, N>;

    /// Predicted measurement h(x).
    fn measurement(&self, x: &SVector<f64, N>) -> SVector<f64, M>;

    /// Indices of the state components that are angles (rad). Default: none.
    fn angle_components(&self) -> &[usize] {
        &[]
    }

    /// Indices of the measurement components that are angles (rad). Default: none.
    fn measurement_angle_components(&self) -> &[usize] {
        &[]
    }

    /// x − y, with the angle components wrapped to (−π, π].
    fn state_residual(&self, x: &SVector<f64, N>, y: &SVector<f64, N>) -> SVector<f64, N> {
        let mut d = x - y;
        wrap_components(&mut d, self.angle_components());
        d
    }

    /// z − h, with the measurement's angle components wrapped to (−π, π].
    fn measurement_residual(&self, z: &SVector<f64, M>, h: &SVector<f64, M>) -> SVector<f64, M> {
        let mut d = z - h;
        wrap_components(&mut d, self.measurement_angle_components());
        d
    }

    /// Weighted mean of state sigma points: weighted sum, circular mean for angle components.
    fn state_mean(&self, points: &SigmaPoints<N, N>, weights: &UtWeights<N>) -> SVector<f64, N> {
        let mut m = points.weighted_mean(weights);
        for &i in self.angle_components().iter().filter(|&&i| i < N) {
            m[i] = points.circular_mean(weights, i);
        }
        m
    }

    /// Weighted mean of measurement sigma points: weighted sum, circular mean for angle
    /// components.
    fn measurement_mean(
        &self,
        points: &SigmaPoints<M, N>,
        weights: &UtWeights<N>,
    ) -> SVector<f64, M> {
        let mut m = points.weighted_mean(weights);
        for &i in self
            .measurement_angle_components()
            .iter()
            .filter(|&&i| i < M)
        {
            m[i] = points.circular_mean(weights, i);
        }
        m
    }

    /// Wraps/normalises a state in place. Called on every sigma point, every transition
    /// output, every mean and after every correction. Default: wraps the angle components to
    /// (−π, π].
    fn normalize_state(&self, x: &mut SVector<f64, N>) {
        wrap_components(x, self.angle_components());
    }
}

/// Wraps the listed components of `v` to (−π, π] (indices out of range are ignored).
fn wrap_components<const D: usize>(v: &mut SVector<f64, D>, indices: &[usize]) {
    for &i in indices {
        if let Some(a) = v.get_mut(i) {
            *a = wrap_angle(*a);
        }
    }
}

/// Mean and covariance after an unscented prediction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moments<const N: usize> {
    /// Predicted mean.
    pub mean: SVector<f64, N>,
    /// Predicted covariance (exactly symmetric).
    pub covariance: SMatrix<f64, N, N>,
    /// Factorisation path taken for the square root of the prior covariance.
    pub sqrt_path: FactorPath,
}

/// Rolls a single state forward through the model: normalize(f(x, dt)). Pure.
pub fn propagate_state<const N: usize, const M: usize, Mdl: UkfModel<N, M> + ?Sized>(
    model: &Mdl,
    x: &SVector<f64, N>,
    dt: f64,
) -> SVector<f64, N> {
    let mut y = model.transition(x, dt);
    model.normalize_state(&mut y);
    y
}

/// Unscented prediction of (x, P) through the model, plus process noise Q. Pure: this is
/// [`Ukf::predict`] without a filter, e.g. to propagate a covariance along a prediction horizon.
///
/// # Errors
/// [`FilterError::NonFinite`] for non-finite inputs or model outputs;
/// [`FilterError::NotPositiveDefinite`] if P cannot be factorised.
pub fn unscented_predict<const N: usize, const M: usize, Mdl: UkfModel<N, M> + ?Sized>(
    model: &Mdl,
    weights: &UtWeights<N>,
    x: &SVector<f64, N>,
    p: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    dt: f64,
) -> Result<Moments<N>, FilterError> {
    if !dt.is_finite() {
        return Err(FilterError::NonFinite { what: "dt" });
    }
    check_finite(x, "state")?;
    check_finite(q, "process noise Q")?;
    let factor = SpdFactor::new(p, "state covariance P")?;
    let chi = sigma_points(model, weights, x, &factor);
    let mut y = chi.map(|s| model.transition(s, dt));
    y.for_each_mut(|s| model.normalize_state(s));
    if !y.all_finite() {
        return Err(FilterError::NonFinite {
            what: "transition output",
        });
    }
    let mut mean = model.state_mean(&y, weights);
    model.normalize_state(&mut mean);
    check_finite(&mean, "predicted mean")?;
    // P = Q + Σ Wᶜ (Yᵢ − x̄)(Yᵢ − x̄)ᵀ: with non-negative weights a sum of PSD terms.
    let mut cov = symmetric_part(q);
    let d0 = model.state_residual(&y.centre, &mean);
    cov.ger(weights.cov_centre(), &d0, &d0, 1.0);
    for s in y.plus.iter().chain(y.minus.iter()) {
        let d = model.state_residual(s, &mean);
        cov.ger(weights.other(), &d, &d, 1.0);
    }
    symmetrize(&mut cov);
    check_finite(&cov, "predicted covariance")?;
    Ok(Moments {
        mean,
        covariance: cov,
        sqrt_path: factor.path(),
    })
}

/// Normalised sigma points of (x, factor).
fn sigma_points<const N: usize, const M: usize, Mdl: UkfModel<N, M> + ?Sized>(
    model: &Mdl,
    weights: &UtWeights<N>,
    x: &SVector<f64, N>,
    factor: &SpdFactor<N>,
) -> SigmaPoints<N, N> {
    let mut chi = SigmaPoints::from_sqrt(x, &factor.sqrt(), weights.gamma());
    chi.for_each_mut(|s| model.normalize_state(s));
    chi
}

/// Everything a correction needs, computed once.
struct Update<const N: usize, const M: usize> {
    innovation: Innovation<M>,
    s_factor: SpdFactor<M>,
    p_path: FactorPath,
    /// State deviations χᵢ − x.
    dx: SigmaPoints<N, N>,
    /// Measurement deviations Zᵢ − ẑ.
    dz: SigmaPoints<M, N>,
    /// Cross covariance Pxz.
    pxz: SMatrix<f64, N, M>,
    /// Symmetric part of R.
    r: SMatrix<f64, M, M>,
}

/// Unscented Kalman filter with N states and M-dimensional measurements. No allocation.
///
/// Prediction propagates 2N + 1 sigma points through [`UkfModel::transition`]. Correction draws
/// fresh sigma points from the predicted (x, P) (so Q is accounted for, and it is exact for a
/// linear measurement), and updates P as Σ Wᶜᵢ (dxᵢ − K dzᵢ)(dxᵢ − K dzᵢ)ᵀ + K R Kᵀ — the
/// unscented analogue of the Joseph form: a sum of PSD terms for non-negative weights, exact
/// for any gain. P is symmetrised after every step.
#[derive(Debug, Clone, PartialEq)]
pub struct Ukf<const N: usize, const M: usize> {
    x: SVector<f64, N>,
    p: SMatrix<f64, N, N>,
    params: UkfParams,
    weights: UtWeights<N>,
    stats: FactorStats,
}

impl<const N: usize, const M: usize> Ukf<N, M> {
    /// A filter at (x0, p0) with unscented-transform parameters `params`.
    ///
    /// # Errors
    /// [`FilterError::NonFinite`] for non-finite x0 or p0; [`FilterError::InvalidParameter`]
    /// for invalid `params` (see [`UtWeights::new`]).
    pub fn new(
        x0: SVector<f64, N>,
        p0: SMatrix<f64, N, N>,
        params: UkfParams,
    ) -> Result<Self, FilterError> {
        let weights = UtWeights::new(&params)?;
        check_finite(&x0, "initial state")?;
        check_finite(&p0, "initial covariance")?;
        Ok(Self {
            x: x0,
            p: symmetric_part(&p0),
            params,
            weights,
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

    /// The unscented-transform parameters.
    pub fn params(&self) -> &UkfParams {
        &self.params
    }

    /// The unscented-transform weights.
    pub fn weights(&self) -> &UtWeights<N> {
        &self.weights
    }

    /// Counts of factorisation paths taken by [`Ukf::predict`] and [`Ukf::correct`] (P and S);
    /// [`Ukf::innovation`] does not count.
    pub fn factor_stats(&self) -> FactorStats {
        self.stats
    }

    /// Re-initialises the filter at (x, p) (x is not normalised: pass a normalised state).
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

    /// Prediction over `dt` seconds with process noise `q` (additive, already scaled for dt).
    ///
    /// # Errors
    /// As [`unscented_predict`]; the filter is unchanged on error.
    pub fn predict<Mdl: UkfModel<N, M> + ?Sized>(
        &mut self,
        model: &Mdl,
        q: &SMatrix<f64, N, N>,
        dt: f64,
    ) -> Result<(), FilterError> {
        let m = unscented_predict(model, &self.weights, &self.x, &self.p, q, dt)?;
        self.stats.record(m.sqrt_path);
        self.x = m.mean;
        self.p = m.covariance;
        Ok(())
    }

    /// Innovation of measurement `z` with noise covariance `r`, without changing the filter:
    /// predicted measurement ẑ, residual z − ẑ (through [`UkfModel::measurement_residual`]), S
    /// and the squared Mahalanobis distance, for gating before [`Ukf::correct`].
    ///
    /// # Errors
    /// [`FilterError::NonFinite`] for non-finite z, R or model outputs;
    /// [`FilterError::NotPositiveDefinite`] if P or S cannot be factorised.
    pub fn innovation<Mdl: UkfModel<N, M> + ?Sized>(
        &self,
        model: &Mdl,
        z: &SVector<f64, M>,
        r: &SMatrix<f64, M, M>,
    ) -> Result<Innovation<M>, FilterError> {
        Ok(self.update(model, z, r)?.innovation)
    }

    /// Correction with measurement `z`, noise covariance `r`. Returns the applied innovation.
    ///
    /// # Errors
    /// As [`Ukf::innovation`]; the filter is unchanged on error.
    pub fn correct<Mdl: UkfModel<N, M> + ?Sized>(
        &mut self,
        model: &Mdl,
        z: &SVector<f64, M>,
        r: &SMatrix<f64, M, M>,
    ) -> Result<Innovation<M>, FilterError> {
        let u = self.update(model, z, r)?;
        // K = Pxz S⁻¹  ⇔  Kᵀ = S⁻¹ Pxzᵀ (S symmetric).
        let k = u.s_factor.solve(&u.pxz.transpose()).transpose();
        let mut x = self.x + k * u.innovation.residual;
        model.normalize_state(&mut x);
        let mut p = k * u.r * k.transpose();
        let e0 = u.dx.centre - k * u.dz.centre;
        p.ger(self.weights.cov_centre(), &e0, &e0, 1.0);
        for (dx, dz) in
            u.dx.plus
                .iter()
                .zip(u.dz.plus.iter())
                .chain(u.dx.minus.iter().zip(u.dz.minus.iter()))
        {
            let e = dx - k * dz;
            p.ger(self.weights.other(), &e, &e, 1.0);
        }
        symmetrize(&mut p);
        check_finite(&x, "corrected state")?;
        check_finite(&p, "corrected covariance")?;
        self.stats.record(u.p_path);
        self.stats.record(u.innovation.factor_path);
        self.x = x;
        self.p = p;
        Ok(u.innovation)
    }

    fn update<Mdl: UkfModel<N, M> + ?Sized>(
        &self,
        model: &Mdl,
        z: &SVector<f64, M>,
        r: &SMatrix<f64, M, M>,
    ) -> Result<Update<N, M>, FilterError> {
        check_finite(z, "measurement z")?;
        check_finite(r, "measurement noise R")?;
        let w = &self.weights;
        let p_factor = SpdFactor::new(&self.p, "state covariance P")?;
        let chi = sigma_points(model, w, &self.x, &p_factor);
        let zs = chi.map(|s| model.measurement(s));
        if !zs.all_finite() {
            return Err(FilterError::NonFinite {
                what: "measurement model output",
            });
        }
        let predicted = model.measurement_mean(&zs, w);
        check_finite(&predicted, "predicted measurement")?;
        let dx = chi.map(|s| model.state_residual(s, &self.x));
        let dz = zs.map(|s| model.measurement_residual(s, &predicted));
        let r = symmetric_part(r);
        let mut s = r;
        let mut pxz = SMatrix::<f64, N, M>::zeros();
        s.ger(w.cov_centre(), &dz.centre, &dz.centre, 1.0);
        pxz.ger(w.cov_centre(), &dx.centre, &dz.centre, 1.0);
        for (a, b) in dx
            .plus
            .iter()
            .zip(dz.plus.iter())
            .chain(dx.minus.iter().zip(dz.minus.iter()))
        {
            s.ger(w.other(), b, b, 1.0);
            pxz.ger(w.other(), a, b, 1.0);
        }
        symmetrize(&mut s);
        let residual = model.measurement_residual(z, &predicted);
        check_finite(&residual, "measurement residual")?;
        let s_factor = SpdFactor::new(&s, "innovation covariance S")?;
        Ok(Update {
            innovation: Innovation {
                predicted,
                residual,
                covariance: s,
                mahalanobis_sq: s_factor.inv_quadratic(&residual),
                factor_path: s_factor.path(),
            },
            s_factor,
            p_path: p_factor.path(),
            dx,
            dz,
            pxz,
            r,
        })
    }
}
