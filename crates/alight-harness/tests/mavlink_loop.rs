//! The mission flown through MAVLink against the emulated PX4 and ArduPilot (in one process, on
//! simulated time), and the link's failures each ending in a defined state.
#![allow(clippy::unwrap_used)]

use alight_harness::mavlink_loop::{fly, LoopOptions};
use alight_harness::{Outcome, Scenario};
use alight_mavlink::AutopilotKind;

#[test]
fn the_mission_lands_through_mavlink_with_either_autopilot() {
    let scenario = Scenario::load("mbzirc2017").unwrap();
    for kind in [AutopilotKind::Px4, AutopilotKind::Ardupilot] {
        for seed in 1..=2 {
            let r = fly(&scenario, seed, &LoopOptions::clean(kind)).unwrap();
            eprintln!("{r:?}");
            assert_eq!(r.outcome, Outcome::Landed, "{kind:?} seed {seed}: {r:?}");
            assert!(!r.armed, "disarmed on the roof: {r:?}");
            assert_eq!(r.companion_ending.as_deref(), Some("Landed"));
            assert_eq!(r.rejected, 0);
            assert!(r.parameter_warnings.is_empty(), "{r:?}");
            assert!(
                r.timesync_answers as f64 >= 0.9 * r.sim_time_s,
                "the vehicle's TIMESYNC (1 Hz) answered: {r:?}"
            );
        }
    }
}

#[test]
fn the_links_failures_each_end_in_a_defined_state() {
    let scenario = Scenario::load("mbzirc2017").unwrap();
    let seed = 1;
    // The link dead for 2 s while following (the landing comes later).
    for kind in [AutopilotKind::Px4, AutopilotKind::Ardupilot] {
        let options = LoopOptions {
            link_down_s: Some((12.0, 14.0)),
            ..LoopOptions::clean(kind)
        };
        let r = fly(&scenario, seed, &options).unwrap();
        eprintln!("{r:?}");
        assert_eq!(
            r.companion_ending.as_deref(),
            Some("StaleTelemetry"),
            "{r:?}"
        );
        assert_eq!(
            r.final_mode, "hold",
            "the companion's hold request got through: {r:?}"
        );
        assert!(r.armed && r.outcome != Outcome::Crashed && r.outcome != Outcome::FellOff);
        if kind == AutopilotKind::Px4 {
            assert_eq!(r.failsafe.as_deref(), Some("OffboardLoss"), "{r:?}");
        }
    }
    // Telemetry 100 ms late: the companion hands over to the hold (its feedback would act on
    // a past the vehicle has left); nothing crashes.
    for kind in [AutopilotKind::Px4, AutopilotKind::Ardupilot] {
        let late = LoopOptions {
            link_delay: alight_msgs::Time::from_millis(100),
            ..LoopOptions::clean(kind)
        };
        let r = fly(&scenario, seed, &late).unwrap();
        eprintln!("late: {r:?}");
        assert_eq!(
            r.companion_ending.as_deref(),
            Some("LateTelemetry"),
            "{r:?}"
        );
        assert_eq!(r.final_mode, "hold", "{r:?}");
        assert!(
            r.outcome != Outcome::Crashed && r.outcome != Outcome::FellOff,
            "{r:?}"
        );
    }
    // A foreign system claiming a pilot's mode, garbage on the link: the mission still lands.
    for kind in [AutopilotKind::Px4, AutopilotKind::Ardupilot] {
        let foreign = LoopOptions {
            foreign_system: true,
            ..LoopOptions::clean(kind)
        };
        let garbage = LoopOptions {
            garbage: true,
            ..LoopOptions::clean(kind)
        };
        for (name, options) in [("foreign", foreign), ("garbage", garbage)] {
            let r = fly(&scenario, seed, &options).unwrap();
            eprintln!("{name}: {r:?}");
            assert_eq!(r.outcome, Outcome::Landed, "{kind:?} {name}: {r:?}");
            assert_eq!(
                r.companion_ending.as_deref(),
                Some("Landed"),
                "{name}: {r:?}"
            );
            if name == "foreign" {
                assert!(r.foreign_ignored > 1000, "{r:?}");
            }
            if name == "garbage" {
                assert!(r.rejected > 1000, "{r:?}");
            }
        }
    }
}

#[test]
fn loopback_landing_times_stay_near_the_simulators() {
    // Seeds 1–60 for each autopilot against `alight sim` on the same seeds. (Over 20 seeds the
    // median sat on a step of the landing times' distribution, a first pass or a second: PX4
    // 21.94 s against 18.93 s; over 60, 21.44 s against 20.09 s.)
    let n = 60;
    let scenario = Scenario::load("mbzirc2017").unwrap();
    let mut sim = Vec::new();
    for seed in 1..=n {
        let (r, _) = alight_harness::Trial::new(&scenario, seed).unwrap().run();
        sim.push(r.landing_time_s.unwrap());
    }
    sim.sort_by(f64::total_cmp);
    for kind in [AutopilotKind::Px4, AutopilotKind::Ardupilot] {
        let mut times = Vec::new();
        for seed in 1..=n {
            let r = fly(&scenario, seed, &LoopOptions::clean(kind)).unwrap();
            assert_eq!(r.outcome, Outcome::Landed, "{kind:?} seed {seed}: {r:?}");
            times.push(r.landing_time_s.unwrap());
        }
        times.sort_by(f64::total_cmp);
        let (m, s) = (times[times.len() / 2], sim[sim.len() / 2]);
        eprintln!("{kind:?}: median {m:.2} s against {s:.2} s");
        assert!(
            (m - s).abs() / s < 0.15,
            "{kind:?}: median {m} s against {s} s"
        );
    }
}

