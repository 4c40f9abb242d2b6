//! The autopilot's telemetry as the stack's sensor messages, and back (the simulator's vehicle
//! speaks it): `ODOMETRY` ↔ [`FcOdometry`], `GPS_RAW_INT` ↔ [`GnssFix`], `DISTANCE_SENSOR` ↔ a
//! range. Frames convert here only ([`crate::frames`]); times arrive as the autopilot's and are
//! mapped to the stack's clock by the caller ([`crate::timesync`]).
//!
//! Positions from latitude and longitude use a local tangent plane at a geodetic origin (WGS-84
//! radii of curvature at the origin's latitude): within a few kilometres of the origin the error
//! is below a centimetre per 100 m of east–west offset, far below an RTK fix's.

use crate::frames::{attitude_enu_ned, enu_ned, flu_frd, from_wxyz, to_wxyz};
use alight_msgs::{FcOdometry, GnssFix, GpsFixType, Time, Vec3};
use mavlink::dialects::common::{
    GpsFixType as MavFix, MavDistanceSensor, MavEstimatorType, MavFrame, MavSensorOrientation,
    DISTANCE_SENSOR_DATA, GPS_RAW_INT_DATA, ODOMETRY_DATA,
};

/// WGS-84 semi-major axis, m.
const WGS84_A: f64 = 6_378_137.0;
/// WGS-84 first eccentricity squared.
const WGS84_E2: f64 = 6.694_379_990_14e-3;

/// A geodetic origin for the local ENU frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeoOrigin {
    /// Latitude, degrees.
    pub lat_deg: f64,
    /// Longitude, degrees.
    pub lon_deg: f64,
    /// Altitude, m.
    pub alt_m: f64,
}

impl GeoOrigin {
    /// Radii of curvature (meridian, prime vertical) at the origin, m.
    fn radii(&self) -> (f64, f64) {
        let s = self.lat_deg.to_radians().sin();
        let w = (1.0 - WGS84_E2 * s * s).sqrt();
        (WGS84_A * (1.0 - WGS84_E2) / (w * w * w), WGS84_A / w)
    }

    /// A geodetic point in the local ENU frame, m.
    pub fn to_local(&self, lat_deg: f64, lon_deg: f64, alt_m: f64) -> Vec3 {
        let (m, n) = self.radii();
        let cos_lat = self.lat_deg.to_radians().cos();
        Vec3::new(
            (lon_deg - self.lon_deg).to_radians() * n * cos_lat,
            (lat_deg - self.lat_deg).to_radians() * m,
            alt_m - self.alt_m,
        )
    }

    /// A local ENU point as (latitude, longitude, altitude).
    pub fn to_geodetic(&self, p: &Vec3) -> (f64, f64, f64) {
        let (m, n) = self.radii();
        let cos_lat = self.lat_deg.to_radians().cos();
        (
            self.lat_deg + (p.y / m).to_degrees(),
            self.lon_deg + (p.x / (n * cos_lat)).to_degrees(),
            self.alt_m + p.z,
        )
    }
}

/// The stack's odometry message from MAVLink's (position and attitude in local NED, velocity
/// and rates in body FRD, as PX4 and ArduPilot send it), valid at `t` on the stack's clock;
/// `None` for other frames or values that are not finite.
pub fn odometry_from_mavlink(d: &ODOMETRY_DATA, t: Time) -> Option<FcOdometry> {
    if d.frame_id != MavFrame::MAV_FRAME_LOCAL_NED {
        return None;
    }
    let q_ned_frd = from_wxyz(d.q)?;
    let p_ned = Vec3::new(f64::from(d.x), f64::from(d.y), f64::from(d.z));
    let v = Vec3::new(f64::from(d.vx), f64::from(d.vy), f64::from(d.vz));
    let v_ned = match d.child_frame_id {
        MavFrame::MAV_FRAME_BODY_FRD => q_ned_frd * v,
        MavFrame::MAV_FRAME_LOCAL_NED => v,
        _ => return None,
    };
    let rates_frd = Vec3::new(
        f64::from(d.rollspeed),
        f64::from(d.pitchspeed),
        f64::from(d.yawspeed),
    );
    let m = FcOdometry {
        t,
        p_fc: enu_ned(&p_ned),
        v_fc: enu_ned(&v_ned),
        q_fcb: attitude_enu_ned(&q_ned_frd),
        omega_b: flu_frd(&rates_frd),
        reset_counter: d.reset_counter,
    };
    let finite = m
        .p_fc
        .iter()
        .chain(m.v_fc.iter())
        .chain(m.omega_b.iter())
        .all(|v| v.is_finite());
    finite.then_some(m)
}

