//! The car predictor (§6.3, Eq. 4–5) with the track prior (§6.3–6.4).
//!
//! From the estimator's state at the time of its last measurement, the model of the estimator is
//! rolled forward (Eq. 4) through `now` (this compensates the vision delay) to `now + horizon`, in
//! fixed steps, at [`PredictorConfig::rate_hz`] (30 Hz). The MPC tracker samples the stored
//! prediction at 100 Hz ([`CarPrediction::sample`]). With the track prior:
//! - **curvature** (§6.3): the curvature of every predicted state, from the first, is set by the
//!   five-region state machine ([`crate::regions`]), rolled along with the prediction;
//! - **snapping** (§6.4): each predicted point is pulled toward the known track by the weight
//!   w = σ²/(σ² + σ_track²), σ² the predicted lateral variance at that point, σ_track the car's
//!   spread around the track's centre line: the start stays at the estimate, the far future lies on
//!   the track.
//!
//! Allocation-free after [`CarPredictor::new`].

use crate::car_model::{
    car_like_step, CarLikeState, CarProcessNoise, LinearState, A, K, PHI, V, X, Y,
};
use crate::regions::CurvatureStateMachine;
use alight_msgs::road::{wrap_angle, Track};
use alight_msgs::{Time, Vec3};
use nalgebra::SMatrix;
use serde::{Deserialize, Serialize};

/// Largest number of predicted points.
pub const MAX_POINTS: usize = 160;

/// The track prior of §6.3–6.4.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackPriorConfig {
    /// Apply the five-region curvature state machine through the prediction.
    pub curvature: bool,
    /// Snap the prediction toward the known track in proportion to its covariance.
    pub snap: bool,
    /// Spread of the car around the track's centre line (1 σ), m.
    pub track_sigma_m: f64,
    /// Predict at constant speed (acceleration zero): the rules give the car a constant speed
    /// (MBZIRC: 15 km/h, stepping down twice), so an acceleration estimated from a few noisy
    /// detections must not be extrapolated for seconds.
    pub hold_speed: bool,
    /// The car's speed profile when the rules give it, as (from time s, speed m/s) steps in the
    /// mission's time (MBZIRC: 15 km/h, 10 km/h after 6 min, 5 km/h after 12 min). Empty:
    /// unknown. With `hold_speed`, the profile is a *prior* on the speed, weighed against the
    /// estimate by their variances (see `speed_prior_sigma_mps`): a speed estimated from a second
    /// of detections is off by a few tenths of a m/s, which the profile corrects, while a car that
    /// does not keep to the profile is followed at the speed it drives.
    pub speed_profile: Vec<[f64; 2]>,
    /// How far the car's true speed may lie from the profile's (1 σ), m/s: the prior's weight is
    /// σ_v² / (σ_v² + σ_prior²), σ_v² the estimate's speed variance; an estimate more than
    /// `speed_prior_gate_sigma` combined σ from the profile refutes it (weight 0).
    pub speed_prior_sigma_mps: f64,
    /// The gate, in combined standard deviations, beyond which the estimate refutes the profile.
    pub speed_prior_gate_sigma: f64,
    /// Position noise (1 σ, m) behind the floor on the estimate's speed variance: a track of N
    /// detections over T seconds cannot know the speed better than σ √(12 / N) / T (the slope of a
    /// least-squares line), whatever its filter's covariance says.
    pub speed_evidence_position_sigma_m: f64,
}

/// The speed a prediction drives at: the estimate `v_est` (variance `var_est`) fused with the
/// profile's `v_prior` (1 σ `sigma_prior`) by inverse variance, unless the two differ by more
/// than `gate` combined σ (then the estimate alone).
pub fn fused_speed(v_est: f64, var_est: f64, v_prior: f64, sigma_prior: f64, gate: f64) -> f64 {
    let var_prior = sigma_prior * sigma_prior;
    let var_est = var_est.max(0.0);
    if var_est.is_infinite() {
        // No evidence on the speed at all: the profile is all there is.
        return v_prior;
    }
    let combined = var_est + var_prior;
    let diff = v_prior - v_est;
    if combined.is_nan() || combined <= 0.0 || diff * diff > gate * gate * combined {
        return v_est;
    }
    v_est + var_est / combined * diff
}

