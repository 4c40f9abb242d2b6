//! Exact solver of the constrained per-axis QP (Eq. 10): a dense dual active-set method after
//! Goldfarb & Idnani (1983), "A numerically stable dual method for solving strictly convex
//! quadratic programs", written for this fixed-size problem (11 variables, 160 inequalities).
//!
//! Problem: min ½UᵀHU + fᵀU s.t. n_iᵀU ≥ b_i (i = 0..159). With H = LLᵀ factored once, the method
//! keeps J = L⁻ᵀQ and an upper-triangular R with JᵀN_A = [R; 0] for the active normals N_A. It starts
//! from the unconstrained minimum (dual feasible), repeatedly picks a violated constraint p and moves
//! along the primal direction z = J₂J₂ᵀn_p and the dual direction r = R⁻¹J₁ᵀn_p, taking a full step
//! (p becomes active) or a partial one (an active constraint whose multiplier reaches zero is
//! dropped). Every full step strictly increases the objective, so the method terminates; it stays
//! exact whatever violated constraint is picked, which is what lets the previous solve's active set
//! be tried first (warm start). J and R are updated by Givens rotations; all storage is fixed-size.
//!
//! Constraint i = 4k + c bounds x_{k+1}: c = 0: v ≤ v_max, 1: v ≥ v_min, 2: a ≤ a_max, 3: a ≥ a_min.
//! Slacks are evaluated from the predicted states (one simulation of the model) rather than a
//! 160×11 product.

use super::config::AxisBounds;
use super::prediction::Prediction;
use super::problem::MpcProblem;
use super::{
    AxisState, BlockHessian, BlockInputs, StackedStates, HORIZON_LEN, N_BLOCKS, N_CONSTRAINTS,
};
use nalgebra::SVector;

/// Relative feasibility tolerance: constraint i counts as violated when its slack is below
/// −TOL·(1 + |bound_i|).
pub const FEASIBILITY_TOL: f64 = 1e-9;
/// Iteration cap (steps of the inner loop); reaching it is reported, never a panic.
pub const MAX_ITERATIONS: u32 = 300;
/// ‖J₂ᵀn_p‖² ≤ this × ‖Jᵀn_p‖² means n_p depends linearly on the active normals.
const DEPENDENCE_TOL: f64 = 1e-18;

/// Active constraint indices of a solve, used to warm-start the next one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct WarmStart {
    active: [u8; N_BLOCKS],
    len: u8,
}

impl WarmStart {
    /// The constraint indices (4k + c, see the module docs).
    pub fn indices(&self) -> &[u8] {
        &self.active[..self.len as usize]
    }

    /// Forget the active set.
    pub fn clear(&mut self) {
        self.len = 0;
    }
}

/// How an exact solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExactStatus {
    /// Optimal for the constraints considered.
    Optimal,
    /// The constraints considered have no common point (GI: both step lengths infinite).
    Infeasible,
    /// [`MAX_ITERATIONS`] reached.
    IterationLimit,
}

/// Result of one exact solve of one axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExactOutcome {
    /// Block inputs (the last iterate if not optimal).
    pub u: BlockInputs,
    /// How it ended.
    pub status: ExactStatus,
    /// Inner iterations taken.
    pub iterations: u32,
    /// The final active set.
    pub active: WarmStart,
    /// Lagrange multipliers of the active constraints, in the order of `active`.
    pub multipliers: [f64; N_BLOCKS],
}

/// Precomputed data of the dual active-set solver (shared by the three axes).
#[derive(Debug, Clone, PartialEq)]
pub struct ExactSolver {
    /// J₀ = L⁻ᵀ.
    j0: BlockHessian,
    /// Rows of Γ_k giving v and a of x_{k+1}.
    rows: [[SVector<f64, N_BLOCKS>; 2]; HORIZON_LEN],
}

#[inline]
fn givens(a: f64, b: f64) -> (f64, f64, f64) {
    let h = a.hypot(b);
    if h == 0.0 {
        (1.0, 0.0, 0.0)
    } else {
        (a / h, b / h, h)
    }
}

