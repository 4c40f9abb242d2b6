//! # alight-control
//!
//! The control half of the pipeline:
//! - [`mpc`]: the MPC trajectory tracker of §8 (Eq. 10–13) with the paper's sequential closed-form
//!   solver (Algorithm 1) and an exact constrained solver; it integrates its own "virtual UAV" at
//!   100 Hz and outputs a feasible [`alight_msgs::Reference`];
//! - [`so3`]: SO(3) state feedback (Eq. 17–18) → [`alight_msgs::AttitudeCommand`];
//! - [`attitude`]: the attitude loop (Eq. 16) a flight controller runs;
//! - [`mixer`]: the hexacopter allocation (Eq. 15) and its pseudo-inverse.
//!
//! Frames: world ENU, body FLU; SI units. Nothing here reads a clock or allocates after `new`.

pub mod attitude;
pub mod mixer;
pub mod mpc;
pub mod so3;