impl TrackPriorConfig {
    /// The profile's speed at `t_s`, if a profile is given.
    pub fn profile_speed(&self, t_s: f64) -> Option<f64> {
        self.speed_profile
            .iter()
            .rev()
            .find(|step| step[0] <= t_s)
            .map(|step| step[1])
    }
}

impl Default for TrackPriorConfig {
    fn default() -> Self {
        TrackPriorConfig {
            curvature: true,
            snap: true,
            track_sigma_m: 0.25,
            hold_speed: true,
            speed_profile: Vec::new(),
            speed_prior_sigma_mps: 0.3,
            speed_prior_gate_sigma: 3.0,
            speed_evidence_position_sigma_m: 0.25,
        }
    }
}

/// Predictor parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PredictorConfig {
    /// How often the prediction is recomputed, Hz.
    pub rate_hz: f64,
    /// Step of the prediction, s.
    pub step_s: f64,
    /// How far past `now` the prediction reaches, s (the MPC needs 7.81 s).
    pub horizon_s: f64,
    /// The track prior (used only when the road is known in advance).
    pub prior: TrackPriorConfig,
}

impl Default for PredictorConfig {
    fn default() -> Self {
        PredictorConfig {
            rate_hz: 30.0,
            step_s: 0.1,
            horizon_s: 8.2,
            prior: TrackPriorConfig::default(),
        }
    }
}

impl PredictorConfig {
    /// Problems with the values, each naming its key under `prefix` (e.g. "estimator.predictor").
    pub fn problems(&self, prefix: &str) -> Vec<String> {
        let mut out = Vec::new();
        if !(self.rate_hz > 0.0 && self.rate_hz <= 100.0) {
            out.push(format!(
                "{prefix}.rate_hz must be in (0, 100], got {}",
                self.rate_hz
            ));
        }
        if !(self.step_s >= 0.01 && self.step_s <= 0.5) {
            out.push(format!(
                "{prefix}.step_s must be in [0.01, 0.5], got {}",
                self.step_s
            ));
        }
        if !(self.horizon_s >= 1.0 && self.horizon_s / self.step_s <= (MAX_POINTS - 20) as f64) {
            out.push(format!(
                "{prefix}.horizon_s must be ≥ 1 and ≤ {} × step_s, got {}",
                MAX_POINTS - 20,
                self.horizon_s
            ));
        }
        if !(self.prior.speed_prior_sigma_mps > 0.0 && self.prior.speed_prior_sigma_mps <= 50.0) {
            out.push(format!(
                "{prefix}.prior.speed_prior_sigma_mps must be in (0, 50], got {}",
                self.prior.speed_prior_sigma_mps
            ));
        }
        if !(self.prior.speed_prior_gate_sigma > 0.0 && self.prior.speed_prior_gate_sigma <= 100.0)
        {
            out.push(format!(
                "{prefix}.prior.speed_prior_gate_sigma must be in (0, 100], got {}",
                self.prior.speed_prior_gate_sigma
            ));
        }
        let ev = self.prior.speed_evidence_position_sigma_m;
        if !(0.0..=10.0).contains(&ev) {
            out.push(format!(
                "{prefix}.prior.speed_evidence_position_sigma_m must be in [0, 10], got {ev}"
            ));
        }
        if let Some(bad) = self
            .prior
            .speed_profile
            .iter()
            .find(|s| !(s[0].is_finite() && s[1].is_finite() && s[1].abs() <= 100.0))
        {
            out.push(format!(
                "{prefix}.prior.speed_profile steps must be finite (time s, speed ≤ 100 m/s), got {bad:?}"
            ));
        }
        if !(self.prior.track_sigma_m > 0.0 && self.prior.track_sigma_m.is_finite()) {
            out.push(format!(
                "{prefix}.prior.track_sigma_m must be > 0, got {}",
                self.prior.track_sigma_m
            ));
        }
        out
    }
}

