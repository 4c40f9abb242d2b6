//! The summary of a campaign: computed from the set of results sorted by seed, so that it does not
//! depend on completion order, `--jobs`, resuming or sharding. Only `wall_time_s` and
//! `trial_wall_time_s_total` are not deterministic.
//!
//! Percentiles use linear interpolation between closest ranks (Hyndman–Fan type 7, NumPy's
//! default): over n sorted values x₀ ≤ … ≤ xₙ₋₁, the p-quantile is at h = (n − 1)·p, i.e.
//! x⌊h⌋ + (h − ⌊h⌋)·(x⌊h⌋₊₁ − x⌊h⌋). The median is p = 0.5 (the mean of the two middle values when
//! n is even). A statistic over no values is `null`.

use super::manifest::Fingerprint;
use alight_harness::report::{Outcome, TrialReport};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Trial counts by outcome.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Outcomes {
    /// Landed.
    pub landed: usize,
    /// Fell off the pad.
    pub fell_off: usize,
    /// Crashed.
    pub crashed: usize,
    /// No landing within the time limit.
    pub timeout: usize,
    /// Tasks that flew to their end.
    #[serde(default)]
    pub completed: usize,
}

impl Outcomes {
    fn count(&mut self, outcome: Outcome) {
        match outcome {
            Outcome::Landed => self.landed += 1,
            Outcome::FellOff => self.fell_off += 1,
            Outcome::Crashed => self.crashed += 1,
            Outcome::Timeout => self.timeout += 1,
            Outcome::Completed => self.completed += 1,
        }
    }

    fn get(&self, outcome: Outcome) -> usize {
        match outcome {
            Outcome::Landed => self.landed,
            Outcome::FellOff => self.fell_off,
            Outcome::Crashed => self.crashed,
            Outcome::Timeout => self.timeout,
            Outcome::Completed => self.completed,
        }
    }
}

/// The limits the fell-off trials broke (a trial may count under several).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FallCauses {
    /// The UAV's centre beyond the pad's edge.
    pub off_pad: usize,
    /// Too fast across the roof.
    pub too_fast_across: usize,
    /// Too fast down.
    pub too_fast_down: usize,
    /// Too tilted.
    pub too_tilted: usize,
}

/// Landing-time statistics over landed trials, s.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LandingTimeStats {
    /// Fastest.
    pub min: Option<f64>,
    /// Median.
    pub median: Option<f64>,
    /// 90th percentile.
    pub p90: Option<f64>,
    /// Slowest.
    pub max: Option<f64>,
    /// Mean.
    pub mean: Option<f64>,
}

/// Median, 95th percentile and maximum.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TailStats {
    /// Median.
    pub median: Option<f64>,
    /// 95th percentile.
    pub p95: Option<f64>,
    /// Maximum.
    pub max: Option<f64>,
}

/// Landing time over the oracle's lower bound, over landed trials that have an oracle time.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RatioStats {
    /// Median.
    pub median: Option<f64>,
    /// 90th percentile.
    pub p90: Option<f64>,
    /// Number of trials with a ratio.
    pub n: usize,
}

/// Missing seeds listed at most in [`Coverage::missing_seeds`].
const MISSING_LISTED: usize = 20;

/// What a summary covers: the campaign's plan, the shards and the seeds whose results it holds,
/// and what made them. A plan's fields are `null` when it is not known (files without a manifest,
/// or of different plans, merged with `--allow-partial`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Coverage {
    /// Every seed of the plan's shards has a result (and, for a merge, every shard is there).
    pub complete: bool,
    /// First seed.
    pub seed0: Option<u64>,
    /// Trials of the whole campaign.
    pub trials: Option<u64>,
    /// N of the shards (1: the campaign unsharded).
    pub shard_count: Option<u64>,
    /// The shards (0-based) the results are of, ascending.
    pub shards: Vec<u64>,
    /// Seeds of those shards (a run), or of the whole campaign (a merge).
    pub seeds_planned: Option<u64>,
    /// Of them, those with a result.
    pub seeds_with_result: u64,
    /// Of them, those without (errored or not run).
    pub seeds_missing: Option<u64>,
    /// The first missing seeds, in trial order (at most 20).
    pub missing_seeds: Vec<u64>,
    /// Results of seeds outside the plan.
    pub outside_plan: u64,
    /// What made the results (`null`: not known).
    pub fingerprint: Option<Fingerprint>,
}

