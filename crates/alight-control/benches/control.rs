//! Criterion benchmarks of alight-control.
//!
//! `mpc_iteration/{sequential,exact,clarabel}/{positioning,following}`: one full 3-axis MPC
//! iteration on problems where constraints are active (mid-way through a 30 m positioning move;
//! following a car at 4.2 m/s on a 10 m-radius curve from 6 m behind). The tracker state is
//! prepared outside the timed closure and each iteration starts from a fresh clone.
//! `clarabel` solves the same 33-variable QP (3 axes, 480 inequalities) with a new Clarabel solver
//! each iteration (it has no warm start).
#![allow(missing_docs, clippy::unwrap_used)]

use alight_control::mpc::{
    MpcConfig, MpcSetpoint, MpcSolverKind, MpcTracker, N_BLOCKS, N_CONSTRAINTS,
};
use alight_msgs::{Reference, Vec3};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SupportedConeT};
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use std::hint::black_box;

/// A positioning case: 30 m on x, 3 m climb, state taken 2.5 s into the move.
fn positioning_case(solver: MpcSolverKind) -> (MpcTracker, MpcSetpoint) {
    let mut t = MpcTracker::new(&MpcConfig {
        solver,
        ..MpcConfig::default()
    })
    .unwrap();
    let target = Vec3::new(30.0, 0.0, 3.0);
    for _ in 0..250 {
        t.update_positioning(target, 0.0);
    }
    (t, MpcSetpoint::hold(target, 0.0))
}

/// A following case: car at 4.2 m/s on a circle of radius 10 m (1.76 m/s² centripetal, above the
/// 1.65 m/s² bound), the UAV 6 m behind on the circle at rest, 1 m below.
fn following_case(solver: MpcSolverKind) -> (MpcTracker, MpcSetpoint) {
    let mut t = MpcTracker::new(&MpcConfig {
        solver,
        ..MpcConfig::default()
    })
    .unwrap();
    let (speed, radius) = (4.2, 10.0);
    let omega = speed / radius;
    let car = |time: f64| {
        let th = omega * time;
        (
            Vec3::new(radius * th.cos(), radius * th.sin(), 2.0),
            Vec3::new(-speed * th.sin(), speed * th.cos(), 0.0),
            Vec3::new(-speed * omega * th.cos(), -speed * omega * th.sin(), 0.0),
        )
    };
    let th0 = -6.0 / radius;
    t.reset(&Reference::hold(
        Vec3::new(radius * th0.cos(), radius * th0.sin(), 1.0),
        0.0,
    ));
    let mut sp = MpcSetpoint::hold(Vec3::zeros(), 0.5);
    for (k, o) in MpcTracker::horizon_offsets().iter().enumerate() {
        let (p, v, a) = car(*o);
        sp.p_w[k] = p;
        sp.v_w[k] = v;
        sp.a_w[k] = a;
    }
    // Let the tracker settle into the chase so warm starts are representative.
    for _ in 0..20 {
        t.update_following(&sp);
    }
    (t, sp)
}

/// The block-diagonal 33-variable QP of the three axes in Clarabel's form.
fn clarabel_problem(
    t: &MpcTracker,
    sp: &MpcSetpoint,
) -> (CscMatrix<f64>, Vec<f64>, CscMatrix<f64>, Vec<f64>) {
    let n = 3 * N_BLOCKS;
    let m = 3 * N_CONSTRAINTS;
    let mut p_rows = vec![vec![0.0; n]; n];
    let mut a_rows = vec![vec![0.0; n]; m];
    let mut q = vec![0.0; n];
    let mut b = vec![0.0; m];
    for axis in 0..3 {
        let qp = t.axis_qp(axis, sp);
        let (o, oc) = (axis * N_BLOCKS, axis * N_CONSTRAINTS);
        for r in 0..N_BLOCKS {
            q[o + r] = qp.f[r];
            for c in r..N_BLOCKS {
                p_rows[o + r][o + c] = qp.h[(r, c)];
            }
        }
        for r in 0..N_CONSTRAINTS {
            b[oc + r] = qp.g_rhs[r];
            for c in 0..N_BLOCKS {
                a_rows[oc + r][o + c] = qp.g[(r, c)];
            }
        }
    }
    (CscMatrix::from(&p_rows), q, CscMatrix::from(&a_rows), b)
}

