//! The companion computer's side of a MAVLink flight: the stack (the §7 state source, the
//! perception that localises camera pixels, the autopilot) behind the flight controller's edge
//! (`alight_mavlink`): clock mapping, supervision, telemetry in, attitude targets and mode
//! requests out. Pure: time and the frames that arrived are passed in, the frames to send come
//! out; the same code runs in the in-process loopback and behind a real link.
//!
//! Order of a flight (`alight_mavlink::supervisor`): stream targets with idle thrust from the
//! first telemetry, arm, request the companion mode after the warm-up (PX4 1.2 s: it needs a
//! second of setpoints; ArduPilot 0.1 s), take the mode as granted on its COMMAND_ACK or the next
//! heartbeat, then run the autopilot every period on the estimate; on touchdown a forced disarm.
//! Telemetry from any system or component other than the vehicle's is ignored and counted, but
//! for one thing: the operator's abort, a `COMMAND_LONG` from the ground station (system 255)
//! addressed to the companion — `MAV_CMD_DO_GO_AROUND`, or `MAV_CMD_DO_PAUSE_CONTINUE` with
//! param1 0 — acknowledged, and handled as Ctrl-C on `fly` (hand over to the hold).
//!
//! An autopilot that reboots (its ODOMETRY time falls back by more than a second) is re-synced
//! (TIMESYNC starts over) and asked for its streams again: a reboot forgets the rates asked for.
//!
//! Before anything else it reads the parameters it depends on (`PARAM_REQUEST_READ`, repeated
//! every second) and refuses to fly — [`Companion::refusal`] says which and why — when one is
//! wrong (`alight_mavlink::profile`'s rules) or unanswered after 5 s.
//!
//! With [`CompanionOutput::LandingTarget`] it commands nothing (no arming, no mode, no attitude
//! target): it runs perception, the car tracker and its prediction, and sends `LANDING_TARGET`
//! at the camera's rate for the autopilot's own precision landing (`alight_mavlink::landing_target`):
//! to ArduPilot the measured body vector at each exposure, to PX4 the predicted pad position for
//! the time of sending in PX4's local frame (from the latest ODOMETRY's local position and the
//! stack's own estimate at its time, with the estimated compass offset).
//!
//! It answers the autopilot's own TIMESYNC requests (PX4 and ArduPilot estimate the link's
//! latency with them). It speaks as `MAV_TYPE_ONBOARD_CONTROLLER` / `MAV_AUTOPILOT_INVALID` (a HEARTBEAT every
//! second) and, at its first period and again every 5 s until the vehicle's telemetry flows,
//! asks for its streams with `MAV_CMD_SET_MESSAGE_INTERVAL`: ODOMETRY at 50 Hz, GPS_RAW_INT at
//! 10 Hz, DISTANCE_SENSOR at 50 Hz.

use crate::autopilot::{Autopilot, AutopilotError};
use crate::pilot::{PilotInputs, PilotOutput};
use crate::stack::StackConfig;
use crate::state_source::{StateSource, UavSensors};
use alight_estimation::car_estimator::CarTracker;
use alight_mavlink::landing_target::LandingTarget;
use alight_mavlink::mavlink::dialects::common::{
    AttitudeTargetTypemask, MavAutopilot, MavCmd, MavMessage, MavModeFlag, MavResult, MavState,
    MavType, COMMAND_ACK_DATA, COMMAND_LONG_DATA, HEARTBEAT_DATA, PARAM_REQUEST_READ_DATA,
    SET_ATTITUDE_TARGET_DATA,
};
use alight_mavlink::mavlink::MavHeader;
use alight_mavlink::profile::RequiredParameter;
use alight_mavlink::profile::FORCE_DISARM_MAGIC;
use alight_mavlink::telemetry::{
    fix_from_mavlink, odometry_from_mavlink, range_from_mavlink, GeoOrigin,
};
use alight_mavlink::wire::Outbox;
use alight_mavlink::{
    AutopilotKind, ClockSync, CommandEncoder, FlightMode, Stage, Supervisor, SupervisorConfig,
    ThrustModel, ThrustModelConfig,
};
use alight_msgs::Quat;
use alight_msgs::{AttitudeCommand, FcOdometry, GnssFix, PadDetection, Time, UavState, Vec3};
use alight_vision::{DetectorError, Perception};