impl Coverage {
    /// The coverage of `reports` for the plan (`seed0`, `trials`, `shard_count`), over the seeds
    /// of `shards` (`None`: every seed of the campaign; [`Coverage::shards`] is then left empty
    /// for the caller to fill with the shards it has).
    pub fn of_plan(
        seed0: u64,
        trials: u64,
        shard_count: u64,
        shards: Option<&[u64]>,
        reports: &[TrialReport],
        fingerprint: Option<Fingerprint>,
    ) -> Coverage {
        let count = shard_count.max(1);
        let owned = |index: u64| shards.is_none_or(|s| s.contains(&(index % count)));
        let have: std::collections::BTreeSet<u64> = reports.iter().map(|r| r.seed).collect();
        let (mut planned, mut with, mut missing) = (0u64, 0u64, 0u64);
        let mut missing_seeds = Vec::new();
        for index in (0..trials).filter(|&i| owned(i)) {
            let seed = seed0.wrapping_add(index);
            planned += 1;
            if have.contains(&seed) {
                with += 1;
            } else {
                missing += 1;
                if missing_seeds.len() < MISSING_LISTED {
                    missing_seeds.push(seed);
                }
            }
        }
        let outside = reports
            .iter()
            .filter(|r| {
                let index = r.seed.wrapping_sub(seed0);
                index >= trials || !owned(index)
            })
            .count() as u64;
        let mut shards: Vec<u64> = shards.map(<[u64]>::to_vec).unwrap_or_default();
        shards.sort_unstable();
        shards.dedup();
        Coverage {
            complete: missing == 0 && outside == 0,
            seed0: Some(seed0),
            trials: Some(trials),
            shard_count: Some(count),
            shards,
            seeds_planned: Some(planned),
            seeds_with_result: with,
            seeds_missing: Some(missing),
            missing_seeds,
            outside_plan: outside,
            fingerprint,
        }
    }

    /// The coverage of results whose plan is not known.
    pub fn unknown_plan(reports: &[TrialReport], fingerprint: Option<Fingerprint>) -> Coverage {
        Coverage {
            complete: false,
            seeds_with_result: reports.len() as u64,
            fingerprint,
            ..Coverage::default()
        }
    }

    /// One line: what the results cover.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        match (self.seed0, self.trials, self.shard_count) {
            (Some(seed0), Some(trials), Some(n)) => {
                if n > 1 {
                    let list: Vec<String> = self.shards.iter().map(u64::to_string).collect();
                    let _ = write!(
                        s,
                        "shard{} {} of {n}, ",
                        if self.shards.len() == 1 { "" } else { "s" },
                        list.join(", ")
                    );
                }
                let _ = write!(
                    s,
                    "{} of {} seeds with a result (campaign: {trials} trials from seed {seed0})",
                    self.seeds_with_result,
                    self.seeds_planned.unwrap_or(0)
                );
                if let Some(m) = self.seeds_missing.filter(|&m| m > 0) {
                    let list: Vec<String> = self.missing_seeds.iter().map(u64::to_string).collect();
                    let more = if m as usize > self.missing_seeds.len() {
                        ", …"
                    } else {
                        ""
                    };
                    let _ = write!(s, "; {m} missing: {}{more}", list.join(", "));
                }
                if self.outside_plan > 0 {
                    let _ = write!(s, "; {} results outside the plan", self.outside_plan);
                }
            }
            _ => {
                let _ = write!(
                    s,
                    "{} results of an unknown plan (merged with --allow-partial)",
                    self.seeds_with_result
                );
            }
        }
        s.push_str(if self.complete {
            " — complete"
        } else {
            " — PARTIAL"
        });
        s
    }
}

