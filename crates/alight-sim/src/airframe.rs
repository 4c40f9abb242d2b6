//! The simulated multirotor: rigid body, emulated flight controller and motors, in the wind —
//! stepped at the physics rate. Shared by the task trials and the mission trial, which differ
//! only in what they do around each step (ground handling, contact, camera frames).

use crate::flight_controller::FlightController;
use crate::rigid_body::{BodyInputs, RigidBody};
use crate::scenario::Scenario;
use crate::wind::Wind;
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
    /// From the scenario's vehicle, attitude gains and wind, at `state`, for the trial `seed`.
    pub fn new(scenario: &Scenario, seed: u64, state: UavState) -> Self {
        let period = Time::period_of_hz(scenario.physics_rate_hz);
        let dt = period.as_secs_f64();
        Airframe {
            body: RigidBody::new(&scenario.vehicle),
            state,
            flight_controller: FlightController::new(&scenario.vehicle, &scenario.attitude),
            wind: Wind::new(&scenario.wind, seed, dt),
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

    /// Flat ground at z = 0 holds the body (task trials; the mission handles its legs itself).
    pub fn ground_contact(&mut self) {
        self.body.ground_contact(&mut self.state);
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
