//! The landing mission trial: (scenario, seed) → [`MissionReport`] (and optionally a
//! [`TrialLog`]).
//!
//! The UAV starts on the ground; the [`Autopilot`] (alight-mission) runs at 100 Hz on the true
//! UAV state, the camera stand-in's detections and the rangefinder, and commands the emulated
//! flight controller; the physics runs at 1 kHz with the car as a solid box. The trial ends on a
//! touchdown (landed or fell off), a crash, or the time limit.

use crate::airframe::Airframe;
use crate::camera_standin::CameraStandIn;
use crate::car::CarTrajectory;
use crate::contact::{check_contact, rangefinder, Contact, FallCause};
use crate::log::{LogRow, TrialLog};
use crate::oracle::oracle_landing_time;
use crate::rendered_camera::{CameraSource, RenderedCamera};
use crate::report::{MissionReport, Outcome};
use crate::scenario::Scenario;
use crate::track::{Track, TrackKind};
use crate::trial::{TrialError, CONTROL_PERIOD};
use alight_mission::{Autopilot, AutopilotInputs, Phase};
use alight_msgs::{AttitudeCommand, PadDetection, Time, UavState, Vec3};
use std::collections::BTreeMap;

/// Most detections handed to the autopilot in one control period.
const DETECTIONS_PER_PERIOD: usize = 8;

/// The source of pad detections.
enum Camera {
    StandIn(Box<CameraStandIn>),
    Rendered(Box<RenderedCamera>),
}

impl Camera {
    fn poll(&mut self, now: Time) -> Option<PadDetection> {
        match self {
            Camera::StandIn(c) => c.poll(now).map(|f| f.detection),
            Camera::Rendered(c) => c.poll(now),
        }
    }

    fn capture_due(&mut self, next: &mut Time, now: Time, uav: &UavState, car: &CarTrajectory) {
        match self {
            Camera::StandIn(c) => c.capture_due(next, now, uav, car),
            Camera::Rendered(c) => c.capture_due(next, now, uav, car),
        }
    }
}

/// How and when the trial ended; touchdown (error, relative speed) when landed.
#[derive(Debug, Clone, Copy)]
struct Ending {
    outcome: Outcome,
    at: Time,
    touchdown: Option<(f64, f64)>,
    fall: Option<FallCause>,
}

/// A running mission trial.
pub struct MissionTrial {
    name: String,
    seed: u64,
    scenario: Scenario,
    airframe: Airframe,
    car: CarTrajectory,
    camera: Camera,
    autopilot: Autopilot,
    detections: [PadDetection; DETECTIONS_PER_PERIOD],
    next_frame: Time,
    t: Time,
    end: Time,
    physics_steps: u32,
    motors_on: bool,
    airborne: bool,
    ending: Option<Ending>,
    phase_time: [Time; Phase::ALL.len()],
    log: Option<TrialLog>,
    last_range: Option<f64>,
}

