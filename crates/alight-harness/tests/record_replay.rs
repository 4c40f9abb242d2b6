//! Flight logs: a recorded trial replays into the stack bit for bit (both cameras, the mission
//! and the task pilots); recording does not change the trial; a changed stack diverges and says
//! where; a log cut anywhere replays up to its last complete chunk; damage is an error.
#![allow(clippy::unwrap_used)]

use alight_harness::replay::replay;
use alight_harness::{run_trial, run_trial_recorded, RecordOptions, Scenario, TrialOptions};
use alight_log::{FlightLog, Topic};
use std::path::PathBuf;

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("alight-record-replay-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Record (name, seed) with `edit`, check the report is the unrecorded one's, replay it.
fn record_and_replay(
    name: &str,
    seed: u64,
    options: RecordOptions,
    edit: impl FnOnce(&mut Scenario),
) -> (FlightLog, alight_harness::replay::ReplayReport, PathBuf) {
    let mut scenario = Scenario::load(name).unwrap();
    edit(&mut scenario);
    let path = temp(&format!("{name}-{seed}.mcap"));
    let opts = TrialOptions::default();
    let (plain, _) = run_trial(&scenario, seed, &opts).unwrap();
    let (recorded, _) = run_trial_recorded(&scenario, seed, &opts, &path, options).unwrap();
    assert_eq!(plain.outcome, recorded.outcome, "{name} {seed}");
    assert_eq!(
        plain.sim_time_s.to_bits(),
        recorded.sim_time_s.to_bits(),
        "recording changed the trial"
    );
    assert_eq!(
        plain.metrics, recorded.metrics,
        "recording changed the trial"
    );
    let log = FlightLog::open(&path).unwrap();
    assert!(log.truncated.is_none(), "{:?}", log.truncated);
    let report = replay(&log, None).unwrap();
    let ticks = (recorded.sim_time_s / 0.01).floor() as u64;
    assert!(
        report.ticks + 1 >= ticks && report.ticks <= ticks + 1,
        "{name}: replayed {} ticks of a {} s trial",
        report.ticks,
        recorded.sim_time_s
    );
    (log, report, path)
}

#[test]
fn missions_replay_bit_for_bit_on_the_stand_in() {
    for seed in [1, 2, 3] {
        let (log, r, _) = record_and_replay("mbzirc2017", seed, RecordOptions::default(), |_| {});
        assert!(r.identical, "seed {seed}: {r:?}");
        assert!(
            r.predictions_compared > 10 && r.horizons_compared > 100,
            "{r:?}"
        );
        assert_eq!(log.meta("seed").unwrap(), seed.to_string());
        // Detections went in: the replay fed the estimator what it was fed.
        assert!(log
            .on("/alight/input")
            .any(|m| !String::from_utf8_lossy(&m.data).contains("\"detections\":[]")));
        for topic in ["/world/truth", "/tf", "/scene", "/log", "/world/contact"] {
            assert!(
                log.channel(topic).is_some_and(|c| c.messages > 0),
                "{topic}"
            );
        }
    }
}

#[test]
fn every_tick_predictions_and_horizons_replay_too() {
    let options = RecordOptions {
        every_tick: true,
        images: false,
    };
    let (_, r, _) = record_and_replay("mbzirc2017-wind", 4, options, |_| {});
    assert!(r.identical, "{r:?}");
    assert!(r.horizons_compared + 2 >= r.ticks, "{r:?}");
}

#[test]
fn task_pilots_replay_bit_for_bit() {
    let (_, r, _) = record_and_replay("hover", 1, RecordOptions::default(), |_| {});
    assert!(r.identical, "hover: {r:?}");
    let (_, r, _) = record_and_replay("step", 1, RecordOptions::default(), |_| {});
    assert!(r.identical, "step: {r:?}");
    let (_, r, _) = record_and_replay("follow", 2, RecordOptions::default(), |s| {
        s.follow.laps = 0.3
    });
    assert!(r.identical, "follow (truth): {r:?}");
    let (_, r, _) = record_and_replay("follow-estimated", 2, RecordOptions::default(), |s| {
        s.follow.laps = 0.3
    });
    assert!(r.identical, "follow (estimated): {r:?}");
    assert!(r.predictions_compared > 10, "{r:?}");
}

#[test]
fn a_rendered_mission_replays_bit_for_bit_with_its_images() {
    let options = RecordOptions {
        every_tick: false,
        images: true,
    };
    let (log, r, _) = record_and_replay("mbzirc2017", 5, options, |s| {
        s.vision.source = alight_sim::sensors::CameraSource::Rendered;
        s.arena.duration_s = 12.0;
    });
    assert!(r.identical, "{r:?}");
    assert_eq!(log.meta("camera").unwrap(), "rendered");
    let images = log.channel("/camera/image").unwrap();
    assert!(images.messages > 100, "{} frames", images.messages);
    assert_eq!(images.schema_name, "foxglove.CompressedImage");
}

#[test]
fn a_changed_stack_diverges_and_says_where() {
    let (log, r, _) = record_and_replay("mbzirc2017", 6, RecordOptions::default(), |_| {});
    assert!(r.identical);
    let mut stack = alight_harness::replay::LoggedRun::of(&log).unwrap().stack;
    stack.controller.position_gain_vertical *= 1.2;
    let changed = replay(&log, Some(&stack)).unwrap();
    assert!(!changed.identical);
    assert!(!changed.logged_stack);
    let first = changed.first_divergence_tick.unwrap();
    assert!(first < 200, "diverged late: tick {first}");
    assert!(
        changed.max_abs_diff["command.thrust_n"] > 0.0,
        "{changed:?}"
    );
    assert!(
        changed.mismatched_ticks["command.q_wb.x"] > 0,
        "{changed:?}"
    );
}

#[test]
fn the_uav_state_estimator_is_replayed_from_the_raw_sensors() {
    let (log, r, _) = record_and_replay("uav-rtk-outage", 8, RecordOptions::default(), |_| {});
    assert!(r.identical, "{r:?}");
    assert_eq!(r.max_abs_diff["uav.p_w"], 0.0, "{r:?}");
    // A changed estimator gives the pilot another state: replay shows where.
    let mut stack = alight_harness::replay::LoggedRun::of(&log).unwrap().stack;
    stack.estimator.uav.slew_rate_mps = 0.05;
    let changed = replay(&log, Some(&stack)).unwrap();
    assert!(!changed.identical);
    assert!(changed.mismatched_ticks["uav.p_w"] > 0, "{changed:?}");
}

#[test]
fn a_log_cut_anywhere_replays_to_its_last_complete_chunk() {
    let (log, whole, path) = record_and_replay("mbzirc2017", 7, RecordOptions::default(), |_| {});
    let bytes = std::fs::read(&path).unwrap();
    let inputs = log.channel("/alight/input").unwrap().messages;
    let mut previous = 0;
    for k in 1..24 {
        let cut = bytes.len() * k / 24;
        let part = FlightLog::read(&bytes[..cut]).unwrap();
        assert!(part.truncated.is_some(), "cut at {cut} not reported");
        let r = replay(&part, None).unwrap();
        assert!(r.identical, "cut at {cut}: {r:?}");
        assert!(r.truncated);
        assert!(
            r.ticks <= whole.ticks && r.ticks >= previous,
            "cut at {cut}: {} ticks",
            r.ticks
        );
        previous = r.ticks;
        // Whole chunks of at most 1 s: at most ~100 ticks (plus one tick's messages) are lost
        // behind the cut; the messages before it are all there.
        let kept = part.channel("/alight/input").map_or(0, |c| c.messages);
        assert!(kept <= inputs);
    }
    assert!(previous > whole.ticks / 2);
}

#[test]
fn damaged_and_foreign_files_are_clear_errors() {
    let (_, _, path) = record_and_replay("hover", 3, RecordOptions::default(), |_| {});
    let mut bytes = std::fs::read(&path).unwrap();
    let at = bytes.len() / 2;
    for b in &mut bytes[at..at + 16] {
        *b ^= 0xA5;
    }
    let err = FlightLog::read(&bytes).unwrap_err().to_string();
    assert!(err.contains("damaged log"), "{err}");
    let err = FlightLog::read(b"{\"not\": \"mcap\"}")
        .unwrap_err()
        .to_string();
    assert!(err.contains("not an MCAP file"), "{err}");
    let err = FlightLog::open(&temp("missing.mcap"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("missing.mcap"), "{err}");
    // A log without the metadata replay needs.
    let empty = FlightLog::read(&bytes[..8]).unwrap();
    let err = replay(&empty, None).unwrap_err().to_string();
    assert!(err.contains("metadata"), "{err}");
    let _ = Topic::ALL;
}
