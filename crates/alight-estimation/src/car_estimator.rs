//! The car estimator (§6.1–6.2) and the [`CarTracker`] that pairs it with the predictor.
//!
//! In: [`PadDetection`]s (world frame, time-stamped at exposure, arriving after the vision
//! latency) and the UAV's height above the pad. The filter runs at the times of the detections:
//! it is predicted to each exposure time and corrected there, so the latency costs nothing but the
//! extrapolation to `now`, which [`CarEstimator::estimate`] and the predictor do with the model.
//!
//! - Measurement noise grows with the UAV's height: σ = σ₀ + k_h·h (§6.2: "noise scaled with the
//!   UAV's height").
//! - Gating: a detection whose squared Mahalanobis distance exceeds the χ²(2) gate is rejected
//!   (false positives); many rejections in a row mean the track is wrong and it is dropped.
//! - Initialisation (and re-initialisation after a loss longer than `lost_after_s`): a track is
//!   confirmed only when `confirm_detections` detections within `confirm_window_s` fit one
//!   constant-velocity motion; a false positive in the window is dropped as the worst outlier.

use crate::car_model::{
    car_like_process_noise, car_like_step, car_like_to_state, linear_measurement,
    linear_process_noise, linear_to_state, linear_transition, CarLikeState, CarProcessNoise,
    LinearState, PHI,
};
use crate::filters::{FilterError, Innovation, Lkf, Ukf, UkfModel, UkfParams};
use crate::predictor::{
    CarPrediction, CarPredictor, PredictionStart, PredictorConfig, TrackEvidence,
};
use alight_msgs::road::{wrap_angle, Track};
use alight_msgs::{check, CarState, PadDetection, Time};
use nalgebra::{SMatrix, SVector, Vector2};
use serde::{Deserialize, Serialize};

/// Which filter estimates the car.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EstimatorKind {
    /// Linear KF with the constant-acceleration model (Eq. 1–2): the paper's baseline.
    Lkf,
    /// UKF with the car-like model (Eq. 3).
    #[default]
    Ukf,
}

/// Car estimator parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CarEstimatorConfig {
    /// The filter.
    pub kind: EstimatorKind,
    /// Process noise of the models.
    pub process_noise: CarProcessNoise,
    /// Measurement noise at zero height, m (1 σ per axis).
    pub measurement_sigma_m: f64,
    /// Growth of the measurement noise with the UAV's height above the pad, m per m.
    pub measurement_sigma_per_height: f64,
    /// The UAV state's horizontal error, m (1 σ), added in quadrature: a detection is localised
    /// from the estimated UAV state, so it carries that error too (§7's fused estimate: 0.045 m
    /// RMS with RTK fixed, docs/results.md).
    pub uav_position_sigma_m: f64,
    /// Squared Mahalanobis gate (χ²(2); 13.8 keeps 99.9 % of true detections).
    pub gate_chi2: f64,
    /// Detections farther than this from the predicted position are rejected whatever the
    /// covariance says (after a long coast the Mahalanobis gate grows wide enough to let false
    /// positives in), m.
    pub max_innovation_m: f64,
    /// Rejections in a row after which the track is dropped and re-initialised.
    pub max_rejections_in_a_row: u32,
    /// Without an accepted detection for this long the car is lost, s.
    pub lost_after_s: f64,
    /// Detections needed to confirm a new track.
    pub confirm_detections: usize,
    /// They must lie within this window, s.
    pub confirm_window_s: f64,
    /// Fastest car the confirmation accepts, m/s.
    pub max_car_speed_mps: f64,
    /// The confirmation waits until the fitted velocity's σ is below this, m/s.
    pub confirm_max_velocity_sigma_mps: f64,
    /// Height of the pad above the ground, m. Not a configuration key: a stack states the pad
    /// once (its `[pad]` table) and sets it here.
    #[serde(skip, default = "default_pad_height_m")]
    pub pad_height_m: f64,
    /// The predictor.
    pub predictor: PredictorConfig,
    /// The UAV state estimator (§7), the table `[estimator.uav]`.
    pub uav: crate::uav_state::UavEstimatorConfig,
}

fn default_pad_height_m() -> f64 {
    1.5
}

