//! The oracle: a lower bound on the landing time.
//!
//! From the same start (at rest), with perfect knowledge of the car's future and the same
//! per-axis speed and acceleration bounds as the MPC, the earliest time T at which the UAV could be
//! over the pad *moving with it* and then ride it down for the landing's descent:
//!
//! - **Velocity matching, horizontally.** Per axis, a double integrator at rest reaches position
//!   d with velocity v_f no sooner than [`time_to_state`] (bang-bang: accelerate to a peak speed,
//!   cruise at the bound if it is reached, brake or accelerate to v_f; overshooting first and
//!   coming back when d is too short to reach v_f directly). T is feasible when both axes'
//!   least times to the pad's position and velocity at T are at most T (arriving later is always
//!   possible: the UAV may lose time).
//! - **Height.** The centre at the pad's touchdown height by T: per axis d(T) = a·T²/2 for
//!   T ≤ v/a and v²/(2a) + v·(T − v/a) after ([`reach`]); the descent speed is not matched.
//! - **Co-moving dwell.** Over [T, T + dwell] (the landing's descent: approach height to the roof
//!   at the descent limit) the car's velocity and acceleration stay within the horizontal bounds
//!   per axis, so the UAV can stay on the pad; the bound is T + dwell.
//!
//! Finding the car is ignored, so no strategy can beat it. For a car slow enough to follow
//! anywhere the bound is close to the position-only bound plus the dwell; for a car too fast to
//! follow through its turns it waits for a stretch the UAV can ride.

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

/// The least time for a double integrator at rest at 0 to be at `d` with velocity `vf`, with
/// |v| ≤ `vmax` and |a| ≤ `amax`; None when |vf| > `vmax`.
pub fn time_to_state(d: f64, vf: f64, vmax: f64, amax: f64) -> Option<f64> {
    if vf.abs() > vmax || !(vmax > 0.0 && amax > 0.0) {
        return None;
    }
    // Mirror so that d ≥ 0.
    let (d, vf) = if d < 0.0 { (-d, -vf) } else { (d, vf) };
    let a = amax;
    if vf > 0.0 && 2.0 * a * d < vf * vf {
        // Too short to reach vf going forward: back up to −vn first, then accelerate to vf.
        let vn = ((vf * vf - 2.0 * a * d) / 2.0).sqrt();
        return Some((2.0 * vn + vf) / a);
    }
    // Accelerate to the peak vp, brake (or keep accelerating) to vf: d = (2vp² − vf²)/(2a).
    let vp = ((2.0 * a * d + vf * vf) / 2.0).sqrt();
    if vp <= vmax {
        Some((2.0 * vp - vf) / a)
    } else {
        let cruise = d - (2.0 * vmax * vmax - vf * vf) / (2.0 * a);
        Some((2.0 * vmax - vf) / a + cruise / vmax)
    }
}

fn symmetric(b: &AxisBounds) -> (f64, f64) {
    (b.v_max.min(-b.v_min), b.a_max.min(-b.a_min))
}

