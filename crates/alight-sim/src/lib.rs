//! # alight-sim
//!
//! The deterministic simulator in which the alight stack flies (DESIGN.md §4):
//! - [`rigid_body`]: hexacopter rigid body on SO(3) (Eq. 14), RK4 at the physics rate (1 kHz);
//! - [`vehicle`]: F550-class parameters, first-order motors, rotor thrust and drag torque, body drag;
//! - [`wind`]: mean wind plus seeded first-order Gauss–Markov gusts;
//! - [`flight_controller`]: the attitude loop (Eq. 16) and mixer (Eq. 15) a PixHawk would run;
//! - [`track`], [`car`]: the MBZIRC 2017 figure 8 and a kinematic car-like model driving it;
//! - [`scenario`]: the TOML scenario, validated, with documented defaults;
//! - [`trial`]: a trial is a pure function of (scenario, seed) → [`TrialResult`].
//!
//! Frames: world ENU (m), body FLU. Time: [`alight_msgs::Time`], integer nanoseconds.
//! Randomness: every noise source has its own seeded ChaCha stream ([`rng::stream`]).

pub mod airframe;
pub mod camera_standin;
pub mod car;
pub mod contact;
pub mod eval_estimation;
pub mod eval_vision;
pub mod flight_controller;
pub mod log;
pub mod mission;
pub mod oracle;
pub use alight_render as render;
pub mod rendered_camera;
pub mod report;
pub mod rigid_body;
pub mod rng;
pub mod scenario;
pub mod track;
pub mod trial;
pub mod vehicle;
pub mod wind;

pub use scenario::{Scenario, ScenarioError, Task};
pub use trial::{Trial, TrialOptions, TrialResult};
