//! The campaign engine: run the seeds of a campaign (or of one shard) in a local rayon pool, append
//! one JSON line per trial as it finishes, resume from what the results file already holds, and
//! summarise. Generic over the trial function, so that it is tested with fake ones.

use super::args::Shard;
use super::manifest::{self, Fingerprint, Manifest};
use super::results::{read_results, same_result, Appender, Loaded, Tail};
use super::summary::{Coverage, Summary};
use super::CampaignError;
use alight_harness::report::TrialReport;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Scenario name: results of other scenarios in the results file are ignored.
    pub scenario: String,
    /// First seed.
    pub seed0: u64,
    /// Number of trials of the whole campaign (all shards).
    pub trials: u64,
    /// The shard this process runs.
    pub shard: Shard,
    /// Size of the thread pool (≥ 1).
    pub jobs: usize,
    /// Campaign directory.
    pub dir: PathBuf,
    /// Draw a progress bar on stderr (indicatif hides it when stderr is not a terminal).
    pub progress: bool,
    /// What the results depend on besides the seed (recorded in the manifest, checked on
    /// resume).
    pub fingerprint: Fingerprint,
}

impl Plan {
    /// `DIR/results.jsonl`, or `DIR/results.shard-I-of-N.jsonl` for a shard.
    pub fn results_path(&self) -> PathBuf {
        if self.shard.is_whole() {
            self.dir.join("results.jsonl")
        } else {
            self.dir.join(format!(
                "results.shard-{}-of-{}.jsonl",
                self.shard.index, self.shard.count
            ))
        }
    }

    /// `DIR/summary.json`, or `DIR/summary.shard-I-of-N.json` for a shard.
    pub fn summary_path(&self) -> PathBuf {
        if self.shard.is_whole() {
            self.dir.join("summary.json")
        } else {
            self.dir.join(format!(
                "summary.shard-{}-of-{}.json",
                self.shard.index, self.shard.count
            ))
        }
    }

    /// `DIR/campaign.json`, or `DIR/campaign.shard-I-of-N.json` for a shard: the manifest.
    pub fn manifest_path(&self) -> PathBuf {
        manifest::path_for(&self.results_path())
    }

    /// Whether `seed` is one of this process's trials. Trial `i` has the seed `seed0 + i` modulo
    /// 2⁶⁴ (after 2⁶⁴ − 1 comes 0), so any first seed runs any number of trials.
    pub fn owns(&self, seed: u64) -> bool {
        let index = seed.wrapping_sub(self.seed0);
        index < self.trials && self.shard.contains(index)
    }

    /// This process's seeds in trial order (`seed0 + i` modulo 2⁶⁴).
    pub fn seeds(&self) -> Result<Vec<u64>, CampaignError> {
        if self.trials > super::args::MAX_TRIALS {
            return Err(CampaignError::new(format!(
                "--trials must be at most {}, got {}",
                super::args::MAX_TRIALS,
                self.trials
            )));
        }
        Ok((self.shard.index..self.trials)
            .step_by(usize::try_from(self.shard.count).unwrap_or(usize::MAX))
            .map(|i| self.seed0.wrapping_add(i))
            .collect())
    }

    /// This plan's manifest.
    pub fn manifest(&self) -> Manifest {
        Manifest {
            schema_version: alight_harness::SCHEMA_VERSION,
            fingerprint: self.fingerprint.clone(),
            seed0: self.seed0,
            trials: self.trials,
            shard_index: self.shard.index,
            shard_count: self.shard.count,
        }
    }
}

/// A trial that returned an error (or panicked): it has no result and is retried on resume.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialFailure {
    /// Seed.
    pub seed: u64,
    /// What went wrong.
    pub message: String,
}

/// What a campaign run did.
#[derive(Debug, Clone)]
pub struct Run {
    /// The summary over every result of this campaign (resumed and new), also written to
    /// [`Plan::summary_path`].
    pub summary: Summary,
    /// Trials taken from the results file.
    pub resumed: usize,
    /// Trials run now that gave a result.
    pub ran: usize,
    /// Trials run now that errored.
    pub failures: Vec<TrialFailure>,
    /// Warnings printed on stderr (partial last line, ignored lines, conflicts).
    pub warnings: Vec<String>,
}