impl MissionTrial {
    /// Set up (all allocation happens here); `log` keeps a row per control period.
    pub fn new(scenario: &Scenario, seed: u64, log: bool) -> Result<Self, TrialError> {
        let physics_period = Time::period_of_hz(scenario.physics_rate_hz);
        let physics_steps = (CONTROL_PERIOD.as_nanos() / physics_period.as_nanos()) as u32;
        let vehicle = &scenario.vehicle;
        let end = Time::from_secs_f64(scenario.arena.duration_s);
        let car = CarTrajectory::simulate(
            &scenario.car,
            seed,
            end + Time::from_secs_f64(10.0),
            CONTROL_PERIOD,
        );
        let c = &scenario.car;
        let road_for_render = Some(Track::of_kind(c.track, c.straight_length_m));
        let road = c
            .known_in_advance
            .then(|| Track::of_kind(c.track, c.straight_length_m));
        let regions = c.track == TrackKind::Mbzirc2017;
        let mut mission = scenario.mission.clone();
        mission.pad_height_m = c.pad_height_m;
        mission.leg_length_m = scenario.contact.leg_length_m;
        let autopilot = Autopilot::new(
            &mission,
            &scenario.estimator_for_flight(),
            &scenario.mpc,
            &scenario.controller,
            road,
            regions,
            vehicle.mass_kg,
            vehicle.max_thrust_n(),
        )
        .map_err(|e| match e {
            alight_mission::AutopilotError::Mpc(m) => TrialError::Mpc(m),
            alight_mission::AutopilotError::So3(s) => TrialError::So3(s),
        })?;
        let start = Vec3::from(scenario.arena.start_m);
        let mut state = UavState::at_rest(start);
        state.p_w.z = start.z + scenario.contact.leg_length_m;
        let mut airframe = Airframe::new(scenario, seed, state);
        airframe.set_command(AttitudeCommand::level(0.0));
        let empty = PadDetection {
            t_capture: Time::ZERO,
            p_w: Vec3::zeros(),
            pixel: [0.0; 2],
            ring_diameter_px: 0.0,
            sigma_m: 0.0,
        };
        let log = log.then(|| TrialLog {
            scenario: scenario.name.clone(),
            seed,
            phase_names: Phase::ALL.iter().map(|p| p.name()).collect(),
            rows: Vec::with_capacity((scenario.arena.duration_s * 100.0) as usize + 2),
        });
        Ok(MissionTrial {
            name: scenario.name.clone(),
            seed,
            scenario: scenario.clone(),
            airframe,
            car,
            camera: match scenario.vision.source {
                CameraSource::StandIn => {
                    Camera::StandIn(Box::new(CameraStandIn::new(&scenario.camera, seed)?))
                }
                CameraSource::Rendered => Camera::Rendered(Box::new(
                    RenderedCamera::new(
                        &scenario.vision,
                        &scenario.camera,
                        road_for_render.as_ref(),
                        seed,
                    )
                    .map_err(TrialError::Render)?,
                )),
            },
            autopilot,
            detections: [empty; DETECTIONS_PER_PERIOD],
            next_frame: Time::ZERO,
            t: Time::ZERO,
            end,
            physics_steps,
            motors_on: true,
            airborne: false,
            ending: None,
            phase_time: [Time::ZERO; Phase::ALL.len()],
            log,
            last_range: None,
        })
    }

    /// Whether the trial is over.
    pub fn is_done(&self) -> bool {
        self.ending.is_some() || self.t >= self.end
    }

    /// Simulated time.
    pub fn time(&self) -> Time {
        self.t
    }

