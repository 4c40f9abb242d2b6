//! Mission parameters: every threshold of the state machine (§5) and the search strategy.

use alight_msgs::check;
use serde::{Deserialize, Serialize};

/// How the UAV finds the car.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SearchStrategy {
    /// The paper's: take off, fly to 8 m above the track crossing, wait there until the car is
    /// tracked, align at 8 m, descend to 4 m within 1.5 m, align, land.
    Baseline,
    /// Faster: climb while flying toward the track crossing at a low search height (the fisheye
    /// sees the car within ≈ 15 m slant range, so lower sees as far and leaves less to descend),
    /// react to the car from the moment it is tracked, descend while aligning.
    #[default]
    Intercept,
}

/// Thresholds and set points of the mission.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MissionConfig {
    /// The search strategy.
    pub strategy: SearchStrategy,
    /// Takeoff ends at this height above ground, m.
    pub takeoff_height_m: f64,
    /// Waiting point of the baseline (8 m above the track crossing), world ENU, m.
    pub waiting_point_m: [f64; 3],
    /// Search point of the intercept strategy, world ENU, m.
    pub search_point_m: [f64; 3],
    /// Within this distance of the waiting point the UAV waits, m.
    pub waiting_point_tolerance_m: f64,
    /// Baseline: descend once aligned within this horizontal distance, m (§5: 1.5 m).
    pub descend_within_m: f64,
    /// Height of the approach (align for landing), m (§5: 4 m).
    pub approach_height_m: f64,
    /// Descend ends within this of the approach height, m.
    pub approach_height_tolerance_m: f64,
    /// Land once aligned within this horizontal distance, m (§5: 0.3 m).
    pub land_within_m: f64,
    /// … and moving with the car within this relative horizontal speed, m/s.
    pub land_max_relative_speed_mps: f64,
    /// … and with the UAV tilted at most this much (in wind the tilt at touchdown follows the
    /// air speed; the magnetic legs need a near-level touchdown), degrees.
    pub land_max_tilt_deg: f64,
    /// Land only over straight parts of the road (§5). The paper needed it; with the exact MPC
    /// and the UKF the intercept strategy lands in turns as precisely (docs/mission.md), so its
    /// default is off; the baseline keeps it on.
    pub land_only_on_straights: bool,
    /// A road is straight below this curvature, 1/m.
    pub straight_curvature_per_m: f64,
    /// The predicted road must stay straight for this long after the landing starts, s.
    pub straight_lookahead_s: f64,
    /// Approach the car so as to meet it at its speed (`approach::matched_meeting_setpoint`):
    /// set off along its direction early enough to be level with it when the UAV reaches its
    /// speed. Off: the paper's meeting point M, reached with the car, then accelerate.
    pub approach_matched: bool,
    /// … accelerating at this fraction of the MPC's horizontal acceleration limit.
    pub approach_accel_ratio: f64,
    /// The landing starts only where the UAV can follow the predicted car for
    /// `straight_lookahead_s`: its lateral acceleration v²K within this fraction of the MPC's
    /// horizontal acceleration limit.
    pub land_max_lateral_accel_ratio: f64,
    /// Landing: the set point lies this far below the roof so the descent does not slow, m.
    pub land_target_below_roof_m: f64,
    /// Touchdown (`touchdown.rs`): a rangefinder reading of at most this at the roof is the
    /// legs on it, m (for a mount where the roof reads above the sensor's minimum range).
    pub touchdown_range_m: f64,
    /// … the estimated height within this of the centre's height with the legs on the pad, m.
    pub touchdown_height_tolerance_m: f64,
    /// … descending slower than this counts as stopped by the roof, m/s.
    pub touchdown_stopped_speed_mps: f64,
    /// … stopped at the roof for this long is a touchdown, s.
    pub touchdown_confirm_s: f64,
    /// Abort the landing below this height above the ground (§5: 1.5 m).
    pub abort_height_m: f64,
    /// Abort the landing when the horizontal error grows beyond this, m.
    pub abort_error_m: f64,
    /// Start the landing only while the car's estimated acceleration stays within this, m/s²
    /// (a car changing speed leaves the descent behind or ahead of the pad).
    pub land_max_car_accel_mps2: f64,
    /// Abort the landing when the car's estimated acceleration passes this, m/s².
    pub abort_car_accel_mps2: f64,
    /// Abort the landing when the relative horizontal speed passes this, m/s (the roof's limit
    /// across it is about 1.5 m/s).
    pub abort_relative_speed_mps: f64,
    /// Abort the landing when the UAV tilts more than this, degrees (the legs need the roof
    /// within about 30°).
    pub abort_tilt_deg: f64,
    /// In the landing (and just after an abort) below `touchdown_tilt_height_m` above the roof,
    /// the controller tilts at most this much, degrees: the legs meet the roof within its 30°
    /// while a gust or a turn asks for more (a few centimetres of drift instead of a fall).
    pub touchdown_max_tilt_deg: f64,
    /// … the height above the roof below which that limit holds, m.
    pub touchdown_tilt_height_m: f64,
    /// The car counts as lost without an accepted detection for this long, s.
    pub lost_after_s: f64,
    /// A detection this recent means the car is seen again, s.
    pub reacquired_within_s: f64,
    /// Failsafe and ascend-and-repeat climb to this height, m.
    pub safe_height_m: f64,
    /// With the road known, a car too fast to follow through its turns (v²κ_max above
    /// `fast_car_lateral_accel_ratio` × the MPC's horizontal acceleration limit) is met at the
    /// next straight instead: the UAV waits on the straight's line and runs in along it
    /// (`ambush.rs`). On by default; off: follow the car everywhere (docs/mission.md,
    /// docs/results.md for what it lands).
    pub fast_car_plan: bool,
    /// The plan takes over above this lateral acceleration the turns would need, as a fraction
    /// of the horizontal acceleration limit (hands back below 0.9 of it).
    pub fast_car_lateral_accel_ratio: f64,
    /// The run-in's acceleration as a fraction of the horizontal acceleration limit.
    pub fast_car_run_in_accel_ratio: f64,
    /// The plan coasts an unseen car along the road for at most this long, s.
    pub fast_car_coast_s: f64,
}

