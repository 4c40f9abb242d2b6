//! Command-line arguments of `alight campaign` (embedded in the CLI as `Campaign(CampaignArgs)`).
//!
//! Flag names are an interface that scripts rely on: add, never rename.

use clap::Args;
use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;

/// The most trials run at once (`--jobs`).
pub const MAX_JOBS: usize = 256;

/// The most trials of a campaign (`--trials`): the seeds of a shard are listed in memory.
pub const MAX_TRIALS: u64 = 10_000_000;

/// `alight campaign --scenario S --trials N [--jobs J] [--seed0 K] [--out DIR] [--shard I/N] [--json]`,
/// or `alight campaign --merge FILES… [--allow-partial] [--out DIR] [--json]`.
#[derive(Args, Debug, Clone, PartialEq)]
pub struct CampaignArgs {
    /// Scenario: a built-in name or a path to a TOML file.
    #[arg(long, required_unless_present = "merge")]
    pub scenario: Option<String>,
    /// Number of trials (at most 10000000): seeds seed0 .. seed0 + trials (modulo 2^64: after
    /// 18446744073709551615 comes 0).
    #[arg(long, required_unless_present = "merge", value_parser = parse_trials)]
    pub trials: Option<u64>,
    /// Trials run in parallel, 1..=256 [default: the number of CPUs].
    #[arg(long, value_parser = parse_jobs)]
    pub jobs: Option<usize>,
    /// First seed (any seed `alight sim --seed` takes).
    #[arg(long, default_value_t = 1)]
    pub seed0: u64,
    /// Campaign directory (results.jsonl, summary.json) [default: campaign-<scenario>]. With --merge:
    /// where to write the merged results.jsonl and summary.json (nothing is written without it).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Run only shard I of N (0-based: I in 0..N): the trials whose index seed − seed0 ≡ I (mod N).
    /// Writes DIR/results.shard-I-of-N.jsonl.
    #[arg(long, value_name = "I/N", value_parser = parse_shard)]
    pub shard: Option<Shard>,
    /// Print the summary as one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Where detections come from: `stand-in` (the scenario's default) or `rendered` (rendered
    /// images through the §4 detector; ≈ 30× slower).
    #[arg(long, value_name = "SOURCE", value_parser = ["stand-in", "rendered"])]
    pub camera: Option<String>,
    /// Record flight logs (MCAP) of chosen trials into this directory, one
    /// `<scenario>-seed<N>.mcap` each (see `--log-seeds`).
    #[arg(long, value_name = "DIR")]
    pub log_dir: Option<PathBuf>,
    /// Which trials `--log-dir` records: `failures` (the trials that did not land, run again
    /// with the recorder: a trial is a pure function of scenario and seed), `all`, or a
    /// comma-separated list of seeds.
    #[arg(
        long,
        value_name = "WHICH",
        default_value = "failures",
        requires = "log_dir"
    )]
    pub log_seeds: String,
    /// Merge result files (union by scenario and seed) and print their summary instead of running.
    #[arg(
        long,
        value_name = "FILES",
        num_args = 1..,
        conflicts_with_all = ["scenario", "trials", "jobs", "seed0", "shard"]
    )]
    pub merge: Vec<PathBuf>,
    /// With --merge: merge an incomplete or mismatched set of shards (a missing shard, missing
    /// seeds, shards of different plans, files without a manifest) instead of refusing; the
    /// summary's `coverage` says what it holds. Files of different scenarios, cameras or versions
    /// are refused all the same.
    #[arg(long, requires = "merge", conflicts_with_all = ["scenario", "trials", "shard"])]
    pub allow_partial: bool,
}

impl CampaignArgs {
    /// Whether this is `alight campaign --merge …` (no scenario to load, no trial to run).
    pub fn is_merge(&self) -> bool {
        !self.merge.is_empty()
    }

    /// `--log-dir` and `--log-seeds` resolved.
    pub fn log_selection(&self) -> Result<LogSelection, String> {
        let which = match self.log_seeds.trim() {
            "failures" => LogWhich::Failures,
            "all" => LogWhich::All,
            list => LogWhich::Seeds(
                list.split(',')
                    .map(|s| {
                        s.trim().parse::<u64>().map_err(|_| {
                            format!(
                                "--log-seeds: `{s}` is not a seed (give failures, all, or \
                                 seeds like 3,17)"
                            )
                        })
                    })
                    .collect::<Result<_, _>>()?,
            ),
        };
        Ok(LogSelection {
            dir: self.log_dir.clone(),
            which,
        })
    }
}

