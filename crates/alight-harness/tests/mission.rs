//! Closed-loop landing missions: outcomes, determinism, the oracle bound, the baseline strategy,
//! the rendered camera in the loop.

use alight_harness::{run_trial, Outcome, Scenario, Trial, TrialOptions, TrialReport};
use alight_sim::sensors::CameraSource;

fn mission(scenario: &Scenario, seed: u64) -> TrialReport {
    Trial::new(scenario, seed).expect("valid").run().0
}

#[test]
fn the_default_mission_lands_on_the_car() {
    let scenario = Scenario::load("mbzirc2017").unwrap();
    for seed in 1..=4 {
        let r = mission(&scenario, seed);
        assert_eq!(r.outcome, Outcome::Landed, "seed {seed}: {r:?}");
        let t = r.landing_time_s.unwrap();
        assert!(t < 120.0, "seed {seed}: {t} s");
        assert!(r.touchdown_error_m.unwrap() < 0.3, "{r:?}");
        let oracle = r.oracle_landing_time_s.unwrap();
        assert!(
            oracle > 0.0 && oracle <= t,
            "the oracle is a lower bound: {oracle} vs {t}"
        );
        assert!(r.phases.contains_key("land") && r.phases.contains_key("takeoff"));
        // The phases in the order they happened: take-off first, the landing and the motors
        // off on the roof last.
        let seq: Vec<&str> = r.phase_sequence.iter().map(|p| p.phase.as_str()).collect();
        assert_eq!(seq.first(), Some(&"takeoff"), "{seq:?}");
        assert_eq!(seq[seq.len() - 2..], ["land", "landed"], "{seq:?}");
        let total: f64 = r.phase_sequence.iter().map(|p| p.duration_s).sum();
        assert!(
            (total - r.sim_time_s).abs() < 0.011,
            "{total} vs {}",
            r.sim_time_s
        );
        for (name, t) in &r.phases {
            let sum: f64 = r
                .phase_sequence
                .iter()
                .filter(|p| &p.phase == name)
                .map(|p| p.duration_s)
                .sum();
            assert!((sum - t).abs() < 0.011, "{name}: {sum} vs {t}");
        }
        assert_eq!(r.camera, "stand-in");
        assert_eq!(r.task, "mission");
    }
}

#[test]
fn a_mission_is_a_pure_function_of_scenario_and_seed() {
    let scenario = Scenario::load("mbzirc2017-wind").unwrap();
    let a = mission(&scenario, 9);
    let b = mission(&scenario, 9);
    assert_eq!(a, b);
    let (c, log) = run_trial(
        &scenario,
        9,
        &TrialOptions {
            log: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(c.wall_time_s > 0.0);
    assert_eq!(
        a,
        TrialReport {
            wall_time_s: 0.0,
            ..c
        },
        "keeping the log does not change the trial"
    );
    let log = log.unwrap();
    assert!(log.rows.len() as f64 >= a.sim_time_s * 100.0 - 1.0);
    assert_eq!(log.phase_names.len(), alight_mission::Phase::ALL.len());
}

#[test]
fn the_baseline_waits_at_the_crossing_and_lands_on_a_straight() {
    let scenario = Scenario::load("mbzirc2017-baseline").unwrap();
    let (r, log) = run_trial(
        &scenario,
        2,
        &TrialOptions {
            log: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(r.outcome, Outcome::Landed, "{r:?}");
    assert!(r.phases.get("wait").copied().unwrap_or(0.0) > 0.0, "{r:?}");
    // On a straight: the car's heading did not turn over the descent (the land phase).
    let log = log.unwrap();
    let land = log.phase_names.iter().position(|p| *p == "land").unwrap() as u8;
    let headings: Vec<f64> = log
        .rows
        .iter()
        .filter(|row| row.phase == land)
        .map(|row| row.car_heading)
        .collect();
    assert!(!headings.is_empty());
    let turn = headings
        .iter()
        .map(|h| alight_sim::track::wrap(h - headings[0]).abs())
        .fold(0.0, f64::max);
    // (A landing in one of the 16 m loops would see it turn by ≈ 0.7 rad.)
    assert!(turn < 0.1, "the car turned {turn} rad during the landing");
}

#[test]
fn an_unreachable_car_times_out() {
    let mut scenario = Scenario::load("mbzirc2017").unwrap();
    scenario.arena.duration_s = 20.0;
    scenario.camera.dropout_probability = 1.0;
    scenario.camera.false_positive_rate = 0.0;
    let r = mission(&scenario, 1);
    assert_eq!(r.outcome, Outcome::Timeout, "{r:?}");
    assert!(r.landing_time_s.is_none());
}

#[test]
fn the_mission_lands_with_the_rendered_camera_in_the_loop() {
    // Renderer → the stack's perception (detector → localizer) instead of the stand-in.
    let mut scenario = Scenario::load("mbzirc2017").unwrap();
    scenario.vision.source = CameraSource::Rendered;
    scenario.arena.duration_s = 60.0;
    let r = mission(&scenario, 2);
    assert_eq!(r.outcome, Outcome::Landed, "{r:?}");
    assert!(r.touchdown_error_m.unwrap() < 0.3, "{r:?}");
    assert_eq!(r.camera, "rendered");
    assert!(r.metric("perception_detections").unwrap() > 100.0, "{r:?}");
}

#[test]
fn faults_act_on_the_rendered_camera_as_on_the_stand_in() {
    // No dropouts at all vs every frame lost: the same keys, the rendered camera.
    let mut scenario = Scenario::load("mbzirc2017").unwrap();
    scenario.vision.source = CameraSource::Rendered;
    scenario.arena.duration_s = 8.0;
    scenario.camera.false_positive_rate = 0.0;
    scenario.camera.dropout_probability = 1.0;
    let r = mission(&scenario, 3);
    assert_eq!(r.metric("detections"), Some(0.0), "{r:?}");
    assert!(r.metric("perception_frames").unwrap() > 200.0, "{r:?}");
    assert_eq!(
        r.metric("camera_dropouts"),
        r.metric("perception_detections")
    );
}

#[test]
fn touchdown_is_detected_on_the_roof_with_the_rangefinder_below_its_range_or_blocked() {
    // With the legs on the roof the rangefinder is below its 0.2 m minimum (no reading); in
    // `uav-rangefinder-blocked` it reads 0.25 m the whole flight. The magnets hold the UAV and
    // the trial goes on until the stack switches its motors off.
    for name in ["mbzirc2017", "uav-rangefinder-blocked"] {
        let scenario = Scenario::load(name).unwrap();
        for seed in 1..=3 {
            let r = mission(&scenario, seed);
            assert_eq!(r.outcome, Outcome::Landed, "{name} seed {seed}: {r:?}");
            let after = r.touchdown_detected_after_s.expect("touchdown detected");
            assert!((0.0..1.0).contains(&after), "{name} seed {seed}: {after} s");
            assert!(r.sim_time_s > r.landing_time_s.unwrap());
        }
    }
}
