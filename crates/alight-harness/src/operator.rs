//! The operator of a stock precision landing, scripted: what a pilot at a ground station does
//! when alight only supplies the target (`alight fly --output landing-target`). Pure: it reads
//! the vehicle's mode, arming and the car as the pilot sees it, and returns MAVLink commands
//! from the ground station (system 255, component 190).
//!
//! Order: arm; take off to `height_m`; fly ahead of the car by sight (a reposition every 0.5 s to
//! where the car will be 1.5 s later); once the vehicle has taken `LANDING_TARGET`s for a second
//! and is within 3 m of the car, switch to the precision landing; then leave it alone.

use crate::mavlink_vehicle::SimVehicle;
use alight_mavlink::mavlink::dialects::common::{
    MavCmd, MavFrame, MavMessage, COMMAND_INT_DATA, COMMAND_LONG_DATA,
};
use alight_mavlink::mavlink::MavHeader;
use alight_mavlink::wire::Outbox;
use alight_mavlink::FlightMode;
use alight_mission::companion::VEHICLE_IDS;
use alight_msgs::Vec3;

/// The ground station's ids.
pub const GCS_IDS: (u8, u8) = (255, 190);

/// Where the operator is in the script.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OperatorStage {
    /// Arming and taking off.
    TakingOff,
    /// Flying ahead of the car by sight.
    Following,
    /// The precision landing was asked for.
    Landing,
}

/// The scripted operator (module docs).
#[derive(Debug, Clone)]
pub struct PrecisionLandingOperator {
    height_m: f64,
    stage: OperatorStage,
    last_command_s: f64,
    targets_since: Option<(f64, u64)>,
    switched_at_s: Option<f64>,
    outbox: Outbox,
}

impl PrecisionLandingOperator {
    /// Flying at `height_m` above the ground until the switch.
    pub fn new(height_m: f64) -> Self {
        PrecisionLandingOperator {
            height_m,
            stage: OperatorStage::TakingOff,
            last_command_s: f64::NEG_INFINITY,
            targets_since: None,
            switched_at_s: None,
            outbox: Outbox::new(GCS_IDS),
        }
    }

    /// The stage.
    pub fn stage(&self) -> OperatorStage {
        self.stage
    }

    /// When the precision landing was asked for (the world's clock), s.
    pub fn switched_at_s(&self) -> Option<f64> {
        self.switched_at_s
    }

    /// One period: the commands for `vehicle` are appended to `out`.
    pub fn step(&mut self, vehicle: &SimVehicle, out: &mut Vec<(MavHeader, MavMessage)>) {
        let now_s = vehicle.time().as_secs_f64();
        if now_s - self.last_command_s < 0.5 {
            return;
        }
        let ap = vehicle.autopilot();
        let uav = vehicle.uav_position();
        let (car, car_v) = vehicle.car_seen();
        match self.stage {
            OperatorStage::TakingOff => {
                self.last_command_s = now_s;
                if !ap.armed() {
                    self.command(out, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 1.0, 0.0);
                } else if ap.mode() != FlightMode::Hold {
                    self.command(out, MavCmd::MAV_CMD_NAV_TAKEOFF, 0.0, self.height_m as f32);
                } else if uav.z > self.height_m - 0.5 {
                    self.stage = OperatorStage::Following;
                }
            }
            OperatorStage::Following => {
                self.last_command_s = now_s;
                let taken = ap.precision_landing().targets();
                let fresh = ap
                    .precision_landing()
                    .last_target_s()
                    .is_some_and(|t| now_s - t < 0.2);
                let since = match (fresh, self.targets_since) {
                    (true, Some(s)) => Some(s),
                    (true, None) => Some((now_s, taken)),
                    (false, _) => None,
                };
                self.targets_since = since;
                let near = Vec3::new(car.x - uav.x, car.y - uav.y, 0.0).norm() < 3.0;
                if since.is_some_and(|(t, _)| now_s - t >= 1.0) && near {
                    self.stage = OperatorStage::Landing;
                    self.switched_at_s = Some(now_s);
                    let p = vehicle.kind().set_mode_params(FlightMode::PrecisionLand);
                    self.command3(out, MavCmd::MAV_CMD_DO_SET_MODE, p);
                    return;
                }
                let ahead = car + car_v * 1.5;
                let (lat, lon, _) = vehicle.origin().to_geodetic(&ahead);
                let msg = MavMessage::COMMAND_INT(COMMAND_INT_DATA {
                    command: MavCmd::MAV_CMD_DO_REPOSITION,
                    frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
                    param1: -1.0,
                    param4: f32::NAN,
                    x: (lat * 1e7).round() as i32,
                    y: (lon * 1e7).round() as i32,
                    z: self.height_m as f32,
                    target_system: VEHICLE_IDS.0,
                    target_component: VEHICLE_IDS.1,
                    ..Default::default()
                });
                self.outbox.push(out, msg);
            }
            OperatorStage::Landing => {
                // A mode request that did not take is repeated.
                let want = match vehicle.kind() {
                    alight_mavlink::AutopilotKind::Px4 => FlightMode::PrecisionLand,
                    alight_mavlink::AutopilotKind::Ardupilot => FlightMode::Land,
                };
                if ap.mode() != want {
                    self.last_command_s = now_s;
                    let p = vehicle.kind().set_mode_params(FlightMode::PrecisionLand);
                    self.command3(out, MavCmd::MAV_CMD_DO_SET_MODE, p);
                }
            }
        }
    }

    fn command(&mut self, out: &mut Vec<(MavHeader, MavMessage)>, c: MavCmd, p1: f32, p7: f32) {
        let msg = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: c,
            param1: p1,
            param7: p7,
            target_system: VEHICLE_IDS.0,
            target_component: VEHICLE_IDS.1,
            ..Default::default()
        });
        self.outbox.push(out, msg);
    }

    fn command3(&mut self, out: &mut Vec<(MavHeader, MavMessage)>, c: MavCmd, p: [f32; 3]) {
        let msg = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: c,
            param1: p[0],
            param2: p[1],
            param3: p[2],
            target_system: VEHICLE_IDS.0,
            target_component: VEHICLE_IDS.1,
            ..Default::default()
        });
        self.outbox.push(out, msg);
    }
}