impl Default for MissionConfig {
    fn default() -> Self {
        MissionConfig {
            strategy: SearchStrategy::Intercept,
            takeoff_height_m: 1.0,
            waiting_point_m: [0.0, 0.0, 8.0],
            search_point_m: [0.0, 0.0, 5.0],
            waiting_point_tolerance_m: 1.0,
            descend_within_m: 1.5,
            approach_height_m: 4.0,
            approach_height_tolerance_m: 0.3,
            land_within_m: 0.3,
            land_max_relative_speed_mps: 0.5,
            land_max_tilt_deg: 18.0,
            land_only_on_straights: false,
            straight_curvature_per_m: 0.02,
            straight_lookahead_s: 3.5,
            land_target_below_roof_m: 0.5,
            land_max_lateral_accel_ratio: 1.0,
            approach_matched: true,
            approach_accel_ratio: 0.8,
            touchdown_range_m: 0.15,
            touchdown_height_tolerance_m: 0.3,
            touchdown_stopped_speed_mps: 0.25,
            touchdown_confirm_s: 0.15,
            abort_height_m: 1.5,
            abort_error_m: 0.6,
            land_max_car_accel_mps2: 0.3,
            abort_car_accel_mps2: 0.6,
            abort_relative_speed_mps: 1.2,
            abort_tilt_deg: 28.0,
            touchdown_max_tilt_deg: 28.5,
            touchdown_tilt_height_m: 1.0,
            lost_after_s: 1.0,
            reacquired_within_s: 0.2,
            safe_height_m: 6.0,
            fast_car_plan: true,
            fast_car_lateral_accel_ratio: 1.4,
            fast_car_run_in_accel_ratio: 0.8,
            fast_car_coast_s: 40.0,
        }
    }
}

