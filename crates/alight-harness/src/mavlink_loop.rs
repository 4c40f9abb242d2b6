//! A mission flown through MAVLink in one process on simulated time: the world behind an
//! emulated PX4 or ArduPilot on one side, the stack behind the companion's edge on the other,
//! every message through the MAVLink 2 codec and a link with a delay (and, for the failure
//! tests, an outage, garbage bytes or a foreign system). Deterministic: a function of scenario,
//! seed and options, so the rules of both autopilots are exercised in CI without sockets or a
//! clock.
//!
//! - **Vehicle** (system 1, component 1; its clock the world's plus a boot offset): obeys
//!   `alight_mavlink::vehicle` (modes, arming, offboard entry and loss, thrust semantics),
//!   streams ODOMETRY from the simulated flight controller, GPS_RAW_INT from the RTK receiver,
//!   DISTANCE_SENSOR every period, HEARTBEAT at 1 Hz, answers TIMESYNC, PARAM_REQUEST_READ and
//!   commands (COMMAND_ACK). The magnets hold it on the roof after a landing.
//! - **Camera**: the stand-in's detections reach the companion over their own channel at their
//!   arrival times (as `--serve-camera` will), and the companion's perception localises their
//!   pixels with the state it believed at the exposure.
//! - **Companion** (system 1, component 191): its clock is the world's; it maps the vehicle's
//!   with TIMESYNC, ignores what other systems send (counted), runs the stack's state source on
//!   the telemetry, the `Supervisor`'s order (stream, arm, request the mode, command), the
//!   autopilot only once commanding, and ends with a forced disarm on touchdown.
//! - **Stock precision landing** (`LoopOptions::landing_target`): the companion only sends
//!   `LANDING_TARGET`; a scripted operator at the ground station (`crate::operator`) takes off,
//!   flies ahead of the car by sight and switches to the autopilot's precision landing; the
//!   flight is given up 60 s after the switch.

use crate::mavlink_vehicle::CameraOutput;
use crate::mavlink_vehicle::{SimVehicle, ARENA_ORIGIN};
use crate::operator::PrecisionLandingOperator;
use crate::report::Outcome;
use crate::scenario::Scenario;
use crate::trial::{TrialError, CONTROL_PERIOD};
use alight_mavlink::mavlink::dialects::common::{
    MavAutopilot, MavCmd, MavMessage, MavModeFlag, MavState, MavType, COMMAND_LONG_DATA,
    HEARTBEAT_DATA,
};
use alight_mavlink::mavlink::MavHeader;
use alight_mavlink::vehicle::VehicleRules;
use alight_mavlink::wire::{decode, encode, Frame};
use alight_mavlink::{AutopilotKind, Stage};
use alight_mission::companion::{
    Companion, CompanionError, CompanionOutput, Exposure, PixelDetection, PixelDetector,
};
use alight_msgs::Time;
use serde::Serialize;
use std::collections::VecDeque;

const FOREIGN: (u8, u8) = (42, 1);

/// The link and its faults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopOptions {
    /// The autopilot emulated.
    pub autopilot: AutopilotKind,
    /// One-way delay of the vehicle's messages (telemetry).
    pub link_delay: Time,
    /// One-way delay of the companion's messages (commands).
    pub command_delay: Time,
    /// Everything sent in `[start_s, end_s)` is lost, both directions.
    pub link_down_s: Option<(f64, f64)>,
    /// Garbage bytes on the link every period, both directions.
    pub garbage: bool,
    /// Another system (42) sends heartbeats in a pilot's mode every period.
    pub foreign_system: bool,
    /// The operator aborts at this time, s.
    pub abort_at_s: Option<f64>,
    /// The vehicle is set up against the field guide (PX4 `COM_OF_LOSS_T` 5 s; ArduPilot
    /// `GUID_OPTIONS` without bit 3, and `GUID_TIMEOUT` 10 s, a warning).
    pub misconfigured: bool,
    /// The ground station (system 255) sends the companion an abort (`MAV_CMD_DO_GO_AROUND`)
    /// at this time, s.
    pub abort_command_at_s: Option<f64>,
    /// The vehicle's clock restarts (a reboot) at this time, s.
    pub reboot_at_s: Option<f64>,
    /// alight only sends `LANDING_TARGET`; the operator and the autopilot's precision landing do
    /// the rest (module docs).
    pub landing_target: bool,
}

