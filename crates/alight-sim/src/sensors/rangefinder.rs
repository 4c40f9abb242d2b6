//! The rangefinder: a down-facing time-of-flight laser along −b3 (TeraRanger One-like) that
//! reads the roof when the car is below.
//!
//! - **Range limits.** No reading below `min_range_m` (0.2 m) or beyond `max_range_m`: 14 m
//!   indoors, 5–6 m in sunlight, so the outdoor default is 6 m. A reading out of range is
//!   `None`, as a sensor that says "no valid distance"; the stack cannot tell too close from too
//!   far by the reading alone.
//! - **Beam.** The beam is a cone of `beam_deg` (3°) full angle: the reading is the mean of the
//!   distances along the axis and along six rays on the cone's edge, so at the roof's edge it
//!   averages roof and ground, as a real time-of-flight return does. Rays without a return
//!   (tilted far past the horizon) are left out; without any, no reading.
//! - **Tilt.** The beam follows the body: tilted, it reads a longer, slanted distance.
//! - **Noise and dropouts.** Gaussian noise of `noise_std_m` (the data sheet's ±4 cm taken as
//!   2 σ) and a reading lost with probability `dropout_probability`, on its own seeded stream.
//! - **Blocked.** Inside a `blocked` window (`[start_s, end_s]`, scripted) the beam ends on an
//!   obstruction: the sensor reads `blocked_range_m` (if within its limits) whatever is below.
//!
//! Draw order per reading (fixed, so a trial is a pure function of its seed): one uniform for
//! the dropout, one normal for the noise.

use crate::contact::{over_roof, ContactConfig};
use crate::rng::{stream, Stream};
use alight_msgs::{check, CarState, Time, UavState, Vec3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// `[rangefinder]`: the down-facing laser.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RangefinderConfig {
    /// Shortest range with a valid reading, m.
    pub min_range_m: f64,
    /// Longest range with a valid reading, m (14 indoors, 5–6 in sunlight).
    pub max_range_m: f64,
    /// Mounting point below the centre of mass along −b3, m.
    pub offset_m: f64,
    /// Full angle of the beam's cone, degrees.
    pub beam_deg: f64,
    /// Reading noise, 1-σ, m.
    pub noise_std_m: f64,
    /// Probability that a reading is lost.
    pub dropout_probability: f64,
    /// Scripted windows `[start_s, end_s]` in which the beam ends on an obstruction.
    pub blocked: Vec<[f64; 2]>,
    /// What the sensor reads while blocked, m (no reading if outside its limits).
    pub blocked_range_m: f64,
}

impl Default for RangefinderConfig {
    fn default() -> Self {
        RangefinderConfig {
            min_range_m: 0.2,
            max_range_m: 6.0,
            offset_m: 0.1,
            beam_deg: 3.0,
            noise_std_m: 0.02,
            dropout_probability: 0.005,
            blocked: Vec::new(),
            blocked_range_m: 0.0,
        }
    }
}

impl RangefinderConfig {
    /// Every out-of-range value, each message naming its key.
    pub fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        let limits_ok = self.min_range_m.is_finite()
            && self.min_range_m >= 0.0
            && self.max_range_m.is_finite()
            && self.max_range_m > self.min_range_m
            && self.max_range_m <= 1000.0;
        if !limits_ok {
            out.push(format!(
                "rangefinder.min_range_m = {}, max_range_m = {}: need 0 ≤ min < max ≤ 1000",
                self.min_range_m, self.max_range_m
            ));
        }
        if !(self.offset_m.is_finite() && (0.0..=5.0).contains(&self.offset_m)) {
            out.push(format!(
                "rangefinder.offset_m = {}: must be in [0, 5]",
                self.offset_m
            ));
        }
        if !(self.beam_deg.is_finite() && (0.0..=60.0).contains(&self.beam_deg)) {
            out.push(format!(
                "rangefinder.beam_deg = {}: must be in [0, 60]",
                self.beam_deg
            ));
        }
        if !(self.noise_std_m.is_finite() && self.noise_std_m >= 0.0) {
            out.push(format!(
                "rangefinder.noise_std_m = {}: must be finite and ≥ 0",
                self.noise_std_m
            ));
        }
        if !(0.0..=1.0).contains(&self.dropout_probability) {
            out.push(format!(
                "rangefinder.dropout_probability = {}: must be in [0, 1]",
                self.dropout_probability
            ));
        }
        if !self.blocked_range_m.is_finite() {
            out.push(format!(
                "rangefinder.blocked_range_m = {}: must be finite",
                self.blocked_range_m
            ));
        }
        check::windows("rangefinder.blocked", &self.blocked, &mut out);
        out
    }

    fn blocked_at(&self, t_s: f64) -> bool {
        self.blocked.iter().any(|w| (w[0]..=w[1]).contains(&t_s))
    }
}