impl Default for CarEstimatorConfig {
    fn default() -> Self {
        CarEstimatorConfig {
            kind: EstimatorKind::Ukf,
            process_noise: CarProcessNoise::default(),
            measurement_sigma_m: 0.02,
            measurement_sigma_per_height: 0.006,
            uav_position_sigma_m: 0.04,
            gate_chi2: 13.8,
            max_innovation_m: 6.0,
            max_rejections_in_a_row: 12,
            lost_after_s: 2.0,
            confirm_detections: 4,
            confirm_window_s: 0.7,
            max_car_speed_mps: 25.0,
            confirm_max_velocity_sigma_mps: 0.6,
            pad_height_m: 1.5,
            predictor: PredictorConfig::default(),
            uav: crate::uav_state::UavEstimatorConfig::default(),
        }
    }
}

impl CarEstimatorConfig {
    /// Problems with the values, each naming its key under `prefix`.
    pub fn problems(&self, prefix: &str) -> Vec<String> {
        let mut out = self.uav.problems(&format!("{prefix}.uav"));
        check::positive(
            prefix,
            &[
                ("measurement_sigma_m", self.measurement_sigma_m),
                ("gate_chi2", self.gate_chi2),
                ("max_innovation_m", self.max_innovation_m),
                ("lost_after_s", self.lost_after_s),
                ("confirm_window_s", self.confirm_window_s),
                ("max_car_speed_mps", self.max_car_speed_mps),
                (
                    "confirm_max_velocity_sigma_mps",
                    self.confirm_max_velocity_sigma_mps,
                ),
            ],
            &mut out,
        );
        if !(self.uav_position_sigma_m >= 0.0 && self.uav_position_sigma_m < 10.0) {
            out.push(format!(
                "{prefix}.uav_position_sigma_m must be in [0, 10), got {}",
                self.uav_position_sigma_m
            ));
        }
        if !(self.measurement_sigma_per_height >= 0.0 && self.measurement_sigma_per_height < 1.0) {
            out.push(format!(
                "{prefix}.measurement_sigma_per_height must be in [0, 1), got {}",
                self.measurement_sigma_per_height
            ));
        }
        if !(2..=CONFIRM_CAPACITY).contains(&self.confirm_detections) {
            out.push(format!(
                "{prefix}.confirm_detections must be in [2, {CONFIRM_CAPACITY}], got {}",
                self.confirm_detections
            ));
        }
        let noise = &self.process_noise;
        check::positive(
            &format!("{prefix}.process_noise"),
            &[
                ("curvature_rate_psd", noise.curvature_rate_psd),
                ("jerk_psd", noise.jerk_psd),
                ("heading_rate_psd", noise.heading_rate_psd),
                ("position_psd", noise.position_psd),
                ("linear_jerk_psd", noise.linear_jerk_psd),
            ],
            &mut out,
        );
        out.extend(self.predictor.problems(&format!("{prefix}.predictor")));
        out
    }
}

/// Most detections kept for confirming a track.
pub const CONFIRM_CAPACITY: usize = 24;

/// The car-like model for the UKF: Eq. (3) with (x, y) measured, heading-aware residuals.
#[derive(Debug, Clone, Copy, Default)]
pub struct CarLikeModel;

impl UkfModel<6, 2> for CarLikeModel {
    fn transition(&self, x: &SVector<f64, 6>, dt: f64) -> SVector<f64, 6> {
        car_like_step(x, dt)
    }

    fn measurement(&self, x: &SVector<f64, 6>) -> SVector<f64, 2> {
        Vector2::new(x[0], x[1])
    }

    fn state_residual(&self, a: &SVector<f64, 6>, b: &SVector<f64, 6>) -> SVector<f64, 6> {
        let mut d = a - b;
        d[PHI] = wrap_angle(d[PHI]);
        d
    }

    fn normalize_state(&self, x: &mut SVector<f64, 6>) {
        x[PHI] = wrap_angle(x[PHI]);
    }

    fn angle_components(&self) -> &[usize] {
        &[PHI]
    }
}

#[derive(Debug, Clone)]
enum Filter {
    Lkf(Lkf<6, 2>),
    Ukf(Ukf<6, 2>),
}

/// Counters of what the estimator did with its input.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EstimatorStats {
    /// Detections received.
    pub detections: u64,
    /// Detections used to correct the filter.
    pub accepted: u64,
    /// Detections rejected by the gate.
    pub gated: u64,
    /// Detections older than the filter's time (out of order).
    pub stale: u64,
    /// Tracks confirmed (the first initialisation and every re-initialisation).
    pub initialisations: u64,
    /// Tracks dropped (lost or wrong).
    pub drops: u64,
    /// Filter operations refused (non-finite input, factorisation failure).
    pub filter_errors: u64,
}

