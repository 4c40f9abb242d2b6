//! `alight campaign`: many seeded trials of one scenario in parallel, one JSON line per trial as it
//! finishes (resumable, shardable across an array job), and a deterministic summary.
//!
//! - [`args`]: the flags ([`CampaignArgs`], embedded in the CLI as `Campaign(CampaignArgs)`).
//! - [`runner`]: the engine, generic over the trial function `seed → TrialReport or error`.
//! - [`results`]: the results file (`results.jsonl`): strict reading, whole-line appends, repair
//!   of a tail cut short by a crash.
//! - [`merge`]: the union of result files of shards, and what they cover.
//! - [`manifest`]: what a results file was made with (the fingerprint: scenario, camera,
//!   version) and what it is meant to cover; checked on resume and on merge.
//! - [`summary`]: the summary (counts, success rate, percentiles) as a table or JSON.
//!
//! `main.rs` calls [`run_campaign_cli`] with the trial function, or [`run_merge_cli`] for
//! `--merge`. Exit codes: 0 the campaign ran (failed landings are results), 1 some trial errored,
//! 2 bad arguments or an unusable file. Usage and file formats: `docs/campaign.md`.

pub mod args;
pub mod manifest;
pub mod merge;
pub mod results;
pub mod runner;
pub mod summary;

pub use args::{CampaignArgs, Shard};
pub use manifest::Fingerprint;

use alight_harness::report::TrialReport;
use runner::{run_campaign, write_summary, Plan};
use std::fmt;
use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
use summary::Summary;

/// A trial function: seed → the trial's report, or an error message (recorded, never fatal).
pub type TrialFn<'a> = dyn Fn(u64) -> Result<TrialReport, String> + Sync + 'a;

/// A campaign that cannot run, or a merge that cannot be done: bad arguments or an unusable file
/// (exit code 2). The message names the file and line where there is one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CampaignError {
    message: String,
}

impl CampaignError {
    /// An error with this message.
    pub fn new(message: impl Into<String>) -> Self {
        CampaignError {
            message: message.into(),
        }
    }
}

impl fmt::Display for CampaignError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for CampaignError {}

/// Exit code: a trial errored.
const EXIT_TRIAL_ERROR: u8 = 1;
/// Exit code: bad arguments, unusable files.
const EXIT_BAD_INPUT: u8 = 2;

/// The default campaign directory: `campaign-<scenario>`, with characters other than letters,
/// digits, `-`, `_` and `.` replaced by `_`.
pub fn default_dir(scenario_name: &str) -> PathBuf {
    let safe: String = scenario_name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    PathBuf::from(format!("campaign-{safe}"))
}

/// Prints the summary on stdout (a table, or one JSON line with `json`). A closed stdout is not a
/// panic.
fn print_summary(summary: &Summary, json: bool, files: &[String]) -> Result<(), String> {
    let mut text = if json {
        serde_json::to_string(summary).map_err(|e| format!("cannot write JSON: {e}"))? + "\n"
    } else {
        summary.to_text()
    };
    if !json {
        for f in files {
            text.push_str(&format!("  {f}\n"));
        }
    }
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(|e| format!("cannot write to stdout: {e}"))
}

fn warnings_note(n: usize) -> String {
    match n {
        0 => String::new(),
        1 => " (1 warning above)".to_string(),
        n => format!(" ({n} warnings above)"),
    }
}

// ─────────────────────────────────────────────────────────────────────────────────────────────────
// The entry points main.rs calls.
// ─────────────────────────────────────────────────────────────────────────────────────────────────

/// **Entry point for `alight campaign --scenario S --trials N …`** (main.rs): runs the campaign
/// with `run_trial` (seed → report; an `Err` is recorded for that seed, other trials go on) for the
/// scenario named `scenario_name` (the loaded scenario's name: it names the default directory and
/// is checked against the reports and the results file), whose results depend on `fingerprint`
/// (recorded in the directory's manifest; a directory made with another one is refused). Prints
/// the summary; returns the exit code. Delegates to [`run_merge_cli`] when `args` is a `--merge`.
pub fn run_campaign_cli(
    args: &CampaignArgs,
    run_trial: &TrialFn<'_>,
    fingerprint: &Fingerprint,
) -> ExitCode {
    ExitCode::from(campaign_cli(args, run_trial, fingerprint))
}