/// One predicted state of the car (pad centre).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictedPoint {
    /// Time.
    pub t: Time,
    /// Pad centre, world frame, m.
    pub p_w: Vec3,
    /// Velocity, world frame, m/s.
    pub v_w: Vec3,
    /// Acceleration, world frame, m/s².
    pub a_w: Vec3,
    /// Heading, rad.
    pub heading: f64,
    /// Curvature, 1/m.
    pub curvature: f64,
    /// Predicted 1-σ lateral uncertainty (before snapping), m.
    pub lateral_sigma_m: f64,
}

impl PredictedPoint {
    const EMPTY: PredictedPoint = PredictedPoint {
        t: Time::ZERO,
        p_w: Vec3::new(0.0, 0.0, 0.0),
        v_w: Vec3::new(0.0, 0.0, 0.0),
        a_w: Vec3::new(0.0, 0.0, 0.0),
        heading: 0.0,
        curvature: 0.0,
        lateral_sigma_m: 0.0,
    };
}

/// What a track rests on: how many detections over how long.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrackEvidence {
    /// Time from the track's first detection to its last, s.
    pub span_s: f64,
    /// Detections in the track.
    pub detections: u32,
}

impl TrackEvidence {
    /// Evidence enough that only the filter's covariance counts.
    pub const AMPLE: TrackEvidence = TrackEvidence {
        span_s: f64::INFINITY,
        detections: u32::MAX,
    };

    /// The variance to give a speed estimate whose filter claims `var_filter`: at least that of a
    /// least-squares slope through this many detections over this span with position noise
    /// `position_sigma_m` (σ² · 12 / (N T²)); infinite below two detections or a zero span.
    pub fn speed_variance(&self, var_filter: f64, position_sigma_m: f64) -> f64 {
        let n = f64::from(self.detections);
        let floor = if self.detections < 2 || self.span_s.is_nan() || self.span_s <= 0.0 {
            f64::INFINITY
        } else {
            position_sigma_m * position_sigma_m * 12.0 / (n * self.span_s * self.span_s)
        };
        var_filter.max(if position_sigma_m > 0.0 { floor } else { 0.0 })
    }
}

/// Where a prediction starts: an estimator's state and covariance at its time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PredictionStart {
    /// The UKF's car-like state (x, y, φ, K, v, a).
    CarLike {
        /// Time of the state.
        t: Time,
        /// State.
        q: CarLikeState,
        /// Covariance.
        p: SMatrix<f64, 6, 6>,
        /// What the track rests on (weighs the estimated speed against a speed prior).
        evidence: TrackEvidence,
    },
    /// The LKF's linear state (x, ẋ, ẍ, y, ẏ, ÿ).
    Linear {
        /// Time of the state.
        t: Time,
        /// State.
        x: LinearState,
        /// Covariance.
        p: SMatrix<f64, 6, 6>,
    },
}

/// A predicted trajectory: evenly spaced points from the start time.
#[derive(Debug, Clone)]
pub struct CarPrediction {
    points: [PredictedPoint; MAX_POINTS],
    len: usize,
    step: Time,
}

impl CarPrediction {
    fn empty() -> Self {
        CarPrediction {
            points: [PredictedPoint::EMPTY; MAX_POINTS],
            len: 0,
            step: Time::from_millis(100),
        }
    }

    /// The predicted points.
    pub fn points(&self) -> &[PredictedPoint] {
        &self.points[..self.len]
    }

