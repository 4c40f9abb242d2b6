//! # alight-mission
//!
//! The landing mission (§5, DESIGN.md §3.6):
//! - [`phase`]: the phases of Fig. 8;
//! - [`machine`]: the state machine as a pure transition function, every threshold in
//!   [`config::MissionConfig`];
//! - [`approach`]: MPC set points from the car prediction, including the meeting point M (Fig. 9);
//! - [`autopilot`]: the [`Autopilot`] that runs estimator, predictor, state machine, MPC and SO(3)
//!   controller at their rates from time-stamped inputs — the same code in simulation and on a
//!   vehicle.
//!
//! Frames: world ENU, m; heights are above the ground. Time: [`alight_msgs::Time`] arguments.

pub mod approach;
pub mod autopilot;
pub mod config;
pub mod machine;
pub mod phase;

pub use autopilot::{Autopilot, AutopilotError, AutopilotInputs, AutopilotOutput};
pub use config::{MissionConfig, SearchStrategy};
pub use phase::Phase;
