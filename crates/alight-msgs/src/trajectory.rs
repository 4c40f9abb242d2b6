//! Time-stamped trajectory with interpolation.

use crate::{Time, Vec3};

/// One sample of a trajectory: the translational state at a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectorySample {
    /// Time stamp.
    pub t: Time,
    /// Position, world frame, m.
    pub p_w: Vec3,
    /// Velocity, world frame, m/s.
    pub v_w: Vec3,
    /// Acceleration, world frame, m/s².
    pub a_w: Vec3,
    /// Heading, rad.
    pub heading: f64,
}

/// Why a trajectory could not be built.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TrajectoryError {
    /// No samples given.
    Empty,
    /// Time stamps must increase strictly; the sample at this index does not.
    NotIncreasing(usize),
}

impl std::fmt::Display for TrajectoryError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TrajectoryError::Empty => write!(f, "trajectory has no samples"),
            TrajectoryError::NotIncreasing(i) => {
                write!(f, "trajectory time stamps do not increase at sample {i}")
            }
        }
    }
}

impl std::error::Error for TrajectoryError {}

/// A time-stamped trajectory. Samples are stored once (allocation at construction only);
/// [`Trajectory::sample`] allocates nothing.
///
/// Between samples, position is interpolated by a cubic Hermite spline on (p, v), velocity and
/// acceleration linearly, heading linearly along the shorter arc. Outside the time span the end
/// samples are held.
#[derive(Debug, Clone)]
pub struct Trajectory {
    samples: Vec<TrajectorySample>,
    /// The common sample period when the samples are evenly spaced (then lookup is O(1)).
    uniform_period_ns: Option<i64>,
}

impl Trajectory {
    /// Build from samples with strictly increasing time stamps.
    pub fn new(samples: Vec<TrajectorySample>) -> Result<Self, TrajectoryError> {
        if samples.is_empty() {
            return Err(TrajectoryError::Empty);
        }
        if let Some(i) = samples.windows(2).position(|w| w[1].t <= w[0].t) {
            return Err(TrajectoryError::NotIncreasing(i + 1));
        }
        let first_gap = samples.get(1).map(|s| (s.t - samples[0].t).as_nanos());
        let uniform_period_ns = first_gap.filter(|&gap| {
            samples
                .windows(2)
                .all(|w| (w[1].t - w[0].t).as_nanos() == gap)
        });
        Ok(Trajectory {
            samples,
            uniform_period_ns,
        })
    }

    /// The stored samples.
    pub fn samples(&self) -> &[TrajectorySample] {
        &self.samples
    }

    /// Time of the first sample.
    pub fn start(&self) -> Time {
        self.samples[0].t
    }

    /// Time of the last sample.
    pub fn end(&self) -> Time {
        self.samples[self.samples.len() - 1].t
    }

    /// The interpolated state at `t`.
    pub fn sample(&self, t: Time) -> TrajectorySample {
        let n = self.samples.len();
        if t <= self.samples[0].t {
            return TrajectorySample {
                t,
                ..self.samples[0]
            };
        }
        if t >= self.samples[n - 1].t {
            return TrajectorySample {
                t,
                ..self.samples[n - 1]
            };
        }
        // First index with sample time > t; the interval is [i-1, i].
        let i = match self.uniform_period_ns {
            Some(period) => ((t - self.samples[0].t).as_nanos() / period) as usize + 1,
            None => self.samples.partition_point(|s| s.t <= t),
        };
        let (a, b) = (&self.samples[i - 1], &self.samples[i]);
        let h = (b.t - a.t).as_secs_f64();
        let s = (t - a.t).as_secs_f64() / h;
        let (s2, s3) = (s * s, s * s * s);
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        let p_w = a.p_w * h00 + a.v_w * (h10 * h) + b.p_w * h01 + b.v_w * (h11 * h);
        let dh = wrap_angle(b.heading - a.heading);
        TrajectorySample {
            t,
            p_w,
            v_w: a.v_w.lerp(&b.v_w, s),
            a_w: a.a_w.lerp(&b.a_w, s),
            heading: wrap_angle(a.heading + s * dh),
        }
    }
}

/// Wrap an angle to (−π, π].
fn wrap_angle(x: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let y = (x + std::f64::consts::PI).rem_euclid(two_pi) - std::f64::consts::PI;
    if y <= -std::f64::consts::PI {
        y + two_pi
    } else {
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn ballistic(t: f64) -> TrajectorySample {
        // Constant acceleration: cubic Hermite interpolation is exact for quadratics.
        let a = Vec3::new(0.5, -1.0, 0.2);
        let v0 = Vec3::new(2.0, 1.0, 0.0);
        TrajectorySample {
            t: Time::from_secs_f64(t),
            p_w: v0 * t + a * (0.5 * t * t),
            v_w: v0 + a * t,
            a_w: a,
            heading: 3.0,
        }
    }

    #[test]
    fn hermite_interpolation_is_exact_on_constant_acceleration() {
        let traj =
            Trajectory::new((0..20).map(|k| ballistic(k as f64 * 0.1)).collect()).expect("valid");
        for k in 0..190 {
            let t = k as f64 * 0.01 + 0.003;
            let s = traj.sample(Time::from_secs_f64(t));
            let e = ballistic(t);
            assert_relative_eq!(s.p_w, e.p_w, epsilon = 1e-9);
            assert_relative_eq!(s.v_w, e.v_w, epsilon = 1e-9);
        }
    }

    #[test]
    fn uneven_spacing_uses_the_search_path_and_agrees() {
        let times = [0.0, 0.05, 0.3, 0.31, 0.9, 1.4, 2.0];
        let traj = Trajectory::new(times.iter().map(|&t| ballistic(t)).collect()).expect("valid");
        for k in 0..200 {
            let t = k as f64 * 0.01;
            assert_relative_eq!(
                traj.sample(Time::from_secs_f64(t)).p_w,
                ballistic(t).p_w,
                epsilon = 1e-9
            );
        }
    }

    #[test]
    fn holds_ends_and_rejects_bad_input() {
        let traj = Trajectory::new(vec![ballistic(1.0), ballistic(2.0)]).expect("valid");
        assert_eq!(traj.sample(Time::ZERO).p_w, ballistic(1.0).p_w);
        assert_eq!(
            traj.sample(Time::from_secs_f64(5.0)).p_w,
            ballistic(2.0).p_w
        );
        assert_eq!(Trajectory::new(vec![]).unwrap_err(), TrajectoryError::Empty);
        assert_eq!(
            Trajectory::new(vec![ballistic(1.0), ballistic(1.0)]).unwrap_err(),
            TrajectoryError::NotIncreasing(1)
        );
    }

    #[test]
    fn heading_interpolates_across_the_cut() {
        let mut a = ballistic(0.0);
        let mut b = ballistic(1.0);
        a.heading = 3.1;
        b.heading = -3.1;
        let traj = Trajectory::new(vec![a, b]).expect("valid");
        let h = traj.sample(Time::from_secs_f64(0.5)).heading;
        assert!(h.abs() > 3.1, "went the short way round: {h}");
    }
}
