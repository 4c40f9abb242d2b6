//! The simulated vehicle behind MAVLink: the world (airframe, car, sensors) with the flight
//! controller's rules of PX4 or ArduPilot (`alight_mavlink::vehicle`) — what `alight sim
//! --serve-mavlink` serves and the in-process loopback flies against. Pure: each period takes
//! the frames that arrived and returns the frames to send; time is the world's.
//!
//! It speaks as system 1, component 1, its clock the world's plus a boot offset: ODOMETRY from
//! the simulated flight controller (at its rate), GPS_RAW_INT from the RTK receiver, a
//! DISTANCE_SENSOR every period, a HEARTBEAT every second; it answers TIMESYNC,
//! PARAM_REQUEST_READ and commands (COMMAND_ACK) — from the companion or an operator's ground
//! station: modes, arming, takeoff, reposition — and takes `LANDING_TARGET` into its precision
//! landing (a body vector looked up `PLND_LAG` back in its own attitude history for ArduPilot, a
//! position in its local frame for PX4). The stand-in camera's detections come out on
//! their own channel at their arrival times (pixels and ring size, exposure on the vehicle's
//! clock). After a landing contact the magnets hold it on the roof; the flight ends when it is
//! disarmed there (or 3 s later), or at a crash or a fall.

use crate::report::Outcome;
use crate::scenario::Scenario;
use crate::trial::{setup, Setup, TrialError};
use alight_mavlink::landing_target::LandingTarget;
use alight_mavlink::mavlink::dialects::common::{
    MavAutopilot, MavCmd, MavMessage, MavModeFlag, MavParamType, MavResult, MavState, MavType,
    COMMAND_ACK_DATA, HEARTBEAT_DATA, PARAM_VALUE_DATA,
};
use alight_mavlink::mavlink::MavHeader;
use alight_mavlink::precland::PrecisionLandingRules;
use alight_mavlink::profile::FORCE_DISARM_MAGIC;
use alight_mavlink::telemetry::{fix_to_mavlink, odometry_to_mavlink, range_to_mavlink, GeoOrigin};
use alight_mavlink::vehicle::{EmulatedAutopilot, VehicleRules};
use alight_mavlink::wire::Outbox;
use alight_mavlink::{AttitudeTarget, AutopilotKind, ClockSync, ThrustModel, ThrustModelConfig};
use alight_mission::companion::{Exposure, PixelDetection, VEHICLE_IDS};
use alight_msgs::{AttitudeCommand, FcOdometry, Quat, Time, Vec3};
use alight_sim::contact::Contact;
use alight_sim::sensors::DetectionFaults;
use alight_sim::{World, WorldCamera};

/// The vehicle's clock runs this far ahead of the world's (its boot was earlier), ns.
pub const BOOT_OFFSET_NS: i64 = 7_500_000_000;

/// The geodetic origin of the simulated arena (Abu Dhabi, where MBZIRC flew).
pub const ARENA_ORIGIN: GeoOrigin = GeoOrigin {
    lat_deg: 24.4539,
    lon_deg: 54.3773,
    alt_m: 5.0,
};

/// What the vehicle's camera hands on: the stand-in's detections, or the rendered camera's
/// frames (exposure on the vehicle's clock, 8-bit gray in the calibration's size).
#[derive(Debug, Clone, PartialEq)]
pub enum CameraOutput {
    /// A detection (the stand-in).
    Detection(PixelDetection),
    /// A frame (the rendered camera).
    Frame {
        /// Exposure on the vehicle's clock, ns.
        exposure_vehicle_ns: i64,
        /// The pixels, row by row.
        image: Vec<u8>,
    },
}

/// The true poses kept for `PLND_LAG` look-ups: 1.28 s at the control period.
const POSE_HISTORY: usize = 128;

/// How the simulated flight ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleEnding {
    /// The world's outcome.
    pub outcome: Outcome,
    /// When.
    pub at: Time,
}

