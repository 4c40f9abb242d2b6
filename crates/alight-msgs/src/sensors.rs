//! Raw sensor messages of §7's UAV state estimation: the flight controller's odometry (its EKF
//! output) and the RTK receiver's fixes.

use crate::{Quat, Time, Vec3};

/// The flight controller's state estimate, as a PixHawk publishes it (MAVLink `ODOMETRY`): its
/// own frame, whose origin and yaw are not the world's, with a position that drifts and a
/// velocity whose integral is not the position (§7.1, Eq. 7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FcOdometry {
    /// When the estimate is valid (the flight controller's time, on the stack's clock).
    pub t: Time,
    /// Position in the flight controller's frame, m (z: its barometric height).
    pub p_fc: Vec3,
    /// Velocity in the flight controller's frame, m/s.
    pub v_fc: Vec3,
    /// Attitude, body to the flight controller's frame (its yaw carries the compass offset).
    pub q_fcb: Quat,
    /// Angular rate, body frame, rad/s.
    pub omega_b: Vec3,
    /// Incremented at every EKF reset (a jump of the position or the yaw), as MAVLink's
    /// `ODOMETRY.reset_counter`.
    pub reset_counter: u8,
}

/// A GNSS fix type, numbered as MAVLink's `GPS_FIX_TYPE`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
#[repr(u8)]
pub enum GpsFixType {
    /// No receiver.
    NoGps = 0,
    /// No fix.
    NoFix = 1,
    /// 2-D fix.
    Fix2d = 2,
    /// 3-D fix (metres).
    Fix3d = 3,
    /// DGPS / SBAS (metres).
    Dgps = 4,
    /// RTK float (decimetres).
    RtkFloat = 5,
    /// RTK fixed (centimetres): the only type that may correct the flight controller's height.
    RtkFixed = 6,
}

impl GpsFixType {
    /// The fix type of MAVLink number `n` (`None` beyond 6).
    pub fn from_u8(n: u8) -> Option<Self> {
        use GpsFixType::*;
        [NoGps, NoFix, Fix2d, Fix3d, Dgps, RtkFloat, RtkFixed]
            .get(usize::from(n))
            .copied()
    }

    /// Name (`rtk_fixed`, `rtk_float`, …).
    pub fn name(self) -> &'static str {
        match self {
            GpsFixType::NoGps => "no_gps",
            GpsFixType::NoFix => "no_fix",
            GpsFixType::Fix2d => "fix_2d",
            GpsFixType::Fix3d => "fix_3d",
            GpsFixType::Dgps => "dgps",
            GpsFixType::RtkFloat => "rtk_float",
            GpsFixType::RtkFixed => "rtk_fixed",
        }
    }

    /// Whether the fix holds a position at all (3-D or better).
    pub fn has_position(self) -> bool {
        self >= GpsFixType::Fix3d
    }
}

/// One RTK receiver fix: the antenna's position in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnssFix {
    /// When the antenna was there.
    pub t: Time,
    /// Antenna position, world ENU, m (meaningful when `fix.has_position()`).
    pub p_w: Vec3,
    /// The fix type.
    pub fix: GpsFixType,
    /// The receiver's horizontal and vertical 1-σ, m.
    pub sigma_m: [f64; 2],
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fix_types_number_as_mavlink() {
        for n in 0..=6u8 {
            assert_eq!(GpsFixType::from_u8(n).map(|f| f as u8), Some(n));
        }
        assert_eq!(GpsFixType::from_u8(7), None);
        assert!(GpsFixType::RtkFixed.has_position() && !GpsFixType::NoFix.has_position());
    }
}