/// MAVLink's odometry from the stack's (what the simulator's vehicle sends), stamped
/// `time_usec` on the autopilot's clock.
pub fn odometry_to_mavlink(m: &FcOdometry, time_usec: u64) -> ODOMETRY_DATA {
    let q_ned_frd = attitude_enu_ned(&m.q_fcb);
    let v_frd = q_ned_frd.inverse() * enu_ned(&m.v_fc);
    let p = enu_ned(&m.p_fc);
    let w = flu_frd(&m.omega_b);
    ODOMETRY_DATA {
        time_usec,
        x: p.x as f32,
        y: p.y as f32,
        z: p.z as f32,
        q: to_wxyz(&q_ned_frd),
        vx: v_frd.x as f32,
        vy: v_frd.y as f32,
        vz: v_frd.z as f32,
        rollspeed: w.x as f32,
        pitchspeed: w.y as f32,
        yawspeed: w.z as f32,
        pose_covariance: [f32::NAN; 21],
        velocity_covariance: [f32::NAN; 21],
        frame_id: MavFrame::MAV_FRAME_LOCAL_NED,
        child_frame_id: MavFrame::MAV_FRAME_BODY_FRD,
        reset_counter: m.reset_counter,
        estimator_type: MavEstimatorType::MAV_ESTIMATOR_TYPE_AUTOPILOT,
        quality: 100,
    }
}

/// The 1-σ (horizontal, vertical) assumed for a fix type when the receiver does not say.
pub fn default_sigma_m(fix: GpsFixType) -> [f64; 2] {
    match fix {
        GpsFixType::RtkFixed => [0.015, 0.025],
        GpsFixType::RtkFloat => [0.2, 0.35],
        GpsFixType::Dgps => [0.7, 1.5],
        _ => [1.2, 2.5],
    }
}

/// The stack's fix from MAVLink's `GPS_RAW_INT` (or `GPS2_RAW`'s same fields), at `t` on the
/// stack's clock, placed in the local frame of `origin`; the receiver's accuracy (`h_acc`,
/// `v_acc`, mm) when it gives one, the fix type's default otherwise.
pub fn fix_from_mavlink(d: &GPS_RAW_INT_DATA, origin: &GeoOrigin, t: Time) -> GnssFix {
    let fix = GpsFixType::from_u8(d.fix_type as u8).unwrap_or(GpsFixType::RtkFixed);
    let p_w = origin.to_local(
        f64::from(d.lat) * 1e-7,
        f64::from(d.lon) * 1e-7,
        f64::from(d.alt) * 1e-3,
    );
    let default = default_sigma_m(fix);
    let acc = |mm: u32, fallback: f64| {
        if mm == 0 || mm == u32::MAX {
            fallback
        } else {
            f64::from(mm) * 1e-3
        }
    };
    GnssFix {
        t,
        p_w,
        fix,
        sigma_m: [acc(d.h_acc, default[0]), acc(d.v_acc, default[1])],
    }
}

