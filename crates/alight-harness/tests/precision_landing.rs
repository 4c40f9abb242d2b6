//! A stock precision landing fed alight's `LANDING_TARGET` (the companion commands nothing), in
//! the deterministic loopback: it must land on a parked car with either autopilot; on a moving
//! car the figures come from `alight eval precision-landing` (docs/results.md).
#![allow(clippy::unwrap_used)]

use alight_harness::mavlink_loop::{fly, LoopOptions};
use alight_harness::{Outcome, Scenario};
use alight_mavlink::AutopilotKind;

fn at_speed(kmh: f64) -> Scenario {
    let mut s = Scenario::load("mbzirc2017").unwrap();
    for step in &mut s.car.speed_profile {
        step.speed_kmh = kmh;
    }
    s
}

#[test]
fn stock_precision_landing_lands_on_a_parked_car_with_either_autopilot() {
    let scenario = at_speed(0.0);
    for kind in [AutopilotKind::Px4, AutopilotKind::Ardupilot] {
        let options = LoopOptions {
            landing_target: true,
            ..LoopOptions::clean(kind)
        };
        let r = fly(&scenario, 1, &options).unwrap();
        eprintln!("{r:?}");
        assert_eq!(r.outcome, Outcome::Landed, "{kind:?}: {r:?}");
        assert!(r.touchdown_error_m.unwrap() < 0.3, "{r:?}");
        assert!(r.precision_landing_from_s.is_some());
        assert!(
            r.landing_targets_sent > 50 && r.landing_targets_taken > 50,
            "{r:?}"
        );
        assert_eq!(r.companion_ending, None, "it never commanded");
        assert!(r.refusal.is_empty());
    }
}

#[test]
fn landing_target_output_on_a_moving_car_ends_in_a_defined_state() {
    let scenario = at_speed(15.0);
    for kind in [AutopilotKind::Px4, AutopilotKind::Ardupilot] {
        let options = LoopOptions {
            landing_target: true,
            ..LoopOptions::clean(kind)
        };
        let r = fly(&scenario, 2, &options).unwrap();
        eprintln!("15 km/h: {r:?}");
        assert!(r.landing_targets_taken > 50, "{r:?}");
        assert!(r.precision_landing_from_s.is_some(), "{r:?}");
        assert!(
            r.outcome != Outcome::Timeout || r.sim_time_s < 200.0,
            "{r:?}"
        );
    }
}
