//! The tracker's 100 Hz update allocates nothing, in both solver modes and in the
//! fallback path.
#![allow(unsafe_code, clippy::unwrap_used, missing_docs)]

use alight_control::mpc::{MpcConfig, MpcSetpoint, MpcSolverKind, MpcTracker};
use alight_msgs::{Reference, Vec3};

#[path = "../../../tests-support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::{allocations, check_counter_sees_allocations, Counting};

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn updates_do_not_allocate() {
    check_counter_sees_allocations();
    for solver in [MpcSolverKind::Exact, MpcSolverKind::Sequential] {
        let mut t = MpcTracker::new(&MpcConfig {
            solver,
            ..MpcConfig::default()
        })
        .unwrap();
        let mut follow = MpcSetpoint::hold(Vec3::new(5.0, 3.0, 2.0), 1.0);
        for (k, o) in MpcTracker::horizon_offsets().iter().enumerate() {
            follow.v_w[k] = Vec3::new(4.2, 0.0, 0.0);
            follow.p_w[k].x += 4.2 * o;
        }
        let before = allocations();
        for _ in 0..300 {
            std::hint::black_box(t.update_positioning(Vec3::new(30.0, -10.0, 5.0), 0.5));
        }
        for _ in 0..300 {
            std::hint::black_box(t.update_following(&follow));
        }
        // Fallback path: a start outside the bounds.
        t.reset(&Reference {
            p_w: Vec3::zeros(),
            v_w: Vec3::new(7.5, 0.0, 0.0),
            a_w: Vec3::new(1.65, 0.0, 0.0),
            j_w: Vec3::zeros(),
            heading: 0.0,
            heading_rate: 0.0,
        });
        for _ in 0..50 {
            std::hint::black_box(t.update_positioning(Vec3::new(100.0, 0.0, 0.0), 0.0));
        }
        let clone = t.clone();
        std::hint::black_box(&clone);
        let after = allocations();
        assert_eq!(
            after - before,
            0,
            "{solver:?}: {} allocations",
            after - before
        );
        if solver == MpcSolverKind::Exact {
            assert!(t.stats().relaxed_fallbacks > 0);
        }
    }
}
