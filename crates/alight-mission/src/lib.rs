//! # alight-mission
//!
//! The onboard stack's top: the landing mission (§5) and the configuration of the whole stack.
//! - [`phase`]: the phases of Fig. 8;
//! - [`machine`]: the state machine as a pure transition function, every threshold in
//!   [`config::MissionConfig`];
//! - [`ambush`]: the plan for a car too fast to follow through the turns: meet it at the next
//!   straight, co-moving;
//! - [`approach`]: MPC set points from the car prediction, including the meeting point M (Fig. 9);
//! - [`pilot`]: the [`Pilot`] trait, the seam where a simulator or a vehicle drives the stack;
//! - [`autopilot`]: the [`Autopilot`] that runs estimator, predictor, state machine, MPC and SO(3)
//!   controller at their rates from time-stamped inputs — the same code in simulation and on a
//!   vehicle;
//! - [`pilots`]: small pilots (hover, step, follow) that exercise parts of the stack;
//! - [`stack`]: the stack's one configuration, [`StackConfig`];
//! - [`touchdown`]: when the legs are on the roof (the motors go off), without trusting the
//!   rangefinder alone;
//! - [`companion`]: the stack behind a MAVLink flight controller's edge (clock, supervision,
//!   telemetry in, attitude targets out), pure;
//! - [`state_source`]: the UAV state the stack flies on (§7: fused from the sensors, the flight
//!   controller's as it is, or a simulator's truth for comparison).
//!
//! Frames: world ENU, m; heights are above the ground. Time: [`alight_msgs::Time`] arguments.

pub mod ambush;
pub mod approach;
pub mod autopilot;
pub mod companion;
pub mod config;
pub mod machine;
pub mod phase;
pub mod pilot;
pub mod pilots;
pub mod stack;
pub mod state_source;
pub mod touchdown;

pub use autopilot::{Autopilot, AutopilotError};
pub use config::{MissionConfig, SearchStrategy};
pub use phase::Phase;
pub use pilot::{Pilot, PilotInputs, PilotOutput};
pub use stack::{AirframeConfig, PadConfig, RoadConfig, StackConfig, StackConfigError};
pub use state_source::{StateSource, UavSensors};
