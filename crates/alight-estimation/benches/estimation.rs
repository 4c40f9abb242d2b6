//! Criterion benchmarks of alight-estimation.
//!
//! Filters (`src/filters/`), on test models defined here (not the production car model):
//! - `ukf/predict`, `ukf/correct`: 6-state car-like model (x, y, φ, K, v, a), Eq. (3)-like, with
//!   a 2-D position measurement; one predict (dt = 0.01 s) or one correct per iteration, each
//!   from a fresh clone of a filter that has run 100 steps.
//! - `lkf/predict_correct`: 6-state constant-acceleration model (x, ẋ, ẍ, y, ẏ, ÿ), Eq. (1–2),
//!   one predict + one correct.
//! - `factor/{cholesky,eigen_fallback}_6x6`: the factorisation policy's fast and slow paths.
#![allow(missing_docs, clippy::unwrap_used)]

use alight_estimation::filters::{Lkf, SpdFactor, Ukf, UkfModel, UkfParams};
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use nalgebra::{Matrix2, SMatrix, SVector, Vector2};
use std::hint::black_box;

type M6 = SMatrix<f64, 6, 6>;
type V6 = SVector<f64, 6>;

/// Car-like test model (x, y, φ, K, v, a); measurement (x, y).
struct BenchCar;

impl UkfModel<6, 2> for BenchCar {
    fn transition(&self, s: &V6, dt: f64) -> V6 {
        let v1 = s[4] + s[5] * dt;
        let phi1 = s[2] + s[3] * s[4] * dt;
        let (sin, cos) = phi1.sin_cos();
        V6::new(
            s[0] + v1 * cos * dt,
            s[1] + v1 * sin * dt,
            phi1,
            s[3],
            v1,
            s[5],
        )
    }
    fn measurement(&self, s: &V6) -> Vector2<f64> {
        Vector2::new(s[0], s[1])
    }
    fn angle_components(&self) -> &[usize] {
        &[2]
    }
}

fn car_q(dt: f64) -> M6 {
    M6::from_diagonal(&V6::new(0.05, 0.05, 0.02, 1e-4, 0.2, 0.5)) * dt
}

/// A UKF that has tracked a turning car for 100 steps, and the next measurement.
fn warmed_ukf() -> (Ukf<6, 2>, Vector2<f64>, Matrix2<f64>) {
    let mut truth = V6::new(0.0, 0.0, 3.0, 0.05, 8.0, 0.0);
    let p0 = M6::from_diagonal(&V6::new(4.0, 4.0, 0.5, 0.01, 4.0, 1.0));
    let mut ukf = Ukf::<6, 2>::new(truth, p0, UkfParams::default()).unwrap();
    let r = Matrix2::identity() * 0.04;
    for _ in 0..100 {
        truth = BenchCar.transition(&truth, 0.01);
        ukf.predict(&BenchCar, &car_q(0.01), 0.01).unwrap();
        ukf.correct(&BenchCar, &Vector2::new(truth[0], truth[1]), &r)
            .unwrap();
    }
    truth = BenchCar.transition(&truth, 0.01);
    (ukf, Vector2::new(truth[0] + 0.1, truth[1] - 0.05), r)
}

fn bench_ukf(c: &mut Criterion) {
    let (ukf, z, r) = warmed_ukf();
    let q = car_q(0.01);
    c.bench_function("ukf/predict", |b| {
        b.iter_batched_ref(
            || ukf.clone(),
            |f| {
                f.predict(&BenchCar, black_box(&q), black_box(0.01))
                    .unwrap()
            },
            BatchSize::SmallInput,
        )
    });
    c.bench_function("ukf/correct", |b| {
        b.iter_batched_ref(
            || ukf.clone(),
            |f| f.correct(&BenchCar, black_box(&z), black_box(&r)).unwrap(),
            BatchSize::SmallInput,
        )
    });
}

/// Eq. (2) per axis, both axes: x = (x, ẋ, ẍ, y, ẏ, ÿ).
fn const_accel_f(dt: f64) -> M6 {
    let mut f = M6::identity();
    for o in [0, 3] {
        f[(o, o + 1)] = dt;
        f[(o, o + 2)] = 0.5 * dt * dt;
        f[(o + 1, o + 2)] = dt;
    }
    f
}

fn bench_lkf(c: &mut Criterion) {
    let f = const_accel_f(0.01);
    let q = M6::from_diagonal(&V6::new(1e-6, 1e-4, 1e-2, 1e-6, 1e-4, 1e-2));
    let mut h = SMatrix::<f64, 2, 6>::zeros();
    h[(0, 0)] = 1.0;
    h[(1, 3)] = 1.0;
    let r = Matrix2::identity() * 0.04;
    let mut lkf = Lkf::<6, 2>::new(V6::zeros(), M6::identity()).unwrap();
    for k in 0..100 {
        lkf.predict(&f, &q).unwrap();
        lkf.correct(&h, &Vector2::new(0.08 * k as f64, 0.0), &r)
            .unwrap();
    }
    let z = Vector2::new(8.1, 0.02);
    c.bench_function("lkf/predict_correct", |b| {
        b.iter_batched_ref(
            || lkf.clone(),
            |kf| {
                kf.predict(black_box(&f), black_box(&q)).unwrap();
                kf.correct(black_box(&h), black_box(&z), black_box(&r))
                    .unwrap()
            },
            BatchSize::SmallInput,
        )
    });
}