/// Earliest feasible landing time in steps of `step` up to `limit` (the match time plus
/// `dwell_s`); `touch_z` is the UAV centre's height on the pad (pad height + leg length).
pub fn oracle_landing_time(
    car: &CarTrajectory,
    start: &Vec3,
    bounds: &[AxisBounds; 3],
    touch_z: f64,
    dwell_s: f64,
    limit: Time,
    step: Time,
) -> Option<f64> {
    let dwell = Time::from_secs_f64(dwell_s.max(0.0));
    let dwell_step = Time::from_millis(100);
    let rideable = |from: Time| {
        let mut t = from;
        loop {
            let c = car.interpolated_state(t);
            let (v, a) = (c.v_w(), c.a_w());
            let ok = (0..2).all(|i| {
                let (vm, am) = symmetric(&bounds[i]);
                v[i].abs() <= vm && a[i].abs() <= am
            });
            if !ok {
                return false;
            }
            if t >= from + dwell {
                return true;
            }
            t = (t + dwell_step).min(from + dwell);
        }
    };
    let mut t = Time::ZERO;
    while t + dwell <= limit {
        let ts = t.as_secs_f64();
        let pad = car.interpolated_state(t);
        let d = pad.p_w - start;
        let v = pad.v_w();
        let horizontal = (0..2).all(|i| {
            let (vm, am) = symmetric(&bounds[i]);
            time_to_state(d[i], v[i], vm, am).is_some_and(|need| need <= ts + 1e-9)
        });
        let dz = touch_z - start.z;
        let b = &bounds[2];
        let (vz, az) = if dz >= 0.0 {
            (b.v_max, b.a_max)
        } else {
            (-b.v_min, -b.a_min)
        };
        if horizontal && dz.abs() <= reach(ts, vz, az) && rideable(t) {
            return Some((t + dwell).as_secs_f64());
        }
        t = t + step;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use alight_control::mpc::MpcConfig;
    use alight_sim::car::{CarConfig, CarStart, SpeedStep};

    /// The time a double integrator starting at rest needs to cover `d` with speed bound `v` and
    /// acceleration bound `a`, by integrating full acceleration and then the coast in small steps
    /// (independent of [`reach`]'s closed form).
    fn simulated_time_to(d: f64, v: f64, a: f64) -> f64 {
        let dt = 1e-5;
        let (mut x, mut speed, mut t) = (0.0f64, 0.0f64, 0.0f64);
        while x < d {
            let next = (speed + a * dt).min(v);
            x += 0.5 * (speed + next) * dt;
            speed = next;
            t += dt;
        }
        t
    }

    #[test]
    fn reach_agrees_with_a_simulated_double_integrator() {
        for (v, a) in [(7.0, 1.65), (2.0, 1.0), (1.0, 2.0)] {
            for d in [0.5, 3.0, 12.0, 40.0] {
                let t = simulated_time_to(d, v, a);
                assert!(
                    (reach(t, v, a) - d).abs() < 1e-3,
                    "v {v} a {a} d {d}: t {t}"
                );
            }
        }
    }

    /// Rest to rest over `d`: full acceleration until the braking distance is what remains, then
    /// full braking, in small steps (independent of [`time_to_state`]'s closed form).
    fn simulated_time_to_stop_at(d: f64, v: f64, a: f64) -> f64 {
        let dt = 1e-5;
        let (mut x, mut speed, mut t) = (0.0f64, 0.0f64, 0.0f64);
        while x < d - 1e-9 && (speed > 0.0 || t == 0.0) {
            let acc = if speed * speed / (2.0 * a) >= d - x {
                -a
            } else if speed < v {
                a
            } else {
                0.0
            };
            let next = (speed + acc * dt).clamp(0.0, v);
            x += 0.5 * (speed + next) * dt;
            speed = next;
            t += dt;
        }
        t
    }

    #[test]
    fn the_oracle_of_a_parked_car_is_its_slowest_axis() {
        let config = CarConfig {
            speed_profile: vec![SpeedStep {
                from_s: 0.0,
                speed_kmh: 0.0,
            }],
            start: CarStart::Fixed,
            start_arclength_m: 20.0,
            ..CarConfig::default()
        };
        let car =
            CarTrajectory::simulate(&config, 1, Time::from_secs_f64(60.0), Time::from_millis(10));
        let pad = car.state_at(Time::ZERO).p_w;
        let start = Vec3::new(0.0, -25.0, 0.2);
        let bounds = MpcConfig::default().axis_bounds();
        let touch_z = pad.z + 0.2;
        let d = Vec3::new(pad.x - start.x, pad.y - start.y, touch_z - start.z);
        let expected = (0..3)
            .map(|i| {
                let b = &bounds[i];
                let (v, a) = if d[i] >= 0.0 {
                    (b.v_max, b.a_max)
                } else {
                    (-b.v_min, -b.a_min)
                };
                if i < 2 {
                    // Horizontally the UAV must stop over the parked car.
                    simulated_time_to_stop_at(d[i].abs(), v, a)
                } else {
                    simulated_time_to(d[i].abs(), v, a)
                }
            })
            .fold(0.0, f64::max);
        let step = Time::from_millis(50);
        let oracle = oracle_landing_time(
            &car,
            &start,
            &bounds,
            touch_z,
            0.0,
            Time::from_secs_f64(60.0),
            step,
        )
        .expect("reachable");
        assert!(
            oracle >= expected - 1e-3 && oracle < expected + 0.05 + 1e-3,
            "oracle {oracle} s, slowest axis {expected} s"
        );
        // A limit before that: no landing time.
        assert_eq!(
            oracle_landing_time(
                &car,
                &start,
                &bounds,
                touch_z,
                0.0,
                Time::from_secs_f64(expected - 0.1),
                step
            ),
            None
        );
    }

    /// The farthest position a double integrator at rest reaches in `t` arriving with `vf`,
    /// |a| ≤ `a` and no speed bound: accelerate, then brake to vf (switch at t₁ = (vf + a t)/2a).
    fn farthest_with_final_velocity(t: f64, vf: f64, a: f64) -> f64 {
        let t1 = (vf + a * t) / (2.0 * a);
        let vp = a * t1;
        0.5 * a * t1 * t1 + vp * (t - t1) - 0.5 * a * (t - t1) * (t - t1)
    }

    #[test]
    fn the_least_time_to_a_state_is_where_the_reachable_set_ends() {
        // No speed bound in play: at the least time, the farthest reachable position arriving
        // with vf is exactly d (independent closed form of the reachable set's edge).
        let a = 1.65;
        for d in [0.5, 4.0, 20.0, 60.0] {
            for vf in [-4.0, -1.0, 0.0, 1.0, 4.0] {
                let t = time_to_state(d, vf, 1e6, a).unwrap();
                // d lies on the edge of the positions reachable at t arriving with vf: the
                // farthest, or (when d is too short to reach vf going forward) the nearest.
                let far = farthest_with_final_velocity(t, vf, a);
                let near = -farthest_with_final_velocity(t, -vf, a);
                let off = (far - d).abs().min((near - d).abs());
                assert!(off < 1e-9, "d {d} vf {vf}: t {t}, edges {near} {far}");
                // And just before it, d is not reachable.
                let te = t - 1e-3;
                let (far_e, near_e) = (
                    farthest_with_final_velocity(te, vf, a),
                    -farthest_with_final_velocity(te, -vf, a),
                );
                assert!(d > far_e + 1e-9 || d < near_e - 1e-9, "d {d} vf {vf}");
                // Mirrored.
                let tm = time_to_state(-d, -vf, 1e6, a).unwrap();
                assert!((tm - t).abs() < 1e-12);
            }
        }
        // With the speed bound: a simulated profile accelerating to the bound, cruising and
        // braking covers d in the computed time.
        let (v, d, vf) = (7.0, 100.0, 4.0);
        let t = time_to_state(d, vf, v, a).unwrap();
        let dt = 1e-4;
        let brake_at = t - (v - vf) / a;
        let (mut x, mut s, mut tt) = (0.0, 0.0, 0.0);
        while tt < t - 1e-12 {
            let acc = if tt >= brake_at {
                -a
            } else if s < v {
                a
            } else {
                0.0
            };
            let next = (s + acc * dt).min(v);
            x += 0.5 * (s + next) * dt;
            s = next;
            tt += dt;
        }
        assert!((x - d).abs() < 0.01 && (s - vf).abs() < 0.01, "x {x} v {s}");
        // A final speed beyond the bound is never reached.
        assert_eq!(time_to_state(5.0, 8.0, 7.0, a), None);
    }

    #[test]
    fn matching_a_moving_car_takes_longer_than_reaching_its_position() {
        // The rules' car at 25 km/h: the velocity-matched bound with a dwell is later than the
        // position-only bound, and a car slower than the bounds is rideable at once.
        let mut config = CarConfig {
            speed_profile: vec![SpeedStep {
                from_s: 0.0,
                speed_kmh: 25.0,
            }],
            start: CarStart::Fixed,
            ..CarConfig::default()
        };
        let horizon = Time::from_secs_f64(120.0);
        let car = CarTrajectory::simulate(&config, 1, horizon, Time::from_millis(10));
        let start = Vec3::new(0.0, -25.0, 0.2);
        let bounds = MpcConfig::default().axis_bounds();
        let step = Time::from_millis(50);
        let matched =
            oracle_landing_time(&car, &start, &bounds, 1.7, 2.3, horizon, step).expect("some");
        // Position only (the former bound): the first time every axis' displacement is reachable.
        let mut t = Time::ZERO;
        let position_only = loop {
            let pad = car.interpolated_state(t).p_w;
            let d = pad - start;
            let ok = (0..2).all(|i| d[i].abs() <= reach(t.as_secs_f64(), 7.0, 1.65));
            if ok {
                break t.as_secs_f64();
            }
            t = t + step;
        };
        assert!(
            matched >= position_only + 2.3,
            "{matched} vs {position_only}"
        );
        // 15 km/h: every part of the figure 8 can be ridden (v²/R = 1.09 m/s² ≤ 1.65).
        config.speed_profile[0].speed_kmh = 15.0;
        let slow = CarTrajectory::simulate(&config, 1, horizon, Time::from_millis(10));
        let b = oracle_landing_time(&slow, &start, &bounds, 1.7, 2.3, horizon, step);
        assert!(b.is_some());
    }
}
