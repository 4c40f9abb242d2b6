//! The control loop allocates nothing after start-up: a counting global allocator watches
//! `Trial::step` — the pilot (estimator, predictor, state machine, MPC in both solvers, SO(3)),
//! the detection stream (stand-in or rendered images through perception, faults), the flight
//! controller, the physics, and the log when it is kept.
#![allow(clippy::unwrap_used)]

use alight_control::mpc::MpcSolverKind;
use alight_harness::{Scenario, Trial};

#[path = "../../../tests-support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::{allocations, check_counter_sees_allocations, Counting};

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_in_steps(name: &str, solver: MpcSolverKind, steps: usize) -> usize {
    let mut scenario = Scenario::load(name).unwrap();
    scenario.mpc.solver = solver;
    let mut trial = Trial::new(&scenario, 3).unwrap();
    trial.step();
    let before = allocations();
    for _ in 0..steps {
        trial.step();
    }
    allocations() - before
}

fn allocations_in_mission(steps: usize, warm_up: usize, edit: impl FnOnce(&mut Scenario)) -> usize {
    let mut scenario = Scenario::load("mbzirc2017").unwrap();
    edit(&mut scenario);
    let options = alight_harness::TrialOptions {
        log: true,
        ..Default::default()
    };
    let mut trial = Trial::with_options(&scenario, 2, &options).unwrap();
    for _ in 0..warm_up.max(1) {
        trial.step();
    }
    let before = allocations();
    for _ in 0..steps {
        if !trial.is_done() {
            trial.step();
        }
    }
    allocations() - before
}

#[test]
fn control_loop_does_not_allocate() {
    check_counter_sees_allocations();
    let n = allocations_in_mission(3000, 1, |_| {});
    assert_eq!(
        n, 0,
        "mission: {n} allocations in 3000 control periods (Autopilot + physics + log)"
    );
    // Rendered images through the stack's perception, on this thread (the detector's buffers
    // have grown in the first seconds).
    let n = allocations_in_mission(1000, 800, |s| {
        s.vision.source = alight_sim::sensors::CameraSource::Rendered;
        s.camera.dropout_burst_per_min = 30.0;
    });
    assert_eq!(
        n, 0,
        "rendered mission: {n} allocations in 1000 control periods"
    );
    for solver in [MpcSolverKind::Exact, MpcSolverKind::Sequential] {
        for (name, steps) in [
            ("follow", 1500),
            ("follow-estimated", 1500),
            ("step", 800),
            ("hover", 300),
        ] {
            let n = allocations_in_steps(name, solver, steps);
            assert_eq!(
                n, 0,
                "{name} with {solver:?}: {n} allocations in {steps} control periods"
            );
        }
    }
}
