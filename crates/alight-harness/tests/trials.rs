//! Closed-loop trials: determinism and the behaviour the flight foundation promises, with safe
//! margins on the targets (the measured figures are in docs/results.md).
#![allow(clippy::unwrap_used)]

use alight_control::mpc::MpcSolverKind;
use alight_harness::{Scenario, Trial, TrialReport};

fn run(name: &str, seed: u64, edit: impl FnOnce(&mut Scenario)) -> TrialReport {
    let mut scenario = Scenario::load(name).unwrap();
    edit(&mut scenario);
    Trial::new(&scenario, seed).unwrap().run().0
}

fn metric(r: &TrialReport, key: &str) -> f64 {
    r.metrics[key].unwrap_or_else(|| panic!("{key} undefined in {r:?}"))
}

#[test]
fn same_scenario_and_seed_give_bit_identical_metrics() {
    let shorten = |s: &mut Scenario| s.follow.laps = 0.3;
    let a = run("follow-wind", 11, shorten);
    let b = run("follow-wind", 11, shorten);
    assert_eq!(serde_json_like(&a), serde_json_like(&b));
    for (k, v) in &a.metrics {
        assert_eq!(v.map(f64::to_bits), b.metrics[k].map(f64::to_bits), "{k}");
    }
    let c = run("follow-wind", 12, shorten);
    assert_ne!(a.metrics, c.metrics, "another seed gives another trial");
}

fn serde_json_like(r: &TrialReport) -> String {
    format!("{:?}", r.metrics)
}

#[test]
fn follow_tracks_the_car_precisely() {
    let r = run("follow", 5, |_| {});
    assert!(metric(&r, "follow_rms_error_m") < 0.15, "{r:?}");
    assert!(metric(&r, "follow_max_error_m") < 0.45, "{r:?}");
}

#[test]
fn follow_in_wind_stays_close() {
    let r = run("follow-wind", 6, |s| s.follow.laps = 1.0);
    assert!(metric(&r, "follow_rms_error_m") < 0.3, "{r:?}");
}

#[test]
fn hover_holds_in_strong_wind() {
    let r = run("hover", 2, |s| s.hover.duration_s = 40.0);
    assert!(metric(&r, "rms_error_m") < 0.08, "{r:?}");
}

#[test]
fn step_respects_the_limits_with_the_exact_solver() {
    let r = run("step", 1, |s| s.mpc.solver = MpcSolverKind::Exact);
    assert!(metric(&r, "max_speed_ratio") <= 1.0 + 1e-6, "{r:?}");
    assert!(metric(&r, "max_accel_ratio") <= 1.0 + 1e-6, "{r:?}");
    // The move is fast: most of the 7 m/s limit is used, and it settles.
    assert!(metric(&r, "max_speed_mps") > 5.5, "{r:?}");
    assert!(metric(&r, "settle_time_s") < 12.0, "{r:?}");
    assert!(metric(&r, "overshoot_m") < 0.3, "{r:?}");
}

#[test]
fn step_with_the_sequential_solver_stays_near_the_limits() {
    let r = run("step", 1, |s| s.mpc.solver = MpcSolverKind::Sequential);
    assert!(metric(&r, "max_speed_ratio") < 1.25, "{r:?}");
    assert!(metric(&r, "max_accel_ratio") < 1.15, "{r:?}");
    assert!(metric(&r, "settle_time_s") < 15.0, "{r:?}");
}

#[test]
fn follow_estimated_tracks_the_car_from_detections() {
    let r = run("follow-estimated", 8, |s| s.follow.laps = 1.0);
    assert!(metric(&r, "follow_rms_error_m") < 0.3, "{r:?}");
    assert!(metric(&r, "false_positive_max_shift_m") < 0.2, "{r:?}");
    assert_eq!(metric(&r, "false_positives_accepted"), 0.0, "{r:?}");
    assert!(metric(&r, "detections_accepted") > 1000.0, "{r:?}");
}

