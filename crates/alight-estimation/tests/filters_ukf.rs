//! Public-API tests of the unscented Kalman filter: exactness on a linear model (against the
//! LKF), definiteness over long non-linear runs, heading near ±π, errors on non-finite input.

use alight_estimation::filters::{
    angle_diff, propagate_state, unscented_predict, wrap_angle, FilterError, Lkf, SigmaPoints, Ukf,
    UkfModel, UkfParams, UtWeights,
};
use nalgebra::{Matrix2, Matrix4, SMatrix, SVector, Vector2, Vector4};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::f64::consts::PI;

type M6 = SMatrix<f64, 6, 6>;
type V6 = SVector<f64, 6>;

fn config(cases: u32) -> Config {
    Config {
        cases,
        failure_persistence: Some(Box::new(
            proptest::test_runner::FileFailurePersistence::SourceParallel("proptest-regressions"),
        )),
        rng_algorithm: RngAlgorithm::ChaCha,
        rng_seed: RngSeed::Fixed(0x5eed_a11e),
        ..Config::default()
    }
}

/// Linear constant-velocity model (x, ẋ, y, ẏ) with a position measurement, as a UKF model.
struct LinearCv;

fn cv_f(dt: f64) -> Matrix4<f64> {
    Matrix4::new(
        1.0, dt, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, dt, 0.0, 0.0, 0.0, 1.0,
    )
}

fn cv_h() -> SMatrix<f64, 2, 4> {
    SMatrix::<f64, 2, 4>::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0)
}

impl UkfModel<4, 2> for LinearCv {
    fn transition(&self, x: &Vector4<f64>, dt: f64) -> Vector4<f64> {
        cv_f(dt) * x
    }
    fn measurement(&self, x: &Vector4<f64>) -> Vector2<f64> {
        cv_h() * x
    }
}

/// Car-like test model (x, y, φ, K, v, a), Eq. (3)-like, measurement (x, y).
struct Car;

impl UkfModel<6, 2> for Car {
    fn transition(&self, s: &V6, dt: f64) -> V6 {
        let (x, y, phi, k, v, a) = (s[0], s[1], s[2], s[3], s[4], s[5]);
        let v1 = v + a * dt;
        let phi1 = phi + k * v * dt;
        V6::new(
            x + v1 * phi1.cos() * dt,
            y + v1 * phi1.sin() * dt,
            phi1,
            k,
            v1,
            a,
        )
    }
    fn measurement(&self, s: &V6) -> Vector2<f64> {
        Vector2::new(s[0], s[1])
    }
    /// The heading: the defaults wrap its residual, take its circular mean and normalise it.
    fn angle_components(&self) -> &[usize] {
        &[2]
    }
}

/// Car model that also measures the heading (x, y, φ), with explicitly overridden residuals,
/// means (tangent-space heading mean) and normalisation.
struct CarWithHeading;

impl UkfModel<6, 3> for CarWithHeading {
    fn transition(&self, s: &V6, dt: f64) -> V6 {
        UkfModel::<6, 2>::transition(&Car, s, dt)
    }
    fn measurement(&self, s: &V6) -> SVector<f64, 3> {
        SVector::<f64, 3>::new(s[0], s[1], s[2])
    }
    fn state_residual(&self, x: &V6, y: &V6) -> V6 {
        UkfModel::<6, 2>::state_residual(&Car, x, y)
    }
    fn measurement_residual(&self, z: &SVector<f64, 3>, h: &SVector<f64, 3>) -> SVector<f64, 3> {
        let mut d = z - h;
        d[2] = angle_diff(z[2], h[2]);
        d
    }
    fn state_mean(&self, points: &SigmaPoints<6, 6>, w: &UtWeights<6>) -> V6 {
        UkfModel::<6, 2>::state_mean(&Car, points, w)
    }
    fn measurement_mean(&self, points: &SigmaPoints<3, 6>, w: &UtWeights<6>) -> SVector<f64, 3> {
        let mut m = points.weighted_mean(w);
        m[2] = points.tangent_angle_mean(w, 2);
        m
    }
    fn normalize_state(&self, x: &mut V6) {
        x[2] = wrap_angle(x[2]);
    }
}

/// The same, with plain arithmetic everywhere except state normalisation (what the angle
/// handling protects against).
struct NaiveCarWithHeading;