/// **Entry point for `alight campaign --merge FILES… [--out DIR] [--json]`** (main.rs): merges the
/// result files, prints their summary and, with `--out DIR`, writes `DIR/results.jsonl` (sorted by
/// seed; never over an existing file) and `DIR/summary.json`. Returns the exit code.
pub fn run_merge_cli(args: &CampaignArgs) -> ExitCode {
    ExitCode::from(merge_cli(args))
}

fn campaign_cli(args: &CampaignArgs, run_trial: &TrialFn<'_>, fingerprint: &Fingerprint) -> u8 {
    let scenario_name = fingerprint.scenario.as_str();
    if args.is_merge() {
        return merge_cli(args);
    }
    let Some(trials) = args.trials else {
        eprintln!("error: --trials is required");
        return EXIT_BAD_INPUT;
    };
    let jobs = args.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(usize::from)
            .unwrap_or(1)
    });
    let plan = Plan {
        scenario: scenario_name.to_string(),
        seed0: args.seed0,
        trials,
        shard: args.shard.unwrap_or(Shard::WHOLE),
        jobs,
        dir: args
            .out
            .clone()
            .unwrap_or_else(|| default_dir(scenario_name)),
        progress: true,
        fingerprint: fingerprint.clone(),
    };
    let run = match run_campaign(&plan, run_trial) {
        Ok(run) => run,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_BAD_INPUT;
        }
    };
    let files = [
        format!("results in {}", plan.results_path().display()),
        format!("summary in {}", plan.summary_path().display()),
    ];
    if let Err(e) = print_summary(&run.summary, args.json, &files) {
        eprintln!("error: {e}");
        return EXIT_TRIAL_ERROR;
    }
    eprintln!(
        "{} trials run now, {} taken from {}{}",
        run.ran,
        run.resumed,
        plan.results_path().display(),
        warnings_note(run.warnings.len())
    );
    if run.failures.is_empty() {
        return 0;
    }
    eprintln!(
        "error: {} trials errored; they have no result and run again on resume:",
        run.failures.len()
    );
    for f in &run.failures {
        eprintln!("  seed {}: {}", f.seed, f.message);
    }
    EXIT_TRIAL_ERROR
}

fn merge_cli(args: &CampaignArgs) -> u8 {
    let merged = match merge::merge_files(&args.merge) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_BAD_INPUT;
        }
    };
    let covered = match merge::check_coverage(&args.merge, &merged, args.allow_partial) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_BAD_INPUT;
        }
    };
    for p in &covered.problems {
        eprintln!("warning: partial merge (--allow-partial): {p}");
    }
    eprintln!(
        "merged {} results from {} files ({} duplicates dropped, {} conflicts: the first of each \
         seed kept){}",
        merged.reports.len(),
        args.merge.len(),
        merged.duplicates,
        merged.conflicts,
        warnings_note(merged.warnings.len() + covered.problems.len())
    );
    let mut summary = Summary::compute(None, &merged.reports, &[]);
    summary.coverage = Some(covered.coverage.clone());
    let mut files = Vec::new();
    if let Some(dir) = &args.out {
        match merge::write_merged(dir, &merged, covered.manifest.as_ref()) {
            Ok(path) => files.push(format!("results in {}", path.display())),
            Err(e) => {
                eprintln!("error: {e}");
                return EXIT_BAD_INPUT;
            }
        }
        let path = dir.join("summary.json");
        if let Err(e) = write_summary(&path, &summary) {
            eprintln!("error: {e}");
            return EXIT_BAD_INPUT;
        }
        files.push(format!("summary in {}", path.display()));
    }
    if let Err(e) = print_summary(&summary, args.json, &files) {
        eprintln!("error: {e}");
        return EXIT_TRIAL_ERROR;
    }
    0
}

