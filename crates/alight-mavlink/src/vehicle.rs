//! The flight-controller rules a simulated vehicle obeys, so that a loopback flight meets what a
//! real PX4 or ArduPilot would do (the simulator's `--serve-mavlink` side). Pure: time and the
//! vehicle's state are passed in; it returns the attitude command for the simulated flight
//! controller's inner loop.
//!
//! Emulated (each with a test):
//! - **PX4 offboard entry**: OFFBOARD is refused unless attitude targets have arrived for the
//!   last second at more than 2 Hz; **offboard loss**: no target for `COM_OF_LOSS_T`
//!   (`offboard_loss_timeout_s`) → AUTO.LOITER (`COM_OBL_RC_ACT`'s hold); with a quaternion
//!   target only the yaw rate of the body rates is used.
//! - **ArduCopter GUIDED_NOGPS**: entered on request; the target's thrust is a thrust only with
//!   `GUID_OPTIONS` bit 3, else a climb rate (0.5 = hold); **angle boost** (`ATC_ANGLE_BOOST`)
//!   divides the thrust by cos(tilt); the body rates are feed-forward; after `GUID_TIMEOUT`
//!   without a target it levels and holds its height, drifting with the wind.
//! - **Disarm on a moving roof**: a normal disarm is refused while the vehicle moves (the land
//!   detector does not see a landing); the forced disarm (param2 21196) is obeyed.
//! - **Hold** (PX4 AUTO.LOITER, ArduCopter BRAKE): holds the position where it began, or where
//!   a takeoff (`MAV_CMD_NAV_TAKEOFF`) or a reposition (`MAV_CMD_DO_REPOSITION`) puts it.
//! - **Precision landing** (PX4 AUTO.PRECLAND, ArduCopter LAND with `PLND_ENABLED`) on the
//!   targets `LANDING_TARGET` brings (`crate::precland`); without a target, LAND lands in place.

use crate::command::AttitudeTarget;
use crate::frames::{attitude_enu_ned, flu_frd, from_wxyz};
use crate::precland::{Flavour, PrecisionLanding, PrecisionLandingRules};
use crate::profile::{AutopilotKind, FlightMode, IGNORE_PITCH_RATE, IGNORE_ROLL_RATE};
use crate::thrust::ThrustModel;
use alight_msgs::{AttitudeCommand, Quat, UavState, Vec3, GRAVITY_MPS2};

/// The emulated autopilot's parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleRules {
    /// The stack emulated.
    pub kind: AutopilotKind,
    /// PX4 `COM_OF_LOSS_T`, s.
    pub offboard_loss_timeout_s: f64,
    /// ArduPilot `GUID_TIMEOUT`, s.
    pub guided_timeout_s: f64,
    /// ArduPilot `GUID_OPTIONS` bit 3: the target's thrust is a thrust.
    pub thrust_is_thrust: bool,
    /// ArduPilot `ATC_ANGLE_BOOST` on.
    pub angle_boost: bool,
    /// The vehicle's mass, kg.
    pub mass_kg: f64,
    /// Its largest climb rate in the climb-rate reading of the thrust, m/s.
    pub max_climb_mps: f64,
    /// Its precision landing.
    pub precision_landing: PrecisionLandingRules,
}

impl VehicleRules {
    /// The defaults of `kind` as the field guide recommends setting them.
    pub fn recommended(kind: AutopilotKind, mass_kg: f64) -> Self {
        VehicleRules {
            kind,
            offboard_loss_timeout_s: 1.0,
            guided_timeout_s: 3.0,
            thrust_is_thrust: true,
            angle_boost: false,
            mass_kg,
            max_climb_mps: 2.5,
            precision_landing: match kind {
                AutopilotKind::Px4 => PrecisionLandingRules::px4(),
                AutopilotKind::Ardupilot => PrecisionLandingRules::ardupilot(0.02),
            },
        }
    }