fn mpc_iteration(c: &mut Criterion) {
    let mut group = c.benchmark_group("mpc_iteration");
    type Case = fn(MpcSolverKind) -> (MpcTracker, MpcSetpoint);
    let cases: [(&str, Case); 2] = [
        ("positioning", positioning_case),
        ("following", following_case),
    ];
    for (name, case) in cases {
        let (probe, _) = case(MpcSolverKind::Exact);
        let sol = probe.last_solution();
        println!(
            "{name}: active constraints per axis {:?}, iterations {:?}",
            sol.active_constraints, sol.iterations
        );
        assert!(
            sol.active_constraints.iter().sum::<usize>() > 0,
            "constraints must be active"
        );
        for (label, kind) in [
            ("sequential", MpcSolverKind::Sequential),
            ("exact", MpcSolverKind::Exact),
        ] {
            let (tracker, sp) = case(kind);
            group.bench_function(format!("{label}/{name}"), |bch| {
                bch.iter_batched_ref(
                    || tracker.clone(),
                    |t| black_box(t.update_following(black_box(&sp))),
                    BatchSize::SmallInput,
                )
            });
        }
        let (tracker, sp) = case(MpcSolverKind::Exact);
        let (p, q, a, b) = clarabel_problem(&tracker, &sp);
        let cones = [SupportedConeT::NonnegativeConeT(3 * N_CONSTRAINTS)];
        group.bench_function(format!("clarabel/{name}"), |bch| {
            bch.iter(|| {
                let settings = DefaultSettings {
                    verbose: false,
                    ..Default::default()
                };
                let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).unwrap();
                solver.solve();
                black_box(solver.solution.x[0])
            })
        });
    }
    group.finish();
}

// ---- criterion groups -------------------------------------------------------------------------
/// One SO(3) state-feedback update (Eq. 17–18) in a banked turn, and one attitude-loop update
/// (Eq. 16) plus mixing (Eq. 15), as the flight controller runs it at 1 kHz.
fn so3_update(c: &mut Criterion) {
    use alight_control::attitude::{AttitudeController, AttitudeGains};
    use alight_control::mixer::HexaMixer;
    use alight_control::so3::{So3Config, So3Controller};
    use alight_msgs::{Quat, UavState};

    let mut controller = So3Controller::new(&So3Config::default(), 3.0, 50.0).expect("valid");
    let mut state = UavState::at_rest(Vec3::new(1.0, -2.0, 8.0));
    state.v_w = Vec3::new(4.0, 0.5, 0.1);
    state.q_wb = Quat::from_euler_angles(0.05, -0.1, 0.3);
    state.omega_b = Vec3::new(0.1, 0.05, 0.26);
    let reference = Reference {
        p_w: Vec3::new(1.05, -1.98, 8.0),
        v_w: Vec3::new(4.1, 0.6, 0.0),
        a_w: Vec3::new(-0.3, 1.05, 0.0),
        j_w: Vec3::new(-0.27, -0.08, 0.0),
        heading: 0.3,
        heading_rate: 0.26,
    };
    c.bench_function("so3_update", |b| {
        b.iter(|| black_box(controller.update(black_box(&state), black_box(&reference), 0.01)))
    });
    let command = controller.update(&state, &reference, 0.01);
    let attitude = AttitudeController::new(
        &AttitudeGains::default(),
        nalgebra::Matrix3::from_diagonal(&Vec3::new(0.06, 0.06, 0.11)),
    );
    let mixer = HexaMixer::new(0.275, 0.016, 8.34);
    c.bench_function("attitude_and_mixer_update", |b| {
        b.iter(|| {
            let m = attitude.moments(black_box(&state), black_box(&command));
            black_box(mixer.mix(command.thrust_n, &m))
        })
    });
}

criterion_group!(benches, mpc_iteration, so3_update);
criterion_main!(benches);
