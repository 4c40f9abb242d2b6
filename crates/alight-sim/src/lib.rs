//! # alight-sim
//!
//! The world in which the alight stack flies: deterministic, seeded, and apart from the stack it
//! tests (this crate depends on no part of the stack but what a flight controller runs — the
//! attitude loop and mixer of `alight-control` — and the camera models of `alight-vision`).
//!
//! - [`rigid_body`]: hexacopter rigid body on SO(3) (Eq. 14), RK4 at the physics rate (1 kHz);
//! - [`vehicle`]: F550-class parameters, first-order motors, rotor thrust and drag torque, body drag;
//! - [`wind`]: mean wind plus seeded first-order Gauss–Markov gusts;
//! - [`flight_controller`]: the attitude loop (Eq. 16) and mixer (Eq. 15) a PixHawk would run;
//! - [`airframe`]: the three together, stepped at the physics rate;
//! - [`track`], [`car`]: the roads and a kinematic car-like model driving them;
//! - [`contact`]: the car as a solid box, touchdown on its roof, crashes;
//! - [`sensors`]: the rangefinder, the camera (rendered images or the stand-in's detections) and
//!   the faults injected into any detection stream;
//! - [`world`]: all of it, stepped one control period at a time ([`World::advance`]).
//!
//! Frames: world ENU (m), body FLU. Time: [`alight_msgs::Time`], integer nanoseconds.
//! Randomness: every noise source has its own seeded ChaCha stream ([`rng::stream`]).

pub mod airframe;
pub mod car;
pub mod contact;
pub mod flight_controller;
pub mod rigid_body;
pub mod rng;
pub mod sensors;
pub mod track;
pub mod vehicle;
pub mod wind;
pub mod world;

pub use world::{ContactEvent, PadTruth, World, WorldCamera, WorldConfig, WorldError};