    /// A parameter's value as the vehicle reports it (`None`: it has no such parameter).
    pub fn parameter(&self, name: &str) -> Option<f32> {
        let pl = &self.precision_landing;
        match (self.kind, name) {
            (AutopilotKind::Px4, "COM_OF_LOSS_T") => Some(self.offboard_loss_timeout_s as f32),
            (AutopilotKind::Ardupilot, "GUID_OPTIONS") => {
                Some(if self.thrust_is_thrust { 8.0 } else { 0.0 })
            }
            (AutopilotKind::Ardupilot, "ATC_ANGLE_BOOST") => {
                Some(if self.angle_boost { 1.0 } else { 0.0 })
            }
            (AutopilotKind::Ardupilot, "GUID_TIMEOUT") => Some(self.guided_timeout_s as f32),
            (AutopilotKind::Ardupilot, "PLND_ENABLED") => Some(f32::from(pl.enabled)),
            (AutopilotKind::Ardupilot, "PLND_TYPE") => Some(1.0),
            (AutopilotKind::Ardupilot, "PLND_OPTIONS") => Some(f32::from(pl.moving_target)),
            (AutopilotKind::Ardupilot, "PLND_LAG") => Some(pl.lag_s as f32),
            (AutopilotKind::Ardupilot, "PLND_XY_DIST_MAX") => Some(pl.max_xy_distance_m as f32),
            (AutopilotKind::Ardupilot, "LAND_SPEED") => Some((pl.land_speed_mps * 100.0) as f32),
            (AutopilotKind::Px4, "COM_OBL_RC_ACT") => Some(5.0),
            (AutopilotKind::Ardupilot, "SYSID_MYGCS") => Some(255.0),
            (AutopilotKind::Px4, "PLD_HACC_RAD") => Some(pl.acceptance_radius_m as f32),
            (AutopilotKind::Px4, "PLD_BTOUT") => Some(pl.target_timeout_s as f32),
            (AutopilotKind::Px4, "MPC_LAND_SPEED") => Some(pl.land_speed_mps as f32),
            _ => None,
        }
    }
}

/// Why the vehicle refused a request.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    /// PX4: OFFBOARD without a second of targets at > 2 Hz before it.
    NoSetpointStream,
    /// A normal disarm in the air or on a moving roof.
    NotLanded,
    /// A takeoff or reposition while disarmed (or, for a reposition, not in the hold).
    NotArmed,
}

/// What happened that a report names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Failsafe {
    /// PX4's offboard loss → hold.
    OffboardLoss,
    /// ArduPilot's guided timeout → level and hold height.
    GuidedTimeout,
}

const SETPOINT_HISTORY: usize = 64;

/// The emulated autopilot.
#[derive(Debug, Clone)]
pub struct EmulatedAutopilot {
    rules: VehicleRules,
    thrust: ThrustModel,
    mode: FlightMode,
    armed: bool,
    setpoint_times: [f64; SETPOINT_HISTORY],
    setpoint_count: usize,
    last_target: Option<(f64, AttitudeTarget)>,
    hold_at: Option<Vec3>,
    height_hold: Option<f64>,
    failsafe: Option<Failsafe>,
    precland: PrecisionLanding,
}

impl EmulatedAutopilot {
    /// Disarmed on the ground in a pilot's mode; `thrust` is the vehicle's true thrust model.
    pub fn new(rules: VehicleRules, thrust: ThrustModel) -> Self {
        let flavour = match rules.kind {
            AutopilotKind::Px4 => Flavour::Px4,
            AutopilotKind::Ardupilot => Flavour::Ardupilot,
        };
        EmulatedAutopilot {
            precland: PrecisionLanding::new(flavour, rules.precision_landing),
            rules,
            thrust,
            mode: FlightMode::Other(0),
            armed: false,
            setpoint_times: [f64::NEG_INFINITY; SETPOINT_HISTORY],
            setpoint_count: 0,
            last_target: None,
            hold_at: None,
            height_hold: None,
            failsafe: None,
        }
    }

    /// The mode.
    pub fn mode(&self) -> FlightMode {
        self.mode
    }

    /// Armed.
    pub fn armed(&self) -> bool {
        self.armed
    }

    /// The last failsafe that fired.
    pub fn failsafe(&self) -> Option<Failsafe> {
        self.failsafe
    }

    /// The rules.
    pub fn rules(&self) -> &VehicleRules {
        &self.rules
    }

    /// An attitude target arrived at `now_s`.
    pub fn on_attitude_target(&mut self, now_s: f64, target: AttitudeTarget) {
        self.setpoint_times[self.setpoint_count % SETPOINT_HISTORY] = now_s;
        self.setpoint_count += 1;
        self.last_target = Some((now_s, target));
    }

