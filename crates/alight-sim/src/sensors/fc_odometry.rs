//! The flight controller's odometry (its EKF output, as a PixHawk publishes it; §7): good
//! locally, wrong over minutes.
//!
//! Its frame is the world's rotated by the compass offset about z, with its origin where the
//! UAV armed. In that frame the position carries a random-walk drift (metres over minutes) and
//! the barometric height its own; the velocity carries a separate slowly varying bias and
//! noise, so it does not integrate into the position (Eq. 7). The attitude carries the compass
//! offset in yaw, a small tilt bias and noise. Scripted EKF resets jump the position (and the
//! yaw) and increment the reset counter. Messages are published at `rate_hz` and arrive
//! `delay_ms` after the time they are valid for.

use crate::rng::{stream, Stream};
use crate::sensors::queue::DelayQueue;
use alight_msgs::{FcOdometry, Quat, Time, UavState, Vec3};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// A scripted EKF reset.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FcReset {
    /// When, s.
    pub at_s: f64,
    /// Jump of the reported position, m (the flight controller's frame).
    #[serde(default)]
    pub jump_m: [f64; 3],
    /// Jump of the compass offset, degrees.
    #[serde(default)]
    pub yaw_deg: f64,
}

/// `[fc_odometry]`: the flight controller's estimate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FcOdometryConfig {
    /// Publication rate, Hz.
    pub rate_hz: f64,
    /// Age of a message when it arrives, ms.
    pub delay_ms: f64,
    /// Horizontal position drift, random walk, m/√s (0.08: about 1 m in 3 minutes).
    pub position_drift_m_per_sqrt_s: f64,
    /// Barometric height drift, random walk, m/√s.
    pub baro_drift_m_per_sqrt_s: f64,
    /// A constant barometric height error from the start, m.
    pub baro_offset_m: f64,
    /// A steady barometric drift (weather, warming), m/s.
    pub baro_ramp_mps: f64,
    /// White noise on the position, m (1σ, each axis).
    pub position_noise_m: f64,
    /// Velocity bias, random walk, m/s/√s.
    pub velocity_bias_m_s_per_sqrt_s: f64,
    /// White noise on the velocity, m/s.
    pub velocity_noise_mps: f64,
    /// Compass offset: the frame's yaw against the world's, degrees.
    pub yaw_offset_deg: f64,
    /// Constant tilt bias (roll and pitch), degrees, drawn per trial within ± this.
    pub tilt_bias_deg: f64,
    /// White attitude noise, degrees.
    pub attitude_noise_deg: f64,
    /// White angular-rate noise, rad/s.
    pub rate_noise_rad_s: f64,
    /// Scripted EKF resets.
    pub resets: Vec<FcReset>,
}

impl Default for FcOdometryConfig {
    fn default() -> Self {
        FcOdometryConfig {
            rate_hz: 50.0,
            delay_ms: 20.0,
            position_drift_m_per_sqrt_s: 0.08,
            baro_drift_m_per_sqrt_s: 0.03,
            baro_offset_m: 0.0,
            baro_ramp_mps: 0.0,
            position_noise_m: 0.01,
            velocity_bias_m_s_per_sqrt_s: 0.01,
            velocity_noise_mps: 0.03,
            yaw_offset_deg: 3.0,
            tilt_bias_deg: 0.3,
            attitude_noise_deg: 0.1,
            rate_noise_rad_s: 0.005,
            resets: Vec::new(),
        }
    }
}

