//! `alight eval precision-landing`: does an unmodified autopilot's precision landing, fed
//! alight's `LANDING_TARGET` (perception, car tracker, prediction; no commands), land on the car?
//! Flown in the deterministic loopback (`crate::mavlink_loop`, `landing_target`) against the
//! emulated PX4 AUTO.PRECLAND and ArduCopter LAND with `PLND_ENABLED` (`alight_mavlink::precland`),
//! on a scenario with its car's speed set to each speed asked for. Seeds run in parallel.

use crate::mavlink_loop::{fly, LoopOptions};
use crate::report::Outcome;
use crate::scenario::Scenario;
use crate::trial::TrialError;
use alight_mavlink::AutopilotKind;
use rayon::prelude::*;
use serde::Serialize;

/// One autopilot at one speed.
#[derive(Debug, Clone, Serialize)]
pub struct PrecisionLandingCell {
    /// `px4` or `ardupilot`.
    pub autopilot: String,
    /// The car's speed, km/h.
    pub car_speed_kmh: f64,
    /// Flights.
    pub trials: usize,
    /// … landed on the pad.
    pub landed: usize,
    /// … crashed (the ground, or the car's body from the side).
    pub crashed: usize,
    /// … reached the roof outside the limits.
    pub fell_off: usize,
    /// … still in the air 60 s after the switch (or the operator never switched).
    pub not_landed: usize,
    /// Median time from the switch to the touchdown over the landings, s.
    pub median_switch_to_touchdown_s: Option<f64>,
    /// Median distance from the pad's centre at touchdown, m.
    pub median_touchdown_error_m: Option<f64>,
}

/// The evaluation.
#[derive(Debug, Clone, Serialize)]
pub struct PrecisionLandingReport {
    /// The scenario (its car's speed replaced).
    pub scenario: String,
    /// First seed.
    pub seed0: u64,
    /// One per autopilot and speed.
    pub cells: Vec<PrecisionLandingCell>,
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    v.sort_by(f64::total_cmp);
    (!v.is_empty()).then(|| v[v.len() / 2])
}

/// Fly `seeds` seeds from `seed0` for each autopilot and speed.
pub fn evaluate_precision_landing(
    scenario: &Scenario,
    speeds_kmh: &[f64],
    seeds: u64,
    seed0: u64,
) -> Result<PrecisionLandingReport, TrialError> {
    let mut cells = Vec::new();
    for kind in [AutopilotKind::Px4, AutopilotKind::Ardupilot] {
        for &kmh in speeds_kmh {
            let mut s = scenario.clone();
            for step in &mut s.car.speed_profile {
                step.speed_kmh = kmh;
            }
            let options = LoopOptions {
                landing_target: true,
                ..LoopOptions::clean(kind)
            };
            let reports = (seed0..seed0 + seeds)
                .into_par_iter()
                .map(|seed| fly(&s, seed, &options))
                .collect::<Result<Vec<_>, _>>()?;
            let count = |o: Outcome| reports.iter().filter(|r| r.outcome == o).count();
            let landed: Vec<_> = reports
                .iter()
                .filter(|r| r.outcome == Outcome::Landed)
                .collect();
            cells.push(PrecisionLandingCell {
                autopilot: kind.name().to_string(),
                car_speed_kmh: kmh,
                trials: reports.len(),
                landed: landed.len(),
                crashed: count(Outcome::Crashed),
                fell_off: count(Outcome::FellOff),
                not_landed: reports.len()
                    - landed.len()
                    - count(Outcome::Crashed)
                    - count(Outcome::FellOff),
                median_switch_to_touchdown_s: median(
                    landed
                        .iter()
                        .filter_map(|r| Some(r.landing_time_s? - r.precision_landing_from_s?))
                        .collect(),
                ),
                median_touchdown_error_m: median(
                    landed.iter().filter_map(|r| r.touchdown_error_m).collect(),
                ),
            });
        }
    }
    Ok(PrecisionLandingReport {
        scenario: scenario.name.clone(),
        seed0,
        cells,
    })
}