    fn streamed_for_a_second(&self, now_s: f64) -> bool {
        // > 2 Hz over the last second: at least 3 targets in it, none older gap than 0.5 s.
        let mut buffer = [0.0; SETPOINT_HISTORY];
        let mut n = 0;
        for t in self
            .setpoint_times
            .iter()
            .filter(|t| now_s - *t <= 1.0 && **t <= now_s)
        {
            buffer[n] = *t;
            n += 1;
        }
        let recent = &mut buffer[..n];
        recent.sort_by(f64::total_cmp);
        let spans = recent.first().is_some_and(|first| now_s - first >= 0.5);
        let gaps_ok = recent.windows(2).all(|w| w[1] - w[0] < 0.5);
        recent.len() >= 3 && spans && gaps_ok
    }

    /// A mode request at `now_s` (the vehicle at `p`).
    pub fn on_set_mode(&mut self, now_s: f64, mode: FlightMode, p: &Vec3) -> Result<(), Refusal> {
        if mode == FlightMode::Companion
            && self.rules.kind == AutopilotKind::Px4
            && !self.streamed_for_a_second(now_s)
        {
            return Err(Refusal::NoSetpointStream);
        }
        self.enter(mode, p);
        Ok(())
    }

    fn enter(&mut self, mode: FlightMode, p: &Vec3) {
        // ArduCopter has no mode of its own for it: its LAND lands on a target when one comes.
        let mode = match (self.rules.kind, mode) {
            (AutopilotKind::Ardupilot, FlightMode::PrecisionLand) => FlightMode::Land,
            _ => mode,
        };
        self.mode = mode;
        self.hold_at = (mode == FlightMode::Hold).then_some(*p);
        self.height_hold = None;
        self.precland.begin();
    }

    /// A `LANDING_TARGET` arrived at `now_s`, the target at `p_w` (the world frame its position
    /// controller flies in).
    pub fn on_landing_target(&mut self, now_s: f64, p_w: Vec3) {
        self.precland.observe(now_s, p_w);
    }

    /// The precision landing (for reports: targets taken, the latest).
    pub fn precision_landing(&self) -> &PrecisionLanding {
        &self.precland
    }

    /// `MAV_CMD_NAV_TAKEOFF` to `height_m` above the ground from `p`: armed, it climbs and holds.
    pub fn on_takeoff(&mut self, p: &Vec3, height_m: f64) -> Result<(), Refusal> {
        if !self.armed {
            return Err(Refusal::NotArmed);
        }
        self.enter(FlightMode::Hold, &Vec3::new(p.x, p.y, height_m));
        Ok(())
    }

    /// `MAV_CMD_DO_REPOSITION` to `p` (world): in the hold, it flies there and holds.
    pub fn on_reposition(&mut self, p: &Vec3) -> Result<(), Refusal> {
        if !self.armed || self.mode != FlightMode::Hold {
            return Err(Refusal::NotArmed);
        }
        self.hold_at = Some(*p);
        Ok(())
    }

    /// An arm (true) or disarm request; `forced` carries the magic number; `moving` says the
    /// vehicle's land detector sees motion (a moving roof).
    pub fn on_arm(&mut self, arm: bool, forced: bool, moving: bool) -> Result<(), Refusal> {
        if !arm && !forced && moving {
            return Err(Refusal::NotLanded);
        }
        self.armed = arm;
        Ok(())
    }