/// What the companion sends the autopilot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CompanionOutput {
    /// It flies: attitude targets, arming, modes (`alight fly`'s default).
    #[default]
    AttitudeTargets,
    /// It only reports the target: `LANDING_TARGET` for a stock precision landing.
    LandingTarget,
}

/// The vehicle's system and component ids the companion listens to.
pub const VEHICLE_IDS: (u8, u8) = (1, 1);
/// The companion's own (`MAV_COMP_ID_ONBOARD_COMPUTER`).
pub const COMPANION_IDS: (u8, u8) = (1, 191);
/// The ground station's system id whose abort command the companion obeys (255, the usual).
pub const OPERATOR_SYSTEM: u8 = 255;

/// When a frame was exposed, on the clock its camera knows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Exposure {
    /// The vehicle's clock, ns (a camera the autopilot timestamps: the simulator's channel).
    VehicleClockNs(i64),
    /// The companion's own clock (a camera on the companion: V4L2, a directory of frames).
    CompanionClock(Time),
}

/// A camera detection before localisation: the pattern's pixel, seen at the exposure — what a
/// camera source hands the companion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelDetection {
    /// The exposure time.
    pub exposure: Exposure,
    /// The pattern's centre, pixels.
    pub pixel: [f64; 2],
    /// The ring's apparent diameter, pixels.
    pub ring_diameter_px: f64,
    /// The detector's claimed 1-σ, m.
    pub sigma_m: f64,
}

/// The §4 detector for a camera source's frames on the companion's side: a frame in, the
/// pattern's pixel with its exposure out (the companion's perception localises it). One per
/// camera thread (`alight fly`) or loopback.
pub struct PixelDetector {
    detector: alight_vision::detector::Detector,
    camera: alight_vision::FisheyeCamera,
}

impl PixelDetector {
    /// For `stack`'s camera and pattern, its tables built (start-up).
    pub fn new(stack: &StackConfig) -> Result<Self, CompanionError> {
        let camera = stack
            .camera
            .intrinsics
            .to_camera()
            .map_err(|e| CompanionError::Camera(e.to_string()))?;
        let config = alight_vision::detector::DetectorConfig {
            pattern: stack.pad.pattern(),
            ..stack.vision.detector
        };
        let mut detector =
            alight_vision::detector::Detector::new(&config, camera.width(), camera.height())?;
        detector.prepare(&camera)?;
        Ok(PixelDetector { detector, camera })
    }

    /// The pattern in `image` (the camera's size, 8-bit gray) exposed at `exposure`, with the
    /// stack's height above the pad as the threshold box's hint.
    pub fn detect(
        &mut self,
        exposure: Exposure,
        image: &[u8],
        height_above_pad_m: Option<f64>,
    ) -> Option<PixelDetection> {
        let d = self
            .detector
            .detect(image, height_above_pad_m, &self.camera)?;
        Some(PixelDetection {
            exposure,
            pixel: d.centre_px,
            ring_diameter_px: 2.0 * d.ellipse.semi_axes[0],
            sigma_m: 0.0,
        })
    }
}

