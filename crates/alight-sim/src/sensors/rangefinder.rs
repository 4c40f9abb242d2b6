//! The rangefinder: a down-facing laser along −b3 that reads the roof when the car is below.

use crate::contact::{over_roof, ContactConfig};
use alight_msgs::{CarState, UavState, Vec3};
use serde::{Deserialize, Serialize};

/// The rangefinder (a down-facing laser along −b3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RangefinderConfig {
    /// Longest range with a return, m.
    pub max_range_m: f64,
    /// Mounting point below the centre of mass along −b3, m.
    pub offset_m: f64,
}

impl Default for RangefinderConfig {
    fn default() -> Self {
        RangefinderConfig {
            max_range_m: 14.0,
            offset_m: 0.1,
        }
    }
}

/// The rangefinder's distance along −b3 to the roof or the ground, if within range.
pub fn rangefinder(
    config: &RangefinderConfig,
    contact: &ContactConfig,
    uav: &UavState,
    car: &CarState,
) -> Option<f64> {
    let down = -(uav.q_wb * Vec3::z());
    if down.z > -0.2 {
        return None; // tilted past ≈ 78°: no return
    }
    let origin = uav.p_w + down * config.offset_m;
    let roof_z = car.p_w.z;
    if origin.z > roof_z {
        let t = (origin.z - roof_z) / -down.z;
        if over_roof(contact, car, &(origin + down * t)) {
            return (t <= config.max_range_m).then_some(t);
        }
    }
    let t = origin.z / -down.z;
    (t >= 0.0 && t <= config.max_range_m).then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use alight_msgs::Quat;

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
    fn rangefinder_sees_the_roof_or_the_ground() {
        let c = car();
        let (rf, ct) = (RangefinderConfig::default(), ContactConfig::default());
        let above = UavState::at_rest(Vec3::new(10.5, 0.3, 4.1));
        assert!((rangefinder(&rf, &ct, &above, &c).unwrap() - 2.5).abs() < 1e-9);
        let beside = UavState::at_rest(Vec3::new(10.0, 3.0, 4.1));
        assert!((rangefinder(&rf, &ct, &beside, &c).unwrap() - 4.0).abs() < 1e-9);
        let mut tilted = beside;
        tilted.q_wb = Quat::from_euler_angles(1.4, 0.0, 0.0);
        assert!(rangefinder(&rf, &ct, &tilted, &c).is_none());
    }
}