/// MAVLink's `GPS_RAW_INT` from the stack's fix (the simulator's receiver).
pub fn fix_to_mavlink(f: &GnssFix, origin: &GeoOrigin, time_usec: u64) -> GPS_RAW_INT_DATA {
    let (lat, lon, alt) = origin.to_geodetic(&f.p_w);
    let fix_type = match f.fix {
        GpsFixType::NoGps => MavFix::GPS_FIX_TYPE_NO_GPS,
        GpsFixType::NoFix => MavFix::GPS_FIX_TYPE_NO_FIX,
        GpsFixType::Fix2d => MavFix::GPS_FIX_TYPE_2D_FIX,
        GpsFixType::Fix3d => MavFix::GPS_FIX_TYPE_3D_FIX,
        GpsFixType::Dgps => MavFix::GPS_FIX_TYPE_DGPS,
        GpsFixType::RtkFloat => MavFix::GPS_FIX_TYPE_RTK_FLOAT,
        GpsFixType::RtkFixed => MavFix::GPS_FIX_TYPE_RTK_FIXED,
    };
    GPS_RAW_INT_DATA {
        time_usec,
        lat: (lat * 1e7).round() as i32,
        lon: (lon * 1e7).round() as i32,
        alt: (alt * 1e3).round() as i32,
        eph: u16::MAX,
        epv: u16::MAX,
        vel: u16::MAX,
        cog: u16::MAX,
        fix_type,
        satellites_visible: 20,
        alt_ellipsoid: 0,
        h_acc: (f.sigma_m[0] * 1e3).round() as u32,
        v_acc: (f.sigma_m[1] * 1e3).round() as u32,
        vel_acc: 0,
        hdg_acc: 0,
        yaw: 0,
    }
}

/// The downward rangefinder's reading from `DISTANCE_SENSOR`, m: `None` from another
/// orientation or outside the sensor's own limits (MAVLink's "no valid reading").
pub fn range_from_mavlink(d: &DISTANCE_SENSOR_DATA) -> Option<f64> {
    let down = d.orientation == MavSensorOrientation::MAV_SENSOR_ROTATION_PITCH_270;
    let valid = (d.min_distance..=d.max_distance).contains(&d.current_distance);
    (down && valid).then(|| f64::from(d.current_distance) * 0.01)
}

