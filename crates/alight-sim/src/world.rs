//! The world: the multirotor in its air, the car on its road, the ground and the roof, and the
//! sensors that show them to the stack. It knows nothing of the stack: it takes attitude commands
//! and yields sensor readings, camera images (or the stand-in's detections) and contact events.
//!
//! Stepping: [`World::advance`] runs the physics for one control period (`physics_rate_hz / 100`
//! steps, each one flight-controller tick, one wind step, one RK4 step of the rigid body), checks
//! the contact between the legs and the roof or the ground after every step, holds the legs on the
//! ground before take-off, and exposes the camera's frames at their times. It allocates nothing.
//! The rangefinder is read at the end of each period.
//!
//! After a landing the trial may ask the world to hold the UAV on the roof
//! ([`World::hold_on_roof`]): the magnets keep it where it touched, moving with the car, and the
//! sensors go on, so the stack's own touchdown detection is exercised.

use crate::airframe::Airframe;
use crate::car::{CarConfig, CarTrajectory};
use crate::contact::{check_contact, Contact, ContactConfig};
use crate::sensors::camera::{CameraSensorConfig, CameraSource};
use crate::sensors::fc_odometry::{FcOdometryConfig, FcOdometrySim};
use crate::sensors::rangefinder::{RangefinderConfig, RangefinderSim};
use crate::sensors::rendered::RenderedCamera;
use crate::sensors::rtk::{RtkConfig, RtkSim};
use crate::sensors::standin::{CameraStandIn, CameraStandInError};
use crate::vehicle::VehicleConfig;
use crate::wind::WindConfig;
use alight_control::attitude::AttitudeGains;
use alight_msgs::road::Track;
use alight_msgs::{AttitudeCommand, CarState, FcOdometry, GnssFix, Time, UavState, Vec3};
use alight_render::{RenderConfig, RenderError};

/// The world's configuration: the tables of a scenario that describe the world.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldConfig {
    /// Physics (rigid body, motors, flight controller) rate, Hz.
    pub physics_rate_hz: f64,
    /// The multirotor.
    pub vehicle: VehicleConfig,
    /// The flight controller's attitude loop.
    pub attitude: AttitudeGains,
    /// The wind.
    pub wind: WindConfig,
    /// The car, its road and the pad's height.
    pub car: CarConfig,
    /// The car's body, the pad's size, the landing gear and the touchdown rules.
    pub contact: ContactConfig,
    /// The rangefinder.
    pub rangefinder: RangefinderConfig,
    /// The camera (calibration, mount, rate, stand-in model, faults).
    pub camera: CameraSensorConfig,
    /// The rendered scene; its pattern square and car box are the contact table's
    /// (see [`WorldConfig::render_config`]).
    pub render: RenderConfig,
    /// Whether the camera yields rendered images or the stand-in's detections.
    pub camera_source: CameraSource,
    /// Render each frame on rayon's pool (the images are the same).
    pub parallel_render: bool,
    /// The flight controller's odometry (§7).
    pub fc_odometry: FcOdometryConfig,
    /// The RTK receiver (§7).
    pub rtk: RtkConfig,
}

/// The true pad and its pattern, from the tables that state them (`car.pad_height_m`,
/// `contact.pad_size_m`, `vision.render.pattern`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PadTruth {
    /// Height of the pad above the ground, m.
    pub height_m: f64,
    /// Side of the white square, m.
    pub size_m: f64,
    /// Outer diameter of the black ring, m.
    pub ring_outer_diameter_m: f64,
    /// Width of the ring, m.
    pub ring_width_m: f64,
    /// Tip-to-tip length of the cross's bars, m.
    pub cross_length_m: f64,
    /// Width of the cross's bars, m.
    pub cross_width_m: f64,
}

impl WorldConfig {
    /// The true pad.
    pub fn pad(&self) -> PadTruth {
        let p = &self.render.pattern;
        PadTruth {
            height_m: self.car.pad_height_m,
            size_m: self.contact.pad_size_m,
            ring_outer_diameter_m: p.ring_outer_diameter_m,
            ring_width_m: p.ring_width_m,
            cross_length_m: p.cross_length_m,
            cross_width_m: p.cross_width_m,
        }
    }

    /// The renderer's configuration: `render` with the pattern's square and the car's box from
    /// the contact table, where the scenario states them.
    pub fn render_config(&self) -> RenderConfig {
        let mut r = self.render.clone();
        r.pattern.square_m = self.contact.pad_size_m;
        r.car.length_m = self.contact.car_length_m;
        r.car.width_m = self.contact.car_width_m;
        r
    }

