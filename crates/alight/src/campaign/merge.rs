//! `alight campaign --merge FILES…`: the union of result files by (scenario, seed).
//!
//! Files are read in command-line order, lines in file order; the first result of a seed is kept.
//! A later identical result (equal but for the wall-clock time) is dropped silently; a later
//! different one is a conflict, reported on stderr, and dropped. Results of more than one scenario
//! are an error naming them. A file's unterminated last line that is not a result (a shard that
//! crashed mid-write) is ignored with a warning; any other bad line is an error naming the file and
//! line.

use super::results::{read_results, same_result, Tail};
use super::CampaignError;
use alight_harness::report::TrialReport;
use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// The union of result files.
#[derive(Debug, Clone, PartialEq)]
pub struct Merged {
    /// The results, one per seed, sorted by seed.
    pub reports: Vec<TrialReport>,
    /// Their lines as read (same order).
    pub lines: Vec<String>,
    /// Later results of a seed identical to the kept one.
    pub duplicates: usize,
    /// Later results of a seed that differ from the kept one (kept: the first).
    pub conflicts: usize,
    /// Warnings printed on stderr.
    pub warnings: Vec<String>,
}

/// A kept result: file, line, report, line text.
type Kept = (PathBuf, usize, TrialReport, String);

/// Merges `paths` (see the module docs).
pub fn merge_files(paths: &[PathBuf]) -> Result<Merged, CampaignError> {
    // scenario → (first file naming it, seed → the kept result and where it was read)
    let mut by_scenario: BTreeMap<String, (PathBuf, BTreeMap<u64, Kept>)> = BTreeMap::new();
    let mut duplicates = 0;
    let mut conflicts = 0;
    let mut warnings = Vec::new();
    for path in paths {
        let loaded = read_results(path)?;
        if let Tail::Partial { line, .. } = loaded.tail {
            warnings.push(format!(
                "{}:{line}: ignoring a partial last line (a write cut short?)",
                path.display()
            ));
        }
        for rec in loaded.records {
            let (_, seeds) = by_scenario
                .entry(rec.report.scenario.clone())
                .or_insert_with(|| (path.clone(), BTreeMap::new()));
            match seeds.get(&rec.report.seed) {
                None => {
                    seeds.insert(
                        rec.report.seed,
                        (path.clone(), rec.line, rec.report, rec.text),
                    );
                }
                Some((file, line, kept, _)) => {
                    if same_result(kept, &rec.report) {
                        duplicates += 1;
                    } else {
                        conflicts += 1;
                        warnings.push(format!(
                            "conflict: {}:{} (seed {}) differs from {}:{line}; keeping {}:{line}",
                            path.display(),
                            rec.line,
                            rec.report.seed,
                            file.display(),
                            file.display()
                        ));
                    }
                }
            }
        }
    }
    if by_scenario.len() > 1 {
        let names: Vec<String> = by_scenario
            .iter()
            .map(|(name, (file, _))| format!("`{name}` (first in {})", file.display()))
            .collect();
        return Err(CampaignError::new(format!(
            "cannot merge results of different scenarios: {}",
            names.join(", ")
        )));
    }
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    let (reports, lines) = by_scenario
        .into_values()
        .flat_map(|(_, seeds)| seeds.into_values().map(|(_, _, r, text)| (r, text)))
        .unzip();
    Ok(Merged {
        reports,
        lines,
        duplicates,
        conflicts,
        warnings,
    })
}

