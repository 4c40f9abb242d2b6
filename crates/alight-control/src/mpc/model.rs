//! The per-axis triple integrator (Eq. 11) and the horizon layout.
//!
//! Deviation from the paper: Eq. (11) is the forward-Euler form (B puts jerk into the acceleration
//! only). We use the exact zero-order-hold discretisation of ṗ = v, v̇ = a, ȧ = u:
//!
//! ```text
//! A(dt) = [[1, dt, dt²/2], [0, 1, dt], [0, 0, 1]],   B(dt) = [dt³/6, dt²/2, dt]
//! ```
//!
//! so the virtual UAV, integrated with the same matrices at dt = 0.01 s, lands exactly on the
//! predicted x_1, and a 0.2 s prediction step does not lag the position (see `docs/mpc.md`).

use super::{AxisState, BLOCKING, DT_FIRST_S, DT_REST_S, HORIZON_LEN, N_BLOCKS};
use nalgebra::{Matrix3, Vector3};

/// State transition A(dt) of the exact discretisation.
pub fn transition(dt: f64) -> Matrix3<f64> {
    Matrix3::new(1.0, dt, 0.5 * dt * dt, 0.0, 1.0, dt, 0.0, 0.0, 1.0)
}

/// Input matrix B(dt) of the exact discretisation.
pub fn input(dt: f64) -> Vector3<f64> {
    Vector3::new(dt * dt * dt / 6.0, 0.5 * dt * dt, dt)
}

/// One exact step of the triple integrator with constant jerk `jerk` over `dt`.
pub fn step(x: &AxisState, jerk: f64, dt: f64) -> AxisState {
    let (p, v, a) = (x[0], x[1], x[2]);
    AxisState::new(
        p + v * dt + a * dt * dt / 2.0 + jerk * dt * dt * dt / 6.0,
        v + a * dt + jerk * dt * dt / 2.0,
        a + jerk * dt,
    )
}

/// Length of prediction step `k` (from x_k to x_{k+1}), s: 0.01 s for k = 0, 0.2 s otherwise.
pub const fn step_dt(k: usize) -> f64 {
    if k == 0 {
        DT_FIRST_S
    } else {
        DT_REST_S
    }
}

const fn make_block_of_step() -> [usize; HORIZON_LEN] {
    let mut table = [0usize; HORIZON_LEN];
    let mut k = 0;
    let mut block = 0;
    while block < N_BLOCKS {
        let mut i = 0;
        while i < BLOCKING[block] {
            table[k] = block;
            k += 1;
            i += 1;
        }
        block += 1;
    }
    table
}

/// Which move-blocked variable drives step input u_k (Eq. 13).
pub const BLOCK_OF_STEP: [usize; HORIZON_LEN] = make_block_of_step();

/// Time after now of the predicted states x_1..x_40, s: 0.01, 0.21, 0.41, …, 7.81.
pub fn horizon_offsets() -> [f64; HORIZON_LEN] {
    let mut out = [0.0; HORIZON_LEN];
    for (k, o) in out.iter_mut().enumerate() {
        *o = DT_FIRST_S + DT_REST_S * k as f64;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn blocking_covers_the_horizon() {
        assert_eq!(BLOCKING.iter().sum::<usize>(), HORIZON_LEN);
        assert_eq!(BLOCK_OF_STEP[0], 0);
        assert_eq!(BLOCK_OF_STEP[4], 4);
        assert_eq!(BLOCK_OF_STEP[5], 5);
        assert_eq!(BLOCK_OF_STEP[9], 5);
        assert_eq!(BLOCK_OF_STEP[29], 9);
        assert_eq!(BLOCK_OF_STEP[30], 10);
        assert_eq!(BLOCK_OF_STEP[39], 10);
        let o = horizon_offsets();
        assert_relative_eq!(o[0], 0.01);
        assert_relative_eq!(o[1], 0.21);
        assert_relative_eq!(o[39], 7.81, epsilon = 1e-12);
    }

    #[test]
    fn exact_step_matches_matrices_and_composes() {
        let x = AxisState::new(1.0, -2.0, 0.5);
        let dt = 0.2;
        let by_matrix = transition(dt) * x + input(dt) * 3.0;
        assert_relative_eq!(step(&x, 3.0, dt), by_matrix, epsilon = 1e-14);
        // 20 steps of 0.01 s with constant jerk equal one step of 0.2 s (exactness).
        let mut y = x;
        for _ in 0..20 {
            y = step(&y, 3.0, 0.01);
        }
        assert_relative_eq!(y, by_matrix, epsilon = 1e-12);
    }
}