#[inline]
fn rotate_columns(j: &mut BlockHessian, a: usize, b: usize, c: f64, s: f64) {
    for row in 0..N_BLOCKS {
        let (x, y) = (j[(row, a)], j[(row, b)]);
        j[(row, a)] = c * x + s * y;
        j[(row, b)] = -s * x + c * y;
    }
}

/// Working set of one GI run.
struct Active {
    j: BlockHessian,
    r: BlockHessian,
    dual: [f64; N_BLOCKS],
    index: [usize; N_BLOCKS],
    is_active: [bool; N_CONSTRAINTS],
    q: usize,
}

impl Active {
    /// Remove active constraint at position `l`, restoring R to triangular form with Givens
    /// rotations applied to its rows and to the columns of J.
    fn drop(&mut self, l: usize) {
        let q = self.q;
        self.is_active[self.index[l]] = false;
        for col in l..q - 1 {
            for row in 0..q {
                self.r[(row, col)] = self.r[(row, col + 1)];
            }
            self.index[col] = self.index[col + 1];
            self.dual[col] = self.dual[col + 1];
        }
        for row in 0..q {
            self.r[(row, q - 1)] = 0.0;
        }
        for i in l..q.saturating_sub(1) {
            let b = self.r[(i + 1, i)];
            if b == 0.0 {
                continue;
            }
            let (c, s, h) = givens(self.r[(i, i)], b);
            self.r[(i, i)] = h;
            self.r[(i + 1, i)] = 0.0;
            for col in i + 1..q - 1 {
                let (x, y) = (self.r[(i, col)], self.r[(i + 1, col)]);
                self.r[(i, col)] = c * x + s * y;
                self.r[(i + 1, col)] = -s * x + c * y;
            }
            rotate_columns(&mut self.j, i, i + 1, c, s);
        }
        self.q -= 1;
    }

    /// Append constraint `p` with d = Jᵀn_p: rotate d[q+1..] into d[q] (and the columns of J),
    /// then d[0..=q] is R's new column.
    fn add(&mut self, p: usize, mut d: BlockInputs, dual_p: f64) {
        let q = self.q;
        for i in (q + 1..N_BLOCKS).rev() {
            if d[i] == 0.0 {
                continue;
            }
            let (c, s, h) = givens(d[i - 1], d[i]);
            d[i - 1] = h;
            d[i] = 0.0;
            rotate_columns(&mut self.j, i - 1, i, c, s);
        }
        for row in 0..=q {
            self.r[(row, q)] = d[row];
        }
        self.index[q] = p;
        self.dual[q] = dual_p;
        self.is_active[p] = true;
        self.q += 1;
    }

    fn outcome(&self, u: BlockInputs, status: ExactStatus, iterations: u32) -> ExactOutcome {
        let mut active = WarmStart::default();
        for a in 0..self.q {
            // Indices are < 160 and fit in a byte.
            active.active[a] = self.index[a] as u8;
        }
        active.len = self.q as u8;
        let mut multipliers = [0.0; N_BLOCKS];
        multipliers[..self.q].copy_from_slice(&self.dual[..self.q]);
        ExactOutcome {
            u,
            status,
            iterations,
            active,
            multipliers,
        }
    }
}

#[inline]
fn bound_of(i: usize, b: &AxisBounds) -> f64 {
    match i % 4 {
        0 => b.v_max,
        1 => b.v_min,
        2 => b.a_max,
        _ => b.a_min,
    }
}

/// Slack (≥ 0 when satisfied) of constraint `i` whose constrained quantity (v or a) is `value`.
#[inline]
fn slack_of(i: usize, value: f64, b: &AxisBounds) -> f64 {
    match i % 4 {
        0 => b.v_max - value,
        1 => value - b.v_min,
        2 => b.a_max - value,
        _ => value - b.a_min,
    }
}