impl UkfModel<6, 3> for NaiveCarWithHeading {
    fn transition(&self, s: &V6, dt: f64) -> V6 {
        UkfModel::<6, 2>::transition(&Car, s, dt)
    }
    fn measurement(&self, s: &V6) -> SVector<f64, 3> {
        SVector::<f64, 3>::new(s[0], s[1], s[2])
    }
    fn normalize_state(&self, x: &mut V6) {
        x[2] = wrap_angle(x[2]);
    }
}

fn car_q(dt: f64) -> M6 {
    M6::from_diagonal(&V6::new(0.05, 0.05, 0.02, 1e-4, 0.2, 0.5)) * dt
}

fn assert_spd(p: &M6, ctx: &str) {
    assert_eq!(*p, p.transpose(), "{ctx}: not exactly symmetric");
    let e = p.symmetric_eigen();
    assert!(
        e.eigenvalues.min() > 0.0,
        "{ctx}: eigenvalues {:?}",
        e.eigenvalues
    );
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

fn spd2() -> impl Strategy<Value = Matrix2<f64>> {
    (
        prop::array::uniform4(-0.5f64..0.5),
        prop::array::uniform2(0.01f64..2.0),
    )
        .prop_map(|(a, d)| {
            let a = Matrix2::from_column_slice(&a);
            a * a.transpose() + Matrix2::from_diagonal(&Vector2::from_column_slice(&d))
        })
}

proptest! {
    #![proptest_config(config(128))]

    /// The unscented transform is exact for linear maps: the UKF equals the LKF (Joseph form).
    #[test]
    fn ukf_equals_lkf_on_a_linear_model(
        x0 in prop::array::uniform4(-20.0f64..20.0),
        p0 in spd4(),
        q in spd4(),
        r in spd2(),
        steps in prop::collection::vec(
            (0.001f64..0.5, prop::array::uniform2(-30.0f64..30.0), any::<bool>()), 1..25),
    ) {
        let x0 = Vector4::from_column_slice(&x0);
        let q = q * 0.1;
        let mut kf = Lkf::<4, 2>::new(x0, p0).unwrap();
        let mut ukf = Ukf::<4, 2>::new(x0, p0, UkfParams::default()).unwrap();
        for (dt, z, correct) in steps {
            kf.predict(&cv_f(dt), &q).unwrap();
            ukf.predict(&LinearCv, &q, dt).unwrap();
            if correct {
                let z = Vector2::from_column_slice(&z);
                let ik = kf.correct(&cv_h(), &z, &r).unwrap();
                let iu = ukf.correct(&LinearCv, &z, &r).unwrap();
                prop_assert!((ik.residual - iu.residual).amax() <= 1e-9);
                prop_assert!((ik.covariance - iu.covariance).amax() <= 1e-9);
                prop_assert!((ik.mahalanobis_sq - iu.mahalanobis_sq).abs()
                    <= 1e-9 * ik.mahalanobis_sq.max(1.0));
            }
            prop_assert!((kf.state() - ukf.state()).amax() <= 1e-9,
                "state {} vs {}", kf.state(), ukf.state());
            prop_assert!((kf.covariance() - ukf.covariance()).amax() <= 1e-9,
                "cov {} vs {}", kf.covariance(), ukf.covariance());
        }
    }
}

/// Also exact with non-default parameters (negative centre weights), to a looser tolerance.
#[test]
fn linear_exactness_with_other_parameters() {
    for params in [
        UkfParams {
            alpha: 0.5,
            beta: 2.0,
            kappa: 0.0,
        },
        UkfParams {
            alpha: 1.0,
            beta: 0.0,
            kappa: -1.0,
        },
        UkfParams {
            alpha: 1e-3,
            beta: 2.0,
            kappa: 0.0,
        },
    ] {
        let x0 = Vector4::new(1.0, 2.0, -3.0, 0.5);
        let p0 = Matrix4::from_diagonal(&Vector4::new(1.0, 0.5, 2.0, 0.3));
        let q = Matrix4::identity() * 0.01;
        let r = Matrix2::identity() * 0.2;
        let mut kf = Lkf::<4, 2>::new(x0, p0).unwrap();
        let mut ukf = Ukf::<4, 2>::new(x0, p0, params).unwrap();
        for k in 0..50 {
            let z = Vector2::new(0.1 * k as f64, -0.05 * k as f64);
            kf.predict(&cv_f(0.1), &q).unwrap();
            ukf.predict(&LinearCv, &q, 0.1).unwrap();
            kf.correct(&cv_h(), &z, &r).unwrap();
            ukf.correct(&LinearCv, &z, &r).unwrap();
        }
        let ex = (kf.state() - ukf.state()).amax();
        let ep = (kf.covariance() - ukf.covariance()).amax();
        // Measured: ~1e-15 for α ≥ 0.5, ~1.6e-10 (state) for α = 1e-3 (cancellation).
        let tol = if params.alpha < 0.1 { 1e-8 } else { 1e-12 };
        assert!(ex < tol && ep < tol, "{params:?}: state {ex:e}, cov {ep:e}");
    }
}

/// A truth trajectory of the car-like model with random inputs.
fn drive(rng: &mut ChaCha8Rng, s: &mut V6, dt: f64) {
    let n: f64 = rng.sample(StandardNormal);
    let m: f64 = rng.sample(StandardNormal);
    s[3] = (s[3] + 0.05 * n * dt.sqrt()).clamp(-0.2, 0.2);
    s[5] = (s[5] + 0.5 * m * dt.sqrt()).clamp(-2.0, 2.0);
    if s[4] > 15.0 {
        s[5] = -s[5].abs();
    }
    if s[4] < 0.5 {
        s[5] = s[5].abs();
    }
    *s = propagate_state(&Car, s, dt);
}

/// Thousands of steps with random dt, noisy measurements and 5 % outliers (never gated):
/// P stays exactly symmetric and positive definite, the state finite and the heading wrapped.
#[test]
fn long_random_car_run_keeps_covariance_spd() {
    for seed in 0..4u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut truth = V6::new(0.0, 0.0, 3.0, 0.05, 8.0, 0.0);
        let p0 = M6::from_diagonal(&V6::new(4.0, 4.0, 0.5, 0.01, 4.0, 1.0));
        let mut ukf = Ukf::<6, 2>::new(truth, p0, UkfParams::default()).unwrap();
        let mut corrections = 0;
        for step in 0..5000 {
            let dt = rng.random_range(0.002..0.25);
            drive(&mut rng, &mut truth, dt);
            ukf.predict(&Car, &car_q(dt), dt).unwrap();
            if rng.random_bool(0.7) {
                let sigma = rng.random_range(0.05..2.0);
                let mut z = Vector2::new(truth[0], truth[1])
                    + Vector2::new(rng.sample(StandardNormal), rng.sample(StandardNormal)) * sigma;
                if rng.random_bool(0.05) {
                    z += Vector2::new(rng.random_range(-50.0..50.0), rng.random_range(-50.0..50.0));
                }
                let r = Matrix2::identity() * sigma * sigma;
                ukf.correct(&Car, &z, &r).unwrap();
                corrections += 1;
            }
            assert_spd(ukf.covariance(), &format!("seed {seed} step {step}"));
            assert!(ukf.state().iter().all(|v| v.is_finite()));
            assert!(ukf.state()[2] > -PI && ukf.state()[2] <= PI);
        }
        assert!(corrections > 3000);
        let stats = ukf.factor_stats();
        assert_eq!(
            stats.cholesky + stats.jitter + stats.eigen,
            5000 + 2 * corrections
        );
    }
}

