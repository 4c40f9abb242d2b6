//! §7's UAV state estimator in the loop's world: RTK-fixed accuracy, far better than the flight
//! controller flown as it is, and through each shipped fault (safe margins; the measured
//! figures are in docs/results.md).
#![allow(clippy::unwrap_used)]

use alight_harness::eval_uav_estimation::evaluate;
use alight_harness::Scenario;

#[test]
fn the_fused_estimate_beats_the_flight_controller_and_holds_through_faults() {
    let base = Scenario::load("mbzirc2017").unwrap();
    let faults: Vec<Scenario> = [
        "uav-rtk-outage",
        "uav-rtk-float",
        "uav-baro-drift",
        "uav-fc-reset",
        "uav-rangefinder-blocked",
        "uav-vision-height-step",
    ]
    .iter()
    .map(|n| Scenario::load(n).unwrap())
    .collect();
    let r = evaluate(&base, &faults, 4, 900).unwrap();
    let (f, n) = (&r.fused.all, &r.naive.all);
    assert!(
        f.horizontal_rms_m < 0.08,
        "fused horizontal RMS {}",
        f.horizontal_rms_m
    );
    assert!(
        f.vertical_rms_m < 0.05,
        "fused vertical RMS {}",
        f.vertical_rms_m
    );
    assert!(
        f.velocity_rms_mps < 0.2,
        "fused velocity RMS {}",
        f.velocity_rms_mps
    );
    assert!(
        n.horizontal_rms_m > 4.0 * f.horizontal_rms_m,
        "naive {} vs fused {}",
        n.horizontal_rms_m,
        f.horizontal_rms_m
    );
    let land = &r.fused.by_phase["land"];
    assert!(
        land.horizontal_rms_m < 0.08 && land.height_above_pad_rms_m.unwrap() < 0.05,
        "{land:?}"
    );
    let fault = |name: &str| r.fused.by_fault[name];
    assert!(
        fault("uav-rtk-outage").horizontal_max_m < 2.0,
        "{:?}",
        fault("uav-rtk-outage")
    );
    assert!(
        fault("uav-rtk-float").horizontal_rms_m < 0.4,
        "{:?}",
        fault("uav-rtk-float")
    );
    // The baro drifts 2 m; RTK fixed keeps the height.
    assert!(
        fault("uav-baro-drift").vertical_max_m < 0.3,
        "{:?}",
        fault("uav-baro-drift")
    );
    assert!(r.naive.by_fault["uav-baro-drift"].vertical_max_m > 0.8);
    // The EKF reset jumps the flight controller by 1 m; the estimate does not follow.
    assert!(
        fault("uav-fc-reset").horizontal_max_m < f.horizontal_max_m + 0.1,
        "{:?}",
        fault("uav-fc-reset")
    );
}

/// The UAV states the pilot was given against the truth, tick by tick, from a flight log.
fn inputs_against_truth(source: &str) -> (usize, usize) {
    use alight_log::messages::{InputMsg, TruthMsg};
    use alight_log::{FlightLog, Topic};
    let mut s = Scenario::load("mbzirc2017").unwrap();
    s.estimator.uav.source = match source {
        "truth" => alight_estimation::uav_state::UavStateSource::Truth,
        "fc" => alight_estimation::uav_state::UavStateSource::Fc,
        _ => alight_estimation::uav_state::UavStateSource::Fused,
    };
    s.arena.duration_s = 10.0;
    let dir = std::env::temp_dir().join(format!("alight-uav-source-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{source}.mcap"));
    let opts = alight_harness::TrialOptions::default();
    let (report, _) =
        alight_harness::run_trial_recorded(&s, 3, &opts, &path, Default::default()).unwrap();
    assert_eq!(report.uav_state_source, source);
    let log = FlightLog::open(&path).unwrap();
    let inputs: Vec<InputMsg> = log.decode(Topic::Input).unwrap();
    let truths: Vec<TruthMsg> = log.decode(Topic::Truth).unwrap();
    let same = inputs
        .iter()
        .zip(&truths)
        .filter(|(i, t)| i.uav == t.uav)
        .count();
    (same, inputs.len())
}

#[test]
fn truth_reaches_the_pilot_only_when_asked_for() {
    let (same, n) = inputs_against_truth("fused");
    // Before the flight controller's first message (20 ms) the UAV is at rest where it starts.
    assert!(
        same <= 3,
        "{same} of {n} ticks gave the pilot the true state"
    );
    let (same, n) = inputs_against_truth("fc");
    assert!(same <= 3, "{same} of {n}");
    let (same, n) = inputs_against_truth("truth");
    assert_eq!(same, n);
}
