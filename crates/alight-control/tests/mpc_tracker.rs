//! Closed-loop and property tests of the MPC tracker's public API.
#![allow(clippy::unwrap_used, clippy::needless_range_loop, missing_docs)]

use alight_control::mpc::{
    AxisBounds, AxisSolveStatus, MpcConfig, MpcError, MpcJerkWeighting, MpcSetpoint, MpcSolverKind,
    MpcTracker, PositioningSetpoint, HORIZON_LEN,
};
use alight_msgs::{Reference, Vec3};
use proptest::prelude::*;

fn tracker(solver: MpcSolverKind) -> MpcTracker {
    MpcTracker::new(&MpcConfig {
        solver,
        ..MpcConfig::default()
    })
    .unwrap()
}

/// Largest bound violation of (v, a) on one axis, absolute.
fn violation(v: f64, a: f64, b: &AxisBounds) -> f64 {
    [v - b.v_max, b.v_min - v, a - b.a_max, b.a_min - a]
        .into_iter()
        .fold(0.0, f64::max)
}

/// Largest violation of the reference against the bounds, relative to the violated bound.
fn relative_violation(r: &Reference, bounds: &[AxisBounds; 3]) -> f64 {
    let mut worst: f64 = 0.0;
    for (axis, b) in bounds.iter().enumerate() {
        let (v, a) = (r.v_w[axis], r.a_w[axis]);
        worst = worst
            .max((v - b.v_max) / b.v_max)
            .max((b.v_min - v) / -b.v_min)
            .max((a - b.a_max) / b.a_max)
            .max((b.a_min - a) / -b.a_min);
    }
    worst
}

/// Run a positioning move; returns (max relative violation, max absolute violation, final ref).
fn run_positioning(t: &mut MpcTracker, target: Vec3, steps: usize) -> (f64, f64, Reference) {
    let bounds = [*t.bounds(0), *t.bounds(1), *t.bounds(2)];
    let (mut rel, mut abs): (f64, f64) = (0.0, 0.0);
    let mut r = t.reference();
    for _ in 0..steps {
        r = t.update_positioning(target, 0.0);
        rel = rel.max(relative_violation(&r, &bounds));
        for (axis, b) in bounds.iter().enumerate() {
            abs = abs.max(violation(r.v_w[axis], r.a_w[axis], b));
        }
        assert!(r
            .p_w
            .iter()
            .chain(r.v_w.iter())
            .chain(r.a_w.iter())
            .all(|c| c.is_finite()));
    }
    (rel, abs, r)
}

#[test]
fn horizon_offsets_are_the_prediction_times() {
    let o = MpcTracker::horizon_offsets();
    assert_eq!(o.len(), HORIZON_LEN);
    assert!(
        (o[0] - 0.01).abs() < 1e-15 && (o[1] - 0.21).abs() < 1e-15 && (o[2] - 0.41).abs() < 1e-15
    );
    assert!((o[39] - 7.81).abs() < 1e-12);
}

#[test]
fn exact_30m_move_on_x_respects_bounds_and_arrives() {
    let mut t = tracker(MpcSolverKind::Exact);
    let (rel, abs, r) = run_positioning(&mut t, Vec3::new(30.0, 0.0, 0.0), 2000);
    let s = t.stats();
    println!(
        "exact 30 m: max violation {abs:.2e} ({rel:.2e} rel), final x {:.4}, v {:.2e}; \
         iterations mean {:.2} max {}, fallbacks {}/{}",
        r.p_w.x,
        r.v_w.x,
        s.total_iterations as f64 / (3.0 * s.updates as f64),
        s.max_iterations,
        s.relaxed_fallbacks,
        s.sequential_fallbacks
    );
    assert!(abs <= 1e-6, "violation {abs}");
    assert!((r.p_w.x - 30.0).abs() < 1e-2 && r.v_w.norm() < 1e-2);
    assert_eq!(s.sequential_fallbacks, 0);
}

#[test]
fn exact_move_reaches_the_speed_bound() {
    // With the literal step setpoint the move saturates the speed bound exactly.
    let mut t = MpcTracker::new(&MpcConfig {
        positioning_setpoint: PositioningSetpoint::Step,
        ..MpcConfig::default()
    })
    .unwrap();
    let mut v_peak: f64 = 0.0;
    for _ in 0..800 {
        v_peak = v_peak.max(t.update_positioning(Vec3::new(30.0, 0.0, 0.0), 0.0).v_w.x);
    }
    println!("exact 30 m: peak speed {v_peak:.4} m/s");
    assert!(
        v_peak > 6.9,
        "the move should saturate the speed bound, peak {v_peak}"
    );
}