fn bench_factor(c: &mut Criterion) {
    let a = SMatrix::<f64, 6, 6>::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 - 2.0);
    let spd = a * a.transpose() + M6::identity();
    let mut indefinite = spd;
    indefinite[(5, 5)] = -1.0;
    c.bench_function("factor/cholesky_6x6", |b| {
        b.iter(|| SpdFactor::new(black_box(&spd), "spd").unwrap().path())
    });
    c.bench_function("factor/eigen_fallback_6x6", |b| {
        b.iter(|| {
            SpdFactor::new(black_box(&indefinite), "indefinite")
                .unwrap()
                .path()
        })
    });
}

// Filter benches (src/filters/). Car-model / estimator / predictor benches: add their
// functions to this group (or add a group and list it in `criterion_main!`).
/// The production car estimator: one detection handled by the UKF with the car-like model
/// (predict to the exposure time, gate, correct), and one full 8.2 s prediction with the track
/// prior (five-region curvature machine + snapping) and without it.
fn bench_car(c: &mut Criterion) {
    use alight_estimation::car_estimator::{CarEstimatorConfig, CarTracker};
    use alight_estimation::predictor::CarPredictor;
    use alight_msgs::road::Track;
    use alight_msgs::{PadDetection, Time, Vec3};

    let track = Track::mbzirc2017();
    let config = CarEstimatorConfig::default();
    let detection = |k: i64| {
        let t = Time(k * 33_333_333);
        let p = track.point(20.0 + 15.0 / 3.6 * t.as_secs_f64());
        PadDetection {
            t_capture: t,
            p_w: Vec3::new(p.x, p.y, 1.5),
            pixel: [0.0; 2],
            ring_diameter_px: 40.0,
            sigma_m: 0.04,
            height_above_pad_m: None,
        }
    };
    let mut warmed = CarTracker::new(&config, Some(track.clone()), true);
    for k in 0..100 {
        warmed.handle(&detection(k), 8.0);
    }
    c.bench_function("car_ukf/handle_detection", |b| {
        b.iter_batched(
            || warmed.clone(),
            |mut t| {
                t.handle(black_box(&detection(100)), 8.0);
                t
            },
            BatchSize::SmallInput,
        )
    });
    let start = warmed.estimator().prediction_start().expect("tracking");
    let now = Time(100 * 33_333_333);
    for (name, prior) in [
        ("car_prediction/with_prior", true),
        ("car_prediction/no_prior", false),
    ] {
        let mut cfg = config.predictor.clone();
        cfg.prior.curvature = prior;
        cfg.prior.snap = prior;
        let mut predictor = CarPredictor::new(
            &cfg,
            &config.process_noise,
            prior.then(|| track.clone()),
            true,
            1.5,
        );
        c.bench_function(name, |b| {
            b.iter(|| {
                predictor.predict(black_box(now), black_box(&start));
                black_box(predictor.prediction().points().len())
            })
        });
    }
}

/// §7's UAV state estimator: one control period with a flight-controller message and an RTK
/// fixed solution (the busiest period: both sources, the rangefinder, the compass offset).
fn bench_uav_state(c: &mut Criterion) {
    use alight_estimation::uav_state::{
        UavEstimator, UavEstimatorConfig, VerticalSources, VisionHeight,
    };
    use alight_msgs::{FcOdometry, GnssFix, GpsFixType, Quat, Time, Vec3};
    let config = UavEstimatorConfig::default();
    let mut est = UavEstimator::new(&config, Vec3::new(0.0, 0.0, 0.3));
    let odometry = |k: i64| FcOdometry {
        t: Time::from_millis(10 * k - 20),
        p_fc: Vec3::new(0.05 * k as f64, 0.0, 5.0),
        v_fc: Vec3::new(5.0, 0.0, 0.0),
        q_fcb: Quat::identity(),
        omega_b: Vec3::zeros(),
        reset_counter: 0,
    };
    let fix = |k: i64| GnssFix {
        t: Time::from_millis(10 * k - 50),
        p_w: Vec3::new(0.05 * k as f64 - 0.15, 0.0, 5.55),
        fix: GpsFixType::RtkFixed,
        sigma_m: [0.015, 0.025],
    };
    for k in 2..500 {
        let fixes = [fix(k)];
        let rtk: &[GnssFix] = if k % 10 == 0 { &fixes } else { &[] };
        est.update(
            Time::from_millis(10 * k),
            &[odometry(k)],
            rtk,
            Some(5.2),
            &[],
            VerticalSources::default(),
        );
    }
    let mut k = 500;
    let every_source = VerticalSources {
        vision: true,
        ..VerticalSources::default()
    };
    c.bench_function("uav_state_update_odometry_rtk_range", |b| {
        b.iter(|| {
            k += 1;
            let vision = [VisionHeight {
                t_capture: Time::from_millis(10 * k - 40),
                height_above_pad_m: 3.7,
                pad_height_m: 1.5,
            }];
            let e = est.update(
                Time::from_millis(10 * k),
                &[odometry(k)],
                &[fix(k)],
                Some(5.2),
                &vision,
                every_source,
            );
            black_box(e)
        })
    });
}

criterion_group!(
    benches,
    bench_ukf,
    bench_lkf,
    bench_factor,
    bench_car,
    bench_uav_state
);
criterion_main!(benches);
