//! The campaign manifest: what a results file was made with and what it is meant to cover, so that
//! results of different scenarios, cameras or versions never mix.
//!
//! Next to each results file lies its manifest: `DIR/campaign.json` beside `DIR/results.jsonl`,
//! `DIR/campaign.shard-I-of-N.json` beside `DIR/results.shard-I-of-N.jsonl`. It holds the
//! [`Fingerprint`] — the scenario's name and the SHA-256 of its canonical form (the resolved
//! scenario, every key written after the defaults, as `alight config` prints it), the camera and
//! alight's version (and, for information, the commit it was built from) — and the plan (`seed0`,
//! `trials`, the shard).
//!
//! A run refuses a directory whose manifests hold another fingerprint, or that holds results
//! without a manifest; a merge refuses files of different fingerprints, and incomplete or
//! mismatched shard sets unless told `--allow-partial`.

use super::CampaignError;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// What a campaign's results depend on besides the seed.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Fingerprint {
    /// The scenario's name.
    pub scenario: String,
    /// SHA-256 (hex) of the resolved scenario's canonical TOML.
    pub scenario_sha256: String,
    /// Where detections come from: `stand-in` or `rendered`.
    pub camera: String,
    /// alight's version (`CARGO_PKG_VERSION`).
    pub version: String,
    /// The git commit alight was built from (`unknown` outside a checkout). For information: a
    /// different commit is a warning, not a refusal.
    #[serde(default)]
    pub commit: String,
}

impl Fingerprint {
    /// The fingerprint of a scenario given by its canonical TOML, flown with `camera`, by this
    /// build of alight.
    pub fn new(scenario: &str, canonical_toml: &str, camera: &str) -> Fingerprint {
        let digest = Sha256::digest(canonical_toml.as_bytes());
        Fingerprint {
            scenario: scenario.to_string(),
            scenario_sha256: digest.iter().map(|b| format!("{b:02x}")).collect(),
            camera: camera.to_string(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            commit: alight_log::COMMIT.to_string(),
        }
    }

    /// What differs from `other` and forbids mixing their results (everything but the commit),
    /// one `what: this vs other` each.
    pub fn differences(&self, other: &Fingerprint) -> Vec<String> {
        let mut out = Vec::new();
        let mut cmp = |what: &str, a: &str, b: &str| {
            if a != b {
                out.push(format!("{what} `{a}` vs `{b}`"));
            }
        };
        cmp("scenario", &self.scenario, &other.scenario);
        cmp(
            "scenario content (SHA-256)",
            short(&self.scenario_sha256),
            short(&other.scenario_sha256),
        );
        cmp("camera", &self.camera, &other.camera);
        cmp("alight version", &self.version, &other.version);
        out
    }
}

fn short(hash: &str) -> &str {
    hash.get(..12).unwrap_or(hash)
}

/// The manifest of one results file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Manifest {
    /// The writer's JSON schema version.
    pub schema_version: u32,
    /// What the results were made with.
    pub fingerprint: Fingerprint,
    /// First seed of the campaign.
    pub seed0: u64,
    /// Trials of the whole campaign (all shards).
    pub trials: u64,
    /// The shard the file holds: I …
    pub shard_index: u64,
    /// … of N (1: the whole campaign).
    pub shard_count: u64,
}

/// The manifest beside a results file: `results.jsonl` → `campaign.json`,
/// `results.shard-I-of-N.jsonl` → `campaign.shard-I-of-N.json`, any other `NAME.jsonl` →
/// `NAME.campaign.json`.
pub fn path_for(results: &Path) -> PathBuf {
    let name = results
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let stem = name.strip_suffix(".jsonl").unwrap_or(&name);
    let manifest = match stem.strip_prefix("results") {
        Some(rest) if rest.is_empty() || rest.starts_with('.') => format!("campaign{rest}.json"),
        _ => format!("{stem}.campaign.json"),
    };
    results.with_file_name(manifest)
}

