//! `alight eval uav-estimation`: §7's UAV state estimator against the simulator's truth, and the
//! naive alternative (the flight controller's odometry flown as it is) on the same seeds.
//!
//! Each seed's mission is flown as its scenario says (on the fused estimate by default), and
//! every control period two shadows of the stack's state source (`alight_mission::StateSource`)
//! take what the trial gives the stack's own — the §7 sensor messages that arrived, the phase and
//! the car estimate of the last period: one `fused` (with the default, the very estimate the
//! stack flies on), one `fc` (the naive stack: the odometry placed at the take-off point, its
//! compass offset uncorrected). Both are compared with the true state at the same time, from the
//! flight controller's first message on.
//!
//! Errors: horizontal and vertical position (RMS and max), velocity (RMS of the 3-D error), and
//! the height above the pad (the vertical error in the phases over the car: descend, align for
//! landing, land), overall, by phase, and by fault scenario.

use crate::scenario::Scenario;
use crate::trial::{Trial, TrialError};
use alight_estimation::uav_state::{UavEstimatorConfig, UavStateSource};
use alight_mission::{Phase, StateSource, UavSensors};
use alight_msgs::UavState;
use serde::Serialize;
use std::collections::BTreeMap;

/// Error statistics of one estimate over a set of ticks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorStats {
    /// Ticks compared.
    pub ticks: u64,
    /// Horizontal position error, RMS, m.
    pub horizontal_rms_m: f64,
    /// Horizontal position error, max, m.
    pub horizontal_max_m: f64,
    /// Vertical position error, RMS, m.
    pub vertical_rms_m: f64,
    /// Vertical position error, max (absolute), m.
    pub vertical_max_m: f64,
    /// Height-above-pad error (vertical error over the car), RMS, m; `null` without such ticks.
    pub height_above_pad_rms_m: Option<f64>,
    /// Velocity error (3-D), RMS, m/s.
    pub velocity_rms_mps: f64,
}

#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    n: u64,
    h2: f64,
    hmax: f64,
    v2: f64,
    vmax: f64,
    pad_n: u64,
    pad2: f64,
    vel2: f64,
}

impl Sums {
    fn add(&mut self, estimate: &UavState, truth: &UavState, over_pad: bool) {
        let d = estimate.p_w - truth.p_w;
        let h = d.xy().norm();
        self.n += 1;
        self.h2 += h * h;
        self.hmax = self.hmax.max(h);
        self.v2 += d.z * d.z;
        self.vmax = self.vmax.max(d.z.abs());
        if over_pad {
            self.pad_n += 1;
            self.pad2 += d.z * d.z;
        }
        self.vel2 += (estimate.v_w - truth.v_w).norm_squared();
    }

    fn merge(&mut self, o: &Sums) {
        self.n += o.n;
        self.h2 += o.h2;
        self.hmax = self.hmax.max(o.hmax);
        self.v2 += o.v2;
        self.vmax = self.vmax.max(o.vmax);
        self.pad_n += o.pad_n;
        self.pad2 += o.pad2;
        self.vel2 += o.vel2;
    }

    fn stats(&self) -> ErrorStats {
        let n = self.n.max(1) as f64;
        ErrorStats {
            ticks: self.n,
            horizontal_rms_m: (self.h2 / n).sqrt(),
            horizontal_max_m: self.hmax,
            vertical_rms_m: (self.v2 / n).sqrt(),
            vertical_max_m: self.vmax,
            height_above_pad_rms_m: (self.pad_n > 0)
                .then(|| (self.pad2 / self.pad_n as f64).sqrt()),
            velocity_rms_mps: (self.vel2 / n).sqrt(),
        }
    }
}

/// One estimate's errors: overall, by phase, by fault scenario.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EstimateErrors {
    /// Over every tick of the baseline scenario.
    #[serde(flatten)]
    pub all: ErrorStats,
    /// By the phase after the tick (names as in `trajectory.csv`).
    pub by_phase: BTreeMap<String, ErrorStats>,
    /// By fault scenario (every tick of its missions).
    pub by_fault: BTreeMap<String, ErrorStats>,
}

/// The report of `alight eval uav-estimation`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UavEstimationReport {
    /// Version of the JSON layout.
    pub schema_version: u32,
    /// The baseline scenario.
    pub scenario: String,
    /// Seeds per scenario.
    pub seeds: u64,
    /// What the stack flew on (`[estimator.uav] source` of the baseline: `fused`, `fc`,
    /// `truth`); the estimators' errors are against the truth either way.
    pub flown_on: &'static str,
    /// §7's fused estimate.
    #[serde(flatten)]
    pub fused: EstimateErrors,
    /// The flight controller's odometry flown directly.
    pub naive: EstimateErrors,
}

