//! The stack's frames (world ENU, body FLU) against MAVLink's (local NED, body FRD).
//!
//! Vectors: ENU (e, n, u) ↔ NED (n, e, −u); FLU (x, y, z) ↔ FRD (x, −y, −z). Attitudes:
//! R_ned←frd = R_ned←enu · R_enu←flu · R_flu←frd, both outer matrices being their own inverses,
//! so the same function converts either way. A yaw of ψ in ENU (from east, counter-clockwise) is
//! π/2 − ψ in NED (from north, clockwise).

use alight_msgs::{Quat, Vec3};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion};

/// A world vector, ENU ↔ NED (the map is its own inverse).
pub fn enu_ned(v: &Vec3) -> Vec3 {
    Vec3::new(v.y, v.x, -v.z)
}

/// A body vector, FLU ↔ FRD (the map is its own inverse).
pub fn flu_frd(v: &Vec3) -> Vec3 {
    Vec3::new(v.x, -v.y, -v.z)
}

fn enu_ned_matrix() -> Matrix3<f64> {
    Matrix3::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0)
}

fn flu_frd_matrix() -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0)
}

/// An attitude body → world, (FLU → ENU) ↔ (FRD → NED) (its own inverse).
pub fn attitude_enu_ned(q: &Quat) -> Quat {
    let r = enu_ned_matrix() * q.to_rotation_matrix().matrix() * flu_frd_matrix();
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r))
}

/// A quaternion as MAVLink orders it: [w, x, y, z].
pub fn to_wxyz(q: &Quat) -> [f32; 4] {
    let c = q.as_ref().coords;
    [c.w as f32, c.x as f32, c.y as f32, c.z as f32]
}

/// A MAVLink quaternion [w, x, y, z] (normalised here; `None` if it is not finite or zero).
pub fn from_wxyz(q: [f32; 4]) -> Option<Quat> {
    let [w, x, y, z] = q.map(f64::from);
    let raw = nalgebra::Quaternion::new(w, x, y, z);
    let n = raw.norm();
    (n.is_finite() && n > 1e-6).then(|| UnitQuaternion::from_quaternion(raw))
}

/// The yaw (heading) of an attitude in its world frame, rad: the angle of the body x axis
/// projected on the horizontal plane, from the frame's first axis towards its second.
pub fn yaw_of(q: &Quat) -> f64 {
    let x = q * Vec3::x();
    x.y.atan2(x.x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    #[test]
    fn vectors_map_both_ways() {
        let east_up = Vec3::new(3.0, 0.0, 2.0);
        assert_eq!(enu_ned(&east_up), Vec3::new(0.0, 3.0, -2.0));
        assert_eq!(enu_ned(&enu_ned(&east_up)), east_up);
        let left = Vec3::new(0.0, 1.0, 0.0);
        assert_eq!(flu_frd(&left), Vec3::new(0.0, -1.0, 0.0));
    }

    #[test]
    fn facing_east_is_yaw_zero_in_enu_and_ninety_degrees_in_ned() {
        let level_east = Quat::identity();
        let ned = attitude_enu_ned(&level_east);
        assert_relative_eq!(yaw_of(&ned), std::f64::consts::FRAC_PI_2, epsilon = 1e-12);
        // Facing north: ENU yaw 90°, NED yaw 0.
        let north = Quat::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        assert_relative_eq!(yaw_of(&attitude_enu_ned(&north)), 0.0, epsilon = 1e-12);
        // Level stays level: the body's down axis (FRD z) points along NED down.
        let down = attitude_enu_ned(&north) * Vec3::z();
        assert_relative_eq!(down, Vec3::z(), epsilon = 1e-12);
    }

    #[test]
    fn a_roll_right_in_frd_tilts_thrust_towards_the_right() {
        // FRD roll +10° about the nose (north-facing): the body's up (−z_frd) tilts towards east.
        let ned = Quat::from_euler_angles(10f64.to_radians(), 0.0, 0.0);
        let up_ned = ned * Vec3::new(0.0, 0.0, -1.0);
        assert!(up_ned.y > 0.1, "{up_ned}");
        let enu = attitude_enu_ned(&ned);
        let up_enu = enu * Vec3::z();
        assert!(up_enu.x > 0.1, "towards east in ENU too: {up_enu}");
    }

    proptest! {
        #[test]
        fn attitude_conversion_is_its_own_inverse_and_maps_vectors_consistently(
            roll in -3.0f64..3.0, pitch in -1.5f64..1.5, yaw in -3.0f64..3.0,
            x in -5.0f64..5.0, y in -5.0f64..5.0, z in -5.0f64..5.0,
        ) {
            let q = Quat::from_euler_angles(roll, pitch, yaw);
            let back = attitude_enu_ned(&attitude_enu_ned(&q));
            prop_assert!(back.angle_to(&q) < 1e-9);
            // A body vector seen in the world: the same physical vector either way.
            let v_flu = Vec3::new(x, y, z);
            let in_enu = q * v_flu;
            let in_ned = attitude_enu_ned(&q) * flu_frd(&v_flu);
            prop_assert!((enu_ned(&in_enu) - in_ned).norm() < 1e-9);
            // MAVLink's quaternion order round-trips (to f32 precision).
            let r = from_wxyz(to_wxyz(&q)).unwrap();
            prop_assert!(r.angle_to(&q) < 1e-6);
        }
    }

    #[test]
    fn a_degenerate_quaternion_is_refused() {
        assert!(from_wxyz([0.0; 4]).is_none());
        assert!(from_wxyz([f32::NAN, 0.0, 0.0, 1.0]).is_none());
        assert!(from_wxyz([2.0, 0.0, 0.0, 0.0]).is_some());
    }
}
