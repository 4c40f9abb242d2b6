//! `alight eval estimation`: the car estimator variants of §6 against ground truth.
//!
//! For each seed and each altitude (4 m and 8 m by default) one `follow` trial is flown with the
//! MPC on the car's *true* trajectory and the UAV on its true state, so that every variant sees
//! the same flight and the same detections from the camera stand-in, and their errors are the
//! car estimator's own. Four shadow trackers consume those detections:
//! `lkf` (Eq. 1–2), `ukf` (Eq. 3), `ukf+curvature` (the five-region prior, §6.3) and
//! `ukf+curvature+snap` (plus snapping to the track, §6.4). On a road unknown in advance the
//! prior is off, so the last two equal `ukf`.
//!
//! Metrics per variant: RMS of the estimate's position, speed and heading error at 100 Hz (while
//! tracking); RMS of the prediction error at 1, 2, 4 and 8 s, taken at every new prediction (30 Hz)
//! and split by the true car's curvature at the predicted time: turns where |K| > 0.02 /m
//! (radius < 50 m), straights elsewhere.

use crate::scenario::{FollowSetpoint, Scenario, Task};
use crate::trial::{Trial, TrialError, CONTROL_PERIOD};
use alight_estimation::car_estimator::{CarTracker, EstimatorKind};
use alight_msgs::Time;
use alight_sim::track::wrap;
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;

/// The compared variants: (name, filter, curvature prior, snapping).
pub const VARIANTS: [(&str, EstimatorKind, bool, bool); 4] = [
    ("lkf", EstimatorKind::Lkf, false, false),
    ("ukf", EstimatorKind::Ukf, false, false),
    ("ukf+curvature", EstimatorKind::Ukf, true, false),
    ("ukf+curvature+snap", EstimatorKind::Ukf, true, true),
];

/// Prediction horizons, s.
pub const HORIZONS_S: [u32; 4] = [1, 2, 4, 8];

/// Curvature above which the car is in a turn, 1/m.
pub const TURN_CURVATURE: f64 = 0.02;

#[derive(Debug, Clone, Copy, Default)]
struct Rms {
    sum_sq: f64,
    n: u64,
}

impl Rms {
    fn add(&mut self, e: f64) {
        self.sum_sq += e * e;
        self.n += 1;
    }
    fn merge(&mut self, o: &Rms) {
        self.sum_sq += o.sum_sq;
        self.n += o.n;
    }
    fn value(&self) -> Option<f64> {
        (self.n > 0).then(|| (self.sum_sq / self.n as f64).sqrt())
    }
}

#[derive(Debug, Clone, Copy, Default)]
struct VariantAccumulator {
    position: Rms,
    speed: Rms,
    heading: Rms,
    ticks: u64,
    tracking_ticks: u64,
    /// [horizon][0 = straights, 1 = turns]
    prediction: [[Rms; 2]; 4],
}

impl VariantAccumulator {
    fn merge(&mut self, o: &VariantAccumulator) {
        self.position.merge(&o.position);
        self.speed.merge(&o.speed);
        self.heading.merge(&o.heading);
        self.ticks += o.ticks;
        self.tracking_ticks += o.tracking_ticks;
        for (a, b) in self.prediction.iter_mut().zip(&o.prediction) {
            a[0].merge(&b[0]);
            a[1].merge(&b[1]);
        }
    }

    fn report(&self) -> VariantReport {
        let split = |class: usize| -> BTreeMap<String, Option<f64>> {
            HORIZONS_S
                .iter()
                .zip(&self.prediction)
                .map(|(h, p)| (h.to_string(), p[class].value()))
                .collect()
        };
        VariantReport {
            position_rms_m: self.position.value(),
            speed_rms_mps: self.speed.value(),
            heading_rms_rad: self.heading.value(),
            tracking_fraction: (self.ticks > 0)
                .then(|| self.tracking_ticks as f64 / self.ticks as f64),
            prediction_error_m: PredictionErrors {
                turns: split(1),
                straights: split(0),
            },
        }
    }
}

/// RMS prediction error by horizon ("1", "2", "4", "8" s), m.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PredictionErrors {
    /// Where the true car is in a turn at the predicted time.
    pub turns: BTreeMap<String, Option<f64>>,
    /// Where it is on a straight.
    pub straights: BTreeMap<String, Option<f64>>,
}

/// The figures of one variant.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantReport {
    /// RMS of the horizontal position error of the estimate at `now`, m.
    pub position_rms_m: Option<f64>,
    /// RMS of the speed error, m/s.
    pub speed_rms_mps: Option<f64>,
    /// RMS of the heading error, rad.
    pub heading_rms_rad: Option<f64>,
    /// Fraction of the 100 Hz ticks with a confirmed track.
    pub tracking_fraction: Option<f64>,
    /// RMS prediction error at 1, 2, 4 and 8 s.
    pub prediction_error_m: PredictionErrors,
}

/// The report of `alight eval estimation`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EstimationReport {
    /// Scenario name.
    pub scenario: String,
    /// Number of seeds (per altitude).
    pub seeds: u64,
    /// The altitudes flown, m.
    pub altitudes_m: Vec<f64>,
    /// Whether the track prior was available (the road known in advance).
    pub prior_available: bool,
    /// Each variant over all altitudes.
    pub variants: BTreeMap<String, VariantReport>,
    /// Each variant per altitude (keys: the altitude in metres, e.g. "4", "8").
    pub by_altitude: BTreeMap<String, BTreeMap<String, VariantReport>>,
}

