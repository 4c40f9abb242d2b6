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

use crate::report::Outcome;
use crate::scenario::Scenario;
use crate::trial::{setup, Setup, TrialError, CONTROL_PERIOD};
use alight_mavlink::mavlink::dialects::common::AttitudeTargetTypemask;
use alight_mavlink::mavlink::dialects::common::{
    MavAutopilot, MavCmd, MavMessage, MavModeFlag, MavParamType, MavResult, MavState, MavType,
    COMMAND_ACK_DATA, COMMAND_LONG_DATA, HEARTBEAT_DATA, PARAM_VALUE_DATA,
    SET_ATTITUDE_TARGET_DATA, TIMESYNC_DATA,
};
use alight_mavlink::mavlink::MavHeader;
use alight_mavlink::telemetry::{
    fix_from_mavlink, fix_to_mavlink, odometry_from_mavlink, odometry_to_mavlink,
    range_from_mavlink, range_to_mavlink, GeoOrigin,
};
use alight_mavlink::vehicle::{EmulatedAutopilot, VehicleRules};
use alight_mavlink::wire::{decode, encode, Frame};
use alight_mavlink::{
    AttitudeTarget, AutopilotKind, ClockSync, CommandEncoder, Ending, FlightMode, Stage,
    Supervisor, SupervisorConfig, ThrustModel, ThrustModelConfig,
};
use alight_mission::{Phase, PilotInputs, StateSource, UavSensors};
use alight_msgs::{AttitudeCommand, FcOdometry, GnssFix, PadDetection, Time, UavState, Vec3};
use alight_sim::contact::Contact;
use alight_sim::sensors::DetectionFaults;
use alight_sim::WorldCamera;
use alight_vision::Perception;
use serde::Serialize;
use std::collections::VecDeque;

const VEHICLE: (u8, u8) = (1, 1);
const COMPANION: (u8, u8) = (1, 191);
const FOREIGN: (u8, u8) = (42, 1);
/// The vehicle's clock runs this far ahead of the world's (its boot was earlier), ns.
const BOOT_OFFSET_NS: i64 = 7_500_000_000;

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
}

impl LoopOptions {
    /// A clean link with a 5 ms delay.
    pub fn clean(autopilot: AutopilotKind) -> Self {
        LoopOptions {
            autopilot,
            link_delay: Time::from_millis(5),
            command_delay: Time::from_millis(5),
            link_down_s: None,
            garbage: false,
            foreign_system: false,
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

    fn send(&mut self, t: Time, from: (u8, u8), seq: &mut u8, msg: &MavMessage) {
        let s = t.as_secs_f64();
        if self.down.is_some_and(|(a, b)| (a..b).contains(&s)) {
            return;
        }
        let mut bytes = Vec::with_capacity(64);
        let header = MavHeader {
            system_id: from.0,
            component_id: from.1,
            sequence: *seq,
        };
        *seq = seq.wrapping_add(1);
        encode(header, msg, &mut bytes);
        self.queue.push_back((t + self.delay, bytes));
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

fn mode_name(m: FlightMode) -> &'static str {
    match m {
        FlightMode::Companion => "companion",
        FlightMode::Hold => "hold",
        FlightMode::Land => "land",
        FlightMode::Other(_) => "other",
    }
}

fn command(cmd: MavCmd, params: [f32; 7]) -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: params[0],
        param2: params[1],
        param3: params[2],
        param4: params[3],
        param5: params[4],
        param6: params[5],
        param7: params[6],
        command: cmd,
        target_system: VEHICLE.0,
        target_component: VEHICLE.1,
        confirmation: 0,
    })
}

fn param_name<const N: usize>(id: &alight_mavlink::mavlink::types::CharArray<N>) -> String {
    id.to_str()
        .unwrap_or_default()
        .trim_end_matches('\0')
        .to_string()
}

