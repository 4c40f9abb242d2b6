//! The car as a solid body and touchdown contact: a landing on the roof within the limits, a
//! fall off it, a crash into the ground or the car's side.

use alight_msgs::{check, CarState, UavState, Vec3};
use serde::{Deserialize, Serialize};

/// The car's body and the rules of a landing on its roof.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ContactConfig {
    /// Car length (along its heading), m.
    pub car_length_m: f64,
    /// Car width, m.
    pub car_width_m: f64,
    /// Side of the square landing pad centred on the roof, m.
    pub pad_size_m: f64,
    /// Distance from the UAV's centre of mass down to the bottom of its legs, m.
    pub leg_length_m: f64,
    /// The magnets hold up to this relative vertical speed at touchdown, m/s.
    pub max_vertical_speed_mps: f64,
    /// … this relative horizontal speed, m/s.
    pub max_horizontal_speed_mps: f64,
    /// … and this tilt, degrees.
    pub max_tilt_deg: f64,
}

impl Default for ContactConfig {
    fn default() -> Self {
        ContactConfig {
            car_length_m: 4.5,
            car_width_m: 1.9,
            pad_size_m: 1.5,
            leg_length_m: 0.2,
            max_vertical_speed_mps: 2.5,
            max_horizontal_speed_mps: 1.0,
            max_tilt_deg: 30.0,
        }
    }
}

impl ContactConfig {
    /// Problems with the values, each naming its key.
    pub fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        check::positive_at_most(
            "contact",
            &[
                ("car_length_m", self.car_length_m),
                ("car_width_m", self.car_width_m),
                ("pad_size_m", self.pad_size_m),
            ],
            30.0,
            &mut out,
        );
        check::positive_at_most(
            "contact",
            &[
                ("leg_length_m", self.leg_length_m),
                ("max_vertical_speed_mps", self.max_vertical_speed_mps),
                ("max_horizontal_speed_mps", self.max_horizontal_speed_mps),
            ],
            10.0,
            &mut out,
        );
        check::positive_at_most(
            "contact",
            &[("max_tilt_deg", self.max_tilt_deg)],
            90.0,
            &mut out,
        );
        if self.pad_size_m > self.car_width_m.min(self.car_length_m) {
            out.push(
                "contact.pad_size_m must fit on the roof (≤ car_width_m and car_length_m)"
                    .to_string(),
            );
        }
        out
    }
}

/// Where a point lies relative to the car: along its heading and to its left, m.
pub fn in_car_frame(car: &CarState, p: &Vec3) -> (f64, f64) {
    let (s, c) = car.heading.sin_cos();
    let (dx, dy) = (p.x - car.p_w.x, p.y - car.p_w.y);
    (dx * c + dy * s, -dx * s + dy * c)
}

/// Whether a point (its x, y) lies over the car's roof.
pub fn over_roof(config: &ContactConfig, car: &CarState, p: &Vec3) -> bool {
    let (along, left) = in_car_frame(car, p);
    along.abs() <= config.car_length_m / 2.0 && left.abs() <= config.car_width_m / 2.0
}

/// A contact event of one physics step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Contact {
    /// The legs reached the roof from above within the limits: attached.
    Landed {
        /// Horizontal distance of the UAV's centre from the pad centre, m.
        error_m: f64,
        /// Relative speed at touchdown, m/s.
        relative_speed_mps: f64,
    },
    /// The legs reached the roof from above outside the limits.
    FellOff(FallCause),
    /// The UAV hit the ground, or the car's body from the side.
    Crashed,
}

/// What a touchdown outside the limits was like, and which limits it broke.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FallCause {
    /// Horizontal distance of the UAV's centre from the pad centre, m.
    pub error_m: f64,
    /// Horizontal speed relative to the pad, m/s.
    pub horizontal_speed_mps: f64,
    /// Descent speed relative to the pad, m/s.
    pub descent_speed_mps: f64,
    /// Tilt of the UAV's body z axis from the vertical, degrees.
    pub tilt_deg: f64,
    /// The centre beyond the pad's edge.
    pub off_pad: bool,
    /// Faster than `max_horizontal_speed_mps` across the roof.
    pub too_fast_across: bool,
    /// Faster than `max_vertical_speed_mps` down.
    pub too_fast_down: bool,
    /// Tilted more than `max_tilt_deg`.
    pub too_tilted: bool,
}