/// Keeps the results of `loaded` that belong to `plan`, by seed (the first line of a seed wins; a
/// later different one is a warning).
fn resumable(
    plan: &Plan,
    path: &Path,
    loaded: &Loaded,
    warnings: &mut Vec<String>,
) -> BTreeMap<u64, TrialReport> {
    let mut done: BTreeMap<u64, (usize, TrialReport)> = BTreeMap::new();
    let mut foreign = 0usize;
    for rec in &loaded.records {
        let r = &rec.report;
        if r.scenario != plan.scenario || !plan.owns(r.seed) {
            foreign += 1;
            continue;
        }
        match done.get(&r.seed) {
            None => {
                done.insert(r.seed, (rec.line, r.clone()));
            }
            Some((first, kept)) => {
                if !same_result(kept, r) {
                    warnings.push(format!(
                        "{}:{}: seed {} differs from line {first}; keeping line {first}",
                        path.display(),
                        rec.line,
                        r.seed
                    ));
                }
            }
        }
    }
    if foreign > 0 {
        warnings.push(format!(
            "{}: ignoring {foreign} lines of another scenario or outside this campaign's seeds{}",
            path.display(),
            if plan.shard.is_whole() {
                ""
            } else {
                " and shard"
            }
        ));
    }
    done.into_iter().map(|(seed, (_, r))| (seed, r)).collect()
}

struct Shared {
    appender: Appender,
    reports: Vec<TrialReport>,
    failures: Vec<TrialFailure>,
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".to_string()
    }
}

/// Runs one trial: never panics; checks that the report is the one asked for; returns its JSON
/// line and the report as read back from that line (so that a fresh result and a resumed one are
/// the same bits).
fn one_trial<F>(plan: &Plan, seed: u64, run_trial: &F) -> Result<(String, TrialReport), String>
where
    F: Fn(u64) -> Result<TrialReport, String> + Sync + ?Sized,
{
    let report = match catch_unwind(AssertUnwindSafe(|| run_trial(seed))) {
        Ok(Ok(r)) => r,
        Ok(Err(e)) => return Err(e),
        Err(payload) => return Err(format!("panicked: {}", panic_message(payload.as_ref()))),
    };
    if report.seed != seed || report.scenario != plan.scenario {
        return Err(format!(
            "the trial function returned scenario `{}` seed {} for scenario `{}` seed {seed}",
            report.scenario, report.seed, plan.scenario
        ));
    }
    let line = serde_json::to_string(&report).map_err(|e| format!("cannot write JSON: {e}"))?;
    let back = serde_json::from_str(&line).map_err(|e| format!("cannot read back JSON: {e}"))?;
    Ok((line, back))
}

