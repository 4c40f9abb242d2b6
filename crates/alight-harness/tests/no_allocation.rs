//! The control loop allocates nothing after start-up (DESIGN.md §2): a counting global allocator
//! watches `Trial::step` — MPC (both solvers), SO(3) controller, flight controller, physics.
#![allow(clippy::unwrap_used)]

use alight_control::mpc::MpcSolverKind;
use alight_sim::{Scenario, Trial};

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

fn allocations_in_mission(steps: usize) -> usize {
    let scenario = Scenario::load("mbzirc2017").unwrap();
    let mut trial = alight_sim::mission::MissionTrial::new(&scenario, 2, false).unwrap();
    trial.step();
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
    let n = allocations_in_mission(3000);
    assert_eq!(
        n, 0,
        "mission: {n} allocations in 3000 control periods (Autopilot + physics)"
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