#[test]
fn exact_10m_climb_and_descent_respect_asymmetric_bounds() {
    let mut t = tracker(MpcSolverKind::Exact);
    let (_, abs_up, r) = run_positioning(&mut t, Vec3::new(0.0, 0.0, 10.0), 1500);
    assert!((r.p_w.z - 10.0).abs() < 1e-3);
    let mut v_min: f64 = 0.0;
    let mut abs_down: f64 = 0.0;
    let b = *t.bounds(2);
    for _ in 0..2000 {
        let r = t.update_positioning(Vec3::new(0.0, 0.0, 0.0), 0.0);
        v_min = v_min.min(r.v_w.z);
        abs_down = abs_down.max(violation(r.v_w.z, r.a_w.z, &b));
    }
    println!(
        "exact z: climb violation {abs_up:.2e}, descent violation {abs_down:.2e}, min v {v_min:.4}"
    );
    assert!(abs_up <= 1e-6 && abs_down <= 1e-6);
    assert!(v_min < -0.99, "descent should reach the 1 m/s bound");
    assert!(t.reference().p_w.z.abs() < 1e-3);
}

#[test]
fn sequential_30m_move_violation_is_measured_and_bounded() {
    let mut t = tracker(MpcSolverKind::Sequential);
    let (rel, abs, r) = run_positioning(&mut t, Vec3::new(30.0, 0.0, 0.0), 2000);
    println!(
        "sequential 30 m: max bound violation {abs:.4} (absolute), {:.2} % of the bound; final x {:.4}",
        100.0 * rel,
        r.p_w.x
    );
    assert!(rel < 0.25, "sequential violation {:.1} %", 100.0 * rel);
    assert!((r.p_w.x - 30.0).abs() < 5e-2);
    let mut t = tracker(MpcSolverKind::Sequential);
    let (rel_z, _, _) = run_positioning(&mut t, Vec3::new(0.0, 0.0, 10.0), 1500);
    let (rel_zd, _, _) = run_positioning(&mut t, Vec3::new(0.0, 0.0, 0.0), 2000);
    println!(
        "sequential z: climb {:.2} %, descent {:.2} % of the bound",
        100.0 * rel_z,
        100.0 * rel_zd
    );
}

#[test]
fn infeasible_corner_start_falls_back_without_panic() {
    let mut t = tracker(MpcSolverKind::Exact);
    // On the corner and beyond it: v past its bound while a still pushes outward.
    t.reset(&Reference {
        p_w: Vec3::zeros(),
        v_w: Vec3::new(7.5, -7.0, -1.2),
        a_w: Vec3::new(1.65, -1.65, -2.0),
        j_w: Vec3::zeros(),
        heading: 0.0,
        heading_rate: 0.0,
    });
    let mut statuses = Vec::new();
    for _ in 0..300 {
        let r = t.update_positioning(Vec3::new(100.0, -100.0, -50.0), 0.0);
        assert!(r
            .p_w
            .iter()
            .chain(r.v_w.iter())
            .chain(r.a_w.iter())
            .all(|c| c.is_finite()));
        statuses.push(t.last_solution().status);
    }
    let s = t.stats();
    println!(
        "corner start: relaxed fallbacks {}, sequential fallbacks {}",
        s.relaxed_fallbacks, s.sequential_fallbacks
    );
    assert!(s.relaxed_fallbacks + s.sequential_fallbacks > 0);
    // It recovers: the last solves are optimal and the state is back inside the bounds.
    assert!(statuses
        .last()
        .unwrap()
        .iter()
        .all(|&st| st == AxisSolveStatus::Optimal));
    let r = t.reference();
    for axis in 0..3 {
        assert!(violation(r.v_w[axis], r.a_w[axis], t.bounds(axis)) <= 1e-6);
    }
}

#[test]
fn exact_corner_state_on_the_bound_is_handled() {
    let mut t = tracker(MpcSolverKind::Exact);
    t.reset(&Reference {
        p_w: Vec3::zeros(),
        v_w: Vec3::new(7.0, 0.0, 2.0),
        a_w: Vec3::new(1.65, 0.0, 1.0),
        j_w: Vec3::zeros(),
        heading: 0.0,
        heading_rate: 0.0,
    });
    for _ in 0..100 {
        let r = t.update_positioning(Vec3::new(100.0, 0.0, 50.0), 0.0);
        assert!(r.v_w.iter().chain(r.a_w.iter()).all(|c| c.is_finite()));
    }
    let r = t.reference();
    assert!(violation(r.v_w.x, r.a_w.x, t.bounds(0)) <= 1e-6);
    println!("on-corner start: fallbacks {:?}", t.stats());
}