fn over_pad(phase: Option<Phase>) -> bool {
    matches!(
        phase,
        Some(Phase::Descend | Phase::AlignForLanding | Phase::Land)
    )
}

/// One mission's sums: (fused, naive), each overall and by phase index.
type MissionSums = ((Sums, [Sums; 10]), (Sums, [Sums; 10]));

fn fly(scenario: &Scenario, seed: u64) -> Result<MissionSums, TrialError> {
    let mut trial = Trial::new(scenario, seed)?;
    let start = trial.uav_state().p_w;
    let config = scenario.stack().estimator.uav;
    // Shadows of the stack's state source, fed exactly what the trial feeds it: with the
    // default `fused` the first is the very estimate the stack flies on.
    let with = |source| {
        StateSource::new(
            &UavEstimatorConfig {
                source,
                ..config.clone()
            },
            start,
            scenario.stack().pad.height_m,
        )
    };
    let mut previous_detections = Vec::with_capacity(16);
    let (mut fused_source, mut naive_source) =
        (with(UavStateSource::Fused), with(UavStateSource::Fc));
    let (mut fused, mut fused_phase) = (Sums::default(), [Sums::default(); 10]);
    let (mut plain, mut plain_phase) = (Sums::default(), [Sums::default(); 10]);
    while !trial.is_done() {
        let t = trial.time();
        let truth = *trial.uav_state();
        let range = trial.world().rangefinder();
        let before = trial.last_output().copied();
        let (phase, car) = (
            before.and_then(|o| o.phase),
            before.and_then(|o| o.car_estimate),
        );
        previous_detections.clear();
        previous_detections.extend_from_slice(trial.pilot_detections());
        trial.step();
        let sensors = UavSensors {
            odometry: trial.odometry(),
            fixes: trial.rtk_fixes(),
            range_m: range,
            detections: &previous_detections,
        };
        let f = fused_source.update(t, &sensors, phase, car.as_ref(), &truth);
        let n = naive_source.update(t, &sensors, phase, car.as_ref(), &truth);
        let now = trial.last_output().and_then(|o| o.phase);
        let i = now.map_or(0, Phase::index);
        let above = over_pad(now);
        if fused_source.last_estimate().is_some() {
            fused.add(&f, &truth, above);
            fused_phase[i].add(&f, &truth, above);
            plain.add(&n, &truth, above);
            plain_phase[i].add(&n, &truth, above);
        }
    }
    Ok(((fused, fused_phase), (plain, plain_phase)))
}

/// Fly `seeds` missions of `scenario` and of each of `faults` from `seed0`.
pub fn evaluate(
    scenario: &Scenario,
    faults: &[Scenario],
    seeds: u64,
    seed0: u64,
) -> Result<UavEstimationReport, TrialError> {
    use rayon::prelude::*;
    let run = |s: &Scenario| -> Result<MissionSums, TrialError> {
        let results: Vec<MissionSums> = (seed0..seed0 + seeds)
            .into_par_iter()
            .map(|seed| fly(s, seed))
            .collect::<Result<_, _>>()?;
        let mut total: MissionSums = Default::default();
        for ((f, fp), (n, np)) in &results {
            total.0 .0.merge(f);
            total.1 .0.merge(n);
            for k in 0..10 {
                total.0 .1[k].merge(&fp[k]);
                total.1 .1[k].merge(&np[k]);
            }
        }
        Ok(total)
    };
    let base = run(scenario)?;
    let by_phase = |sums: &[Sums; 10]| -> BTreeMap<String, ErrorStats> {
        Phase::ALL
            .iter()
            .zip(sums)
            .filter(|(_, s)| s.n > 0)
            .map(|(p, s)| (p.name().to_string(), s.stats()))
            .collect()
    };
    let mut fused = EstimateErrors {
        all: base.0 .0.stats(),
        by_phase: by_phase(&base.0 .1),
        by_fault: BTreeMap::new(),
    };
    let mut naive = EstimateErrors {
        all: base.1 .0.stats(),
        by_phase: by_phase(&base.1 .1),
        by_fault: BTreeMap::new(),
    };
    for f in faults {
        let r = run(f)?;
        fused.by_fault.insert(f.name.clone(), r.0 .0.stats());
        naive.by_fault.insert(f.name.clone(), r.1 .0.stats());
    }
    Ok(UavEstimationReport {
        schema_version: crate::SCHEMA_VERSION,
        scenario: scenario.name.clone(),
        seeds,
        flown_on: scenario.stack().estimator.uav.source.name(),
        fused,
        naive,
    })
}