/// `DISTANCE_SENSOR` for a downward laser with limits `[min_m, max_m]` reading `range_m`
/// (`None`: a value above the maximum, as sensors report no return).
pub fn range_to_mavlink(
    range_m: Option<f64>,
    min_m: f64,
    max_m: f64,
    time_boot_ms: u32,
) -> DISTANCE_SENSOR_DATA {
    let cm = |m: f64| (m * 100.0).round().clamp(0.0, f64::from(u16::MAX)) as u16;
    DISTANCE_SENSOR_DATA {
        time_boot_ms,
        min_distance: cm(min_m),
        max_distance: cm(max_m),
        current_distance: range_m.map_or(cm(max_m).saturating_add(1), cm),
        mavtype: MavDistanceSensor::MAV_DISTANCE_SENSOR_LASER,
        id: 0,
        orientation: MavSensorOrientation::MAV_SENSOR_ROTATION_PITCH_270,
        covariance: 255,
        horizontal_fov: 3f32.to_radians(),
        vertical_fov: 3f32.to_radians(),
        quaternion: [0.0; 4],
        signal_quality: 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alight_msgs::Quat;
    use approx::assert_relative_eq;

    fn odometry() -> FcOdometry {
        FcOdometry {
            t: Time::from_millis(1234),
            p_fc: Vec3::new(3.0, -4.0, 5.5),
            v_fc: Vec3::new(1.0, 2.0, -0.5),
            q_fcb: Quat::from_euler_angles(0.1, -0.2, 0.7),
            omega_b: Vec3::new(0.01, -0.02, 0.3),
            reset_counter: 3,
        }
    }

    #[test]
    fn odometry_round_trips_through_mavlinks_frames() {
        let m = odometry();
        let d = odometry_to_mavlink(&m, 99);
        // NED: north = y_enu, east = x_enu, down = −z.
        assert_relative_eq!(d.x, -4.0);
        assert_relative_eq!(d.y, 3.0);
        assert_relative_eq!(d.z, -5.5);
        let back = odometry_from_mavlink(&d, m.t).unwrap();
        assert!((back.p_fc - m.p_fc).norm() < 1e-5);
        assert!((back.v_fc - m.v_fc).norm() < 1e-5, "{back:?}");
        assert!((back.omega_b - m.omega_b).norm() < 1e-6);
        assert!(back.q_fcb.angle_to(&m.q_fcb) < 1e-6);
        assert_eq!(back.reset_counter, 3);
    }

    #[test]
    fn odometry_in_another_frame_or_with_nan_is_refused() {
        let mut d = odometry_to_mavlink(&odometry(), 0);
        d.frame_id = MavFrame::MAV_FRAME_LOCAL_ENU;
        assert!(odometry_from_mavlink(&d, Time::ZERO).is_none());
        let mut d = odometry_to_mavlink(&odometry(), 0);
        d.vx = f32::NAN;
        assert!(odometry_from_mavlink(&d, Time::ZERO).is_none());
        let mut d = odometry_to_mavlink(&odometry(), 0);
        d.q = [0.0; 4];
        assert!(odometry_from_mavlink(&d, Time::ZERO).is_none());
    }

    #[test]
    fn geodetic_points_round_trip_within_a_millimetre() {
        // Abu Dhabi, where MBZIRC flew.
        let o = GeoOrigin {
            lat_deg: 24.4539,
            lon_deg: 54.3773,
            alt_m: 5.0,
        };
        for p in [Vec3::new(50.0, -30.0, 4.0), Vec3::new(-900.0, 1500.0, 0.0)] {
            let (lat, lon, alt) = o.to_geodetic(&p);
            assert!((o.to_local(lat, lon, alt) - p).norm() < 1e-6);
        }
        // One arc-second of latitude is about 30.8 m there.
        let north = o.to_local(24.4539 + 1.0 / 3600.0, 54.3773, 5.0);
        assert!((north.y - 30.8).abs() < 0.2, "{north}");
    }

    #[test]
    fn fixes_round_trip_with_their_type_and_accuracy() {
        let o = GeoOrigin {
            lat_deg: 24.4539,
            lon_deg: 54.3773,
            alt_m: 5.0,
        };
        let f = GnssFix {
            t: Time::from_millis(500),
            p_w: Vec3::new(12.34, -5.67, 3.21),
            fix: GpsFixType::RtkFloat,
            sigma_m: [0.2, 0.35],
        };
        let d = fix_to_mavlink(&f, &o, 0);
        let back = fix_from_mavlink(&d, &o, f.t);
        assert_eq!(back.fix, GpsFixType::RtkFloat);
        // 1e-7° of latitude is about 1.1 cm: the message's own resolution.
        assert!((back.p_w - f.p_w).xy().norm() < 0.015, "{:?}", back.p_w);
        assert!((back.p_w.z - f.p_w.z).abs() < 1e-3);
        assert_relative_eq!(back.sigma_m[0], 0.2, epsilon = 1e-9);
        assert_relative_eq!(back.sigma_m[1], 0.35, epsilon = 1e-9);
    }

    #[test]
    fn ranges_outside_the_sensors_limits_are_no_reading() {
        let d = range_to_mavlink(Some(2.5), 0.2, 6.0, 0);
        assert_eq!(range_from_mavlink(&d), Some(2.5));
        assert_eq!(
            range_from_mavlink(&range_to_mavlink(None, 0.2, 6.0, 0)),
            None
        );
        let mut too_close = range_to_mavlink(Some(0.1), 0.2, 6.0, 0);
        assert_eq!(range_from_mavlink(&too_close), None);
        too_close.orientation = MavSensorOrientation::MAV_SENSOR_ROTATION_NONE;
        too_close.current_distance = 100;
        assert_eq!(
            range_from_mavlink(&too_close),
            None,
            "a forward sensor is not a height"
        );
    }
}