#[test]
fn eval_estimation_ranks_the_variants_as_the_paper_found() {
    use alight_harness::eval_estimation::evaluate_estimation;
    let mut scenario = Scenario::load("follow").unwrap();
    scenario.follow.laps = 1.0;
    let report = evaluate_estimation(&scenario, 1, 3, &[8.0]).unwrap();
    let turns = |v: &str, h: &str| report.variants[v].prediction_error_m.turns[h].unwrap();
    for h in ["1", "2", "4", "8"] {
        assert!(turns("ukf", h) < turns("lkf", h), "horizon {h}: {report:?}");
        assert!(
            turns("ukf+curvature+snap", h) < turns("ukf", h),
            "horizon {h}: {report:?}"
        );
    }
    assert!(report.variants["ukf"].position_rms_m.unwrap() < 0.1);
    // Deterministic: the same evaluation again gives the same figures.
    assert_eq!(
        report,
        evaluate_estimation(&scenario, 1, 3, &[8.0]).unwrap()
    );
}

#[test]
fn eval_vision_detects_and_localizes_rendered_patterns() {
    // 500 frames of the eval's mix (seed 3): its documented figures (docs/results.md: 99.3 %
    // full view at 1.5–10 m, ≤ 0.6 false positives per 1000 frames, 0.13 % localization error)
    // with margins for the sample's size.
    let r = alight_harness::eval_vision::evaluate_vision(500, 3).unwrap();
    assert_eq!(r.frames, 500);
    println!(
        "recall {:?}, fp/1000 {}, localization {:?}",
        r.recall_full_view, r.false_positives_per_1000_frames, r.localization_error_rel
    );
    assert!(r.recall_full_view.unwrap() >= 0.96, "{r:?}");
    assert!(r.false_positives_per_1000_frames <= 4.0, "{r:?}");
    assert!(r.localization_error_rel.median.unwrap() < 0.004, "{r:?}");
    assert_eq!(r.by_height.len(), 7);
    // The outside sets' classes: every full-view frame in one ring-size bin, rings ≥ 30 px found.
    let full = r.by_view.iter().find(|c| c.class == "full").unwrap();
    let binned: u64 = r.by_minor_axis_px.iter().map(|c| c.frames).sum();
    assert_eq!(binned, full.frames);
    let big = r
        .by_minor_axis_px
        .iter()
        .find(|c| c.class == "30-60")
        .unwrap();
    assert!(big.recall.unwrap() >= 0.95, "{r:?}");
}

#[test]
fn eval_vision_with_parallel_rendering_sees_the_same_frames() {
    use alight_harness::eval_vision::{evaluate_vision_on, TimeQuantiles};
    let camera = alight_vision::FisheyeCamera::default();
    let run = |parallel: bool| {
        let mut frames = Vec::new();
        let mut report = evaluate_vision_on(30, 5, &camera, parallel, |rec, image| {
            let sum = image.iter().enumerate().fold(0u64, |h, (i, &b)| {
                h.wrapping_mul(31).wrapping_add(b as u64 ^ i as u64)
            });
            // The one field that is not a function of the seed: the render time.
            let rec = alight_harness::eval_vision::FrameRecord {
                render_ms: 0.0,
                ..rec.clone()
            };
            frames.push(format!("{rec:?} {sum}"));
        })
        .unwrap();
        // Only the timings may differ.
        for t in [&mut report.render_time_ms, &mut report.detect_time_ms] {
            *t = TimeQuantiles {
                median: None,
                p99: None,
            };
        }
        (format!("{report:?}"), frames)
    };
    let (serial, serial_frames) = run(false);
    let (parallel, parallel_frames) = run(true);
    assert_eq!(serial_frames.len(), 30);
    assert_eq!(serial_frames, parallel_frames);
    assert_eq!(serial, parallel);
}
