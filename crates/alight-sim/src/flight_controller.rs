//! Flight-controller emulation: what a PixHawk does with an attitude target. It runs the attitude
//! loop (Eq. 16) and the hexacopter mixer (Eq. 15) at the physics rate and drives the motors.

use crate::vehicle::{Motors, VehicleConfig};
use alight_control::attitude::{AttitudeController, AttitudeGains};
use alight_control::mixer::{HexaMixer, RotorThrusts};
use alight_msgs::{AttitudeCommand, UavState, Vec3, GRAVITY_MPS2};

/// The emulated flight controller and its motors.
#[derive(Debug, Clone)]
pub struct FlightController {
    attitude: AttitudeController,
    mixer: HexaMixer,
    motors: Motors,
    command: AttitudeCommand,
}

impl FlightController {
    /// Starts with the motors at hover thrust and a level, hover-thrust command.
    pub fn new(vehicle: &VehicleConfig, gains: &AttitudeGains) -> Self {
        let hover = vehicle.mass_kg * GRAVITY_MPS2;
        FlightController {
            attitude: AttitudeController::new(gains, vehicle.inertia()),
            mixer: vehicle.mixer(),
            motors: Motors::new(vehicle, hover / 6.0),
            command: AttitudeCommand::level(hover),
        }
    }

    /// Take a new attitude target (held until the next one).
    pub fn set_command(&mut self, command: AttitudeCommand) {
        self.command = command;
    }

    /// The rotor thrusts the attitude loop (Eq. 16) and the mixer (Eq. 15) command in `state`.
    pub fn rotor_commands(&self, state: &UavState) -> RotorThrusts {
        let moments = self.attitude.moments(state, &self.command);
        self.mixer.mix(self.command.thrust_n, &moments)
    }

    /// The collective thrust and body moments of the rotor thrusts `f`.
    pub fn wrench(&self, f: &RotorThrusts) -> (f64, Vec3) {
        let w = self.mixer.wrench(f);
        (w[0], Vec3::new(w[1], w[2], w[3]))
    }

    /// One flight-controller tick: attitude loop, mixer, motors. Returns the thrust and moments the
    /// rotors produce on average over this tick.
    pub fn step(&mut self, state: &UavState, dt: f64) -> (f64, Vec3) {
        let rotor_cmd = self.rotor_commands(state);
        let mean = self.motors.step(&rotor_cmd, dt);
        self.wrench(&mean)
    }
}
