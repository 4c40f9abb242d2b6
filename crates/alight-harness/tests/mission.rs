//! Closed-loop landing missions: outcomes, determinism, the oracle bound, the baseline strategy.

use alight_sim::mission::{run_mission, MissionTrial};
use alight_sim::report::Outcome;
use alight_sim::Scenario;

#[test]
fn the_default_mission_lands_on_the_car() {
    let scenario = Scenario::load("mbzirc2017").unwrap();
    for seed in 1..=4 {
        let r = run_mission(&scenario, seed).unwrap();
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
    }
}

#[test]
fn a_mission_is_a_pure_function_of_scenario_and_seed() {
    let scenario = Scenario::load("mbzirc2017-wind").unwrap();
    let a = run_mission(&scenario, 9).unwrap();
    let b = run_mission(&scenario, 9).unwrap();
    assert_eq!(a, b);
    let (c, log) = MissionTrial::new(&scenario, 9, true).unwrap().run();
    assert_eq!(a, c, "keeping the log does not change the trial");
    let log = log.unwrap();
    assert!(log.rows.len() as f64 >= a.sim_time_s * 100.0 - 1.0);
    assert_eq!(log.phase_names.len(), alight_mission::Phase::ALL.len());
}

#[test]
fn the_baseline_waits_at_the_crossing_and_lands_on_a_straight() {
    let scenario = Scenario::load("mbzirc2017-baseline").unwrap();
    let r = run_mission(&scenario, 2).unwrap();
    assert_eq!(r.outcome, Outcome::Landed, "{r:?}");
    assert!(r.phases.get("wait").copied().unwrap_or(0.0) > 0.0, "{r:?}");
}

#[test]
fn an_unreachable_car_times_out() {
    let mut scenario = Scenario::load("mbzirc2017").unwrap();
    scenario.arena.duration_s = 20.0;
    scenario.camera.dropout_probability = 1.0;
    scenario.camera.false_positive_rate = 0.0;
    let r = run_mission(&scenario, 1).unwrap();
    assert_eq!(r.outcome, Outcome::Timeout, "{r:?}");
    assert!(r.landing_time_s.is_none());
}

#[test]
fn the_mission_lands_with_the_rendered_camera_in_the_loop() {
    // Renderer → §4 detector → localizer instead of the stand-in (≈ 30 s of wall time).
    let mut scenario = Scenario::load("mbzirc2017").unwrap();
    scenario.vision.source = alight_sim::rendered_camera::CameraSource::Rendered;
    scenario.arena.duration_s = 60.0;
    let r = run_mission(&scenario, 2).unwrap();
    assert_eq!(r.outcome, Outcome::Landed, "{r:?}");
    assert!(r.touchdown_error_m.unwrap() < 0.3, "{r:?}");
}
