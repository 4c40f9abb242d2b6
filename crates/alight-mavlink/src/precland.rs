//! The stock precision landings the simulator's vehicle emulates, so the loopback can measure
//! whether an unmodified autopilot fed alight's `LANDING_TARGET` lands on a moving car. Pure: the
//! target (already in the world frame the vehicle's controller flies in) and time are passed in;
//! out comes a setpoint for the vehicle's position controller.
//!
//! - **PX4 AUTO.PRECLAND** (navigator's precland, as documented): horizontal approach to the
//!   latest target position at the entry height; the descent starts only once within
//!   `PLD_HACC_RAD` (0.2 m) of it, and then follows the target's latest position down at
//!   `MPC_LAND_SPEED` (0.7 m/s) as long as the target keeps coming. The setpoint is a position:
//!   no target velocity is fed forward. A target silent for `PLD_BTOUT` (5 s) ends it; the
//!   emulation then lands in place (PX4 first searches at `PLD_SRCH_ALT`; not emulated).
//! - **ArduCopter LAND with `PLND_ENABLED`**: the target is filtered to a position and a
//!   velocity (its estimator); with `PLND_OPTIONS` bit 0 (moving target) the velocity is fed
//!   forward and the position extrapolated to now. It descends at `LAND_SPEED` (0.5 m/s) while
//!   within `PLND_XY_DIST_MAX` (2.5 m) of the target and holds its height beyond. Without a
//!   target for 2 s it lands in place.

use alight_msgs::Vec3;

/// The precision-landing parameters of the emulated vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrecisionLandingRules {
    /// ArduPilot `PLND_ENABLED` (and `PLND_TYPE` 1, MAVLink); PX4 has the mode always.
    pub enabled: bool,
    /// ArduPilot `PLND_OPTIONS` bit 0: the target moves.
    pub moving_target: bool,
    /// ArduPilot `PLND_LAG`: how old a measurement is taken to be, s.
    pub lag_s: f64,
    /// ArduPilot `PLND_XY_DIST_MAX`: no descent farther than this from the target (0: always), m.
    pub max_xy_distance_m: f64,
    /// PX4 `PLD_HACC_RAD`: the descent starts within this of the target, m.
    pub acceptance_radius_m: f64,
    /// How long without a target before it is lost (PX4 `PLD_BTOUT`; ArduPilot 2 s), s.
    pub target_timeout_s: f64,
    /// Descent speed (PX4 `MPC_LAND_SPEED`, ArduPilot `LAND_SPEED`), m/s.
    pub land_speed_mps: f64,
}

impl PrecisionLandingRules {
    /// PX4's defaults.
    pub fn px4() -> Self {
        PrecisionLandingRules {
            enabled: true,
            moving_target: false,
            lag_s: 0.0,
            max_xy_distance_m: 0.0,
            acceptance_radius_m: 0.2,
            target_timeout_s: 5.0,
            land_speed_mps: 0.7,
        }
    }

    /// ArduPilot's defaults with precision landing on, MAVLink targets, a moving target, and
    /// `PLND_LAG` set to the camera's latency `lag_s` (the field guide's settings).
    pub fn ardupilot(lag_s: f64) -> Self {
        PrecisionLandingRules {
            enabled: true,
            moving_target: true,
            lag_s,
            max_xy_distance_m: 2.5,
            acceptance_radius_m: 0.0,
            target_timeout_s: 2.0,
            land_speed_mps: 0.5,
        }
    }
}

/// Which precision landing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flavour {
    /// PX4 AUTO.PRECLAND.
    Px4,
    /// ArduCopter LAND with a target.
    Ardupilot,
}

/// What the vehicle's position controller is told.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LandingSetpoint {
    /// The horizontal position to fly to (its z: the height to hold when `descent_mps` is 0), m.
    pub p: Vec3,
    /// Horizontal velocity fed forward, m/s.
    pub v_ff: Vec3,
    /// Descend at this speed (0: hold `p.z`), m/s.
    pub descent_mps: f64,
}

/// The precision landing in progress.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrecisionLanding {
    flavour: Flavour,
    rules: PrecisionLandingRules,
    target: Option<(f64, Vec3, Vec3)>,
    descending: bool,
    entry_height: Option<f64>,
    targets: u64,
}

impl PrecisionLanding {
    /// Not yet begun, no target.
    pub fn new(flavour: Flavour, rules: PrecisionLandingRules) -> Self {
        PrecisionLanding {
            flavour,
            rules,
            target: None,
            descending: false,
            entry_height: None,
            targets: 0,
        }
    }

    /// The rules.
    pub fn rules(&self) -> &PrecisionLandingRules {
        &self.rules
    }

    /// Targets taken so far.
    pub fn targets(&self) -> u64 {
        self.targets
    }

    /// The time of the latest target, s.
    pub fn last_target_s(&self) -> Option<f64> {
        self.target.map(|(t, _, _)| t)
    }

    /// A new landing begins (the mode was entered).
    pub fn begin(&mut self) {
        self.descending = false;
        self.entry_height = None;
    }

