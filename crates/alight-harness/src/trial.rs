//! A trial: (scenario, seed) → [`TrialResult`], a pure function.
//!
//! Loop structure (all integer-nanosecond time): every control period (10 ms, 100 Hz) the MPC
//! tracker produces a reference and the SO(3) controller an attitude command from the UAV state;
//! then the physics runs `physics_rate_hz / 100` steps, each one flight-controller tick (attitude
//! loop, mixer, motors), one wind step and one RK4 step of the rigid body. The controller sees the
//! true state (the UAV state estimator of §7 comes with a later issue).
//!
//! After [`Trial::new`] nothing allocates: [`Trial::step`] is the real-time loop.

use crate::airframe::Airframe;
use crate::camera_standin::{CameraStandIn, CameraStandInError, StandInFrame};
use crate::car::CarTrajectory;
use crate::scenario::FollowSetpoint;
use crate::scenario::{Scenario, Task};
use crate::track::{Track, TrackKind};
use alight_control::mpc::{AxisBounds, MpcError, MpcSetpoint, MpcTracker, HORIZON_LEN};
use alight_control::so3::{So3Controller, So3Error};
use alight_estimation::car_estimator::CarTracker;
use alight_msgs::{Reference, Time, UavState, Vec3};
use serde::Serialize;
use std::collections::BTreeMap;

/// The control period: the MPC's first step (Eq. 11, Δt = 0.01 s).
pub const CONTROL_PERIOD: Time = Time::from_millis(10);

