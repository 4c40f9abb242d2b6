//! The simulated multirotor: rigid body, emulated flight controller and motors, in the wind —
//! stepped at the physics rate. The [`crate::world::World`] steps it and handles what happens
//! around each step (ground, contact, camera frames).

use crate::flight_controller::FlightController;
use crate::rigid_body::{BodyInputs, RigidBody};
use crate::vehicle::VehicleConfig;
use crate::wind::{Wind, WindConfig};
use alight_control::attitude::AttitudeGains;
use alight_msgs::{AttitudeCommand, Time, UavState};

/// The multirotor in its air.
#[derive(Debug, Clone)]
pub struct Airframe {
    body: RigidBody,
    state: UavState,
    flight_controller: FlightController,
    wind: Wind,
    period: Time,
    dt: f64,
}

impl Airframe {
    /// The `vehicle` with the flight controller's `attitude` gains in `wind`, stepped at
    /// `physics_rate_hz`, at `state`, for the trial `seed`.
    pub fn new(
        vehicle: &VehicleConfig,
        attitude: &AttitudeGains,
        wind: &WindConfig,
        physics_rate_hz: f64,
        seed: u64,
        state: UavState,
    ) -> Self {
        let period = Time::period_of_hz(physics_rate_hz);
        let dt = period.as_secs_f64();
        Airframe {
            body: RigidBody::new(vehicle),
            state,
            flight_controller: FlightController::new(vehicle, attitude),
            wind: Wind::new(wind, seed, dt),
            period,
            dt,
        }
    }

    /// The physics period.
    pub fn period(&self) -> Time {
        self.period
    }

    /// The true state.
    pub fn state(&self) -> &UavState {
        &self.state
    }

    /// The true state, for contact handling.
    pub fn state_mut(&mut self) -> &mut UavState {
        &mut self.state
    }

    /// The wind's velocity now, world frame, m/s.
    pub fn wind_velocity(&self) -> alight_msgs::Vec3 {
        self.wind.velocity()
    }

    /// Hand the flight controller a new attitude target.
    pub fn set_command(&mut self, command: AttitudeCommand) {
        self.flight_controller.set_command(command);
    }

    /// One physics step: flight-controller tick (attitude loop, mixer, motors), RK4 of the rigid
    /// body in the current wind, then the gusts advance.
    pub fn step(&mut self) {
        let (thrust_n, moments_nm) = self.flight_controller.step(&self.state, self.dt);
        let inputs = BodyInputs {
            thrust_n,
            moments_nm,
            wind_w: self.wind.velocity(),
        };
        self.body.step(&mut self.state, &inputs, self.dt);
        self.wind.step();
    }
}
