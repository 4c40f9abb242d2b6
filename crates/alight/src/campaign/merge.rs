//! `alight campaign --merge FILES…`: the union of result files by (scenario, seed).
//!
//! Files are read in command-line order, lines in file order; the first result of a seed is kept.
//! A later identical result (equal but for the wall-clock time) is dropped silently; a later
//! different one is a conflict, reported on stderr, and dropped. Results of more than one scenario
//! are an error naming them. A file's unterminated last line that is not a result (a shard that
//! crashed mid-write) is ignored with a warning; any other bad line is an error naming the file and
//! line.
//!
//! What the files cover ([`check_coverage`]) comes from their manifests: files made with different
//! fingerprints (scenario, camera, version) are refused; an incomplete or mismatched set (a shard
//! missing, seeds without a result, shards of different plans, a file without a manifest) is
//! refused unless `--allow-partial`, and the summary's `coverage` says what it holds.

use super::manifest::{self, Manifest};
use super::results::{read_results, same_result, Tail};
use super::summary::Coverage;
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

/// What a merge covers.
#[derive(Debug, Clone, PartialEq)]
pub struct Covered {
    /// For the summary.
    pub coverage: Coverage,
    /// Why the set is partial (empty when complete); with `--allow-partial` these are warnings.
    pub problems: Vec<String>,
    /// The manifest of the merged results (`None` when the plan or the fingerprint is not known).
    pub manifest: Option<Manifest>,
}

/// What the result files `paths` (merged into `merged`) cover, from their manifests. Refuses
/// files made with different fingerprints; refuses an incomplete or mismatched set unless
/// `allow_partial`.
pub fn check_coverage(
    paths: &[PathBuf],
    merged: &Merged,
    allow_partial: bool,
) -> Result<Covered, CampaignError> {
    let mut manifests: Vec<(PathBuf, Manifest)> = Vec::new();
    let mut without = Vec::new();
    for path in paths {
        match manifest::read(&manifest::path_for(path))? {
            Some(m) => manifests.push((path.clone(), m)),
            None => without.push(path.display().to_string()),
        }
    }
    if let Some((first, m0)) = manifests.first() {
        for (path, m) in &manifests[1..] {
            let diff = m0.fingerprint.differences(&m.fingerprint);
            if !diff.is_empty() {
                return Err(CampaignError::new(format!(
                    "cannot merge {} and {}: they were made with another scenario, camera or \
                     version ({}); their results must not mix",
                    first.display(),
                    path.display(),
                    diff.join(", ")
                )));
            }
        }
    }
    let fingerprint = manifests.first().map(|(_, m)| m.fingerprint.clone());
    let mut problems = Vec::new();
    if !without.is_empty() {
        problems.push(format!(
            "no manifest beside {} (written by an older alight, or not a campaign's file): \
             nothing says what it covers or what made it",
            without.join(", ")
        ));
    }
    let mut plans: Vec<(u64, u64, u64)> = manifests
        .iter()
        .map(|(_, m)| (m.seed0, m.trials, m.shard_count))
        .collect();
    plans.sort_unstable();
    plans.dedup();
    if plans.len() > 1 {
        let list: Vec<String> = manifests
            .iter()
            .map(|(p, m)| {
                format!(
                    "{} is shard {}/{} of {} trials from seed {}",
                    p.display(),
                    m.shard_index,
                    m.shard_count,
                    m.trials,
                    m.seed0
                )
            })
            .collect();
        problems.push(format!(
            "the files are of different campaigns: {}",
            list.join("; ")
        ));
    }
    let (coverage, out_manifest) = match (plans.as_slice(), without.is_empty()) {
        ([(seed0, trials, count)], true) => {
            let mut present: Vec<u64> = manifests.iter().map(|(_, m)| m.shard_index).collect();
            present.sort_unstable();
            present.dedup();
            let mut c = Coverage::of_plan(
                *seed0,
                *trials,
                *count,
                None,
                &merged.reports,
                fingerprint.clone(),
            );
            c.shards = present.clone();
            let absent = count - present.len() as u64;
            if absent > 0 {
                let first: Vec<String> = (0..*count)
                    .filter(|i| !present.contains(i))
                    .take(20)
                    .map(|i| i.to_string())
                    .collect();
                problems.push(format!(
                    "{absent} of {count} shards have no file here (shard{} {}{})",
                    if absent == 1 { "" } else { "s" },
                    first.join(", "),
                    if absent > 20 { ", …" } else { "" }
                ));
                c.complete = false;
            }
            if let Some(m) = c.seeds_missing.filter(|&m| m > 0) {
                let list: Vec<String> = c.missing_seeds.iter().map(u64::to_string).collect();
                problems.push(format!(
                    "{m} of {trials} seeds have no result (first: {}{})",
                    list.join(", "),
                    if m as usize > c.missing_seeds.len() {
                        ", …"
                    } else {
                        ""
                    }
                ));
            }
            if c.outside_plan > 0 {
                problems.push(format!(
                    "{} results are of seeds outside the campaign",
                    c.outside_plan
                ));
            }
            let m = fingerprint.clone().map(|fingerprint| Manifest {
                schema_version: alight_harness::SCHEMA_VERSION,
                fingerprint,
                seed0: *seed0,
                trials: *trials,
                shard_index: 0,
                shard_count: 1,
            });
            (c, m)
        }
        _ => (Coverage::unknown_plan(&merged.reports, fingerprint), None),
    };
    if !problems.is_empty() && !allow_partial {
        return Err(CampaignError::new(format!(
            "refusing to merge an incomplete or mismatched set of result files: {}. Run or \
             resume the missing shards (errored trials run again on resume) and merge again, or \
             pass --allow-partial to merge what there is (the summary then says what it covers)",
            problems.join("; ")
        )));
    }
    Ok(Covered {
        coverage,
        problems,
        manifest: out_manifest,
    })
}

