//! A trial: (scenario, seed) → [`TrialReport`], a pure function. One loop for every task: the
//! world ([`World`]) and a [`Pilot`] of the stack — the [`Autopilot`] for the mission, the small
//! pilots for hover, step and follow.
//!
//! Every control period (10 ms, 100 Hz), in integer-nanosecond time:
//! 1. the state the stack believes (the true state, until the UAV state estimator of §7) is
//!    recorded in perception's state history;
//! 2. the detections that arrived by now are taken from the camera pipeline through the fault
//!    injector: the stand-in's, or the rendered images through the stack's perception;
//! 3. the pilot gets the time, the state, the detections and the rangefinder's reading, and
//!    returns the attitude command (level and zero thrust once the motors are off);
//! 4. the world runs the physics for one control period (contact checked at every physics step,
//!    camera frames exposed at their times); a contact ends the trial.
//!
//! After [`Trial::new`] nothing allocates: [`Trial::step`] is the real-time loop.

use crate::log::{LogRow, TrialLog};
use crate::monitor::Monitor;
use crate::oracle::oracle_landing_time;
use crate::perceived::PerceivedCamera;
use crate::record::{RecordOptions, TrialRecorder};
use crate::report::{Outcome, PhaseSpan, TrialReport, SCHEMA_VERSION};
use crate::scenario::{FollowSetpoint, Scenario, Task};
use alight_estimation::car_estimator::CarTracker;
use alight_estimation::uav_state::UavStateSource;
use alight_mission::pilots::{FollowPilot, FollowTarget, PositionPilot};
use alight_mission::{
    Autopilot, AutopilotError, Phase, Pilot, PilotInputs, PilotOutput, StackConfig, StateSource,
    UavSensors,
};
use alight_msgs::{
    AttitudeCommand, CarState, FcOdometry, GnssFix, GpsFixType, PadDetection, Reference, Time,
    UavState, Vec3,
};
use alight_sim::contact::{Contact, FallCause};
use alight_sim::sensors::{Arrival, CameraSource, DetectionFaults};
use alight_sim::{World, WorldCamera, WorldError};
use alight_vision::{DetectorError, Perception};
use std::collections::BTreeMap;

/// The control period: the MPC's first step (Eq. 11, Δt = 0.01 s).
pub const CONTROL_PERIOD: Time = Time::from_millis(10);

/// Most detections handed to the pilot in one control period.
pub const ARRIVALS_CAPACITY: usize = 16;

/// Most flight-controller messages and RTK fixes taken in one control period.
pub const SENSOR_CAPACITY: usize = 8;

/// Most phase changes recorded in `phase_sequence` (a trial changes phase a handful of times).
pub const PHASE_SEQUENCE_CAPACITY: usize = 512;