/// The car estimator: LKF or UKF plus gating, confirmation and loss handling.
#[derive(Debug, Clone)]
pub struct CarEstimator {
    config: CarEstimatorConfig,
    filter: Option<Filter>,
    t_filter: Time,
    last_accepted: Time,
    /// Exposure of the first detection of the current track (its confirmation window's first).
    track_first: Time,
    /// Detections the current track rests on (confirmation and accepted since).
    track_detections: u32,
    rejections_in_a_row: u32,
    candidates: [PadDetection; CONFIRM_CAPACITY],
    candidate_count: usize,
    stats: EstimatorStats,
}

impl CarEstimator {
    /// An estimator with no track yet.
    pub fn new(config: &CarEstimatorConfig) -> Self {
        let empty = PadDetection {
            t_capture: Time::ZERO,
            p_w: alight_msgs::Vec3::zeros(),
            pixel: [0.0; 2],
            ring_diameter_px: 0.0,
            sigma_m: 0.0,
            height_above_pad_m: None,
        };
        CarEstimator {
            config: config.clone(),
            filter: None,
            t_filter: Time::ZERO,
            last_accepted: Time::ZERO,
            track_first: Time::ZERO,
            track_detections: 0,
            rejections_in_a_row: 0,
            candidates: [empty; CONFIRM_CAPACITY],
            candidate_count: 0,
            stats: EstimatorStats::default(),
        }
    }

    /// Counters.
    pub fn stats(&self) -> &EstimatorStats {
        &self.stats
    }

    /// Whether a track is confirmed.
    pub fn is_tracking(&self) -> bool {
        self.filter.is_some()
    }

    /// Exposure time of the last accepted detection, while tracking.
    pub fn last_accepted(&self) -> Option<Time> {
        self.filter.as_ref().map(|_| self.last_accepted)
    }

    /// Time of the filter's state (the exposure time of the last detection used).
    pub fn filter_time(&self) -> Option<Time> {
        self.filter.as_ref().map(|_| self.t_filter)
    }

    /// Measurement noise (1 σ per axis) at UAV height `height_m` above the pad.
    pub fn measurement_sigma(&self, height_m: f64) -> f64 {
        let c = &self.config;
        (c.measurement_sigma_m + c.measurement_sigma_per_height * height_m.max(0.0))
            .hypot(c.uav_position_sigma_m)
    }

    /// Take one detection; `height_m` is the UAV's height above the pad.
    pub fn handle(&mut self, detection: &PadDetection, height_m: f64) {
        self.stats.detections += 1;
        if !detection.p_w.iter().all(|v| v.is_finite()) {
            self.stats.filter_errors += 1;
            return;
        }
        if self.filter.is_none() {
            self.confirm(detection, height_m);
            return;
        }
        // Strictly older than the filter: out of order. The same exposure time is fine: one image
        // can hold the pattern and a false positive.
        if detection.t_capture < self.t_filter {
            self.stats.stale += 1;
            return;
        }
        let sigma = self.measurement_sigma(height_m).max(detection.sigma_m);
        let r = SMatrix::<f64, 2, 2>::identity() * (sigma * sigma);
        let z = Vector2::new(detection.p_w.x, detection.p_w.y);
        let dt = (detection.t_capture - self.t_filter).as_secs_f64();
        let noise = self.config.process_noise.clone();
        let gate = Gate {
            chi2: self.config.gate_chi2,
            max_distance_m: self.config.max_innovation_m,
        };
        // The absolute gate uses the model's extrapolation of the mean (what `estimate` reports):
        // after a long coast the unscented mean of a widely spread heading and curvature falls
        // short along the track, and a false positive near that biased mean would pass.
        let far = self
            .estimate(detection.t_capture)
            .is_some_and(|e| (e.p_w - detection.p_w).xy().norm() > self.config.max_innovation_m);
        if far {
            self.stats.gated += 1;
            self.rejections_in_a_row += 1;
            if self.rejections_in_a_row >= self.config.max_rejections_in_a_row {
                self.drop_track();
                self.confirm(detection, height_m);
            }
            return;
        }
        // Predict and gate a copy: the filter moves only when the detection is accepted. A rejected
        // detection (a false positive) then leaves the state where the last good one put it, so a
        // long coast is extrapolated by the model alone (`estimate`, the predictor), not by
        // unscented means over seconds of growing heading and curvature spread, which shorten the
        // along-track progress (measured: 20 m after 2.6 s at 50 km/h).
        let Some(mut candidate) = self.filter.clone() else {
            return;
        };
        let outcome = match &mut candidate {
            Filter::Ukf(f) => {
                let predicted = if dt > 0.0 {
                    predict_ukf(f, &noise, dt)
                } else {
                    Ok(())
                };
                predicted.and_then(|_| gated_ukf(f, &z, &r, gate))
            }
            Filter::Lkf(f) => {
                let predicted = if dt > 0.0 {
                    f.predict(&linear_transition(dt), &linear_process_noise(&noise, dt))
                } else {
                    Ok(())
                };
                predicted.and_then(|_| gated_lkf(f, &z, &r, gate))
            }
        };
        if matches!(outcome, Ok(true)) {
            self.filter = Some(candidate);
            self.t_filter = detection.t_capture;
        }
        match outcome {
            Ok(true) => {
                self.stats.accepted += 1;
                self.last_accepted = detection.t_capture;
                self.track_detections = self.track_detections.saturating_add(1);
                self.rejections_in_a_row = 0;
            }
            Ok(false) => {
                self.stats.gated += 1;
                self.rejections_in_a_row += 1;
                if self.rejections_in_a_row >= self.config.max_rejections_in_a_row {
                    self.drop_track();
                    self.confirm(detection, height_m);
                }
            }
            Err(_) => {
                self.stats.filter_errors += 1;
                self.drop_track();
            }
        }
    }

