//! Scaled unscented transform (Wan & van der Merwe 2000): parameters, weights and sigma points.

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use super::angle::{angle_diff, wrap_angle};
use super::FilterError;

/// Parameters (α, β, κ) of the scaled unscented transform.
///
/// λ = α²(N + κ) − N; sigma points x ± √(N + λ)·Lᵢ; weights W₀ᵐ = λ/(N + λ),
/// W₀ᶜ = W₀ᵐ + 1 − α² + β, Wᵢ = 1/(2(N + λ)).
///
/// Default α = 1, β = 2, κ = 0, so λ = 0: W₀ᵐ = 0, W₀ᶜ = 2, Wᵢ = 1/(2N), spread √N·σ. Every
/// weight is non-negative, so each propagated covariance is a sum of positive semi-definite
/// terms (the UKF covariance cannot lose definiteness through the weights), and no weight is
/// large, so there is no cancellation: the transform is exact for linear models to rounding
/// (≈1e-14 relative). The common α = 1e-3 gives W₀ ≈ −10⁶ and W₀ᶜ < 0, which costs ~6 digits and
/// can make P indefinite. β = 2 is optimal for Gaussian priors (it adds the kurtosis term on the
/// centre point). Smaller α (e.g. 0.5) keeps the points closer to the mean for strongly
/// non-linear models, at the price of negative centre weights.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UkfParams {
    /// Spread α > 0 of the sigma points around the mean.
    pub alpha: f64,
    /// Prior-distribution parameter β (2 for a Gaussian).
    pub beta: f64,
    /// Secondary scaling κ, with N + κ > 0.
    pub kappa: f64,
}

impl Default for UkfParams {
    fn default() -> Self {
        Self {
            alpha: 1.0,
            beta: 2.0,
            kappa: 0.0,
        }
    }
}

/// Weights and spread of the scaled unscented transform for an N-dimensional state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UtWeights<const N: usize> {
    gamma: f64,
    mean_centre: f64,
    cov_centre: f64,
    other: f64,
}

impl<const N: usize> UtWeights<N> {
    /// Weights from `params`.
    ///
    /// # Errors
    /// [`FilterError::InvalidParameter`] unless α > 0, N + κ > 0, N ≥ 1 and all are finite.
    pub fn new(params: &UkfParams) -> Result<Self, FilterError> {
        let UkfParams { alpha, beta, kappa } = *params;
        if N == 0 {
            return Err(FilterError::InvalidParameter {
                what: "state dimension must be at least 1",
            });
        }
        if !(alpha.is_finite() && beta.is_finite() && kappa.is_finite()) {
            return Err(FilterError::InvalidParameter {
                what: "alpha, beta and kappa must be finite",
            });
        }
        if alpha <= 0.0 {
            return Err(FilterError::InvalidParameter {
                what: "alpha must be > 0",
            });
        }
        let n = N as f64;
        if n + kappa <= 0.0 {
            return Err(FilterError::InvalidParameter {
                what: "N + kappa must be > 0",
            });
        }
        let c = alpha * alpha * (n + kappa); // N + λ
        let lambda = c - n;
        let mean_centre = lambda / c;
        Ok(Self {
            gamma: c.sqrt(),
            mean_centre,
            cov_centre: mean_centre + 1.0 - alpha * alpha + beta,
            other: 0.5 / c,
        })
    }

    /// Spread γ = √(N + λ).
    pub fn gamma(&self) -> f64 {
        self.gamma
    }

    /// Mean weight W₀ᵐ of the centre point.
    pub fn mean_centre(&self) -> f64 {
        self.mean_centre
    }

    /// Covariance weight W₀ᶜ of the centre point.
    pub fn cov_centre(&self) -> f64 {
        self.cov_centre
    }

    /// Mean and covariance weight Wᵢ of each of the other 2N points.
    pub fn other(&self) -> f64 {
        self.other
    }
}

/// 2N + 1 sigma points of dimension D drawn for an N-dimensional state: the centre, and the
/// points along +Lᵢ and −Lᵢ (stable Rust cannot size an array 2N + 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SigmaPoints<const D: usize, const N: usize> {
    /// Point 0, the mean.
    pub centre: SVector<f64, D>,
    /// Points x + γLᵢ (or their images).
    pub plus: [SVector<f64, D>; N],
    /// Points x − γLᵢ (or their images).
    pub minus: [SVector<f64, D>; N],
}

impl<const N: usize> SigmaPoints<N, N> {
    /// Sigma points x, x ± γ·(column i of `sqrt`), where sqrt·sqrtᵀ = P.
    pub fn from_sqrt(x: &SVector<f64, N>, sqrt: &SMatrix<f64, N, N>, gamma: f64) -> Self {
        Self {
            centre: *x,
            plus: core::array::from_fn(|i| x + sqrt.column(i) * gamma),
            minus: core::array::from_fn(|i| x - sqrt.column(i) * gamma),
        }
    }
}

