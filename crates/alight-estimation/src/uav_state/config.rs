//! `[estimator.uav]`: the UAV state estimator's configuration (§7).

use serde::{Deserialize, Serialize};

/// Which UAV state the stack flies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum UavStateSource {
    /// §7's fusion of the flight controller's odometry, RTK and the rangefinder.
    #[default]
    Fused,
    /// The flight controller's odometry as it is (the naive stack), placed at the start.
    Fc,
    /// The simulator's truth (for comparison only; a vehicle has none).
    Truth,
}

impl UavStateSource {
    /// The key's value (`fused`, `fc`, `truth`).
    pub fn name(self) -> &'static str {
        match self {
            UavStateSource::Fused => "fused",
            UavStateSource::Fc => "fc",
            UavStateSource::Truth => "truth",
        }
    }
}

/// The estimator's configuration (defaults: the paper's sensors, see `docs/uav-estimation.md`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UavEstimatorConfig {
    /// What the stack flies on.
    pub source: UavStateSource,
    /// The RTK antenna's position from the centre of mass, body frame (FLU), m (the stack's
    /// belief).
    pub rtk_lever_arm_m: [f64; 3],
    /// How fast the flight controller's error may wander, random walk, m/√s (the process noise
    /// of Eq. 6's filter).
    pub offset_random_walk_m_per_sqrt_s: f64,
    /// The fastest the applied correction moves, m/s (smooth for SO(3) feedback, §7).
    pub slew_rate_mps: f64,
    /// The largest step of the applied correction in one update, m.
    pub slew_step_m: f64,
    /// Innovation gate, standard deviations.
    pub gate_sigma: f64,
    /// Measurements outside the gate in a row after which a source is switched off.
    pub anomaly_rejections: u32,
    /// How long a switched-off source stays off, s.
    pub anomaly_hold_s: f64,
    /// Rangefinder 1-σ, m.
    pub rangefinder_sigma_m: f64,
    /// Rangefinder mount below the centre of mass along −b3, m (the stack's belief).
    pub rangefinder_offset_m: f64,
    /// Largest step of the rangefinder's height against the estimate, m: a larger one is the
    /// roof (or an obstacle) and is rejected however uncertain the height is.
    pub rangefinder_max_jump_m: f64,
    /// The rangefinder is not used while the car's estimate is within this horizontal
    /// distance, m (it may read the roof).
    pub rangefinder_car_radius_m: f64,
    /// The detector's height: 1-σ as a fraction of the height (the ring's size error).
    pub vision_height_sigma: f64,
    /// … at least this, m.
    pub vision_height_min_sigma_m: f64,
    /// … a larger step against the estimate is an outlier, m.
    pub vision_height_max_jump_m: f64,
    /// … not used from higher than this, m (the ring too small to size).
    pub vision_height_max_m: f64,
    /// … only from a detection within this horizontal distance of the car's estimate, m.
    pub vision_car_radius_m: f64,
    /// Time constant of the velocity's complementary filter, s: slower than this the velocity
    /// is the estimated position's derivative, faster the flight controller's velocity.
    pub velocity_tau_s: f64,
    /// Travel between RTK fixes over which the compass offset is measured, m.
    pub yaw_baseline_m: f64,
    /// Gain of each compass-offset measurement (0–1).
    pub yaw_gain: f64,
}

impl Default for UavEstimatorConfig {
    fn default() -> Self {
        UavEstimatorConfig {
            source: UavStateSource::Fused,
            rtk_lever_arm_m: [0.0, 0.0, 0.25],
            offset_random_walk_m_per_sqrt_s: 0.1,
            slew_rate_mps: 0.5,
            slew_step_m: 0.01,
            gate_sigma: 5.0,
            anomaly_rejections: 10,
            anomaly_hold_s: 2.0,
            rangefinder_sigma_m: 0.04,
            rangefinder_offset_m: 0.1,
            rangefinder_max_jump_m: 0.5,
            rangefinder_car_radius_m: 4.0,
            vision_height_sigma: 0.04,
            vision_height_min_sigma_m: 0.03,
            vision_height_max_jump_m: 0.5,
            vision_height_max_m: 6.0,
            vision_car_radius_m: 1.5,
            velocity_tau_s: 1.0,
            yaw_baseline_m: 4.0,
            yaw_gain: 0.3,
        }
    }
}

impl UavEstimatorConfig {
    /// Every out-of-range value, each message naming its key under `prefix`.
    pub fn problems(&self, prefix: &str) -> Vec<String> {
        let mut out = Vec::new();
        let positive = [
            (
                "offset_random_walk_m_per_sqrt_s",
                self.offset_random_walk_m_per_sqrt_s,
            ),
            ("slew_rate_mps", self.slew_rate_mps),
            ("slew_step_m", self.slew_step_m),
            ("gate_sigma", self.gate_sigma),
            ("anomaly_hold_s", self.anomaly_hold_s),
            ("rangefinder_sigma_m", self.rangefinder_sigma_m),
            ("rangefinder_max_jump_m", self.rangefinder_max_jump_m),
            ("rangefinder_car_radius_m", self.rangefinder_car_radius_m),
            ("velocity_tau_s", self.velocity_tau_s),
            ("vision_height_sigma", self.vision_height_sigma),
            ("vision_height_min_sigma_m", self.vision_height_min_sigma_m),
            ("vision_height_max_jump_m", self.vision_height_max_jump_m),
            ("vision_height_max_m", self.vision_height_max_m),
            ("vision_car_radius_m", self.vision_car_radius_m),
            ("yaw_baseline_m", self.yaw_baseline_m),
        ];
        for (key, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                out.push(format!("{prefix}.{key} = {v}: must be finite and > 0"));
            }
        }
        if !(self.yaw_gain.is_finite() && (0.0..=1.0).contains(&self.yaw_gain)) {
            out.push(format!(
                "{prefix}.yaw_gain = {}: must be in [0, 1]",
                self.yaw_gain
            ));
        }
        if self.anomaly_rejections == 0 {
            out.push(format!("{prefix}.anomaly_rejections: must be ≥ 1"));
        }
        let finite = self.rtk_lever_arm_m.iter().all(|v| v.is_finite())
            && self.rangefinder_offset_m.is_finite();
        if !finite {
            out.push(format!(
                "{prefix}.rtk_lever_arm_m, rangefinder_offset_m: must be finite"
            ));
        }
        out
    }
}
