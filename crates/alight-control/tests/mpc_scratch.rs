#![allow(clippy::unwrap_used, missing_docs)]
use alight_control::mpc::*;
use alight_msgs::Vec3;
#[test]
fn scratch() {
    for va in [-1e6, -1e4, -2000.0, -800.0, 0.0, 800.0, 1e4, 1e6] {
        let c = MpcConfig {
            velocity_acceleration_weight: va,
            ..MpcConfig::default()
        };
        match MpcProblem::new(&c) {
            Ok(p) => println!("va {va}: eig {:?}", p.hessian_eigen_range()),
            Err(e) => println!("va {va}: {e}"),
        }
    }
    for (kind, va) in [
        (MpcSolverKind::Sequential, 800.0),
        (MpcSolverKind::Exact, 800.0),
        (MpcSolverKind::Exact, 0.0),
    ] {
        let mut t = MpcTracker::new(&MpcConfig {
            solver: kind,
            velocity_acceleration_weight: va,
            horizontal_max_speed_mps: 1000.0,
            horizontal_max_accel_mps2: 1000.0,
            ..MpcConfig::default()
        })
        .unwrap();
        print!("{kind:?} va {va} unconstrained: ");
        for i in 0..1500 {
            let r = t.update_positioning(Vec3::new(30.0, 0.0, 0.0), 0.0);
            if i % 100 == 0 {
                print!("{:.2}/{:.2} ", r.p_w.x, r.v_w.x);
            }
        }
        println!();
        let mut t = MpcTracker::new(&MpcConfig {
            solver: kind,
            velocity_acceleration_weight: va,
            ..MpcConfig::default()
        })
        .unwrap();
        print!("{kind:?} va {va} constrained: ");
        for i in 0..1500 {
            let r = t.update_positioning(Vec3::new(30.0, 0.0, 0.0), 0.0);
            if i % 100 == 0 {
                print!("{:.2}/{:.2} ", r.p_w.x, r.v_w.x);
            }
        }
        println!();
    }
}