/// Check the contact between the legs and the roof or the ground after a physics step.
/// `previous_leg_z` is the height of the legs' bottom before the step; `airborne` whether the UAV
/// has left the ground since the start.
pub fn check_contact(
    config: &ContactConfig,
    uav: &UavState,
    previous_leg_z: f64,
    car: &CarState,
    car_velocity: &Vec3,
    airborne: bool,
) -> Option<Contact> {
    let leg_z = uav.p_w.z - config.leg_length_m;
    let roof_z = car.p_w.z;
    if over_roof(config, car, &uav.p_w) && leg_z <= roof_z {
        if previous_leg_z <= roof_z {
            return Some(Contact::Crashed); // entered the car's box from the side
        }
        let (along, left) = in_car_frame(car, &uav.p_w);
        let half = config.pad_size_m / 2.0;
        let relative = uav.v_w - car_velocity;
        let tilt = uav.tilt_deg();
        let cause = FallCause {
            error_m: along.hypot(left),
            horizontal_speed_mps: relative.xy().norm(),
            descent_speed_mps: -relative.z,
            tilt_deg: tilt,
            off_pad: along.abs() > half || left.abs() > half,
            too_fast_across: relative.xy().norm() > config.max_horizontal_speed_mps,
            too_fast_down: -relative.z > config.max_vertical_speed_mps,
            too_tilted: tilt > config.max_tilt_deg,
        };
        let holds =
            !(cause.off_pad || cause.too_fast_across || cause.too_fast_down || cause.too_tilted);
        return Some(if holds {
            Contact::Landed {
                error_m: along.hypot(left),
                relative_speed_mps: relative.norm(),
            }
        } else {
            Contact::FellOff(cause)
        });
    }
    if airborne && leg_z <= 0.0 {
        return Some(Contact::Crashed);
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn car() -> CarState {
        CarState {
            p_w: Vec3::new(10.0, 0.0, 1.5),
            heading: 0.0,
            curvature: 0.0,
            speed: 4.0,
            accel: 0.0,
        }
    }

    #[test]
    fn touchdown_outcomes() {
        let (ct, c) = (ContactConfig::default(), car());
        let v_car = Vec3::new(4.0, 0.0, 0.0);
        let mut uav = UavState::at_rest(Vec3::new(10.2, 0.1, 1.69));
        uav.v_w = Vec3::new(4.1, 0.0, -1.0);
        match check_contact(&ct, &uav, 1.52, &c, &v_car, true) {
            Some(Contact::Landed { error_m, .. }) => assert!((error_m - 0.2236).abs() < 1e-3),
            other => panic!("{other:?}"),
        }
        // On the roof but off the pad: falls off. Too fast sideways: falls off.
        let mut off_pad = uav;
        off_pad.p_w.x = 11.5;
        match check_contact(&ct, &off_pad, 1.52, &c, &v_car, true) {
            Some(Contact::FellOff(cause)) => {
                assert!(
                    cause.off_pad && !cause.too_fast_across && !cause.too_tilted,
                    "{cause:?}"
                );
                assert!((cause.error_m - 1.5033).abs() < 1e-3, "{cause:?}");
            }
            other => panic!("{other:?}"),
        }
        let mut sliding = uav;
        sliding.v_w.y = 2.0;
        match check_contact(&ct, &sliding, 1.52, &c, &v_car, true) {
            Some(Contact::FellOff(cause)) => {
                assert!(cause.too_fast_across && !cause.off_pad, "{cause:?}");
                assert!(
                    (cause.horizontal_speed_mps - 2.0025).abs() < 1e-3,
                    "{cause:?}"
                );
            }
            other => panic!("{other:?}"),
        }
        let mut tilted = uav;
        tilted.q_wb = alight_msgs::Quat::from_euler_angles(0.7, 0.0, 0.0);
        match check_contact(&ct, &tilted, 1.52, &c, &v_car, true) {
            Some(Contact::FellOff(cause)) => {
                assert!(
                    cause.too_tilted && !cause.off_pad && !cause.too_fast_down,
                    "{cause:?}"
                );
                assert!(
                    (cause.tilt_deg - 0.7f64.to_degrees()).abs() < 1e-6,
                    "{cause:?}"
                );
            }
            other => panic!("{other:?}"),
        }
        // From the side (already below the roof): a crash. The ground: a crash once airborne.
        assert_eq!(
            check_contact(&ct, &uav, 1.4, &c, &v_car, true),
            Some(Contact::Crashed)
        );
        let ground = UavState::at_rest(Vec3::new(0.0, 0.0, 0.19));
        assert_eq!(
            check_contact(&ct, &ground, 0.5, &c, &v_car, true),
            Some(Contact::Crashed)
        );
        assert_eq!(check_contact(&ct, &ground, 0.0, &c, &v_car, false), None);
    }
}