impl FcOdometryConfig {
    /// Every out-of-range value, each message naming its key.
    pub fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0 && self.rate_hz <= 1000.0) {
            out.push(format!(
                "fc_odometry.rate_hz = {}: must be in (0, 1000]",
                self.rate_hz
            ));
        }
        let non_negative = [
            ("delay_ms", self.delay_ms),
            (
                "position_drift_m_per_sqrt_s",
                self.position_drift_m_per_sqrt_s,
            ),
            ("baro_drift_m_per_sqrt_s", self.baro_drift_m_per_sqrt_s),
            ("position_noise_m", self.position_noise_m),
            (
                "velocity_bias_m_s_per_sqrt_s",
                self.velocity_bias_m_s_per_sqrt_s,
            ),
            ("velocity_noise_mps", self.velocity_noise_mps),
            ("tilt_bias_deg", self.tilt_bias_deg),
            ("attitude_noise_deg", self.attitude_noise_deg),
            ("rate_noise_rad_s", self.rate_noise_rad_s),
        ];
        for (key, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                out.push(format!("fc_odometry.{key} = {v}: must be finite and ≥ 0"));
            }
        }
        for (key, v) in [
            ("baro_offset_m", self.baro_offset_m),
            ("yaw_offset_deg", self.yaw_offset_deg),
        ] {
            if !v.is_finite() {
                out.push(format!("fc_odometry.{key} = {v}: must be finite"));
            }
        }
        for (i, r) in self.resets.iter().enumerate() {
            let valid = r.at_s.is_finite()
                && r.at_s >= 0.0
                && r.jump_m.iter().all(|v| v.is_finite())
                && r.yaw_deg.is_finite();
            if !valid {
                out.push(format!(
                    "fc_odometry.resets[{i}]: at_s ≥ 0 and finite jumps"
                ));
            }
        }
        out
    }
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// The flight controller's odometry stream.
#[derive(Debug, Clone)]
pub struct FcOdometrySim {
    config: FcOdometryConfig,
    rng: ChaCha8Rng,
    period: Time,
    delay: Time,
    next: Option<Time>,
    last: Time,
    origin: Vec3,
    drift: Vec3,
    velocity_bias: Vec3,
    yaw_offset: f64,
    tilt_bias: [f64; 2],
    reset_counter: u8,
    resets_done: usize,
    queue: DelayQueue<FcOdometry>,
}

impl FcOdometrySim {
    /// The stream of the trial `seed`.
    pub fn new(config: &FcOdometryConfig, seed: u64) -> Self {
        let mut rng = stream(seed, Stream::FcOdometry);
        let b = config.tilt_bias_deg.to_radians();
        let tilt_bias = [
            b * (2.0 * uniform(&mut rng) - 1.0),
            b * (2.0 * uniform(&mut rng) - 1.0),
        ];
        let empty = FcOdometry {
            t: Time::ZERO,
            p_fc: Vec3::zeros(),
            v_fc: Vec3::zeros(),
            q_fcb: Quat::identity(),
            omega_b: Vec3::zeros(),
            reset_counter: 0,
        };
        let mut resets = config.resets.clone();
        resets.sort_by(|a, b| a.at_s.total_cmp(&b.at_s));
        FcOdometrySim {
            config: FcOdometryConfig {
                resets,
                ..config.clone()
            },
            rng,
            period: Time::period_of_hz(config.rate_hz),
            delay: Time::from_secs_f64(config.delay_ms * 1e-3),
            next: None,
            last: Time::ZERO,
            origin: Vec3::zeros(),
            drift: Vec3::new(0.0, 0.0, config.baro_offset_m),
            velocity_bias: Vec3::zeros(),
            yaw_offset: config.yaw_offset_deg.to_radians(),
            tilt_bias,
            reset_counter: 0,
            resets_done: 0,
            queue: DelayQueue::new(64, empty),
        }
    }

    /// The world → flight-controller rotation (the compass offset about z).
    fn frame(&self) -> Quat {
        Quat::from_euler_angles(0.0, 0.0, self.yaw_offset)
    }

    /// Publish the messages due by `t` from the true state `truth` at `t` (called once per
    /// control period, in time order).
    pub fn sample(&mut self, t: Time, truth: &UavState) {
        let next = *self.next.get_or_insert_with(|| {
            self.origin = Vec3::new(truth.p_w.x, truth.p_w.y, 0.0);
            self.last = t;
            t
        });
        if t < next {
            return;
        }
        self.next = Some(next + self.period);
        let dt = (t - self.last).as_secs_f64().max(0.0);
        self.last = t;
        let c = &self.config;
        let sq = dt.sqrt();
        let (h, z) = (
            c.position_drift_m_per_sqrt_s * sq,
            c.baro_drift_m_per_sqrt_s * sq,
        );
        self.drift += Vec3::new(
            h * normal(&mut self.rng),
            h * normal(&mut self.rng),
            z * normal(&mut self.rng),
        );
        self.drift.z += c.baro_ramp_mps * dt;
        let vb = c.velocity_bias_m_s_per_sqrt_s * sq;
        self.velocity_bias += Vec3::new(
            vb * normal(&mut self.rng),
            vb * normal(&mut self.rng),
            vb * normal(&mut self.rng),
        );
        while let Some(r) = self.config.resets.get(self.resets_done) {
            if t.as_secs_f64() < r.at_s {
                break;
            }
            self.drift += Vec3::from(r.jump_m);
            self.yaw_offset += r.yaw_deg.to_radians();
            self.reset_counter = self.reset_counter.wrapping_add(1);
            self.resets_done += 1;
        }
        let c = &self.config;
        let frame = self.frame();
        let (pn, vn) = (c.position_noise_m, c.velocity_noise_mps);
        let noise3 = |rng: &mut ChaCha8Rng, s: f64| {
            Vec3::new(s * normal(rng), s * normal(rng), s * normal(rng))
        };
        let p_fc = frame * (truth.p_w - self.origin) + self.drift + noise3(&mut self.rng, pn);
        let v_fc = frame * truth.v_w + self.velocity_bias + noise3(&mut self.rng, vn);
        let an = c.attitude_noise_deg.to_radians();
        let err = Quat::from_euler_angles(
            self.tilt_bias[0] + an * normal(&mut self.rng),
            self.tilt_bias[1] + an * normal(&mut self.rng),
            an * normal(&mut self.rng),
        );
        let q_fcb = frame * truth.q_wb * err;
        let omega_b = truth.omega_b + noise3(&mut self.rng, c.rate_noise_rad_s);
        self.queue.push(
            t + self.delay,
            FcOdometry {
                t,
                p_fc,
                v_fc,
                q_fcb,
                omega_b,
                reset_counter: self.reset_counter,
            },
        );
    }

