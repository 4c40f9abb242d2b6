//! `alight eval images` on the repository's sample of real MBZIRC 2017 frames
//! (`data/mbzirc-real-sample`, BSD-3, see its README): the figures pinned with a margin, the
//! JSON keys scripts read, and a dataset that cannot be read named.
#![allow(clippy::unwrap_used)]

use std::process::Command;

fn sample() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/mbzirc-real-sample")
}

#[test]
fn the_real_sample_scores_as_measured() {
    let out = Command::new(env!("CARGO_BIN_EXE_alight"))
        .args(["eval", "images", "--json"])
        .arg(sample())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(out.stdout.trim_ascii()).unwrap();
    assert_eq!(r["frames"], 45, "{r}");
    assert_eq!(r["positives"], 36, "{r}");
    assert_eq!(r["unreadable"], 0, "{r}");
    // Measured 0.968 (dataset rule) and 1.0 (centre rule) over the frames whose centre is in
    // view; 1 detection on the 9 frames without the pattern.
    let in_view = r["recall_centre_in_view"].as_f64().unwrap();
    assert!(in_view >= 0.85, "{r}");
    assert!(
        r["recall_centre_in_view_centre_rule"].as_f64().unwrap() >= 0.9,
        "{r}"
    );
    assert!(
        r["false_positives_on_negatives"].as_u64().unwrap() <= 2,
        "{r}"
    );
    assert!(
        r["centre_error_px"]["median"].as_f64().unwrap() < 3.0,
        "{r}"
    );
    let bins: Vec<&str> = r["by_minor_axis_px"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["class"].as_str().unwrap())
        .collect();
    assert_eq!(bins, ["0-8", "8-15", "15-30", "30-60", "60+"]);
    let views: Vec<&str> = r["by_view"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["class"].as_str().unwrap())
        .collect();
    assert_eq!(views, ["full", "cut_centre_in", "cut_centre_out"]);
    for key in [
        "recall",
        "recall_centre_rule",
        "false_positives",
        "detections_off_centre",
    ] {
        assert!(!r[key].is_null(), "{key}: {r}");
    }
    assert!(r["detect_time_ms"]["median"].as_f64().unwrap() > 0.0);
}

#[test]
fn a_directory_without_ground_truth_is_named() {
    let dir = std::env::temp_dir().join(format!("alight-no-gt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_alight"))
        .args(["eval", "images"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("ground_truth.txt"), "{err}");
    std::fs::write(
        dir.join("ground_truth.txt"),
        "Filename\tHasTarget\nx.jpg\tmaybe\n",
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_alight"))
        .args(["eval", "images"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 2") && err.contains("HasTarget"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