impl LoopOptions {
    /// A clean link with a 5 ms delay each way.
    pub fn clean(autopilot: AutopilotKind) -> Self {
        LoopOptions {
            autopilot,
            link_delay: Time::from_millis(5),
            command_delay: Time::from_millis(5),
            link_down_s: None,
            garbage: false,
            foreign_system: false,
            misconfigured: false,
            abort_at_s: None,
            landing_target: false,
            abort_command_at_s: None,
            reboot_at_s: None,
        }
    }
}

/// How a loopback flight ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoopReport {
    /// `px4` or `ardupilot`.
    pub autopilot: String,
    /// The world's outcome.
    pub outcome: Outcome,
    /// Time of the touchdown, s.
    pub landing_time_s: Option<f64>,
    /// Distance from the pad's centre at touchdown, m.
    pub touchdown_error_m: Option<f64>,
    /// The vehicle's mode at the end (`companion`, `hold`, `land`, `other`).
    pub final_mode: String,
    /// The vehicle still armed at the end.
    pub armed: bool,
    /// The vehicle's failsafe that fired, if any.
    pub failsafe: Option<String>,
    /// How the companion's supervision ended (`null`: still commanding at the end).
    pub companion_ending: Option<String>,
    /// Simulated time at the end, s.
    pub sim_time_s: f64,
    /// Frames the companion decoded.
    pub frames_to_companion: u64,
    /// Frames the vehicle decoded.
    pub frames_to_vehicle: u64,
    /// Frames or garbage the decoders refused.
    pub rejected: u64,
    /// Frames from other systems the companion ignored.
    pub foreign_ignored: u64,
    /// Why the companion refused to fly (empty: it did not).
    pub refusal: Vec<String>,
    /// `LANDING_TARGET`s the companion sent.
    pub landing_targets_sent: u64,
    /// … and the vehicle's precision landing took.
    pub landing_targets_taken: u64,
    /// When the operator switched to the precision landing, s.
    pub precision_landing_from_s: Option<f64>,
    /// Reboots the companion saw.
    pub reboots_seen: u64,
    /// The recommended parameters that were not as recommended.
    pub parameter_warnings: Vec<String>,
    /// The vehicle's own TIMESYNC requests the companion answered.
    pub timesync_answers: u64,
    /// `MAV_CMD_SET_MESSAGE_INTERVAL` requests the vehicle got.
    pub interval_requests: u64,
}

/// One direction of the link: bytes waiting for their delivery time.
struct Pipe {
    queue: VecDeque<(Time, Vec<u8>)>,
    delay: Time,
    down: Option<(f64, f64)>,
    frames: u64,
    rejected: u64,
}

impl Pipe {
    fn new(o: &LoopOptions, delay: Time) -> Self {
        Pipe {
            queue: VecDeque::new(),
            delay,
            down: o.link_down_s,
            frames: 0,
            rejected: 0,
        }
    }

    fn send(&mut self, t: Time, frames: &mut Vec<Frame>) {
        let s = t.as_secs_f64();
        let lost = self.down.is_some_and(|(a, b)| (a..b).contains(&s));
        for (header, msg) in frames.drain(..) {
            if !lost {
                let mut bytes = Vec::with_capacity(64);
                encode(header, &msg, &mut bytes);
                self.queue.push_back((t + self.delay, bytes));
            }
        }
    }

    fn send_raw(&mut self, t: Time, bytes: &[u8]) {
        self.queue.push_back((t + self.delay, bytes.to_vec()));
    }

