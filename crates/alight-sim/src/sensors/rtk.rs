//! The RTK GPS receiver (§7): the antenna's position at 5–20 Hz, 20–100 ms late, with a fix type
//! that says how good it is (MAVLink's `GPS_FIX_TYPE`).
//!
//! RTK fixed is centimetre-level white noise; RTK float and the 3-D fix have decimetre- and
//! metre-level errors that wander (first-order Gauss–Markov, 20 s correlation). Outages, scripted
//! and random, drop the fix to `outage_fix` (default: no fix); `float_only` never reaches a fixed
//! solution. The antenna sits `lever_arm_m` from the centre of mass (body frame).

use crate::rng::{stream, Stream};
use crate::sensors::queue::DelayQueue;
use alight_msgs::{GnssFix, GpsFixType, Time, UavState, Vec3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// `[rtk]`: the RTK receiver.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RtkConfig {
    /// Fix rate, Hz (5–20 on the paper's receiver).
    pub rate_hz: f64,
    /// Age of a fix when it arrives, ms.
    pub latency_ms: f64,
    /// Antenna position from the centre of mass, body frame (FLU), m.
    pub lever_arm_m: [f64; 3],
    /// Never reach RTK fixed: the best solution is RTK float.
    pub float_only: bool,
    /// Scripted outages, `[start_s, end_s]` each.
    pub outages: Vec<[f64; 2]>,
    /// Mean time between random outages, s (0: none).
    pub random_outage_interval_s: f64,
    /// Mean length of a random outage, s.
    pub random_outage_length_s: f64,
    /// The fix type during an outage (MAVLink number: 1 no fix, 3 3-D fix, 5 RTK float).
    pub outage_fix: u8,
    /// RTK fixed 1-σ, horizontal and vertical, m.
    pub fixed_sigma_m: [f64; 2],
    /// RTK float 1-σ, horizontal and vertical, m.
    pub float_sigma_m: [f64; 2],
    /// 3-D fix 1-σ, horizontal and vertical, m.
    pub fix3d_sigma_m: [f64; 2],
}

impl Default for RtkConfig {
    fn default() -> Self {
        RtkConfig {
            rate_hz: 10.0,
            latency_ms: 50.0,
            lever_arm_m: [0.0, 0.0, 0.25],
            float_only: false,
            outages: Vec::new(),
            random_outage_interval_s: 0.0,
            random_outage_length_s: 10.0,
            outage_fix: GpsFixType::NoFix as u8,
            fixed_sigma_m: [0.015, 0.025],
            float_sigma_m: [0.2, 0.35],
            fix3d_sigma_m: [1.2, 2.5],
        }
    }
}

impl RtkConfig {
    /// Every out-of-range value, each message naming its key.
    pub fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0 && self.rate_hz <= 100.0) {
            out.push(format!(
                "rtk.rate_hz = {}: must be in (0, 100]",
                self.rate_hz
            ));
        }
        if !(self.latency_ms.is_finite() && (0.0..=2000.0).contains(&self.latency_ms)) {
            out.push(format!(
                "rtk.latency_ms = {}: must be in [0, 2000]",
                self.latency_ms
            ));
        }
        if !self
            .lever_arm_m
            .iter()
            .all(|v| v.is_finite() && v.abs() < 5.0)
        {
            out.push("rtk.lever_arm_m: must be finite and within 5 m".to_string());
        }
        alight_msgs::check::windows("rtk.outages", &self.outages, &mut out);
        for (key, v) in [
            ("random_outage_interval_s", self.random_outage_interval_s),
            ("random_outage_length_s", self.random_outage_length_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                out.push(format!("rtk.{key} = {v}: must be finite and ≥ 0"));
            }
        }
        if GpsFixType::from_u8(self.outage_fix).is_none()
            || self.outage_fix == GpsFixType::RtkFixed as u8
        {
            out.push(format!(
                "rtk.outage_fix = {}: must be a GPS_FIX_TYPE below 6 (RTK fixed)",
                self.outage_fix
            ));
        }
        for (key, s) in [
            ("fixed_sigma_m", self.fixed_sigma_m),
            ("float_sigma_m", self.float_sigma_m),
            ("fix3d_sigma_m", self.fix3d_sigma_m),
        ] {
            if !s.iter().all(|v| v.is_finite() && *v >= 0.0) {
                out.push(format!("rtk.{key}: must be finite and ≥ 0"));
            }
        }
        out
    }
}

/// Correlation time of the float and 3-D errors, s.
const WANDER_TAU_S: f64 = 20.0;

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// The receiver's stream of fixes.
#[derive(Debug, Clone)]
pub struct RtkSim {
    config: RtkConfig,
    rng: ChaCha8Rng,
    period: Time,
    latency: Time,
    next: Time,
    last: Option<Time>,
    wander: Vec3,
    random_outage: Option<(f64, f64)>,
    queue: DelayQueue<GnssFix>,
}

impl RtkSim {
    /// The stream of the trial `seed`.
    pub fn new(config: &RtkConfig, seed: u64) -> Self {
        let empty = GnssFix {
            t: Time::ZERO,
            p_w: Vec3::zeros(),
            fix: GpsFixType::NoFix,
            sigma_m: [0.0; 2],
        };
        let mut sim = RtkSim {
            config: config.clone(),
            rng: stream(seed, Stream::Rtk),
            period: Time::period_of_hz(config.rate_hz),
            latency: Time::from_secs_f64(config.latency_ms * 1e-3),
            next: Time::ZERO,
            last: None,
            wander: Vec3::zeros(),
            random_outage: None,
            queue: DelayQueue::new(64, empty),
        };
        sim.random_outage = sim.draw_outage(0.0);
        sim
    }