    /// One control period: sensors → autopilot → 10 physics steps with contact checks.
    pub fn step(&mut self) {
        let mut n = 0;
        while let Some(detection) = self.camera.poll(self.t) {
            if n < DETECTIONS_PER_PERIOD {
                self.detections[n] = detection;
                n += 1;
            }
        }
        let car_now = self.car.interpolated_state(self.t);
        let range = rangefinder(
            &self.scenario.rangefinder,
            &self.scenario.contact,
            self.airframe.state(),
            &car_now,
        );
        self.last_range = range;
        let out = self.autopilot.update(&AutopilotInputs {
            t: self.t,
            uav: self.airframe.state(),
            detections: &self.detections[..n],
            range_m: range,
        });
        self.motors_on = out.motors_on;
        let phase = out.phase;
        self.phase_time[phase.index()] = self.phase_time[phase.index()] + CONTROL_PERIOD;
        if let Some(log) = &mut self.log {
            let (p, v, r) = (
                self.airframe.state().p_w,
                self.airframe.state().v_w,
                out.reference.p_w,
            );
            log.rows.push(LogRow {
                t_s: self.t.as_secs_f64(),
                uav_p: [p.x, p.y, p.z],
                uav_v: [v.x, v.y, v.z],
                ref_p: [r.x, r.y, r.z],
                car_p: [car_now.p_w.x, car_now.p_w.y, car_now.p_w.z],
                car_heading: car_now.heading,
                estimate_p: out.car_estimate.map(|e| [e.p_w.x, e.p_w.y]),
                phase: phase.index() as u8,
                tracking_error_m: (p - car_now.p_w).xy().norm(),
                range_m: range,
            });
        }
        let command = if self.motors_on {
            out.command
        } else {
            AttitudeCommand::level(0.0)
        };
        self.airframe.set_command(command);
        let mut physics_t = self.t;
        for _ in 0..self.physics_steps {
            let previous_leg_z = self.airframe.state().p_w.z - self.scenario.contact.leg_length_m;
            self.airframe.step();
            physics_t = physics_t + self.airframe.period();
            let car = self.car.interpolated_state(physics_t);
            let contact = check_contact(
                &self.scenario.contact,
                self.airframe.state(),
                previous_leg_z,
                &car,
                &car.v_w(),
                self.airborne,
            );
            if let Some(contact) = contact {
                let (outcome, touchdown, fall) = match contact {
                    Contact::Landed {
                        error_m,
                        relative_speed_mps,
                    } => (Outcome::Landed, Some((error_m, relative_speed_mps)), None),
                    Contact::FellOff(cause) => (Outcome::FellOff, None, Some(cause)),
                    Contact::Crashed => (Outcome::Crashed, None, None),
                };
                self.ending = Some(Ending {
                    outcome,
                    at: physics_t,
                    touchdown,
                    fall,
                });
                break;
            }
            // The ground holds the UAV before takeoff (legs on the ground).
            let leg = self.scenario.contact.leg_length_m;
            let state = self.airframe.state_mut();
            if state.p_w.z < leg {
                state.p_w.z = leg;
                if state.v_w.z < 0.0 {
                    state.v_w = Vec3::zeros();
                }
            }
            self.airborne |= state.p_w.z > leg + 0.5;
            self.camera.capture_due(
                &mut self.next_frame,
                physics_t,
                self.airframe.state(),
                &self.car,
            );
        }
        self.t = self.t + CONTROL_PERIOD;
    }

    /// Run to the end; the report and the log (if kept).
    pub fn run(mut self) -> (MissionReport, Option<TrialLog>) {
        while !self.is_done() {
            self.step();
        }
        self.finish()
    }

    /// The report so far.
    pub fn finish(self) -> (MissionReport, Option<TrialLog>) {
        let Ending {
            outcome,
            at,
            touchdown,
            fall,
        } = self.ending.unwrap_or(Ending {
            outcome: Outcome::Timeout,
            at: self.t,
            touchdown: None,
            fall: None,
        });
        let landed = outcome == Outcome::Landed;
        let bounds = self.scenario.mpc.axis_bounds();
        let start = Vec3::from(self.scenario.arena.start_m);
        let touch_z = self.scenario.car.pad_height_m + self.scenario.contact.leg_length_m;
        let oracle = oracle_landing_time(
            &self.car,
            &start,
            &bounds,
            touch_z,
            self.end,
            Time::from_millis(50),
        );
        let phases: BTreeMap<String, f64> = Phase::ALL
            .iter()
            .zip(&self.phase_time)
            .filter(|(_, t)| t.as_nanos() > 0)
            .map(|(p, t)| (p.name().to_string(), t.as_secs_f64()))
            .collect();
        let report = MissionReport {
            scenario: self.name,
            seed: self.seed,
            outcome,
            landing_time_s: landed.then(|| at.as_secs_f64()),
            touchdown_error_m: touchdown.map(|t| t.0),
            touchdown_relative_speed_mps: touchdown.map(|t| t.1),
            fall,
            oracle_landing_time_s: oracle,
            phases,
            sim_time_s: at.as_secs_f64(),
            wall_time_s: 0.0,
        };
        (report, self.log)
    }
}

/// Run one mission trial (what `alight campaign` calls).
pub fn run_mission(scenario: &Scenario, seed: u64) -> Result<MissionReport, TrialError> {
    Ok(MissionTrial::new(scenario, seed, false)?.run().0)
}