/// The simulated vehicle (module docs).
pub struct SimVehicle {
    kind: AutopilotKind,
    world: World,
    autopilot: EmulatedAutopilot,
    faults: DetectionFaults,
    origin: GeoOrigin,
    range_limits: (f64, f64),
    landed: Option<(Time, f64)>,
    ending: Option<VehicleEnding>,
    end: Time,
    outbox: Outbox,
    poses: [(f64, Vec3, Quat); POSE_HISTORY],
    pose_count: usize,
    last_odometry: Option<(FcOdometry, Vec3)>,
    boot_offset_ns: i64,
    interval_requests: u64,
    timesync_asked: std::collections::BTreeSet<i64>,
    timesync_answers: u64,
    frame_latency: Time,
}

impl SimVehicle {
    /// The world of `scenario` and `seed` behind the rules of `kind` (recommended settings).
    pub fn new(scenario: &Scenario, seed: u64, kind: AutopilotKind) -> Result<Self, TrialError> {
        let mass = scenario.world().vehicle.mass_kg;
        Self::with_rules(scenario, seed, VehicleRules::recommended(kind, mass))
    }

    /// … behind `rules` (a misconfigured vehicle, for the tests).
    pub fn with_rules(
        scenario: &Scenario,
        seed: u64,
        rules: VehicleRules,
    ) -> Result<Self, TrialError> {
        let kind = rules.kind;
        let mut rules = rules;
        if kind == AutopilotKind::Ardupilot {
            // The field guide's PLND_LAG: the camera's mean latency and a period for the link.
            let c = &scenario.world().camera;
            let lag = 0.5 * (c.latency_min_s + c.latency_max_s) + 0.01;
            rules.precision_landing = PrecisionLandingRules {
                lag_s: lag,
                ..rules.precision_landing
            };
        }
        let problems = scenario.problems();
        if !problems.is_empty() {
            return Err(TrialError::Invalid { problems });
        }
        let stack = scenario.stack();
        let world_config = scenario.world();
        let Setup { world, end, .. } = setup(scenario, &stack, stack.pad.height_m, seed)?;
        let thrust = ThrustModelConfig {
            max_thrust_n: world_config.vehicle.max_thrust_n(),
            battery_compensation: false,
            ..ThrustModelConfig::default()
        };
        Ok(SimVehicle {
            kind,
            world,
            autopilot: EmulatedAutopilot::new(rules, ThrustModel::new(&thrust)),
            faults: DetectionFaults::new(&world_config.camera.faults(), seed),
            origin: ARENA_ORIGIN,
            range_limits: (
                world_config.rangefinder.min_range_m,
                world_config.rangefinder.max_range_m,
            ),
            landed: None,
            ending: None,
            end,
            outbox: Outbox::new(VEHICLE_IDS),
            poses: [(f64::NEG_INFINITY, Vec3::zeros(), Quat::identity()); POSE_HISTORY],
            pose_count: 0,
            last_odometry: None,
            boot_offset_ns: BOOT_OFFSET_NS,
            interval_requests: 0,
            timesync_asked: std::collections::BTreeSet::new(),
            timesync_answers: 0,
            frame_latency: Time::from_secs_f64(
                0.5 * (world_config.camera.latency_min_s + world_config.camera.latency_max_s),
            ),
        })
    }

    /// The car's true pad centre and velocity now (world ENU): what an operator flying by
    /// sight sees.
    pub fn car_seen(&self) -> (Vec3, Vec3) {
        let c = self.world.car_state(self.world.time());
        (c.p_w, c.v_w())
    }

    /// The true pose at `t_s` (the nearest kept; the oldest when `t_s` is before it).
    fn pose_at(&self, t_s: f64) -> (Vec3, Quat) {
        let n = self.pose_count.min(POSE_HISTORY);
        let mut best = (
            f64::INFINITY,
            self.world.uav_state().p_w,
            self.world.uav_state().q_wb,
        );
        for k in 0..n {
            let (t, p, q) = self.poses[(self.pose_count - 1 - k) % POSE_HISTORY];
            let d = (t - t_s).abs();
            if d < best.0 {
                best = (d, p, q);
            }
        }
        (best.1, best.2)
    }

