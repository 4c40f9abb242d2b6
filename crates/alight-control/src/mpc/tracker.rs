//! The MPC tracker: solver + "virtual UAV" integrated at 100 Hz (§8).

use super::config::{AxisBounds, MpcConfig, MpcSolverKind, PositioningSetpoint};
use super::error::MpcError;
use super::exact::{ExactSolver, ExactStatus, WarmStart};
use super::model::{horizon_offsets, step, BLOCK_OF_STEP};
use super::prediction::Prediction;
use super::problem::{AxisQp, MpcProblem};
use super::profile::positioning_profile;
use super::sequential::SequentialSolver;
use super::{AxisState, BlockInputs, StackedStates, DT_FIRST_S, HORIZON_LEN};
use alight_msgs::{Reference, Vec3};
use std::f64::consts::PI;
use std::sync::Arc;

/// The trajectory setpoint x̃ over the horizon: world-frame states at the times
/// [`MpcTracker::horizon_offsets`] after now (x̃_1..x̃_40), plus one heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MpcSetpoint {
    /// Positions, m.
    pub p_w: [Vec3; HORIZON_LEN],
    /// Velocities, m/s.
    pub v_w: [Vec3; HORIZON_LEN],
    /// Accelerations, m/s².
    pub a_w: [Vec3; HORIZON_LEN],
    /// Desired heading, rad.
    pub heading: f64,
}

impl MpcSetpoint {
    /// Hold still at `p_w` (positioning, mode 1): v = a = 0 at every step.
    pub fn hold(p_w: Vec3, heading: f64) -> Self {
        MpcSetpoint {
            p_w: [p_w; HORIZON_LEN],
            v_w: [Vec3::zeros(); HORIZON_LEN],
            a_w: [Vec3::zeros(); HORIZON_LEN],
            heading,
        }
    }

    /// The stacked per-axis setpoint (p, v, a of steps 1..40) of axis 0 (x), 1 (y) or 2 (z).
    pub fn axis(&self, axis: usize) -> StackedStates {
        let mut out = StackedStates::zeros();
        for k in 0..HORIZON_LEN {
            out[3 * k] = self.p_w[k][axis];
            out[3 * k + 1] = self.v_w[k][axis];
            out[3 * k + 2] = self.a_w[k][axis];
        }
        out
    }

    fn is_finite(&self) -> bool {
        self.heading.is_finite()
            && self
                .p_w
                .iter()
                .chain(&self.v_w)
                .chain(&self.a_w)
                .all(|v| v.iter().all(|c| c.is_finite()))
    }
}

/// How the last solve of one axis was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AxisSolveStatus {
    /// Sequential mode (Algorithm 1); bounds approximate.
    Sequential,
    /// Exact mode, all constraints satisfied.
    Optimal,
    /// Exact mode was infeasible; solved again without the constraints on x_1 (fallback 1).
    RelaxedFirstState,
    /// Exact mode failed twice; the sequential solution was used (fallback 2).
    SequentialFallback,
}

/// The last solution of the three axes, for diagnostics and tests.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MpcSolution {
    /// Block inputs per axis (x, y, z), m/s³.
    pub inputs: [BlockInputs; 3],
    /// Predicted states x_1..x_40 per axis.
    pub predicted: [StackedStates; 3],
    /// How each axis was solved.
    pub status: [AxisSolveStatus; 3],
    /// Active-set iterations per axis (0 in sequential mode).
    pub iterations: [u32; 3],
    /// Number of active constraints per axis at the solution.
    pub active_constraints: [usize; 3],
}

impl MpcSolution {
    fn empty() -> Self {
        MpcSolution {
            inputs: [BlockInputs::zeros(); 3],
            predicted: [StackedStates::zeros(); 3],
            status: [AxisSolveStatus::Optimal; 3],
            iterations: [0; 3],
            active_constraints: [0; 3],
        }
    }

