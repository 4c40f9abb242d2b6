//! `alight eval tick-cost`: the cost of the stack's tick — one call of the pilot's `update`
//! (for the mission: estimator, predictor, state machine, MPC and SO(3)) — measured call by call
//! over whole missions, because a p99 is what a real-time loop must budget for (criterion reports
//! no per-call percentiles).
//!
//! Each seed's mission runs on one thread with the pilot's calls timed around the call (the
//! pilot reads no clock); the trials run one after another so that they do not share a core.

use crate::scenario::Scenario;
use crate::trial::{Trial, TrialError, TrialOptions};
use alight_mission::Phase;
use serde::Serialize;
use std::collections::BTreeMap;

/// Quantiles of a set of call times, µs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CallTimes {
    /// Calls measured.
    pub calls: u64,
    /// Median, µs.
    pub median_us: f64,
    /// 99th percentile, µs.
    pub p99_us: f64,
    /// 99.9th percentile, µs.
    pub p999_us: f64,
    /// Slowest call, µs.
    pub max_us: f64,
}

impl CallTimes {
    fn of(ns: &mut [u32]) -> Option<CallTimes> {
        if ns.is_empty() {
            return None;
        }
        ns.sort_unstable();
        let at = |p: f64| f64::from(ns[((ns.len() - 1) as f64 * p).round() as usize]) / 1e3;
        Some(CallTimes {
            calls: ns.len() as u64,
            median_us: at(0.5),
            p99_us: at(0.99),
            p999_us: at(0.999),
            max_us: at(1.0),
        })
    }
}

/// The report of `alight eval tick-cost`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TickCostReport {
    /// Scenario name.
    pub scenario: String,
    /// Missions flown.
    pub seeds: u64,
    /// Every call.
    pub all: Option<CallTimes>,
    /// By the phase after the call.
    pub by_phase: BTreeMap<String, CallTimes>,
}

/// Fly `seeds` missions of `scenario` from `seed0`, timing every call of the pilot.
pub fn evaluate_tick_cost(
    scenario: &Scenario,
    seeds: u64,
    seed0: u64,
) -> Result<TickCostReport, TrialError> {
    let options = TrialOptions {
        time_pilot: true,
        ..TrialOptions::default()
    };
    let mut all: Vec<u32> = Vec::new();
    let mut by_phase: Vec<Vec<u32>> = vec![Vec::new(); Phase::ALL.len()];
    for seed in seed0..seed0.saturating_add(seeds) {
        let mut trial = Trial::with_options(scenario, seed, &options)?;
        while !trial.is_done() {
            trial.step();
        }
        for &(phase, ns) in trial.pilot_call_times() {
            all.push(ns);
            if let Some(v) = by_phase.get_mut(usize::from(phase)) {
                v.push(ns);
            }
        }
    }
    let by_phase = Phase::ALL
        .iter()
        .zip(by_phase.iter_mut())
        .filter_map(|(p, ns)| CallTimes::of(ns).map(|c| (p.name().to_string(), c)))
        .collect();
    Ok(TickCostReport {
        scenario: scenario.name.clone(),
        seeds,
        all: CallTimes::of(&mut all),
        by_phase,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_call_of_a_mission_is_counted() {
        let mut scenario = Scenario::default();
        scenario.arena.duration_s = 3.0;
        let r = evaluate_tick_cost(&scenario, 2, 1).expect("valid");
        let all = r.all.expect("calls");
        assert_eq!(all.calls, 600, "two 3 s missions at 100 Hz");
        assert!(all.median_us > 0.0 && all.median_us <= all.p99_us && all.p99_us <= all.max_us);
        let per_phase: u64 = r.by_phase.values().map(|c| c.calls).sum();
        assert_eq!(per_phase, all.calls);
        assert!(r.by_phase.contains_key("takeoff"));
    }
}
