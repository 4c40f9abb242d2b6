//! The oracle: a lower bound on the landing time.
//!
//! From the same start (at rest), with perfect knowledge of the car's future and the same
//! per-axis speed and acceleration bounds as the MPC, the earliest time T at which the UAV could be
//! at the pad: per axis, the farthest a double integrator starting at rest can get in T is
//! d(T) = a·T²/2 for T ≤ v/a and v²/(2a) + v·(T − v/a) after; T is feasible when every axis'
//! displacement to the pad at T is within d(T). Matching the car's velocity, finding the car and
//! descending onto it are all ignored, so no strategy can beat it.

use alight_control::mpc::AxisBounds;
use alight_msgs::{Time, Vec3};
use alight_sim::car::CarTrajectory;

/// The farthest distance in `t` from rest with speed bound `v` and acceleration bound `a`.
pub fn reach(t: f64, v: f64, a: f64) -> f64 {
    let t_acc = v / a;
    if t <= t_acc {
        0.5 * a * t * t
    } else {
        0.5 * v * t_acc + v * (t - t_acc)
    }
}

/// Earliest feasible time in steps of `step` up to `limit`; `touch_z` is the UAV centre's height
/// on the pad (pad height + leg length).
pub fn oracle_landing_time(
    car: &CarTrajectory,
    start: &Vec3,
    bounds: &[AxisBounds; 3],
    touch_z: f64,
    limit: Time,
    step: Time,
) -> Option<f64> {
    let mut t = Time::ZERO;
    while t <= limit {
        let ts = t.as_secs_f64();
        let pad = car.interpolated_state(t).p_w;
        let d = Vec3::new(pad.x - start.x, pad.y - start.y, touch_z - start.z);
        let ok = (0..3).all(|i| {
            let b = &bounds[i];
            let (v, a) = if d[i] >= 0.0 {
                (b.v_max, b.a_max)
            } else {
                (-b.v_min, -b.a_min)
            };
            d[i].abs() <= reach(ts, v, a)
        });
        if ok {
            return Some(ts);
        }
        t = t + step;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reach_is_the_trapezoid() {
        assert!((reach(2.0, 7.0, 1.65) - 3.3).abs() < 1e-12);
        let t_acc = 7.0 / 1.65;
        assert!((reach(t_acc + 1.0, 7.0, 1.65) - (0.5 * 7.0 * t_acc + 7.0)).abs() < 1e-12);
    }
}