    /// Predicted (p, v, a) of x_{k+1} on `axis` (k = 0..39).
    pub fn predicted_state(&self, axis: usize, k: usize) -> AxisState {
        self.predicted[axis].fixed_rows::<3>(3 * k).into_owned()
    }

    /// Predicted world position of x_{k+1} (k = 0..39).
    pub fn predicted_position(&self, k: usize) -> Vec3 {
        Vec3::new(
            self.predicted[0][3 * k],
            self.predicted[1][3 * k],
            self.predicted[2][3 * k],
        )
    }
}

/// Counters over the tracker's life.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MpcStats {
    /// Calls of `update_*`.
    pub updates: u64,
    /// Sum of active-set iterations over all axis solves.
    pub total_iterations: u64,
    /// Largest iteration count of a single axis solve.
    pub max_iterations: u32,
    /// Exact solves that were infeasible and re-solved without the x_1 constraints.
    pub relaxed_fallbacks: u64,
    /// Exact solves that fell back to the sequential solution.
    pub sequential_fallbacks: u64,
    /// Updates whose setpoint had a non-finite value (then the tracker holds its position).
    pub rejected_setpoints: u64,
}

struct Shared {
    problem: MpcProblem,
    sequential: SequentialSolver,
    exact: ExactSolver,
}

impl std::fmt::Debug for Shared {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Shared").finish_non_exhaustive()
    }
}

/// The MPC tracker of §8: owns the solver and the virtual UAV (3 axes × (p, v, a) + heading).
/// Cloning is cheap (the precomputed matrices are shared) and does not allocate.
#[derive(Debug, Clone)]
pub struct MpcTracker {
    config: MpcConfig,
    bounds: [AxisBounds; 3],
    shared: Arc<Shared>,
    state: [AxisState; 3],
    jerk: Vec3,
    heading: f64,
    heading_rate: f64,
    warm: [WarmStart; 3],
    solution: MpcSolution,
    stats: MpcStats,
}