/// The summary of a set of trials, as `--json` prints it and `summary.json` holds it. Field names
/// are an interface: add, never rename.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The writer's JSON schema version (`alight_harness::SCHEMA_VERSION`; 1 before the field).
    #[serde(default = "schema_v1")]
    pub schema_version: u32,
    /// Scenario name (`null` when there are no results, e.g. merging empty files).
    pub scenario: Option<String>,
    /// What the stack flew on (`fused`, `fc`, `truth`; `mixed` when the results differ; `null`
    /// without results).
    #[serde(default)]
    pub uav_state_source: Option<String>,
    /// Trials with a result (errored trials are not counted here but in `errors`).
    pub trials: usize,
    /// Landed / trials (`null` with no trials).
    pub success_rate: Option<f64>,
    /// Counts by outcome.
    pub outcomes: Outcomes,
    /// What the fell-off trials broke.
    #[serde(default)]
    pub fall_causes: FallCauses,
    /// Time to land from the start of the trial, over landed trials, s.
    pub landing_time_s: LandingTimeStats,
    /// Touchdown distance from the pad centre, over landed trials, m.
    pub touchdown_error_m: TailStats,
    /// Touchdown speed relative to the pad, over landed trials, m/s.
    pub touchdown_relative_speed_mps: TailStats,
    /// When the stack switched its motors off after the touchdown (its touchdown detection),
    /// over landed trials where it did within the magnets' hold, s.
    #[serde(default)]
    pub touchdown_detected_after_s: TailStats,
    /// Landed trials whose touchdown the stack did not detect within the hold.
    #[serde(default)]
    pub touchdown_undetected: usize,
    /// landing_time_s / oracle_landing_time_s, over landed trials with an oracle.
    pub oracle_ratio: RatioStats,
    /// Mean time per trial in each phase of the state machine, over all trials (a phase a trial
    /// never entered counts as 0 s), s.
    pub phases_mean_s: BTreeMap<String, f64>,
    /// Seeds of the trials that did not land, ascending.
    pub failed_trials: Vec<u64>,
    /// Trials whose trial function returned an error (they have no result).
    pub errors: usize,
    /// Seeds of those trials, ascending.
    pub errored_seeds: Vec<u64>,
    /// Sum of the trials' wall-clock times, s (not deterministic).
    pub trial_wall_time_s_total: f64,
    /// Median of the trials' wall-clock times, s (`null` with no trials; not deterministic).
    #[serde(default)]
    pub trial_wall_time_s_median: Option<f64>,
    /// Wall-clock time of this command, s (`null` for a merge; not deterministic).
    pub wall_time_s: Option<f64>,
    /// What the summary covers: plan, shards, seeds, fingerprint (`null` in summaries written
    /// before the field).
    #[serde(default)]
    pub coverage: Option<Coverage>,
}

fn schema_v1() -> u32 {
    1
}

/// The p-quantile (p in [0, 1]) of ascending `sorted` values by linear interpolation between closest
/// ranks (type 7); `None` when empty.
pub fn percentile(sorted: &[f64], p: f64) -> Option<f64> {
    let last = sorted.len().checked_sub(1)?;
    let h = last as f64 * p.clamp(0.0, 1.0);
    let lo = (h.floor() as usize).min(last);
    let hi = (lo + 1).min(last);
    let frac = h - lo as f64;
    if frac == 0.0 {
        return Some(sorted[lo]);
    }
    Some(sorted[lo] + frac * (sorted[hi] - sorted[lo]))
}

fn sorted_finite(values: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v
}

fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

fn tail_stats(v: &[f64]) -> TailStats {
    TailStats {
        median: percentile(v, 0.5),
        p95: percentile(v, 0.95),
        max: v.last().copied(),
    }
}

