//! MPC set points built from the car prediction: plain following, and the approach through the
//! meeting point M of §5 (Fig. 9).

use alight_control::mpc::{MpcSetpoint, HORIZON_LEN};
use alight_estimation::predictor::{CarPrediction, PredictedPoint};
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

/// Beyond `horizon_s` from now, replace the set point by its course at `horizon_s` held
/// straight (constant velocity, no acceleration). In the landing the MPC's 8 s horizon would
/// otherwise see the road's next turn and start cutting it while the UAV is still descending onto
/// the pad: at 25 km/h, a landing begun as the car left a loop drifted 0.8 m off the pad ahead of
/// the next one.
pub fn hold_course_after(horizon_s: f64, offsets: &[Time; HORIZON_LEN], out: &mut MpcSetpoint) {
    let Some(last) = offsets.iter().rposition(|o| o.as_secs_f64() <= horizon_s) else {
        return;
    };
    let (p, v, t0) = (out.p_w[last], out.v_w[last], offsets[last].as_secs_f64());
    for (k, offset) in offsets.iter().enumerate().skip(last + 1) {
        let dt = offset.as_secs_f64() - t0;
        out.p_w[k] = p + v * dt;
        out.v_w[k] = v;
        out.a_w[k] = Vec3::zeros();
    }
}

/// M of Fig. 9: the point of the prediction (from `now` on) closest to the UAV horizontally.
fn meeting_point<'a>(
    now: Time,
    uav_p: &Vec3,
    prediction: &'a CarPrediction,
) -> Option<&'a PredictedPoint> {
    prediction
        .points()
        .iter()
        .filter(|p| p.t >= now)
        .min_by(|a, b| {
            (a.p_w - uav_p)
                .xy()
                .norm_squared()
                .total_cmp(&(b.p_w - uav_p).xy().norm_squared())
        })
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
    let Some(m) = meeting_point(now, uav_p, prediction) else {
        return false;
    };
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