/// Which trials a campaign records.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LogWhich {
    /// The trials that did not land.
    Failures,
    /// Every trial.
    All,
    /// These seeds.
    Seeds(Vec<u64>),
}

/// Where and which trials a campaign records.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogSelection {
    /// The directory (`None`: nothing is recorded).
    pub dir: Option<PathBuf>,
    /// Which trials.
    pub which: LogWhich,
}

impl LogSelection {
    /// Whether `seed` is recorded from the start (failures are known only after the trial).
    pub fn records_before(&self, seed: u64) -> bool {
        match &self.which {
            LogWhich::All => true,
            LogWhich::Seeds(seeds) => seeds.contains(&seed),
            LogWhich::Failures => false,
        }
    }

    /// Whether a trial that did not land is run again with the recorder.
    pub fn records_failures(&self) -> bool {
        self.which == LogWhich::Failures
    }
}

/// `--shard I/N`: this process runs the trials whose index (seed − seed0) ≡ I (mod N). I is 0-based,
/// in 0..N, so that `$SLURM_ARRAY_TASK_ID` of `--array=0-(N-1)` can be passed as it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Shard {
    /// I, in 0..count.
    pub index: u64,
    /// N, at least 1.
    pub count: u64,
}

impl Shard {
    /// The whole campaign: shard 0 of 1.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Whether the trial with this index (seed − seed0) belongs to this shard.
    pub fn contains(self, trial_index: u64) -> bool {
        trial_index % self.count == self.index
    }

    /// Whether this is the whole campaign (N = 1).
    pub fn is_whole(self) -> bool {
        self.count == 1
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("`{s}` is not of the form I/N (e.g. 0/4)"))?;
        let index: u64 = i
            .trim()
            .parse()
            .map_err(|_| format!("shard index `{i}` is not a whole number ≥ 0"))?;
        let count: u64 = n
            .trim()
            .parse()
            .map_err(|_| format!("shard count `{n}` is not a whole number ≥ 1"))?;
        if count == 0 {
            return Err("the shard count N must be at least 1".to_string());
        }
        if index >= count {
            return Err(format!(
                "shard index {index} out of range: shards are 0-based, so with N = {count} the index \
                 must be in 0..={}",
                count - 1
            ));
        }
        Ok(Shard { index, count })
    }
}

fn parse_shard(s: &str) -> Result<Shard, String> {
    s.parse()
}

fn parse_jobs(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(0) => Err("--jobs must be at least 1".to_string()),
        Ok(j) if j > MAX_JOBS => Err(format!(
            "--jobs must be at most {MAX_JOBS} (trials run at once, each on its thread), got {j}"
        )),
        Ok(j) => Ok(j),
        Err(_) => Err(format!("`{s}` is not a whole number in 1..={MAX_JOBS}")),
    }
}