/// Why a trial could not start.
#[derive(Debug, thiserror::Error)]
pub enum TrialError {
    /// The scenario's values are out of range.
    #[error("{}", problems.join("; "))]
    Invalid {
        /// One message per problem, each naming its key.
        problems: Vec<String>,
    },
    /// The world could not be built.
    #[error(transparent)]
    World(#[from] WorldError),
    /// The pilot rejected its configuration.
    #[error(transparent)]
    Pilot(#[from] AutopilotError),
    /// The flight log could not be written.
    #[error("flight log: {0}")]
    Log(#[from] alight_log::LogError),
    /// Perception rejected its configuration.
    #[error("vision: {0}")]
    Perception(#[from] DetectorError),
    /// The stack's camera calibration is unusable.
    #[error("camera.intrinsics: {0}")]
    Camera(String),
}

/// What a trial keeps beyond its report.
#[derive(Debug, Clone, Copy, Default)]
pub struct TrialOptions {
    /// Keep a row per control period ([`TrialLog`]).
    pub log: bool,
    /// Time every call of the pilot's `update` (wall clock, around the call: the pilot itself
    /// reads no clock), kept in [`Trial::pilot_call_times`].
    pub time_pilot: bool,
}

/// How and when the trial ended; touchdown (error, relative speed) when landed.
#[derive(Debug, Clone, Copy)]
struct Ending {
    outcome: Outcome,
    at: Time,
    touchdown: Option<(f64, f64)>,
    fall: Option<FallCause>,
}

/// Counters of the detection stream the pilot got.
#[derive(Debug, Clone, Copy, Default)]
struct StreamStats {
    false_positives: u64,
    false_positives_accepted: u64,
    false_positive_max_shift_m: f64,
}

/// A running trial.
pub struct Trial {
    name: String,
    seed: u64,
    task: Task,
    camera_source: CameraSource,
    world: World,
    pilot: Box<dyn Pilot>,
    state_source: StateSource,
    perception: Option<Box<Perception>>,
    faults: DetectionFaults,
    arrived: [Arrival; ARRIVALS_CAPACITY],
    detections: [PadDetection; ARRIVALS_CAPACITY],
    arrived_count: usize,
    odometry: [FcOdometry; SENSOR_CAPACITY],
    odometry_count: usize,
    fixes: [GnssFix; SENSOR_CAPACITY],
    fixes_count: usize,
    stream: StreamStats,
    last_estimate: Option<CarState>,
    last_output: Option<PilotOutput>,
    reference: Reference,
    monitor: Monitor,
    phase_time: [Time; Phase::ALL.len()],
    phase_sequence: Vec<(u8, Time)>,
    phase_sequence_truncated: bool,
    log: Option<TrialLog>,
    recorder: Option<Box<TrialRecorder>>,
    pilot_times: Option<Vec<(u8, u32)>>,
    start_p: Vec3,
    touchdown_z: f64,
    bounds: [alight_control::mpc::AxisBounds; 3],
    /// The landing's descent (approach height to the roof at the descent limit), s: the oracle's
    /// co-moving dwell.
    oracle_dwell_s: f64,
    belief_overrides: BTreeMap<String, f64>,
    t: Time,
    end: Time,
    ending: Option<Ending>,
    /// The magnets caught the UAV: the landing, and by when the stack must have switched its
    /// motors off (module docs).
    held: Option<(Ending, Time)>,
    /// When the stack first switched its motors off.
    motors_off_at: Option<Time>,
    /// When a held landing's trial ended (the period the motors went off), if later than the
    /// landing.
    ended_at: Option<Time>,
}

/// How long the magnets hold the UAV on the roof waiting for the stack to detect its touchdown, s.
pub const TOUCHDOWN_DETECTION_LIMIT_S: f64 = 3.0;

fn empty_detection() -> PadDetection {
    PadDetection {
        t_capture: Time::ZERO,
        p_w: Vec3::zeros(),
        pixel: [0.0; 2],
        ring_diameter_px: 0.0,
        sigma_m: 0.0,
        height_above_pad_m: None,
    }
}

/// What a trial and a replay build alike: the world, the pilot, the initial reference and the
/// end time.
pub(crate) struct Setup {
    pub(crate) world: World,
    pub(crate) pilot: Box<dyn Pilot>,
    pub(crate) reference: Reference,
    pub(crate) end: Time,
}

/// The world of `scenario` and `seed` and the pilot of `stack` for its task (the stand-in
/// localises assuming the pad `assumed_pad_height_m` up).
pub(crate) fn setup(
    scenario: &Scenario,
    stack: &StackConfig,
    assumed_pad_height_m: f64,
    seed: u64,
) -> Result<Setup, TrialError> {
    let world_config = scenario.world();
    let leg = world_config.contact.leg_length_m;
    let (start, end) = match scenario.task {
        Task::Mission => {
            let mut p = Vec3::from(scenario.arena.start_m);
            p.z += leg;
            (UavState::at_rest(p), scenario.arena.duration_s)
        }
        Task::Hover => (
            UavState::at_rest(Vec3::from(scenario.hover.position_m)),
            scenario.hover.duration_s,
        ),
        Task::Step => (
            UavState::at_rest(Vec3::from(scenario.step.start_m)),
            scenario.step.duration_s,
        ),
        Task::Follow => {
            // Lap time from the track length and the initial speed; open roads use
            // duration_s. The UAV is placed above the car once the world has driven it.
            let f = &scenario.follow;
            let track = world_config.track();
            let speed = scenario.car.profile_speed_mps(0.0).max(0.1);
            let duration = if track.is_closed() {
                f.laps * track.length() / speed
            } else {
                f.duration_s
            };
            (
                UavState::at_rest(Vec3::new(0.0, 0.0, f.altitude_m)),
                duration,
            )
        }
    };
    let end = Time::from_secs_f64(end);
    let mut world = World::new(
        &world_config,
        seed,
        start,
        end,
        CONTROL_PERIOD,
        assumed_pad_height_m,
    )?;
    let mut reference = Reference::hold(start.p_w, 0.0);
    let pilot: Box<dyn Pilot> = match scenario.task {
        Task::Mission => Box::new(Autopilot::new(stack)?),
        Task::Hover => Box::new(PositionPilot::hover(stack, start.p_w)?),
        Task::Step => Box::new(PositionPilot::step(
            stack,
            start.p_w,
            Vec3::from(scenario.step.target_m),
            Time::from_secs_f64(scenario.step.command_at_s),
        )?),
        Task::Follow => {
            let f = &scenario.follow;
            let c0 = world.car_state(Time::ZERO);
            let p = Vec3::new(c0.p_w.x, c0.p_w.y, f.altitude_m);
            let mut state = UavState::at_rest(p);
            reference = Reference::hold(p, 0.0);
            if f.flying_start {
                state.v_w = c0.v_w();
                reference.v_w = c0.v_w();
                reference.a_w = c0.a_w();
            }
            world.place_uav(state);
            let target = match f.setpoint {
                FollowSetpoint::Truth => FollowTarget::Truth(world.car().trajectory().clone()),
                FollowSetpoint::Estimated => {
                    FollowTarget::Estimated(Box::new(FollowPilot::tracker(stack)))
                }
            };
            Box::new(FollowPilot::new(stack, target, f.altitude_m, &reference)?)
        }
    };
    Ok(Setup {
        world,
        pilot,
        reference,
        end,
    })
}

impl Trial {
    /// Set up the trial (this is where all allocation happens).
    pub fn new(scenario: &Scenario, seed: u64) -> Result<Self, TrialError> {
        Trial::with_options(scenario, seed, &TrialOptions::default())
    }

    /// Set up the trial with options.
    pub fn with_options(
        scenario: &Scenario,
        seed: u64,
        options: &TrialOptions,
    ) -> Result<Self, TrialError> {
        let problems = scenario.problems();
        if !problems.is_empty() {
            return Err(TrialError::Invalid { problems });
        }
        let stack = scenario.stack();
        let world_config = scenario.world();
        let leg = world_config.contact.leg_length_m;
        let Setup {
            world,
            pilot,
            reference,
            end,
        } = setup(scenario, &stack, stack.pad.height_m, seed)?;
        // The stack's perception: the rendered camera's images go through it; with the
        // stand-in it re-localises the stand-in's pixels with the state the stack believes,
        // unless the stack flies on the truth (then the stand-in's own localizer, whose
        // attitude noise stands for the estimate's error, is kept: the figures before §7).
        let needs_perception = world_config.camera_source == CameraSource::Rendered
            || stack.estimator.uav.source != UavStateSource::Truth;
        let perception = if needs_perception {
            let camera = stack
                .camera
                .intrinsics
                .to_camera()
                .map_err(|e| TrialError::Camera(e.to_string()))?;
            let build = if world_config.camera_source == CameraSource::Rendered {
                Perception::new
            } else {
                Perception::localizer_only
            };
            Some(Box::new(build(
                &stack.vision,
                &camera,
                &stack.camera.mount,
                &stack.pad.pattern(),
                stack.pad.height_m,
                CONTROL_PERIOD,
            )?))
        } else {
            None
        };
        let (phase_names, ticks) = match scenario.task {
            Task::Mission => (
                Phase::ALL.iter().map(|p| p.name()).collect(),
                scenario.arena.duration_s,
            ),
            task => (vec![task.name()], end.as_secs_f64()),
        };
        let log = options.log.then(|| TrialLog {
            scenario: scenario.name.clone(),
            seed,
            phase_names,
            rows: Vec::with_capacity((ticks * 100.0) as usize + 2),
        });
        let empty = Arrival {
            detection: empty_detection(),
            available_at: Time::ZERO,
            is_false_positive: false,
        };
        Ok(Trial {
            name: scenario.name.clone(),
            seed,
            task: scenario.task,
            camera_source: world_config.camera_source,
            start_p: world.uav_state().p_w,
            touchdown_z: world_config.pad().height_m + leg,
            bounds: stack.mpc.axis_bounds(),
            oracle_dwell_s: (stack.mission.approach_height_m - (world_config.pad().height_m + leg))
                .max(0.0)
                / stack.mpc.axis_bounds()[2].v_min.abs().max(1e-3),
            state_source: StateSource::new(
                &stack.estimator.uav,
                world.uav_state().p_w,
                stack.pad.height_m,
            ),
            world,
            pilot,
            perception,
            faults: DetectionFaults::new(&world_config.camera.faults(), seed),
            arrived: [empty; ARRIVALS_CAPACITY],
            detections: [empty_detection(); ARRIVALS_CAPACITY],
            arrived_count: 0,
            odometry: [FcOdometry {
                t: Time::ZERO,
                p_fc: Vec3::zeros(),
                v_fc: Vec3::zeros(),
                q_fcb: alight_msgs::Quat::identity(),
                omega_b: Vec3::zeros(),
                reset_counter: 0,
            }; SENSOR_CAPACITY],
            odometry_count: 0,
            fixes: [GnssFix {
                t: Time::ZERO,
                p_w: Vec3::zeros(),
                fix: GpsFixType::NoFix,
                sigma_m: [0.0; 2],
            }; SENSOR_CAPACITY],
            fixes_count: 0,
            stream: StreamStats::default(),
            last_estimate: None,
            last_output: None,
            reference,
            monitor: Monitor::new(scenario),
            phase_time: [Time::ZERO; Phase::ALL.len()],
            phase_sequence: Vec::with_capacity(PHASE_SEQUENCE_CAPACITY),
            phase_sequence_truncated: false,
            log,
            recorder: None,
            pilot_times: options
                .time_pilot
                .then(|| Vec::with_capacity((ticks * 100.0) as usize + 2)),
            belief_overrides: scenario
                .belief_overrides()
                .iter()
                .map(|o| (o.key.to_string(), o.value))
                .collect(),
            t: Time::ZERO,
            end,
            ending: None,
            held: None,
            motors_off_at: None,
            ended_at: None,
        })
    }

    /// Current simulated time.
    pub fn time(&self) -> Time {
        self.t
    }

    /// The UAV's true state.
    pub fn uav_state(&self) -> &UavState {
        self.world.uav_state()
    }

    /// The reference the controller tracked in the last period (the MPC's virtual UAV).
    pub fn reference(&self) -> &Reference {
        &self.reference
    }

    /// The detections that arrived at the start of the last control period, with their truth.
    pub fn arrived(&self) -> &[Arrival] {
        &self.arrived[..self.arrived_count]
    }

    /// The flight controller's odometry messages that arrived at the start of the last period.
    pub fn odometry(&self) -> &[FcOdometry] {
        &self.odometry[..self.odometry_count]
    }

    /// The RTK fixes that arrived at the start of the last period.
    pub fn rtk_fixes(&self) -> &[GnssFix] {
        &self.fixes[..self.fixes_count]
    }

    /// The detections the pilot got in the last period (the state source takes their heights
    /// in the next).
    pub fn pilot_detections(&self) -> &[PadDetection] {
        &self.detections[..self.arrived_count]
    }

    /// Take the §7 sensor messages that arrived by now (beyond the capacity, the newest are
    /// dropped: at 100 Hz control and ≤ 100 Hz sensors there are one or two).
    fn take_uav_sensors(&mut self) {
        self.odometry_count = 0;
        while let Some(m) = self.world.poll_odometry() {
            if self.odometry_count < SENSOR_CAPACITY {
                self.odometry[self.odometry_count] = m;
                self.odometry_count += 1;
            }
        }
        self.fixes_count = 0;
        while let Some(f) = self.world.poll_rtk() {
            if self.fixes_count < SENSOR_CAPACITY {
                self.fixes[self.fixes_count] = f;
                self.fixes_count += 1;
            }
        }
    }

    /// The world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The pilot's car tracker, if it has one.
    pub fn car_tracker(&self) -> Option<&CarTracker> {
        self.pilot.car_tracker()
    }

    /// With [`TrialOptions::time_pilot`]: every call of the pilot's `update` so far, as (the phase
    /// index after the call, its wall time in ns).
    pub fn pilot_call_times(&self) -> &[(u8, u32)] {
        self.pilot_times.as_deref().unwrap_or(&[])
    }

    /// The pilot's output of the last period.
    pub fn last_output(&self) -> Option<&PilotOutput> {
        self.last_output.as_ref()
    }

    /// Whether the trial has ended.
    pub fn is_done(&self) -> bool {
        self.ending.is_some() || (self.t >= self.end && self.held.is_none())
    }

    /// Take the detections that arrived by now (steps 1–2 of the module docs).
    fn receive(&mut self, state: &UavState) {
        let t = self.t;
        self.arrived_count = 0;
        let (faults, arrived, count) =
            (&mut self.faults, &mut self.arrived, &mut self.arrived_count);
        let mut take = |a: Arrival| {
            if *count < ARRIVALS_CAPACITY {
                arrived[*count] = a;
                *count += 1;
            }
        };
        match (self.world.camera_mut(), &mut self.perception) {
            (WorldCamera::StandIn(camera), None) => {
                while let Some(a) = faults.poll(camera.as_mut(), t) {
                    take(a);
                }
            }
            (WorldCamera::StandIn(camera), Some(perception)) => {
                perception.record_state(t, state);
                while let Some(mut a) = faults.poll(camera.as_mut(), t) {
                    // The stand-in's pixel, localised by the stack with what it believed at the
                    // exposure.
                    let d = a.detection;
                    let relocalized = perception.believed_state(d.t_capture).and_then(|pose| {
                        perception.localize_pixel(
                            d.t_capture,
                            &pose,
                            d.pixel,
                            Some(d.ring_diameter_px),
                        )
                    });
                    if let Some(r) = relocalized {
                        a.detection = PadDetection {
                            sigma_m: d.sigma_m.max(r.sigma_m),
                            ..r
                        };
                        take(a);
                    }
                }
            }
            (WorldCamera::Rendered(camera), Some(perception)) => {
                perception.record_state(t, state);
                let mut source = PerceivedCamera {
                    camera: camera.as_mut(),
                    perception: perception.as_mut(),
                    tap: self.recorder.as_mut().and_then(|r| r.image_tap()),
                };
                while let Some(a) = faults.poll(&mut source, t) {
                    take(a);
                }
            }
            (WorldCamera::Rendered(_), None) => {}
        }
        for (d, a) in self
            .detections
            .iter_mut()
            .zip(&self.arrived[..self.arrived_count])
        {
            *d = a.detection;
        }
    }

    /// One control period (module docs). Allocation-free.
    pub fn step(&mut self) {
        if self.is_done() {
            return;
        }
        let t = self.t;
        let truth = *self.world.uav_state();
        self.monitor
            .observe(t, &truth.p_w, &truth.v_w, &self.reference, self.world.car());
        self.take_uav_sensors();
        let range = self.world.rangefinder();
        // The state the stack believes: from the sensors (truth only when the stack's
        // configuration asks for it, for comparison).
        // The detections of the previous period (their heights above the pad) are still here.
        let sensors = UavSensors {
            odometry: &self.odometry[..self.odometry_count],
            fixes: &self.fixes[..self.fixes_count],
            range_m: range,
            detections: &self.detections[..self.arrived_count],
        };
        let phase = self.last_output.and_then(|o| o.phase);
        let car = self.last_output.and_then(|o| o.car_estimate);
        let state = self
            .state_source
            .update(t, &sensors, phase, car.as_ref(), &truth);
        self.receive(&state);
        let inputs = PilotInputs {
            t,
            uav: &state,
            detections: &self.detections[..self.arrived_count],
            range_m: range,
        };
        let out = match &mut self.pilot_times {
            None => self.pilot.update(&inputs),
            Some(times) => {
                let start = std::time::Instant::now();
                let out = self.pilot.update(&inputs);
                let ns = u32::try_from(start.elapsed().as_nanos()).unwrap_or(u32::MAX);
                if times.len() < times.capacity() {
                    times.push((out.phase.map_or(0, |p| p.index() as u8), ns));
                }
                out
            }
        };
        self.reference = out.reference;
        self.account(&out);
        if let Some(recorder) = &mut self.recorder {
            let tick = (t.as_nanos() / CONTROL_PERIOD.as_nanos()) as u64;
            let sensors = UavSensors {
                odometry: &self.odometry[..self.odometry_count],
                fixes: &self.fixes[..self.fixes_count],
                range_m: range,
                detections: &self.detections[..self.arrived_count],
            };
            recorder.tick(
                tick,
                t,
                &state,
                &self.detections[..self.arrived_count],
                &sensors,
                &out,
                self.pilot.as_ref(),
                &self.world,
            );
        }
        if let Some(log) = &mut self.log {
            let car = self.world.car_state(t);
            let (p, v, r) = (truth.p_w, truth.v_w, out.reference.p_w);
            log.rows.push(LogRow {
                t_s: t.as_secs_f64(),
                uav_p: [p.x, p.y, p.z],
                uav_v: [v.x, v.y, v.z],
                ref_p: [r.x, r.y, r.z],
                car_p: [car.p_w.x, car.p_w.y, car.p_w.z],
                car_heading: car.heading,
                estimate_p: out.car_estimate.map(|e| [e.p_w.x, e.p_w.y]),
                phase: out.phase.map_or(0, |ph| ph.index() as u8),
                tracking_error_m: (p - car.p_w).xy().norm(),
                range_m: range,
                tilt_deg: truth.tilt_deg(),
            });
        }
        let command = if out.motors_on {
            out.command
        } else {
            AttitudeCommand::level(0.0)
        };
        self.last_output = Some(out);
        if !out.motors_on && self.motors_off_at.is_none() {
            self.motors_off_at = Some(t);
        }
        if let Some((landing, deadline)) = self.held {
            if !out.motors_on || t >= deadline {
                self.ending = Some(landing);
                self.ended_at = Some(t + CONTROL_PERIOD);
            }
        }
        self.world.set_command(command);
        if let Some(event) = self.world.advance() {
            if let Some(recorder) = &mut self.recorder {
                recorder.contact(&event);
            }
            let (outcome, touchdown, fall) = match event.contact {
                Contact::Landed {
                    error_m,
                    relative_speed_mps,
                } => (Outcome::Landed, Some((error_m, relative_speed_mps)), None),
                Contact::FellOff(cause) => (Outcome::FellOff, None, Some(cause)),
                Contact::Crashed => (Outcome::Crashed, None, None),
            };
            let ending = Ending {
                outcome,
                at: event.at,
                touchdown,
                fall,
            };
            if outcome == Outcome::Landed
                && self.task == Task::Mission
                && self.motors_off_at.is_none()
            {
                // The magnets hold it; the trial goes on until the stack sees the touchdown.
                self.world.hold_on_roof();
                let limit = Time::from_secs_f64(TOUCHDOWN_DETECTION_LIMIT_S);
                self.held = Some((ending, event.at + limit));
            } else {
                self.ending = Some(ending);
            }
        }
        self.t = t + CONTROL_PERIOD;
    }

    /// Phases and the detection stream's counters after the pilot's output.
    fn account(&mut self, out: &PilotOutput) {
        if let Some(phase) = out.phase {
            let i = phase.index();
            self.phase_time[i] = self.phase_time[i] + CONTROL_PERIOD;
            let changed = self
                .phase_sequence
                .last()
                .is_none_or(|(last, _)| usize::from(*last) != i);
            if changed {
                if self.phase_sequence.len() < PHASE_SEQUENCE_CAPACITY {
                    self.phase_sequence.push((i as u8, self.t));
                } else {
                    self.phase_sequence_truncated = true;
                }
            }
        }
        let mut fp_accepted = false;
        for (i, a) in self.arrived[..self.arrived_count].iter().enumerate() {
            if a.is_false_positive {
                self.stream.false_positives += 1;
                if i < 32 && out.accepted & (1 << i) != 0 {
                    self.stream.false_positives_accepted += 1;
                    fp_accepted = true;
                }
            }
        }
        if let (true, Some(before), Some(now)) = (fp_accepted, self.last_estimate, out.car_estimate)
        {
            let expected = before.p_w + before.v_w() * CONTROL_PERIOD.as_secs_f64();
            let shift = (now.p_w - expected).xy().norm();
            self.stream.false_positive_max_shift_m =
                self.stream.false_positive_max_shift_m.max(shift);
        }
        self.last_estimate = out.car_estimate;
    }

    /// Record the trial of `scenario` and `seed` (this trial) into the flight log `path` from
    /// here on; call before the first [`Trial::step`].
    pub fn record(
        &mut self,
        path: &std::path::Path,
        scenario: &Scenario,
        seed: u64,
        options: RecordOptions,
    ) -> Result<(), TrialError> {
        let size = self.perception.as_ref().map(|p| {
            let c = p.camera();
            [c.width(), c.height()]
        });
        self.recorder = Some(Box::new(TrialRecorder::create(
            path, scenario, seed, options, size,
        )?));
        Ok(())
    }

    /// Run to the end; the report and the log (if kept).
    pub fn run(mut self) -> (TrialReport, Option<TrialLog>) {
        while !self.is_done() {
            self.step();
        }
        self.finish()
    }

    /// The report so far, the log (if kept), and the flight log closed (if recording).
    pub fn finish_recorded(
        mut self,
    ) -> (
        TrialReport,
        Option<TrialLog>,
        Result<(), alight_log::LogError>,
    ) {
        let recorder = self.recorder.take();
        let t = self.t;
        let (report, log) = self.finish();
        let closed = match recorder {
            None => Ok(()),
            Some(r) => r.finish(t, report.summary_line()),
        };
        (report, log, closed)
    }

    /// The report so far.
    pub fn finish(mut self) -> (TrialReport, Option<TrialLog>) {
        let state = *self.world.uav_state();
        if self.ending.is_none() {
            self.ending = self.held.map(|(landing, _)| landing);
            self.ended_at = self.held.map(|_| self.t);
        }
        if self.ending.is_none() {
            self.monitor.observe(
                self.t,
                &state.p_w,
                &state.v_w,
                &self.reference,
                self.world.car(),
            );
        }
        let Ending {
            outcome,
            at,
            touchdown,
            fall,
        } = self.ending.unwrap_or(Ending {
            outcome: if self.task == Task::Mission {
                Outcome::Timeout
            } else {
                Outcome::Completed
            },
            at: self.t,
            touchdown: None,
            fall: None,
        });
        let landed = outcome == Outcome::Landed;
        let touchdown_detected_after_s = self
            .motors_off_at
            .filter(|_| landed)
            .map(|off| off.as_secs_f64() - at.as_secs_f64());
        let oracle = (self.task == Task::Mission)
            .then(|| {
                oracle_landing_time(
                    self.world.car(),
                    &self.start_p,
                    &self.bounds,
                    self.touchdown_z,
                    self.oracle_dwell_s,
                    self.end,
                    Time::from_millis(50),
                )
            })
            .flatten();
        let phases: BTreeMap<String, f64> = Phase::ALL
            .iter()
            .zip(&self.phase_time)
            .filter(|(_, t)| t.as_nanos() > 0)
            .map(|(p, t)| (p.name().to_string(), t.as_secs_f64()))
            .collect();
        let mut phase_sequence: Vec<PhaseSpan> = Vec::with_capacity(self.phase_sequence.len());
        for (k, (i, start)) in self.phase_sequence.iter().enumerate() {
            let next = self.phase_sequence.get(k + 1).map_or(self.t, |(_, s)| *s);
            phase_sequence.push(PhaseSpan {
                phase: Phase::ALL[usize::from(*i)].name().to_string(),
                start_s: start.as_secs_f64(),
                duration_s: (next - *start).as_secs_f64(),
            });
        }
        let mut metrics = BTreeMap::new();
        self.monitor
            .metrics(&state.p_w, CONTROL_PERIOD, &mut metrics);
        let mut put = |k: &str, v: f64| {
            metrics.insert(k.to_string(), Some(v));
        };
        if let Some(tracker) = self.pilot.car_tracker() {
            let st = tracker.estimator().stats();
            put("detections", st.detections as f64);
            put("detections_accepted", st.accepted as f64);
            put("detections_gated", st.gated as f64);
            put("track_initialisations", st.initialisations as f64);
            put(
                "false_positives_accepted",
                self.stream.false_positives_accepted as f64,
            );
            put(
                "false_positive_max_shift_m",
                self.stream.false_positive_max_shift_m,
            );
        }
        put("false_positives", self.stream.false_positives as f64);
        let f = self.faults.stats();
        put("camera_frames", f.frames as f64);
        put("camera_dropouts", f.dropped as f64);
        if let (Some(p), CameraSource::Rendered) = (&self.perception, self.camera_source) {
            let s = p.stats();
            put("perception_frames", s.frames as f64);
            put("perception_detections", s.detections as f64);
            put("perception_frames_too_old", s.too_old as f64);
        }
        if self.phase_sequence_truncated {
            put("phase_sequence_truncated", 1.0);
        }
        let report = TrialReport {
            schema_version: SCHEMA_VERSION,
            scenario: self.name,
            seed: self.seed,
            task: self.task.name().to_string(),
            camera: self.camera_source.name().to_string(),
            uav_state_source: self.state_source.source().name().to_string(),
            outcome,
            landing_time_s: landed.then(|| at.as_secs_f64()),
            touchdown_error_m: touchdown.map(|t| t.0),
            touchdown_relative_speed_mps: touchdown.map(|t| t.1),
            touchdown_detected_after_s,
            fall,
            oracle_landing_time_s: oracle,
            phases,
            phase_sequence,
            metrics,
            belief_overrides: self.belief_overrides,
            sim_time_s: self.ended_at.unwrap_or(at).as_secs_f64(),
            wall_time_s: 0.0,
        };
        (report, self.log)
    }
}

/// Run one trial and time it (what `alight sim` and `alight campaign` call): the report with its
/// wall time, and the log if asked for.
pub fn run_trial(
    scenario: &Scenario,
    seed: u64,
    options: &TrialOptions,
) -> Result<(TrialReport, Option<TrialLog>), TrialError> {
    let start = std::time::Instant::now();
    let (mut report, log) = Trial::with_options(scenario, seed, options)?.run();
    report.wall_time_s = start.elapsed().as_secs_f64();
    Ok((report, log))
}

/// [`run_trial`], recording the flight log `path` ([`crate::record`]); the same report (the
/// recorder only watches).
pub fn run_trial_recorded(
    scenario: &Scenario,
    seed: u64,
    options: &TrialOptions,
    path: &std::path::Path,
    record: RecordOptions,
) -> Result<(TrialReport, Option<TrialLog>), TrialError> {
    let start = std::time::Instant::now();
    let mut trial = Trial::with_options(scenario, seed, options)?;
    trial.record(path, scenario, seed, record)?;
    while !trial.is_done() {
        trial.step();
    }
    let (mut report, log, closed) = trial.finish_recorded();
    closed?;
    report.wall_time_s = start.elapsed().as_secs_f64();
    Ok((report, log))
}