    fn receive(&mut self, now: Time, out: &mut Vec<Frame>) {
        out.clear();
        while self.queue.front().is_some_and(|(at, _)| *at <= now) {
            if let Some((_, bytes)) = self.queue.pop_front() {
                let s = decode(&bytes, out);
                self.frames += s.frames;
                self.rejected += s.rejected;
            }
        }
    }
}

fn foreign_heartbeat(seq: u8) -> Frame {
    (
        MavHeader {
            system_id: FOREIGN.0,
            component_id: FOREIGN.1,
            sequence: seq,
        },
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 3 << 16,
            mavtype: MavType::MAV_TYPE_QUADROTOR,
            autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
            base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
            system_status: MavState::MAV_STATE_ACTIVE,
            mavlink_version: 3,
        }),
    )
}

fn companion_error(e: CompanionError) -> TrialError {
    match e {
        CompanionError::Autopilot(e) => TrialError::Pilot(e),
        CompanionError::Perception(e) => TrialError::Perception(e),
        CompanionError::Camera(e) => TrialError::Camera(e),
    }
}

/// The ground station's abort to the companion.
fn operator_abort() -> Frame {
    (
        MavHeader {
            system_id: crate::operator::GCS_IDS.0,
            component_id: crate::operator::GCS_IDS.1,
            sequence: 0,
        },
        MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_DO_GO_AROUND,
            target_system: alight_mission::companion::COMPANION_IDS.0,
            target_component: alight_mission::companion::COMPANION_IDS.1,
            ..Default::default()
        }),
    )
}

