//! Public-API tests of the linear Kalman filter: Joseph form, gating helpers, errors.

use alight_estimation::filters::{joseph_update, FilterError, Lkf};
use nalgebra::{Matrix2, Matrix4, SMatrix, Vector2, Vector4};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed};

fn config(cases: u32) -> Config {
    Config {
        cases,
        failure_persistence: Some(Box::new(
            proptest::test_runner::FileFailurePersistence::SourceParallel("proptest-regressions"),
        )),
        rng_algorithm: RngAlgorithm::ChaCha,
        rng_seed: RngSeed::Fixed(0x1cf_0001),
        ..Config::default()
    }
}

fn spd4() -> impl Strategy<Value = Matrix4<f64>> {
    (
        prop::array::uniform16(-1.0f64..1.0),
        prop::array::uniform4(0.05f64..3.0),
    )
        .prop_map(|(a, d)| {
            let a = Matrix4::from_column_slice(&a);
            a * a.transpose() + Matrix4::from_diagonal(&Vector4::from_column_slice(&d))
        })
}

fn h() -> SMatrix<f64, 2, 4> {
    SMatrix::<f64, 2, 4>::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0)
}

proptest! {
    #![proptest_config(config(256))]

    /// With the optimal gain the Joseph form equals the simple form (I − KH)P.
    #[test]
    fn joseph_equals_simple_form_for_the_optimal_gain(
        p in spd4(),
        hm in prop::array::uniform8(-2.0f64..2.0),
        rd in prop::array::uniform2(0.01f64..2.0),
        z in prop::array::uniform2(-5.0f64..5.0),
    ) {
        let h = SMatrix::<f64, 2, 4>::from_column_slice(&hm);
        let r = Matrix2::from_diagonal(&Vector2::from_column_slice(&rd));
        let mut kf = Lkf::<4, 2>::new(Vector4::zeros(), p).unwrap();
        kf.correct(&h, &Vector2::from_column_slice(&z), &r).unwrap();
        let s = h * p * h.transpose() + r;
        let k = p * h.transpose() * s.try_inverse().unwrap();
        let simple = (Matrix4::identity() - k * h) * p;
        let scale = p.amax();
        prop_assert!((kf.covariance() - simple).amax() <= 1e-10 * scale,
            "{} vs {}", kf.covariance(), simple);
        prop_assert_eq!(*kf.covariance(), kf.covariance().transpose());
    }
}

/// An ill-conditioned prior and a deliberately wrong gain: the simple form loses definiteness,
/// the Joseph form stays positive semi-definite.
#[test]
fn joseph_stays_psd_with_a_suboptimal_gain() {
    // Strongly correlated, eigenvalues spanning ~1e10.
    let u = Matrix4::new(
        0.5, 0.5, 0.5, 0.5, 0.5, 0.5, -0.5, -0.5, 0.5, -0.5, 0.5, -0.5, 0.5, -0.5, -0.5, 0.5,
    );
    let p = u * Matrix4::from_diagonal(&Vector4::new(1e4, 1.0, 1e-3, 1e-6)) * u.transpose();
    let r = Matrix2::identity() * 1e-4;
    let s = h() * p * h().transpose() + r;
    let k_opt = p * h().transpose() * s.try_inverse().unwrap();
    let k = k_opt * 1.5;
    let simple = (Matrix4::identity() - k * h()) * p;
    let simple_min = (0.5 * (simple + simple.transpose()))
        .symmetric_eigen()
        .eigenvalues
        .min();
    assert!(simple_min < 0.0, "simple form min eigenvalue {simple_min}");
    let joseph = joseph_update(&p, &k, &h(), &r);
    assert_eq!(joseph, joseph.transpose());
    let jmin = joseph.symmetric_eigen().eigenvalues.min();
    assert!(
        jmin >= -1e-12 * joseph.amax(),
        "Joseph min eigenvalue {jmin}"
    );

    let mut kf = Lkf::<4, 2>::new(Vector4::zeros(), p).unwrap();
    kf.correct_with_gain(&h(), &Vector2::new(1.0, -1.0), &r, &k)
        .unwrap();
    assert_eq!(kf.covariance(), &joseph);
}