/// Slack of constraint `i` given the stacked predicted states.
#[inline]
fn slack(i: usize, x: &StackedStates, b: &AxisBounds) -> f64 {
    slack_of(i, x[3 * (i / 4) + 1 + (i % 4) / 2], b)
}

#[inline]
fn tolerance(i: usize, b: &AxisBounds) -> f64 {
    FEASIBILITY_TOL * (1.0 + bound_of(i, b).abs())
}

impl ExactSolver {
    /// Precompute J₀ = L⁻ᵀ and the constraint rows from the problem.
    pub fn new(problem: &MpcProblem) -> Self {
        let mut rows = [[SVector::<f64, N_BLOCKS>::zeros(); 2]; HORIZON_LEN];
        for (k, r) in rows.iter_mut().enumerate() {
            let g = problem.prediction().gamma(k);
            r[0] = g.row(1).transpose();
            r[1] = g.row(2).transpose();
        }
        ExactSolver {
            j0: problem.cholesky_l_inv().transpose(),
            rows,
        }
    }

    /// Normal n_i of constraint i in the form n_iᵀU ≥ b_i.
    #[inline]
    fn normal(&self, i: usize) -> BlockInputs {
        let row = &self.rows[i / 4][(i % 4) / 2];
        if i & 1 == 0 {
            -row
        } else {
            *row
        }
    }

    /// Slack of one constraint at `u` from the free response (x0 with U = 0).
    #[inline]
    fn slack_at(&self, i: usize, free: &StackedStates, u: &BlockInputs, b: &AxisBounds) -> f64 {
        let k = i / 4;
        let c = (i % 4) / 2;
        slack_of(i, free[3 * k + 1 + c] + self.rows[k][c].dot(u), b)
    }