#[test]
fn a_misconfigured_autopilot_is_refused_saying_which_parameter_and_why() {
    let scenario = Scenario::load("mbzirc2017").unwrap();
    for (kind, parameter) in [
        (AutopilotKind::Px4, "COM_OF_LOSS_T"),
        (AutopilotKind::Ardupilot, "GUID_OPTIONS"),
    ] {
        let options = LoopOptions {
            misconfigured: true,
            ..LoopOptions::clean(kind)
        };
        let r = fly(&scenario, 1, &options).unwrap();
        assert_eq!(r.companion_ending.as_deref(), Some("Refused"), "{r:?}");
        assert!(
            !r.armed && r.outcome != Outcome::Crashed,
            "never armed: {r:?}"
        );
        assert!(
            r.refusal.iter().any(|m| m.contains(parameter)),
            "{kind:?}: {:?}",
            r.refusal
        );
        if kind == AutopilotKind::Ardupilot {
            // A recommended (not required) parameter off: a warning with its reason.
            assert!(
                r.parameter_warnings
                    .iter()
                    .any(|w| w.contains("GUID_TIMEOUT") && w.contains("drifts")),
                "{:?}",
                r.parameter_warnings
            );
        }
    }
}

#[test]
fn an_operator_abort_hands_over_to_the_hold() {
    let scenario = Scenario::load("mbzirc2017").unwrap();
    for kind in [AutopilotKind::Px4, AutopilotKind::Ardupilot] {
        let options = LoopOptions {
            abort_at_s: Some(10.0),
            ..LoopOptions::clean(kind)
        };
        let r = fly(&scenario, 1, &options).unwrap();
        assert_eq!(
            r.companion_ending.as_deref(),
            Some("OperatorAbort"),
            "{r:?}"
        );
        assert_eq!(r.final_mode, "hold", "{r:?}");
        assert!(r.armed && r.outcome != Outcome::Crashed, "{r:?}");
    }
}

#[test]
fn an_abort_command_from_the_ground_station_hands_over_to_the_hold() {
    let scenario = Scenario::load("mbzirc2017").unwrap();
    for kind in [AutopilotKind::Px4, AutopilotKind::Ardupilot] {
        let options = LoopOptions {
            abort_command_at_s: Some(10.0),
            ..LoopOptions::clean(kind)
        };
        let r = fly(&scenario, 1, &options).unwrap();
        assert_eq!(
            r.companion_ending.as_deref(),
            Some("OperatorAbort"),
            "{r:?}"
        );
        assert_eq!(r.final_mode, "hold", "{r:?}");
        assert!(r.armed && r.outcome != Outcome::Crashed, "{r:?}");
        assert_eq!(r.foreign_ignored, 0, "the abort is not counted as foreign");
    }
}

#[test]
fn after_an_autopilot_reboot_the_rates_are_asked_for_again_and_it_still_lands() {
    let scenario = Scenario::load("mbzirc2017").unwrap();
    for kind in [AutopilotKind::Px4, AutopilotKind::Ardupilot] {
        let clean = fly(&scenario, 1, &LoopOptions::clean(kind)).unwrap();
        let options = LoopOptions {
            reboot_at_s: Some(0.5),
            ..LoopOptions::clean(kind)
        };
        let r = fly(&scenario, 1, &options).unwrap();
        eprintln!("reboot: {r:?}");
        assert_eq!(r.reboots_seen, 1, "{r:?}");
        assert_eq!(
            r.interval_requests,
            clean.interval_requests + 3,
            "the three streams asked for again: {r:?}"
        );
        assert_eq!(r.outcome, Outcome::Landed, "{r:?}");
    }
}

#[test]
fn with_the_rendered_camera_the_frames_cross_and_are_detected_on_the_companions_side() {
    let mut scenario = Scenario::load("mbzirc2017").unwrap();
    scenario.vision.source = alight_sim::sensors::CameraSource::Rendered;
    for kind in [AutopilotKind::Px4, AutopilotKind::Ardupilot] {
        let r = fly(&scenario, 1, &LoopOptions::clean(kind)).unwrap();
        eprintln!("rendered: {r:?}");
        assert_eq!(r.outcome, Outcome::Landed, "{kind:?}: {r:?}");
        assert_eq!(r.companion_ending.as_deref(), Some("Landed"), "{r:?}");
    }
}
