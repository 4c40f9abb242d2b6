//! alight's own messages (schemas `alight.*`): what the stack was given and what it answered
//! every control period, the car predictor's trajectory, the MPC's planned horizon and the
//! world's truth. Every `f64` is an [`F`] (exact round trip, non-finite values as strings);
//! times are integer nanoseconds of the stack's clock (simulated time in a simulation).

use crate::num::F;
use alight_msgs::{
    AttitudeCommand, CarState, FcOdometry, GnssFix, GpsFixType, PadDetection, Quat, Reference,
    Time, UavState, Vec3,
};
use serde::{Deserialize, Serialize};

/// A 3-vector `[x, y, z]`.
pub type V3 = [F; 3];

/// `v` as a log vector.
pub fn v3(v: &Vec3) -> V3 {
    [F(v.x), F(v.y), F(v.z)]
}

/// A log vector as a `Vec3`.
pub fn vec3(v: &V3) -> Vec3 {
    Vec3::new(v[0].0, v[1].0, v[2].0)
}

/// A unit quaternion, Hamilton convention, body to world.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct QuatMsg {
    /// i component.
    pub x: F,
    /// j component.
    pub y: F,
    /// k component.
    pub z: F,
    /// Real part.
    pub w: F,
}

impl QuatMsg {
    /// From a unit quaternion.
    pub fn of(q: &Quat) -> Self {
        let c = q.as_ref().coords;
        QuatMsg {
            x: F(c.x),
            y: F(c.y),
            z: F(c.z),
            w: F(c.w),
        }
    }

    /// The unit quaternion, exactly as it was logged (not renormalised).
    pub fn quat(&self) -> Quat {
        Quat::new_unchecked(nalgebra::Quaternion::new(
            self.w.0, self.x.0, self.y.0, self.z.0,
        ))
    }
}

/// A UAV state (`alight_msgs::UavState`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UavStateMsg {
    /// Position, world ENU, m.
    pub p_w: V3,
    /// Velocity, world, m/s.
    pub v_w: V3,
    /// Attitude, body to world.
    pub q_wb: QuatMsg,
    /// Angular rate, body frame, rad/s.
    pub omega_b: V3,
}

impl UavStateMsg {
    /// From a state.
    pub fn of(s: &UavState) -> Self {
        UavStateMsg {
            p_w: v3(&s.p_w),
            v_w: v3(&s.v_w),
            q_wb: QuatMsg::of(&s.q_wb),
            omega_b: v3(&s.omega_b),
        }
    }

    /// The state.
    pub fn state(&self) -> UavState {
        UavState {
            p_w: vec3(&self.p_w),
            v_w: vec3(&self.v_w),
            q_wb: self.q_wb.quat(),
            omega_b: vec3(&self.omega_b),
        }
    }
}

/// A pad detection (`alight_msgs::PadDetection`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DetectionMsg {
    /// Exposure time, ns.
    pub t_capture_ns: i64,
    /// Localised pad centre, world, m.
    pub p_w: V3,
    /// Image position of the pattern's centre, px.
    pub pixel: [F; 2],
    /// Apparent ring diameter, px.
    pub ring_diameter_px: F,
    /// Localisation 1-σ, m.
    pub sigma_m: F,
    /// The UAV's height above the pattern from the ring's size, m (absent: none; logs before
    /// format 3 have none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height_above_pad_m: Option<F>,
}

impl DetectionMsg {
    /// From a detection.
    pub fn of(d: &PadDetection) -> Self {
        DetectionMsg {
            t_capture_ns: d.t_capture.as_nanos(),
            p_w: v3(&d.p_w),
            pixel: [F(d.pixel[0]), F(d.pixel[1])],
            ring_diameter_px: F(d.ring_diameter_px),
            sigma_m: F(d.sigma_m),
            height_above_pad_m: d.height_above_pad_m.map(F),
        }
    }