/// Rays of the beam: the axis and six on the cone's edge.
const BEAM_RAYS: usize = 7;

/// The distance along `dir` from `origin` to the roof or the ground, if it comes down.
fn ray_distance(contact: &ContactConfig, car: &CarState, origin: &Vec3, dir: &Vec3) -> Option<f64> {
    if dir.z > -0.2 {
        return None; // within ≈ 12° of the horizon: no return
    }
    let roof_z = car.p_w.z;
    if origin.z > roof_z {
        let t = (origin.z - roof_z) / -dir.z;
        if over_roof(contact, car, &(origin + dir * t)) {
            return Some(t);
        }
    }
    let t = origin.z / -dir.z;
    (t >= 0.0).then_some(t)
}

/// The noise-free distance the beam reads from `uav` (the mean over its rays; module docs),
/// before the range limits.
pub fn beam_distance(
    config: &RangefinderConfig,
    contact: &ContactConfig,
    uav: &UavState,
    car: &CarState,
) -> Option<f64> {
    let down = -(uav.q_wb * Vec3::z());
    let origin = uav.p_w + down * config.offset_m;
    let half = 0.5 * config.beam_deg.to_radians();
    let (x_b, y_b) = (uav.q_wb * Vec3::x(), uav.q_wb * Vec3::y());
    let (mut sum, mut n) = (0.0, 0u32);
    for i in 0..BEAM_RAYS {
        let dir = if i == 0 {
            down
        } else {
            let a = std::f64::consts::TAU * (i - 1) as f64 / (BEAM_RAYS - 1) as f64;
            let side = x_b * a.cos() + y_b * a.sin();
            down * half.cos() + side * half.sin()
        };
        if let Some(d) = ray_distance(contact, car, &origin, &dir) {
            sum += d;
            n += 1;
        }
    }
    (n > 0).then(|| sum / f64::from(n))
}

/// The simulated rangefinder (module docs): its configuration and its random stream.
#[derive(Debug, Clone)]
pub struct RangefinderSim {
    config: RangefinderConfig,
    rng: ChaCha8Rng,
}

impl RangefinderSim {
    /// The rangefinder of `config` for the trial `seed`.
    pub fn new(config: &RangefinderConfig, seed: u64) -> Self {
        RangefinderSim {
            config: config.clone(),
            rng: stream(seed, Stream::Rangefinder),
        }
    }

    /// Its configuration.
    pub fn config(&self) -> &RangefinderConfig {
        &self.config
    }

    /// One reading at `t` from `uav` with the car at `car` (module docs for the draw order).
    pub fn read(
        &mut self,
        t: Time,
        contact: &ContactConfig,
        uav: &UavState,
        car: &CarState,
    ) -> Option<f64> {
        let c = &self.config;
        let lost = self.rng.random::<f64>() < c.dropout_probability;
        let noise: f64 = StandardNormal.sample(&mut self.rng);
        let distance = if c.blocked_at(t.as_secs_f64()) {
            Some(c.blocked_range_m)
        } else {
            beam_distance(c, contact, uav, car).map(|d| d + c.noise_std_m * noise)
        };
        distance.filter(|d| !lost && (c.min_range_m..=c.max_range_m).contains(d))
    }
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

    fn exact() -> RangefinderConfig {
        RangefinderConfig {
            noise_std_m: 0.0,
            dropout_probability: 0.0,
            ..RangefinderConfig::default()
        }
    }

    #[test]
    fn the_beam_sees_the_roof_or_the_ground() {
        let (c, ct) = (car(), ContactConfig::default());
        let mut rf = RangefinderSim::new(&exact(), 1);
        let above = UavState::at_rest(Vec3::new(10.5, 0.3, 4.1));
        let r = rf.read(Time::ZERO, &ct, &above, &c).unwrap();
        // The cone's edge rays are 1/cos(1.5°) longer than the axis.
        assert!((r - 2.5).abs() < 2e-3, "{r}");
        let beside = UavState::at_rest(Vec3::new(10.0, 3.0, 4.1));
        assert!((rf.read(Time::ZERO, &ct, &beside, &c).unwrap() - 4.0).abs() < 2e-3);
        let mut tilted = beside;
        tilted.q_wb = Quat::from_euler_angles(1.4, 0.0, 0.0);
        assert!(rf.read(Time::ZERO, &ct, &tilted, &c).is_none());
        // Tilted by 20°, the slant range is longer by 1/cos.
        tilted.q_wb = Quat::from_euler_angles(20f64.to_radians(), 0.0, 0.0);
        let slant = rf.read(Time::ZERO, &ct, &tilted, &c).unwrap();
        assert!(
            (slant - 4.0 / 20f64.to_radians().cos()).abs() < 0.01,
            "{slant}"
        );
    }

