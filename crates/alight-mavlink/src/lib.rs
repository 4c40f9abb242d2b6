//! # alight-mavlink
//!
//! The edge between the stack and a MAVLink flight controller, as pure code (time passed in, no
//! I/O), so that it can be tested without a link and the same rules serve the companion side
//! (`alight fly`) and the simulator's emulation of a vehicle:
//!
//! - [`frames`]: world ENU / body FLU (the stack's) ↔ local NED / body FRD (MAVLink's), only here;
//! - [`profile`]: what differs between PX4 and ArduPilot — the custom-mode numbers of the offboard
//!   and hold modes, how they read the attitude target's thrust and body rates;
//! - [`command`]: the stack's attitude command as `SET_ATTITUDE_TARGET`, against the autopilot's
//!   own yaw;
//! - [`thrust`]: newtons ↔ the normalised thrust in [0, 1] a flight controller takes (thrust
//!   curve, battery compensation, hover throttle learned in flight);
//! - [`timesync`]: the autopilot's clock mapped to the stack's from TIMESYNC round trips;
//! - [`supervisor`]: when the companion may command, when it must stop, which mode it asks for;
//! - [`telemetry`]: `ODOMETRY`, `GPS_RAW_INT`, `DISTANCE_SENSOR` ↔ the stack's sensor messages;
//! - [`landing_target`]: `LANDING_TARGET` as ArduPilot (body vector) and PX4 (local position)
//!   take it;
//! - [`precland`]: the stock precision landings the simulator's vehicle emulates;
//! - [`vehicle`]: the PX4 and ArduPilot rules a simulated vehicle obeys (offboard entry and loss,
//!   guided timeout, thrust semantics, angle boost, refused disarm on a moving roof);
//! - [`wire`]: MAVLink 2 frames to and from bytes (the `mavlink` crate's codec), garbage counted;
//! - [`link`]: the `--connect` grammar and a non-blocking UDP link.

pub mod command;
pub mod frames;
pub mod landing_target;
pub mod link;
pub mod precland;
pub mod profile;
pub mod supervisor;
pub mod telemetry;
pub mod thrust;
pub mod timesync;
pub mod vehicle;
pub mod wire;

pub use mavlink;

pub use command::{AttitudeTarget, CommandEncoder};
pub use profile::{AutopilotKind, FlightMode};
pub use supervisor::{Actions, Ending, Stage, Supervisor, SupervisorConfig};
pub use thrust::{ThrustModel, ThrustModelConfig};
pub use timesync::ClockSync;
