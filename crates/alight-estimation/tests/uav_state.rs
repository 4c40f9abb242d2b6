//! §7's UAV state estimator on synthetic sensor streams: a UAV flying a circle, the flight
//! controller drifting and rotated by its compass offset, RTK with an outage.
#![allow(clippy::unwrap_used)]

use alight_estimation::uav_state::{UavEstimator, UavEstimatorConfig, VerticalSources};
use alight_msgs::{FcOdometry, GnssFix, GpsFixType, Quat, Time, UavState, Vec3};

/// The true state at `t`: a 15 m circle at 5 m/s, 6 m up.
fn truth(t: f64) -> UavState {
    let w = 5.0 / 15.0;
    let mut s = UavState::at_rest(Vec3::new(15.0 * (w * t).cos(), 15.0 * (w * t).sin(), 6.0));
    s.v_w = Vec3::new(-5.0 * (w * t).sin(), 5.0 * (w * t).cos(), 0.0);
    s
}

struct Run {
    horizontal_rms: f64,
    vertical_rms: f64,
    velocity_rms: f64,
    max_step: f64,
    after_outage_max: f64,
    yaw_offset_deg: f64,
}

fn run(yaw_offset_deg: f64, outage: Option<(f64, f64)>, reset_at: Option<f64>) -> Run {
    let config = UavEstimatorConfig::default();
    let mut est = UavEstimator::new(&config, truth(0.0).p_w);
    let psi = yaw_offset_deg.to_radians();
    let frame = Quat::from_euler_angles(0.0, 0.0, psi);
    let origin = truth(0.0).p_w;
    let (mut sq_h, mut sq_v, mut sq_vel, mut n) = (0.0, 0.0, 0.0, 0);
    let mut last_p: Option<Vec3> = None;
    let (mut max_step, mut after_outage_max) = (0.0f64, 0.0f64);
    let mut reset_counter = 0u8;
    let mut yaw = 0.0;
    for k in 0..12_000 {
        let t = k as f64 * 0.01;
        let now = Time::from_millis(10 * k);
        let s = truth(t);
        // A deterministic drift: 1.5 m east over the run, 0.5 m in height.
        let mut drift = Vec3::new(1.5 * t / 120.0, 0.3 * (t / 30.0).sin(), 0.5 * t / 120.0);
        if reset_at.is_some_and(|r| t >= r) {
            drift.x += 1.0;
            reset_counter = 1;
        }
        let mut odometry = Vec::new();
        if k % 2 == 0 && k >= 2 {
            let tv = t - 0.02;
            let sv = truth(tv);
            odometry.push(FcOdometry {
                t: Time::from_millis(10 * k - 20),
                p_fc: frame * (sv.p_w - origin) + drift,
                v_fc: frame * sv.v_w + Vec3::new(0.05, -0.03, 0.0),
                q_fcb: frame * sv.q_wb,
                omega_b: Vec3::zeros(),
                reset_counter,
            });
        }
        let mut fixes = Vec::new();
        let in_outage = outage.is_some_and(|(a, b)| t >= a && t < b);
        if k % 10 == 5 && k >= 10 {
            let tm = t - 0.05;
            let sm = truth(tm);
            fixes.push(GnssFix {
                t: Time::from_millis(10 * k - 50),
                p_w: sm.p_w + sm.q_wb * Vec3::new(0.0, 0.0, 0.25),
                fix: if in_outage {
                    GpsFixType::NoFix
                } else {
                    GpsFixType::RtkFixed
                },
                sigma_m: [0.015, 0.025],
            });
        }
        let range = Some(s.p_w.z - 0.1);
        let e = est.update(
            now,
            &odometry,
            &fixes,
            range,
            &[],
            VerticalSources::default(),
        );
        let Some(e) = e else { continue };
        yaw = e.health.yaw_offset_rad.to_degrees();
        if let Some(p) = last_p {
            max_step = max_step.max((e.state.p_w - p).norm() - 0.05 - 0.001);
        }
        last_p = Some(e.state.p_w);
        if t > 20.0 {
            let d = e.state.p_w - s.p_w;
            sq_h += d.xy().norm_squared();
            sq_v += d.z * d.z;
            sq_vel += (e.state.v_w - s.v_w).norm_squared();
            n += 1;
            if let Some((_, b)) = outage {
                if t > b + 15.0 {
                    after_outage_max = after_outage_max.max(d.xy().norm());
                }
            }
        }
    }
    let n = n as f64;
    Run {
        horizontal_rms: (sq_h / n).sqrt(),
        vertical_rms: (sq_v / n).sqrt(),
        velocity_rms: (sq_vel / n).sqrt(),
        max_step,
        after_outage_max,
        yaw_offset_deg: yaw,
    }
}