    /// The detection.
    pub fn detection(&self) -> PadDetection {
        PadDetection {
            t_capture: Time::from_nanos(self.t_capture_ns),
            p_w: vec3(&self.p_w),
            pixel: [self.pixel[0].0, self.pixel[1].0],
            ring_diameter_px: self.ring_diameter_px.0,
            sigma_m: self.sigma_m.0,
            height_above_pad_m: self.height_above_pad_m.map(|h| h.0),
        }
    }
}

/// A flight-controller odometry message (`alight_msgs::FcOdometry`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OdometryMsg {
    /// When the estimate is valid, ns.
    pub t_ns: i64,
    /// Position in the flight controller's frame, m.
    pub p_fc: V3,
    /// Velocity in the flight controller's frame, m/s.
    pub v_fc: V3,
    /// Attitude, body to the flight controller's frame.
    pub q_fcb: QuatMsg,
    /// Angular rate, body, rad/s.
    pub omega_b: V3,
    /// EKF reset counter.
    pub reset_counter: u8,
}

impl OdometryMsg {
    /// From a message.
    pub fn of(m: &FcOdometry) -> Self {
        OdometryMsg {
            t_ns: m.t.as_nanos(),
            p_fc: v3(&m.p_fc),
            v_fc: v3(&m.v_fc),
            q_fcb: QuatMsg::of(&m.q_fcb),
            omega_b: v3(&m.omega_b),
            reset_counter: m.reset_counter,
        }
    }

    /// The message.
    pub fn odometry(&self) -> FcOdometry {
        FcOdometry {
            t: Time::from_nanos(self.t_ns),
            p_fc: vec3(&self.p_fc),
            v_fc: vec3(&self.v_fc),
            q_fcb: self.q_fcb.quat(),
            omega_b: vec3(&self.omega_b),
            reset_counter: self.reset_counter,
        }
    }
}

/// An RTK fix (`alight_msgs::GnssFix`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FixMsg {
    /// When the antenna was there, ns.
    pub t_ns: i64,
    /// Antenna position, world, m.
    pub p_w: V3,
    /// MAVLink `GPS_FIX_TYPE`.
    pub fix: u8,
    /// Horizontal and vertical 1-σ, m.
    pub sigma_m: [F; 2],
}

impl FixMsg {
    /// From a fix.
    pub fn of(f: &GnssFix) -> Self {
        FixMsg {
            t_ns: f.t.as_nanos(),
            p_w: v3(&f.p_w),
            fix: f.fix as u8,
            sigma_m: [F(f.sigma_m[0]), F(f.sigma_m[1])],
        }
    }

    /// The fix (an unknown fix type reads as no fix).
    pub fn fix(&self) -> GnssFix {
        GnssFix {
            t: Time::from_nanos(self.t_ns),
            p_w: vec3(&self.p_w),
            fix: GpsFixType::from_u8(self.fix).unwrap_or(GpsFixType::NoFix),
            sigma_m: [self.sigma_m[0].0, self.sigma_m[1].0],
        }
    }
}

/// `/alight/input`: everything the stack was given in one control period.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InputMsg {
    /// Control period index from 0.
    pub tick: u64,
    /// The stack's time, ns.
    pub t_ns: i64,
    /// The UAV state the pilot was given (the state source's output).
    pub uav: UavStateMsg,
    /// The detections that arrived since the last period, in arrival order.
    pub detections: Vec<DetectionMsg>,
    /// Rangefinder distance, m; `null`: no return.
    pub range_m: Option<F>,
    /// The flight controller's odometry messages that arrived (§7's raw input).
    #[serde(default)]
    pub odometry: Vec<OdometryMsg>,
    /// The RTK fixes that arrived (§7's raw input).
    #[serde(default)]
    pub fixes: Vec<FixMsg>,
}

/// An attitude command (`alight_msgs::AttitudeCommand`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CommandMsg {
    /// Desired attitude, body to world.
    pub q_wb: QuatMsg,
    /// Feed-forward body rate, rad/s.
    pub omega_b: V3,
    /// Collective thrust, N.
    pub thrust_n: F,
}