    /// The command for the inner loop at `now_s` from the vehicle's state `s` (true), with the
    /// flight controller's compass offset `yaw_offset_rad` (its frame rotated by it); `None`
    /// with the motors off.
    pub fn step(
        &mut self,
        now_s: f64,
        s: &UavState,
        yaw_offset_rad: f64,
    ) -> Option<AttitudeCommand> {
        if !self.armed {
            return None;
        }
        let hover = self.rules.mass_kg * GRAVITY_MPS2;
        let fresh = self.last_target.filter(|(t, _)| now_s - t <= 0.5);
        match self.mode {
            FlightMode::Companion => {
                let since = self.last_target.map_or(f64::INFINITY, |(t, _)| now_s - t);
                match self.rules.kind {
                    AutopilotKind::Px4 if since > self.rules.offboard_loss_timeout_s => {
                        self.failsafe = Some(Failsafe::OffboardLoss);
                        self.enter(FlightMode::Hold, &s.p_w);
                        return self.step(now_s, s, yaw_offset_rad);
                    }
                    AutopilotKind::Ardupilot if since > self.rules.guided_timeout_s => {
                        self.failsafe = Some(Failsafe::GuidedTimeout);
                        let z = *self.height_hold.get_or_insert(s.p_w.z);
                        let thrust =
                            hover + self.rules.mass_kg * 2.0 * (z - s.p_w.z - 0.5 * s.v_w.z);
                        let yaw = crate::frames::yaw_of(&s.q_wb);
                        return Some(AttitudeCommand {
                            q_wb: Quat::from_euler_angles(0.0, 0.0, yaw),
                            omega_b: Vec3::zeros(),
                            thrust_n: thrust.max(0.0),
                        });
                    }
                    _ => {}
                }
                let (_, target) = fresh.or(self.last_target)?;
                Some(self.command_for_target(&target, s, yaw_offset_rad))
            }
            FlightMode::Hold => {
                let at = *self.hold_at.get_or_insert(s.p_w);
                Some(position_hold(&at, s, self.rules.mass_kg))
            }
            FlightMode::Land | FlightMode::PrecisionLand => {
                let precise = self.mode == FlightMode::PrecisionLand
                    || self.rules.kind == AutopilotKind::Ardupilot;
                let setpoint = if precise {
                    self.precland.setpoint(now_s, &s.p_w)
                } else {
                    None
                };
                let (at, v_ff) = match setpoint {
                    Some(sp) => {
                        let mut v = sp.v_ff;
                        v.z = -sp.descent_mps;
                        let z = if sp.descent_mps > 0.0 {
                            s.p_w.z
                        } else {
                            sp.p.z
                        };
                        (Vec3::new(sp.p.x, sp.p.y, z), v)
                    }
                    // In place, at the land speed.
                    None => (
                        s.p_w,
                        Vec3::new(0.0, 0.0, -self.rules.precision_landing.land_speed_mps),
                    ),
                };
                Some(position_control(&at, &v_ff, s, self.rules.mass_kg))
            }
            FlightMode::Other(_) => Some(position_hold(&s.p_w, s, self.rules.mass_kg)),
        }
    }

    fn command_for_target(
        &self,
        t: &AttitudeTarget,
        s: &UavState,
        yaw_offset_rad: f64,
    ) -> AttitudeCommand {
        let q_fc = from_wxyz(t.q).map_or(s.q_wb, |q| attitude_enu_ned(&q));
        // The target is in the flight controller's (compass-rotated) frame.
        let q_wb = Quat::from_axis_angle(&Vec3::z_axis(), -yaw_offset_rad) * q_fc;
        let rates_frd = Vec3::new(
            f64::from(t.body_rates[0]),
            f64::from(t.body_rates[1]),
            f64::from(t.body_rates[2]),
        );
        let mut omega_b = flu_frd(&rates_frd);
        if self.rules.kind == AutopilotKind::Px4 {
            // With a quaternion PX4 takes only the yaw rate.
            omega_b.x = 0.0;
            omega_b.y = 0.0;
        } else {
            if t.type_mask & IGNORE_ROLL_RATE != 0 {
                omega_b.x = 0.0;
            }
            if t.type_mask & IGNORE_PITCH_RATE != 0 {
                omega_b.y = 0.0;
            }
        }
        let u = f64::from(t.thrust).clamp(0.0, 1.0);
        let thrust_n = match self.rules.kind {
            AutopilotKind::Ardupilot if !self.rules.thrust_is_thrust => {
                // A climb rate: 0.5 holds, 0 and 1 are the largest descent and climb.
                let climb = (u - 0.5) * 2.0 * self.rules.max_climb_mps;
                self.rules.mass_kg * (GRAVITY_MPS2 + 3.0 * (climb - s.v_w.z))
            }
            _ => self.thrust.thrust_n(u, None),
        };
        let boost = if self.rules.kind == AutopilotKind::Ardupilot && self.rules.angle_boost {
            1.0 / (q_wb * Vec3::z()).z.clamp(0.5, 1.0)
        } else {
            1.0
        };
        AttitudeCommand {
            q_wb,
            omega_b,
            thrust_n: (thrust_n * boost).max(0.0),
        }
    }
}

/// A plain position hold: PD to `at`, as a thrust vector.
fn position_hold(at: &Vec3, s: &UavState, mass_kg: f64) -> AttitudeCommand {
    position_control(at, &Vec3::zeros(), s, mass_kg)
}