#[test]
fn following_a_car_on_a_curve_tracks_and_respects_bounds() {
    // Car at 4.2 m/s on a circle of radius 12 m (centripetal 1.47 m/s², inside the bound).
    let (speed, radius) = (4.2, 12.0);
    let omega = speed / radius;
    let car = |t: f64| {
        let th = omega * t;
        (
            Vec3::new(radius * th.cos(), radius * th.sin(), 3.0),
            Vec3::new(-speed * th.sin(), speed * th.cos(), 0.0),
            Vec3::new(-speed * omega * th.cos(), -speed * omega * th.sin(), 0.0),
        )
    };
    let mut t = tracker(MpcSolverKind::Exact);
    t.reset(&Reference::hold(Vec3::new(radius - 8.0, -6.0, 1.0), 0.0));
    let offsets = MpcTracker::horizon_offsets();
    let bounds = [*t.bounds(0), *t.bounds(1), *t.bounds(2)];
    let mut worst: f64 = 0.0;
    let mut err = 0.0;
    for i in 0..3000 {
        let now = i as f64 * 0.01;
        let mut sp = MpcSetpoint::hold(Vec3::zeros(), 0.0);
        for (k, o) in offsets.iter().enumerate() {
            let (p, v, a) = car(now + o);
            sp.p_w[k] = p;
            sp.v_w[k] = v;
            sp.a_w[k] = a;
        }
        let r = t.update_following(&sp);
        for (axis, b) in bounds.iter().enumerate() {
            worst = worst.max(violation(r.v_w[axis], r.a_w[axis], b));
        }
        err = (r.p_w - car(now + 0.01).0).norm();
    }
    println!(
        "following: final position error {err:.4} m, max violation {worst:.2e}, stats {:?}",
        t.stats()
    );
    assert!(worst <= 1e-6);
    assert!(err < 0.05, "tracking error {err}");
}

#[test]
fn hessian_check_accepts_default_and_rejects_huge_cross_weight() {
    MpcTracker::new(&MpcConfig::default()).unwrap();
    let bad = MpcConfig {
        velocity_acceleration_weight: 1e7,
        ..MpcConfig::default()
    };
    let Err(err) = MpcTracker::new(&bad) else {
        panic!("a cross weight of 1e7 must be rejected")
    };
    assert!(matches!(err, MpcError::HessianNotPositiveDefinite { .. }));
    let msg = err.to_string();
    assert!(
        msg.contains("mpc.velocity_acceleration_weight=10000000"),
        "{msg}"
    );
    assert!(bad.validate().is_err());
    // The paper-literal per-step jerk weighting is PD as well (it is rejected for its closed loop,
    // not its Hessian).
    let literal = MpcConfig {
        jerk_weighting: MpcJerkWeighting::PerStep,
        ..MpcConfig::default()
    };
    MpcTracker::new(&literal).unwrap();
    // Out of range: named, with the value.
    for (cfg, key) in [
        (
            MpcConfig {
                velocity_acceleration_weight: -1.0,
                ..MpcConfig::default()
            },
            "mpc.velocity_acceleration_weight",
        ),
        (
            MpcConfig {
                position_weight: -5.0,
                ..MpcConfig::default()
            },
            "mpc.position_weight",
        ),
        (
            MpcConfig {
                horizontal_max_speed_mps: 1e9,
                ..MpcConfig::default()
            },
            "mpc.horizontal_max_speed_mps",
        ),
    ] {
        let msg = cfg.validate().expect_err(key).to_string();
        assert!(msg.contains(key), "{msg}");
    }
}

#[test]
fn per_step_jerk_weighting_oscillates_in_closed_loop() {
    // Documents why TimeScaled is the default: with P on the 0.01 s step as on the 0.2 s steps,
    // the 30 m move overshoots and still oscillates after 20 s; time-scaled it has settled.
    let mut worst = [0.0f64; 2];
    for (i, w) in [MpcJerkWeighting::PerStep, MpcJerkWeighting::TimeScaled]
        .into_iter()
        .enumerate()
    {
        let mut t = MpcTracker::new(&MpcConfig {
            jerk_weighting: w,
            positioning_setpoint: PositioningSetpoint::Step,
            ..MpcConfig::default()
        })
        .unwrap();
        for step in 0..2000 {
            let r = t.update_positioning(Vec3::new(30.0, 0.0, 0.0), 0.0);
            if step >= 1500 {
                worst[i] = worst[i].max((r.p_w.x - 30.0).abs());
            }
        }
    }
    println!(
        "|x − 30| over 15–20 s: per-step {:.3} m, time-scaled {:.2e} m",
        worst[0], worst[1]
    );
    assert!(worst[0] > 1.0 && worst[1] < 1e-2);
}

