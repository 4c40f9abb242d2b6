//! The control loop allocates nothing after start-up (DESIGN.md §2): a counting global allocator
//! watches `Trial::step` — MPC (both solvers), SO(3) controller, flight controller, physics.
#![allow(clippy::unwrap_used)]

use alight_control::mpc::MpcSolverKind;
use alight_sim::{Scenario, Trial};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_in_steps(name: &str, solver: MpcSolverKind, steps: usize) -> usize {
    let mut scenario = Scenario::load(name).unwrap();
    scenario.mpc.solver = solver;
    let mut trial = Trial::new(&scenario, 3).unwrap();
    trial.step();
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for _ in 0..steps {
        trial.step();
    }
    ALLOCATIONS.load(Ordering::SeqCst) - before
}

fn allocations_in_mission(steps: usize) -> usize {
    let scenario = Scenario::load("mbzirc2017").unwrap();
    let mut trial = alight_sim::mission::MissionTrial::new(&scenario, 2, false).unwrap();
    trial.step();
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for _ in 0..steps {
        if !trial.is_done() {
            trial.step();
        }
    }
    ALLOCATIONS.load(Ordering::SeqCst) - before
}

// One test function: the counter is global, and tests in one binary run on parallel threads.
#[test]
fn control_loop_does_not_allocate() {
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