    fn draw_outage(&mut self, after_s: f64) -> Option<(f64, f64)> {
        let c = &self.config;
        if c.random_outage_interval_s <= 0.0 {
            return None;
        }
        let u: f64 = self.rng.random::<f64>().max(1e-12);
        let start = after_s - c.random_outage_interval_s * u.ln();
        let v: f64 = self.rng.random::<f64>().max(1e-12);
        Some((start, start - c.random_outage_length_s * v.ln()))
    }

    /// The fix type the receiver has at `t_s`.
    pub fn fix_type_at(&self, t_s: f64) -> GpsFixType {
        let c = &self.config;
        let scripted = c.outages.iter().any(|[a, b]| t_s >= *a && t_s < *b);
        let random = self.random_outage.is_some_and(|(a, b)| t_s >= a && t_s < b);
        if scripted || random {
            GpsFixType::from_u8(c.outage_fix).unwrap_or(GpsFixType::NoFix)
        } else if c.float_only {
            GpsFixType::RtkFloat
        } else {
            GpsFixType::RtkFixed
        }
    }

    /// Take the fixes due by `t` from the true state at `t` (once per control period, in order).
    pub fn sample(&mut self, t: Time, truth: &UavState) {
        if t < self.next {
            return;
        }
        self.next = t + self.period;
        let dt = self.last.map_or(0.0, |l| (t - l).as_secs_f64());
        self.last = Some(t);
        let t_s = t.as_secs_f64();
        if let Some((_, end)) = self.random_outage {
            if t_s >= end {
                self.random_outage = self.draw_outage(end);
            }
        }
        let fix = self.fix_type_at(t_s);
        let c = &self.config;
        let sigma = match fix {
            GpsFixType::RtkFixed => c.fixed_sigma_m,
            GpsFixType::RtkFloat => c.float_sigma_m,
            _ => c.fix3d_sigma_m,
        };
        // The wandering error of float and 3-D solutions (unit variance, scaled by σ below).
        let a = (-dt / WANDER_TAU_S).exp();
        let b = (1.0 - a * a).sqrt();
        self.wander = self.wander * a
            + Vec3::new(
                normal(&mut self.rng),
                normal(&mut self.rng),
                normal(&mut self.rng),
            ) * b;
        let white = Vec3::new(
            normal(&mut self.rng),
            normal(&mut self.rng),
            normal(&mut self.rng),
        );
        let e = if fix == GpsFixType::RtkFixed {
            white
        } else {
            (self.wander + white * 0.3) / 1.044
        };
        let error = Vec3::new(e.x * sigma[0], e.y * sigma[0], e.z * sigma[1]);
        let antenna = truth.p_w + truth.q_wb * Vec3::from(c.lever_arm_m);
        let has = fix.has_position();
        self.queue.push(
            t + self.latency,
            GnssFix {
                t,
                p_w: if has { antenna + error } else { Vec3::zeros() },
                fix,
                sigma_m: if has { sigma } else { [f64::INFINITY; 2] },
            },
        );
    }

    /// The next fix arrived by `now`.
    pub fn poll(&mut self, now: Time) -> Option<GnssFix> {
        self.queue.pop(now)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(config: &RtkConfig, seconds: i64) -> Vec<(Time, GnssFix)> {
        let mut rtk = RtkSim::new(config, 5);
        let mut out = Vec::new();
        for k in 0..=seconds * 100 {
            let t = Time::from_millis(10 * k);
            rtk.sample(t, &UavState::at_rest(Vec3::new(1.0, 2.0, 3.0)));
            while let Some(f) = rtk.poll(t) {
                out.push((t, f));
            }
        }
        out
    }

    #[test]
    fn fixes_come_at_the_rate_late_by_the_latency_and_centimetre_close() {
        let fixes = run(&RtkConfig::default(), 20);
        assert!((199..=201).contains(&fixes.len()), "{}", fixes.len());
        for (arrived, f) in &fixes {
            assert_eq!(*arrived - f.t, Time::from_millis(50));
            assert_eq!(f.fix, GpsFixType::RtkFixed);
            let antenna = Vec3::new(1.0, 2.0, 3.25);
            assert!((f.p_w - antenna).norm() < 0.15, "{:?}", f.p_w);
        }
    }

    #[test]
    fn outages_and_float_degrade_the_fix() {
        let c = RtkConfig {
            outages: vec![[5.0, 8.0]],
            ..RtkConfig::default()
        };
        let fixes = run(&c, 12);
        let lost = fixes
            .iter()
            .filter(|(_, f)| f.fix == GpsFixType::NoFix)
            .count();
        assert!((29..=31).contains(&lost), "{lost}");
        let float = run(
            &RtkConfig {
                float_only: true,
                ..RtkConfig::default()
            },
            60,
        );
        assert!(float.iter().all(|(_, f)| f.fix == GpsFixType::RtkFloat));
        let rms = (float
            .iter()
            .map(|(_, f)| (f.p_w.x - 1.0).powi(2))
            .sum::<f64>()
            / float.len() as f64)
            .sqrt();
        assert!(rms > 0.03 && rms < 0.6, "float RMS {rms}");
        let random = RtkConfig {
            random_outage_interval_s: 20.0,
            random_outage_length_s: 5.0,
            ..RtkConfig::default()
        };
        let fixes = run(&random, 200);
        let lost = fixes
            .iter()
            .filter(|(_, f)| f.fix != GpsFixType::RtkFixed)
            .count();
        assert!(lost > 50 && lost < 1500, "{lost} of {}", fixes.len());
    }
}
