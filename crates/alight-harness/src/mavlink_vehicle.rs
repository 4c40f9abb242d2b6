//! The simulated vehicle behind MAVLink: the world (airframe, car, sensors) with the flight
//! controller's rules of PX4 or ArduPilot (`alight_mavlink::vehicle`) — what `alight sim
//! --serve-mavlink` serves and the in-process loopback flies against. Pure: each period takes
//! the frames that arrived and returns the frames to send; time is the world's.
//!
//! It speaks as system 1, component 1, its clock the world's plus a boot offset: ODOMETRY from
//! the simulated flight controller (at its rate), GPS_RAW_INT from the RTK receiver, a
//! DISTANCE_SENSOR every period, a HEARTBEAT every second; it answers TIMESYNC,
//! PARAM_REQUEST_READ and commands (COMMAND_ACK). The stand-in camera's detections come out on
//! their own channel at their arrival times (pixels and ring size, exposure on the vehicle's
//! clock). After a landing contact the magnets hold it on the roof; the flight ends when it is
//! disarmed there (or 3 s later), or at a crash or a fall.

use crate::report::Outcome;
use crate::scenario::Scenario;
use crate::trial::{setup, Setup, TrialError};
use alight_mavlink::mavlink::dialects::common::{
    MavAutopilot, MavCmd, MavMessage, MavModeFlag, MavParamType, MavResult, MavState, MavType,
    COMMAND_ACK_DATA, HEARTBEAT_DATA, PARAM_VALUE_DATA, TIMESYNC_DATA,
};
use alight_mavlink::mavlink::MavHeader;
use alight_mavlink::profile::FORCE_DISARM_MAGIC;
use alight_mavlink::telemetry::{fix_to_mavlink, odometry_to_mavlink, range_to_mavlink, GeoOrigin};
use alight_mavlink::vehicle::{EmulatedAutopilot, VehicleRules};
use alight_mavlink::wire::Outbox;
use alight_mavlink::{AttitudeTarget, AutopilotKind, ClockSync, ThrustModel, ThrustModelConfig};
use alight_mission::companion::{PixelDetection, VEHICLE_IDS};
use alight_msgs::{AttitudeCommand, Time, Vec3};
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
        })
    }

    /// Where the UAV starts (world ENU).
    pub fn start(&self) -> Vec3 {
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
            MavMessage::TIMESYNC(d) if d.tc1 == 0 => {
                let (tc1, ts1) = ClockSync::answer(d.ts1, vehicle_ns);
                self.send(
                    out,
                    MavMessage::TIMESYNC(TIMESYNC_DATA {
                        tc1,
                        ts1,
                        ..Default::default()
                    }),
                );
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
                    // Its streams run at the simulated sensors' rates: accepted as they are.
                    MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL => true,
                    _ => false,
                };
                let ack = MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
                    command: d.command,
                    result: if accepted {
                        MavResult::MAV_RESULT_ACCEPTED
                    } else {
                        MavResult::MAV_RESULT_DENIED
                    },
                    ..Default::default()
                });
                self.send(out, ack);
            }
            _ => {}
        }
    }

    /// One control period: take `frames`, fly, append what the vehicle says to `out` and the
    /// camera's detections to `camera` (with their arrival times on the world's clock).
    pub fn step(
        &mut self,
        frames: &[(MavHeader, MavMessage)],
        out: &mut Vec<(MavHeader, MavMessage)>,
        camera: &mut Vec<(Time, PixelDetection)>,
    ) {
        if self.ending.is_some() {
            return;
        }
        let t = self.world.time();
        let now_s = t.as_secs_f64();
        let vehicle_ns = t.as_nanos() + BOOT_OFFSET_NS;
        for (_, msg) in frames {
            self.handle(now_s, vehicle_ns, msg, out);
        }
        let truth = *self.world.uav_state();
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
        if let WorldCamera::StandIn(c) = self.world.camera_mut() {
            while let Some(a) = self.faults.poll(c.as_mut(), t) {
                let d = a.detection;
                camera.push((
                    a.available_at,
                    PixelDetection {
                        t_capture_vehicle_ns: d.t_capture.as_nanos() + BOOT_OFFSET_NS,
                        pixel: d.pixel,
                        ring_diameter_px: d.ring_diameter_px,
                        sigma_m: d.sigma_m,
                    },
                ));
            }
        }
        let usec = |ns: i64| (ns.max(0) / 1000) as u64;
        while let Some(m) = self.world.poll_odometry() {
            let d = odometry_to_mavlink(&m, usec(m.t.as_nanos() + BOOT_OFFSET_NS));
            self.send(out, MavMessage::ODOMETRY(d));
        }
        while let Some(f) = self.world.poll_rtk() {
            let d = fix_to_mavlink(&f, &self.origin, usec(f.t.as_nanos() + BOOT_OFFSET_NS));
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