impl Summary {
    /// Summarises `reports` (any order: they are sorted by seed first) and the seeds whose trial
    /// errored. `scenario` names the campaign when there are no reports.
    pub fn compute(
        scenario: Option<&str>,
        reports: &[TrialReport],
        errored_seeds: &[u64],
    ) -> Summary {
        let mut reports: Vec<&TrialReport> = reports.iter().collect();
        reports.sort_by_key(|r| r.seed);
        let mut outcomes = Outcomes::default();
        let mut fall_causes = FallCauses::default();
        for r in &reports {
            outcomes.count(r.outcome);
            if let Some(f) = &r.fall {
                fall_causes.off_pad += usize::from(f.off_pad);
                fall_causes.too_fast_across += usize::from(f.too_fast_across);
                fall_causes.too_fast_down += usize::from(f.too_fast_down);
                fall_causes.too_tilted += usize::from(f.too_tilted);
            }
        }
        let landed: Vec<&TrialReport> = reports
            .iter()
            .copied()
            .filter(|r| r.outcome == Outcome::Landed)
            .collect();
        let landing = sorted_finite(landed.iter().filter_map(|r| r.landing_time_s));
        let error = sorted_finite(landed.iter().filter_map(|r| r.touchdown_error_m));
        let speed = sorted_finite(landed.iter().filter_map(|r| r.touchdown_relative_speed_mps));
        let detected = sorted_finite(landed.iter().filter_map(|r| r.touchdown_detected_after_s));
        let ratio = sorted_finite(landed.iter().filter_map(|r| {
            match (r.landing_time_s, r.oracle_landing_time_s) {
                (Some(t), Some(o)) if o > 0.0 => Some(t / o),
                _ => None,
            }
        }));
        // Phase means: sums in seed order, so the float result does not depend on completion order.
        let mut phases: BTreeMap<String, f64> = BTreeMap::new();
        for r in &reports {
            for (name, t) in &r.phases {
                *phases.entry(name.clone()).or_insert(0.0) += t;
            }
        }
        for t in phases.values_mut() {
            *t /= reports.len() as f64;
        }
        let mut errored: Vec<u64> = errored_seeds.to_vec();
        errored.sort_unstable();
        errored.dedup();
        let walls = sorted_finite(reports.iter().map(|r| r.wall_time_s));
        Summary {
            schema_version: alight_harness::SCHEMA_VERSION,
            scenario: reports
                .first()
                .map(|r| r.scenario.clone())
                .or_else(|| scenario.map(str::to_string)),
            uav_state_source: reports.first().map(|first| {
                if reports
                    .iter()
                    .all(|r| r.uav_state_source == first.uav_state_source)
                {
                    first.uav_state_source.clone()
                } else {
                    "mixed".to_string()
                }
            }),
            trials: reports.len(),
            success_rate: (!reports.is_empty())
                .then(|| outcomes.landed as f64 / reports.len() as f64),
            outcomes,
            fall_causes,
            landing_time_s: LandingTimeStats {
                min: landing.first().copied(),
                median: percentile(&landing, 0.5),
                p90: percentile(&landing, 0.9),
                max: landing.last().copied(),
                mean: mean(&landing),
            },
            touchdown_error_m: tail_stats(&error),
            touchdown_relative_speed_mps: tail_stats(&speed),
            touchdown_detected_after_s: tail_stats(&detected),
            touchdown_undetected: landed.len() - detected.len(),
            oracle_ratio: RatioStats {
                median: percentile(&ratio, 0.5),
                p90: percentile(&ratio, 0.9),
                n: ratio.len(),
            },
            phases_mean_s: phases,
            failed_trials: reports
                .iter()
                .filter(|r| r.outcome != Outcome::Landed)
                .map(|r| r.seed)
                .collect(),
            errors: errored.len(),
            errored_seeds: errored,
            trial_wall_time_s_total: reports.iter().map(|r| r.wall_time_s).sum(),
            trial_wall_time_s_median: percentile(&walls, 0.5),
            wall_time_s: None,
            coverage: None,
        }
    }

    /// This summary without its wall-clock fields: what must be identical across `--jobs`,
    /// resumes and shards + merge.
    #[cfg(test)]
    pub fn deterministic(&self) -> Summary {
        Summary {
            trial_wall_time_s_total: 0.0,
            trial_wall_time_s_median: None,
            wall_time_s: None,
            coverage: None,
            ..self.clone()
        }
    }