impl CommandMsg {
    /// From a command.
    pub fn of(c: &AttitudeCommand) -> Self {
        CommandMsg {
            q_wb: QuatMsg::of(&c.q_wb),
            omega_b: v3(&c.omega_b),
            thrust_n: F(c.thrust_n),
        }
    }

    /// The command.
    pub fn command(&self) -> AttitudeCommand {
        AttitudeCommand {
            q_wb: self.q_wb.quat(),
            omega_b: vec3(&self.omega_b),
            thrust_n: self.thrust_n.0,
        }
    }
}

/// A feasible reference (`alight_msgs::Reference`): the MPC's virtual UAV.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ReferenceMsg {
    /// Position, m.
    pub p_w: V3,
    /// Velocity, m/s.
    pub v_w: V3,
    /// Acceleration, m/s².
    pub a_w: V3,
    /// Jerk, m/s³.
    pub j_w: V3,
    /// Heading, rad.
    pub heading: F,
    /// Heading rate, rad/s.
    pub heading_rate: F,
}

impl ReferenceMsg {
    /// From a reference.
    pub fn of(r: &Reference) -> Self {
        ReferenceMsg {
            p_w: v3(&r.p_w),
            v_w: v3(&r.v_w),
            a_w: v3(&r.a_w),
            j_w: v3(&r.j_w),
            heading: F(r.heading),
            heading_rate: F(r.heading_rate),
        }
    }

    /// The reference.
    pub fn reference(&self) -> Reference {
        Reference {
            p_w: vec3(&self.p_w),
            v_w: vec3(&self.v_w),
            a_w: vec3(&self.a_w),
            j_w: vec3(&self.j_w),
            heading: self.heading.0,
            heading_rate: self.heading_rate.0,
        }
    }
}

/// A car state (`alight_msgs::CarState`): estimated on `/alight/output`, true on `/world/truth`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CarStateMsg {
    /// Pad centre, world, m.
    pub p_w: V3,
    /// Heading, rad, counter-clockwise from east.
    pub heading: F,
    /// Curvature, 1/m.
    pub curvature: F,
    /// Speed, m/s.
    pub speed: F,
    /// Longitudinal acceleration, m/s².
    pub accel: F,
}

impl CarStateMsg {
    /// From a car state.
    pub fn of(c: &CarState) -> Self {
        CarStateMsg {
            p_w: v3(&c.p_w),
            heading: F(c.heading),
            curvature: F(c.curvature),
            speed: F(c.speed),
            accel: F(c.accel),
        }
    }

    /// The car state.
    pub fn state(&self) -> CarState {
        CarState {
            p_w: vec3(&self.p_w),
            heading: self.heading.0,
            curvature: self.curvature.0,
            speed: self.speed.0,
            accel: self.accel.0,
        }
    }
}

/// `/alight/output`: what the stack answered in one control period.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OutputMsg {
    /// Control period index (the input's).
    pub tick: u64,
    /// The stack's time, ns.
    pub t_ns: i64,
    /// The attitude target for the flight controller.
    pub command: CommandMsg,
    /// Whether the motors run.
    pub motors_on: bool,
    /// The mission phase after this period, by name; `null` for pilots without phases.
    pub phase: Option<&'static str>,
    /// The reference the controller tracked.
    pub reference: ReferenceMsg,
    /// The car estimate at `t_ns`; `null` when not tracking.
    pub car_estimate: Option<CarStateMsg>,
    /// Bit `i` set: detection `i` of the input was accepted by the car estimator.
    pub accepted: u32,
}

/// [`OutputMsg`] as read back (the phase an owned string).
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct OutputRecord {
    /// Control period index.
    pub tick: u64,
    /// The stack's time, ns.
    pub t_ns: i64,
    /// The attitude target.
    pub command: CommandMsg,
    /// Whether the motors run.
    pub motors_on: bool,
    /// The phase's name.
    pub phase: Option<String>,
    /// The reference.
    pub reference: ReferenceMsg,
    /// The car estimate.
    pub car_estimate: Option<CarStateMsg>,
    /// Accepted detections.
    pub accepted: u32,
}