fn parse_trials(s: &str) -> Result<u64, String> {
    match s.trim().parse::<u64>() {
        Ok(n) if n > MAX_TRIALS => Err(format!(
            "--trials must be at most {MAX_TRIALS} (split a larger study into campaigns with \
             other --seed0), got {n}"
        )),
        Ok(n) => Ok(n),
        Err(_) => Err(format!("`{s}` is not a whole number in 0..={MAX_TRIALS}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser, Debug)]
    struct TestCli {
        #[command(flatten)]
        args: CampaignArgs,
    }

    fn parse(args: &[&str]) -> Result<CampaignArgs, clap::Error> {
        let mut all = vec!["alight-campaign"];
        all.extend_from_slice(args);
        TestCli::try_parse_from(all).map(|c| c.args)
    }

    #[test]
    fn shard_parses_and_validates() {
        assert_eq!("0/3".parse::<Shard>(), Ok(Shard { index: 0, count: 3 }));
        assert_eq!("2/3".parse::<Shard>(), Ok(Shard { index: 2, count: 3 }));
        assert_eq!("0/1".parse::<Shard>(), Ok(Shard::WHOLE));
        for bad in ["3/3", "1/0", "0/0", "x", "1", "-1/3", "1/x", "1/3/4", ""] {
            let e = bad.parse::<Shard>();
            assert!(e.is_err(), "{bad} accepted");
        }
        let e = "3/3".parse::<Shard>().unwrap_err();
        assert!(e.contains("0-based") && e.contains("0..=2"), "{e}");
        let s = Shard { index: 1, count: 3 };
        assert_eq!(s.to_string(), "1/3");
        let picked: Vec<u64> = (0..9).filter(|&i| s.contains(i)).collect();
        assert_eq!(picked, vec![1, 4, 7]);
    }

    #[test]
    fn campaign_flags_and_defaults() {
        let a = parse(&["--scenario", "follow", "--trials", "10"]).unwrap();
        assert_eq!(a.scenario.as_deref(), Some("follow"));
        assert_eq!(a.trials, Some(10));
        assert_eq!(a.seed0, 1);
        assert_eq!(a.jobs, None);
        assert_eq!(a.shard, None);
        assert_eq!(a.out, None);
        assert!(!a.json && !a.is_merge());

        let a = parse(&[
            "--scenario",
            "step",
            "--trials",
            "5",
            "--jobs",
            "2",
            "--seed0",
            "7",
            "--out",
            "d",
            "--shard",
            "1/4",
            "--json",
        ])
        .unwrap();
        assert_eq!(a.jobs, Some(2));
        assert_eq!(a.seed0, 7);
        assert_eq!(a.out, Some(PathBuf::from("d")));
        assert_eq!(a.shard, Some(Shard { index: 1, count: 4 }));
        assert!(a.json);
    }

    #[test]
    fn bad_campaign_flags_are_rejected() {
        assert!(parse(&["--trials", "10"]).is_err(), "scenario required");
        assert!(parse(&["--scenario", "follow"]).is_err(), "trials required");
        assert!(parse(&["--scenario", "f", "--trials", "1", "--jobs", "0"]).is_err());
        let e = parse(&["--scenario", "f", "--trials", "1", "--jobs", "100000"]).unwrap_err();
        assert!(e.to_string().contains("--jobs must be at most 256"), "{e}");
        assert_eq!(
            parse(&["--scenario", "f", "--trials", "1", "--jobs", "256"])
                .unwrap()
                .jobs,
            Some(256)
        );
        let e = parse(&["--scenario", "f", "--trials", "100000000000"]).unwrap_err();
        assert!(e.to_string().contains("--trials must be at most"), "{e}");
        // Any seed `alight sim` takes.
        let a = parse(&[
            "--scenario",
            "f",
            "--trials",
            "3",
            "--seed0",
            "18446744073709551615",
        ])
        .unwrap();
        assert_eq!(a.seed0, u64::MAX);
        assert!(parse(&["--scenario", "f", "--trials", "-1"]).is_err());
        let e = parse(&["--scenario", "f", "--trials", "1", "--shard", "4/4"]).unwrap_err();
        assert!(e.to_string().contains("0-based"), "{e}");
    }

    #[test]
    fn merge_flags() {
        let a = parse(&["--merge", "a.jsonl", "b.jsonl", "--json"]).unwrap();
        assert!(a.is_merge() && a.json);
        assert_eq!(
            a.merge,
            vec![PathBuf::from("a.jsonl"), PathBuf::from("b.jsonl")]
        );
        let a = parse(&["--merge", "a.jsonl", "--out", "m"]).unwrap();
        assert_eq!(a.out, Some(PathBuf::from("m")));
        assert!(parse(&["--merge", "a", "--scenario", "f"]).is_err());
        assert!(parse(&["--merge", "a", "--shard", "0/2"]).is_err());
        assert!(parse(&["--merge", "a", "--seed0", "3"]).is_err());
        assert!(
            parse(&["--merge"]).is_err(),
            "merge needs at least one file"
        );
        assert!(!parse(&["--merge", "a"]).unwrap().allow_partial);
        assert!(
            parse(&["--merge", "a", "--allow-partial"])
                .unwrap()
                .allow_partial
        );
        assert!(
            parse(&["--scenario", "f", "--trials", "1", "--allow-partial"]).is_err(),
            "--allow-partial is for --merge"
        );
    }
}
