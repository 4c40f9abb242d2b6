//! Positioning setpoint: a time-optimal motion profile toward the target (mode 1 of §8).
//!
//! A step setpoint (the target at every horizon step) makes a quadratic-cost MPC overshoot: under
//! the acceleration bound, arriving early and swinging past costs less than braking in time
//! (measured: 1.5 m past a 30 m move with the exact solver, 4.4 m with Algorithm 1). Instead the
//! setpoint is the bang–coast–bang motion of a double integrator from the virtual UAV's (p, v) to
//! the target, within the velocity bound and braking at `margin` × the acceleration bound, so the
//! MPC (which also limits jerk) can keep up with it. This is the same idea as the paper's
//! velocity pre-shaping ("initiate it in the current state"), extended to acceleration.
//!
//! The profile is integrated with sub-steps of at most [`SUB_STEP_S`] along the horizon grid:
//! the braking law v_des = sign(e)·min(v_max, √(2·a_brake·|e|), |e|/h) never overshoots in
//! discrete time.

use super::config::AxisBounds;
use super::model::step_dt;
use super::{AxisState, StackedStates, HORIZON_LEN};

/// Largest integration sub-step of the profile, s.
pub const SUB_STEP_S: f64 = 0.1;

/// Close to the target the profile approaches it exponentially with this rate, 1/s (the √ law
/// alone has unbounded gain at the target and excites a slow limit cycle with the MPC).
pub const FINAL_APPROACH_GAIN_PER_S: f64 = 2.0;

/// Braking starts this much earlier than the jerk-free switching curve says, s: the MPC cannot
/// step its acceleration (it pays for jerk), so it needs lead time to reach full braking.
pub const BRAKING_LEAD_S: f64 = 0.3;

/// The profile from `x0` (its p and v) to rest at `target`, sampled at x_1..x_40.
pub fn positioning_profile(
    x0: &AxisState,
    target: f64,
    bounds: &AxisBounds,
    margin: f64,
) -> StackedStates {
    let mut out = StackedStates::zeros();
    let (mut p, mut v, mut a) = (x0[0], x0[1], 0.0);
    for k in 0..HORIZON_LEN {
        if (target - p).abs() < 1e-9 && v.abs() < 1e-9 {
            // At rest on the target: the rest of the profile holds it.
            for j in k..HORIZON_LEN {
                out[3 * j] = target;
            }
            break;
        }
        let dt = step_dt(k);
        let n = (dt / SUB_STEP_S).ceil().max(1.0);
        let h = dt / n;
        for _ in 0..n as usize {
            let e = target - p;
            // Braking toward +e decelerates with a_min (negative), toward −e with a_max.
            let (v_lim, a_brake) = if e >= 0.0 {
                (bounds.v_max, -bounds.a_min)
            } else {
                (-bounds.v_min, bounds.a_max)
            };
            let approach = if v * e > 0.0 {
                v.abs() * BRAKING_LEAD_S
            } else {
                0.0
            };
            let room = (e.abs() - approach).max(0.0);
            let speed = v_lim
                .min((2.0 * a_brake * margin * room).sqrt())
                .min(FINAL_APPROACH_GAIN_PER_S * e.abs());
            let v_des = speed.copysign(e);
            // Never step past the target within a sub-step: p + v·h + ½a·h² stays on this side.
            let a_stop = 2.0 * (e - v * h) / (h * h);
            let a_track = (v_des - v) / h;
            let a_wanted = if e >= 0.0 {
                a_track.min(a_stop)
            } else {
                a_track.max(a_stop)
            };
            a = a_wanted.clamp(bounds.a_min * margin, bounds.a_max * margin);
            let v_next = v + a * h;
            p += 0.5 * (v + v_next) * h;
            v = v_next;
        }
        out[3 * k] = p;
        out[3 * k + 1] = v;
        out[3 * k + 2] = a;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mpc::MpcConfig;

    #[test]
    fn profile_respects_the_bounds_and_reaches_the_target_without_overshoot() {
        let b = MpcConfig::default().horizontal_bounds();
        let x0 = AxisState::new(0.0, 0.0, 0.0);
        let s = positioning_profile(&x0, 12.0, &b, 0.9);
        for k in 0..HORIZON_LEN {
            assert!(s[3 * k + 1] <= b.v_max + 1e-12 && s[3 * k + 1] >= b.v_min - 1e-12);
            assert!(s[3 * k + 2].abs() <= b.a_max + 1e-12);
            assert!(
                s[3 * k] <= 12.0 + 1e-9,
                "k {k}: past the target at {}",
                s[3 * k]
            );
        }
        assert!((s[3 * 39] - 12.0).abs() < 1e-3, "ends at {}", s[3 * 39]);
    }

    #[test]
    fn moving_away_first_brakes_then_returns() {
        let b = MpcConfig::default().vertical_bounds();
        // Descending at the bound while the target is above: brake (a ≤ a_max), climb, stop.
        let x0 = AxisState::new(0.0, -1.0, 0.0);
        let s = positioning_profile(&x0, 3.0, &b, 0.9);
        assert!(s[0] < 0.0 && s[3 * 39] > 2.99);
        for k in 0..HORIZON_LEN {
            assert!(s[3 * k + 1] <= b.v_max + 1e-12 && s[3 * k + 2] <= b.a_max + 1e-12);
        }
    }
}