/// The vehicle's own position controller: PD to `at` with the velocity `v_ff` fed forward.
fn position_control(at: &Vec3, v_ff: &Vec3, s: &UavState, mass_kg: f64) -> AttitudeCommand {
    let a = (at - s.p_w) * 1.5 + (v_ff - s.v_w) * 2.0 + Vec3::new(0.0, 0.0, GRAVITY_MPS2);
    let a = Vec3::new(a.x.clamp(-4.0, 4.0), a.y.clamp(-4.0, 4.0), a.z.max(1.0));
    let z_b = a.normalize();
    let yaw = crate::frames::yaw_of(&s.q_wb);
    let x_c = Vec3::new(yaw.cos(), yaw.sin(), 0.0);
    let y_b = z_b.cross(&x_c).normalize();
    let x_b = y_b.cross(&z_b);
    let r = nalgebra::Matrix3::from_columns(&[x_b, y_b, z_b]);
    AttitudeCommand {
        q_wb: Quat::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(r)),
        omega_b: Vec3::zeros(),
        thrust_n: mass_kg * a.norm(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::command::CommandEncoder;
    use crate::thrust::ThrustModelConfig;

    fn vehicle(kind: AutopilotKind) -> EmulatedAutopilot {
        let mut v = EmulatedAutopilot::new(
            VehicleRules::recommended(kind, 2.0),
            ThrustModel::new(&ThrustModelConfig::default()),
        );
        v.on_arm(true, false, false).unwrap();
        v
    }

    fn target(thrust_n: f64) -> AttitudeTarget {
        target_for(AutopilotKind::Px4, thrust_n)
    }

    fn target_for(kind: AutopilotKind, thrust_n: f64) -> AttitudeTarget {
        CommandEncoder {
            kind,
            autopilot_boosts: false,
            thrust: ThrustModel::new(&ThrustModelConfig::default()),
        }
        .encode(
            &AttitudeCommand {
                q_wb: Quat::from_axis_angle(&Vec3::y_axis(), 0.2),
                omega_b: Vec3::new(0.3, -0.2, 0.1),
                thrust_n,
            },
            0.0,
            None,
        )
    }

    #[test]
    fn px4_refuses_offboard_without_a_second_of_setpoints() {
        let mut v = vehicle(AutopilotKind::Px4);
        let p = Vec3::zeros();
        assert_eq!(
            v.on_set_mode(0.0, FlightMode::Companion, &p),
            Err(Refusal::NoSetpointStream)
        );
        for k in 0..5 {
            v.on_attitude_target(k as f64 * 0.1, target(20.0));
        }
        assert_eq!(
            v.on_set_mode(0.45, FlightMode::Companion, &p),
            Err(Refusal::NoSetpointStream),
            "0.4 s of targets is not enough"
        );
        for k in 5..12 {
            v.on_attitude_target(k as f64 * 0.1, target(20.0));
        }
        assert_eq!(v.on_set_mode(1.15, FlightMode::Companion, &p), Ok(()));
        // ArduPilot enters GUIDED_NOGPS at once.
        let mut a = vehicle(AutopilotKind::Ardupilot);
        assert_eq!(a.on_set_mode(0.0, FlightMode::Companion, &p), Ok(()));
    }

    #[test]
    fn px4_falls_back_to_hold_when_the_stream_stops_and_uses_only_the_yaw_rate() {
        let mut v = vehicle(AutopilotKind::Px4);
        let s = UavState::at_rest(Vec3::new(1.0, 2.0, 5.0));
        for k in 0..12 {
            v.on_attitude_target(k as f64 * 0.1, target(20.0));
        }
        v.on_set_mode(1.15, FlightMode::Companion, &s.p_w).unwrap();
        let c = v.step(1.2, &s, 0.0).unwrap();
        assert_eq!((c.omega_b.x, c.omega_b.y), (0.0, 0.0));
        assert!((c.omega_b.z - 0.1).abs() < 1e-6);
        assert!((c.thrust_n - 20.0).abs() < 0.05, "{}", c.thrust_n);
        // 1.0 s after the last target: still offboard; after that: hold.
        assert!(v.step(2.05, &s, 0.0).is_some());
        assert_eq!(v.mode(), FlightMode::Companion);
        v.step(2.2, &s, 0.0);
        assert_eq!(v.mode(), FlightMode::Hold);
        assert_eq!(v.failsafe(), Some(Failsafe::OffboardLoss));
    }

    #[test]
    fn ardupilot_reads_thrust_as_climb_rate_without_guid_options_and_boosts_with_tilt() {
        let s = UavState::at_rest(Vec3::new(0.0, 0.0, 5.0));
        let mut rules = VehicleRules::recommended(AutopilotKind::Ardupilot, 2.0);
        rules.thrust_is_thrust = false;
        let mut v = EmulatedAutopilot::new(rules, ThrustModel::new(&ThrustModelConfig::default()));
        v.on_arm(true, false, false).unwrap();
        v.on_set_mode(0.0, FlightMode::Companion, &s.p_w).unwrap();
        let mut t = target(20.0);
        t.thrust = 0.5; // "hold height" in the climb-rate reading
        v.on_attitude_target(0.0, t);
        let c = v.step(0.01, &s, 0.0).unwrap();
        assert!(
            (c.thrust_n - 2.0 * GRAVITY_MPS2).abs() < 1e-6,
            "{}",
            c.thrust_n
        );
        // With the boost the thrust grows by 1/cos(tilt) and the rates are feed-forward.
        let mut rules = VehicleRules::recommended(AutopilotKind::Ardupilot, 2.0);
        rules.angle_boost = true;
        let mut b = EmulatedAutopilot::new(rules, ThrustModel::new(&ThrustModelConfig::default()));
        b.on_arm(true, false, false).unwrap();
        b.on_set_mode(0.0, FlightMode::Companion, &s.p_w).unwrap();
        b.on_attitude_target(0.0, target_for(AutopilotKind::Ardupilot, 20.0));
        let c = b.step(0.01, &s, 0.0).unwrap();
        assert!(
            (c.thrust_n - 20.0 / 0.2f64.cos()).abs() < 0.05,
            "{}",
            c.thrust_n
        );
        assert!((c.omega_b.x - 0.3).abs() < 1e-6);
    }

    #[test]
    fn ardupilot_levels_and_holds_height_after_guid_timeout() {
        let mut v = vehicle(AutopilotKind::Ardupilot);
        let s = UavState::at_rest(Vec3::new(0.0, 0.0, 5.0));
        v.on_set_mode(0.0, FlightMode::Companion, &s.p_w).unwrap();
        v.on_attitude_target(0.0, target(20.0));
        assert!(v.step(2.9, &s, 0.0).is_some());
        assert_eq!(v.failsafe(), None);
        let c = v.step(3.1, &s, 0.0).unwrap();
        assert_eq!(v.failsafe(), Some(Failsafe::GuidedTimeout));
        assert!((c.q_wb * Vec3::z()).z > 0.9999, "level");
        assert!((c.thrust_n - 2.0 * GRAVITY_MPS2).abs() < 1e-6);
        assert_eq!(v.mode(), FlightMode::Companion, "it stays in GUIDED_NOGPS");
    }

    #[test]
    fn a_normal_disarm_on_a_moving_roof_is_refused_a_forced_one_obeyed() {
        let mut v = vehicle(AutopilotKind::Px4);
        assert_eq!(v.on_arm(false, false, true), Err(Refusal::NotLanded));
        assert!(v.armed());
        assert_eq!(v.on_arm(false, true, true), Ok(()));
        assert!(!v.armed());
        assert!(v
            .step(0.0, &UavState::at_rest(Vec3::zeros()), 0.0)
            .is_none());
    }

    #[test]
    fn the_target_is_turned_back_from_the_flight_controllers_compass_frame() {
        let mut v = vehicle(AutopilotKind::Ardupilot);
        let s = UavState::at_rest(Vec3::new(0.0, 0.0, 5.0));
        v.on_set_mode(0.0, FlightMode::Companion, &s.p_w).unwrap();
        let cmd = AttitudeCommand {
            q_wb: Quat::from_axis_angle(&Vec3::y_axis(), 0.2),
            omega_b: Vec3::zeros(),
            thrust_n: 20.0,
        };
        let offset = 5f64.to_radians();
        let enc = CommandEncoder {
            kind: AutopilotKind::Ardupilot,
            autopilot_boosts: false,
            thrust: ThrustModel::new(&ThrustModelConfig::default()),
        };
        v.on_attitude_target(0.0, enc.encode(&cmd, offset, None));
        let c = v.step(0.01, &s, offset).unwrap();
        assert!(
            c.q_wb.angle_to(&cmd.q_wb) < 1e-5,
            "the commanded tilt arrives unrotated"
        );
    }
}