    /// The next message arrived by `now`.
    pub fn poll(&mut self, now: Time) -> Option<FcOdometry> {
        self.queue.pop(now)
    }

    /// The true compass offset now, rad (for evaluations).
    pub fn yaw_offset_rad(&self) -> f64 {
        self.yaw_offset
    }
}

fn uniform(rng: &mut ChaCha8Rng) -> f64 {
    use rand::Rng;
    rng.random::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fly(config: &FcOdometryConfig, seconds: i64) -> Vec<FcOdometry> {
        let mut fc = FcOdometrySim::new(config, 3);
        let mut out = Vec::new();
        for k in 0..=seconds * 100 {
            let t = Time::from_millis(10 * k);
            // Flying east at 2 m/s, 5 m up.
            let mut s = UavState::at_rest(Vec3::new(2.0 * t.as_secs_f64(), 0.0, 5.0));
            s.v_w = Vec3::new(2.0, 0.0, 0.0);
            fc.sample(t, &s);
            while let Some(m) = fc.poll(t) {
                out.push(m);
            }
        }
        out
    }

    #[test]
    fn it_publishes_at_its_rate_with_its_delay() {
        let msgs = fly(&FcOdometryConfig::default(), 10);
        // 50 Hz over 10 s, the last 20 ms still in flight.
        assert!((498..=501).contains(&msgs.len()), "{}", msgs.len());
        assert!(msgs
            .windows(2)
            .all(|w| (w[1].t - w[0].t) == Time::from_millis(20)));
    }

    #[test]
    fn its_position_drifts_and_its_velocity_does_not_integrate_into_it() {
        let c = FcOdometryConfig {
            yaw_offset_deg: 0.0,
            ..FcOdometryConfig::default()
        };
        let msgs = fly(&c, 180);
        let first = msgs[0];
        let last = msgs[msgs.len() - 1];
        let dt = (last.t - first.t).as_secs_f64();
        let truth = 2.0 * dt;
        let drift = (last.p_fc.x - first.p_fc.x - truth).abs() + (last.p_fc.y - first.p_fc.y).abs();
        assert!(drift > 0.05 && drift < 5.0, "drift {drift} m over 3 min");
        let integrated: f64 = msgs
            .windows(2)
            .map(|w| w[0].v_fc.x * (w[1].t - w[0].t).as_secs_f64())
            .sum();
        let gap = (integrated - (last.p_fc.x - first.p_fc.x)).abs();
        assert!(
            gap > 0.01,
            "Eq. 7 holds: the velocity integrates into the position ({gap} m)"
        );
    }

    #[test]
    fn the_compass_offset_rotates_its_frame_and_resets_are_counted() {
        let c = FcOdometryConfig {
            position_drift_m_per_sqrt_s: 0.0,
            velocity_bias_m_s_per_sqrt_s: 0.0,
            position_noise_m: 0.0,
            yaw_offset_deg: 10.0,
            resets: vec![FcReset {
                at_s: 5.0,
                jump_m: [1.0, 0.0, 0.0],
                yaw_deg: 0.0,
            }],
            ..FcOdometryConfig::default()
        };
        let msgs = fly(&c, 8);
        let m = msgs
            .iter()
            .find(|m| m.t == Time::from_secs_f64(4.0))
            .copied();
        let m = m.unwrap_or(msgs[0]);
        let heading = m.v_fc.y.atan2(m.v_fc.x).to_degrees();
        assert!((heading - 10.0).abs() < 2.0, "{heading}");
        assert_eq!(msgs[0].reset_counter, 0);
        assert_eq!(msgs[msgs.len() - 1].reset_counter, 1);
    }
}