/// One point of the car predictor's trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PredictedPointMsg {
    /// Time, ns.
    pub t_ns: i64,
    /// Pad centre, m.
    pub p_w: V3,
    /// Velocity, m/s.
    pub v_w: V3,
    /// Acceleration, m/s².
    pub a_w: V3,
    /// Heading, rad.
    pub heading: F,
    /// Curvature, 1/m.
    pub curvature: F,
    /// Predicted lateral 1-σ, m.
    pub lateral_sigma_m: F,
}

/// `/alight/prediction`: the car predictor's trajectory (§6.3) when it changed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PredictionMsg {
    /// Control period index.
    pub tick: u64,
    /// The stack's time, ns.
    pub t_ns: i64,
    /// The predicted points in time order.
    pub points: Vec<PredictedPointMsg>,
}

/// One state of the MPC's planned horizon.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HorizonPointMsg {
    /// Time, ns.
    pub t_ns: i64,
    /// Position, m.
    pub p_w: V3,
    /// Velocity, m/s.
    pub v_w: V3,
    /// Acceleration, m/s².
    pub a_w: V3,
}

/// `/alight/horizon`: the MPC's predicted states x_1..x_40 (§8, Eq. 11).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HorizonMsg {
    /// Control period index.
    pub tick: u64,
    /// The stack's time, ns.
    pub t_ns: i64,
    /// The planned states in time order.
    pub points: Vec<HorizonPointMsg>,
}

/// `/world/truth`: the simulated world at the control period's start.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TruthMsg {
    /// Control period index.
    pub tick: u64,
    /// Simulated time, ns.
    pub t_ns: i64,
    /// The UAV's true state.
    pub uav: UavStateMsg,
    /// The car's true state (its position is the pad's centre).
    pub car: CarStateMsg,
    /// The pad's true height above the ground, m.
    pub pad_height_m: F,
    /// The wind's velocity, world, m/s.
    pub wind_w: V3,
}

/// `/world/contact`: how the flight ended (the contact that ended the trial).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactMsg {
    /// Simulated time of the contact, ns.
    pub t_ns: i64,
    /// `landed`, `fell_off` or `crashed`.
    pub outcome: String,
    /// Touchdown distance from the pad's centre, m (landed only).
    pub error_m: Option<F>,
    /// Horizontal speed relative to the car at touchdown, m/s (landed only).
    pub relative_speed_mps: Option<F>,
    /// Why the UAV fell off (fell_off only).
    pub cause: Option<String>,
}

/// `/mavlink/clock`: the autopilot's clock against the stack's (written at 1 Hz and whenever
/// the TIMESYNC offset moves by more than 1 ms).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ClockMsg {
    /// The stack's time, ns.
    pub t_ns: i64,
    /// The autopilot's clock less the stack's, ns (`null` before TIMESYNC answered).
    pub offset_ns: Option<i64>,
    /// The round trip the offset came from, ns.
    pub round_trip_ns: Option<i64>,
    /// When the autopilot booted, on the stack's clock (its clock read 0 then), ns.
    pub autopilot_boot_ns: Option<i64>,
    /// Autopilot reboots seen so far.
    pub reboots: u64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use alight_msgs::Quat;

    #[test]
    fn states_come_back_bit_for_bit() {
        let s = UavState {
            p_w: Vec3::new(0.1, -2.0 / 3.0, 1e-300),
            v_w: Vec3::new(f64::INFINITY, 0.0, -0.0),
            q_wb: Quat::from_euler_angles(0.1, -0.2, 2.9),
            omega_b: Vec3::new(1.0 / 7.0, 2.0, 3.0),
        };
        let text = serde_json::to_string(&UavStateMsg::of(&s)).expect("ser");
        let back: UavStateMsg = serde_json::from_str(&text).expect("de");
        let b = back.state();
        for (x, y) in s.p_w.iter().chain(&s.v_w).zip(b.p_w.iter().chain(&b.v_w)) {
            assert_eq!(x.to_bits(), y.to_bits());
        }
        assert_eq!(s.q_wb.as_ref().coords, b.q_wb.as_ref().coords);
    }
}