/// Why a trial could not start.
#[derive(Debug, thiserror::Error)]
pub enum TrialError {
    /// The MPC rejected its configuration.
    #[error(transparent)]
    Mpc(#[from] MpcError),
    /// The controller rejected its configuration.
    #[error(transparent)]
    So3(#[from] So3Error),
    /// The camera stand-in rejected its configuration.
    #[error(transparent)]
    Camera(#[from] CameraStandInError),
    /// The renderer rejected its configuration.
    #[error("vision: {0}")]
    Render(crate::render::RenderError),
    /// A mission scenario was given to the task trial (run it with `mission::MissionTrial`).
    #[error("scenario task `mission` runs as a mission trial, not a task trial")]
    MissionTask,
}

/// What a trial simulates beyond what its scenario needs.
#[derive(Debug, Clone, Default)]
pub struct TrialOptions {
    /// Run the camera stand-in and the car tracker even when the MPC follows the true trajectory
    /// (for evaluating the estimator on the same flight).
    pub perception: bool,
}

/// Most detections handed over in one control period.
pub const ARRIVALS_CAPACITY: usize = 8;

/// The car's perception in a follow trial: camera stand-in → car tracker (estimator + predictor).
struct Perception {
    camera: CameraStandIn,
    tracker: CarTracker,
    next_frame: Time,
    pad_height_m: f64,
    arrived: [Option<StandInFrame>; ARRIVALS_CAPACITY],
    arrived_count: usize,
    false_positives: u64,
    false_positives_accepted: u64,
    false_positive_max_shift_m: f64,
}

impl Perception {
    /// Hand the detections that have arrived by `now` to the tracker, then update it.
    fn receive(&mut self, now: Time, uav: &UavState) {
        self.arrived_count = 0;
        let height = uav.p_w.z - self.pad_height_m;
        while let Some(frame) = self.camera.poll(now) {
            let accepted_before = self.tracker.estimator().stats().accepted;
            let before = self.tracker.estimate(now);
            self.tracker.handle(&frame.detection, height);
            if frame.is_false_positive {
                self.false_positives += 1;
                if self.tracker.estimator().stats().accepted > accepted_before {
                    self.false_positives_accepted += 1;
                }
                if let (Some(a), Some(b)) = (before, self.tracker.estimate(now)) {
                    let shift = (a.p_w - b.p_w).xy().norm();
                    self.false_positive_max_shift_m = self.false_positive_max_shift_m.max(shift);
                }
            }
            if self.arrived_count < ARRIVALS_CAPACITY {
                self.arrived[self.arrived_count] = Some(frame);
                self.arrived_count += 1;
            }
        }
        self.tracker.update(now);
    }
}

/// Outcome of a trial: the metrics of its task.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrialResult {
    /// Scenario name.
    pub scenario: String,
    /// Seed.
    pub seed: u64,
    /// Simulated time, s.
    pub sim_time_s: f64,
    /// Task metrics by name (`null` when undefined, e.g. a move that never settled).
    pub metrics: BTreeMap<String, Option<f64>>,
}

/// Per-task bookkeeping, allocation-free.
#[derive(Debug, Clone)]
enum Monitor {
    Hover {
        target: Vec3,
        settle: Time,
        sum_sq: f64,
        n: u64,
    },
    Step(StepMonitor),
    Follow(FollowMonitor),
}

#[derive(Debug, Clone)]
struct StepMonitor {
    start: Vec3,
    target: Vec3,
    command_at: Time,
    band: f64,
    bounds: [AxisBounds; 3],
    max_speed: f64,
    max_accel: f64,
    max_speed_ratio: f64,
    max_accel_ratio: f64,
    uav_max_speed: f64,
    overshoot: f64,
    last_outside: Option<Time>,
}

#[derive(Debug, Clone)]
struct FollowMonitor {
    altitude: f64,
    within: f64,
    counting: bool,
    sum_sq: f64,
    max: f64,
    n: u64,
}

/// A running trial.
pub struct Trial {
    name: String,
    seed: u64,
    airframe: Airframe,
    tracker: MpcTracker,
    controller: So3Controller,
    car: Option<CarTrajectory>,
    perception: Option<Perception>,
    follow_estimated: bool,
    setpoint: MpcSetpoint,
    offsets: [Time; HORIZON_LEN],
    reference: Reference,
    monitor: Monitor,
    t: Time,
    end: Time,
    physics_steps: u32,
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
        let physics_period = Time::period_of_hz(scenario.physics_rate_hz);
        let physics_steps = (CONTROL_PERIOD.as_nanos() / physics_period.as_nanos()) as u32;
        let vehicle = &scenario.vehicle;
        let mut tracker = MpcTracker::new(&scenario.mpc)?;
        let controller = So3Controller::new(
            &scenario.controller,
            vehicle.mass_kg,
            vehicle.max_thrust_n(),
        )?;
        let offsets = MpcTracker::horizon_offsets().map(Time::from_secs_f64);
        let (state, reference, monitor, car, end) = match scenario.task {
            Task::Mission => return Err(TrialError::MissionTask),
            Task::Hover => {
                let p = Vec3::from(scenario.hover.position_m);
                let monitor = Monitor::Hover {
                    target: p,
                    settle: Time::from_secs_f64(scenario.hover.settle_s),
                    sum_sq: 0.0,
                    n: 0,
                };
                (
                    UavState::at_rest(p),
                    Reference::hold(p, 0.0),
                    monitor,
                    None,
                    Time::from_secs_f64(scenario.hover.duration_s),
                )
            }
            Task::Step => {
                let c = &scenario.step;
                let start = Vec3::from(c.start_m);
                let monitor = Monitor::Step(StepMonitor {
                    start,
                    target: Vec3::from(c.target_m),
                    command_at: Time::from_secs_f64(c.command_at_s),
                    band: c.settle_band_m,
                    bounds: scenario.mpc.axis_bounds(),
                    max_speed: 0.0,
                    max_accel: 0.0,
                    max_speed_ratio: 0.0,
                    max_accel_ratio: 0.0,
                    uav_max_speed: 0.0,
                    overshoot: 0.0,
                    last_outside: None,
                });
                (
                    UavState::at_rest(start),
                    Reference::hold(start, 0.0),
                    monitor,
                    None,
                    Time::from_secs_f64(c.duration_s),
                )
            }
            Task::Follow => {
                let c = &scenario.follow;
                // Lap time from the track length and the initial speed; open roads use duration_s.
                let probe =
                    CarTrajectory::simulate(&scenario.car, seed, Time::ZERO, CONTROL_PERIOD);
                let speed = scenario.car.profile_speed_mps(0.0).max(0.1);
                let duration = if probe.track().is_closed() {
                    c.laps * probe.track().length() / speed
                } else {
                    c.duration_s
                };
                let end = Time::from_secs_f64(duration);
                // The car is simulated past the end so the MPC horizon always has a future.
                let horizon =
                    Time::from_secs_f64(MpcTracker::horizon_offsets()[HORIZON_LEN - 1] + 1.0);
                let car =
                    CarTrajectory::simulate(&scenario.car, seed, end + horizon, CONTROL_PERIOD);
                let c0 = car.state_at(Time::ZERO);
                let p = Vec3::new(c0.p_w.x, c0.p_w.y, c.altitude_m);
                let mut state = UavState::at_rest(p);
                let mut reference = Reference::hold(p, 0.0);
                if c.flying_start {
                    state.v_w = c0.v_w();
                    reference.v_w = c0.v_w();
                    reference.a_w = c0.a_w();
                }
                let monitor = Monitor::Follow(FollowMonitor {
                    altitude: c.altitude_m,
                    within: c.count_within_m,
                    counting: false,
                    sum_sq: 0.0,
                    max: 0.0,
                    n: 0,
                });
                (state, reference, monitor, Some(car), end)
            }
        };
        tracker.reset(&reference);
        let perception = match &car {
            Some(_)
                if options.perception || scenario.follow.setpoint == FollowSetpoint::Estimated =>
            {
                let c = &scenario.car;
                let road = c
                    .known_in_advance
                    .then(|| Track::of_kind(c.track, c.straight_length_m));
                let regions = c.track == TrackKind::Mbzirc2017;
                Some(Perception {
                    camera: CameraStandIn::new(&scenario.camera, seed)?,
                    tracker: CarTracker::new(&scenario.estimator_for_flight(), road, regions),
                    next_frame: Time::ZERO,
                    pad_height_m: c.pad_height_m,
                    arrived: [None; ARRIVALS_CAPACITY],
                    arrived_count: 0,
                    false_positives: 0,
                    false_positives_accepted: 0,
                    false_positive_max_shift_m: 0.0,
                })
            }
            _ => None,
        };
        let mut airframe = Airframe::new(scenario, seed, state);
        airframe.set_command(alight_msgs::AttitudeCommand::level(
            vehicle.mass_kg * alight_msgs::GRAVITY_MPS2,
        ));
        Ok(Trial {
            name: scenario.name.clone(),
            seed,
            airframe,
            tracker,
            controller,
            car,
            perception,
            follow_estimated: scenario.task == Task::Follow
                && scenario.follow.setpoint == FollowSetpoint::Estimated,
            setpoint: MpcSetpoint::hold(reference.p_w, 0.0),
            offsets,
            reference,
            monitor,
            t: Time::ZERO,
            end,
            physics_steps,
        })
    }

    /// Current simulated time.
    pub fn time(&self) -> Time {
        self.t
    }

    /// The UAV's true state.
    pub fn uav_state(&self) -> &UavState {
        self.airframe.state()
    }

    /// The reference the controller tracks (the MPC's virtual UAV).
    pub fn reference(&self) -> &Reference {
        &self.reference
    }

    /// The detections that arrived (after their latency) at the start of the last control period.
    pub fn arrived_detections(&self) -> impl Iterator<Item = &StandInFrame> {
        self.perception
            .iter()
            .flat_map(|p| p.arrived[..p.arrived_count].iter().flatten())
    }

    /// The car's motion over the trial (follow tasks).
    pub fn car(&self) -> Option<&CarTrajectory> {
        self.car.as_ref()
    }

    /// The trial's own car tracker (follow tasks).
    pub fn car_tracker(&self) -> Option<&CarTracker> {
        self.perception.as_ref().map(|p| &p.tracker)
    }

    /// Whether the trial has reached its end.
    pub fn is_done(&self) -> bool {
        self.t >= self.end
    }

    /// One control period: measure, control (MPC + SO(3)), then the physics steps. Allocation-free.
    pub fn step(&mut self) {
        self.observe();
        if let Some(p) = &mut self.perception {
            p.receive(self.t, self.airframe.state());
        }
        self.reference = match &self.monitor {
            Monitor::Hover { target, .. } => self.tracker.update_positioning(*target, 0.0),
            Monitor::Step(m) => {
                let goal = if self.t >= m.command_at {
                    m.target
                } else {
                    m.start
                };
                self.tracker.update_positioning(goal, 0.0)
            }
            Monitor::Follow(m) => {
                let prediction = self.perception.as_ref().map(|p| p.tracker.prediction());
                match (&self.car, prediction) {
                    (_, Some(pred)) if self.follow_estimated && !pred.is_empty() => {
                        // The same set point the Autopilot follows the car with.
                        alight_mission::approach::follow_setpoint(
                            self.t,
                            pred,
                            m.altitude,
                            &self.offsets,
                            &mut self.setpoint,
                        );
                    }
                    (Some(car), _) if !self.follow_estimated => {
                        let traj = car.trajectory();
                        for k in 0..HORIZON_LEN {
                            let s = traj.sample(self.t + self.offsets[k]);
                            self.setpoint.p_w[k] = Vec3::new(s.p_w.x, s.p_w.y, m.altitude);
                            self.setpoint.v_w[k] = Vec3::new(s.v_w.x, s.v_w.y, 0.0);
                            self.setpoint.a_w[k] = Vec3::new(s.a_w.x, s.a_w.y, 0.0);
                        }
                    }
                    _ => {
                        // No prediction yet (or the car is lost): glide on at the reference's
                        // velocity at the follow altitude.
                        let r = &self.reference;
                        for k in 0..HORIZON_LEN {
                            let tau = self.offsets[k].as_secs_f64();
                            let p = r.p_w + r.v_w * tau;
                            self.setpoint.p_w[k] = Vec3::new(p.x, p.y, m.altitude);
                            self.setpoint.v_w[k] = Vec3::new(r.v_w.x, r.v_w.y, 0.0);
                            self.setpoint.a_w[k] = Vec3::zeros();
                        }
                    }
                }
                self.tracker.update_following(&self.setpoint)
            }
        };
        let dt_control = CONTROL_PERIOD.as_secs_f64();
        let command = self
            .controller
            .update(self.airframe.state(), &self.reference, dt_control);
        self.airframe.set_command(command);
        let mut physics_t = self.t;
        for _ in 0..self.physics_steps {
            self.airframe.step();
            self.airframe.ground_contact();
            physics_t = physics_t + self.airframe.period();
            if let (Some(p), Some(car)) = (&mut self.perception, &self.car) {
                p.camera
                    .capture_due(&mut p.next_frame, physics_t, self.airframe.state(), car);
            }
        }
        self.t = self.t + CONTROL_PERIOD;
    }

    /// Update the task's metrics with the state at the current time.
    fn observe(&mut self) {
        let (t, p, v) = (self.t, self.airframe.state().p_w, self.airframe.state().v_w);
        match &mut self.monitor {
            Monitor::Hover {
                target,
                settle,
                sum_sq,
                n,
            } => {
                if t >= *settle {
                    *sum_sq += (p - *target).norm_squared();
                    *n += 1;
                }
            }
            Monitor::Step(m) => {
                let r = &self.reference;
                m.max_speed = m.max_speed.max(r.v_w.norm());
                m.max_accel = m.max_accel.max(r.a_w.norm());
                for axis in 0..3 {
                    let b = &m.bounds[axis];
                    m.max_speed_ratio = m.max_speed_ratio.max(ratio(r.v_w[axis], b.v_min, b.v_max));
                    m.max_accel_ratio = m.max_accel_ratio.max(ratio(r.a_w[axis], b.a_min, b.a_max));
                }
                m.uav_max_speed = m.uav_max_speed.max(v.norm());
                if t >= m.command_at {
                    let dir = (m.target - m.start).normalize();
                    m.overshoot = m.overshoot.max((p - m.target).dot(&dir));
                    if (p - m.target).norm() > m.band {
                        m.last_outside = Some(t);
                    }
                }
            }
            Monitor::Follow(m) => {
                if let Some(car) = &self.car {
                    let c = car.state_at(t);
                    let e = (p.xy() - c.p_w.xy()).norm();
                    m.counting |= e <= m.within;
                    if m.counting {
                        m.sum_sq += e * e;
                        m.max = m.max.max(e);
                        m.n += 1;
                    }
                }
            }
        }
    }

    /// Run to the end and report.
    pub fn run(mut self) -> TrialResult {
        while !self.is_done() {
            self.step();
        }
        self.finish()
    }

    /// The metrics so far.
    pub fn finish(mut self) -> TrialResult {
        self.observe();
        let mut metrics = BTreeMap::new();
        let mut put = |k: &str, v: Option<f64>| {
            metrics.insert(k.to_string(), v);
        };
        match &self.monitor {
            Monitor::Hover { sum_sq, n, .. } => {
                put("rms_error_m", (*n > 0).then(|| (sum_sq / *n as f64).sqrt()));
            }
            Monitor::Step(m) => {
                put("max_speed_mps", Some(m.max_speed));
                put("max_accel_mps2", Some(m.max_accel));
                put("max_speed_ratio", Some(m.max_speed_ratio));
                put("max_accel_ratio", Some(m.max_accel_ratio));
                put("uav_max_speed_mps", Some(m.uav_max_speed));
                put("overshoot_m", Some(m.overshoot.max(0.0)));
                let settled = (self.airframe.state().p_w - m.target).norm() <= m.band;
                let settle = match m.last_outside {
                    _ if !settled => None,
                    None => Some(0.0),
                    Some(last) => Some((last + CONTROL_PERIOD - m.command_at).as_secs_f64()),
                };
                put("settle_time_s", settle);
            }
            Monitor::Follow(m) => {
                put(
                    "follow_rms_error_m",
                    (m.n > 0).then(|| (m.sum_sq / m.n as f64).sqrt()),
                );
                put("follow_max_error_m", (m.n > 0).then_some(m.max));
            }
        }
        if let Some(p) = &self.perception {
            let st = p.tracker.estimator().stats();
            put("detections", Some(st.detections as f64));
            put("detections_accepted", Some(st.accepted as f64));
            put("detections_gated", Some(st.gated as f64));
            put("track_initialisations", Some(st.initialisations as f64));
            put("false_positives", Some(p.false_positives as f64));
            put(
                "false_positives_accepted",
                Some(p.false_positives_accepted as f64),
            );
            put(
                "false_positive_max_shift_m",
                Some(p.false_positive_max_shift_m),
            );
        }
        TrialResult {
            scenario: self.name,
            seed: self.seed,
            sim_time_s: self.t.as_secs_f64(),
            metrics,
        }
    }
}

/// |x| over the bound on its side of zero.
fn ratio(x: f64, lo: f64, hi: f64) -> f64 {
    if x >= 0.0 {
        x / hi
    } else {
        x / lo
    }
}