/// Near ±π the predicted mean and covariance do not jump by 2π (sigma points straddle the cut).
#[test]
fn heading_near_pi_prediction_does_not_jump() {
    for phi0 in [PI - 0.01, -PI + 0.01, PI] {
        let x0 = V6::new(0.0, 0.0, phi0, 0.0, 5.0, 0.0);
        let p0 = M6::from_diagonal(&V6::new(1.0, 1.0, 0.1 * 0.1, 1e-4, 1.0, 0.1));
        let mut ukf = Ukf::<6, 2>::new(x0, p0, UkfParams::default()).unwrap();
        ukf.predict(&Car, &(M6::identity() * 1e-6), 0.01).unwrap();
        let phi = ukf.state()[2];
        assert!(
            angle_diff(phi, phi0).abs() < 1e-9,
            "phi0 {phi0}: mean heading {phi}"
        );
        let var = ukf.covariance()[(2, 2)];
        assert!((var - 0.01).abs() < 1e-4, "heading variance {var}");
        // Plain arithmetic (a default-mean model) gets this badly wrong.
        let naive = SigmaPoints::from_sqrt(&x0, &p0.cholesky().unwrap().l(), ukf.weights().gamma())
            .map(|s| propagate_state(&Car, s, 0.01));
        let plain = naive.weighted_mean(ukf.weights())[2];
        if phi0 != PI {
            assert!(angle_diff(plain, phi0).abs() > 0.3, "plain mean {plain}");
        }
    }
}

