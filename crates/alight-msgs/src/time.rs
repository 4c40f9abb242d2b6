//! Time as integer nanoseconds.

use serde::{Deserialize, Serialize};
use std::ops::{Add, Sub};

/// A point in time (or a duration) in integer nanoseconds since the start of a run.
///
/// Policy: every scheduler decision compares `Time`s, never floats, so rates such as 1 kHz, 100 Hz
/// and 30 Hz line up exactly. Conversion to seconds happens only where a `dt` enters the math.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize,
)]
pub struct Time(pub i64);

impl Time {
    /// Time zero.
    pub const ZERO: Time = Time(0);

    /// From integer nanoseconds.
    pub const fn from_nanos(ns: i64) -> Self {
        Time(ns)
    }

    /// From integer milliseconds.
    pub const fn from_millis(ms: i64) -> Self {
        Time(ms * 1_000_000)
    }

    /// From seconds, rounded to the nearest nanosecond.
    pub fn from_secs_f64(s: f64) -> Self {
        Time((s * 1e9).round() as i64)
    }

    /// The period of a rate in hertz, rounded to the nearest nanosecond.
    pub fn period_of_hz(hz: f64) -> Self {
        Time((1e9 / hz).round() as i64)
    }

    /// Nanoseconds.
    pub const fn as_nanos(self) -> i64 {
        self.0
    }

    /// Seconds as f64.
    pub fn as_secs_f64(self) -> f64 {
        self.0 as f64 / 1e9
    }
}

impl Add for Time {
    type Output = Time;
    fn add(self, rhs: Time) -> Time {
        Time(self.0 + rhs.0)
    }
}

impl Sub for Time {
    type Output = Time;
    fn sub(self, rhs: Time) -> Time {
        Time(self.0 - rhs.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_line_up_exactly() {
        let physics = Time::period_of_hz(1000.0);
        let control = Time::period_of_hz(100.0);
        assert_eq!(Time(physics.0 * 10), control);
        assert_eq!(Time::from_secs_f64(1.5).as_nanos(), 1_500_000_000);
        assert_eq!(
            (Time::from_millis(30) - Time::from_millis(10)).as_secs_f64(),
            0.02
        );
    }
}
