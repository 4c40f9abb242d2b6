//! Wind: a mean vector plus gusts.
//!
//! Gusts are three first-order Gauss–Markov processes (the first-order form of the Dryden
//! spectrum): g_{k+1} = φ g_k + σ √(1 − φ²) n_k with φ = exp(−dt/τ), n_k ~ N(0, 1), started from
//! the stationary distribution. The vertical gust has σ scaled by `vertical_gust_ratio`.

use crate::rng::{stream, Stream};
use alight_msgs::Vec3;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// Wind parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WindConfig {
    /// Mean wind speed, m/s.
    pub mean_speed_mps: f64,
    /// Direction the mean wind blows toward, degrees counter-clockwise from east (ENU).
    pub toward_deg: f64,
    /// Standard deviation of each horizontal gust component, m/s.
    pub gust_std_mps: f64,
    /// Correlation time of the gusts, s.
    pub gust_time_constant_s: f64,
    /// Vertical gust σ over horizontal σ.
    pub vertical_gust_ratio: f64,
}

impl Default for WindConfig {
    fn default() -> Self {
        WindConfig {
            mean_speed_mps: 0.0,
            toward_deg: 0.0,
            gust_std_mps: 0.0,
            gust_time_constant_s: 2.0,
            vertical_gust_ratio: 0.3,
        }
    }
}

impl WindConfig {
    /// Problems with the values, each naming its key.
    pub fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        if !(0.0..=30.0).contains(&self.mean_speed_mps) {
            out.push(format!(
                "wind.mean_speed_mps must be in [0, 30], got {}",
                self.mean_speed_mps
            ));
        }
        if !(0.0..=10.0).contains(&self.gust_std_mps) {
            out.push(format!(
                "wind.gust_std_mps must be in [0, 10], got {}",
                self.gust_std_mps
            ));
        }
        if !(self.gust_time_constant_s > 0.0 && self.gust_time_constant_s.is_finite()) {
            out.push(format!(
                "wind.gust_time_constant_s must be > 0, got {}",
                self.gust_time_constant_s
            ));
        }
        if !(0.0..=1.0).contains(&self.vertical_gust_ratio) {
            out.push(format!(
                "wind.vertical_gust_ratio must be in [0, 1], got {}",
                self.vertical_gust_ratio
            ));
        }
        if !self.toward_deg.is_finite() {
            out.push("wind.toward_deg must be finite".to_string());
        }
        out
    }
}

/// The wind field (uniform in space).
#[derive(Debug, Clone)]
pub struct Wind {
    mean: Vec3,
    gust: Vec3,
    sigma: Vec3,
    phi: f64,
    drive: f64,
    rng: ChaCha8Rng,
}

impl Wind {
    /// Wind for the trial `seed`, to be stepped every `dt` seconds.
    pub fn new(config: &WindConfig, seed: u64, dt: f64) -> Self {
        let dir = config.toward_deg.to_radians();
        let mean = Vec3::new(dir.cos(), dir.sin(), 0.0) * config.mean_speed_mps;
        let s = config.gust_std_mps;
        let sigma = Vec3::new(s, s, s * config.vertical_gust_ratio);
        let phi = (-dt / config.gust_time_constant_s).exp();
        let mut rng = stream(seed, Stream::Wind);
        let gust = Vec3::from_fn(|i, _| sigma[i] * normal(&mut rng));
        Wind {
            mean,
            gust,
            sigma,
            phi,
            drive: (1.0 - phi * phi).sqrt(),
            rng,
        }
    }

    /// The current wind velocity, world frame, m/s.
    pub fn velocity(&self) -> Vec3 {
        self.mean + self.gust
    }

    /// Advance the gusts by one step.
    pub fn step(&mut self) {
        for i in 0..3 {
            let n = normal(&mut self.rng);
            self.gust[i] = self.phi * self.gust[i] + self.sigma[i] * self.drive * n;
        }
    }
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gusts_have_the_configured_statistics_and_are_seeded() {
        let cfg = WindConfig {
            mean_speed_mps: 8.0,
            toward_deg: 90.0,
            gust_std_mps: 1.5,
            ..WindConfig::default()
        };
        let mut w = Wind::new(&cfg, 7, 0.01);
        let (mut sum, mut sum2, n) = (Vec3::zeros(), 0.0, 200_000);
        for _ in 0..n {
            w.step();
            let v = w.velocity();
            sum += v;
            sum2 += (v.x) * (v.x);
        }
        let mean = sum / n as f64;
        assert!((mean.y - 8.0).abs() < 0.3 && mean.x.abs() < 0.3, "{mean:?}");
        let std_x = (sum2 / n as f64 - mean.x * mean.x).sqrt();
        assert!((std_x - 1.5).abs() < 0.3, "σ = {std_x}");
        let a = Wind::new(&cfg, 7, 0.01).velocity();
        let b = Wind::new(&cfg, 7, 0.01).velocity();
        let c = Wind::new(&cfg, 8, 0.01).velocity();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}
