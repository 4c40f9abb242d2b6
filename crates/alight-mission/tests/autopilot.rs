//! The Autopilot on its own, without the simulator: a UAV that follows the reference exactly (its
//! state is set to the MPC's virtual UAV every period), a car driving a straight road and exact
//! detections of it. The phases, the heights they fly at, the landing and the take-off reset.

use alight_mission::{Autopilot, Phase, PilotInputs, StackConfig};
use alight_msgs::{PadDetection, Time, UavState, Vec3};

const PERIOD: Time = Time::from_millis(10);

/// The car: along y = 0 eastwards at 4 m/s (under the search point at t = 10 s); the pad 1.5 m up.
fn car_at(t: Time) -> Vec3 {
    Vec3::new(-40.0 + 4.0 * t.as_secs_f64(), 0.0, 1.5)
}

struct Flight {
    phases: Vec<(Phase, Time)>,
    /// (phase, reference z) every period.
    heights: Vec<(Phase, f64)>,
    landed_at: Option<Time>,
}

/// Fly the autopilot kinematically for up to `seconds`.
fn fly(stack: &StackConfig, seconds: f64) -> Flight {
    let mut autopilot = Autopilot::new(stack).expect("valid");
    let touchdown_z = stack.touchdown_height_m();
    let mut uav = UavState::at_rest(Vec3::new(0.0, -25.0, stack.airframe.leg_length_m));
    let mut flight = Flight {
        phases: Vec::new(),
        heights: Vec::new(),
        landed_at: None,
    };
    let mut t = Time::ZERO;
    while t.as_secs_f64() < seconds {
        // A detection every 30 ms when the car is within 10 m horizontally.
        let car = car_at(t);
        let seen = (car - uav.p_w).xy().norm() < 10.0 && (t.as_nanos() / 10_000_000) % 3 == 0;
        let detection = PadDetection {
            t_capture: t,
            p_w: car,
            pixel: [376.0, 240.0],
            ring_diameter_px: 60.0,
            sigma_m: 0.03,
            height_above_pad_m: None,
        };
        let detections: &[PadDetection] = if seen { &[detection] } else { &[] };
        // The rangefinder: distance from 0.1 m below the centre of mass to the roof below it.
        let over_roof = (uav.p_w - car).xy().norm() < 0.9;
        let range = over_roof.then(|| uav.p_w.z - 0.1 - car.z);
        let out = autopilot.update(&PilotInputs {
            t,
            uav: &uav,
            detections,
            range_m: range,
        });
        let phase = out.phase.expect("the autopilot has phases");
        if flight.phases.last().is_none_or(|(p, _)| *p != phase) {
            flight.phases.push((phase, t));
        }
        flight.heights.push((phase, out.reference.p_w.z));
        if phase == Phase::Landed {
            flight.landed_at = Some(t);
            break;
        }
        // Perfect tracking; the legs stop on the roof when over it.
        uav.p_w = out.reference.p_w;
        uav.v_w = out.reference.v_w;
        if over_roof && uav.p_w.z < touchdown_z {
            uav.p_w.z = touchdown_z;
            uav.v_w = car_at(t + PERIOD) - car;
            uav.v_w /= PERIOD.as_secs_f64();
            uav.v_w.z = 0.0;
        }
        t = t + PERIOD;
    }
    flight
}

fn stack() -> StackConfig {
    StackConfig::default()
}