impl<const D: usize, const N: usize> SigmaPoints<D, N> {
    /// The images f(χᵢ) of all points.
    pub fn map<const E: usize>(
        &self,
        mut f: impl FnMut(&SVector<f64, D>) -> SVector<f64, E>,
    ) -> SigmaPoints<E, N> {
        SigmaPoints {
            centre: f(&self.centre),
            plus: core::array::from_fn(|i| f(&self.plus[i])),
            minus: core::array::from_fn(|i| f(&self.minus[i])),
        }
    }

    /// Applies `f` to every point in place.
    pub fn for_each_mut(&mut self, mut f: impl FnMut(&mut SVector<f64, D>)) {
        f(&mut self.centre);
        self.plus.iter_mut().for_each(&mut f);
        self.minus.iter_mut().for_each(&mut f);
    }

    /// All 2N + 1 points: centre, then the plus points, then the minus points.
    pub fn iter(&self) -> impl Iterator<Item = &SVector<f64, D>> {
        core::iter::once(&self.centre)
            .chain(self.plus.iter())
            .chain(self.minus.iter())
    }

    /// The points paired with their mean weights (the covariance weights differ only for the
    /// centre: see [`UtWeights::cov_centre`]).
    pub fn iter_mean_weighted<'a>(
        &'a self,
        w: &UtWeights<N>,
    ) -> impl Iterator<Item = (f64, &'a SVector<f64, D>)> + 'a {
        let (w0, wi) = (w.mean_centre, w.other);
        self.iter()
            .enumerate()
            .map(move |(k, p)| (if k == 0 { w0 } else { wi }, p))
    }

    /// `true` if every point is finite.
    pub fn all_finite(&self) -> bool {
        self.iter().all(|p| p.iter().all(|v| v.is_finite()))
    }

    /// Plain weighted mean Σ Wᵢᵐ χᵢ, accumulated as χ₀ + Σ Wᵢᵐ (χᵢ − χ₀) (the weights sum to 1)
    /// to avoid cancellation when the points are far from the origin.
    pub fn weighted_mean(&self, w: &UtWeights<N>) -> SVector<f64, D> {
        let mut acc = SVector::<f64, D>::zeros();
        for (p, m) in self.plus.iter().zip(self.minus.iter()) {
            acc += (p - self.centre) + (m - self.centre);
        }
        self.centre + acc * w.other
    }

    /// Circular mean atan2(Σ Wᵢ sin θᵢ, Σ Wᵢ cos θᵢ) of component `index` (an angle), in (−π, π].
    /// Falls back to the centre's angle if the resultant vanishes (spread ≳ π).
    pub fn circular_mean(&self, w: &UtWeights<N>, index: usize) -> f64 {
        let (mut s, mut c) = (0.0, 0.0);
        for (wk, p) in self.iter_mean_weighted(w) {
            let (sk, ck) = p[index].sin_cos();
            s += wk * sk;
            c += wk * ck;
        }
        if s.hypot(c) < 1e-9 {
            wrap_angle(self.centre[index])
        } else {
            wrap_angle(s.atan2(c))
        }
    }

    /// Mean of component `index` (an angle) in the tangent space at the centre point:
    /// wrap(θ₀ + Σ Wᵢ wrap(θᵢ − θ₀)). Consistent with wrapped residuals, always defined; equal to
    /// [`SigmaPoints::circular_mean`] for symmetric spreads.
    pub fn tangent_angle_mean(&self, w: &UtWeights<N>, index: usize) -> f64 {
        let t0 = self.centre[index];
        let mut acc = 0.0;
        for (p, m) in self.plus.iter().zip(self.minus.iter()) {
            acc += angle_diff(p[index], t0) + angle_diff(m[index], t0);
        }
        wrap_angle(t0 + w.other * acc)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector3};

    #[test]
    fn weights_sum_to_one_and_reproduce_covariance() {
        for params in [
            UkfParams::default(),
            UkfParams {
                alpha: 0.5,
                beta: 2.0,
                kappa: 1.0,
            },
        ] {
            let w = UtWeights::<3>::new(&params).expect("valid");
            assert!((w.mean_centre() + 6.0 * w.other() - 1.0).abs() < 1e-14);
            let p = Matrix3::new(2.0, 0.3, 0.1, 0.3, 1.0, -0.2, 0.1, -0.2, 0.5);
            let l = p.cholesky().expect("spd").l();
            let x = Vector3::new(10.0, -3.0, 0.2);
            let s = SigmaPoints::from_sqrt(&x, &l, w.gamma());
            assert!((s.weighted_mean(&w) - x).norm() < 1e-13);
            let mut c = Matrix3::zeros();
            for (k, pt) in s.iter().enumerate() {
                let wk = if k == 0 { w.cov_centre() } else { w.other() };
                c += (pt - x) * (pt - x).transpose() * wk;
            }
            assert!((c - p).norm() < 1e-13);
        }
    }

    #[test]
    fn invalid_params_rejected() {
        let bad = [
            UkfParams {
                alpha: 0.0,
                ..UkfParams::default()
            },
            UkfParams {
                kappa: -3.0,
                ..UkfParams::default()
            },
            UkfParams {
                beta: f64::NAN,
                ..UkfParams::default()
            },
        ];
        for p in bad {
            assert!(UtWeights::<3>::new(&p).is_err(), "{p:?}");
        }
    }
}
