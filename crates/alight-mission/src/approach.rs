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