    /// The road the car drives.
    pub fn track(&self) -> Track {
        self.car.track()
    }

    /// Every out-of-range value, each message naming its key.
    pub fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        let rate = self.physics_rate_hz;
        if !(200.0..=10_000.0).contains(&rate)
            || (1e9 / rate).round() as i64 % 1_000 != 0
            || (1e7 as i64) % ((1e9 / rate).round() as i64) != 0
        {
            out.push(format!(
                "physics_rate_hz must be in [200, 10000] and divide the 100 Hz control period evenly, got {rate}"
            ));
        }
        out.extend(self.vehicle.problems());
        out.extend(self.wind.problems());
        out.extend(self.car.problems());
        out.extend(self.camera.problems());
        out.extend(self.contact.problems());
        out.extend(self.fc_odometry.problems());
        out.extend(self.rtk.problems());
        out.extend(self.rangefinder.problems());
        let attitude = [
            (
                "attitude_gain_roll_pitch",
                self.attitude.attitude_gain_roll_pitch,
            ),
            ("attitude_gain_yaw", self.attitude.attitude_gain_yaw),
            ("rate_gain_roll_pitch", self.attitude.rate_gain_roll_pitch),
            ("rate_gain_yaw", self.attitude.rate_gain_yaw),
        ];
        for (k, v) in attitude {
            if !(v > 0.0 && v.is_finite()) {
                out.push(format!("attitude.{k} must be > 0, got {v}"));
            }
        }
        if let Err(e) = self.render_config().validate() {
            // The renderer names its keys `render.…`: in a scenario they are `vision.render.…`.
            out.push(match e.strip_prefix("render.") {
                Some(rest) => format!("vision.render.{rest}"),
                None => format!("vision.render: {e}"),
            });
        }
        let pad = self.pad();
        if pad.ring_outer_diameter_m > pad.size_m {
            out.push(format!(
                "vision.render.pattern.ring_outer_diameter_m ({}) must fit in the pad \
                 (contact.pad_size_m = {})",
                pad.ring_outer_diameter_m, pad.size_m
            ));
        }
        out
    }
}

/// Why a world could not be built.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// Values out of range.
    #[error("{}", problems.join("; "))]
    Invalid {
        /// One message per problem, each naming its key.
        problems: Vec<String>,
    },
    /// The camera stand-in rejected its configuration.
    #[error(transparent)]
    Camera(#[from] CameraStandInError),
    /// The renderer rejected its configuration.
    #[error("vision.render: {0}")]
    Render(#[from] RenderError),
}

/// The camera the world carries.
pub enum WorldCamera {
    /// Detections without images.
    StandIn(Box<CameraStandIn>),
    /// Rendered images.
    Rendered(Box<RenderedCamera>),
}

/// A contact that ends a flight: when, and what.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactEvent {
    /// The physics step's time.
    pub at: Time,
    /// Landed, fell off or crashed.
    pub contact: Contact,
}

/// The world (module docs).
pub struct World {
    airframe: Airframe,
    car: CarTrajectory,
    contact: ContactConfig,
    rangefinder: RangefinderSim,
    /// The rangefinder's reading of the state at `t`.
    range_m: Option<f64>,
    camera: WorldCamera,
    next_frame: Time,
    t: Time,
    physics_steps: u32,
    airborne: bool,
    /// The roof's height (the pad's, `car.pad_height_m`).
    roof_z: f64,
    fc_odometry: FcOdometrySim,
    rtk: RtkSim,
    /// After a landing the magnets hold the UAV on the roof (module docs).
    held: Option<HeldOnRoof>,
}

/// Where the magnets hold the UAV on the roof: its centre in the car's frame and its yaw
/// against the car's heading.
#[derive(Debug, Clone, Copy, PartialEq)]
struct HeldOnRoof {
    along_m: f64,
    left_m: f64,
    yaw_rad: f64,
}

