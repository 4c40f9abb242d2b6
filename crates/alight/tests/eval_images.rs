//! `alight eval images` on the repository's sample of real MBZIRC 2017 frames
//! (`data/mbzirc-real-sample`, BSD-3, see its README): the figures pinned with a margin, the
//! JSON keys scripts read, and a dataset that cannot be read named.
#![allow(clippy::unwrap_used)]

use std::process::Command;

fn sample() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/mbzirc-real-sample")
}

/// `alight eval images ARGS… <the sample>`, which must succeed.
fn eval_sample(args: &[&std::ffi::OsStr]) -> std::process::Output {
    let out = Command::new(env!("CARGO_BIN_EXE_alight"))
        .args(["eval", "images"])
        .args(args)
        .arg(sample())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn the_real_sample_scores_as_measured() {
    let out = eval_sample(&["--json".as_ref()]);
    let r: serde_json::Value = serde_json::from_slice(out.stdout.trim_ascii()).unwrap();
    assert_eq!(r["frames"], 45, "{r}");
    assert_eq!(r["positives"], 36, "{r}");
    assert_eq!(r["unreadable"], 0, "{r}");
    // Measured 1.0 by both rules over the frames whose centre is in view (0.968 by the dataset's
    // rule before the ring's edge was refined on the grey image); 1 detection on the 9 frames
    // without the pattern.
    let in_view = r["recall_centre_in_view"].as_f64().unwrap();
    assert!(in_view >= 0.9, "{r}");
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
fn frames_csv_holds_one_row_per_frame_with_its_outcome() {
    let csv = std::env::temp_dir().join(format!("alight-frames-{}.csv", std::process::id()));
    eval_sample(&["--frames-csv".as_ref(), csv.as_os_str()]);
    let text = std::fs::read_to_string(&csv).unwrap();
    std::fs::remove_file(&csv).ok();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for key in [
        "path",
        "truth",
        "view",
        "dataset_rule",
        "centre_rule",
        "diagnosis",
        "detect_ms",
    ] {
        assert!(header.contains(&key), "{key}: {header:?}");
    }
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 45);
    let col = |k: &str| header.iter().position(|h| *h == k).unwrap();
    let absent = rows.iter().filter(|r| r[col("truth")] == "absent").count();
    assert_eq!(absent, 9);
    // A positive without a detection names the stage its best candidate reached.
    for r in &rows {
        if r[col("truth")] != "absent" && r[col("detected_u")].is_empty() {
            assert!(!r[col("diagnosis")].is_empty(), "{r:?}");
        }
    }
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