    /// The readable table printed without `--json`.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let name = self.scenario.as_deref().unwrap_or("—");
        let _ = writeln!(
            s,
            "alight campaign — scenario `{name}`, {} trials{}",
            self.trials,
            self.uav_state_source
                .as_deref()
                .map(|src| format!(", flown on the `{src}` UAV state"))
                .unwrap_or_default()
        );
        if let Some(c) = &self.coverage {
            let _ = writeln!(s, "  covers {}", c.to_text());
        }
        let rate = self
            .success_rate
            .map_or_else(|| "—".to_string(), |r| format!("{:.1}%", 100.0 * r));
        let _ = writeln!(s, "  success rate {rate}");
        let _ = writeln!(s, "  {:<10} {:>7} {:>7}", "outcome", "trials", "share");
        for o in Outcome::ALL {
            let n = self.outcomes.get(o);
            if o == Outcome::Completed && n == 0 {
                continue; // a task's outcome: only shown when there are some
            }
            let share = if self.trials > 0 {
                format!("{:.1}%", 100.0 * n as f64 / self.trials as f64)
            } else {
                "—".to_string()
            };
            let _ = writeln!(s, "  {:<10} {n:>7} {share:>7}", o.name());
        }
        if self.outcomes.fell_off > 0 {
            let c = &self.fall_causes;
            let _ = writeln!(
                s,
                "  fell off: {} off the pad, {} too fast across, {} too fast down, {} too tilted",
                c.off_pad, c.too_fast_across, c.too_fast_down, c.too_tilted
            );
        }
        if self.errors > 0 {
            let _ = writeln!(
                s,
                "  {:<10} {:>7}   seeds {}",
                "errors",
                self.errors,
                seeds(&self.errored_seeds)
            );
        }
        let c = |v: Option<f64>| v.map_or_else(|| "—".to_string(), |x| format!("{x:.3}"));
        let _ = writeln!(
            s,
            "  {:<32} {:>9} {:>9} {:>9} {:>9} {:>9}",
            "over landed trials", "min", "median", "p90", "p95", "max"
        );
        let lt = &self.landing_time_s;
        let _ = writeln!(
            s,
            "  {:<32} {:>9} {:>9} {:>9} {:>9} {:>9}",
            "landing time, s",
            c(lt.min),
            c(lt.median),
            c(lt.p90),
            "",
            c(lt.max)
        );
        for (label, t) in [
            ("touchdown error, m", &self.touchdown_error_m),
            (
                "touchdown relative speed, m/s",
                &self.touchdown_relative_speed_mps,
            ),
            (
                "touchdown detected after, s",
                &self.touchdown_detected_after_s,
            ),
        ] {
            let _ = writeln!(
                s,
                "  {label:<32} {:>9} {:>9} {:>9} {:>9} {:>9}",
                "",
                c(t.median),
                "",
                c(t.p95),
                c(t.max)
            );
        }
        if self.touchdown_undetected > 0 {
            let _ = writeln!(
                s,
                "  touchdown not detected (motors still on after the hold): {} landed trials",
                self.touchdown_undetected
            );
        }
        let _ = writeln!(
            s,
            "  {:<32} {:>9} {:>9} {:>9} {:>9} {:>9}",
            format!("landing time / oracle ({} trials)", self.oracle_ratio.n),
            "",
            c(self.oracle_ratio.median),
            c(self.oracle_ratio.p90),
            "",
            ""
        );
        if !self.phases_mean_s.is_empty() {
            let _ = writeln!(
                s,
                "  mean time per trial by phase (in the state machine's order), s"
            );
            let order = |name: &str| {
                alight_mission::Phase::ALL
                    .iter()
                    .position(|p| p.name() == name)
                    .unwrap_or(usize::MAX)
            };
            let mut phases: Vec<(&String, &f64)> = self.phases_mean_s.iter().collect();
            phases.sort_by_key(|(name, _)| order(name));
            for (phase, t) in phases {
                let _ = writeln!(s, "    {phase:<30} {t:>9.3}");
            }
        }
        if !self.failed_trials.is_empty() {
            let _ = writeln!(s, "  not landed: seeds {}", seeds(&self.failed_trials));
        }
        match self.wall_time_s {
            Some(w) => {
                let _ = writeln!(
                    s,
                    "  wall time {w:.1} s ({:.1} s of trials run now or before, median {} a trial)",
                    self.trial_wall_time_s_total,
                    self.trial_wall_time_s_median
                        .map_or_else(|| "—".to_string(), |m| format!("{m:.3} s"))
                );
            }
            None => {
                let _ = writeln!(
                    s,
                    "  {:.1} s of trials (wall time)",
                    self.trial_wall_time_s_total
                );
            }
        }
        s
    }
}