fn progress_bar(plan: &Plan, len: u64, done: u64) -> ProgressBar {
    if !plan.progress {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template(
        "{elapsed_precise} [{bar:32}] {pos}/{len} trials, eta {eta} {msg}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_position(done);
    bar
}

/// Runs the campaign `plan` with `run_trial` (seed → report or error message): resumes from the
/// results file, runs the missing seeds on `plan.jobs` threads, appends each result as one line as
/// it finishes, writes and returns the summary. Errors are bad arguments or unusable files (exit
/// 2); trial errors are in [`Run::failures`].
pub fn run_campaign<F>(plan: &Plan, run_trial: &F) -> Result<Run, CampaignError>
where
    F: Fn(u64) -> Result<TrialReport, String> + Sync + ?Sized,
{
    let start = Instant::now();
    if plan.jobs == 0 {
        return Err(CampaignError::new("--jobs must be at least 1"));
    }
    if plan.jobs > super::args::MAX_JOBS {
        return Err(CampaignError::new(format!(
            "--jobs must be at most {}, got {}",
            super::args::MAX_JOBS,
            plan.jobs
        )));
    }
    let seeds = plan.seeds()?;
    std::fs::create_dir_all(&plan.dir)
        .map_err(|e| CampaignError::new(format!("cannot create {}: {e}", plan.dir.display())))?;
    let path = plan.results_path();
    // Results made with another scenario, camera or version are never resumed.
    let mut warnings = manifest::check_dir(&plan.dir, &path, &plan.fingerprint)?;
    let loaded = if path.exists() {
        read_results(&path)?
    } else {
        Loaded {
            records: Vec::new(),
            tail: Tail::Clean,
        }
    };
    let done = resumable(plan, &path, &loaded, &mut warnings);
    manifest::write(&plan.manifest_path(), &plan.manifest())?;
    let (appender, note) = Appender::open(&path, loaded.tail)?;
    warnings.splice(0..0, note);
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    let todo: Vec<u64> = seeds
        .iter()
        .copied()
        .filter(|s| !done.contains_key(s))
        .collect();
    let resumed = done.len();
    if resumed > 0 {
        eprintln!(
            "resuming from {}: {resumed} of {} trials done, {} to run",
            path.display(),
            seeds.len(),
            todo.len()
        );
    }

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(plan.jobs)
        .thread_name(|i| format!("alight-campaign-{i}"))
        .build()
        .map_err(|e| CampaignError::new(format!("cannot start {} threads: {e}", plan.jobs)))?;
    let bar = progress_bar(plan, seeds.len() as u64, resumed as u64);
    let shared = Mutex::new(Shared {
        appender,
        reports: Vec::with_capacity(todo.len()),
        failures: Vec::new(),
    });
    pool.install(|| {
        todo.par_iter().with_max_len(1).for_each(|&seed| {
            let result = one_trial(plan, seed, run_trial);
            // One lock for the line and the bookkeeping: lines never interleave.
            let mut guard = match shared.lock() {
                Ok(g) => g,
                Err(poisoned) => poisoned.into_inner(),
            };
            let failure = match result {
                Ok((line, report)) => match guard.appender.append(&line) {
                    Ok(()) => {
                        guard.reports.push(report);
                        None
                    }
                    Err(e) => Some(format!(
                        "cannot append to {}: {e}",
                        guard.appender.path().display()
                    )),
                },
                Err(message) => Some(message),
            };
            if let Some(message) = failure {
                bar.suspend(|| eprintln!("error: seed {seed}: {message}"));
                guard.failures.push(TrialFailure { seed, message });
            }
            bar.inc(1);
        });
    });
    bar.finish_and_clear();
    let shared = match shared.into_inner() {
        Ok(s) => s,
        Err(poisoned) => poisoned.into_inner(),
    };
    if let Err(e) = shared.appender.sync() {
        eprintln!("warning: cannot sync {}: {e}", path.display());
    }
    let ran = shared.reports.len();
    let mut failures = shared.failures;
    failures.sort_by_key(|f| f.seed);
    let mut reports: Vec<TrialReport> = done.into_values().chain(shared.reports).collect();
    reports.sort_by_key(|r| r.seed);
    let errored: Vec<u64> = failures.iter().map(|f| f.seed).collect();
    let mut summary = Summary::compute(Some(&plan.scenario), &reports, &errored);
    summary.wall_time_s = Some(start.elapsed().as_secs_f64());
    summary.coverage = Some(Coverage::of_plan(
        plan.seed0,
        plan.trials,
        plan.shard.count,
        Some(&[plan.shard.index]),
        &reports,
        Some(plan.fingerprint.clone()),
    ));
    write_summary(&plan.summary_path(), &summary)?;
    Ok(Run {
        summary,
        resumed,
        ran,
        failures,
        warnings,
    })
}

/// Writes `summary` as pretty JSON to `path` (through a temporary file and a rename, so that a
/// reader never sees half a summary).
pub fn write_summary(path: &Path, summary: &Summary) -> Result<(), CampaignError> {
    write_json_atomically(path, summary)
}

/// Writes `value` as pretty JSON to `path` through a temporary file and a rename: a reader sees
/// the old file or the whole new one, never half of it.
pub fn write_json_atomically(
    path: &Path,
    value: &impl serde::Serialize,
) -> Result<(), CampaignError> {
    let err = |e: String| CampaignError::new(format!("cannot write {}: {e}", path.display()));
    let mut text = serde_json::to_string_pretty(value).map_err(|e| err(e.to_string()))?;
    text.push('\n');
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, text).map_err(|e| err(e.to_string()))?;
    std::fs::rename(&tmp, path).map_err(|e| err(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::results::read_results;
    use crate::campaign::testing::{fake_fingerprint, fake_report, fake_trial, TempDir};

    fn plan(dir: &Path, trials: u64, jobs: usize, shard: Shard) -> Plan {
        Plan {
            scenario: "fake".to_string(),
            seed0: 1,
            trials,
            shard,
            jobs,
            dir: dir.to_path_buf(),
            progress: false,
            fingerprint: fake_fingerprint(),
        }
    }

    fn file_seeds(path: &Path) -> Vec<u64> {
        let mut s: Vec<u64> = read_results(path)
            .unwrap()
            .records
            .iter()
            .map(|r| r.report.seed)
            .collect();
        s.sort_unstable();
        s
    }

    #[test]
    fn seeds_of_shards_partition_the_campaign() {
        let p = Plan {
            seed0: 10,
            ..plan(Path::new("d"), 10, 1, Shard { index: 1, count: 3 })
        };
        assert_eq!(p.seeds().unwrap(), vec![11, 14, 17]);
        assert!(p.owns(14) && !p.owns(15) && !p.owns(9) && !p.owns(20));
        assert!(p.results_path().ends_with("results.shard-1-of-3.jsonl"));
        assert!(p.summary_path().ends_with("summary.shard-1-of-3.json"));
        let whole = plan(Path::new("d"), 4, 1, Shard::WHOLE);
        assert_eq!(whole.seeds().unwrap(), vec![1, 2, 3, 4]);
        assert!(whole.results_path().ends_with("results.jsonl"));
        // Seeds wrap: any first seed runs (`alight sim` takes any u64).
        let wrap = Plan {
            seed0: u64::MAX - 1,
            ..whole.clone()
        };
        assert_eq!(wrap.seeds().unwrap(), vec![u64::MAX - 1, u64::MAX, 0, 1]);
        assert!(wrap.owns(u64::MAX) && wrap.owns(0) && wrap.owns(1) && !wrap.owns(2));
        assert!(!wrap.owns(u64::MAX - 2));
        let huge = Plan {
            trials: u64::MAX,
            ..whole
        };
        assert!(huge.seeds().unwrap_err().to_string().contains("--trials"));
    }

    #[test]
    fn a_campaign_from_the_last_seed_runs_and_resumes() {
        let dir = TempDir::new("wrap");
        let p = Plan {
            seed0: u64::MAX,
            ..plan(dir.path(), 3, 2, Shard::WHOLE)
        };
        let run = run_campaign(&p, &fake_trial).unwrap();
        assert_eq!((run.ran, run.summary.trials), (3, 3));
        assert_eq!(file_seeds(&p.results_path()), vec![0, 1, u64::MAX]);
        let again = run_campaign(&p, &|_| Err("must not run".to_string())).unwrap();
        assert_eq!((again.resumed, again.ran), (3, 0));
        let c = again.summary.coverage.unwrap();
        assert!(c.complete && c.seeds_missing == Some(0), "{c:?}");
    }

    #[test]
    fn resuming_with_another_scenario_camera_or_version_is_refused() {
        let dir = TempDir::new("fingerprint");
        let p = plan(dir.path(), 4, 1, Shard::WHOLE);
        run_campaign(&p, &fake_trial).unwrap();
        let manifest = std::fs::read_to_string(dir.path().join("campaign.json")).unwrap();
        assert!(manifest.contains("scenario_sha256"), "{manifest}");
        let results = std::fs::read_to_string(p.results_path()).unwrap();
        let edited = Plan {
            fingerprint: Fingerprint::new("fake", "name = \"fake\"\n[wind]\n", "stand-in"),
            ..p.clone()
        };
        let rendered = Plan {
            fingerprint: Fingerprint::new("fake", "name = \"fake\"\n", "rendered"),
            ..p.clone()
        };
        let newer = Plan {
            fingerprint: Fingerprint {
                version: "99.0.0".to_string(),
                ..fake_fingerprint()
            },
            ..p.clone()
        };
        for (other, what) in [
            (edited, "scenario content"),
            (rendered, "camera `stand-in` vs `rendered`"),
            (newer, "alight version"),
        ] {
            let e = run_campaign(&other, &fake_trial).unwrap_err().to_string();
            assert!(
                e.contains(what) && e.contains("fresh --out") && e.contains("campaign.json"),
                "{e}"
            );
            assert_eq!(std::fs::read_to_string(p.results_path()).unwrap(), results);
        }
        // A shard of another scenario in the same directory is refused too.
        let shard = Plan {
            shard: Shard { index: 0, count: 2 },
            fingerprint: Fingerprint::new("fake", "other", "stand-in"),
            ..p.clone()
        };
        assert!(run_campaign(&shard, &fake_trial).is_err());
        // Results without a manifest (an older alight, or by hand) are refused.
        std::fs::remove_file(dir.path().join("campaign.json")).unwrap();
        let e = run_campaign(&p, &fake_trial).unwrap_err().to_string();
        assert!(
            e.contains("no manifest") && e.contains("fresh --out"),
            "{e}"
        );
        // The same fingerprint resumes.
        manifest::write(&p.manifest_path(), &p.manifest()).unwrap();
        let again = run_campaign(&p, &|_| Err("must not run".to_string())).unwrap();
        assert_eq!((again.resumed, again.ran), (4, 0));
    }

    #[test]
    fn jobs_1_and_2_give_the_same_summary_and_whole_lines() {
        let d1 = TempDir::new("jobs1");
        let d2 = TempDir::new("jobs2");
        let r1 = run_campaign(&plan(d1.path(), 40, 1, Shard::WHOLE), &fake_trial).unwrap();
        let r2 = run_campaign(&plan(d2.path(), 40, 2, Shard::WHOLE), &fake_trial).unwrap();
        assert_eq!(r1.ran, 40);
        assert_eq!(r2.ran, 40);
        assert_eq!(r1.summary.trials, 40);
        assert!(r1.summary.outcomes.landed > 0 && !r1.summary.failed_trials.is_empty());
        assert_eq!(r1.summary.deterministic(), r2.summary.deterministic());
        let no_wall = |rs: &[TrialReport]| -> Vec<TrialReport> {
            rs.iter()
                .map(|r| TrialReport {
                    wall_time_s: 0.0,
                    ..r.clone()
                })
                .collect()
        };
        let from_file = |d: &TempDir| {
            let mut rs: Vec<TrialReport> = read_results(&d.path().join("results.jsonl"))
                .unwrap()
                .records
                .into_iter()
                .map(|r| r.report)
                .collect();
            rs.sort_by_key(|r| r.seed);
            rs
        };
        assert_eq!(no_wall(&from_file(&d1)), no_wall(&from_file(&d2)));
        for d in [&d1, &d2] {
            let text = std::fs::read_to_string(d.path().join("results.jsonl")).unwrap();
            assert!(text.ends_with('\n'));
            assert_eq!(text.lines().count(), 40);
            assert_eq!(
                file_seeds(&d.path().join("results.jsonl")),
                (1..=40).collect::<Vec<_>>()
            );
            // Compared through JSON text both ways: serde_json's float parsing need not
            // round-trip every last bit.
            let on_disk: Summary = serde_json::from_str(
                &std::fs::read_to_string(d.path().join("summary.json")).unwrap(),
            )
            .unwrap();
            let in_memory: Summary =
                serde_json::from_str(&serde_json::to_string_pretty(&r1.summary).unwrap()).unwrap();
            assert_eq!(on_disk.deterministic(), in_memory.deterministic());
        }
    }

    #[test]
    fn resume_after_a_crash_mid_write() {
        let reference = TempDir::new("resume-ref");
        let full = run_campaign(&plan(reference.path(), 30, 2, Shard::WHOLE), &fake_trial).unwrap();

        // A crashed run: 12 whole lines in completion order, then half a line.
        let dir = TempDir::new("resume");
        let path = dir.path().join("results.jsonl");
        let mut text = String::new();
        for seed in [5u64, 1, 2, 9, 3, 4, 30, 7, 8, 6, 11, 10] {
            text.push_str(&serde_json::to_string(&fake_trial(seed).unwrap()).unwrap());
            text.push('\n');
        }
        let partial = serde_json::to_string(&fake_trial(12).unwrap()).unwrap();
        std::fs::write(&path, format!("{text}{}", &partial[..partial.len() / 2])).unwrap();
        let p = plan(dir.path(), 30, 2, Shard::WHOLE);
        manifest::write(&p.manifest_path(), &p.manifest()).unwrap();

        let calls = Mutex::new(Vec::new());
        let counting = |seed: u64| {
            calls.lock().unwrap().push(seed);
            fake_trial(seed)
        };
        let run = run_campaign(&plan(dir.path(), 30, 2, Shard::WHOLE), &counting).unwrap();
        assert_eq!(run.resumed, 12);
        assert_eq!(run.ran, 18);
        let mut called = calls.into_inner().unwrap();
        called.sort_unstable();
        let expected: Vec<u64> = (1..=30)
            .filter(|s| ![5, 1, 2, 9, 3, 4, 30, 7, 8, 6, 11, 10].contains(s))
            .collect();
        assert_eq!(called, expected, "only the missing seeds run");
        assert!(
            run.warnings.iter().any(|w| w.contains("partial last line")),
            "{:?}",
            run.warnings
        );
        assert_eq!(run.summary.deterministic(), full.summary.deterministic());

        // The whole lines written before the crash are kept byte for byte; the file is clean.
        let after = std::fs::read_to_string(&path).unwrap();
        assert!(after.starts_with(&text));
        assert!(after.ends_with('\n'));
        assert_eq!(after.lines().count(), 30);
        assert_eq!(file_seeds(&path), (1..=30).collect::<Vec<_>>());

        // Resuming a finished campaign runs nothing and changes nothing.
        let again = run_campaign(&plan(dir.path(), 30, 1, Shard::WHOLE), &|_| {
            Err("must not run".to_string())
        })
        .unwrap();
        assert_eq!((again.resumed, again.ran), (30, 0));
        assert_eq!(std::fs::read_to_string(&path).unwrap(), after);
        assert_eq!(again.summary.deterministic(), full.summary.deterministic());

        // Growing the campaign runs only the new seeds.
        let more = run_campaign(&plan(dir.path(), 35, 2, Shard::WHOLE), &fake_trial).unwrap();
        assert_eq!((more.resumed, more.ran), (30, 5));
        assert_eq!(more.summary.trials, 35);
    }

    #[test]
    fn resume_ignores_other_scenarios_and_seeds_and_keeps_their_lines() {
        let dir = TempDir::new("foreign");
        let path = dir.path().join("results.jsonl");
        let other = serde_json::to_string(&fake_report("other", 2)).unwrap();
        let outside = serde_json::to_string(&fake_trial(99).unwrap()).unwrap();
        let mine = serde_json::to_string(&fake_trial(3).unwrap()).unwrap();
        let mut conflicting = fake_trial(3).unwrap();
        conflicting.sim_time_s += 1.0;
        let conflicting = serde_json::to_string(&conflicting).unwrap();
        let head = format!("{other}\n{outside}\n{mine}\n{conflicting}\n");
        std::fs::write(&path, &head).unwrap();
        let p = plan(dir.path(), 5, 1, Shard::WHOLE);
        manifest::write(&p.manifest_path(), &p.manifest()).unwrap();
        let run = run_campaign(&plan(dir.path(), 5, 1, Shard::WHOLE), &fake_trial).unwrap();
        assert_eq!((run.resumed, run.ran), (1, 4));
        assert!(
            run.warnings.iter().any(|w| w.contains("ignoring 2 lines")),
            "{:?}",
            run.warnings
        );
        assert!(
            run.warnings.iter().any(|w| w.contains("seed 3 differs")),
            "{:?}",
            run.warnings
        );
        let after = std::fs::read_to_string(&path).unwrap();
        assert!(
            after.starts_with(&head),
            "lines of others are never rewritten"
        );
        assert_eq!(run.summary.scenario.as_deref(), Some("fake"));
        assert_eq!(run.summary.trials, 5);
    }

    #[test]
    fn garbage_in_the_results_file_is_an_error_and_the_file_is_untouched() {
        let dir = TempDir::new("garbage");
        let path = dir.path().join("results.jsonl");
        let text = format!(
            "{}\nthis is not json\n{}\n",
            serde_json::to_string(&fake_trial(1).unwrap()).unwrap(),
            serde_json::to_string(&fake_trial(2).unwrap()).unwrap()
        );
        std::fs::write(&path, &text).unwrap();
        let p = plan(dir.path(), 5, 1, Shard::WHOLE);
        manifest::write(&p.manifest_path(), &p.manifest()).unwrap();
        let e = run_campaign(&p, &fake_trial).unwrap_err();
        assert!(e.to_string().contains("results.jsonl:2:"), "{e}");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
    }

    #[test]
    fn trial_errors_and_panics_are_recorded_and_retried_on_resume() {
        let dir = TempDir::new("errors");
        let flaky = |seed: u64| match seed {
            4 => Err("the mission could not start".to_string()),
            7 => panic!("a bug in the trial"),
            9 => Ok(fake_trial(8)?), // the wrong seed
            _ => fake_trial(seed),
        };
        let run = run_campaign(&plan(dir.path(), 10, 2, Shard::WHOLE), &flaky).unwrap();
        assert_eq!(run.ran, 7);
        assert_eq!(
            run.failures.iter().map(|f| f.seed).collect::<Vec<_>>(),
            vec![4, 7, 9]
        );
        assert!(run.failures[0].message.contains("could not start"));
        assert!(run.failures[1]
            .message
            .contains("panicked: a bug in the trial"));
        assert!(run.failures[2]
            .message
            .contains("seed 8 for scenario `fake` seed 9"));
        assert_eq!(run.summary.errors, 3);
        assert_eq!(run.summary.errored_seeds, vec![4, 7, 9]);
        assert_eq!(run.summary.trials, 7);
        assert_eq!(
            file_seeds(&dir.path().join("results.jsonl")),
            vec![1, 2, 3, 5, 6, 8, 10]
        );

        let fixed = run_campaign(&plan(dir.path(), 10, 2, Shard::WHOLE), &fake_trial).unwrap();
        assert_eq!((fixed.resumed, fixed.ran), (7, 3));
        assert_eq!(fixed.summary.errors, 0);
        let reference = TempDir::new("errors-ref");
        let clean =
            run_campaign(&plan(reference.path(), 10, 1, Shard::WHOLE), &fake_trial).unwrap();
        assert_eq!(fixed.summary.deterministic(), clean.summary.deterministic());
    }

    #[test]
    fn unusable_directory_is_an_error() {
        let dir = TempDir::new("notadir");
        let file = dir.path().join("file");
        std::fs::write(&file, "x").unwrap();
        let e = run_campaign(&plan(&file, 3, 1, Shard::WHOLE), &fake_trial).unwrap_err();
        assert!(e.to_string().contains("file"), "{e}");
        let e = run_campaign(&plan(dir.path(), 3, 0, Shard::WHOLE), &fake_trial).unwrap_err();
        assert!(e.to_string().contains("--jobs"), "{e}");
        let e = run_campaign(&plan(dir.path(), 3, 100_000, Shard::WHOLE), &fake_trial).unwrap_err();
        assert!(e.to_string().contains("--jobs must be at most 256"), "{e}");
    }
}