    /// A target at `p_w` (world) arrived at `now_s`.
    pub fn observe(&mut self, now_s: f64, p_w: Vec3) {
        self.targets += 1;
        self.target = Some(match (self.flavour, self.target) {
            // ArduPilot's estimator: a position-velocity filter (α-β here, α 0.3, β 0.05:
            // about critically damped, a second to learn a velocity at 20 Hz).
            (Flavour::Ardupilot, Some((t, p, v))) if now_s - t < self.rules.target_timeout_s => {
                let dt = (now_s - t).max(1e-3);
                let predicted = p + v * dt;
                let r = p_w - predicted;
                (now_s, predicted + r * 0.3, v + r * (0.05 / dt))
            }
            _ => (now_s, p_w, Vec3::zeros()),
        });
    }

    /// The setpoint at `now_s` for a vehicle at `p` (`None`: no target, land in place).
    pub fn setpoint(&mut self, now_s: f64, p: &Vec3) -> Option<LandingSetpoint> {
        let r = self.rules;
        let (t, target, v) = self
            .target
            .filter(|(t, _, _)| r.enabled && now_s - t <= r.target_timeout_s)?;
        let entry = *self.entry_height.get_or_insert(p.z);
        let horizontal = |a: Vec3| Vec3::new(a.x, a.y, 0.0);
        match self.flavour {
            Flavour::Px4 => {
                let off = horizontal(target - p).norm();
                if off < r.acceptance_radius_m {
                    self.descending = true;
                }
                Some(LandingSetpoint {
                    p: Vec3::new(target.x, target.y, entry),
                    v_ff: Vec3::zeros(),
                    descent_mps: if self.descending {
                        r.land_speed_mps
                    } else {
                        0.0
                    },
                })
            }
            Flavour::Ardupilot => {
                let (at, v_ff) = if r.moving_target {
                    (target + v * (now_s - t), horizontal(v))
                } else {
                    (target, Vec3::zeros())
                };
                let off = horizontal(at - p).norm();
                let near = r.max_xy_distance_m <= 0.0 || off <= r.max_xy_distance_m;
                Some(LandingSetpoint {
                    p: Vec3::new(at.x, at.y, p.z),
                    v_ff,
                    descent_mps: if near { r.land_speed_mps } else { 0.0 },
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn px4_descends_only_once_within_the_acceptance_radius_and_feeds_no_velocity() {
        let mut l = PrecisionLanding::new(Flavour::Px4, PrecisionLandingRules::px4());
        l.begin();
        let uav = Vec3::new(0.0, 0.0, 4.0);
        assert_eq!(l.setpoint(0.0, &uav), None, "no target yet");
        l.observe(0.0, Vec3::new(1.0, 0.0, 1.5));
        let s = l.setpoint(0.01, &uav).unwrap();
        assert_eq!(s.descent_mps, 0.0, "1 m off: approach at the entry height");
        assert_eq!(s.p, Vec3::new(1.0, 0.0, 4.0));
        l.observe(0.1, Vec3::new(0.1, 0.0, 1.5));
        let s = l.setpoint(0.11, &uav).unwrap();
        assert_eq!(s.descent_mps, 0.7);
        assert_eq!(s.v_ff, Vec3::zeros());
        // Once descending it follows the target down even if it moves off.
        l.observe(0.2, Vec3::new(1.0, 0.0, 1.5));
        assert_eq!(l.setpoint(0.21, &uav).unwrap().descent_mps, 0.7);
        // Lost after PLD_BTOUT.
        assert_eq!(l.setpoint(5.3, &uav), None);
    }

    #[test]
    fn ardupilot_learns_the_target_velocity_feeds_it_forward_and_descends_within_reach() {
        let mut l =
            PrecisionLanding::new(Flavour::Ardupilot, PrecisionLandingRules::ardupilot(0.05));
        l.begin();
        let uav = Vec3::new(0.0, 0.0, 4.0);
        // A target moving east at 4 m/s, seen at 20 Hz.
        for k in 0..60 {
            let t = k as f64 * 0.05;
            l.observe(t, Vec3::new(4.0 * t - 2.0, 0.0, 1.5));
        }
        let s = l.setpoint(2.96, &Vec3::new(9.0, 0.0, 4.0)).unwrap();
        assert!((s.v_ff.x - 4.0).abs() < 0.1, "{:?}", s.v_ff);
        assert!((s.p.x - (4.0 * 2.96 - 2.0)).abs() < 0.1, "{:?}", s.p);
        assert_eq!(s.descent_mps, 0.5);
        // Far from it: hold the height.
        assert_eq!(l.setpoint(2.96, &uav).unwrap().descent_mps, 0.0);
        // Without bit 0 nothing is fed forward.
        let mut rules = PrecisionLandingRules::ardupilot(0.05);
        rules.moving_target = false;
        let mut still = PrecisionLanding::new(Flavour::Ardupilot, rules);
        still.observe(0.0, Vec3::new(0.0, 0.0, 1.5));
        still.observe(0.05, Vec3::new(0.2, 0.0, 1.5));
        assert_eq!(still.setpoint(0.06, &uav).unwrap().v_ff, Vec3::zeros());
        // Lost after 2 s.
        assert_eq!(still.setpoint(2.1, &uav), None);
    }
}