    /// A `LANDING_TARGET` in the frame the vehicle's controller flies (the world's).
    fn landing_target_in_world(&self, now_s: f64, target: &LandingTarget) -> Option<Vec3> {
        match (self.kind, target) {
            // ArduPilot takes the measurement as PLND_LAG old and rotates it with its attitude then.
            (AutopilotKind::Ardupilot, LandingTarget::Body { v_b, .. }) => {
                let lag = self.autopilot.rules().precision_landing.lag_s;
                let (p, q) = self.pose_at(now_s - lag);
                Some(p + q * v_b)
            }
            // PX4 flies its local frame: the target relative to its latest local position.
            (AutopilotKind::Px4, LandingTarget::Local { p_local, .. }) => {
                let (m, truth) = self.last_odometry?;
                let back = Quat::from_axis_angle(&Vec3::z_axis(), -self.world.fc_yaw_offset_rad());
                Some(truth + back * (p_local - m.p_fc))
            }
            _ => None,
        }
    }

    /// Where the UAV starts (world ENU).
    pub fn start(&self) -> Vec3 {
        self.world.uav_state().p_w
    }

    /// The flight controller reboots its clock (for the tests: on the ground, before arming;
    /// its clock reads 0 from now on, the stream rates it was asked for forgotten).
    pub fn reboot_clock(&mut self) {
        self.boot_offset_ns = -self.world.time().as_nanos();
    }

    /// Answers to the vehicle's own TIMESYNC requests.
    pub fn timesync_answers(&self) -> u64 {
        self.timesync_answers
    }

    /// `MAV_CMD_SET_MESSAGE_INTERVAL` requests received.
    pub fn interval_requests(&self) -> u64 {
        self.interval_requests
    }

    /// The autopilot emulated.
    pub fn kind(&self) -> AutopilotKind {
        self.kind
    }

    /// The local frame's geodetic origin.
    pub fn origin(&self) -> &GeoOrigin {
        &self.origin
    }

    /// The UAV's true position now (world ENU).
    pub fn uav_position(&self) -> Vec3 {
        self.world.uav_state().p_w
    }

    /// The world's time.
    pub fn time(&self) -> Time {
        self.world.time()
    }

    /// The emulated autopilot.
    pub fn autopilot(&self) -> &EmulatedAutopilot {
        &self.autopilot
    }

    /// The touchdown (time, distance from the pad's centre), once landed.
    pub fn landed(&self) -> Option<(Time, f64)> {
        self.landed
    }

    /// How the flight ended (`None`: still flying).
    pub fn ending(&self) -> Option<VehicleEnding> {
        self.ending
    }

    fn send(&mut self, out: &mut Vec<(MavHeader, MavMessage)>, msg: MavMessage) {
        self.outbox.push(out, msg);
    }