/// A heading measurement across the ±π cut corrects by the short way round.
#[test]
fn heading_residual_across_pi_is_short() {
    let x0 = V6::new(0.0, 0.0, PI - 0.01, 0.0, 5.0, 0.0);
    let p0 = M6::from_diagonal(&V6::new(1.0, 1.0, 0.2 * 0.2, 1e-4, 1.0, 0.1));
    let z = SVector::<f64, 3>::new(0.0, 0.0, -PI + 0.01);
    let r = SMatrix::<f64, 3, 3>::from_diagonal(&SVector::<f64, 3>::new(0.1, 0.1, 0.05 * 0.05));

    let mut ukf = Ukf::<6, 3>::new(x0, p0, UkfParams::default()).unwrap();
    let inn = ukf.innovation(&CarWithHeading, &z, &r).unwrap();
    assert!(
        (inn.residual[2] - 0.02).abs() < 1e-9,
        "residual {}",
        inn.residual[2]
    );
    assert!(angle_diff(inn.predicted[2], PI - 0.01).abs() < 1e-9);
    ukf.correct(&CarWithHeading, &z, &r).unwrap();
    let phi = ukf.state()[2];
    // Moves from π − 0.01 towards −π + 0.01 across the cut: |φ| close to π, not near 0.
    assert!(phi.abs() > PI - 0.01, "heading {phi}");
    assert!(ukf.covariance()[(2, 2)] < 0.05 * 0.05);

    let mut naive = Ukf::<6, 3>::new(x0, p0, UkfParams::default()).unwrap();
    let inn = naive.innovation(&NaiveCarWithHeading, &z, &r).unwrap();
    assert!(
        inn.residual[2].abs() > 5.0,
        "plain residual {}",
        inn.residual[2]
    );
    naive.correct(&NaiveCarWithHeading, &z, &r).unwrap();
    assert!(
        naive.state()[2].abs() < PI - 0.5,
        "plain arithmetic jumps: {}",
        naive.state()[2]
    );
}

#[test]
fn innovation_does_not_change_the_filter_and_matches_correct() {
    let x0 = V6::new(1.0, 2.0, 0.3, 0.01, 5.0, 0.0);
    let p0 = M6::identity();
    let mut ukf = Ukf::<6, 2>::new(x0, p0, UkfParams::default()).unwrap();
    let before = ukf.clone();
    let z = Vector2::new(3.0, 1.0);
    let r = Matrix2::identity() * 0.5;
    let a = ukf.innovation(&Car, &z, &r).unwrap();
    assert_eq!(ukf, before);
    let b = ukf.correct(&Car, &z, &r).unwrap();
    assert_eq!(a, b);
    assert_ne!(ukf.state(), before.state());
    assert!(a.mahalanobis_sq > 0.0 && a.within_gate(a.mahalanobis_sq));
}

#[test]
fn non_finite_input_is_an_error_and_leaves_the_filter_unchanged() {
    let x0 = V6::new(1.0, 2.0, 0.3, 0.01, 5.0, 0.0);
    let mut ukf = Ukf::<6, 2>::new(x0, M6::identity(), UkfParams::default()).unwrap();
    let before = ukf.clone();
    let q = car_q(0.1);
    let r = Matrix2::identity();
    assert!(matches!(
        ukf.predict(&Car, &q, f64::NAN),
        Err(FilterError::NonFinite { .. })
    ));
    let mut bad_q = q;
    bad_q[(1, 2)] = f64::INFINITY;
    assert!(ukf.predict(&Car, &bad_q, 0.1).is_err());
    assert!(ukf.correct(&Car, &Vector2::new(f64::NAN, 0.0), &r).is_err());
    let mut bad_r = r;
    bad_r[(0, 0)] = f64::NAN;
    assert!(ukf.correct(&Car, &Vector2::new(0.0, 0.0), &bad_r).is_err());
    assert!(ukf
        .innovation(&Car, &Vector2::new(0.0, f64::NEG_INFINITY), &r)
        .is_err());
    // A model that blows up.
    struct Blowup;
    impl UkfModel<6, 2> for Blowup {
        fn transition(&self, x: &V6, dt: f64) -> V6 {
            x / (dt - 0.1)
        }
        fn measurement(&self, x: &V6) -> Vector2<f64> {
            Vector2::new(x[0].ln(), x[1])
        }
    }
    assert!(ukf.predict(&Blowup, &q, 0.1).is_err());
    let mut far = ukf.clone();
    far.set_state(V6::new(-5.0, 0.0, 0.0, 0.0, 0.0, 0.0), M6::identity())
        .unwrap();
    assert!(far.correct(&Blowup, &Vector2::zeros(), &r).is_err());
    assert_eq!(ukf, before);
    assert!(ukf.set_state(V6::repeat(f64::NAN), M6::identity()).is_err());
    assert_eq!(ukf, before);
    assert!(Ukf::<6, 2>::new(V6::repeat(f64::NAN), M6::identity(), UkfParams::default()).is_err());
    assert!(matches!(
        Ukf::<6, 2>::new(
            x0,
            M6::identity(),
            UkfParams {
                alpha: -1.0,
                ..UkfParams::default()
            }
        ),
        Err(FilterError::InvalidParameter { .. })
    ));
}