    /// Whether there is a prediction yet.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The predicted state at `t`: cubic Hermite on (p, v) between points, linear otherwise; the
    /// ends are held outside the predicted span. `None` before the first prediction.
    pub fn sample(&self, t: Time) -> Option<PredictedPoint> {
        if self.len == 0 {
            return None;
        }
        let first = &self.points[0];
        if t <= first.t {
            return Some(PredictedPoint { t, ..*first });
        }
        let i = ((t - first.t).as_nanos() / self.step.as_nanos()) as usize;
        if i + 1 >= self.len {
            return Some(PredictedPoint {
                t,
                ..self.points[self.len - 1]
            });
        }
        let (a, b) = (&self.points[i], &self.points[i + 1]);
        let h = self.step.as_secs_f64();
        let u = (t - a.t).as_secs_f64() / h;
        let (u2, u3) = (u * u, u * u * u);
        let p_w = a.p_w * (2.0 * u3 - 3.0 * u2 + 1.0)
            + a.v_w * (h * (u3 - 2.0 * u2 + u))
            + b.p_w * (-2.0 * u3 + 3.0 * u2)
            + b.v_w * (h * (u3 - u2));
        Some(PredictedPoint {
            t,
            p_w,
            v_w: a.v_w.lerp(&b.v_w, u),
            a_w: a.a_w.lerp(&b.a_w, u),
            heading: wrap_angle(a.heading + u * wrap_angle(b.heading - a.heading)),
            curvature: a.curvature + u * (b.curvature - a.curvature),
            lateral_sigma_m: a.lateral_sigma_m + u * (b.lateral_sigma_m - a.lateral_sigma_m),
        })
    }
}

/// The predictor.
#[derive(Debug, Clone)]
pub struct CarPredictor {
    config: PredictorConfig,
    noise: CarProcessNoise,
    track: Option<Track>,
    uses_regions: bool,
    pad_height_m: f64,
    prediction: CarPrediction,
    period: Time,
    next_update: Option<Time>,
    /// Arc length of the last prediction's start on the track: the hint for the next projection.
    last_start_s: Option<f64>,
}

impl CarPredictor {
    /// `track`: the known road for the prior (None: unknown road, no prior). `regions`: whether the
    /// five-region curvature machine fits the road (the MBZIRC 2017 figure 8).
    pub fn new(
        config: &PredictorConfig,
        noise: &CarProcessNoise,
        track: Option<Track>,
        regions: bool,
        pad_height_m: f64,
    ) -> Self {
        CarPredictor {
            config: config.clone(),
            noise: noise.clone(),
            uses_regions: regions && track.is_some(),
            track,
            pad_height_m,
            prediction: CarPrediction::empty(),
            period: Time::period_of_hz(config.rate_hz),
            next_update: None,
            last_start_s: None,
        }
    }

    /// Whether a new prediction is due at `now` (at the configured rate).
    pub fn is_due(&self, now: Time) -> bool {
        self.next_update.is_none_or(|t| now >= t)
    }

    /// The last prediction.
    pub fn prediction(&self) -> &CarPrediction {
        &self.prediction
    }

    /// Forget the prediction (e.g. when the estimator is re-initialised).
    pub fn clear(&mut self) {
        self.prediction.len = 0;
        self.next_update = None;
        self.last_start_s = None;
    }

    /// Recompute the prediction from `start` through `now + horizon` if one is due.
    pub fn update(&mut self, now: Time, start: &PredictionStart) {
        if !self.is_due(now) {
            return;
        }
        self.next_update = Some(now + self.period);
        self.predict(now, start);
    }

    /// Recompute the prediction unconditionally (Eq. 4).
    pub fn predict(&mut self, now: Time, start: &PredictionStart) {
        let step = Time::from_secs_f64(self.config.step_s);
        self.prediction.step = step;
        let t0 = match start {
            PredictionStart::CarLike { t, .. } | PredictionStart::Linear { t, .. } => *t,
        };
        let end = now + Time::from_secs_f64(self.config.horizon_s);
        let n = (((end - t0).as_nanos() / step.as_nanos()) as usize + 2).clamp(2, MAX_POINTS);
        self.prediction.len = n;
        match start {
            PredictionStart::CarLike { q, p, evidence, .. } => {
                self.roll_car_like(t0, q, p, evidence, n)
            }
            PredictionStart::Linear { x, p, .. } => self.roll_linear(t0, x, p, n),
        }
    }