/// Fakes for the tests: a deterministic trial function and temporary directories.
#[cfg(test)]
pub(crate) mod testing {
    use alight_harness::report::{Outcome, TrialReport};
    use std::collections::BTreeMap;
    use std::path::{Path, PathBuf};
    use std::sync::atomic::{AtomicU64, Ordering};

    fn mix(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A deterministic report for (scenario, seed): outcome and times from a hash of the seed.
    pub fn fake_report(scenario: &str, seed: u64) -> TrialReport {
        let h = mix(seed);
        let outcome = match h % 10 {
            0..=6 => Outcome::Landed,
            7 => Outcome::FellOff,
            8 => Outcome::Crashed,
            _ => Outcome::Timeout,
        };
        let u = |k: u64| (mix(h ^ k) % 100_000) as f64 / 100_000.0;
        let landed = outcome == Outcome::Landed;
        let landing = 20.0 + 100.0 * u(1);
        let mut phases = BTreeMap::new();
        phases.insert("takeoff".to_string(), 5.0 + u(2));
        phases.insert("follow".to_string(), 10.0 + 50.0 * u(3));
        if landed {
            phases.insert("descend".to_string(), 4.0 + u(4));
        }
        TrialReport {
            schema_version: alight_harness::SCHEMA_VERSION,
            scenario: scenario.to_string(),
            seed,
            task: "mission".to_string(),
            camera: "stand-in".to_string(),
            uav_state_source: "fused".to_string(),
            outcome,
            landing_time_s: landed.then_some(landing),
            touchdown_error_m: landed.then(|| 0.4 * u(5)),
            touchdown_relative_speed_mps: landed.then(|| 0.5 * u(6)),
            touchdown_detected_after_s: landed.then(|| 0.2 + 0.1 * u(8)),
            fall: None,
            oracle_landing_time_s: ((h >> 8) & 3 != 0).then(|| landing * (0.3 + 0.5 * u(7))),
            phases,
            phase_sequence: Vec::new(),
            metrics: BTreeMap::new(),
            belief_overrides: BTreeMap::new(),
            sim_time_s: if landed { landing } else { 900.0 },
            wall_time_s: 0.5,
        }
    }

    /// The fingerprint of the fake scenario.
    pub fn fake_fingerprint() -> crate::campaign::manifest::Fingerprint {
        crate::campaign::manifest::Fingerprint::new("fake", "name = \"fake\"\n", "stand-in")
    }

    static CALLS: AtomicU64 = AtomicU64::new(0);

    /// The fake trial of scenario `fake`; its wall time differs at every call.
    pub fn fake_trial(seed: u64) -> Result<TrialReport, String> {
        let n = CALLS.fetch_add(1, Ordering::Relaxed);
        Ok(TrialReport {
            wall_time_s: 0.25 + (n % 1000) as f64 / 1000.0,
            ..fake_report("fake", seed)
        })
    }

    /// A fresh directory under the system's temporary directory, removed on drop.
    pub struct TempDir(PathBuf);

    impl TempDir {
        pub fn new(name: &str) -> TempDir {
            static N: AtomicU64 = AtomicU64::new(0);
            let n = N.fetch_add(1, Ordering::Relaxed);
            let path = std::env::temp_dir().join(format!(
                "alight-campaign-test-{}-{n}-{name}",
                std::process::id()
            ));
            let _ = std::fs::remove_dir_all(&path);
            std::fs::create_dir_all(&path).expect("temporary directory");
            TempDir(path)
        }

        pub fn path(&self) -> &Path {
            &self.0
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::testing::{fake_fingerprint, fake_trial, TempDir};
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct TestCli {
        #[command(flatten)]
        args: CampaignArgs,
    }

    fn args(list: &[&str]) -> CampaignArgs {
        let mut all = vec!["alight-campaign"];
        all.extend_from_slice(list);
        TestCli::try_parse_from(all).unwrap().args
    }

    #[test]
    fn default_dir_is_named_after_the_scenario() {
        assert_eq!(default_dir("follow"), PathBuf::from("campaign-follow"));
        assert_eq!(
            default_dir("my road/2"),
            PathBuf::from("campaign-my_road_2")
        );
    }

    #[test]
    fn exit_codes_of_the_cli() {
        let dir = TempDir::new("cli");
        let out = dir.path().join("c");
        let out_s = out.to_string_lossy().into_owned();
        let ok = args(&[
            "--scenario",
            "fake",
            "--trials",
            "6",
            "--jobs",
            "2",
            "--out",
            &out_s,
            "--json",
        ]);
        assert_eq!(campaign_cli(&ok, &fake_trial, &fake_fingerprint()), 0);
        let summary: Summary =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary.trials, 6);

        // Some trial errors: exit 1, and the others still ran.
        let out2 = dir.path().join("c2");
        let out2_s = out2.to_string_lossy().into_owned();
        let a = args(&[
            "--scenario",
            "fake",
            "--trials",
            "6",
            "--out",
            &out2_s,
            "--seed0",
            "10",
        ]);
        let flaky = |seed: u64| {
            if seed == 12 {
                Err("boom".to_string())
            } else {
                fake_trial(seed)
            }
        };
        assert_eq!(campaign_cli(&a, &flaky, &fake_fingerprint()), 1);
        let summary: Summary =
            serde_json::from_str(&std::fs::read_to_string(out2.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!((summary.trials, summary.errors), (5, 1));
        assert_eq!(summary.errored_seeds, vec![12]);

        // An unusable directory: exit 2.
        let file = dir.path().join("plain-file");
        std::fs::write(&file, "x").unwrap();
        let file_s = file.to_string_lossy().into_owned();
        let a = args(&["--scenario", "fake", "--trials", "2", "--out", &file_s]);
        assert_eq!(campaign_cli(&a, &fake_trial, &fake_fingerprint()), 2);

        // Merge: the two campaigns are of the same scenario but of different seeds — refused
        // (exit 2) unless --allow-partial, and c2 has an errored seed.
        let r1 = out.join("results.jsonl").to_string_lossy().into_owned();
        let r2 = out2.join("results.jsonl").to_string_lossy().into_owned();
        let m = dir.path().join("merged").to_string_lossy().into_owned();
        assert_eq!(
            merge_cli(&args(&["--merge", &r1, &r2, "--out", &m, "--json"])),
            2
        );
        assert!(!dir.path().join("merged/results.jsonl").exists());
        assert_eq!(
            merge_cli(&args(&[
                "--merge",
                &r1,
                &r2,
                "--out",
                &m,
                "--json",
                "--allow-partial"
            ])),
            0
        );
        let merged: Summary = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("merged/summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(merged.trials, 11);
        let coverage = merged.coverage.expect("the merge says what it covers");
        assert!(!coverage.complete);
        // A complete campaign merges without the flag, and its merged directory resumes.
        let m1 = dir.path().join("merged1").to_string_lossy().into_owned();
        assert_eq!(merge_cli(&args(&["--merge", &r1, "--out", &m1])), 0);
        assert!(dir.path().join("merged1/campaign.json").exists());
        let resume = args(&[
            "--scenario",
            "fake",
            "--trials",
            "6",
            "--out",
            &m1,
            "--json",
        ]);
        let never = |_: u64| -> Result<alight_harness::report::TrialReport, String> {
            Err("must not run".to_string())
        };
        assert_eq!(campaign_cli(&resume, &never, &fake_fingerprint()), 0);
        // Merging into the same directory again would overwrite: exit 2, nothing lost.
        let before = std::fs::read_to_string(dir.path().join("merged/results.jsonl")).unwrap();
        assert_eq!(merge_cli(&args(&["--merge", &r1, "--out", &m])), 2);
        let after = std::fs::read_to_string(dir.path().join("merged/results.jsonl")).unwrap();
        assert_eq!(before, after);
        // Missing file: exit 2 (also through run_campaign_cli's delegation).
        let missing = dir
            .path()
            .join("missing.jsonl")
            .to_string_lossy()
            .into_owned();
        assert_eq!(
            campaign_cli(
                &args(&["--merge", &missing]),
                &fake_trial,
                &fake_fingerprint()
            ),
            2
        );
    }
}