impl MissionConfig {
    /// The paper's settings (the `baseline` strategy).
    pub fn baseline() -> Self {
        MissionConfig {
            strategy: SearchStrategy::Baseline,
            takeoff_height_m: 3.0,
            safe_height_m: 8.0,
            land_only_on_straights: true,
            ..Self::default()
        }
    }

    /// Problems with the values, each naming its key under `prefix`.
    pub fn problems(&self, prefix: &str) -> Vec<String> {
        let mut out = Vec::new();
        check::positive(
            prefix,
            &[
                ("takeoff_height_m", self.takeoff_height_m),
                ("waiting_point_tolerance_m", self.waiting_point_tolerance_m),
                ("descend_within_m", self.descend_within_m),
                ("approach_height_m", self.approach_height_m),
                (
                    "approach_height_tolerance_m",
                    self.approach_height_tolerance_m,
                ),
                ("land_within_m", self.land_within_m),
                (
                    "land_max_relative_speed_mps",
                    self.land_max_relative_speed_mps,
                ),
                ("straight_curvature_per_m", self.straight_curvature_per_m),
                ("touchdown_range_m", self.touchdown_range_m),
                (
                    "touchdown_height_tolerance_m",
                    self.touchdown_height_tolerance_m,
                ),
                (
                    "touchdown_stopped_speed_mps",
                    self.touchdown_stopped_speed_mps,
                ),
                ("touchdown_confirm_s", self.touchdown_confirm_s),
                ("abort_height_m", self.abort_height_m),
                ("abort_error_m", self.abort_error_m),
                ("land_max_car_accel_mps2", self.land_max_car_accel_mps2),
                ("abort_car_accel_mps2", self.abort_car_accel_mps2),
                ("abort_relative_speed_mps", self.abort_relative_speed_mps),
                ("abort_tilt_deg", self.abort_tilt_deg),
                ("touchdown_max_tilt_deg", self.touchdown_max_tilt_deg),
                ("touchdown_tilt_height_m", self.touchdown_tilt_height_m),
                ("lost_after_s", self.lost_after_s),
                ("reacquired_within_s", self.reacquired_within_s),
                ("safe_height_m", self.safe_height_m),
                ("land_max_tilt_deg", self.land_max_tilt_deg),
                (
                    "land_max_lateral_accel_ratio",
                    self.land_max_lateral_accel_ratio,
                ),
                (
                    "fast_car_lateral_accel_ratio",
                    self.fast_car_lateral_accel_ratio,
                ),
                ("fast_car_coast_s", self.fast_car_coast_s),
            ],
            &mut out,
        );
        check::non_negative(
            prefix,
            &[
                ("straight_lookahead_s", self.straight_lookahead_s),
                ("land_target_below_roof_m", self.land_target_below_roof_m),
            ],
            &mut out,
        );
        if !(self.approach_accel_ratio > 0.0 && self.approach_accel_ratio <= 1.0) {
            out.push(format!(
                "{prefix}.approach_accel_ratio must be in (0, 1], got {}",
                self.approach_accel_ratio
            ));
        }
        if !(self.fast_car_run_in_accel_ratio > 0.0 && self.fast_car_run_in_accel_ratio <= 1.0) {
            out.push(format!(
                "{prefix}.fast_car_run_in_accel_ratio must be in (0, 1], got {}",
                self.fast_car_run_in_accel_ratio
            ));
        }
        if self.land_within_m >= self.abort_error_m {
            out.push(format!(
                "{prefix}.land_within_m must be below {prefix}.abort_error_m"
            ));
        }
        for (k, p) in [
            ("waiting_point_m", self.waiting_point_m),
            ("search_point_m", self.search_point_m),
        ] {
            if p.iter().any(|x| !x.is_finite()) || p[2] < self.approach_height_m.min(3.0) {
                out.push(format!(
                    "{prefix}.{k} must be finite and at least 3 m high, got {p:?}"
                ));
            }
        }
        out
    }
}