/// Why the companion could not be built.
#[derive(Debug, thiserror::Error)]
pub enum CompanionError {
    /// The stack's autopilot.
    #[error(transparent)]
    Autopilot(#[from] AutopilotError),
    /// Perception.
    #[error("vision: {0}")]
    Perception(#[from] DetectorError),
    /// The camera calibration.
    #[error("camera.intrinsics: {0}")]
    Camera(String),
}

/// What the companion did so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CompanionStats {
    /// Frames from other systems or components, ignored.
    pub foreign_ignored: u64,
    /// Telemetry dropped before the clock was mapped.
    pub unsynced_dropped: u64,
    /// Camera detections localised.
    pub detections: u64,
    /// `LANDING_TARGET`s sent.
    pub landing_targets: u64,
    /// Autopilot reboots seen.
    pub reboots: u64,
}

/// The companion (module docs).
pub struct Companion {
    kind: AutopilotKind,
    source: StateSource,
    pilot: Autopilot,
    perception: Perception,
    supervisor: Supervisor,
    encoder: CommandEncoder,
    clock: ClockSync,
    origin: GeoOrigin,
    start: Vec3,
    odometry: Vec<FcOdometry>,
    fixes: Vec<GnssFix>,
    detections: Vec<PadDetection>,
    previous_detections: Vec<PadDetection>,
    range: Option<f64>,
    last_telemetry: Option<Time>,
    reported_mode: Option<FlightMode>,
    reported_armed: bool,
    requested: Option<FlightMode>,
    arm_requested: bool,
    last_sync_s: f64,
    last_arm_s: f64,
    last_heartbeat_s: f64,
    last_interval_request_s: f64,
    last_out: Option<PilotOutput>,
    outbox: Outbox,
    stats: CompanionStats,
    parameters: Vec<(RequiredParameter, Option<f32>)>,
    advised: Vec<(RequiredParameter, Option<f32>)>,
    parameters_asked_s: Option<(f64, f64)>,
    parameters_ok: bool,
    refusal: Option<Vec<String>>,
    abort: bool,
    output: CompanionOutput,
    tracker: CarTracker,
    pad_height_m: f64,
    last_odometry: Option<FcOdometry>,
    last_remote_ns: Option<i64>,
    streams_flowing: bool,
    last_state: UavState,
    last_state_t: Time,
    stepped: Option<PilotOutput>,
    timesync_asked: Option<i64>,
}

/// What went into the stack and came out of it in the companion's last period (for the flight
/// log: the same channels a simulated trial records, so a field flight replays the same way).
pub struct CompanionIo<'a> {
    /// The period's time (the companion's clock).
    pub t: Time,
    /// The state the state source gave.
    pub state: &'a UavState,
    /// The period's sensor messages (ODOMETRY, GPS_RAW_INT, the range).
    pub odometry: &'a [FcOdometry],
    /// … the fixes.
    pub fixes: &'a [GnssFix],
    /// … the range, m.
    pub range_m: Option<f64>,
    /// The detections localised this period (the pilot's input; the state source takes them
    /// next period).
    pub detections: &'a [PadDetection],
    /// The pilot's output, when it ran this period (only while commanding).
    pub output: Option<&'a PilotOutput>,
}

/// How long the parameters may go unanswered, s.
const PARAMETER_TIMEOUT_S: f64 = 5.0;