#[test]
fn the_mission_runs_its_phases_in_order_at_their_heights_and_lands() {
    let stack = stack();
    let f = fly(&stack, 120.0);
    let order: Vec<Phase> = f.phases.iter().map(|(p, _)| *p).collect();
    assert_eq!(order.first(), Some(&Phase::Takeoff), "{order:?}");
    assert!(f.landed_at.is_some(), "never landed: {order:?}");
    // Before landing: align, descend, align for landing, land, in this order.
    let pos = |p: Phase| order.iter().position(|q| *q == p);
    let (a, d, l, land) = (
        pos(Phase::AlignHorizontally).expect("aligns"),
        pos(Phase::Descend).expect("descends"),
        pos(Phase::AlignForLanding).expect("aligns for landing"),
        pos(Phase::Land).expect("lands"),
    );
    assert!(a < d && d < l && l < land, "{order:?}");
    // Each phase's reference height, once it has settled there.
    let settled = |p: Phase| -> Vec<f64> {
        let z: Vec<f64> = f
            .heights
            .iter()
            .filter(|(q, _)| *q == p)
            .map(|h| h.1)
            .collect();
        z[z.len() / 2..].to_vec()
    };
    let m = &stack.mission;
    for z in settled(Phase::Wait) {
        assert!((z - m.search_point_m[2]).abs() < 0.05, "wait at {z}");
    }
    for z in settled(Phase::AlignForLanding) {
        assert!(
            (z - m.approach_height_m).abs() < 0.3,
            "align for landing at {z}"
        );
    }
    // The landing descends toward its set point below the roof.
    let land_z = settled(Phase::Land);
    assert!(
        land_z.windows(2).all(|w| w[1] <= w[0] + 1e-9),
        "descending: {land_z:?}"
    );
}

/// The largest integral term over `periods` periods from `k0`, the UAV at `state(reference)`.
fn integral_over(
    autopilot: &mut Autopilot,
    k0: i64,
    periods: i64,
    state: impl Fn(&alight_msgs::Reference) -> UavState,
) -> f64 {
    let mut reference = alight_msgs::Reference::hold(Vec3::new(0.0, -25.0, 0.2), 0.0);
    let mut largest = 0.0f64;
    for k in k0..k0 + periods {
        let uav = state(&reference);
        let out = autopilot.update(&PilotInputs {
            t: Time::from_millis(10 * k),
            uav: &uav,
            detections: &[],
            range_m: Some(uav.p_w.z - 0.1),
        });
        reference = out.reference;
        let (world, body) = autopilot.integral_terms();
        largest = largest.max(world.norm() + body.norm());
    }
    largest
}

#[test]
fn on_the_ground_the_controller_does_not_wind_up() {
    // Held on the ground (as the ground reaction would) while the take-off reference rises
    // slowly above it: the error is small, the output not saturated, so an integrator would
    // wind up; it is reset every period instead (at most one period's worth remains).
    let stack = stack();
    let mut autopilot = Autopilot::new(&stack).expect("valid");
    let on_ground = |_: &alight_msgs::Reference| UavState::at_rest(Vec3::new(0.0, -25.0, 0.2));
    let ground = integral_over(&mut autopilot, 0, 100, on_ground);
    assert!(ground < 0.02, "wound up on the ground: {ground} m/s²");
    // In the air, 0.3 m below the reference, the same integrator builds up.
    let mut autopilot = Autopilot::new(&stack).expect("valid");
    let below = |r: &alight_msgs::Reference| UavState::at_rest(r.p_w - Vec3::new(0.0, 0.0, 0.3));
    integral_over(&mut autopilot, 0, 1, on_ground);
    let air = integral_over(&mut autopilot, 1, 100, |r| {
        let mut s = below(r);
        s.p_w.z = s.p_w.z.max(0.5);
        s
    });
    assert!(air > 0.5, "the integrator acts in the air: {air} m/s²");
}

#[test]
fn a_repeated_time_stamp_is_not_a_zero_time_step() {
    let stack = stack();
    let mut autopilot = Autopilot::new(&stack).expect("valid");
    let uav = UavState::at_rest(Vec3::new(0.0, -25.0, 2.0));
    let inputs = |t| PilotInputs {
        t,
        uav: &uav,
        detections: &[],
        range_m: None,
    };
    let a = autopilot.update(&inputs(Time::from_millis(10)));
    let b = autopilot.update(&inputs(Time::from_millis(10)));
    for out in [a, b] {
        assert!(
            out.command.thrust_n.is_finite()
                && out.command.q_wb.coords.iter().all(|v| v.is_finite())
        );
    }
}