impl World {
    /// The world of `config` for the trial `seed`, the UAV at `start` (its legs' bottom at
    /// `start.p_w.z − contact.leg_length_m`), the car driven for `duration` plus a margin. The
    /// stand-in's simulated localizer assumes the pad `assumed_pad_height_m` up (the stack's
    /// belief). Allocates everything the world will need.
    pub fn new(
        config: &WorldConfig,
        seed: u64,
        start: UavState,
        duration: Time,
        control_period: Time,
        assumed_pad_height_m: f64,
    ) -> Result<Self, WorldError> {
        let problems = config.problems();
        if !problems.is_empty() {
            return Err(WorldError::Invalid { problems });
        }
        let physics_period = Time::period_of_hz(config.physics_rate_hz);
        let physics_steps = (control_period.as_nanos() / physics_period.as_nanos()).max(1) as u32;
        let car = CarTrajectory::simulate(
            &config.car,
            seed,
            duration + Time::from_secs_f64(12.0),
            control_period,
        );
        let camera = match config.camera_source {
            CameraSource::StandIn => WorldCamera::StandIn(Box::new(CameraStandIn::new(
                &config.camera,
                config.pad().ring_outer_diameter_m,
                assumed_pad_height_m,
                seed,
            )?)),
            CameraSource::Rendered => {
                let camera = config
                    .camera
                    .intrinsics
                    .to_camera()
                    .map_err(|e| RenderError::Config(e.to_string()))?;
                WorldCamera::Rendered(Box::new(RenderedCamera::new(
                    &config.render_config(),
                    &camera,
                    &config.camera.mount,
                    config.camera.rate_hz,
                    Some(&config.track()),
                    seed,
                    config.parallel_render,
                )?))
            }
        };
        let mut airframe = Airframe::new(
            &config.vehicle,
            &config.attitude,
            &config.wind,
            config.physics_rate_hz,
            seed,
            start,
        );
        airframe.set_command(AttitudeCommand::level(
            config.vehicle.mass_kg * alight_msgs::GRAVITY_MPS2,
        ));
        Ok(World {
            airborne: start.p_w.z > config.contact.leg_length_m + 0.5,
            airframe,
            car,
            contact: config.contact.clone(),
            rangefinder: RangefinderSim::new(&config.rangefinder, seed),
            range_m: None,
            camera,
            next_frame: Time::ZERO,
            t: Time::ZERO,
            physics_steps,
            roof_z: config.car.pad_height_m,
            fc_odometry: FcOdometrySim::new(&config.fc_odometry, seed),
            rtk: RtkSim::new(&config.rtk, seed),
            held: None,
        }
        .with_first_reading())
    }

    fn with_first_reading(mut self) -> Self {
        self.read_rangefinder();
        self
    }

    /// The flight controller's next odometry message that arrived by now.
    pub fn poll_odometry(&mut self) -> Option<FcOdometry> {
        self.fc_odometry.poll(self.t)
    }

    /// The RTK receiver's next fix that arrived by now.
    pub fn poll_rtk(&mut self) -> Option<GnssFix> {
        self.rtk.poll(self.t)
    }

    /// The flight controller's true compass offset now, rad (for evaluations).
    pub fn fc_yaw_offset_rad(&self) -> f64 {
        self.fc_odometry.yaw_offset_rad()
    }

    /// Simulated time.
    pub fn time(&self) -> Time {
        self.t
    }

    /// The UAV's true state.
    pub fn uav_state(&self) -> &UavState {
        self.airframe.state()
    }

    /// The car's motion over the trial.
    pub fn car(&self) -> &CarTrajectory {
        &self.car
    }

    /// The car's true state at `t`.
    pub fn car_state(&self, t: Time) -> CarState {
        self.car.interpolated_state(t)
    }

    /// The wind now, world frame, m/s.
    pub fn wind(&self) -> Vec3 {
        self.airframe.wind_velocity()
    }

    /// The rangefinder's reading now (taken at the end of each period, and on placing the UAV).
    pub fn rangefinder(&self) -> Option<f64> {
        self.range_m
    }

    fn read_rangefinder(&mut self) {
        let car = self.car.interpolated_state(self.t);
        self.range_m = self
            .rangefinder
            .read(self.t, &self.contact, self.airframe.state(), &car);
    }

    /// The camera.
    pub fn camera(&self) -> &WorldCamera {
        &self.camera
    }

    /// The camera, to take its frames.
    pub fn camera_mut(&mut self) -> &mut WorldCamera {
        &mut self.camera
    }

    /// Whether the UAV has left the ground since the start.
    pub fn airborne(&self) -> bool {
        self.airborne
    }

    /// Put the UAV at `state` (before the first period: a task that starts in flight, above the
    /// car the world has driven).
    pub fn place_uav(&mut self, state: UavState) {
        *self.airframe.state_mut() = state;
        self.airborne = state.p_w.z > self.contact.leg_length_m + 0.5;
        self.read_rangefinder();
    }

