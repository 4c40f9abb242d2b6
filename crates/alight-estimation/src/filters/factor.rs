//! Factorisation of covariance matrices with a documented fallback.
//!
//! Used by both filters to apply S⁻¹ (gain, Mahalanobis distance) and by the UKF for the matrix
//! square root of P (sigma points). Policy, in order:
//!
//! 1. **Cholesky** of the symmetric part (m + mᵀ)/2 (`nalgebra::Cholesky`). A pivot is rejected
//!    as numerical noise if L_jj² < [`PIVOT_RTOL`]·A_jj (the share of the j-th variance not
//!    explained by the previous ones, a scale-free test).
//! 2. **Diagonal jitter**: retry with A + ε_k·D for ε_k in [`JITTER_LEVELS`], D = diag(A) (each
//!    diagonal floored at 10⁻¹²·max diag, or 1 if no diagonal is positive). Scaling by diag(A)
//!    rather than by trace/N keeps the jitter unit-consistent when states have different units
//!    (m² next to m⁻²): it is the same as adding ε_k·I to the correlation matrix.
//! 3. **Clamped eigendecomposition** of the correlation matrix C = D^-½ A D^-½ (cyclic Jacobi):
//!    eigenvalues below [`EIGEN_FLOOR`]·max(λ_max, 1) are raised to that floor, and the factor
//!    represents A' = D^½ V Λ' Vᵀ D^½.
//!
//! The path taken is reported by [`FactorPath`] so that estimators can count fallbacks
//! ([`FactorStats`]). Only non-finite input or a non-converging eigen iteration is an error.

use nalgebra::{Cholesky, Const, SMatrix, SVector};

use super::eigen::symmetric_eigen;
use super::linalg::symmetric_part;
use super::FilterError;

/// Relative diagonal jitters tried after a failed Cholesky, in order.
pub const JITTER_LEVELS: [f64; 4] = [1e-12, 1e-10, 1e-8, 1e-6];
/// A Cholesky pivot with L_jj² < `PIVOT_RTOL`·A_jj counts as a failure (rank deficiency).
pub const PIVOT_RTOL: f64 = 1e-13;
/// Floor for the eigenvalues of the correlation matrix in the last-resort path.
pub const EIGEN_FLOOR: f64 = 1e-10;

/// Which path of the factorisation policy produced a factor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FactorPath {
    /// Plain Cholesky of the symmetric part: the factor is exact.
    Cholesky,
    /// Cholesky after adding `relative`·diag(A) (`level` indexes [`JITTER_LEVELS`]).
    Jitter {
        /// Index into [`JITTER_LEVELS`].
        level: u8,
        /// The relative jitter ε that succeeded.
        relative: f64,
    },
    /// Clamped eigendecomposition; `clamped` eigenvalues were raised to the floor.
    Eigen {
        /// How many eigenvalues were below the floor.
        clamped: u8,
    },
}

impl FactorPath {
    /// `true` unless the plain Cholesky succeeded.
    pub fn is_fallback(&self) -> bool {
        !matches!(self, FactorPath::Cholesky)
    }
}

/// Counts of factorisation paths taken by a filter since construction.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FactorStats {
    /// Plain Cholesky successes.
    pub cholesky: u64,
    /// Successes after diagonal jitter.
    pub jitter: u64,
    /// Clamped-eigendecomposition fallbacks.
    pub eigen: u64,
}

impl FactorStats {
    /// Adds one factorisation that took `path`.
    pub fn record(&mut self, path: FactorPath) {
        match path {
            FactorPath::Cholesky => self.cholesky += 1,
            FactorPath::Jitter { .. } => self.jitter += 1,
            FactorPath::Eigen { .. } => self.eigen += 1,
        }
    }

    /// Number of factorisations that needed a fallback.
    pub fn fallbacks(&self) -> u64 {
        self.jitter + self.eigen
    }
}

#[derive(Debug, Clone)]
enum Repr<const N: usize> {
    Chol(Cholesky<f64, Const<N>>),
    Eigen {
        /// √d_i of the diagonal scaling.
        d_sqrt: SVector<f64, N>,
        /// Eigenvectors of the correlation matrix (columns).
        vectors: SMatrix<f64, N, N>,
        /// Clamped eigenvalues (all ≥ the floor > 0).
        values: SVector<f64, N>,
    },
}

