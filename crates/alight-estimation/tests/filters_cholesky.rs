//! Public-API tests of the factorisation policy (Cholesky → jitter → clamped eigen).

use alight_estimation::filters::{mahalanobis_sq, FactorPath, FilterError, SpdFactor};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed};

type M6 = SMatrix<f64, 6, 6>;
type V6 = SVector<f64, 6>;

fn config(cases: u32) -> Config {
    Config {
        cases,
        failure_persistence: Some(Box::new(
            proptest::test_runner::FileFailurePersistence::SourceParallel("proptest-regressions"),
        )),
        rng_algorithm: RngAlgorithm::ChaCha,
        rng_seed: RngSeed::Fixed(0xc401_e5c1),
        ..Config::default()
    }
}

proptest! {
    #![proptest_config(config(256))]

    /// SPD input: plain Cholesky, exact square root and solve.
    #[test]
    fn spd_matrices_factor_exactly(
        a in prop::array::uniform32(-1.0f64..1.0),
        d in prop::array::uniform6(0.01f64..10.0),
        b in prop::array::uniform6(-10.0f64..10.0),
    ) {
        let a = SMatrix::<f64, 6, 6>::from_fn(|i, j| a[(i * 6 + j) % 32]);
        let m = a * a.transpose() + M6::from_diagonal(&V6::from_column_slice(&d));
        let f = SpdFactor::new(&m, "m").unwrap();
        prop_assert_eq!(f.path(), FactorPath::Cholesky);
        let l = f.sqrt();
        prop_assert!((l * l.transpose() - m).amax() <= 1e-12 * m.amax());
        let b = V6::from_column_slice(&b);
        let x = f.solve(&b);
        prop_assert!((m * x - b).amax() <= 1e-9 * b.amax().max(1.0));
        prop_assert!((f.inv_quadratic(&b) - b.dot(&x)).abs() <= 1e-9 * b.dot(&x).max(1.0));
        prop_assert!((f.inverse() * m - M6::identity()).amax() <= 1e-9);
    }

    /// Rank-deficient and slightly indefinite input never panics and gives a usable PD factor.
    #[test]
    fn degenerate_matrices_fall_back(
        v in prop::array::uniform6(-3.0f64..3.0),
        w in prop::array::uniform6(-3.0f64..3.0),
        neg in 0.0f64..1e-2,
    ) {
        let v = V6::from_column_slice(&v);
        let w = V6::from_column_slice(&w);
        let m = v * v.transpose() + w * w.transpose() - M6::identity() * neg;
        let f = SpdFactor::new(&m, "m").unwrap();
        prop_assert!(f.path().is_fallback());
        let mm = f.matrix();
        prop_assert!(mm.iter().all(|x| x.is_finite()));
        prop_assert!(mm.symmetric_eigen().eigenvalues.min() > -1e-9 * mm.amax().max(1e-300));
        let b = V6::repeat(1.0);
        prop_assert!(f.inv_quadratic(&b).is_finite() && f.inv_quadratic(&b) >= 0.0);
        prop_assert!(f.solve(&b).iter().all(|x| x.is_finite()));
    }
}

#[test]
fn each_path_is_reported() {
    let spd = Matrix3::new(2.0, 0.5, 0.0, 0.5, 1.0, 0.1, 0.0, 0.1, 3.0);
    assert_eq!(
        SpdFactor::new(&spd, "spd").unwrap().path(),
        FactorPath::Cholesky
    );

    let v = Vector3::new(1.0, -1.0, 2.0);
    let singular =
        v * v.transpose() + Vector3::new(0.0, 1.0, 1.0) * Vector3::new(0.0, 1.0, 1.0).transpose();
    let f = SpdFactor::new(&singular, "singular").unwrap();
    assert!(
        matches!(f.path(), FactorPath::Jitter { .. }),
        "{:?}",
        f.path()
    );
    assert!((f.matrix() - singular).amax() < 1e-6 * singular.amax());

    let mut indefinite = spd;
    indefinite[(2, 2)] = -0.1;
    let f = SpdFactor::new(&indefinite, "indefinite").unwrap();
    assert!(
        matches!(f.path(), FactorPath::Eigen { clamped: 1 }),
        "{:?}",
        f.path()
    );
    assert!(f.matrix().symmetric_eigen().eigenvalues.min() > 0.0);

    let f = SpdFactor::new(&Matrix3::zeros(), "zero").unwrap();
    assert!(f.path().is_fallback());
    assert!(f.matrix().amax() < 1e-9);
}

#[test]
fn asymmetric_input_uses_the_symmetric_part() {
    let a = Matrix3::new(2.0, 1.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 1.0);
    let f = SpdFactor::new(&a, "a").unwrap();
    let sym = 0.5 * (a + a.transpose());
    assert!((f.matrix() - sym).amax() < 1e-14);
}

#[test]
fn non_finite_is_an_error() {
    let mut a = Matrix3::<f64>::identity();
    a[(1, 0)] = f64::NAN;
    assert_eq!(
        SpdFactor::new(&a, "a").unwrap_err(),
        FilterError::NonFinite { what: "a" }
    );
    assert!(mahalanobis_sq(&Vector3::new(f64::NAN, 0.0, 0.0), &Matrix3::identity()).is_err());
    assert!(mahalanobis_sq(&Vector3::new(1.0, 0.0, 0.0), &a).is_err());
    let d = mahalanobis_sq(&Vector3::new(2.0, 0.0, 0.0), &(Matrix3::identity() * 4.0)).unwrap();
    assert!((d - 1.0).abs() < 1e-15);
}