/// A short list of seeds: all of them up to 20, else the first 20 and a count.
fn seeds(v: &[u64]) -> String {
    const SHOWN: usize = 20;
    let head: Vec<String> = v.iter().take(SHOWN).map(u64::to_string).collect();
    if v.len() > SHOWN {
        format!("{} … ({} in all)", head.join(" "), v.len())
    } else {
        head.join(" ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::testing::fake_report;

    #[test]
    fn percentile_is_linear_interpolation_between_ranks() {
        assert_eq!(percentile(&[], 0.5), None);
        assert_eq!(percentile(&[3.0], 0.9), Some(3.0));
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(percentile(&v, 0.5), Some(2.5));
        assert_eq!(percentile(&v, 0.0), Some(1.0));
        assert_eq!(percentile(&v, 1.0), Some(4.0));
        let v: Vec<f64> = (1..=11).map(f64::from).collect();
        assert_eq!(percentile(&v, 0.5), Some(6.0));
        assert_eq!(percentile(&v, 0.9), Some(10.0));
        let p95 = percentile(&v, 0.95).unwrap();
        assert!((p95 - 10.5).abs() < 1e-12, "{p95}");
    }

    fn report(seed: u64, outcome: Outcome, t: Option<f64>, oracle: Option<f64>) -> TrialReport {
        TrialReport {
            outcome,
            landing_time_s: t,
            touchdown_error_m: t.map(|t| t / 100.0),
            touchdown_relative_speed_mps: t.map(|t| t / 1000.0),
            touchdown_detected_after_s: t.map(|_| 0.2),
            oracle_landing_time_s: oracle,
            ..fake_report("s", seed)
        }
    }

    #[test]
    fn summary_counts_and_stats_over_landed_trials() {
        let reports = vec![
            report(4, Outcome::Landed, Some(40.0), Some(20.0)),
            report(1, Outcome::Landed, Some(10.0), Some(10.0)),
            report(2, Outcome::Crashed, None, Some(5.0)),
            report(3, Outcome::Landed, Some(30.0), None),
            report(5, Outcome::Timeout, None, None),
            TrialReport {
                fall: Some(alight_sim::contact::FallCause {
                    error_m: 0.2,
                    horizontal_speed_mps: 0.3,
                    descent_speed_mps: 0.8,
                    tilt_deg: 31.0,
                    off_pad: false,
                    too_fast_across: false,
                    too_fast_down: false,
                    too_tilted: true,
                }),
                ..report(6, Outcome::FellOff, None, None)
            },
        ];
        let s = Summary::compute(Some("s"), &reports, &[9, 7]);
        assert_eq!(
            s.fall_causes,
            FallCauses {
                too_tilted: 1,
                ..FallCauses::default()
            }
        );
        assert!(s
            .to_text()
            .contains("0 off the pad, 0 too fast across, 0 too fast down, 1 too tilted"));
        assert_eq!(s.trials, 6);
        assert_eq!(s.success_rate, Some(0.5));
        assert_eq!(
            s.outcomes,
            Outcomes {
                landed: 3,
                fell_off: 1,
                crashed: 1,
                timeout: 1,
                completed: 0
            }
        );
        assert_eq!(s.landing_time_s.min, Some(10.0));
        assert_eq!(s.landing_time_s.median, Some(30.0));
        assert_eq!(s.landing_time_s.max, Some(40.0));
        assert_eq!(s.landing_time_s.mean, Some(80.0 / 3.0));
        assert_eq!(s.touchdown_error_m.median, Some(0.3));
        assert_eq!(s.oracle_ratio.n, 2);
        assert_eq!(s.oracle_ratio.median, Some(1.5));
        assert_eq!(s.failed_trials, vec![2, 5, 6]);
        assert_eq!(s.errors, 2);
        assert_eq!(s.errored_seeds, vec![7, 9]);
        let mut shuffled = reports.clone();
        shuffled.reverse();
        assert_eq!(Summary::compute(Some("s"), &shuffled, &[7, 9]), s);
        let text = s.to_text();
        assert!(
            text.contains("success rate 50.0%") && text.contains("errors"),
            "{text}"
        );
    }

    #[test]
    fn summary_json_has_the_documented_fields() {
        let s = Summary::compute(
            Some("s"),
            &[report(1, Outcome::Landed, Some(9.0), Some(3.0))],
            &[],
        );
        let v = serde_json::to_value(&s).unwrap();
        for key in [
            "trials",
            "success_rate",
            "outcomes",
            "landing_time_s",
            "touchdown_error_m",
            "oracle_ratio",
            "errors",
            "scenario",
        ] {
            assert!(v.get(key).is_some(), "{key}");
        }
        for key in ["landed", "fell_off", "crashed", "timeout"] {
            assert!(v["outcomes"][key].is_u64(), "{key}");
        }
        for key in ["min", "median", "p90", "max"] {
            assert!(v["landing_time_s"][key].is_f64(), "{key}");
        }
        assert!(v["touchdown_error_m"]["median"].is_f64());
        assert!(v["touchdown_error_m"]["p95"].is_f64());
        assert_eq!(v["oracle_ratio"]["median"], 3.0);
        let back: Summary = serde_json::from_value(v).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn empty_summary_is_nulls_not_a_panic() {
        let s = Summary::compute(None, &[], &[]);
        assert_eq!(s.trials, 0);
        let v = serde_json::to_value(&s).unwrap();
        assert!(v["success_rate"].is_null());
        assert!(v["landing_time_s"]["median"].is_null());
        assert!(v["oracle_ratio"]["median"].is_null());
        assert!(v["scenario"].is_null());
        let text = s.to_text();
        assert!(text.contains("0 trials"), "{text}");
        let s = Summary::compute(Some("x"), &[report(1, Outcome::Crashed, None, None)], &[]);
        assert_eq!(s.success_rate, Some(0.0));
        assert!(s.landing_time_s.min.is_none());
    }
}