    /// Housekeeping at `now`: drop the track once the car has been lost for too long.
    pub fn update(&mut self, now: Time) {
        if self.filter.is_some()
            && (now - self.last_accepted).as_secs_f64() > self.config.lost_after_s
        {
            self.drop_track();
        }
    }

    fn drop_track(&mut self) {
        self.filter = None;
        self.rejections_in_a_row = 0;
        self.candidate_count = 0;
        self.stats.drops += 1;
    }

    /// The estimate at `now` (the filter state extrapolated with the model), if tracking.
    pub fn estimate(&self, now: Time) -> Option<CarState> {
        let dt = (now - self.t_filter).as_secs_f64().max(0.0);
        let h = self.config.pad_height_m;
        match self.filter.as_ref()? {
            Filter::Ukf(f) => {
                let mut q = *f.state();
                // Integrate in steps of at most 0.1 s (the model is second order per step).
                let n = (dt / 0.1).ceil().max(1.0);
                for _ in 0..n as usize {
                    q = car_like_step(&q, dt / n);
                }
                Some(car_like_to_state(&q, h))
            }
            Filter::Lkf(f) => Some(linear_to_state(&(linear_transition(dt) * f.state()), h)),
        }
    }

    /// Where a prediction starts: the filter's state and covariance at its time.
    pub fn prediction_start(&self) -> Option<PredictionStart> {
        match self.filter.as_ref()? {
            Filter::Ukf(f) => Some(PredictionStart::CarLike {
                t: self.t_filter,
                q: *f.state(),
                p: *f.covariance(),
                evidence: TrackEvidence {
                    span_s: (self.last_accepted - self.track_first)
                        .as_secs_f64()
                        .max(0.0),
                    detections: self.track_detections,
                },
            }),
            Filter::Lkf(f) => Some(PredictionStart::Linear {
                t: self.t_filter,
                x: *f.state(),
                p: *f.covariance(),
            }),
        }
    }