/// A singular or slightly indefinite P goes through the fallback instead of failing.
#[test]
fn degenerate_covariance_uses_the_fallback() {
    let x0 = V6::new(1.0, 2.0, 0.3, 0.01, 5.0, 0.0);
    let mut p = M6::zeros();
    p[(0, 0)] = 1.0;
    p[(1, 1)] = 1.0;
    let mut ukf = Ukf::<6, 2>::new(x0, p, UkfParams::default()).unwrap();
    ukf.predict(&Car, &M6::zeros(), 0.1).unwrap();
    assert!(ukf.factor_stats().fallbacks() >= 1);
    let mut indefinite = M6::identity();
    indefinite[(5, 5)] = -1e-3;
    ukf.set_state(x0, indefinite).unwrap();
    ukf.correct(&Car, &Vector2::new(1.5, 2.5), &(Matrix2::identity() * 0.1))
        .unwrap();
    assert!(ukf.factor_stats().eigen >= 1);
    ukf.predict(&Car, &car_q(0.1), 0.1).unwrap();
    assert!(ukf.covariance().symmetric_eigen().eigenvalues.min() > 0.0);
}

/// The pure prediction helper equals the filter's predict.
#[test]
fn unscented_predict_is_the_filter_prediction() {
    let x0 = V6::new(1.0, 2.0, 3.1, 0.05, 5.0, 0.3);
    let p0 = M6::from_diagonal(&V6::new(1.0, 1.0, 0.1, 1e-3, 1.0, 0.1));
    let mut ukf = Ukf::<6, 2>::new(x0, p0, UkfParams::default()).unwrap();
    let q = car_q(0.2);
    let m = unscented_predict(&Car, ukf.weights(), &x0, &p0, &q, 0.2).unwrap();
    ukf.predict(&Car, &q, 0.2).unwrap();
    assert_eq!(&m.mean, ukf.state());
    assert_eq!(&m.covariance, ukf.covariance());
}

/// The filter converges on a circle-driving car (sanity of the whole chain).
#[test]
fn tracks_a_turning_car() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut truth = V6::new(0.0, 0.0, 0.0, 1.0 / 20.0, 8.0, 0.0);
    let x0 = V6::new(1.0, -1.0, 0.5, 0.0, 5.0, 0.0);
    let p0 = M6::from_diagonal(&V6::new(4.0, 4.0, 1.0, 0.01, 9.0, 1.0));
    let mut ukf = Ukf::<6, 2>::new(x0, p0, UkfParams::default()).unwrap();
    let dt = 0.05;
    let q = M6::from_diagonal(&V6::new(1e-4, 1e-4, 1e-4, 1e-5, 1e-3, 1e-2)) * dt;
    let normal = rand_distr::Normal::new(0.0, 0.1).unwrap();
    for _ in 0..600 {
        truth = propagate_state(&Car, &truth, dt);
        ukf.predict(&Car, &q, dt).unwrap();
        let z = Vector2::new(
            truth[0] + normal.sample(&mut rng),
            truth[1] + normal.sample(&mut rng),
        );
        ukf.correct(&Car, &z, &(Matrix2::identity() * 0.01))
            .unwrap();
    }
    let e = ukf.state();
    assert!((e[0] - truth[0]).hypot(e[1] - truth[1]) < 0.3);
    assert!(angle_diff(e[2], truth[2]).abs() < 0.05);
    assert!((e[3] - truth[3]).abs() < 0.01);
    assert!((e[4] - truth[4]).abs() < 0.3);
}