    fn roll_linear(&mut self, t0: Time, x: &LinearState, p: &SMatrix<f64, 6, 6>, n: usize) {
        let h = self.prediction.step.as_secs_f64();
        let f = crate::car_model::linear_transition(h);
        let q = crate::car_model::linear_process_noise(&self.noise, h);
        let (mut x, mut p) = (*x, *p);
        for i in 0..n {
            let lateral = (0.5 * (p[(0, 0)] + p[(3, 3)])).max(0.0).sqrt();
            self.prediction.points[i] = PredictedPoint {
                t: t0 + Time(self.prediction.step.as_nanos() * i as i64),
                p_w: Vec3::new(x[0], x[3], self.pad_height_m),
                v_w: Vec3::new(x[1], x[4], 0.0),
                a_w: Vec3::new(x[2], x[5], 0.0),
                heading: x[4].atan2(x[1]),
                curvature: crate::car_model::linear_to_state(&x, 0.0).curvature,
                lateral_sigma_m: lateral,
            };
            x = f * x;
            p = f * p * f.transpose() + q;
        }
    }

    fn roll_car_like(
        &mut self,
        t0: Time,
        q0: &CarLikeState,
        p0: &SMatrix<f64, 6, 6>,
        evidence: &TrackEvidence,
        n: usize,
    ) {
        let h = self.prediction.step.as_secs_f64();
        let prior = &self.config.prior;
        let mut regions = (self.uses_regions && prior.curvature)
            .then(|| self.track.as_ref().and_then(Track::figure8_geometry))
            .flatten()
            .map(|g| {
                CurvatureStateMachine::new(g.radius_m, g.centre_distance_m, q0[X], q0[Y], q0[PHI])
            });
        let mut q = *q0;
        if let Some(m) = &regions {
            q[K] = m.curvature();
        }
        if prior.hold_speed && self.track.is_some() {
            q[A] = 0.0;
            if let Some(v) = prior.profile_speed(t0.as_secs_f64()) {
                q[V] = fused_speed(
                    q[V],
                    evidence.speed_variance(p0[(V, V)], prior.speed_evidence_position_sigma_m),
                    v,
                    prior.speed_prior_sigma_mps,
                    prior.speed_prior_gate_sigma,
                );
            }
        }
        // Lateral variance at the start: nᵀ P_xy n with n the left normal of the heading.
        let (sn, cs) = q0[PHI].sin_cos();
        let lat0 = sn * sn * p0[(X, X)] - 2.0 * sn * cs * p0[(X, Y)] + cs * cs * p0[(Y, Y)];
        let (p_phi, p_k, p_phik) = (p0[(PHI, PHI)], p0[(K, K)], p0[(PHI, K)]);
        // Snapping target: the track point the car reaches by driving the predicted distance along
        // the track from the start's projection (projecting each raw point instead would lose
        // along-track progress wherever the raw prediction runs inside or outside a curve).
        let along = match (&self.track, prior.snap) {
            (Some(track), true) => {
                // Local search from the last start (the car moved ≤ a few metres since), global
                // (heading-aligned, for the crossing of the figure 8) the first time.
                let s0 = match self.last_start_s {
                    Some(hint) => track.project(q0[X], q0[Y], hint),
                    None => track.project_global_aligned(q0[X], q0[Y], q0[PHI]),
                };
                self.last_start_s = Some(s0);
                let forward = (q0[PHI] - track.point(s0).heading).cos() >= 0.0;
                Some((s0, if forward { 1.0 } else { -1.0 }))
            }
            _ => None,
        };
        let mut travelled = 0.0;
        for i in 0..n {
            let tau = h * i as f64;
            let v = q[V].abs();
            // σ²_lat(τ) from the heading and curvature uncertainty and their process noise.
            let (vt, vt2) = (v * tau, v * v * tau * tau);
            let k_var = if regions.is_some() { 0.0 } else { p_k };
            let var = lat0
                + vt * vt * p_phi
                + vt * vt2 * p_phik
                + 0.25 * vt2 * vt2 * k_var
                + self.noise.heading_rate_psd * v * v * tau.powi(3) / 3.0
                + self.noise.curvature_rate_psd * v.powi(4) * tau.powi(5) / 20.0
                + self.noise.position_psd * tau;
            let mut point = q;
            if let (Some(track), Some((s0, dir))) = (&self.track, along) {
                let tp = track.point(s0 + dir * travelled);
                let (heading, curvature) = if dir > 0.0 {
                    (tp.heading, tp.curvature)
                } else {
                    (wrap_angle(tp.heading + std::f64::consts::PI), -tp.curvature)
                };
                let w = var / (var + prior.track_sigma_m * prior.track_sigma_m);
                point[X] += w * (tp.x - point[X]);
                point[Y] += w * (tp.y - point[Y]);
                point[PHI] = wrap_angle(point[PHI] + w * wrap_angle(heading - point[PHI]));
                point[K] += w * (curvature - point[K]);
            }
            self.prediction.points[i] = self.point_of(t0, i, &point, var.max(0.0).sqrt());
            let next = car_like_step(&q, h);
            travelled += (next[X] - q[X]).hypot(next[Y] - q[Y]);
            q = next;
            if let Some(m) = &mut regions {
                q[K] = m.update(q[X], q[Y], q[PHI]);
            }
        }
    }