    fn handle(
        &mut self,
        now_s: f64,
        vehicle_ns: i64,
        msg: &MavMessage,
        out: &mut Vec<(MavHeader, MavMessage)>,
    ) {
        let kind = self.kind;
        match msg {
            MavMessage::SET_ATTITUDE_TARGET(d) => self.autopilot.on_attitude_target(
                now_s,
                AttitudeTarget {
                    q: d.q,
                    body_rates: [d.body_roll_rate, d.body_pitch_rate, d.body_yaw_rate],
                    thrust: d.thrust,
                    type_mask: d.type_mask.bits(),
                },
            ),
            // An answer to the vehicle's own request (it asks every second, as PX4 does).
            MavMessage::TIMESYNC(d) if d.tc1 != 0 && self.timesync_asked.remove(&d.ts1) => {
                self.timesync_answers += 1;
            }
            MavMessage::TIMESYNC(d) if d.tc1 != 0 => {}
            MavMessage::TIMESYNC(d) if d.tc1 == 0 => {
                let answer = ClockSync::answer(d.ts1, vehicle_ns);
                self.send(out, ClockSync::message(answer));
            }
            MavMessage::LANDING_TARGET(d) => {
                let seen = LandingTarget::from_mavlink(d)
                    .and_then(|t| self.landing_target_in_world(now_s, &t));
                if let Some(p) = seen {
                    self.autopilot.on_landing_target(now_s, p);
                }
            }
            MavMessage::COMMAND_INT(d) if d.command == MavCmd::MAV_CMD_DO_REPOSITION => {
                let p = self.origin.to_local(
                    f64::from(d.x) * 1e-7,
                    f64::from(d.y) * 1e-7,
                    f64::from(d.z) + self.origin.alt_m,
                );
                let accepted =
                    p.iter().all(|c| c.is_finite()) && self.autopilot.on_reposition(&p).is_ok();
                self.acknowledge(out, d.command, accepted);
            }
            MavMessage::PARAM_REQUEST_READ(d) => {
                let name = alight_mavlink::profile::parameter_name(&d.param_id);
                if let Some(v) = self.autopilot.rules().parameter(name) {
                    let reply = MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
                        param_value: v,
                        param_count: 1,
                        param_index: 0,
                        param_id: d.param_id,
                        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
                    });
                    self.send(out, reply);
                }
            }
            MavMessage::COMMAND_LONG(d) => {
                let p = self.world.uav_state().p_w;
                let accepted = match d.command {
                    MavCmd::MAV_CMD_DO_SET_MODE => {
                        let custom = match kind {
                            AutopilotKind::Px4 => {
                                ((d.param2 as u32) << 16) | ((d.param3 as u32) << 24)
                            }
                            AutopilotKind::Ardupilot => d.param2 as u32,
                        };
                        self.autopilot
                            .on_set_mode(now_s, kind.decode(custom), &p)
                            .is_ok()
                    }
                    MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => {
                        let forced = d.param2 == FORCE_DISARM_MAGIC;
                        let moving = self.world.uav_state().v_w.norm() > 0.3;
                        self.autopilot
                            .on_arm(d.param1 > 0.5, forced, moving)
                            .is_ok()
                    }
                    MavCmd::MAV_CMD_NAV_TAKEOFF => {
                        d.param7.is_finite()
                            && self.autopilot.on_takeoff(&p, f64::from(d.param7)).is_ok()
                    }
                    // Its streams run at the simulated sensors' rates: accepted as they are.
                    MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL => {
                        self.interval_requests += 1;
                        true
                    }
                    _ => false,
                };
                self.acknowledge(out, d.command, accepted);
            }
            _ => {}
        }
    }

    fn acknowledge(&mut self, out: &mut Vec<(MavHeader, MavMessage)>, command: MavCmd, ok: bool) {
        let ack = MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
            command,
            result: if ok {
                MavResult::MAV_RESULT_ACCEPTED
            } else {
                MavResult::MAV_RESULT_DENIED
            },
            ..Default::default()
        });
        self.send(out, ack);
    }

    /// One control period: take `frames`, fly, append what the vehicle says to `out` and what
    /// its camera gives to `camera` (with their arrival times on the world's clock: a
    /// detection's own latency; a frame the camera's mean latency after its exposure).
    pub fn step(
        &mut self,
        frames: &[(MavHeader, MavMessage)],
        out: &mut Vec<(MavHeader, MavMessage)>,
        camera: &mut Vec<(Time, CameraOutput)>,
    ) {
        if self.ending.is_some() {
            return;
        }
        let t = self.world.time();
        let now_s = t.as_secs_f64();
        let vehicle_ns = t.as_nanos() + self.boot_offset_ns;
        for (_, msg) in frames {
            self.handle(now_s, vehicle_ns, msg, out);
        }
        let truth = *self.world.uav_state();
        self.poses[self.pose_count % POSE_HISTORY] = (now_s, truth.p_w, truth.q_wb);
        self.pose_count += 1;
        let cmd = self
            .autopilot
            .step(now_s, &truth, self.world.fc_yaw_offset_rad());
        self.world
            .set_command(cmd.unwrap_or(AttitudeCommand::level(0.0)));
        let event = self.world.advance();
        if self.landed.is_none() {
            match event.map(|e| (e.at, e.contact)) {
                Some((at, Contact::Landed { error_m, .. })) => {
                    self.landed = Some((at, error_m));
                    self.world.hold_on_roof();
                }
                Some((at, Contact::FellOff(_))) => {
                    self.ending = Some(VehicleEnding {
                        outcome: Outcome::FellOff,
                        at,
                    });
                }
                Some((at, Contact::Crashed)) => {
                    self.ending = Some(VehicleEnding {
                        outcome: Outcome::Crashed,
                        at,
                    });
                }
                None => {}
            }
        }
        let boot = self.boot_offset_ns;
        let frame_latency = self.frame_latency;
        match self.world.camera_mut() {
            WorldCamera::StandIn(c) => {
                while let Some(a) = self.faults.poll(c.as_mut(), t) {
                    let d = a.detection;
                    camera.push((
                        a.available_at,
                        CameraOutput::Detection(PixelDetection {
                            exposure: Exposure::VehicleClockNs(d.t_capture.as_nanos() + boot),
                            pixel: d.pixel,
                            ring_diameter_px: d.ring_diameter_px,
                            sigma_m: d.sigma_m,
                        }),
                    ));
                }
            }
            WorldCamera::Rendered(c) => {
                while let Some((exposed, image)) = c.front(t) {
                    camera.push((
                        exposed + frame_latency,
                        CameraOutput::Frame {
                            exposure_vehicle_ns: exposed.as_nanos() + boot,
                            image: image.to_vec(),
                        },
                    ));
                    c.pop_front();
                }
            }
        }
        let usec = |ns: i64| (ns.max(0) / 1000) as u64;
        while let Some(m) = self.world.poll_odometry() {
            let (p_then, _) = self.pose_at(m.t.as_secs_f64());
            self.last_odometry = Some((m, p_then));
            let d = odometry_to_mavlink(&m, usec(m.t.as_nanos() + self.boot_offset_ns));
            self.send(out, MavMessage::ODOMETRY(d));
        }
        while let Some(f) = self.world.poll_rtk() {
            let d = fix_to_mavlink(&f, &self.origin, usec(f.t.as_nanos() + self.boot_offset_ns));
            self.send(out, MavMessage::GPS_RAW_INT(d));
        }
        let (lo, hi) = self.range_limits;
        let r = range_to_mavlink(
            self.world.rangefinder(),
            lo,
            hi,
            (vehicle_ns / 1_000_000) as u32,
        );
        self.send(out, MavMessage::DISTANCE_SENSOR(r));
        if t.as_nanos() % 1_000_000_000 == 0 {
            let mut base = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
            if self.autopilot.armed() {
                base |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
            }
            let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                custom_mode: self.kind.custom_mode(self.autopilot.mode()),
                mavtype: MavType::MAV_TYPE_HEXAROTOR,
                autopilot: match self.kind {
                    AutopilotKind::Px4 => MavAutopilot::MAV_AUTOPILOT_PX4,
                    AutopilotKind::Ardupilot => MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
                },
                base_mode: base,
                system_status: MavState::MAV_STATE_ACTIVE,
                mavlink_version: 3,
            });
            self.send(out, hb);
            // Its own TIMESYNC request (the last few kept to match answers).
            let ts1 = vehicle_ns;
            if self.timesync_asked.len() >= 8 {
                self.timesync_asked.pop_first();
            }
            self.timesync_asked.insert(ts1);
            self.send(out, ClockSync::message(ClockSync::request(ts1)));
        }
        let t_after = self.world.time();
        if let Some((at, _)) = self.landed {
            if !self.autopilot.armed() || (t_after - at).as_secs_f64() > 3.0 {
                self.ending = Some(VehicleEnding {
                    outcome: Outcome::Landed,
                    at: t_after,
                });
            }
        }
        if self.ending.is_none() && t_after >= self.end {
            self.ending = Some(VehicleEnding {
                outcome: Outcome::Timeout,
                at: t_after,
            });
        }
    }

    /// The mode's name (`companion`, `hold`, `land`, `other`).
    pub fn mode_name(&self) -> &'static str {
        self.autopilot.mode().name()
    }
}
