//! The UAV state the stack flies on (§7): from the sensor messages, never from a simulator's
//! truth unless the configuration asks for it (`[estimator.uav] source`).
//!
//! - `fused` (the default): §7's [`UavEstimator`] on the flight controller's odometry, the RTK
//!   fixes and the rangefinder; the rangefinder corrects the height only in the phases where
//!   the car cannot be below (not while aligning, descending or landing on it) and while the
//!   car's estimate is not near (`rangefinder_car_radius_m`); the detector's height above the
//!   pad (from the ring's size) corrects it in the landing phases (descend, align for landing,
//!   land), from detections within `vision_car_radius_m` of the car's estimate (the pad it lands
//!   on, not a false detection elsewhere).
//! - `fc`: the naive stack: the flight controller's odometry as it is, placed at the take-off
//!   point (its frame's origin), carried to now on its velocity; the compass offset and the
//!   drift uncorrected.
//! - `truth`: the state a simulator hands over, for comparison.
//!
//! Until the first odometry message the UAV is taken to be at rest where it starts.

use crate::phase::Phase;
use alight_estimation::uav_state::{
    UavEstimate, UavEstimator, UavEstimatorConfig, UavStateSource, VerticalSources, VisionHeight,
};
use alight_msgs::{CarState, FcOdometry, GnssFix, PadDetection, Time, UavState, Vec3};

/// Detector heights taken per period (more detections than this in one period are left out).
const VISION_CAPACITY: usize = 8;

/// The §7 sensor messages of one control period.
#[derive(Debug, Clone, Copy)]
pub struct UavSensors<'a> {
    /// The flight controller's odometry messages that arrived.
    pub odometry: &'a [FcOdometry],
    /// The RTK fixes that arrived.
    pub fixes: &'a [GnssFix],
    /// The rangefinder's reading, m along −b3.
    pub range_m: Option<f64>,
    /// The pad detections the stack got in the previous period (their heights above the pad).
    pub detections: &'a [PadDetection],
}

/// Where the stack's UAV state comes from (module docs).
#[derive(Debug, Clone)]
pub struct StateSource {
    source: UavStateSource,
    estimator: UavEstimator,
    last_fc: Option<FcOdometry>,
    start: Vec3,
    pad_height_m: f64,
    last: Option<UavEstimate>,
}

impl StateSource {
    /// The source `config` asks for, the UAV starting at `start` (world frame), landing on a
    /// pad `pad_height_m` above the ground (the stack's belief).
    pub fn new(config: &UavEstimatorConfig, start: Vec3, pad_height_m: f64) -> Self {
        StateSource {
            source: config.source,
            estimator: UavEstimator::new(config, start),
            last_fc: None,
            start,
            pad_height_m,
            last: None,
        }
    }

    /// Which source this is.
    pub fn source(&self) -> UavStateSource {
        self.source
    }

    /// The fused estimator's last estimate (health included), with `fused`.
    pub fn last_estimate(&self) -> Option<&UavEstimate> {
        self.last.as_ref()
    }

    /// The state at `now` from this period's sensor messages; `phase` is the mission's phase
    /// and `car` the stack's last car estimate (the rangefinder is not used where the car may
    /// be below); `truth` is read only by the `truth` source.
    pub fn update(
        &mut self,
        now: Time,
        sensors: &UavSensors,
        phase: Option<Phase>,
        car: Option<&CarState>,
        truth: &UavState,
    ) -> UavState {
        if let Some(m) = sensors.odometry.last() {
            self.last_fc = Some(*m);
        }
        let at_rest = UavState::at_rest(self.start);
        match self.source {
            UavStateSource::Truth => *truth,
            UavStateSource::Fc => self.last_fc.map_or(at_rest, |m| {
                let origin = Vec3::new(self.start.x, self.start.y, 0.0);
                let age = (now - m.t).as_secs_f64().max(0.0);
                UavState {
                    p_w: origin + m.p_fc + m.v_fc * age,
                    v_w: m.v_fc,
                    q_wb: m.q_fcb,
                    omega_b: m.omega_b,
                }
            }),
            UavStateSource::Fused => {
                let car_may_be_below = matches!(
                    phase,
                    Some(
                        Phase::AlignHorizontally
                            | Phase::Descend
                            | Phase::AlignForLanding
                            | Phase::Land
                            | Phase::Landed
                    )
                );
                let config = self.estimator.config();
                let radius = config.rangefinder_car_radius_m;
                let car_near = match (car, &self.last) {
                    (Some(c), Some(e)) => (c.p_w - e.state.p_w).xy().norm() < radius,
                    _ => false,
                };
                let landing = matches!(
                    phase,
                    Some(Phase::Descend | Phase::AlignForLanding | Phase::Land)
                );
                let mut vision = [VisionHeight {
                    t_capture: now,
                    height_above_pad_m: 0.0,
                    pad_height_m: self.pad_height_m,
                }; VISION_CAPACITY];
                let mut n = 0;
                if let (true, Some(c)) = (landing, car) {
                    let near = |d: &&PadDetection| {
                        (d.p_w - c.p_w).xy().norm() <= config.vision_car_radius_m
                    };
                    for d in sensors.detections.iter().filter(near) {
                        if let (Some(h), true) = (d.height_above_pad_m, n < VISION_CAPACITY) {
                            vision[n].t_capture = d.t_capture;
                            vision[n].height_above_pad_m = h;
                            n += 1;
                        }
                    }
                }
                let allowed = VerticalSources {
                    rtk: true,
                    rangefinder: !car_may_be_below && !car_near,
                    vision: landing,
                };
                let e = self.estimator.update(
                    now,
                    sensors.odometry,
                    sensors.fixes,
                    sensors.range_m,
                    &vision[..n],
                    allowed,
                );
                if e.is_some() {
                    self.last = e;
                }
                e.map_or(at_rest, |e| e.state)
            }
        }
    }
}
