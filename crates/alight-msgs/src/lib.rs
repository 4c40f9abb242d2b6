//! # alight-msgs
//!
//! Plain data that flows between the stages of the alight pipeline: time, UAV state, references,
//! attitude commands, time-stamped trajectories and the car's ground truth.
//!
//! Conventions:
//! - world frame ENU (x east, y north, z up), metres, origin at the arena centre;
//! - body frame FLU (x forward, y left, z up), thrust along +b3;
//! - `q_wb` rotates body vectors into the world frame;
//! - roads ([`road::Track`]): the known geometry of the car's track, shared by the simulator and
//!   the estimator's track prior;
//! - SI units everywhere; time is integer nanoseconds ([`Time`]), so multi-rate schedules are exact.
//!
//! No logic lives here beyond constructors, conversions and interpolation.

mod car;
pub mod check;
mod command;
mod detection;
pub mod history;
mod reference;
pub mod road;
pub mod road_spec;
pub mod road_spline;
pub mod sensors;
mod state;
mod time;
mod trajectory;

pub use car::CarState;
pub use command::AttitudeCommand;
pub use detection::PadDetection;
pub use history::{Lookup, StateHistory};
pub use reference::Reference;
pub use sensors::{FcOdometry, GnssFix, GpsFixType};
pub use state::UavState;
pub use time::Time;
pub use trajectory::{Trajectory, TrajectoryError, TrajectorySample};

/// Standard gravity, m/s².
pub const GRAVITY_MPS2: f64 = 9.80665;

/// Three-vector of f64 (world or body frame; the field name says which).
pub type Vec3 = nalgebra::Vector3<f64>;
/// Unit quaternion (rotation).
pub type Quat = nalgebra::UnitQuaternion<f64>;