    #[test]
    fn range_limits_drop_readings_too_close_or_too_far() {
        let (c, ct) = (car(), ContactConfig::default());
        let mut rf = RangefinderSim::new(&exact(), 1);
        // Legs (0.2 m) on the roof: the sensor (0.1 m below the centre) is 0.1 m from it.
        let landed = UavState::at_rest(Vec3::new(10.0, 0.0, 1.7));
        assert!(rf.read(Time::ZERO, &ct, &landed, &c).is_none());
        // 7 m up beside the car: beyond the outdoor 6 m.
        let high = UavState::at_rest(Vec3::new(0.0, 10.0, 7.1));
        assert!(rf.read(Time::ZERO, &ct, &high, &c).is_none());
        let mut indoor = RangefinderSim::new(
            &RangefinderConfig {
                max_range_m: 14.0,
                ..exact()
            },
            1,
        );
        assert!((indoor.read(Time::ZERO, &ct, &high, &c).unwrap() - 7.0).abs() < 0.01);
    }

    #[test]
    fn at_the_roof_edge_the_beam_averages_roof_and_ground() {
        let (c, ct) = (car(), ContactConfig::default());
        let mut rf = RangefinderSim::new(&exact(), 1);
        // 4.1 m up over the car's side edge (y = 0.95): half the cone on the roof.
        let edge = UavState::at_rest(Vec3::new(10.0, 0.95, 4.1));
        let r = rf.read(Time::ZERO, &ct, &edge, &c).unwrap();
        assert!(r > 2.6 && r < 3.9, "{r}");
    }

    #[test]
    fn blocked_windows_and_noise() {
        let (c, ct) = (car(), ContactConfig::default());
        let config = RangefinderConfig {
            blocked: vec![[1.0, 2.0]],
            blocked_range_m: 0.3,
            dropout_probability: 0.0,
            ..RangefinderConfig::default()
        };
        let mut rf = RangefinderSim::new(&config, 7);
        let beside = UavState::at_rest(Vec3::new(10.0, 3.0, 4.1));
        assert_eq!(
            rf.read(Time::from_secs_f64(1.5), &ct, &beside, &c),
            Some(0.3)
        );
        let readings: Vec<f64> = (0..2000)
            .filter_map(|_| rf.read(Time::from_secs_f64(3.0), &ct, &beside, &c))
            .collect();
        let mean = readings.iter().sum::<f64>() / readings.len() as f64;
        let var = readings.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / readings.len() as f64;
        assert!((mean - 4.0).abs() < 0.005, "{mean}");
        assert!((var.sqrt() - 0.02).abs() < 0.003, "{}", var.sqrt());
    }

    #[test]
    fn dropouts_lose_about_their_share() {
        let (c, ct) = (car(), ContactConfig::default());
        let config = RangefinderConfig {
            dropout_probability: 0.2,
            ..RangefinderConfig::default()
        };
        let mut rf = RangefinderSim::new(&config, 3);
        let beside = UavState::at_rest(Vec3::new(10.0, 3.0, 4.1));
        let lost = (0..5000)
            .filter(|_| rf.read(Time::ZERO, &ct, &beside, &c).is_none())
            .count();
        assert!((800..1200).contains(&lost), "{lost}");
    }

    #[test]
    fn bad_values_name_their_key() {
        let bad = RangefinderConfig {
            min_range_m: 7.0,
            beam_deg: -1.0,
            dropout_probability: 2.0,
            blocked: vec![[3.0, 1.0]],
            ..RangefinderConfig::default()
        };
        let p = bad.problems().join("\n");
        for key in [
            "min_range_m",
            "beam_deg",
            "dropout_probability",
            "rangefinder.blocked",
        ] {
            assert!(p.contains(key), "{key} in {p}");
        }
        assert!(RangefinderConfig::default().problems().is_empty());
    }
}