    /// Solve one axis exactly. `u_unconstrained` is the unconstrained minimum −H⁻¹f, `warm` the
    /// previous active set of this axis (tried first among the violated constraints), and
    /// `first_state` skips the constraints on x_1..x_{first_state} (0: all constraints).
    #[allow(clippy::needless_range_loop)] // index loops mirror the algorithm's notation
    pub fn solve(
        &self,
        x0: &AxisState,
        u_unconstrained: &BlockInputs,
        bounds: &AxisBounds,
        warm: &WarmStart,
        first_state: usize,
    ) -> ExactOutcome {
        let first = 4 * first_state.min(HORIZON_LEN);
        let free = Prediction::predict(x0, &BlockInputs::zeros());
        let mut u = *u_unconstrained;
        let mut ws = Active {
            j: self.j0,
            r: BlockHessian::zeros(),
            dual: [0.0; N_BLOCKS],
            index: [0; N_BLOCKS],
            is_active: [false; N_CONSTRAINTS],
            q: 0,
        };
        let mut iterations = 0u32;
        loop {
            // Step 1: pick a violated constraint; previously active ones first (warm start).
            let x = Prediction::predict(x0, &u);
            let mut pick: Option<(usize, f64)> = None;
            let consider = |i: usize, pick: &mut Option<(usize, f64)>| {
                if i < first || ws.is_active[i] {
                    return;
                }
                let s = slack(i, &x, bounds);
                if s < -tolerance(i, bounds) && pick.is_none_or(|(_, best)| s < best) {
                    *pick = Some((i, s));
                }
            };
            for &i in warm.indices() {
                consider(i as usize, &mut pick);
            }
            if pick.is_none() {
                for i in first..N_CONSTRAINTS {
                    consider(i, &mut pick);
                }
            }
            let Some((p, s0)) = pick else {
                return ws.outcome(u, ExactStatus::Optimal, iterations);
            };
            let n_p = self.normal(p);
            let mut s_p = s0;
            let mut dual_p = 0.0;
            // Step 2: move until p is satisfied (full step) or dropped constraints allow it.
            loop {
                iterations += 1;
                if iterations > MAX_ITERATIONS {
                    return ws.outcome(u, ExactStatus::IterationLimit, iterations);
                }
                let q = ws.q;
                let d = ws.j.transpose() * n_p;
                let mut z = BlockInputs::zeros();
                let mut d2_sq = 0.0;
                for i in q..N_BLOCKS {
                    z += ws.j.column(i) * d[i];
                    d2_sq += d[i] * d[i];
                }
                // Dual direction r = R⁻¹ d₁ by back substitution.
                let mut r = [0.0; N_BLOCKS];
                let mut r_max: f64 = 0.0;
                for a in (0..q).rev() {
                    let mut acc = d[a];
                    for b in a + 1..q {
                        acc -= ws.r[(a, b)] * r[b];
                    }
                    r[a] = acc / ws.r[(a, a)];
                    r_max = r_max.max(r[a].abs());
                }
                // Partial step length t1 (largest step keeping the multipliers ≥ 0).
                let mut t1 = f64::INFINITY;
                let mut l = 0;
                for a in 0..q {
                    if r[a] > 1e-12 * r_max {
                        let ratio = ws.dual[a] / r[a];
                        if ratio < t1 {
                            t1 = ratio;
                            l = a;
                        }
                    }
                }
                // Full step length t2 (zᵀn_p = ‖d₂‖²).
                let dependent = d2_sq <= DEPENDENCE_TOL * d.norm_squared();
                let t2 = if dependent {
                    f64::INFINITY
                } else {
                    -s_p / d2_sq
                };
                if !t1.is_finite() && !t2.is_finite() {
                    return ws.outcome(u, ExactStatus::Infeasible, iterations);
                }
                let t = t1.min(t2);
                for a in 0..q {
                    ws.dual[a] -= t * r[a];
                }
                dual_p += t;
                if !t2.is_finite() {
                    // Dual step only: p is dependent on the active set; drop the blocking one.
                    ws.drop(l);
                    continue;
                }
                u += z * t;
                if t2 <= t1 {
                    ws.add(p, d, dual_p);
                    break;
                }
                ws.drop(l);
                s_p = self.slack_at(p, &free, &u, bounds);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mpc::{MpcConfig, SequentialSolver};

    #[test]
    fn unconstrained_when_inside_bounds() {
        let problem = MpcProblem::new(&MpcConfig::default()).expect("PD");
        let seq = SequentialSolver::new(&problem);
        let exact = ExactSolver::new(&problem);
        let x0 = AxisState::new(0.0, 0.0, 0.0);
        let sp = StackedStates::from_fn(|i, _| if i % 3 == 0 { 0.5 } else { 0.0 });
        let unc = seq.unconstrained(&x0, &sp);
        let b = MpcConfig::default().horizontal_bounds();
        let out = exact.solve(&x0, &unc, &b, &WarmStart::default(), 0);
        assert_eq!(out.status, ExactStatus::Optimal);
        assert_eq!(out.active.indices().len(), 0);
        assert_eq!(out.u, unc);
    }

    #[test]
    fn far_target_is_constrained_and_feasible() {
        let config = MpcConfig::default();
        let problem = MpcProblem::new(&config).expect("PD");
        let seq = SequentialSolver::new(&problem);
        let exact = ExactSolver::new(&problem);
        let x0 = AxisState::new(0.0, 0.0, 0.0);
        let sp = StackedStates::from_fn(|i, _| if i % 3 == 0 { 30.0 } else { 0.0 });
        let b = config.horizontal_bounds();
        let unc = seq.unconstrained(&x0, &sp);
        let out = exact.solve(&x0, &unc, &b, &WarmStart::default(), 0);
        assert_eq!(out.status, ExactStatus::Optimal);
        assert!(!out.active.indices().is_empty());
        let qp = problem.axis_qp(&x0, &sp, &b);
        assert!(qp.max_violation(&out.u) < 1e-8);
        assert!(out.multipliers[..out.active.indices().len()]
            .iter()
            .all(|&m| m >= -1e-9));
        // Warm start from its own active set reaches the same point.
        let again = exact.solve(&x0, &unc, &b, &out.active, 0);
        assert!((again.u - out.u).norm() < 1e-9 * (1.0 + out.u.norm()));
        assert!(again.iterations <= out.iterations);
    }
}
