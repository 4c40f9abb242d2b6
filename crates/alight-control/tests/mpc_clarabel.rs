//! The closed-form and exact MPC solvers against Clarabel (an interior-point reference solver) on
//! the same per-axis QP.
#![allow(clippy::unwrap_used, missing_docs)]

use alight_control::mpc::{
    AxisBounds, AxisQp, AxisState, BlockInputs, ExactSolver, ExactStatus, MpcConfig, MpcProblem,
    SequentialSolver, StackedStates, WarmStart, N_BLOCKS, N_CONSTRAINTS,
};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use proptest::prelude::*;

/// Solve min ½UᵀHU + fᵀU (s.t. GU ≤ g if `constrained`) with Clarabel at tight tolerances.
fn clarabel_solve(qp: &AxisQp, constrained: bool) -> BlockInputs {
    let h_rows: Vec<Vec<f64>> = (0..N_BLOCKS)
        .map(|r| {
            (0..N_BLOCKS)
                .map(|c| if c >= r { qp.h[(r, c)] } else { 0.0 })
                .collect()
        })
        .collect();
    let p = CscMatrix::from(&h_rows);
    let q: Vec<f64> = qp.f.iter().copied().collect();
    let (a, b, cones) = if constrained {
        let rows: Vec<Vec<f64>> = (0..N_CONSTRAINTS)
            .map(|r| (0..N_BLOCKS).map(|c| qp.g[(r, c)]).collect())
            .collect();
        let b: Vec<f64> = qp.g_rhs.iter().copied().collect();
        (
            CscMatrix::from(&rows),
            b,
            vec![SupportedConeT::NonnegativeConeT(N_CONSTRAINTS)],
        )
    } else {
        (CscMatrix::zeros((0, N_BLOCKS)), vec![], vec![])
    };
    let settings = DefaultSettings {
        verbose: false,
        tol_gap_abs: 1e-10,
        tol_gap_rel: 1e-10,
        tol_feas: 1e-10,
        max_iter: 500,
        ..Default::default()
    };
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).unwrap();
    solver.solve();
    assert!(
        matches!(
            solver.solution.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ),
        "clarabel status {:?}",
        solver.solution.status
    );
    BlockInputs::from_iterator(solver.solution.x.iter().copied())
}

fn setpoint_towards(target: f64, v: f64) -> StackedStates {
    StackedStates::from_fn(|i, _| match i % 3 {
        0 => target + v * (0.01 + 0.2 * (i / 3) as f64),
        1 => v,
        _ => 0.0,
    })
}

struct Fixture {
    problem: MpcProblem,
    seq: SequentialSolver,
    exact: ExactSolver,
    bounds: [AxisBounds; 3],
}

fn fixture() -> Fixture {
    let config = MpcConfig::default();
    let problem = MpcProblem::new(&config).unwrap();
    let seq = SequentialSolver::new(&problem);
    let exact = ExactSolver::new(&problem);
    Fixture {
        problem,
        seq,
        exact,
        bounds: config.axis_bounds(),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, failure_persistence: Some(Box::new(proptest::test_runner::FileFailurePersistence::SourceParallel("proptest-regressions"))), rng_algorithm: proptest::test_runner::RngAlgorithm::ChaCha, rng_seed: proptest::test_runner::RngSeed::Fixed(0xc1a_0001), ..ProptestConfig::default() })]

    #[test]
    fn closed_form_equals_clarabel_unconstrained(
        p in -20.0..20.0f64, v in -7.0..7.0f64, a in -1.6..1.6f64,
        target in -40.0..40.0f64, vt in -5.0..5.0f64,
    ) {
        let fx = fixture();
        let x0 = AxisState::new(p, v, a);
        let sp = setpoint_towards(target, vt);
        let qp = fx.problem.axis_qp(&x0, &sp, &fx.bounds[0]);
        let ours = fx.seq.unconstrained(&x0, &sp);
        let reference = clarabel_solve(&qp, false);
        let err = (ours - reference).amax();
        prop_assert!(err <= 1e-6 * (1.0 + reference.amax()), "max |ΔU| = {err}");
    }

    #[test]
    fn exact_equals_clarabel_constrained(
        axis in 0usize..3,
        p in -20.0..20.0f64, vf in -0.95..0.95f64, af in -0.95..0.95f64,
        target in -60.0..60.0f64, vt in -6.0..6.0f64,
    ) {
        let fx = fixture();
        let b = fx.bounds[axis];
        let scale = |f: f64, lo: f64, hi: f64| if f >= 0.0 { f * hi } else { -f * lo };
        let x0 = AxisState::new(p, scale(vf, b.v_min, b.v_max), scale(af, b.a_min, b.a_max));
        let sp = setpoint_towards(target, vt);
        let qp = fx.problem.axis_qp(&x0, &sp, &b);
        let unc = fx.seq.unconstrained(&x0, &sp);
        let out = fx.exact.solve(&x0, &unc, &b, &WarmStart::default(), 0);
        prop_assert_eq!(out.status, ExactStatus::Optimal);
        let reference = clarabel_solve(&qp, true);
        let (j_ours, j_ref) = (qp.objective(&out.u), qp.objective(&reference));
        // Objective values relative to the objective's own scale (|J| at the unconstrained min).
        let scale_j = qp.objective(&unc).abs().max(1.0);
        prop_assert!((j_ours - j_ref).abs() <= 1e-7 * scale_j, "J ours {j_ours} ref {j_ref}");
        prop_assert!(j_ours <= j_ref + 1e-9 * scale_j, "ours must not be worse: {j_ours} vs {j_ref}");
        let err = (out.u - reference).amax();
        prop_assert!(err <= 1e-5 * (1.0 + reference.amax()), "max |ΔU| = {err}, U = {}", reference.amax());
        prop_assert!(qp.max_violation(&out.u) <= 1e-8);
    }
}

#[test]
fn exact_equals_clarabel_on_a_far_positioning_step() {
    let fx = fixture();
    for (axis, target) in [(0, 30.0), (2, 10.0), (2, -10.0)] {
        let x0 = AxisState::zeros();
        let sp = setpoint_towards(target, 0.0);
        let b = fx.bounds[axis];
        let qp = fx.problem.axis_qp(&x0, &sp, &b);
        let unc = fx.seq.unconstrained(&x0, &sp);
        let out = fx.exact.solve(&x0, &unc, &b, &WarmStart::default(), 0);
        assert_eq!(out.status, ExactStatus::Optimal);
        let reference = clarabel_solve(&qp, true);
        let rel = (qp.objective(&out.u) - qp.objective(&reference)).abs()
            / qp.objective(&reference).abs();
        println!(
            "axis {axis} target {target}: {} active, {} iterations, |ΔJ|/|J| = {rel:.2e}, max|ΔU| = {:.2e}",
            out.active.indices().len(),
            out.iterations,
            (out.u - reference).amax()
        );
        assert!(rel < 1e-7);
        assert!((out.u - reference).amax() <= 1e-5 * (1.0 + reference.amax()));
    }
}