/// Wrap an angle to [−π, π).
fn wrap_angle(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

impl MpcTracker {
    /// Validate the config, build and factor the QP once, and start at rest at the origin.
    pub fn new(config: &MpcConfig) -> Result<Self, MpcError> {
        config.validate_fields()?;
        let problem = MpcProblem::new(config)?;
        let sequential = SequentialSolver::new(&problem);
        let exact = ExactSolver::new(&problem);
        Ok(MpcTracker {
            config: config.clone(),
            bounds: config.axis_bounds(),
            shared: Arc::new(Shared {
                problem,
                sequential,
                exact,
            }),
            state: [AxisState::zeros(); 3],
            jerk: Vec3::zeros(),
            heading: 0.0,
            heading_rate: 0.0,
            warm: [WarmStart::default(); 3],
            solution: MpcSolution::empty(),
            stats: MpcStats::default(),
        })
    }

    /// Set the virtual UAV to `reference` (e.g. the measured state at take-over).
    pub fn reset(&mut self, reference: &Reference) {
        for axis in 0..3 {
            self.state[axis] = AxisState::new(
                reference.p_w[axis],
                reference.v_w[axis],
                reference.a_w[axis],
            );
            self.warm[axis].clear();
        }
        self.jerk = reference.j_w;
        self.heading = wrap_angle(reference.heading);
        self.heading_rate = reference.heading_rate;
    }

    /// Seconds after now of x_1..x_40 (0.01, 0.21, …, 7.81): where to sample a trajectory setpoint.
    pub fn horizon_offsets() -> [f64; HORIZON_LEN] {
        horizon_offsets()
    }

    /// The configuration in use.
    pub fn config(&self) -> &MpcConfig {
        &self.config
    }

    /// Bounds of axis 0 (x), 1 (y) or 2 (z).
    pub fn bounds(&self, axis: usize) -> &AxisBounds {
        &self.bounds[axis]
    }

    /// The shared condensed problem (H, gains, prediction).
    pub fn problem(&self) -> &MpcProblem {
        &self.shared.problem
    }

    /// The current virtual UAV state as a reference (what the last update returned).
    pub fn reference(&self) -> Reference {
        Reference {
            p_w: Vec3::new(self.state[0][0], self.state[1][0], self.state[2][0]),
            v_w: Vec3::new(self.state[0][1], self.state[1][1], self.state[2][1]),
            a_w: Vec3::new(self.state[0][2], self.state[1][2], self.state[2][2]),
            j_w: self.jerk,
            heading: self.heading,
            heading_rate: self.heading_rate,
        }
    }

    /// The virtual UAV state (p, v, a) of one axis.
    pub fn axis_state(&self, axis: usize) -> &AxisState {
        &self.state[axis]
    }

    /// The last solution (inputs, predicted trajectory, status per axis).
    pub fn last_solution(&self) -> &MpcSolution {
        &self.solution
    }

    /// Counters (iterations, fallbacks).
    pub fn stats(&self) -> &MpcStats {
        &self.stats
    }

    /// The dense QP (H, f, G, g) that the next update would solve on `axis` for `setpoint`,
    /// from the current virtual state — to hand the same problem to another solver.
    pub fn axis_qp(&self, axis: usize, setpoint: &MpcSetpoint) -> AxisQp {
        self.shared
            .problem
            .axis_qp(&self.state[axis], &setpoint.axis(axis), &self.bounds[axis])
    }

    /// Mode 1 (positioning): reach `target` fastest. With `positioning_setpoint = profile` (the
    /// default) the setpoint is the time-optimal motion toward the target from the virtual UAV's
    /// state (see [`super::profile`]); with `step` it is the target at every step, v = a = 0.
    pub fn update_positioning(&mut self, target: Vec3, heading: f64) -> Reference {
        if !target.iter().all(|x| x.is_finite()) {
            return self.update_following(&MpcSetpoint::hold(target, heading));
        }
        match self.config.positioning_setpoint {
            PositioningSetpoint::Step => self.update_following(&MpcSetpoint::hold(target, heading)),
            PositioningSetpoint::Profile => {
                self.stats.updates += 1;
                let margin = self.config.positioning_accel_margin;
                for axis in 0..3 {
                    let x0 = self.state[axis];
                    let sp = positioning_profile(&x0, target[axis], &self.bounds[axis], margin);
                    self.step_axis(axis, &x0, &sp);
                }
                self.update_heading(heading);
                self.reference()
            }
        }
    }

    fn step_axis(&mut self, axis: usize, x0: &AxisState, sp: &StackedStates) {
        let u = self.solve_axis(axis, x0, sp);
        let u0 = u[BLOCK_OF_STEP[0]];
        self.state[axis] = step(x0, u0, DT_FIRST_S);
        self.jerk[axis] = u0;
    }

    /// Mode 2 (trajectory following): one 100 Hz iteration. Solve from the virtual UAV state,
    /// apply u_0 for 0.01 s with the exact model, return the new virtual state.
    pub fn update_following(&mut self, setpoint: &MpcSetpoint) -> Reference {
        self.stats.updates += 1;
        let hold;
        let setpoint = if setpoint.is_finite() {
            setpoint
        } else {
            self.stats.rejected_setpoints += 1;
            let r = self.reference();
            hold = MpcSetpoint::hold(r.p_w, r.heading);
            &hold
        };
        for axis in 0..3 {
            let x0 = self.state[axis];
            self.step_axis(axis, &x0, &setpoint.axis(axis));
        }
        self.update_heading(setpoint.heading);
        self.reference()
    }

    fn solve_axis(&mut self, axis: usize, x0: &AxisState, sp: &StackedStates) -> BlockInputs {
        let shared = &*self.shared;
        let bounds = &self.bounds[axis];
        let (u, status, iterations, active) = match self.config.solver {
            MpcSolverKind::Sequential => (
                shared.sequential.solve(x0, sp, bounds),
                AxisSolveStatus::Sequential,
                0,
                0,
            ),
            MpcSolverKind::Exact => {
                let unconstrained = shared.sequential.unconstrained(x0, sp);
                let out = shared
                    .exact
                    .solve(x0, &unconstrained, bounds, &self.warm[axis], 0);
                let mut iterations = out.iterations;
                if out.status == ExactStatus::Optimal {
                    self.warm[axis] = out.active;
                    (
                        out.u,
                        AxisSolveStatus::Optimal,
                        iterations,
                        out.active.indices().len(),
                    )
                } else {
                    // Fallback 1: the state sits on a corner (or outside the box); x_1 cannot be
                    // moved enough within 0.01 s, so drop its constraints.
                    self.stats.relaxed_fallbacks += 1;
                    let out = shared
                        .exact
                        .solve(x0, &unconstrained, bounds, &self.warm[axis], 1);
                    iterations += out.iterations;
                    if out.status == ExactStatus::Optimal {
                        self.warm[axis] = out.active;
                        let n = out.active.indices().len();
                        (out.u, AxisSolveStatus::RelaxedFirstState, iterations, n)
                    } else {
                        // Fallback 2: Algorithm 1.
                        self.stats.sequential_fallbacks += 1;
                        self.warm[axis].clear();
                        let u = shared.sequential.solve(x0, sp, bounds);
                        (u, AxisSolveStatus::SequentialFallback, iterations, 0)
                    }
                }
            }
        };
        self.stats.total_iterations += u64::from(iterations);
        self.stats.max_iterations = self.stats.max_iterations.max(iterations);
        self.solution.inputs[axis] = u;
        self.solution.predicted[axis] = Prediction::predict(x0, &u);
        self.solution.status[axis] = status;
        self.solution.iterations[axis] = iterations;
        self.solution.active_constraints[axis] = active;
        u
    }

    /// Move the virtual heading toward `target` along the shorter arc, rate-limited.
    fn update_heading(&mut self, target: f64) {
        let max_step = self.config.max_heading_rate_radps * DT_FIRST_S;
        let delta = wrap_angle(target - self.heading).clamp(-max_step, max_step);
        self.heading = wrap_angle(self.heading + delta);
        self.heading_rate = delta / DT_FIRST_S;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heading_takes_the_short_arc_with_rate_limit() {
        let mut t = MpcTracker::new(&MpcConfig::default()).expect("default");
        t.reset(&Reference::hold(Vec3::zeros(), 3.0));
        let r = t.update_positioning(Vec3::zeros(), -3.0);
        // From 3.0 to −3.0 the short way is +0.283 rad through π.
        assert!((r.heading_rate - 1.0).abs() < 1e-12);
        assert!((r.heading - 3.01).abs() < 1e-12);
        for _ in 0..100 {
            t.update_positioning(Vec3::zeros(), -3.0);
        }
        assert!((t.reference().heading + 3.0).abs() < 1e-9);
        assert!(t.reference().heading_rate.abs() < 1e-9);
    }

    #[test]
    fn virtual_state_equals_predicted_first_state() {
        let mut t = MpcTracker::new(&MpcConfig::default()).expect("default");
        let r = t.update_positioning(Vec3::new(5.0, -3.0, 2.0), 0.0);
        for axis in 0..3 {
            let x1 = t.last_solution().predicted_state(axis, 0);
            assert_eq!(x1, AxisState::new(r.p_w[axis], r.v_w[axis], r.a_w[axis]));
        }
    }

    #[test]
    fn non_finite_setpoint_holds() {
        let mut t = MpcTracker::new(&MpcConfig::default()).expect("default");
        let r = t.update_positioning(Vec3::new(f64::NAN, 0.0, 0.0), 0.0);
        assert!(r.p_w.iter().all(|c| c.is_finite()));
        assert_eq!(t.stats().rejected_setpoints, 1);
    }
}