/// Writes merged results to `dir/results.jsonl`, sorted by seed, each line as it was read; refuses
/// to overwrite an existing file (it may be one of the inputs).
///
/// With `manifest`, `dir/campaign.json` is written too, so that the merged directory resumes as
/// an ordinary campaign directory.
pub fn write_merged(
    dir: &Path,
    merged: &Merged,
    manifest: Option<&Manifest>,
) -> Result<PathBuf, CampaignError> {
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
    if let Some(m) = manifest {
        manifest::write(&manifest::path_for(&path), m)?;
    }
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::args::Shard;
    use crate::campaign::results::read_results;
    use crate::campaign::runner::{run_campaign, Plan};
    use crate::campaign::summary::Summary;
    use crate::campaign::testing::{fake_fingerprint, fake_report, fake_trial, TempDir};

    fn plan(dir: &Path, trials: u64, jobs: usize, shard: Shard) -> Plan {
        Plan {
            scenario: "fake".to_string(),
            seed0: 3,
            trials,
            shard,
            jobs,
            dir: dir.to_path_buf(),
            progress: false,
            fingerprint: fake_fingerprint(),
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
        let covered = check_coverage(&files, &merged, false).unwrap();
        assert!(covered.coverage.complete && covered.problems.is_empty());
        assert_eq!(covered.coverage.shards, vec![0, 1, 2]);
        assert_eq!(
            (
                covered.coverage.seeds_planned,
                covered.coverage.seeds_with_result
            ),
            (Some(31), 31)
        );
        let written = write_merged(out.path(), &merged, covered.manifest.as_ref()).unwrap();
        let mut again_files = vec![written.clone()];
        again_files.extend(files.iter().cloned());
        let again = merge_files(&again_files).unwrap();
        assert_eq!(again.duplicates, 31);
        assert_eq!(again.conflicts, 0);
        assert_eq!(
            Summary::compute(None, &again.reports, &[]).deterministic(),
            single.summary.deterministic()
        );
        let e = write_merged(out.path(), &merged, None).unwrap_err();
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
    fn incomplete_or_mismatched_shard_sets_are_refused_unless_allowed() {
        let dir = TempDir::new("partial");
        let mut files = Vec::new();
        for index in 0..3 {
            let shard = Shard { index, count: 3 };
            run_campaign(&plan(dir.path(), 30, 1, shard), &fake_trial).unwrap();
            files.push(dir.path().join(format!("results.shard-{index}-of-3.jsonl")));
        }
        // A shard missing.
        let two = &files[..2];
        let merged = merge_files(two).unwrap();
        let e = check_coverage(two, &merged, false).unwrap_err().to_string();
        assert!(
            e.contains("1 of 3 shards have no file here (shard 2)")
                && e.contains("--allow-partial"),
            "{e}"
        );
        let covered = check_coverage(two, &merged, true).unwrap();
        let c = &covered.coverage;
        assert!(!c.complete);
        assert_eq!(c.shards, vec![0, 1]);
        assert_eq!((c.seeds_planned, c.seeds_with_result), (Some(30), 20));
        assert_eq!(c.seeds_missing, Some(10));
        assert_eq!(c.missing_seeds[..3], [5, 8, 11]);
        let text = c.to_text();
        assert!(
            text.contains("shards 0, 1 of 3")
                && text.contains("20 of 30")
                && text.contains("PARTIAL"),
            "{text}"
        );
        // Seeds missing inside a shard (a trial errored).
        let cut = dir.path().join("cut.jsonl");
        let kept: Vec<String> = std::fs::read_to_string(&files[2])
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| format!("{l}\n"))
            .collect();
        std::fs::write(&cut, kept.concat()).unwrap();
        std::fs::copy(
            dir.path().join("campaign.shard-2-of-3.json"),
            dir.path().join("cut.campaign.json"),
        )
        .unwrap();
        let set = vec![files[0].clone(), files[1].clone(), cut];
        let merged = merge_files(&set).unwrap();
        let e = check_coverage(&set, &merged, false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("1 of 30 seeds have no result"), "{e}");
        // Shards of another plan.
        let other = TempDir::new("partial-other");
        run_campaign(
            &plan(other.path(), 40, 1, Shard { index: 2, count: 3 }),
            &fake_trial,
        )
        .unwrap();
        let mixed = vec![
            files[0].clone(),
            files[1].clone(),
            other.path().join("results.shard-2-of-3.jsonl"),
        ];
        let merged = merge_files(&mixed).unwrap();
        let e = check_coverage(&mixed, &merged, false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("different campaigns"), "{e}");
        let c = check_coverage(&mixed, &merged, true).unwrap().coverage;
        assert!(!c.complete && c.seed0.is_none(), "{c:?}");
        // Another scenario's content: refused even with --allow-partial.
        let edited = TempDir::new("partial-edited");
        run_campaign(
            &Plan {
                fingerprint: crate::campaign::manifest::Fingerprint::new(
                    "fake", "edited", "stand-in",
                ),
                ..plan(edited.path(), 30, 1, Shard { index: 2, count: 3 })
            },
            &fake_trial,
        )
        .unwrap();
        let foreign = vec![
            files[0].clone(),
            files[1].clone(),
            edited.path().join("results.shard-2-of-3.jsonl"),
        ];
        let merged = merge_files(&foreign).unwrap();
        let e = check_coverage(&foreign, &merged, true)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("scenario content") && e.contains("must not mix"),
            "{e}"
        );
        // No manifest.
        let bare = dir.path().join("bare.jsonl");
        std::fs::write(&bare, lines(&[fake_report("fake", 3)])).unwrap();
        let merged = merge_files(std::slice::from_ref(&bare)).unwrap();
        let e = check_coverage(std::slice::from_ref(&bare), &merged, false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no manifest"), "{e}");
        let c = check_coverage(&[bare], &merged, true).unwrap().coverage;
        assert!(!c.complete && c.to_text().contains("unknown plan"), "{c:?}");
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