/// A factor of a (regularised) symmetric positive-definite matrix A' ≈ A, usable as a square root
/// (L Lᵀ = A') and to solve A' x = b. See the module documentation for the policy.
#[derive(Debug, Clone)]
pub struct SpdFactor<const N: usize> {
    repr: Repr<N>,
    path: FactorPath,
}

impl<const N: usize> SpdFactor<N> {
    /// Factorises the symmetric part of `a`; `what` names the matrix in errors.
    ///
    /// # Errors
    /// [`FilterError::NonFinite`] if `a` has a non-finite entry;
    /// [`FilterError::NotPositiveDefinite`] if the eigen iteration does not converge.
    pub fn new(a: &SMatrix<f64, N, N>, what: &'static str) -> Result<Self, FilterError> {
        if !a.iter().all(|v| v.is_finite()) {
            return Err(FilterError::NonFinite { what });
        }
        let a = symmetric_part(a);
        if let Some(c) = checked_cholesky(&a) {
            return Ok(Self {
                repr: Repr::Chol(c),
                path: FactorPath::Cholesky,
            });
        }
        let d = diagonal_scale(&a);
        for (level, &eps) in JITTER_LEVELS.iter().enumerate() {
            let mut aj = a;
            for i in 0..N {
                aj[(i, i)] += eps * d[i];
            }
            if let Some(c) = checked_cholesky(&aj) {
                return Ok(Self {
                    repr: Repr::Chol(c),
                    path: FactorPath::Jitter {
                        level: level as u8,
                        relative: eps,
                    },
                });
            }
        }
        // Correlation matrix C = D^-½ A D^-½, clamped eigendecomposition.
        let d_sqrt = d.map(f64::sqrt);
        let mut c = a;
        for j in 0..N {
            for i in 0..N {
                c[(i, j)] /= d_sqrt[i] * d_sqrt[j];
            }
        }
        let (mut values, vectors) =
            symmetric_eigen(&c).ok_or(FilterError::NotPositiveDefinite { what })?;
        let floor = EIGEN_FLOOR * values.max().max(1.0);
        let mut clamped = 0u8;
        for l in values.iter_mut() {
            if *l < floor {
                *l = floor;
                clamped = clamped.saturating_add(1);
            }
        }
        Ok(Self {
            repr: Repr::Eigen {
                d_sqrt,
                vectors,
                values,
            },
            path: FactorPath::Eigen { clamped },
        })
    }

    /// The path the factorisation took.
    pub fn path(&self) -> FactorPath {
        self.path
    }

    /// A square root L with L Lᵀ = A' (lower triangular on the Cholesky paths).
    pub fn sqrt(&self) -> SMatrix<f64, N, N> {
        match &self.repr {
            Repr::Chol(c) => c.l(),
            Repr::Eigen {
                d_sqrt,
                vectors,
                values,
            } => {
                let mut l = *vectors;
                for j in 0..N {
                    let s = values[j].sqrt();
                    for i in 0..N {
                        l[(i, j)] *= d_sqrt[i] * s;
                    }
                }
                l
            }
        }
    }

    /// The regularised matrix A' = L Lᵀ that this factor represents.
    pub fn matrix(&self) -> SMatrix<f64, N, N> {
        let l = self.sqrt();
        let mut m = l * l.transpose();
        super::linalg::symmetrize(&mut m);
        m
    }

    /// Solves A' X = B.
    pub fn solve<const C: usize>(&self, b: &SMatrix<f64, N, C>) -> SMatrix<f64, N, C> {
        match &self.repr {
            Repr::Chol(c) => c.solve(b),
            Repr::Eigen {
                d_sqrt,
                vectors,
                values,
            } => {
                // A'⁻¹ = D^-½ V Λ'⁻¹ Vᵀ D^-½
                let mut x = *b;
                for j in 0..C {
                    for i in 0..N {
                        x[(i, j)] /= d_sqrt[i];
                    }
                }
                let mut y = vectors.transpose() * x;
                for j in 0..C {
                    for i in 0..N {
                        y[(i, j)] /= values[i];
                    }
                }
                let mut x = vectors * y;
                for j in 0..C {
                    for i in 0..N {
                        x[(i, j)] /= d_sqrt[i];
                    }
                }
                x
            }
        }
    }

