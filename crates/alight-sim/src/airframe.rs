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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rigid_body::BodyInputs;
    use crate::vehicle::Motors;
    use alight_msgs::{Quat, Vec3, GRAVITY_MPS2};

    /// How the reference pushes the body over a sub-step.
    #[derive(Clone, Copy)]
    enum Hold {
        /// The exact mean of the motors' thrust over the sub-step.
        Mean,
        /// The thrust reached at the sub-step's end (the first-order error).
        End,
    }

    /// The same model integrated finely: the flight controller's rotor commands once per
    /// physics step (as the firmware), the motors and the rigid body in `sub` sub-steps.
    fn reference(command: AttitudeCommand, ms: usize, sub: usize, hold: Hold) -> Vec<UavState> {
        let vehicle = VehicleConfig::default();
        let mut fc = FlightController::new(&vehicle, &AttitudeGains::default());
        fc.set_command(command);
        let body = RigidBody::new(&vehicle);
        let hover = vehicle.mass_kg * GRAVITY_MPS2;
        let mut motors = Motors::new(&vehicle, hover / 6.0);
        let mut s = UavState::at_rest(Vec3::new(0.0, 0.0, 50.0));
        let h = 1e-3 / sub as f64;
        let mut out = Vec::with_capacity(ms);
        for _ in 0..ms {
            let cmd = fc.rotor_commands(&s);
            for _ in 0..sub {
                let mean = motors.step(&cmd, h);
                let f = match hold {
                    Hold::Mean => mean,
                    Hold::End => *motors.thrusts(),
                };
                let (thrust_n, moments_nm) = fc.wrench(&f);
                let u = BodyInputs {
                    thrust_n,
                    moments_nm,
                    wind_w: Vec3::zeros(),
                };
                body.step(&mut s, &u, h);
            }
            out.push(s);
        }
        out
    }

    fn airframe(command: AttitudeCommand, ms: usize) -> Vec<UavState> {
        let v = VehicleConfig::default();
        let mut a = Airframe::new(
            &v,
            &AttitudeGains::default(),
            &WindConfig::default(),
            1000.0,
            1,
            UavState::at_rest(Vec3::new(0.0, 0.0, 50.0)),
        );
        a.set_command(command);
        (0..ms)
            .map(|_| {
                a.step();
                *a.state()
            })
            .collect()
    }

    /// The largest attitude (rad) and position (m) differences along two trajectories.
    fn errors(a: &[UavState], b: &[UavState]) -> (f64, f64) {
        a.iter().zip(b).fold((0.0, 0.0), |(att, pos), (a, b)| {
            (
                f64::max(att, a.q_wb.angle_to(&b.q_wb)),
                f64::max(pos, (a.p_w - b.p_w).norm()),
            )
        })
    }

    #[test]
    fn the_motors_mean_thrust_matches_a_fine_integration() {
        let hover = 3.0 * GRAVITY_MPS2;
        for (roll_deg, thrust) in [(10.0f64, hover), (40.0, 1.6 * hover)] {
            let command = AttitudeCommand {
                q_wb: Quat::from_euler_angles(roll_deg.to_radians(), 0.0, 0.0),
                thrust_n: thrust,
                ..AttitudeCommand::level(thrust)
            };
            let truth = reference(command, 400, 100, Hold::Mean);
            let (att, pos) = errors(&airframe(command, 400), &truth);
            // Holding the end-of-step thrust over each 1 ms step is off by milliradians; the
            // step's mean thrust by far less.
            let (att_end, pos_end) = errors(&reference(command, 400, 1, Hold::End), &truth);
            println!("{roll_deg}°: mean {att} rad {pos} m, end of step {att_end} rad {pos_end} m");
            assert!(
                att_end > 5e-4,
                "{roll_deg}°: end-of-step error {att_end} rad"
            );
            assert!(
                att < 0.05 * att_end,
                "{roll_deg}°: {att} rad vs {att_end} rad"
            );
            assert!(pos < 1e-3, "{roll_deg}°: {pos} m");
        }
    }
}