/// Evaluate the variants on `scenario` (its car, road, camera and estimator settings) for seeds
/// `seed0..seed0 + seeds` at each altitude. Trials run in parallel; the result does not depend on
/// the number of threads.
pub fn evaluate_estimation(
    scenario: &Scenario,
    seeds: u64,
    seed0: u64,
    altitudes_m: &[f64],
) -> Result<EstimationReport, TrialError> {
    let runs: Vec<(usize, u64)> = (0..altitudes_m.len())
        .flat_map(|a| (seed0..seed0 + seeds).map(move |s| (a, s)))
        .collect();
    let results: Vec<Result<[VariantAccumulator; 4], TrialError>> = runs
        .par_iter()
        .map(|&(a, seed)| run_one(scenario, altitudes_m[a], seed))
        .collect();
    let mut per_altitude = vec![[VariantAccumulator::default(); 4]; altitudes_m.len()];
    for (&(a, _), result) in runs.iter().zip(results) {
        let acc = result?;
        for (total, one) in per_altitude[a].iter_mut().zip(&acc) {
            total.merge(one);
        }
    }
    let mut overall = [VariantAccumulator::default(); 4];
    let mut by_altitude = BTreeMap::new();
    for (alt, accs) in altitudes_m.iter().zip(&per_altitude) {
        let mut map = BTreeMap::new();
        for (i, acc) in accs.iter().enumerate() {
            overall[i].merge(acc);
            map.insert(VARIANTS[i].0.to_string(), acc.report());
        }
        by_altitude.insert(format!("{alt}"), map);
    }
    let variants = VARIANTS
        .iter()
        .zip(&overall)
        .map(|(v, acc)| (v.0.to_string(), acc.report()))
        .collect();
    Ok(EstimationReport {
        scenario: scenario.name.clone(),
        seeds,
        altitudes_m: altitudes_m.to_vec(),
        prior_available: scenario.car.known_in_advance,
        variants,
        by_altitude,
    })
}

fn run_one(
    base: &Scenario,
    altitude_m: f64,
    seed: u64,
) -> Result<[VariantAccumulator; 4], TrialError> {
    let mut scenario = base.clone();
    scenario.task = Task::Follow;
    scenario.follow.altitude_m = altitude_m;
    scenario.follow.setpoint = FollowSetpoint::Truth;
    // The UAV's own state is the truth here, so that the car estimator's errors are its own
    // (`alight eval uav-estimation` measures the UAV's).
    scenario.estimator.uav.source = alight_estimation::uav_state::UavStateSource::Truth;
    let c = &scenario.car;
    let road = c.known_in_advance.then(|| c.track());
    let regions = road
        .as_ref()
        .is_some_and(|t| t.figure8_geometry().is_some());
    let mut trackers: Vec<CarTracker> = VARIANTS
        .iter()
        .map(|&(_, kind, curvature, snap)| {
            // The scenario's estimator as the stack flies it on the believed pad, without the
            // rules' speed profile (the variants compare the filters and the shape prior).
            let mut cfg = scenario.estimator.clone();
            cfg.pad_height_m = scenario.stack().pad.height_m;
            cfg.kind = kind;
            cfg.predictor.prior.curvature = curvature;
            cfg.predictor.prior.snap = snap;
            CarTracker::new(
                &cfg,
                if curvature || snap {
                    road.clone()
                } else {
                    None
                },
                regions,
            )
        })
        .collect();
    let mut trial = Trial::new(&scenario, seed)?;
    let mut acc = [VariantAccumulator::default(); 4];
    let pad = scenario.stack().pad.height_m;
    while !trial.is_done() {
        trial.step();
        // The detections handed over at the start of this period, and the time they were
        // handed over (the period's start).
        let now = trial.time() - CONTROL_PERIOD;
        let height = trial.uav_state().p_w.z - pad;
        let car = trial.world().car();
        for arrival in trial.arrived() {
            for t in trackers.iter_mut() {
                t.handle(&arrival.detection, height);
            }
        }
        let truth = car.interpolated_state(now);
        for (t, a) in trackers.iter_mut().zip(acc.iter_mut()) {
            let predicted = t.update(now);
            a.ticks += 1;
            if let Some(e) = t.estimate(now) {
                a.tracking_ticks += 1;
                a.position.add((e.p_w - truth.p_w).xy().norm());
                a.speed.add(e.speed - truth.speed);
                a.heading.add(wrap(e.heading - truth.heading));
            }
            if predicted {
                for (hi, h) in HORIZONS_S.iter().enumerate() {
                    let at = now + Time::from_secs_f64(f64::from(*h));
                    if let Some(p) = t.prediction().sample(at) {
                        let future = car.interpolated_state(at);
                        let class = usize::from(future.curvature.abs() > TURN_CURVATURE);
                        a.prediction[hi][class].add((p.p_w - future.p_w).xy().norm());
                    }
                }
            }
        }
    }
    Ok(acc)
}