    /// A'⁻¹.
    pub fn inverse(&self) -> SMatrix<f64, N, N> {
        let mut inv = self.solve(&SMatrix::<f64, N, N>::identity());
        super::linalg::symmetrize(&mut inv);
        inv
    }

    /// The quadratic form yᵀ A'⁻¹ y (squared Mahalanobis length of y), ≥ 0.
    pub fn inv_quadratic(&self, y: &SVector<f64, N>) -> f64 {
        match &self.repr {
            Repr::Chol(c) => {
                // ‖L⁻¹ y‖², reading only the lower triangle of the factor.
                let mut w = *y;
                c.l_dirty().solve_lower_triangular_unchecked_mut(&mut w);
                w.norm_squared()
            }
            Repr::Eigen {
                d_sqrt,
                vectors,
                values,
            } => {
                let w = vectors.transpose() * y.component_div(d_sqrt);
                w.iter().zip(values.iter()).map(|(w, l)| w * w / l).sum()
            }
        }
    }
}

/// Cholesky with the scale-free pivot test; `None` on failure.
fn checked_cholesky<const N: usize>(a: &SMatrix<f64, N, N>) -> Option<Cholesky<f64, Const<N>>> {
    let c = Cholesky::new(*a)?;
    let l = c.l_dirty();
    for j in 0..N {
        let ljj = l[(j, j)];
        if !ljj.is_finite() || ljj * ljj < PIVOT_RTOL * a[(j, j)] {
            return None;
        }
    }
    Some(c)
}

/// The diagonal scaling d of the jitter and eigen paths (see the module documentation).
fn diagonal_scale<const N: usize>(a: &SMatrix<f64, N, N>) -> SVector<f64, N> {
    let max_diag = a.diagonal().max();
    if max_diag > 0.0 {
        let floor = 1e-12 * max_diag;
        a.diagonal().map(|v| v.max(floor))
    } else {
        SVector::repeat(1.0)
    }
}

/// Squared Mahalanobis distance yᵀ S⁻¹ y, using [`SpdFactor`] (so it works for a nearly singular S).
///
/// # Errors
/// As [`SpdFactor::new`].
pub fn mahalanobis_sq<const M: usize>(
    y: &SVector<f64, M>,
    s: &SMatrix<f64, M, M>,
) -> Result<f64, FilterError> {
    if !y.iter().all(|v| v.is_finite()) {
        return Err(FilterError::NonFinite { what: "residual" });
    }
    Ok(SpdFactor::new(s, "innovation covariance")?.inv_quadratic(y))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector3};

    #[test]
    fn spd_takes_cholesky_path() {
        let a = Matrix3::new(4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0);
        let f = SpdFactor::new(&a, "a").expect("factor");
        assert_eq!(f.path(), FactorPath::Cholesky);
        assert!((f.matrix() - a).norm() < 1e-14);
        let b = Vector3::new(1.0, -2.0, 0.5);
        assert!((a * f.solve(&b) - b).norm() < 1e-13);
        let q = f.inv_quadratic(&b);
        assert!((q - b.dot(&(a.try_inverse().expect("inv") * b))).abs() < 1e-12);
    }

    #[test]
    fn rank_deficient_takes_jitter_path() {
        let v = Vector3::new(1.0, 2.0, 3.0);
        let a = v * v.transpose();
        let f = SpdFactor::new(&a, "a").expect("factor");
        assert!(
            matches!(f.path(), FactorPath::Jitter { .. }),
            "{:?}",
            f.path()
        );
        assert!((f.matrix() - a).norm() < 1e-5 * a.norm());
    }

    #[test]
    fn indefinite_takes_eigen_path() {
        let a = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1e-3));
        let f = SpdFactor::new(&a, "a").expect("factor");
        assert_eq!(f.path(), FactorPath::Eigen { clamped: 1 });
        let m = f.matrix();
        assert!((m[(0, 0)] - 1.0).abs() < 1e-12);
        assert!(m[(2, 2)] > 0.0);
        let b = Vector3::new(1.0, 1.0, 0.0);
        assert!((m * f.solve(&b) - b).norm() < 1e-9);
    }
}