/// Fly `scenario`'s mission for `seed` through the loopback (module docs).
pub fn fly(
    scenario: &Scenario,
    seed: u64,
    options: &LoopOptions,
) -> Result<LoopReport, TrialError> {
    let problems = scenario.problems();
    if !problems.is_empty() {
        return Err(TrialError::Invalid { problems });
    }
    let stack = scenario.stack();
    let world_config = scenario.world();
    let Setup {
        mut world,
        mut pilot,
        end,
        ..
    } = setup(scenario, &stack, stack.pad.height_m, seed)?;
    let kind = options.autopilot;
    let thrust_config = ThrustModelConfig {
        max_thrust_n: world_config.vehicle.max_thrust_n(),
        battery_compensation: false,
        ..ThrustModelConfig::default()
    };
    let mut vehicle = EmulatedAutopilot::new(
        VehicleRules::recommended(kind, world_config.vehicle.mass_kg),
        ThrustModel::new(&thrust_config),
    );
    let encoder = CommandEncoder {
        kind,
        autopilot_boosts: false,
        thrust: ThrustModel::new(&ThrustModelConfig {
            max_thrust_n: stack.airframe.max_thrust_n,
            battery_compensation: false,
            ..ThrustModelConfig::default()
        }),
    };
    let camera = stack
        .camera
        .intrinsics
        .to_camera()
        .map_err(|e| TrialError::Camera(e.to_string()))?;
    let mut perception = Perception::localizer_only(
        &stack.vision,
        &camera,
        &stack.camera.mount,
        &stack.pad.pattern(),
        stack.pad.height_m,
        CONTROL_PERIOD,
    )?;
    let mut faults = DetectionFaults::new(&world_config.camera.faults(), seed);
    let start = world.uav_state().p_w;
    let mut source = StateSource::new(&stack.estimator.uav, start, stack.pad.height_m);
    let origin = GeoOrigin {
        lat_deg: 24.4539,
        lon_deg: 54.3773,
        alt_m: 5.0,
    };
    let rf = &world_config.rangefinder;
    let (mut up, mut down) = (
        Pipe::new(options, options.command_delay),
        Pipe::new(options, options.link_delay),
    );
    let (mut seq_v, mut seq_c, mut seq_f) = (0u8, 0u8, 0u8);
    let mut supervisor = Supervisor::new(SupervisorConfig {
        // Only PX4 needs a second of setpoints before its offboard mode.
        offboard_warmup_s: match kind {
            AutopilotKind::Px4 => 1.2,
            AutopilotKind::Ardupilot => 0.1,
        },
        ..SupervisorConfig::default()
    });
    let mut requested: Option<FlightMode> = None;
    let mut arm_requested = false;
    let mut clock = ClockSync::new();
    let mut frames: Vec<Frame> = Vec::with_capacity(64);
    let mut odometry: Vec<FcOdometry> = Vec::with_capacity(8);
    let mut fixes: Vec<GnssFix> = Vec::with_capacity(8);
    let mut camera_queue: VecDeque<(Time, PadDetection)> = VecDeque::new();
    let mut detections: Vec<PadDetection> = Vec::with_capacity(8);
    let mut previous_detections: Vec<PadDetection> = Vec::with_capacity(8);
    let (mut range, mut last_telemetry, mut reported_mode, mut reported_armed) =
        (None, None::<Time>, None::<FlightMode>, false);
    let mut last_out: Option<alight_mission::PilotOutput> = None;
    let (mut foreign_ignored, mut last_sync, mut last_arm) =
        (0u64, f64::NEG_INFINITY, f64::NEG_INFINITY);
    let mut landed: Option<(Time, f64)> = None;
    let mut outcome = Outcome::Timeout;
    let mut ended_at: Option<Time> = None;
    // Garbage: stray bytes, then a whole frame with its CRC broken.
    let mut garbage = vec![0x13, 0x37, 0xfd, 0x00, 0xde, 0xad];
    let mut broken = Vec::new();
    let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA::default());
    encode(MavHeader::default(), &hb, &mut broken);
    if let Some(last) = broken.last_mut() {
        *last ^= 0xff;
    }
    garbage.extend_from_slice(&broken);
    let mut t = Time::ZERO;
    while t < end {
        let now_s = t.as_secs_f64();
        let vehicle_ns = t.as_nanos() + BOOT_OFFSET_NS;
        // ---- the vehicle takes what arrived ----
        up.receive(t, &mut frames);
        for (header, msg) in frames.drain(..) {
            let reply_to = (header.system_id, header.component_id);
            match msg {
                MavMessage::SET_ATTITUDE_TARGET(d) => vehicle.on_attitude_target(
                    now_s,
                    AttitudeTarget {
                        q: d.q,
                        body_rates: [d.body_roll_rate, d.body_pitch_rate, d.body_yaw_rate],
                        thrust: d.thrust,
                        type_mask: d.type_mask.bits(),
                    },
                ),
                MavMessage::TIMESYNC(d) if d.tc1 == 0 => {
                    let (tc1, ts1) = ClockSync::answer(d.ts1, vehicle_ns);
                    let reply = MavMessage::TIMESYNC(TIMESYNC_DATA {
                        tc1,
                        ts1,
                        ..Default::default()
                    });
                    down.send(t, VEHICLE, &mut seq_v, &reply);
                }
                MavMessage::PARAM_REQUEST_READ(d) => {
                    let name = param_name(&d.param_id);
                    if let Some(v) = vehicle.rules().parameter(&name) {
                        let reply = MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
                            param_value: v,
                            param_count: 1,
                            param_index: 0,
                            param_id: d.param_id,
                            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
                        });
                        down.send(t, VEHICLE, &mut seq_v, &reply);
                    }
                }
                MavMessage::COMMAND_LONG(d) if reply_to != FOREIGN => {
                    let result = match d.command {
                        MavCmd::MAV_CMD_DO_SET_MODE => {
                            let custom = match kind {
                                AutopilotKind::Px4 => {
                                    ((d.param2 as u32) << 16) | ((d.param3 as u32) << 24)
                                }
                                AutopilotKind::Ardupilot => d.param2 as u32,
                            };
                            vehicle
                                .on_set_mode(now_s, kind.decode(custom), &world.uav_state().p_w)
                                .is_ok()
                        }
                        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => {
                            let forced = d.param2 == alight_mavlink::profile::FORCE_DISARM_MAGIC;
                            let moving = world.uav_state().v_w.norm() > 0.3;
                            vehicle.on_arm(d.param1 > 0.5, forced, moving).is_ok()
                        }
                        _ => false,
                    };
                    let ack = MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
                        command: d.command,
                        result: if result {
                            MavResult::MAV_RESULT_ACCEPTED
                        } else {
                            MavResult::MAV_RESULT_DENIED
                        },
                        ..Default::default()
                    });
                    down.send(t, VEHICLE, &mut seq_v, &ack);
                }
                _ => {}
            }
        }
        // ---- the vehicle flies ----
        let truth = *world.uav_state();
        let cmd = vehicle.step(now_s, &truth, world.fc_yaw_offset_rad());
        world.set_command(cmd.unwrap_or(AttitudeCommand::level(0.0)));
        if landed.is_none() {
            if let Some(event) = world.advance() {
                match event.contact {
                    Contact::Landed { error_m, .. } => {
                        landed = Some((event.at, error_m));
                        outcome = Outcome::Landed;
                        world.hold_on_roof();
                    }
                    Contact::FellOff(_) => {
                        outcome = Outcome::FellOff;
                        ended_at = Some(event.at);
                        break;
                    }
                    Contact::Crashed => {
                        outcome = Outcome::Crashed;
                        ended_at = Some(event.at);
                        break;
                    }
                }
            }
        } else {
            world.advance();
        }
        if let WorldCamera::StandIn(c) = world.camera_mut() {
            while let Some(a) = faults.poll(c.as_mut(), t) {
                camera_queue.push_back((a.available_at, a.detection));
            }
        }
        // ---- the vehicle speaks ----
        let usec = |ns: i64| (ns.max(0) / 1000) as u64;
        while let Some(m) = world.poll_odometry() {
            let d = odometry_to_mavlink(&m, usec(m.t.as_nanos() + BOOT_OFFSET_NS));
            down.send(t, VEHICLE, &mut seq_v, &MavMessage::ODOMETRY(d));
        }
        while let Some(f) = world.poll_rtk() {
            let d = fix_to_mavlink(&f, &origin, usec(f.t.as_nanos() + BOOT_OFFSET_NS));
            down.send(t, VEHICLE, &mut seq_v, &MavMessage::GPS_RAW_INT(d));
        }
        let ms = (vehicle_ns / 1_000_000) as u32;
        let r = range_to_mavlink(world.rangefinder(), rf.min_range_m, rf.max_range_m, ms);
        down.send(t, VEHICLE, &mut seq_v, &MavMessage::DISTANCE_SENSOR(r));
        if t.as_nanos() % 1_000_000_000 == 0 {
            let mut base = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
            if vehicle.armed() {
                base |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
            }
            let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                custom_mode: kind.custom_mode(vehicle.mode()),
                mavtype: MavType::MAV_TYPE_HEXAROTOR,
                autopilot: match kind {
                    AutopilotKind::Px4 => MavAutopilot::MAV_AUTOPILOT_PX4,
                    AutopilotKind::Ardupilot => MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
                },
                base_mode: base,
                system_status: MavState::MAV_STATE_ACTIVE,
                mavlink_version: 3,
            });
            down.send(t, VEHICLE, &mut seq_v, &hb);
        }
        if options.foreign_system {
            let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                custom_mode: 3 << 16,
                mavtype: MavType::MAV_TYPE_QUADROTOR,
                autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
                base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                system_status: MavState::MAV_STATE_ACTIVE,
                mavlink_version: 3,
            });
            down.send(t, FOREIGN, &mut seq_f, &hb);
        }
        if options.garbage {
            down.send_raw(t, &garbage);
            up.send_raw(t, &garbage);
        }
        // ---- the companion takes what arrived (its clock is the world's) ----
        t = t + CONTROL_PERIOD;
        let now = t;
        down.receive(now, &mut frames);
        odometry.clear();
        fixes.clear();
        for (header, msg) in frames.drain(..) {
            if (header.system_id, header.component_id) != VEHICLE {
                foreign_ignored += 1;
                continue;
            }
            match msg {
                MavMessage::TIMESYNC(d) => {
                    clock.observe(d.tc1, d.ts1, now.as_nanos());
                }
                MavMessage::HEARTBEAT(d) => {
                    reported_mode = Some(kind.decode(d.custom_mode));
                    reported_armed = d
                        .base_mode
                        .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
                }
                MavMessage::ODOMETRY(d) => {
                    let Some(local) = clock.to_local(d.time_usec as i64 * 1000) else {
                        continue;
                    };
                    if let Some(m) = odometry_from_mavlink(&d, Time::from_nanos(local)) {
                        supervisor.note_latency(now.as_secs_f64(), (now - m.t).as_secs_f64());
                        odometry.push(m);
                        last_telemetry = Some(now);
                    }
                }
                MavMessage::GPS_RAW_INT(d) => {
                    if let Some(local) = clock.to_local(d.time_usec as i64 * 1000) {
                        fixes.push(fix_from_mavlink(&d, &origin, Time::from_nanos(local)));
                    }
                }
                MavMessage::DISTANCE_SENSOR(d) => range = range_from_mavlink(&d),
                // An accepted request holds until the next heartbeat says otherwise.
                MavMessage::COMMAND_ACK(d) if d.result == MavResult::MAV_RESULT_ACCEPTED => {
                    match d.command {
                        MavCmd::MAV_CMD_DO_SET_MODE => reported_mode = requested.or(reported_mode),
                        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => reported_armed = arm_requested,
                        _ => {}
                    }
                }
                _ => {}
            }
        }
        if now.as_secs_f64() - last_sync >= 0.5 {
            last_sync = now.as_secs_f64();
            let (tc1, ts1) = ClockSync::request(now.as_nanos());
            let req = MavMessage::TIMESYNC(TIMESYNC_DATA {
                tc1,
                ts1,
                ..Default::default()
            });
            up.send(now, COMPANION, &mut seq_c, &req);
        }
        // ---- the companion's stack ----
        let phase = last_out.and_then(|o| o.phase);
        let car = last_out.and_then(|o| o.car_estimate);
        let sensors = UavSensors {
            odometry: &odometry,
            fixes: &fixes,
            range_m: range,
            detections: &previous_detections,
        };
        let state = source.update(
            now,
            &sensors,
            phase,
            car.as_ref(),
            &UavState::at_rest(start),
        );
        perception.record_state(now, &state);
        detections.clear();
        while camera_queue.front().is_some_and(|(at, _)| *at <= now) {
            if let Some((_, d)) = camera_queue.pop_front() {
                let located = perception.believed_state(d.t_capture).and_then(|pose| {
                    perception.localize_pixel(d.t_capture, &pose, d.pixel, Some(d.ring_diameter_px))
                });
                if let Some(r) = located {
                    detections.push(PadDetection {
                        sigma_m: d.sigma_m.max(r.sigma_m),
                        ..r
                    });
                }
            }
        }
        previous_detections.clone_from(&detections);
        let age = last_telemetry.map(|l| (now - l).as_secs_f64());
        let touchdown = last_out.is_some_and(|o| !o.motors_on);
        let actions = supervisor.step(now.as_secs_f64(), age, reported_mode, touchdown, false);
        let out = if matches!(supervisor.stage(), Stage::Commanding) || actions.command {
            let out = pilot.update(&PilotInputs {
                t: now,
                uav: &state,
                detections: &detections,
                range_m: range,
            });
            last_out = Some(out);
            Some(out)
        } else {
            None
        };
        if actions.stream {
            let yaw_offset = source
                .last_estimate()
                .map_or(0.0, |e| e.health.yaw_offset_rad);
            let target_cmd = match out {
                Some(o) if actions.command => o.command,
                // Before commanding: hold the attitude with idle thrust (on the ground).
                _ => AttitudeCommand {
                    q_wb: state.q_wb,
                    omega_b: Vec3::zeros(),
                    thrust_n: 0.0,
                },
            };
            let tgt = encoder.encode(&target_cmd, yaw_offset, None);
            let msg = MavMessage::SET_ATTITUDE_TARGET(SET_ATTITUDE_TARGET_DATA {
                time_boot_ms: (now.as_nanos() / 1_000_000) as u32,
                q: tgt.q,
                body_roll_rate: tgt.body_rates[0],
                body_pitch_rate: tgt.body_rates[1],
                body_yaw_rate: tgt.body_rates[2],
                thrust: tgt.thrust,
                target_system: VEHICLE.0,
                target_component: VEHICLE.1,
                type_mask: AttitudeTargetTypemask::from_bits_truncate(tgt.type_mask),
                ..Default::default()
            });
            up.send(now, COMPANION, &mut seq_c, &msg);
            if !reported_armed && now.as_secs_f64() - last_arm >= 0.5 {
                last_arm = now.as_secs_f64();
                arm_requested = true;
                let arm = command(
                    MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                    [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                );
                up.send(now, COMPANION, &mut seq_c, &arm);
            }
        }
        if let Some(mode) = actions.request_mode {
            requested = Some(mode);
            let [p1, p2, p3] = kind.set_mode_params(mode);
            let msg = command(
                MavCmd::MAV_CMD_DO_SET_MODE,
                [p1, p2, p3, 0.0, 0.0, 0.0, 0.0],
            );
            up.send(now, COMPANION, &mut seq_c, &msg);
        }
        if actions.force_disarm {
            arm_requested = false;
            let magic = alight_mavlink::profile::FORCE_DISARM_MAGIC;
            let msg = command(
                MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                [0.0, magic, 0.0, 0.0, 0.0, 0.0, 0.0],
            );
            up.send(now, COMPANION, &mut seq_c, &msg);
        }
        // ---- the end ----
        if let Some((at, _)) = landed {
            let held_for = (t - at).as_secs_f64();
            if !vehicle.armed() || held_for > 3.0 {
                ended_at = Some(t);
                break;
            }
        }
        if let Stage::Ended(e) = supervisor.stage() {
            if e != Ending::Landed && ended_at.is_none() {
                // Give the vehicle's failsafe a few seconds to show, then stop.
                ended_at = Some(t + Time::from_secs_f64(5.0));
            }
        }
        if ended_at.is_some_and(|e| t >= e) {
            break;
        }
        let _ = phase == Some(Phase::Landed);
    }
    Ok(LoopReport {
        autopilot: kind.name().to_string(),
        outcome,
        landing_time_s: landed.map(|(at, _)| at.as_secs_f64()),
        touchdown_error_m: landed.map(|(_, e)| e),
        final_mode: mode_name(vehicle.mode()).to_string(),
        armed: vehicle.armed(),
        failsafe: vehicle.failsafe().map(|f| format!("{f:?}")),
        companion_ending: match supervisor.stage() {
            Stage::Ended(e) => Some(format!("{e:?}")),
            _ => None,
        },
        sim_time_s: ended_at.unwrap_or(t).as_secs_f64(),
        frames_to_companion: down.frames,
        frames_to_vehicle: up.frames,
        rejected: up.rejected + down.rejected,
        foreign_ignored,
    })
}