/// The approach of Fig. 9 with the car's velocity matched at the meeting: the UAV does not wait
/// at M for the car and then fall behind while it accelerates (the car gains v²/(2a): 12 m at
/// 20 km/h and 1.3 m/s²); it sets off along the car's direction early enough to be
/// level with the car as it reaches the car's speed.
///
/// Along the car's direction d at M (speed v), the car is g = v (t_M − now) behind the UAV, whose
/// speed along d is u₀ (clamped to [0, v]). Accelerating at a from u₀ to v the car gains
/// (v − u₀)²/(2a), so:
/// - a_req = (v − u₀)²/(2g) ≥ a (late): accelerate now at a_req, at most `max_accel_mps2`;
/// - u₀ ≈ 0 (waiting): the set point runs from U to M in a straight line, arriving when the car is
///   v²/(2a) behind M, then accelerates from M along d;
/// - moving along d: keep u₀ for c = (g − (v − u₀)²/(2a)) / (v − u₀), then accelerate (more than
///   2 s of it: [`meeting_point_setpoint`], which slows the UAV down to wait).
///
/// From the meeting on the set point is the prediction; it is the prediction throughout when the
/// car is less than 2 m behind or the UAV already within 10 % of its speed. A car slower than
/// 0.5 m/s, or M the prediction's first point, gives [`meeting_point_setpoint`]'s set point.
#[allow(clippy::too_many_arguments)]
pub fn matched_meeting_setpoint(
    now: Time,
    uav_p: &Vec3,
    uav_v: &Vec3,
    prediction: &CarPrediction,
    z: f64,
    (accel_mps2, max_accel_mps2): (f64, f64),
    offsets: &[Time; HORIZON_LEN],
    out: &mut MpcSetpoint,
) -> bool {
    let points = prediction.points();
    let Some(m) = meeting_point(now, uav_p, prediction) else {
        return false;
    };
    let first = points.iter().find(|p| p.t >= now).map(|p| p.t);
    let v = m.v_w.xy().norm();
    if first == Some(m.t) || v < 0.5 || accel_mps2 <= 0.0 {
        return meeting_point_setpoint(now, uav_p, prediction, z, offsets, out);
    }
    if !follow_setpoint(now, prediction, z, offsets, out) {
        return false;
    }
    let d = Vec3::new(m.v_w.x / v, m.v_w.y / v, 0.0);
    let u0 = uav_v.dot(&d).clamp(0.0, v);
    let gap = v * (m.t - now).as_secs_f64();
    let u = Vec3::new(uav_p.x, uav_p.y, z);
    let m_p = Vec3::new(m.p_w.x, m.p_w.y, z);
    let closing = v - u0;
    if gap < 2.0 || closing < 0.1 * v {
        // Level with the car, or nearly: follow it.
        return true;
    }
    let a_req = closing * closing / (2.0 * gap.max(1e-6));
    // (where the acceleration starts, its time from now, the velocity until then, the speed and
    // acceleration from then on)
    let wait_s = (gap - v * v / (2.0 * accel_mps2)) / v;
    let (origin, start_in, before_v, speed0, a) = if a_req >= accel_mps2 || wait_s < 0.05 {
        (u, 0.0, Vec3::zeros(), u0, a_req.clamp(1e-3, max_accel_mps2))
    } else if u0 < 0.3 {
        (m_p, wait_s, (m_p - u) / wait_s, 0.0, accel_mps2)
    } else {
        let coast = (gap - closing * closing / (2.0 * accel_mps2)) / closing;
        if coast > 2.0 {
            return meeting_point_setpoint(now, uav_p, prediction, z, offsets, out);
        }
        (u + d * (u0 * coast), coast, d * u0, u0, accel_mps2)
    };
    let run_s = (v - speed0) / a;
    for (k, offset) in offsets.iter().enumerate() {
        let tau = offset.as_secs_f64();
        if tau < start_in {
            out.p_w[k] = origin - before_v * (start_in - tau);
            out.v_w[k] = before_v;
            out.a_w[k] = Vec3::zeros();
        } else if tau < start_in + run_s {
            let s = tau - start_in;
            out.p_w[k] = origin + d * (speed0 * s + 0.5 * a * s * s);
            out.v_w[k] = d * (speed0 + a * s);
            out.a_w[k] = d * a;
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

    #[test]
    fn the_matched_meeting_waits_then_meets_the_car_at_its_speed() {
        let (pred, now) = (prediction(), Time::from_secs_f64(10.0));
        // Waiting on the road 20 m ahead of the car (4 m/s): hold at M until the car is
        // v²/(2a) behind, then accelerate along the road and be level with it at its speed.
        let (a, a_max) = (1.32, 1.65);
        let matched = |uav: Vec3, uav_v: Vec3| {
            let mut out = MpcSetpoint::hold(Vec3::zeros(), 0.0);
            let ok = matched_meeting_setpoint(
                now,
                &uav,
                &uav_v,
                &pred,
                5.0,
                (a, a_max),
                &offsets(),
                &mut out,
            );
            assert!(ok);
            out
        };
        let out = matched(Vec3::new(20.0, 0.0, 5.0), Vec3::zeros());
        let v = 4.0;
        let wait = (20.0 - v * v / (2.0 * a)) / v;
        let meet = wait + v / a;
        let mut phases = [0; 3];
        for (k, o) in offsets().iter().enumerate() {
            let tau = o.as_secs_f64();
            let car_x = v * tau;
            let (x, vx) = if tau < wait {
                phases[0] += 1;
                (20.0, 0.0)
            } else if tau < meet {
                phases[1] += 1;
                let s = tau - wait;
                (20.0 + 0.5 * a * s * s, a * s)
            } else {
                phases[2] += 1;
                (car_x, v)
            };
            assert!(
                (out.p_w[k] - Vec3::new(x, 0.0, 5.0)).norm() < 1e-6,
                "{k}: {:?}",
                out.p_w[k]
            );
            assert!((out.v_w[k].x - vx).abs() < 1e-6, "{k}");
            // Never behind the car before the meeting.
            assert!(out.p_w[k].x >= car_x - 1e-6, "{k}");
        }
        assert!(phases.iter().all(|&n| n > 0), "{phases:?}");
        // Continuous at the meeting: where the acceleration ends the car is.
        let s = meet - wait;
        assert!((20.0 + 0.5 * a * s * s - v * meet).abs() < 1e-9);

        // Late (the car 6 m behind, closer than v²/(2a) = 6.06 m): accelerate now, harder.
        let out = matched(Vec3::new(6.0, 0.0, 5.0), Vec3::zeros());
        let a_req = v * v / (2.0 * 6.0);
        assert!(a_req > a && a_req < a_max);
        assert!((out.a_w[1].x - a_req).abs() < 1e-6, "{:?}", out.a_w[1]);

        // Level with the car at its speed: the prediction itself.
        let out = matched(Vec3::new(1.0, 0.0, 5.0), Vec3::new(4.0, 0.0, 0.0));
        let mut follow = MpcSetpoint::hold(Vec3::zeros(), 0.0);
        assert!(follow_setpoint(now, &pred, 5.0, &offsets(), &mut follow));
        assert_eq!(out.p_w, follow.p_w);
    }

    #[test]
    fn beyond_the_landing_horizon_the_set_point_holds_its_course() {
        // A set point curving at 2 m/s²: past 3.5 s it continues straight at the velocity it has
        // there; before, untouched.
        let offs = offsets();
        let mut out = MpcSetpoint::hold(Vec3::zeros(), 0.0);
        for (k, o) in offs.iter().enumerate() {
            let t = o.as_secs_f64();
            out.p_w[k] = Vec3::new(4.0 * t, t * t, 5.0);
            out.v_w[k] = Vec3::new(4.0, 2.0 * t, 0.0);
            out.a_w[k] = Vec3::new(0.0, 2.0, 0.0);
        }
        let before = out;
        hold_course_after(3.5, &offs, &mut out);
        let last = offs.iter().rposition(|o| o.as_secs_f64() <= 3.5).unwrap();
        let t0 = offs[last].as_secs_f64();
        for (k, o) in offs.iter().enumerate() {
            let t = o.as_secs_f64();
            if k <= last {
                assert_eq!(out.p_w[k], before.p_w[k], "{k}");
                assert_eq!(out.a_w[k], before.a_w[k], "{k}");
            } else {
                let expected = before.p_w[last] + before.v_w[last] * (t - t0);
                assert!((out.p_w[k] - expected).norm() < 1e-12, "{k}");
                assert_eq!(out.v_w[k], before.v_w[last]);
                assert_eq!(out.a_w[k], Vec3::zeros());
            }
        }
        assert!(last + 1 < offs.len());
    }
}