/// Reads the manifest at `path`; `None` when there is none.
pub fn read(path: &Path) -> Result<Option<Manifest>, CampaignError> {
    if !path.exists() {
        return Ok(None);
    }
    let text =
        alight_msgs::check::read_text_limited(path, alight_msgs::check::MAX_INPUT_FILE_BYTES)
            .map_err(|e| CampaignError::new(format!("cannot read {}: {e}", path.display())))?;
    let bad = |e: String| {
        CampaignError::new(format!(
            "{}: not a campaign manifest: {e} ({AFRESH})",
            path.display()
        ))
    };
    let m: Manifest = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    if m.trials > super::args::MAX_TRIALS || m.shard_count == 0 || m.shard_index >= m.shard_count {
        return Err(bad(format!(
            "trials {} (at most {}), shard {}/{} (0-based, I < N)",
            m.trials,
            super::args::MAX_TRIALS,
            m.shard_index,
            m.shard_count
        )));
    }
    Ok(Some(m))
}

/// Writes `manifest` to `path` (through a temporary file and a rename).
pub fn write(path: &Path, manifest: &Manifest) -> Result<(), CampaignError> {
    super::runner::write_json_atomically(path, manifest)
}

/// Every manifest in `dir` (`campaign.json`, `campaign.shard-*.json`), with its path.
pub fn read_dir(dir: &Path) -> Result<Vec<(PathBuf, Manifest)>, CampaignError> {
    let mut out = Vec::new();
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(_) => return Ok(out),
    };
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("campaign") && n.ends_with(".json"))
        })
        .collect();
    paths.sort();
    for p in paths {
        if let Some(m) = read(&p)? {
            out.push((p, m));
        }
    }
    Ok(out)
}

/// How to start afresh, for refusals.
pub const AFRESH: &str =
    "to start afresh, give a fresh --out DIR or delete the directory (or go back to what it was \
     run with)";

/// Refuses `dir` for a campaign with `fingerprint` when one of its manifests holds another one,
/// or when `results` (this run's file) holds results but has no manifest. Returns the warnings
/// (another commit).
pub fn check_dir(
    dir: &Path,
    results: &Path,
    fingerprint: &Fingerprint,
) -> Result<Vec<String>, CampaignError> {
    let mut warnings = Vec::new();
    for (path, m) in read_dir(dir)? {
        let diff = m.fingerprint.differences(fingerprint);
        if !diff.is_empty() {
            return Err(CampaignError::new(format!(
                "{} was run with another scenario, camera or version than this campaign \
                 (recorded vs now: {}); resuming would mix their results — {AFRESH}",
                path.display(),
                diff.join(", ")
            )));
        }
        if m.fingerprint.commit != fingerprint.commit {
            warnings.push(format!(
                "{}: the results were made by commit {}, this is {}",
                path.display(),
                m.fingerprint.commit,
                fingerprint.commit
            ));
        }
    }
    let has_results = std::fs::metadata(results).is_ok_and(|m| m.len() > 0);
    if has_results && !path_for(results).exists() {
        return Err(CampaignError::new(format!(
            "{} holds results but no manifest ({}): it was written by an older alight or by \
             hand, and nothing says which scenario, camera and version made it — {AFRESH}",
            results.display(),
            path_for(results).display()
        )));
    }
    Ok(warnings)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn manifests_lie_beside_their_results() {
        assert_eq!(
            path_for(Path::new("d/results.jsonl")),
            PathBuf::from("d/campaign.json")
        );
        assert_eq!(
            path_for(Path::new("d/results.shard-2-of-4.jsonl")),
            PathBuf::from("d/campaign.shard-2-of-4.json")
        );
        assert_eq!(
            path_for(Path::new("x/mine.jsonl")),
            PathBuf::from("x/mine.campaign.json")
        );
    }

    #[test]
    fn fingerprints_differ_in_what_matters() {
        let a = Fingerprint::new("s", "name = \"s\"\n", "stand-in");
        assert_eq!(a.scenario_sha256.len(), 64);
        assert!(a.differences(&a.clone()).is_empty());
        let edited = Fingerprint::new("s", "name = \"s\"\n[wind]\n", "stand-in");
        let d = a.differences(&edited);
        assert_eq!(d.len(), 1);
        assert!(d[0].starts_with("scenario content"), "{d:?}");
        let rendered = Fingerprint::new("s", "name = \"s\"\n", "rendered");
        assert_eq!(
            a.differences(&rendered),
            vec!["camera `stand-in` vs `rendered`"]
        );
        let other_commit = Fingerprint {
            commit: "elsewhere".to_string(),
            ..a.clone()
        };
        assert!(a.differences(&other_commit).is_empty(), "a warning only");
    }
}