#[test]
fn with_rtk_fixed_it_is_centimetre_accurate_through_the_compass_offset() {
    let r = run(3.0, None, None);
    assert!(
        r.horizontal_rms < 0.05,
        "horizontal RMS {}",
        r.horizontal_rms
    );
    assert!(r.vertical_rms < 0.05, "vertical RMS {}", r.vertical_rms);
    assert!(r.velocity_rms < 0.15, "velocity RMS {}", r.velocity_rms);
    assert!(
        (r.yaw_offset_deg - 3.0).abs() < 0.3,
        "compass offset {}°",
        r.yaw_offset_deg
    );
}

#[test]
fn through_an_outage_it_follows_the_flight_controller_and_reconverges_without_a_jump() {
    let r = run(3.0, Some((40.0, 70.0)), None);
    // Per tick the estimate moves by the UAV's own motion (5 cm) plus at most the slew step.
    assert!(r.max_step < 0.012, "a jump of {} m", r.max_step);
    assert!(
        r.after_outage_max < 0.08,
        "after the outage: {} m",
        r.after_outage_max
    );
    eprintln!(
        "outage: rms {:.4} m, max step {:.4} m",
        r.horizontal_rms, r.max_step
    );
}

#[test]
fn an_ekf_reset_does_not_move_the_estimate() {
    let r = run(0.0, None, Some(50.0));
    assert!(
        r.max_step < 0.012,
        "the reset jumped the estimate by {} m",
        r.max_step
    );
    assert!(
        r.horizontal_rms < 0.06,
        "horizontal RMS {}",
        r.horizontal_rms
    );
}

/// Hover 3 m above a pad 1.5 m up without RTK, the baro drifting 1 m over 40 s, the detector's
/// height at 30 Hz scaled by `vision_scale` (1: the truth); the worst height error over the
/// last 20 s and the vision source's health.
fn hover_on_vision(vision_scale: f64) -> (f64, alight_estimation::uav_state::SourceHealth) {
    use alight_estimation::uav_state::VisionHeight;
    let config = UavEstimatorConfig::default();
    let p = Vec3::new(2.0, 3.0, 4.5);
    let mut est = UavEstimator::new(&config, p);
    let sources = VerticalSources {
        rtk: true,
        rangefinder: false,
        vision: true,
    };
    let mut worst = 0.0f64;
    let mut last = None;
    for k in 0..4000 {
        let t = k as f64 * 0.01;
        let now = Time::from_millis(10 * k);
        let odometry = [FcOdometry {
            t: now,
            p_fc: Vec3::new(0.0, 0.0, t / 40.0),
            v_fc: Vec3::zeros(),
            q_fcb: Quat::identity(),
            omega_b: Vec3::zeros(),
            reset_counter: 0,
        }];
        let vision = [VisionHeight {
            t_capture: Time::from_millis(10 * k - 40),
            height_above_pad_m: 3.0 * vision_scale,
            pad_height_m: 1.5,
        }];
        let seen: &[VisionHeight] = if k % 3 == 0 && k > 4 { &vision } else { &[] };
        let e = est
            .update(now, &odometry, &[], None, seen, sources)
            .unwrap();
        if t > 20.0 {
            worst = worst.max((e.state.p_w.z - p.z).abs());
        }
        last = Some(e.health.vision);
    }
    (worst, last.unwrap())
}

#[test]
fn the_detectors_height_holds_the_height_against_a_drifting_baro() {
    let (worst, health) = hover_on_vision(1.0);
    assert!(
        worst < 0.05,
        "height error {worst} m with the vision height"
    );
    assert!(
        health.accepted > 1000 && health.suspensions == 0,
        "{health:?}"
    );
    // Without it the baro's metre of drift is the error.
    let (blind, _) = hover_on_vision(f64::NAN);
    assert!(blind > 0.4, "{blind}");
}

#[test]
fn a_vision_height_that_would_step_the_estimate_is_rejected() {
    // The inner ring taken for the outer: every height 1.67 × the truth (+2 m).
    let (worst, health) = hover_on_vision(1.0 / 0.6);
    assert!(health.accepted == 0, "{health:?}");
    assert!(health.gated > 100 && health.suspensions > 0, "{health:?}");
    // The height follows the baro alone: its drift, not a 2 m step.
    assert!(worst < 1.0, "{worst}");
}
