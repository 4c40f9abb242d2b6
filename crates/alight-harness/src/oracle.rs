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
                simulated_time_to(d[i].abs(), v, a)
            })
            .fold(0.0, f64::max);
        let step = Time::from_millis(50);
        let oracle = oracle_landing_time(
            &car,
            &start,
            &bounds,
            touch_z,
            Time::from_secs_f64(60.0),
            step,
        )
        .expect("reachable");
        assert!(
            oracle >= expected - 1e-9 && oracle < expected + 0.05 + 1e-9,
            "oracle {oracle} s, slowest axis {expected} s"
        );
        // A limit before that: no landing time.
        assert_eq!(
            oracle_landing_time(
                &car,
                &start,
                &bounds,
                touch_z,
                Time::from_secs_f64(expected - 0.1),
                step
            ),
            None
        );
    }
}
