//! Cyclic Jacobi eigendecomposition of a small symmetric matrix (the last-resort path of
//! [`super::SpdFactor`]). Written for the fixed sizes of the filters (N ≲ 12): O(N³) per sweep,
//! quadratic convergence, high relative accuracy, no allocation, no dimension trait bounds.

use nalgebra::{SMatrix, SVector};

/// Sweeps before giving up (a symmetric N ≤ 12 matrix converges in fewer than 10).
const MAX_SWEEPS: usize = 50;

/// Eigenvalues λ and orthonormal eigenvectors V (columns) of the symmetric matrix `a`, with
/// a ≈ V diag(λ) Vᵀ. Only the symmetric part of `a` is meaningful. `None` if `a` is not finite
/// or the iteration did not converge.
pub(crate) fn symmetric_eigen<const N: usize>(
    a: &SMatrix<f64, N, N>,
) -> Option<(SVector<f64, N>, SMatrix<f64, N, N>)> {
    if !a.iter().all(|v| v.is_finite()) {
        return None;
    }
    let mut a = super::linalg::symmetric_part(a);
    let mut v = SMatrix::<f64, N, N>::identity();
    for _ in 0..MAX_SWEEPS {
        let total = a.norm_squared();
        let mut off = 0.0;
        for q in 0..N {
            for p in 0..q {
                off += 2.0 * a[(p, q)] * a[(p, q)];
            }
        }
        if off <= 1e-32 * total || total == 0.0 {
            return Some((a.diagonal(), v));
        }
        for p in 0..N {
            for q in (p + 1)..N {
                let apq = a[(p, q)];
                if apq == 0.0 {
                    continue;
                }
                // Rotation J (J_pp = J_qq = c, J_pq = s, J_qp = −s) that zeroes a_pq in JᵀAJ;
                // t = tan of the rotation angle, the smaller root of t² + 2θt − 1 = 0.
                let theta = (a[(q, q)] - a[(p, p)]) / (2.0 * apq);
                let t = if theta.abs() > 1e150 {
                    0.5 / theta
                } else {
                    theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt())
                };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..N {
                    let (akp, akq) = (a[(k, p)], a[(k, q)]);
                    a[(k, p)] = c * akp - s * akq;
                    a[(k, q)] = s * akp + c * akq;
                }
                for k in 0..N {
                    let (apk, aqk) = (a[(p, k)], a[(q, k)]);
                    a[(p, k)] = c * apk - s * aqk;
                    a[(q, k)] = s * apk + c * aqk;
                }
                a[(p, q)] = 0.0;
                a[(q, p)] = 0.0;
                for k in 0..N {
                    let (vkp, vkq) = (v[(k, p)], v[(k, q)]);
                    v[(k, p)] = c * vkp - s * vkq;
                    v[(k, q)] = s * vkp + c * vkq;
                }
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix4, Vector4};

    #[test]
    fn reconstructs_symmetric_matrix() {
        let b = Matrix4::new(
            4.0, 1.0, -2.0, 0.5, 1.0, 3.0, 0.0, 1.0, -2.0, 0.0, -1.0, 2.0, 0.5, 1.0, 2.0, 0.1,
        );
        let (l, v) = symmetric_eigen(&b).expect("converges");
        let back = v * Matrix4::from_diagonal(&l) * v.transpose();
        assert!((back - b).norm() < 1e-12 * b.norm());
        assert!((v.transpose() * v - Matrix4::identity()).norm() < 1e-13);
        assert!((l.sum() - b.trace()).abs() < 1e-12);
    }

    #[test]
    fn diagonal_and_zero_inputs() {
        let d = Matrix4::from_diagonal(&Vector4::new(1.0, -2.0, 3.0, 0.0));
        let (l, _) = symmetric_eigen(&d).expect("converges");
        assert_eq!(l, Vector4::new(1.0, -2.0, 3.0, 0.0));
        let (l0, _) = symmetric_eigen(&Matrix4::<f64>::zeros()).expect("converges");
        assert_eq!(l0, Vector4::zeros());
        let mut bad = d;
        bad[(0, 1)] = f64::INFINITY;
        assert!(symmetric_eigen(&bad).is_none());
    }
}