#[test]
fn config_rejects_bad_fields_and_round_trips() {
    let c = MpcConfig {
        max_descent_accel_mps2: 0.0,
        ..MpcConfig::default()
    };
    assert_eq!(
        c.validate().unwrap_err().to_string(),
        "mpc.max_descent_accel_mps2 must be in (0, 50], got 0"
    );
    assert!(MpcTracker::new(&c).is_err());
    let json = r#"{"solver": "sequential", "horizontal_max_speed_mps": 5.0}"#;
    let c: MpcConfig = serde_json::from_str(json).unwrap();
    assert_eq!(c.solver, MpcSolverKind::Sequential);
    assert_eq!(c.horizontal_max_speed_mps, 5.0);
    assert_eq!(c.jerk_weight, MpcConfig::default().jerk_weight);
    // Every field survives a round trip; unknown and ill-typed fields are errors that name them.
    let custom = MpcConfig {
        solver: MpcSolverKind::Sequential,
        horizontal_max_accel_mps2: 2.5,
        ..MpcConfig::default()
    };
    let back: MpcConfig = serde_json::from_str(&serde_json::to_string(&custom).unwrap()).unwrap();
    assert_eq!(back, custom);
    let e = serde_json::from_str::<MpcConfig>(r#"{"jerk_weigth": 1.0}"#).unwrap_err();
    assert!(e.to_string().contains("jerk_weigth"), "{e}");
    let e = serde_json::from_str::<MpcConfig>(r#"{"solver": "fast"}"#).unwrap_err();
    assert!(e.to_string().contains("fast"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: Some(Box::new(proptest::test_runner::FileFailurePersistence::SourceParallel("proptest-regressions"))), rng_algorithm: proptest::test_runner::RngAlgorithm::ChaCha, rng_seed: proptest::test_runner::RngSeed::Fixed(0x7ac_0001), ..ProptestConfig::default() })]

    /// Exact mode: every predicted state of x_1..x_40 respects the bounds, from random states
    /// within the bounds toward random far setpoints.
    #[test]
    fn exact_prediction_respects_every_bound(
        v in prop::array::uniform3(-0.98..0.98f64),
        a in prop::array::uniform3(-0.98..0.98f64),
        target in prop::array::uniform3(-80.0..80.0f64),
        vt in prop::array::uniform3(-10.0..10.0f64),
    ) {
        let mut t = tracker(MpcSolverKind::Exact);
        let b = [*t.bounds(0), *t.bounds(1), *t.bounds(2)];
        let s = |f: f64, lo: f64, hi: f64| if f >= 0.0 { f * hi } else { -f * lo };
        let v_w = Vec3::from_fn(|i, _| s(v[i], b[i].v_min, b[i].v_max));
        let a_w = Vec3::from_fn(|i, _| s(a[i], b[i].a_min, b[i].a_max));
        t.reset(&Reference { p_w: Vec3::zeros(), v_w, a_w, j_w: Vec3::zeros(), heading: 0.0, heading_rate: 0.0 });
        let offsets = MpcTracker::horizon_offsets();
        let mut sp = MpcSetpoint::hold(Vec3::from(target), 0.0);
        for (k, o) in offsets.iter().enumerate() {
            sp.v_w[k] = Vec3::from(vt);
            sp.p_w[k] += Vec3::from(vt) * *o;
        }
        t.update_following(&sp);
        let sol = t.last_solution();
        for axis in 0..3 {
            // A random start may be a corner that only the relaxed problem can leave; the
            // constraints from x_2 on hold in every case.
            let from = if sol.status[axis] == AxisSolveStatus::Optimal { 0 } else { 1 };
            prop_assert!(sol.status[axis] != AxisSolveStatus::SequentialFallback);
            for k in from..HORIZON_LEN {
                let x = sol.predicted_state(axis, k);
                prop_assert!(violation(x[1], x[2], &b[axis]) <= 1e-6, "axis {} k {} state {:?}", axis, k, x);
            }
        }
    }
}

#[test]
fn profile_positioning_barely_overshoots_in_either_solver() {
    // The default positioning setpoint (time-optimal profile) against the literal step setpoint.
    for solver in [MpcSolverKind::Exact, MpcSolverKind::Sequential] {
        let mut overshoot = [0.0f64; 2];
        for (i, positioning_setpoint) in [PositioningSetpoint::Profile, PositioningSetpoint::Step]
            .into_iter()
            .enumerate()
        {
            let mut t = MpcTracker::new(&MpcConfig {
                solver,
                positioning_setpoint,
                ..MpcConfig::default()
            })
            .unwrap();
            for _ in 0..2000 {
                let r = t.update_positioning(Vec3::new(30.0, 0.0, 0.0), 0.0);
                overshoot[i] = overshoot[i].max(r.p_w.x - 30.0);
            }
            assert!((t.reference().p_w.x - 30.0).abs() < 1e-2);
        }
        println!(
            "{solver:?}: overshoot with profile {:.3} m, with step {:.3} m",
            overshoot[0], overshoot[1]
        );
        assert!(overshoot[0] < 0.15 && overshoot[1] > 1.0, "{overshoot:?}");
    }
}