    /// Track confirmation: collect detections, and start the filter once enough of them fit one
    /// constant-velocity motion (least squares), dropping the worst outlier as long as needed.
    fn confirm(&mut self, detection: &PadDetection, height_m: f64) {
        let window = Time::from_secs_f64(self.config.confirm_window_s);
        // Keep only recent candidates, then append (dropping the oldest when full).
        let mut kept = 0;
        for i in 0..self.candidate_count {
            if detection.t_capture - self.candidates[i].t_capture <= window
                && self.candidates[i].t_capture < detection.t_capture
            {
                self.candidates[kept] = self.candidates[i];
                kept += 1;
            }
        }
        if kept == CONFIRM_CAPACITY {
            self.candidates.copy_within(1.., 0);
            kept -= 1;
        }
        self.candidates[kept] = *detection;
        self.candidate_count = kept + 1;

        let sigma = self.measurement_sigma(height_m).max(detection.sigma_m);
        let tolerance = 4.0 * sigma + 0.15;
        let mut used = [true; CONFIRM_CAPACITY];
        loop {
            let n_used = used[..self.candidate_count].iter().filter(|u| **u).count();
            if n_used < self.config.confirm_detections {
                return;
            }
            let Some(fit) = fit_constant_velocity(
                &self.candidates[..self.candidate_count],
                &used,
                detection.t_capture,
            ) else {
                return;
            };
            if fit.worst_residual <= tolerance {
                // Start only once the velocity is known well enough for the heading: a short
                // window of far, noisy detections gives σ_v of metres per second.
                let max_var = self.config.confirm_max_velocity_sigma_mps.powi(2);
                if fit.velocity.norm() <= self.config.max_car_speed_mps
                    && fit.velocity_variance <= max_var
                {
                    let used_here = self.candidates[..self.candidate_count]
                        .iter()
                        .zip(&used)
                        .filter(|(_, u)| **u);
                    let first = used_here
                        .clone()
                        .map(|(c, _)| c.t_capture)
                        .min()
                        .unwrap_or(detection.t_capture);
                    let n = used_here.count() as u32;
                    self.start_track(&fit, detection.t_capture, sigma);
                    if self.filter.is_some() {
                        self.track_first = first;
                        self.track_detections = n;
                    }
                }
                return;
            }
            used[fit.worst_index] = false;
        }
    }

    fn start_track(&mut self, fit: &LineFit, t: Time, sigma: f64) {
        let speed = fit.velocity.norm();
        let heading = fit.velocity.y.atan2(fit.velocity.x);
        let pos_var = (sigma * sigma).max(fit.position_variance);
        let vel_var = fit.velocity_variance.max(0.01);
        let heading_var = if speed > 0.5 {
            (vel_var / (speed * speed)).min(1.0)
        } else {
            3.0
        };
        let filter = match self.config.kind {
            EstimatorKind::Ukf => {
                let q = CarLikeState::new(fit.position.x, fit.position.y, heading, 0.0, speed, 0.0);
                let p = SMatrix::<f64, 6, 6>::from_diagonal(&SVector::<f64, 6>::from([
                    pos_var,
                    pos_var,
                    heading_var,
                    0.05 * 0.05,
                    vel_var,
                    0.5 * 0.5,
                ]));
                Ukf::new(q, p, UkfParams::default()).map(Filter::Ukf)
            }
            EstimatorKind::Lkf => {
                let x = LinearState::new(
                    fit.position.x,
                    fit.velocity.x,
                    0.0,
                    fit.position.y,
                    fit.velocity.y,
                    0.0,
                );
                let p = SMatrix::<f64, 6, 6>::from_diagonal(&SVector::<f64, 6>::from([
                    pos_var, vel_var, 1.0, pos_var, vel_var, 1.0,
                ]));
                Lkf::new(x, p).map(Filter::Lkf)
            }
        };
        match filter {
            Ok(f) => {
                self.filter = Some(f);
                self.t_filter = t;
                self.last_accepted = t;
                self.rejections_in_a_row = 0;
                self.candidate_count = 0;
                self.stats.initialisations += 1;
            }
            Err(_) => self.stats.filter_errors += 1,
        }
    }
}

fn predict_ukf(f: &mut Ukf<6, 2>, noise: &CarProcessNoise, dt: f64) -> Result<(), FilterError> {
    let q = car_like_process_noise(noise, f.state(), dt);
    f.predict(&CarLikeModel, &q, dt)
}

/// The two gates a detection must pass: Mahalanobis and absolute distance.
#[derive(Clone, Copy)]
struct Gate {
    chi2: f64,
    max_distance_m: f64,
}

impl Gate {
    fn passes(&self, innovation: &Innovation<2>) -> bool {
        innovation.within_gate(self.chi2) && innovation.residual.norm() <= self.max_distance_m
    }
}

fn gated_ukf(
    f: &mut Ukf<6, 2>,
    z: &Vector2<f64>,
    r: &SMatrix<f64, 2, 2>,
    gate: Gate,
) -> Result<bool, FilterError> {
    let innovation: Innovation<2> = f.innovation(&CarLikeModel, z, r)?;
    if !gate.passes(&innovation) {
        return Ok(false);
    }
    f.correct(&CarLikeModel, z, r).map(|_| true)
}