/// Writes merged results to `dir/results.jsonl`, sorted by seed, each line as it was read; refuses
/// to overwrite an existing file (it may be one of the inputs).
pub fn write_merged(dir: &Path, merged: &Merged) -> Result<PathBuf, CampaignError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| CampaignError::new(format!("cannot create {}: {e}", dir.display())))?;
    let path = dir.join("results.jsonl");
    let mut text = String::new();
    for line in &merged.lines {
        text.push_str(line);
        text.push('\n');
    }
    let mut file = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&path)
        .map_err(|e| {
            CampaignError::new(format!(
                "cannot write {} (the merge never overwrites a results file): {e}",
                path.display()
            ))
        })?;
    file.write_all(text.as_bytes())
        .and_then(|()| file.sync_data())
        .map_err(|e| CampaignError::new(format!("cannot write {}: {e}", path.display())))?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::args::Shard;
    use crate::campaign::results::read_results;
    use crate::campaign::runner::{run_campaign, Plan};
    use crate::campaign::summary::Summary;
    use crate::campaign::testing::{fake_report, fake_trial, TempDir};

    fn plan(dir: &Path, trials: u64, jobs: usize, shard: Shard) -> Plan {
        Plan {
            scenario: "fake".to_string(),
            seed0: 3,
            trials,
            shard,
            jobs,
            dir: dir.to_path_buf(),
            progress: false,
        }
    }

    fn lines(reports: &[TrialReport]) -> String {
        reports
            .iter()
            .map(|r| serde_json::to_string(r).unwrap() + "\n")
            .collect()
    }

    #[test]
    fn three_shards_merged_equal_one_run() {
        let single_dir = TempDir::new("single");
        let single =
            run_campaign(&plan(single_dir.path(), 31, 2, Shard::WHOLE), &fake_trial).unwrap();

        let dir = TempDir::new("shards");
        let mut files = Vec::new();
        let mut all_seeds = Vec::new();
        for index in 0..3 {
            let shard = Shard { index, count: 3 };
            let run = run_campaign(
                &plan(dir.path(), 31, 1 + index as usize % 2, shard),
                &fake_trial,
            )
            .unwrap();
            let file = dir.path().join(format!("results.shard-{index}-of-3.jsonl"));
            let seeds: Vec<u64> = read_results(&file)
                .unwrap()
                .records
                .iter()
                .map(|r| r.report.seed)
                .collect();
            assert_eq!(seeds.len(), run.ran);
            assert!(seeds.iter().all(|s| (s - 3) % 3 == index));
            all_seeds.extend(seeds);
            assert!(file.exists());
            assert!(dir
                .path()
                .join(format!("summary.shard-{index}-of-3.json"))
                .exists());
            files.push(file);
        }
        assert!(!dir.path().join("results.jsonl").exists());
        all_seeds.sort_unstable();
        assert_eq!(
            all_seeds,
            (3..34).collect::<Vec<_>>(),
            "shards partition the seeds"
        );

        let merged = merge_files(&files).unwrap();
        assert_eq!((merged.duplicates, merged.conflicts), (0, 0));
        let summary = Summary::compute(None, &merged.reports, &[]);
        assert_eq!(summary.deterministic(), single.summary.deterministic());

        // Merging the merge with a shard again changes nothing (duplicates kept once).
        let out = TempDir::new("merged-out");
        let written = write_merged(out.path(), &merged).unwrap();
        let mut again_files = vec![written.clone()];
        again_files.extend(files.iter().cloned());
        let again = merge_files(&again_files).unwrap();
        assert_eq!(again.duplicates, 31);
        assert_eq!(again.conflicts, 0);
        assert_eq!(
            Summary::compute(None, &again.reports, &[]).deterministic(),
            single.summary.deterministic()
        );
        let e = write_merged(out.path(), &merged).unwrap_err();
        assert!(e.to_string().contains("never overwrites"), "{e}");

        // The merged file resumes as a finished campaign.
        let resumed = run_campaign(&plan(out.path(), 31, 2, Shard::WHOLE), &|_| {
            Err("no".to_string())
        })
        .unwrap();
        assert_eq!((resumed.resumed, resumed.ran), (31, 0));
        assert_eq!(
            resumed.summary.deterministic(),
            single.summary.deterministic()
        );
    }

    #[test]
    fn conflicts_keep_the_first_and_scenarios_must_not_mix() {
        let dir = TempDir::new("conflicts");
        let a = dir.path().join("a.jsonl");
        let b = dir.path().join("b.jsonl");
        let mut changed = fake_report("s", 2);
        changed.sim_time_s += 5.0;
        let mut retimed = fake_report("s", 1);
        retimed.wall_time_s += 3.0;
        std::fs::write(&a, lines(&[fake_report("s", 1), fake_report("s", 2)])).unwrap();
        std::fs::write(&b, lines(&[changed, retimed, fake_report("s", 3)])).unwrap();
        let m = merge_files(&[a.clone(), b.clone()]).unwrap();
        assert_eq!(
            m.reports.iter().map(|r| r.seed).collect::<Vec<_>>(),
            vec![1, 2, 3]
        );
        assert_eq!(m.reports[1], fake_report("s", 2), "the first is kept");
        assert_eq!((m.duplicates, m.conflicts), (1, 1));
        assert!(
            m.warnings[0].contains("b.jsonl:1") && m.warnings[0].contains("a.jsonl:2"),
            "{:?}",
            m.warnings
        );

        let c = dir.path().join("c.jsonl");
        std::fs::write(&c, lines(&[fake_report("other", 1)])).unwrap();
        let e = merge_files(&[a.clone(), c]).unwrap_err().to_string();
        assert!(
            e.contains("`s`") && e.contains("`other`") && e.contains("c.jsonl"),
            "{e}"
        );
    }

    #[test]
    fn bad_files_are_errors_naming_them() {
        let dir = TempDir::new("merge-bad");
        let good = dir.path().join("good.jsonl");
        std::fs::write(&good, lines(&[fake_report("s", 1)])).unwrap();
        let e = merge_files(&[good.clone(), dir.path().join("missing.jsonl")]).unwrap_err();
        assert!(e.to_string().contains("missing.jsonl"), "{e}");
        let bad = dir.path().join("bad.jsonl");
        std::fs::write(
            &bad,
            format!(
                "{}{{\"seed\":\n{}",
                lines(&[fake_report("s", 2)]),
                lines(&[fake_report("s", 3)])
            ),
        )
        .unwrap();
        let e = merge_files(&[good.clone(), bad]).unwrap_err();
        assert!(e.to_string().contains("bad.jsonl:2:"), "{e}");
        // A shard that crashed mid-write: its partial tail is a warning.
        let cut = dir.path().join("cut.jsonl");
        let text = lines(&[fake_report("s", 2)]);
        std::fs::write(&cut, format!("{text}{}", &text[..10])).unwrap();
        let m = merge_files(&[good, cut]).unwrap();
        assert_eq!(m.reports.len(), 2);
        assert!(m.warnings[0].contains("cut.jsonl:2"), "{:?}", m.warnings);
        assert_eq!(merge_files(&[]).unwrap().reports.len(), 0);
    }
}