impl Companion {
    /// The companion for `stack` against `kind`, the UAV starting at `start` (world ENU), the
    /// local frame's geodetic `origin`.
    pub fn new(
        stack: &StackConfig,
        kind: AutopilotKind,
        start: Vec3,
        origin: GeoOrigin,
        control_period: Time,
    ) -> Result<Self, CompanionError> {
        let camera = stack
            .camera
            .intrinsics
            .to_camera()
            .map_err(|e| CompanionError::Camera(e.to_string()))?;
        let perception = Perception::localizer_only(
            &stack.vision,
            &camera,
            &stack.camera.mount,
            &stack.pad.pattern(),
            stack.pad.height_m,
            control_period,
        )?;
        Ok(Companion {
            kind,
            source: StateSource::new(&stack.estimator.uav, start, stack.pad.height_m),
            pilot: Autopilot::new(stack)?,
            perception,
            supervisor: Supervisor::new(SupervisorConfig {
                offboard_warmup_s: match kind {
                    AutopilotKind::Px4 => 1.2,
                    AutopilotKind::Ardupilot => 0.1,
                },
                ..SupervisorConfig::default()
            }),
            encoder: CommandEncoder {
                kind,
                autopilot_boosts: false,
                thrust: ThrustModel::new(&ThrustModelConfig {
                    max_thrust_n: stack.airframe.max_thrust_n,
                    battery_compensation: false,
                    ..ThrustModelConfig::default()
                }),
            },
            clock: ClockSync::new(),
            origin,
            start,
            odometry: Vec::with_capacity(16),
            fixes: Vec::with_capacity(16),
            detections: Vec::with_capacity(16),
            previous_detections: Vec::with_capacity(16),
            range: None,
            last_telemetry: None,
            reported_mode: None,
            reported_armed: false,
            requested: None,
            arm_requested: false,
            last_sync_s: f64::NEG_INFINITY,
            last_arm_s: f64::NEG_INFINITY,
            last_heartbeat_s: f64::NEG_INFINITY,
            last_interval_request_s: f64::NEG_INFINITY,
            last_out: None,
            outbox: Outbox::new(COMPANION_IDS),
            stats: CompanionStats::default(),
            parameters: kind
                .required_parameters()
                .iter()
                .map(|p| (*p, None))
                .collect(),
            advised: kind
                .advised_parameters()
                .iter()
                .map(|p| (*p, None))
                .collect(),
            parameters_asked_s: None,
            parameters_ok: false,
            refusal: None,
            abort: false,
            output: CompanionOutput::AttitudeTargets,
            tracker: stack.car_tracker(),
            pad_height_m: stack.pad.height_m,
            last_odometry: None,
            last_remote_ns: None,
            streams_flowing: false,
            last_state: UavState::at_rest(start),
            stepped: None,
            last_state_t: Time::ZERO,
            timesync_asked: None,
        })
    }

    /// The same companion sending `output` instead (before its first step).
    pub fn with_output(mut self, output: CompanionOutput) -> Self {
        self.output = output;
        let required = match output {
            CompanionOutput::AttitudeTargets => self.kind.required_parameters(),
            CompanionOutput::LandingTarget => self.kind.landing_target_parameters(),
        };
        self.parameters = required.iter().map(|p| (*p, None)).collect();
        self
    }

    /// What it sends.
    pub fn output(&self) -> CompanionOutput {
        self.output
    }

    /// Whether the vehicle's last heartbeat (or accepted request) said armed.
    pub fn reported_armed(&self) -> bool {
        self.reported_armed
    }