fn gated_lkf(
    f: &mut Lkf<6, 2>,
    z: &Vector2<f64>,
    r: &SMatrix<f64, 2, 2>,
    gate: Gate,
) -> Result<bool, FilterError> {
    let h = linear_measurement();
    if !gate.passes(&f.innovation(&h, z, r)?) {
        return Ok(false);
    }
    f.correct(&h, z, r).map(|_| true)
}

/// Least-squares fit p(t) = p₀ + v·(t − t_ref) over the used detections.
struct LineFit {
    position: Vector2<f64>,
    velocity: Vector2<f64>,
    position_variance: f64,
    velocity_variance: f64,
    worst_residual: f64,
    worst_index: usize,
}

fn fit_constant_velocity(d: &[PadDetection], used: &[bool], t_ref: Time) -> Option<LineFit> {
    let (mut n, mut st, mut stt) = (0.0, 0.0, 0.0);
    let (mut sp, mut stp) = (Vector2::zeros(), Vector2::zeros());
    for (det, _) in d.iter().zip(used).filter(|(_, u)| **u) {
        let t = (det.t_capture - t_ref).as_secs_f64();
        let p = Vector2::new(det.p_w.x, det.p_w.y);
        n += 1.0;
        st += t;
        stt += t * t;
        sp += p;
        stp += p * t;
    }
    let det_m = n * stt - st * st;
    if n < 2.0 || det_m.abs() < 1e-9 {
        return None;
    }
    let velocity = (stp * n - sp * st) / det_m;
    let position = (sp - velocity * st) / n;
    let (mut worst, mut worst_index, mut ss) = (0.0, 0, 0.0);
    for (i, det) in d.iter().enumerate().filter(|(i, _)| used[*i]) {
        let t = (det.t_capture - t_ref).as_secs_f64();
        let e = (Vector2::new(det.p_w.x, det.p_w.y) - position - velocity * t).norm();
        ss += e * e;
        if e > worst {
            worst = e;
            worst_index = i;
        }
    }
    let residual_var = ss / (2.0 * (n - 2.0).max(1.0));
    Some(LineFit {
        position,
        velocity,
        position_variance: residual_var * stt / det_m,
        velocity_variance: residual_var * n / det_m,
        worst_residual: worst,
        worst_index,
    })
}

/// Estimator + predictor: what the autopilot (and the `follow-estimated` trial) runs.
#[derive(Debug, Clone)]
pub struct CarTracker {
    estimator: CarEstimator,
    predictor: CarPredictor,
    last_prediction: Option<Time>,
}

impl CarTracker {
    /// `track`: the known road for the prior (None when the road is unknown); `regions`: whether the
    /// five-region curvature machine fits it (the MBZIRC 2017 figure 8).
    pub fn new(config: &CarEstimatorConfig, track: Option<Track>, regions: bool) -> Self {
        let prior_applies = config.kind == EstimatorKind::Ukf;
        CarTracker {
            estimator: CarEstimator::new(config),
            predictor: CarPredictor::new(
                &config.predictor,
                &config.process_noise,
                if prior_applies { track } else { None },
                regions,
                config.pad_height_m,
            ),
            last_prediction: None,
        }
    }

    /// Take one detection (see [`CarEstimator::handle`]).
    pub fn handle(&mut self, detection: &PadDetection, height_m: f64) {
        self.estimator.handle(detection, height_m);
    }

    /// At `now`: loss handling and, when due (30 Hz), a new prediction. Returns whether the
    /// prediction was recomputed.
    pub fn update(&mut self, now: Time) -> bool {
        self.estimator.update(now);
        match self.estimator.prediction_start() {
            Some(start) if self.predictor.is_due(now) => {
                self.predictor.update(now, &start);
                self.last_prediction = Some(now);
                true
            }
            Some(_) => false,
            None => {
                if self.last_prediction.is_some() {
                    self.predictor.clear();
                    self.last_prediction = None;
                }
                false
            }
        }
    }

    /// The estimate at `now`.
    pub fn estimate(&self, now: Time) -> Option<CarState> {
        self.estimator.estimate(now)
    }

    /// The current prediction (empty while there is no track).
    pub fn prediction(&self) -> &CarPrediction {
        self.predictor.prediction()
    }

    /// The estimator.
    pub fn estimator(&self) -> &CarEstimator {
        &self.estimator
    }
}