    fn point_of(
        &self,
        t0: Time,
        i: usize,
        q: &CarLikeState,
        lateral_sigma_m: f64,
    ) -> PredictedPoint {
        let (sn, cs) = q[PHI].sin_cos();
        let (v, a_lat) = (q[V], q[V] * q[V] * q[K]);
        PredictedPoint {
            t: t0 + Time(self.prediction.step.as_nanos() * i as i64),
            p_w: Vec3::new(q[X], q[Y], self.pad_height_m),
            v_w: Vec3::new(v * cs, v * sn, 0.0),
            a_w: Vec3::new(q[A] * cs - a_lat * sn, q[A] * sn + a_lat * cs, 0.0),
            heading: q[PHI],
            curvature: q[K],
            lateral_sigma_m,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::car_model::car_like_from_state;
    use alight_msgs::CarState;

    fn start_on_track(track: &Track, s: f64, heading_error: f64) -> PredictionStart {
        let tp = track.point(s);
        let c = CarState {
            p_w: Vec3::new(tp.x, tp.y, 1.5),
            heading: tp.heading + heading_error,
            curvature: tp.curvature,
            speed: 15.0 / 3.6,
            accel: 0.0,
        };
        let mut p = SMatrix::<f64, 6, 6>::from_diagonal_element(1e-4);
        p[(PHI, PHI)] = 2e-3;
        p[(K, K)] = 1e-4;
        PredictionStart::CarLike {
            t: Time::ZERO,
            q: car_like_from_state(&c),
            p,
            evidence: TrackEvidence::AMPLE,
        }
    }

    /// Largest distance over 0–8 s between the prediction and the car driving the track exactly.
    fn worst_error(config: &PredictorConfig, s0: f64, heading_error: f64) -> f64 {
        let track = Track::mbzirc2017();
        let mut pr = CarPredictor::new(
            config,
            &CarProcessNoise::default(),
            Some(track.clone()),
            true,
            1.5,
        );
        pr.predict(Time::ZERO, &start_on_track(&track, s0, heading_error));
        (0..=80)
            .map(|i| {
                let t = i as f64 * 0.1;
                let truth = track.point(s0 + t * 15.0 / 3.6);
                let p = pr
                    .prediction()
                    .sample(Time::from_secs_f64(t))
                    .expect("predicted")
                    .p_w;
                (p.x - truth.x).hypot(p.y - truth.y)
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn the_prior_keeps_the_prediction_on_the_track_through_a_turn() {
        // Start on the straight 5 m before the right circle, heading 2° off.
        let plain = PredictorConfig {
            prior: TrackPriorConfig {
                curvature: false,
                snap: false,
                ..TrackPriorConfig::default()
            },
            ..PredictorConfig::default()
        };
        let curvature = PredictorConfig {
            prior: TrackPriorConfig {
                curvature: true,
                snap: false,
                ..TrackPriorConfig::default()
            },
            ..PredictorConfig::default()
        };
        let snap = PredictorConfig::default();
        let e_plain = worst_error(&plain, 11.5, 0.035);
        let e_curv = worst_error(&curvature, 11.5, 0.035);
        let e_snap = worst_error(&snap, 11.5, 0.035);
        assert!(e_plain > 5.0, "no prior: {e_plain}");
        assert!(
            e_curv < e_plain / 3.0,
            "curvature prior: {e_curv} vs {e_plain}"
        );
        assert!(
            e_snap < e_curv && e_snap < 0.5,
            "snapping: {e_snap} vs {e_curv}"
        );
    }

    #[test]
    fn sampling_interpolates_and_holds_the_ends() {
        let track = Track::mbzirc2017();
        let mut pr = CarPredictor::new(
            &PredictorConfig::default(),
            &CarProcessNoise::default(),
            None,
            false,
            1.5,
        );
        assert!(pr.prediction().sample(Time::ZERO).is_none());
        pr.predict(Time::from_secs_f64(0.05), &start_on_track(&track, 3.0, 0.0));
        let n = pr.prediction().points().len();
        assert!(n >= 83, "covers now + horizon: {n}");
        let a = pr
            .prediction()
            .sample(Time::from_secs_f64(1.0))
            .expect("predicted");
        let b = pr
            .prediction()
            .sample(Time::from_secs_f64(1.01))
            .expect("predicted");
        assert!(((b.p_w - a.p_w).norm() - 0.01 * 15.0 / 3.6).abs() < 1e-4);
        assert!(pr.is_due(Time::ZERO));
        pr.update(Time::ZERO, &start_on_track(&track, 3.0, 0.0));
        assert!(!pr.is_due(Time::from_millis(20)) && pr.is_due(Time::from_millis(34)));
    }

    #[test]
    fn the_speed_prior_is_weighed_against_the_estimate() {
        // A well-measured estimate near the profile: pulled toward it by the variances' ratio.
        let v = fused_speed(4.0, 0.09, 4.2, 0.3, 3.0);
        assert!((v - 4.1).abs() < 1e-12, "{v}");
        // An uncertain estimate: the profile wins almost entirely.
        assert!((fused_speed(3.0, 100.0, 4.2, 0.3, 30.0) - 4.2).abs() < 0.002);
        // No evidence at all (infinite variance): the profile, not NaN.
        assert_eq!(fused_speed(3.0, f64::INFINITY, 4.2, 0.3, 3.0), 4.2);
        // A car well off the profile refutes it: the estimate alone (gate 3 σ of √0.18 ≈ 1.27).
        assert_eq!(fused_speed(5.6, 0.09, 4.2, 0.3, 3.0), 5.6);
        // A perfect estimate ignores the prior.
        assert_eq!(fused_speed(5.0, 0.0, 4.2, 0.3, 3.0), 5.0);
    }

    #[test]
    fn a_short_track_cannot_claim_a_precise_speed() {
        let pos_sigma = 0.25;
        // One detection, or none in time: nothing known of the speed.
        let one = TrackEvidence {
            span_s: 0.0,
            detections: 1,
        };
        assert!(one.speed_variance(0.01, pos_sigma).is_infinite());
        // 30 detections over 1 s: σ² 12 / (N T²) = 0.0625 · 12 / 30 = 0.025 above a filter's 0.001.
        let second = TrackEvidence {
            span_s: 1.0,
            detections: 30,
        };
        assert!((second.speed_variance(0.001, pos_sigma) - 0.025).abs() < 1e-12);
        // Ten times the span: a hundred times less, and the filter's larger claim stands.
        let long = TrackEvidence {
            span_s: 10.0,
            detections: 30,
        };
        assert_eq!(long.speed_variance(0.01, pos_sigma), 0.01);
        assert_eq!(TrackEvidence::AMPLE.speed_variance(0.003, pos_sigma), 0.003);
        // With no position noise given, the floor is off.
        assert_eq!(one.speed_variance(0.01, 0.0), 0.01);
    }
}
