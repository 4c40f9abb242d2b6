//! Small matrix helpers shared by the filters.

use nalgebra::{SMatrix, SVector};

use super::FilterError;

/// Replaces `m` by (m + mᵀ)/2, in place. Off-diagonal pairs become bit-identical.
pub fn symmetrize<const N: usize>(m: &mut SMatrix<f64, N, N>) {
    for j in 0..N {
        for i in (j + 1)..N {
            let v = 0.5 * (m[(i, j)] + m[(j, i)]);
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
}

/// The symmetric part (m + mᵀ)/2 of `m`.
pub fn symmetric_part<const N: usize>(m: &SMatrix<f64, N, N>) -> SMatrix<f64, N, N> {
    let mut s = *m;
    symmetrize(&mut s);
    s
}

/// `true` if every entry of `m` is finite.
pub fn all_finite<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> bool {
    m.iter().all(|v| v.is_finite())
}

/// `Ok(())` if every entry of `m` is finite, else [`super::FilterError::NonFinite`] naming `what`.
pub(crate) fn check_finite<const R: usize, const C: usize>(
    m: &SMatrix<f64, R, C>,
    what: &'static str,
) -> Result<(), super::FilterError> {
    if all_finite(m) {
        Ok(())
    } else {
        Err(super::FilterError::NonFinite { what })
    }
}

/// A state and covariance to (re)start a filter with: both finite, the covariance symmetrised.
pub(crate) fn checked_state<const N: usize>(
    x: SVector<f64, N>,
    p: &SMatrix<f64, N, N>,
) -> Result<(SVector<f64, N>, SMatrix<f64, N, N>), FilterError> {
    check_finite(&x, "state")?;
    check_finite(p, "covariance")?;
    Ok((x, symmetric_part(p)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;

    #[test]
    fn symmetrize_makes_exactly_symmetric() {
        let mut m = Matrix3::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0);
        symmetrize(&mut m);
        assert_eq!(m, m.transpose());
        assert_eq!(m[(0, 1)], 3.0);
        assert_eq!(m[(2, 2)], 9.0);
    }

    #[test]
    fn finiteness() {
        let mut m = Matrix3::<f64>::identity();
        assert!(check_finite(&m, "m").is_ok());
        m[(1, 2)] = f64::NAN;
        assert!(check_finite(&m, "m").is_err());
    }
}