    /// After a landing: the magnets hold the UAV where it touched the roof; from now on it moves
    /// with the car, level, whatever it commands, and the sensors go on reading (so the stack's
    /// touchdown detection can be measured).
    pub fn hold_on_roof(&mut self) {
        let car = self.car.interpolated_state(self.t);
        let state = self.airframe.state();
        let d = state.p_w - car.p_w;
        let (s, c) = car.heading.sin_cos();
        let (_, _, yaw) = state.q_wb.euler_angles();
        self.held = Some(HeldOnRoof {
            along_m: c * d.x + s * d.y,
            left_m: -s * d.x + c * d.y,
            yaw_rad: yaw - car.heading,
        });
        self.hold_at(self.t);
        self.read_rangefinder();
    }

    /// Whether the magnets hold the UAV on the roof.
    pub fn held_on_roof(&self) -> bool {
        self.held.is_some()
    }

    fn hold_at(&mut self, t: Time) {
        let Some(h) = self.held else {
            return;
        };
        let car = self.car.interpolated_state(t);
        let (s, c) = car.heading.sin_cos();
        let offset = Vec3::new(
            c * h.along_m - s * h.left_m,
            s * h.along_m + c * h.left_m,
            self.contact.leg_length_m,
        );
        *self.airframe.state_mut() = UavState {
            p_w: car.p_w + offset,
            v_w: car.v_w(),
            q_wb: alight_msgs::Quat::from_euler_angles(0.0, 0.0, car.heading + h.yaw_rad),
            omega_b: Vec3::new(0.0, 0.0, car.speed * car.curvature),
        };
    }

    /// Hand the flight controller a new attitude target (held until the next).
    pub fn set_command(&mut self, command: AttitudeCommand) {
        self.airframe.set_command(command);
    }

    /// One control period of physics (module docs); the contact that ended the flight, if any
    /// (the world stops at that physics step).
    pub fn advance(&mut self) -> Option<ContactEvent> {
        let leg = self.contact.leg_length_m;
        // The §7 sensors see the state at the period's start (their rates are at most 100 Hz).
        let state = *self.airframe.state();
        self.fc_odometry.sample(self.t, &state);
        self.rtk.sample(self.t, &state);
        let mut physics_t = self.t;
        if self.held.is_some() {
            for _ in 0..self.physics_steps {
                physics_t = physics_t + self.airframe.period();
                self.hold_at(physics_t);
                self.capture_due(physics_t);
            }
            self.t = physics_t;
            self.read_rangefinder();
            return None;
        }
        for _ in 0..self.physics_steps {
            let previous_leg_z = self.airframe.state().p_w.z - leg;
            self.airframe.step();
            physics_t = physics_t + self.airframe.period();
            // Legs more than a millimetre above the roof and the ground touch nothing (the test
            // `check_contact` makes first), so the car need not be sampled.
            let leg_z = self.airframe.state().p_w.z - leg;
            if leg_z <= self.roof_z.max(0.0) + 1e-3 {
                let car = self.car.interpolated_state(physics_t);
                if let Some(contact) = check_contact(
                    &self.contact,
                    self.airframe.state(),
                    previous_leg_z,
                    &car,
                    &car.v_w(),
                    self.airborne,
                ) {
                    self.t = physics_t;
                    return Some(ContactEvent {
                        at: physics_t,
                        contact,
                    });
                }
            }
            // The ground holds the UAV before take-off (legs on the ground).
            let state = self.airframe.state_mut();
            if state.p_w.z < leg {
                state.p_w.z = leg;
                if state.v_w.z < 0.0 {
                    state.v_w = Vec3::zeros();
                }
            }
            self.airborne |= state.p_w.z > leg + 0.5;
            self.capture_due(physics_t);
        }
        self.t = physics_t;
        self.read_rangefinder();
        None
    }

    /// Expose the camera's frames due by `physics_t`.
    fn capture_due(&mut self, physics_t: Time) {
        let state = *self.airframe.state();
        match &mut self.camera {
            WorldCamera::StandIn(c) => {
                c.capture_due(&mut self.next_frame, physics_t, &state, &self.car)
            }
            WorldCamera::Rendered(c) => {
                c.capture_due(&mut self.next_frame, physics_t, &state, &self.car)
            }
        }
    }
}
