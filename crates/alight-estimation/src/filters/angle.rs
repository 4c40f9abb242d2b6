//! Angle helpers for states and measurements that contain headings.

use core::f64::consts::{PI, TAU};

/// Wraps an angle to (−π, π]. Non-finite input is returned unchanged.
pub fn wrap_angle(a: f64) -> f64 {
    if !a.is_finite() {
        return a;
    }
    if a > -PI && a <= PI {
        return a;
    }
    let mut w = a.rem_euclid(TAU); // [0, 2π)
    if w > PI {
        w -= TAU;
    }
    w
}

/// The signed shortest difference a − b, wrapped to (−π, π].
pub fn angle_diff(a: f64, b: f64) -> f64 {
    wrap_angle(a - b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_into_half_open_interval() {
        assert_eq!(wrap_angle(PI), PI);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(PI + 0.1) - (-PI + 0.1)).abs() < 1e-12);
        assert!((wrap_angle(-PI - 0.1) - (PI - 0.1)).abs() < 1e-12);
        assert_eq!(wrap_angle(0.5), 0.5);
        assert!(wrap_angle(f64::NAN).is_nan());
    }

    #[test]
    fn difference_is_shortest() {
        assert!((angle_diff(PI - 0.01, -PI + 0.01) - (-0.02)).abs() < 1e-12);
        assert!((angle_diff(-PI + 0.01, PI - 0.01) - 0.02).abs() < 1e-12);
    }
}
