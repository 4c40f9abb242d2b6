//! The car estimator and predictor on a synthetic car driving the MBZIRC 2017 figure 8, with
//! seeded detection noise, latency-free time stamps, 1 % false positives and a gap in the data.

use alight_estimation::car_estimator::{CarEstimatorConfig, CarTracker, EstimatorKind};
use alight_msgs::road::Track;
use alight_msgs::{PadDetection, Time, Vec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const SPEED: f64 = 15.0 / 3.6;
const FRAME: i64 = 33_333_333; // 30 Hz, ns

struct Car {
    track: Track,
    s0: f64,
}

impl Car {
    fn at(&self, t: Time) -> (Vec3, f64, f64) {
        let p = self.track.point(self.s0 + SPEED * t.as_secs_f64());
        (Vec3::new(p.x, p.y, 1.5), p.heading, p.curvature)
    }
}

fn detection(t: Time, p: Vec3) -> PadDetection {
    PadDetection {
        t_capture: t,
        p_w: p,
        pixel: [376.0, 240.0],
        ring_diameter_px: 35.0,
        sigma_m: 0.04,
        height_above_pad_m: None,
    }
}

struct Outcome {
    position_rms: f64,
    max_false_positive_shift: f64,
    prediction_rms_2s_turns: f64,
    initialisations: u64,
}

/// Run a tracker for `seconds` on the car; detections at 30 Hz with σ = 4 cm, a false positive in
/// 1 % of the frames within 15 m of the car, and no data in [gap.0, gap.1) s.
fn run(kind: EstimatorKind, prior: bool, seconds: f64, gap: (f64, f64), seed: u64) -> Outcome {
    let car = Car {
        track: Track::mbzirc2017(),
        s0: 40.0,
    };
    let mut config = CarEstimatorConfig {
        kind,
        ..CarEstimatorConfig::default()
    };
    config.predictor.prior.curvature = prior;
    config.predictor.prior.snap = prior;
    let mut tracker = CarTracker::new(&config, prior.then(|| car.track.clone()), true);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, 0.04).expect("valid");
    let (mut sum_sq, mut n) = (0.0, 0);
    let (mut pred_sq, mut pred_n) = (0.0, 0);
    let mut max_shift: f64 = 0.0;
    let frames = (seconds * 30.0) as i64;
    for k in 0..frames {
        let t = Time(k * FRAME);
        let ts = t.as_secs_f64();
        if ts < gap.0 || ts >= gap.1 {
            let (p, ..) = car.at(t);
            let z = p + Vec3::new(noise.sample(&mut rng), noise.sample(&mut rng), 0.0);
            tracker.handle(&detection(t, z), 8.0);
            if rng.random::<f64>() < 0.01 {
                let before = tracker.estimate(t);
                let fp = p + Vec3::new(
                    rng.random_range(-15.0..15.0),
                    rng.random_range(-15.0..15.0),
                    0.0,
                );
                tracker.handle(&detection(t, fp), 8.0);
                if let (Some(a), Some(b)) = (before, tracker.estimate(t)) {
                    max_shift = max_shift.max((a.p_w - b.p_w).xy().norm());
                }
            }
        }
        if tracker.update(t) {
            let at = t + Time::from_secs_f64(2.0);
            let (future, _, curvature) = car.at(at);
            if let Some(p) = tracker.prediction().sample(at) {
                if curvature.abs() > 0.02 && ts > 3.0 {
                    pred_sq += (p.p_w - future).xy().norm_squared();
                    pred_n += 1;
                }
            }
        }
        if let Some(e) = tracker.estimate(t) {
            if ts > 2.0 {
                let (p, ..) = car.at(t);
                sum_sq += (e.p_w - p).xy().norm_squared();
                n += 1;
            }
        }
    }
    Outcome {
        position_rms: (sum_sq / n.max(1) as f64).sqrt(),
        max_false_positive_shift: max_shift,
        prediction_rms_2s_turns: (pred_sq / pred_n.max(1) as f64).sqrt(),
        initialisations: tracker.estimator().stats().initialisations,
    }
}

#[test]
fn false_positives_never_move_the_estimate_far() {
    for seed in 0..4 {
        let o = run(EstimatorKind::Ukf, true, 120.0, (1e9, 1e9), seed);
        assert!(
            o.max_false_positive_shift < 0.2,
            "seed {seed}: {} m",
            o.max_false_positive_shift
        );
        assert!(o.position_rms < 0.08, "seed {seed}: {} m", o.position_rms);
        assert_eq!(o.initialisations, 1);
    }
}

#[test]
fn ukf_beats_lkf_in_turns_and_the_prior_helps_more() {
    let lkf = run(EstimatorKind::Lkf, false, 110.0, (1e9, 1e9), 7);
    let ukf = run(EstimatorKind::Ukf, false, 110.0, (1e9, 1e9), 7);
    let prior = run(EstimatorKind::Ukf, true, 110.0, (1e9, 1e9), 7);
    println!(
        "2 s prediction RMS in turns: lkf {:.3}, ukf {:.3}, ukf+prior {:.3}",
        lkf.prediction_rms_2s_turns, ukf.prediction_rms_2s_turns, prior.prediction_rms_2s_turns
    );
    assert!(ukf.prediction_rms_2s_turns < lkf.prediction_rms_2s_turns);
    assert!(prior.prediction_rms_2s_turns < ukf.prediction_rms_2s_turns);
    assert!(prior.prediction_rms_2s_turns < 0.5);
}

#[test]
fn a_long_gap_drops_the_track_and_it_is_confirmed_again() {
    let o = run(EstimatorKind::Ukf, true, 30.0, (10.0, 14.0), 3);
    assert_eq!(
        o.initialisations, 2,
        "re-initialised once after the 4 s gap"
    );
    let short = run(EstimatorKind::Ukf, true, 30.0, (10.0, 11.0), 3);
    assert_eq!(
        short.initialisations, 1,
        "a 1 s gap is bridged by the model"
    );
}
