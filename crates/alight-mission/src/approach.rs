//! MPC set points built from the car prediction: plain following, and the approach through the
//! meeting point M of §5 (Fig. 9).

use alight_control::mpc::{MpcSetpoint, HORIZON_LEN};
use alight_estimation::predictor::CarPrediction;
use alight_msgs::{Time, Vec3};

/// Follow the predicted car at height `z`: the set point at each horizon time is the predicted
/// pad position (velocity and acceleration horizontal). Returns false if there is no prediction.
pub fn follow_setpoint(
    now: Time,
    prediction: &CarPrediction,
    z: f64,
    offsets: &[Time; HORIZON_LEN],
    out: &mut MpcSetpoint,
) -> bool {
    for (k, offset) in offsets.iter().enumerate() {
        let Some(s) = prediction.sample(now + *offset) else {
            return false;
        };
        out.p_w[k] = Vec3::new(s.p_w.x, s.p_w.y, z);
        out.v_w[k] = Vec3::new(s.v_w.x, s.v_w.y, 0.0);
        out.a_w[k] = Vec3::new(s.a_w.x, s.a_w.y, 0.0);
    }
    true
}

/// The approach of Fig. 9. M is the point of the prediction (from `now` on) closest to the UAV's
/// position U; until the car reaches M the set point moves from U to M in a straight line, timed
/// to arrive with the car; from then on it is the prediction itself. Special case (§5): when M is
/// the prediction's first point (the car drives away from the UAV) the whole prediction is the
/// set point. Returns false if there is no prediction.
pub fn meeting_point_setpoint(
    now: Time,
    uav_p: &Vec3,
    prediction: &CarPrediction,
    z: f64,
    offsets: &[Time; HORIZON_LEN],
    out: &mut MpcSetpoint,
) -> bool {
    let points = prediction.points();
    let meeting = points.iter().filter(|p| p.t >= now).min_by(|a, b| {
        (a.p_w - uav_p)
            .xy()
            .norm_squared()
            .total_cmp(&(b.p_w - uav_p).xy().norm_squared())
    });
    let Some(m) = meeting else { return false };
    let to_m = (m.t - now).as_secs_f64();
    if !follow_setpoint(now, prediction, z, offsets, out) {
        return false;
    }
    if to_m <= 0.1 {
        return true;
    }
    let u = Vec3::new(uav_p.x, uav_p.y, z);
    let target = Vec3::new(m.p_w.x, m.p_w.y, z);
    let v = (target - u) / to_m;
    for (k, offset) in offsets.iter().enumerate() {
        let tau = offset.as_secs_f64();
        if tau < to_m {
            out.p_w[k] = u + v * tau;
            out.v_w[k] = v;
            out.a_w[k] = Vec3::zeros();
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use alight_control::mpc::MpcTracker;
    use alight_estimation::car_model::CarLikeState;
    use alight_estimation::car_model::CarProcessNoise;
    use alight_estimation::predictor::{CarPredictor, PredictionStart, PredictorConfig};
    use nalgebra::SMatrix;

    /// A car driving east along y = 0 at 4 m/s, at x = 0 at t = 10 s, predicted without a prior.
    fn prediction() -> CarPrediction {
        let mut p = CarPredictor::new(
            &PredictorConfig::default(),
            &CarProcessNoise::default(),
            None,
            false,
            1.5,
        );
        let t = Time::from_secs_f64(10.0);
        let q = CarLikeState::from([0.0, 0.0, 0.0, 0.0, 4.0, 0.0]);
        p.predict(
            t,
            &PredictionStart::CarLike {
                t,
                q,
                p: SMatrix::zeros(),
                evidence: alight_estimation::predictor::TrackEvidence::AMPLE,
            },
        );
        p.prediction().clone()
    }

    fn offsets() -> [Time; HORIZON_LEN] {
        MpcTracker::horizon_offsets().map(Time::from_secs_f64)
    }

    #[test]
    fn following_puts_the_set_point_on_the_prediction_at_the_height() {
        let (pred, now) = (prediction(), Time::from_secs_f64(10.0));
        let mut out = MpcSetpoint::hold(Vec3::zeros(), 0.0);
        assert!(follow_setpoint(now, &pred, 6.0, &offsets(), &mut out));
        for (k, o) in offsets().iter().enumerate() {
            let tau = o.as_secs_f64();
            assert!(
                (out.p_w[k] - Vec3::new(4.0 * tau, 0.0, 6.0)).norm() < 1e-6,
                "{k}"
            );
            assert!((out.v_w[k] - Vec3::new(4.0, 0.0, 0.0)).norm() < 1e-6);
            assert_eq!(out.v_w[k].z, 0.0);
        }
        let empty = CarPredictor::new(
            &PredictorConfig::default(),
            &CarProcessNoise::default(),
            None,
            false,
            1.5,
        );
        assert!(!follow_setpoint(
            now,
            empty.prediction(),
            6.0,
            &offsets(),
            &mut out
        ));
    }

    #[test]
    fn the_meeting_point_is_on_the_prediction_and_reached_with_the_car() {
        let (pred, now) = (prediction(), Time::from_secs_f64(10.0));
        // The UAV 20 m ahead of the car and 3 m to the side: M is the road point beside it,
        // which the car reaches in 5 s.
        let uav = Vec3::new(20.0, 3.0, 5.0);
        let mut out = MpcSetpoint::hold(Vec3::zeros(), 0.0);
        assert!(meeting_point_setpoint(
            now,
            &uav,
            &pred,
            5.0,
            &offsets(),
            &mut out
        ));
        let m = Vec3::new(20.0, 0.0, 5.0);
        for (k, o) in offsets().iter().enumerate() {
            let tau = o.as_secs_f64();
            if tau < 5.0 {
                // On the straight line from U to M, timed to arrive with the car.
                let expected = uav + (m - uav) * (tau / 5.0);
                assert!(
                    (out.p_w[k] - expected).norm() < 1e-6,
                    "{k}: {:?}",
                    out.p_w[k]
                );
                assert!((out.v_w[k] - (m - uav) / 5.0).norm() < 1e-6);
            } else {
                // From M on, the prediction itself.
                assert!(
                    (out.p_w[k] - Vec3::new(4.0 * tau, 0.0, 5.0)).norm() < 1e-6,
                    "{k}"
                );
            }
        }
        // The car already past the UAV (M is the prediction's first point): the prediction.
        let behind = Vec3::new(-15.0, 2.0, 5.0);
        let mut follow = MpcSetpoint::hold(Vec3::zeros(), 0.0);
        assert!(meeting_point_setpoint(
            now,
            &behind,
            &pred,
            5.0,
            &offsets(),
            &mut out
        ));
        assert!(follow_setpoint(now, &pred, 5.0, &offsets(), &mut follow));
        assert_eq!(out.p_w, follow.p_w);
    }
}