#[test]
fn innovation_leaves_the_filter_unchanged_and_matches_correct() {
    let mut kf = Lkf::<4, 2>::new(Vector4::new(1.0, 2.0, 3.0, 4.0), Matrix4::identity()).unwrap();
    let before = kf.clone();
    let z = Vector2::new(2.0, 2.0);
    let r = Matrix2::identity();
    let inn = kf.innovation(&h(), &z, &r).unwrap();
    assert_eq!(kf, before);
    assert_eq!(inn.predicted, Vector2::new(1.0, 3.0));
    assert_eq!(inn.residual, Vector2::new(1.0, -1.0));
    assert_eq!(inn.covariance, Matrix2::identity() * 2.0);
    assert!((inn.mahalanobis_sq - 1.0).abs() < 1e-14);
    assert_eq!(kf.correct(&h(), &z, &r).unwrap(), inn);
    assert!((kf.state()[0] - 1.5).abs() < 1e-14);
    assert_eq!(kf.factor_stats().cholesky, 1);
}

#[test]
fn constant_velocity_tracking_converges_with_control() {
    let dt = 0.1;
    let f = Matrix4::new(
        1.0, dt, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, dt, 0.0, 0.0, 0.0, 1.0,
    );
    let b = SMatrix::<f64, 4, 2>::new(0.5 * dt * dt, 0.0, dt, 0.0, 0.0, 0.5 * dt * dt, 0.0, dt);
    let q = Matrix4::identity() * 1e-4;
    let r = Matrix2::identity() * 0.01;
    let mut kf = Lkf::<4, 2>::new(Vector4::zeros(), Matrix4::identity() * 10.0).unwrap();
    let mut truth = Vector4::new(0.0, 1.0, 0.0, -2.0);
    let u = Vector2::new(0.2, 0.1);
    for _ in 0..200 {
        truth = f * truth + b * u;
        kf.predict_with_control(&f, &b, &u, &q).unwrap();
        kf.correct(&h(), &(h() * truth), &r).unwrap();
    }
    assert!(
        (kf.state() - truth).amax() < 1e-3,
        "{} vs {}",
        kf.state(),
        truth
    );
}

#[test]
fn non_finite_input_is_an_error_and_leaves_the_filter_unchanged() {
    let mut kf = Lkf::<4, 2>::new(Vector4::zeros(), Matrix4::identity()).unwrap();
    let before = kf.clone();
    let mut f = Matrix4::identity();
    f[(0, 1)] = f64::NAN;
    assert!(matches!(
        kf.predict(&f, &Matrix4::identity()),
        Err(FilterError::NonFinite { .. })
    ));
    assert!(kf
        .predict(&(Matrix4::identity() * 1e200), &Matrix4::identity())
        .is_err());
    let r = Matrix2::identity();
    assert!(kf
        .correct(&h(), &Vector2::new(f64::INFINITY, 0.0), &r)
        .is_err());
    assert!(kf
        .innovation(&h(), &Vector2::zeros(), &(r * f64::NAN))
        .is_err());
    let bad_k = SMatrix::<f64, 4, 2>::repeat(f64::NAN);
    assert!(kf
        .correct_with_gain(&h(), &Vector2::zeros(), &r, &bad_k)
        .is_err());
    assert!(kf
        .set_state(Vector4::repeat(f64::NAN), Matrix4::identity())
        .is_err());
    assert_eq!(kf, before);
    assert!(Lkf::<4, 2>::new(Vector4::zeros(), Matrix4::repeat(f64::NAN)).is_err());
}

/// A singular S (zero prior on the measured states, zero noise) takes the fallback, no panic.
#[test]
fn singular_innovation_covariance_uses_the_fallback() {
    let p = Matrix4::from_diagonal(&Vector4::new(0.0, 1.0, 0.0, 1.0));
    let mut kf = Lkf::<4, 2>::new(Vector4::zeros(), p).unwrap();
    let inn = kf
        .correct(&h(), &Vector2::new(0.1, 0.0), &Matrix2::zeros())
        .unwrap();
    assert!(inn.factor_path.is_fallback());
    assert!(kf.state().iter().all(|v| v.is_finite()));
    assert!(kf.covariance().symmetric_eigen().eigenvalues.min() >= -1e-12);
    assert_eq!(kf.factor_stats().fallbacks(), 1);
}
