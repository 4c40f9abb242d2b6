//! # MPC trajectory tracker (§8, Eq. 10–13)
//!
//! In: the trajectory setpoint x̃ over the horizon (positioning: one point; following: a sampled
//! trajectory, e.g. the car predictor's), world frame ENU, SI units. Out, at 100 Hz: a feasible
//! [`alight_msgs::Reference`] (p, v, a, j, heading, heading rate) — the state of the tracker's own
//! "virtual UAV", a triple integrator per axis driven by the first optimal jerk input.
//!
//! Per axis the state is (p, v, a) and the input is jerk (Eq. 11, discretised exactly, see
//! [`model`]). The horizon has 40 steps: the first of 0.01 s, then 39 of 0.2 s (7.81 s). Inputs are
//! move-blocked as U = (1 1 1 1 1 5 5 5 5 5 10) (Eq. 13): 11 variables per axis, 33 in all. The axes
//! are decoupled and share one Hessian; they differ only in their bounds (horizontal vs vertical).
//!
//! Two solvers ([`MpcSolverKind`]):
//! - [`MpcSolverKind::Sequential`]: the paper's Algorithm 1 (pre-shaping + two closed-form solves);
//! - [`MpcSolverKind::Exact`]: the same QP with all velocity/acceleration box constraints enforced
//!   exactly by a dense dual active-set method (Goldfarb–Idnani 1983) specialised to this problem.
//!
//! Nothing here allocates after [`MpcTracker::new`] or reads a clock. See `docs/mpc.md`.

mod config;
mod error;
mod exact;
pub mod model;
mod prediction;
mod problem;
pub mod profile;
mod sequential;
mod tracker;

pub use config::{AxisBounds, MpcConfig, MpcJerkWeighting, MpcSolverKind, PositioningSetpoint};
pub use error::MpcError;
pub use exact::{ExactOutcome, ExactSolver, ExactStatus, WarmStart};
pub use prediction::Prediction;
pub use problem::{AxisQp, MpcProblem};
pub use sequential::SequentialSolver;
pub use tracker::{AxisSolveStatus, MpcSetpoint, MpcSolution, MpcStats, MpcTracker};

use nalgebra::{SMatrix, SVector};

/// Number of prediction steps (states x_1..x_40).
pub const HORIZON_LEN: usize = 40;
/// Number of move-blocked input variables per axis (Eq. 13).
pub const N_BLOCKS: usize = 11;
/// Move blocking (Eq. 13): how many consecutive step inputs each variable holds.
pub const BLOCKING: [usize; N_BLOCKS] = [1, 1, 1, 1, 1, 5, 5, 5, 5, 5, 10];
/// Length of the first prediction step (the tracker's own period), s.
pub const DT_FIRST_S: f64 = 0.01;
/// Length of prediction steps 1..39, s.
pub const DT_REST_S: f64 = 0.2;
/// Number of stacked predicted state entries per axis: 40 states × (p, v, a).
pub const N_STACKED: usize = 3 * HORIZON_LEN;
/// Number of inequality constraints per axis: v and a of x_1..x_40, both sides.
pub const N_CONSTRAINTS: usize = 4 * HORIZON_LEN;

/// One axis' state (p, v, a): m, m/s, m/s².
pub type AxisState = SVector<f64, 3>;
/// The move-blocked jerk inputs of one axis, m/s³.
pub type BlockInputs = SVector<f64, N_BLOCKS>;
/// States x_1..x_40 of one axis stacked as (p_1, v_1, a_1, p_2, …, a_40).
pub type StackedStates = SVector<f64, N_STACKED>;
/// The condensed 11×11 Hessian of one axis.
pub type BlockHessian = SMatrix<f64, N_BLOCKS, N_BLOCKS>;