    /// The last period's inputs and output ([`CompanionIo`]).
    pub fn io(&self) -> CompanionIo<'_> {
        CompanionIo {
            t: self.last_state_t,
            state: &self.last_state,
            odometry: &self.odometry,
            fixes: &self.fixes,
            range_m: self.range,
            detections: &self.detections,
            output: self.stepped.as_ref(),
        }
    }

    /// The stack's height above the pad now (`None` before the first estimate), m: the
    /// detector's hint for its threshold box.
    pub fn height_above_pad_m(&self) -> Option<f64> {
        self.source
            .last_estimate()
            .map(|e| e.state.p_w.z - self.pad_height_m)
    }

    /// The age of the vehicle's telemetry at `now` (`None`: none yet), s.
    pub fn telemetry_age_s(&self, now: Time) -> Option<f64> {
        self.last_telemetry.map(|l| (now - l).as_secs_f64())
    }

    /// The supervision's stage.
    pub fn stage(&self) -> Stage {
        self.supervisor.stage()
    }

    /// The operator aborts: from the next period the supervision hands over to the hold.
    pub fn abort(&mut self) {
        self.abort = true;
    }

    /// The mode the vehicle last reported (heartbeat or an accepted request).
    pub fn reported_mode(&self) -> Option<FlightMode> {
        self.reported_mode
    }

    /// Why the companion refused to fly (each line a parameter, its value and the reason).
    pub fn refusal(&self) -> Option<&[String]> {
        self.refusal.as_deref()
    }

    /// The recommended parameters that are not as the field guide says (or have not answered),
    /// each with the reason: warnings, not a refusal.
    pub fn parameter_warnings(&self) -> Vec<String> {
        self.advised
            .iter()
            .filter_map(|(p, v)| match v {
                Some(v) => p.mismatch(*v),
                None => Some(format!("{}: no answer to PARAM_REQUEST_READ", p.name)),
            })
            .collect()
    }

    /// Read the parameters (module docs); true once they are all known and right.
    fn check_parameters(&mut self, now_s: f64, out: &mut Vec<(MavHeader, MavMessage)>) -> bool {
        if self.parameters_ok {
            return true;
        }
        if self.refusal.is_some() {
            return false;
        }
        // Before the flight: allocating here is start-up, not the control loop.
        let missing: Vec<&'static str> = self
            .parameters
            .iter()
            .filter(|(_, v)| v.is_none())
            .map(|(p, _)| p.name)
            .collect();
        if missing.is_empty() {
            let wrong: Vec<String> = self
                .parameters
                .iter()
                .filter_map(|(p, v)| v.and_then(|v| p.mismatch(v)))
                .collect();
            if wrong.is_empty() {
                self.parameters_ok = true;
                return true;
            }
            self.refusal = Some(wrong);
            self.supervisor.refuse();
            return false;
        }
        let (first, last) = *self
            .parameters_asked_s
            .get_or_insert((now_s, f64::NEG_INFINITY));
        if now_s - first > PARAMETER_TIMEOUT_S {
            self.refusal = Some(
                missing
                    .iter()
                    .map(|name| format!("{name}: no answer to PARAM_REQUEST_READ within {PARAMETER_TIMEOUT_S} s"))
                    .collect(),
            );
            self.supervisor.refuse();
            return false;
        }
        if now_s - last >= 1.0 {
            self.parameters_asked_s = Some((first, now_s));
            let advised: Vec<&'static str> = self
                .advised
                .iter()
                .filter(|(_, v)| v.is_none())
                .map(|(p, _)| p.name)
                .collect();
            for name in missing.into_iter().chain(advised) {
                self.send(
                    out,
                    MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
                        param_index: -1,
                        target_system: VEHICLE_IDS.0,
                        target_component: VEHICLE_IDS.1,
                        param_id: name.into(),
                    }),
                );
            }
        }
        false
    }

    /// The counters.
    pub fn stats(&self) -> CompanionStats {
        self.stats
    }

    /// The autopilot's last output.
    pub fn last_output(&self) -> Option<&PilotOutput> {
        self.last_out.as_ref()
    }

    /// The clock mapping (for logs: the offset to the autopilot's clock).
    pub fn clock(&self) -> &ClockSync {
        &self.clock
    }

    /// One period at `now` (the companion's clock): the frames that arrived and the camera
    /// detections that arrived; the messages to send are appended to `out` with their headers.
    pub fn step(
        &mut self,
        now: Time,
        frames: &[(MavHeader, MavMessage)],
        camera: &[PixelDetection],
        out: &mut Vec<(MavHeader, MavMessage)>,
    ) {
        let kind = self.kind;
        self.odometry.clear();
        self.fixes.clear();
        for (header, msg) in frames {
            if (header.system_id, header.component_id) != VEHICLE_IDS {
                if header.system_id == OPERATOR_SYSTEM && is_abort_for_us(msg) {
                    self.abort = true;
                    if let MavMessage::COMMAND_LONG(d) = msg {
                        let ack = MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
                            command: d.command,
                            result: MavResult::MAV_RESULT_ACCEPTED,
                            target_system: header.system_id,
                            target_component: header.component_id,
                            ..Default::default()
                        });
                        self.send(out, ack);
                    }
                    continue;
                }
                self.stats.foreign_ignored += 1;
                continue;
            }
            self.take(now, kind, msg);
        }
        let now_s = now.as_secs_f64();
        if now_s - self.last_heartbeat_s >= 1.0 {
            self.last_heartbeat_s = now_s;
            self.send(
                out,
                MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                    custom_mode: 0,
                    mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
                    autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
                    base_mode: MavModeFlag::empty(),
                    system_status: MavState::MAV_STATE_ACTIVE,
                    mavlink_version: 3,
                }),
            );
        }
        if !self.streams_flowing && now_s - self.last_interval_request_s >= 5.0 {
            self.last_interval_request_s = now_s;
            // ODOMETRY (331) 50 Hz, GPS_RAW_INT (24) 10 Hz, DISTANCE_SENSOR (132) 50 Hz.
            for (id, hz) in [(331.0, 50.0), (24.0, 10.0), (132.0, 50.0)] {
                let p = [id, 1e6 / hz, 0.0];
                self.send(out, command_long(MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, p));
            }
        }
        if let Some(ts1) = self.timesync_asked.take() {
            let answer = ClockSync::answer(ts1, now.as_nanos());
            self.send(out, ClockSync::message(answer));
        }
        if now_s - self.last_sync_s >= 0.5 {
            self.last_sync_s = now_s;
            self.send(out, ClockSync::message(ClockSync::request(now.as_nanos())));
        }
        // The stack.
        let phase = self.last_out.and_then(|o| o.phase);
        let car = self.last_out.and_then(|o| o.car_estimate);
        let sensors = UavSensors {
            odometry: &self.odometry,
            fixes: &self.fixes,
            range_m: self.range,
            detections: &self.previous_detections,
        };
        let state = self.source.update(
            now,
            &sensors,
            phase,
            car.as_ref(),
            &UavState::at_rest(self.start),
        );
        self.perception.record_state(now, &state);
        self.last_state = state;
        self.last_state_t = now;
        self.stepped = None;
        self.detections.clear();
        for d in camera {
            let t = match d.exposure {
                Exposure::CompanionClock(t) => t,
                Exposure::VehicleClockNs(ns) => match self.clock.to_local(ns) {
                    Some(local) => Time::from_nanos(local),
                    None => continue,
                },
            };
            let located = self.perception.believed_state(t).and_then(|pose| {
                self.perception
                    .localize_pixel(t, &pose, d.pixel, Some(d.ring_diameter_px))
            });
            if let Some(r) = located {
                self.stats.detections += 1;
                self.detections.push(PadDetection {
                    sigma_m: d.sigma_m.max(r.sigma_m),
                    ..r
                });
            }
        }
        self.previous_detections.clone_from(&self.detections);
        if !self.check_parameters(now_s, out) {
            return;
        }
        if self.output == CompanionOutput::LandingTarget {
            self.report_target(now, &state, out);
            return;
        }
        let age = self.last_telemetry.map(|l| (now - l).as_secs_f64());
        let touchdown = self.last_out.is_some_and(|o| !o.motors_on);
        let actions = self
            .supervisor
            .step(now_s, age, self.reported_mode, touchdown, self.abort);
        let commanding = matches!(self.supervisor.stage(), Stage::Commanding) || actions.command;
        let output = commanding.then(|| {
            self.pilot.update(&PilotInputs {
                t: now,
                uav: &state,
                detections: &self.detections,
                range_m: self.range,
            })
        });
        if output.is_some() {
            self.last_out = output;
        }
        self.stepped = output;
        if actions.stream {
            let yaw_offset = self
                .source
                .last_estimate()
                .map_or(0.0, |e| e.health.yaw_offset_rad);
            let command = match output {
                Some(o) if actions.command => o.command,
                // Before commanding: the attitude as it is, idle thrust (on the ground).
                _ => AttitudeCommand {
                    q_wb: state.q_wb,
                    omega_b: Vec3::zeros(),
                    thrust_n: 0.0,
                },
            };
            let t = self.encoder.encode(&command, yaw_offset, None);
            self.send(
                out,
                MavMessage::SET_ATTITUDE_TARGET(SET_ATTITUDE_TARGET_DATA {
                    time_boot_ms: (now.as_nanos() / 1_000_000) as u32,
                    q: t.q,
                    body_roll_rate: t.body_rates[0],
                    body_pitch_rate: t.body_rates[1],
                    body_yaw_rate: t.body_rates[2],
                    thrust: t.thrust,
                    target_system: VEHICLE_IDS.0,
                    target_component: VEHICLE_IDS.1,
                    type_mask: AttitudeTargetTypemask::from_bits_truncate(t.type_mask),
                    ..Default::default()
                }),
            );
            if !self.reported_armed && now_s - self.last_arm_s >= 0.5 {
                self.last_arm_s = now_s;
                self.arm_requested = true;
                self.send(
                    out,
                    command_long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0]),
                );
            }
        }
        if let Some(mode) = actions.request_mode {
            self.requested = Some(mode);
            let p = kind.set_mode_params(mode);
            self.send(out, command_long(MavCmd::MAV_CMD_DO_SET_MODE, p));
        }
        if actions.force_disarm {
            self.arm_requested = false;
            let p = [0.0, FORCE_DISARM_MAGIC, 0.0];
            self.send(out, command_long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, p));
        }
    }

    /// `LANDING_TARGET` for the autopilot's precision landing (module docs).
    fn report_target(
        &mut self,
        now: Time,
        state: &UavState,
        out: &mut Vec<(MavHeader, MavMessage)>,
    ) {
        let Some(offset) = self.clock.offset_ns() else {
            return;
        };
        let usec = |local: Time| ((local.as_nanos() + offset).max(0) / 1000) as u64;
        let height = state.p_w.z - self.pad_height_m;
        // Only what the car tracker accepts goes out: a false detection fails its gate.
        let accepted = crate::pilot::handle_detections(&mut self.tracker, &self.detections, height);
        self.tracker.update(now);
        let mut targets = [None; 4];
        match self.kind {
            AutopilotKind::Ardupilot => {
                let taken = self
                    .detections
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| accepted & (1 << i) != 0)
                    .map(|(_, d)| d);
                for (slot, d) in targets.iter_mut().zip(taken) {
                    let Some(pose) = self.perception.believed_state(d.t_capture) else {
                        continue;
                    };
                    let v_b = pose.q_wb.inverse() * (d.p_w - pose.p_w);
                    *slot = Some(LandingTarget::Body {
                        time_usec: usec(d.t_capture),
                        v_b,
                    });
                }
            }
            AutopilotKind::Px4 if !self.detections.is_empty() => {
                let predicted = self
                    .tracker
                    .prediction()
                    .sample(now)
                    .map(|p| p.p_w)
                    .or_else(|| self.tracker.estimate(now).map(|c| c.p_w));
                let local = self.last_odometry.and_then(|m| {
                    let pose = self.perception.believed_state(m.t)?;
                    let yaw = self
                        .source
                        .last_estimate()
                        .map_or(0.0, |e| e.health.yaw_offset_rad);
                    let to_fc = Quat::from_axis_angle(&Vec3::z_axis(), yaw);
                    Some(m.p_fc + to_fc * (predicted? - pose.p_w))
                });
                targets[0] = local.map(|p_local| LandingTarget::Local {
                    time_usec: usec(now),
                    p_local,
                });
            }
            AutopilotKind::Px4 => {}
        }
        for t in targets.into_iter().flatten() {
            self.stats.landing_targets += 1;
            self.send(out, MavMessage::LANDING_TARGET(t.to_mavlink()));
        }
    }

    fn take(&mut self, now: Time, kind: AutopilotKind, msg: &MavMessage) {
        match msg {
            // The autopilot's own request (tc1 = 0) is answered in this period's step.
            MavMessage::TIMESYNC(d) if d.tc1 == 0 => self.timesync_asked = Some(d.ts1),
            MavMessage::TIMESYNC(d) => {
                self.clock.observe(d.tc1, d.ts1, now.as_nanos());
            }
            MavMessage::HEARTBEAT(d) => {
                self.reported_mode = Some(kind.decode(d.custom_mode));
                self.reported_armed = d
                    .base_mode
                    .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
            }
            MavMessage::ODOMETRY(d) => {
                let remote_ns = d.time_usec as i64 * 1000;
                if self
                    .last_remote_ns
                    .is_some_and(|last| remote_ns < last - 1_000_000_000)
                {
                    // The autopilot rebooted: its clock and the rates it was asked for are gone.
                    self.stats.reboots += 1;
                    self.clock = ClockSync::new();
                    self.streams_flowing = false;
                    self.last_interval_request_s = f64::NEG_INFINITY;
                    self.last_sync_s = f64::NEG_INFINITY;
                }
                self.last_remote_ns = Some(remote_ns);
                let Some(local) = self.clock.to_local(d.time_usec as i64 * 1000) else {
                    self.stats.unsynced_dropped += 1;
                    return;
                };
                if let Some(m) = odometry_from_mavlink(d, Time::from_nanos(local)) {
                    self.last_odometry = Some(m);
                    self.streams_flowing = true;
                    self.supervisor
                        .note_latency(now.as_secs_f64(), (now - m.t).as_secs_f64());
                    self.odometry.push(m);
                    self.last_telemetry = Some(now);
                }
            }
            MavMessage::GPS_RAW_INT(d) => match self.clock.to_local(d.time_usec as i64 * 1000) {
                Some(local) => {
                    self.fixes
                        .push(fix_from_mavlink(d, &self.origin, Time::from_nanos(local)))
                }
                None => self.stats.unsynced_dropped += 1,
            },
            MavMessage::DISTANCE_SENSOR(d) => self.range = range_from_mavlink(d),
            MavMessage::PARAM_VALUE(d) => {
                let name = alight_mavlink::profile::parameter_name(&d.param_id);
                for (p, v) in self.parameters.iter_mut().chain(self.advised.iter_mut()) {
                    if p.name == name {
                        *v = Some(d.param_value);
                    }
                }
            }
            // An accepted request holds until the next heartbeat says otherwise.
            MavMessage::COMMAND_ACK(d) if d.result == MavResult::MAV_RESULT_ACCEPTED => match d
                .command
            {
                MavCmd::MAV_CMD_DO_SET_MODE => {
                    self.reported_mode = self.requested.or(self.reported_mode)
                }
                MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => self.reported_armed = self.arm_requested,
                _ => {}
            },
            _ => {}
        }
    }

    fn send(&mut self, out: &mut Vec<(MavHeader, MavMessage)>, msg: MavMessage) {
        self.outbox.push(out, msg);
    }
}

/// The operator's abort addressed to the companion (module docs).
fn is_abort_for_us(msg: &MavMessage) -> bool {
    let MavMessage::COMMAND_LONG(d) = msg else {
        return false;
    };
    let to_us = d.target_system == COMPANION_IDS.0
        && (d.target_component == COMPANION_IDS.1 || d.target_component == 0);
    let abort = d.command == MavCmd::MAV_CMD_DO_GO_AROUND
        || (d.command == MavCmd::MAV_CMD_DO_PAUSE_CONTINUE && d.param1 == 0.0);
    to_us && abort
}

fn command_long(command: MavCmd, p: [f32; 3]) -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: p[0],
        param2: p[1],
        param3: p[2],
        param4: 0.0,
        param5: 0.0,
        param6: 0.0,
        param7: 0.0,
        command,
        target_system: VEHICLE_IDS.0,
        target_component: VEHICLE_IDS.1,
        confirmation: 0,
    })
}