/// Fly `scenario`'s mission for `seed` through the loopback (module docs).
pub fn fly(
    scenario: &Scenario,
    seed: u64,
    options: &LoopOptions,
) -> Result<LoopReport, TrialError> {
    let kind = options.autopilot;
    let mut rules = VehicleRules::recommended(kind, scenario.world().vehicle.mass_kg);
    if options.misconfigured {
        rules.offboard_loss_timeout_s = 5.0;
        rules.thrust_is_thrust = false;
        rules.guided_timeout_s = 10.0;
    }
    let mut vehicle = SimVehicle::with_rules(scenario, seed, rules)?;
    let stack = scenario.stack();
    let mut companion = Companion::new(&stack, kind, vehicle.start(), ARENA_ORIGIN, CONTROL_PERIOD)
        .map_err(companion_error)?;
    let mut operator = options
        .landing_target
        .then(|| PrecisionLandingOperator::new(4.0));
    if options.landing_target {
        companion = companion.with_output(CompanionOutput::LandingTarget);
    }
    let (mut up, mut down) = (
        Pipe::new(options, options.command_delay),
        Pipe::new(options, options.link_delay),
    );
    // Garbage: stray bytes, then a whole frame with its CRC broken.
    let mut garbage = vec![0x13, 0x37, 0xfd, 0x00, 0xde, 0xad];
    let mut broken = Vec::new();
    encode(
        MavHeader::default(),
        &MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()),
        &mut broken,
    );
    if let Some(last) = broken.last_mut() {
        *last ^= 0xff;
    }
    garbage.extend_from_slice(&broken);
    let (mut inbound, mut outbound): (Vec<Frame>, Vec<Frame>) = (Vec::new(), Vec::new());
    let mut camera_wire: VecDeque<(Time, CameraOutput)> = VecDeque::new();
    let (mut camera_new, mut camera_now): (Vec<(Time, CameraOutput)>, Vec<PixelDetection>) =
        (Vec::new(), Vec::new());
    // The rendered camera's frames are detected on the companion's side, as `fly` does.
    let mut detector = match scenario.world().camera_source {
        alight_sim::sensors::CameraSource::Rendered => {
            Some(PixelDetector::new(&stack).map_err(companion_error)?)
        }
        alight_sim::sensors::CameraSource::StandIn => None,
    };
    let mut seq_foreign = 0u8;
    let mut stop_at: Option<Time> = None;
    let (mut rebooted, mut abort_sent) = (false, false);
    loop {
        let t = vehicle.time();
        if !rebooted && options.reboot_at_s.is_some_and(|r| t.as_secs_f64() >= r) {
            rebooted = true;
            vehicle.reboot_clock();
        }
        up.receive(t, &mut inbound);
        if let Some(op) = &mut operator {
            // The ground station's radio: straight to the vehicle.
            op.step(&vehicle, &mut inbound);
            let given_up = op
                .switched_at_s()
                .is_some_and(|s| t.as_secs_f64() > s + 60.0);
            if given_up {
                break;
            }
        }
        vehicle.step(&inbound, &mut outbound, &mut camera_new);
        if options.foreign_system {
            outbound.push(foreign_heartbeat(seq_foreign));
            seq_foreign = seq_foreign.wrapping_add(1);
        }
        down.send(t, &mut outbound);
        if options.garbage {
            down.send_raw(t, &garbage);
            up.send_raw(t, &garbage);
        }
        camera_wire.extend(camera_new.drain(..));
        if vehicle.ending().is_some() {
            break;
        }
        // The companion's period at the world's new time (its clock is the world's).
        let now = vehicle.time();
        down.receive(now, &mut inbound);
        camera_now.clear();
        while camera_wire.front().is_some_and(|(at, _)| *at <= now) {
            match camera_wire.pop_front() {
                Some((_, CameraOutput::Detection(d))) => camera_now.push(d),
                Some((
                    _,
                    CameraOutput::Frame {
                        exposure_vehicle_ns,
                        image,
                    },
                )) => {
                    if let Some(det) = &mut detector {
                        let exposure = Exposure::VehicleClockNs(exposure_vehicle_ns);
                        let height = companion.height_above_pad_m();
                        camera_now.extend(det.detect(exposure, &image, height));
                    }
                }
                None => {}
            }
        }
        if options.abort_at_s.is_some_and(|a| now.as_secs_f64() >= a) {
            companion.abort();
        }
        if !abort_sent
            && options
                .abort_command_at_s
                .is_some_and(|a| now.as_secs_f64() >= a)
        {
            abort_sent = true;
            inbound.push(operator_abort());
        }
        companion.step(now, &inbound, &camera_now, &mut outbound);
        up.send(now, &mut outbound);
        if let Stage::Ended(_) = companion.stage() {
            // Give the vehicle's own rules a few seconds to show, then stop.
            let at = *stop_at.get_or_insert(now + Time::from_secs_f64(5.0));
            if now >= at {
                break;
            }
        }
    }
    let ending = vehicle.ending();
    let landed = vehicle.landed();
    Ok(LoopReport {
        autopilot: kind.name().to_string(),
        outcome: match (ending, landed) {
            (Some(e), _) => e.outcome,
            (None, Some(_)) => Outcome::Landed,
            (None, None) => Outcome::Timeout,
        },
        landing_time_s: landed.map(|(at, _)| at.as_secs_f64()),
        touchdown_error_m: landed.map(|(_, e)| e),
        final_mode: vehicle.mode_name().to_string(),
        armed: vehicle.autopilot().armed(),
        failsafe: vehicle.autopilot().failsafe().map(|f| format!("{f:?}")),
        companion_ending: match companion.stage() {
            Stage::Ended(e) => Some(format!("{e:?}")),
            _ => None,
        },
        sim_time_s: ending.map_or(vehicle.time(), |e| e.at).as_secs_f64(),
        frames_to_companion: down.frames,
        frames_to_vehicle: up.frames,
        rejected: up.rejected + down.rejected,
        foreign_ignored: companion.stats().foreign_ignored,
        refusal: companion
            .refusal()
            .map(<[String]>::to_vec)
            .unwrap_or_default(),
        landing_targets_sent: companion.stats().landing_targets,
        landing_targets_taken: vehicle.autopilot().precision_landing().targets(),
        precision_landing_from_s: operator.as_ref().and_then(|o| o.switched_at_s()),
        reboots_seen: companion.stats().reboots,
        parameter_warnings: companion.parameter_warnings(),
        timesync_answers: vehicle.timesync_answers(),
        interval_requests: vehicle.interval_requests(),
    })
}
