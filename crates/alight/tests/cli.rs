//! The command line as scripts use it: JSON shape, exit codes, error messages that name the key.
#![allow(clippy::unwrap_used)]

use std::process::Command;

fn alight(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_alight"))
        .args(args)
        .output()
        .unwrap()
}

fn scenario_file(name: &str, text: &str) -> String {
    let dir = std::env::temp_dir().join(format!("alight-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.to_string_lossy().into_owned()
}

#[test]
fn sim_json_has_the_documented_fields() {
    let out = alight(&["sim", "--scenario", "step", "--seed", "4", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["scenario"], "step");
    assert_eq!(v["seed"], 4);
    assert!(v["sim_time_s"].as_f64().unwrap() > 19.0);
    assert!(v["wall_time_s"].as_f64().unwrap() > 0.0);
    for key in [
        "max_speed_mps",
        "max_accel_mps2",
        "overshoot_m",
        "settle_time_s",
    ] {
        assert!(v["metrics"].get(key).is_some(), "missing {key}: {v}");
    }
}

#[test]
fn hover_and_follow_report_their_metrics() {
    let short_follow = scenario_file(
        "short-follow.toml",
        "task = \"follow\"\n[follow]\nlaps = 0.2\n",
    );
    let out = alight(&["sim", "--scenario", &short_follow, "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["metrics"]["follow_rms_error_m"].as_f64().is_some(), "{v}");
    assert!(v["metrics"]["follow_max_error_m"].as_f64().is_some(), "{v}");
    let short_hover = scenario_file(
        "short-hover.toml",
        "task = \"hover\"\n[hover]\nduration_s = 5.0\nsettle_s = 2.0\n",
    );
    let v: serde_json::Value =
        serde_json::from_slice(&alight(&["sim", "--scenario", &short_hover, "--json"]).stdout)
            .unwrap();
    assert!(v["metrics"]["rms_error_m"].as_f64().is_some(), "{v}");
}

#[test]
fn bad_scenarios_exit_2_naming_the_problem() {
    let cases = [
        ("unknown-key.toml", "[vehicle]\nmass = 3.0\n", "mass"),
        (
            "out-of-range.toml",
            "[wind]\nmean_speed_mps = -4.0\n",
            "wind.mean_speed_mps",
        ),
        ("malformed.toml", "[vehicle\nmass_kg = 3\n", "TOML"),
        (
            "wrong-type.toml",
            "[mpc]\nsolver = \"fastest\"\n",
            "fastest",
        ),
    ];
    for (file, text, needle) in cases {
        let path = scenario_file(file, text);
        let out = alight(&["sim", "--scenario", &path]);
        assert_eq!(out.status.code(), Some(2), "{file}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{file}: {err}");
        assert!(!err.contains("panicked"), "{file}: {err}");
    }
    let out = alight(&["sim", "--scenario", "no-such-scenario"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no-such-scenario"));
    let out = alight(&["sim", "--scenario", "/nonexistent/dir/x.toml"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn config_prints_a_loadable_default() {
    let out = alight(&["config"]);
    assert!(out.status.success());
    let path = scenario_file("default.toml", &String::from_utf8_lossy(&out.stdout));
    let out = alight(&["sim", "--scenario", &path, "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn eval_vision_json_and_misses_directory() {
    let dir = std::env::temp_dir().join(format!("alight-cli-misses-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = alight(&[
        "eval",
        "vision",
        "--frames",
        "40",
        "--seed",
        "3",
        "--json",
        "--misses",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["frames"], 40);
    for key in [
        "recall_full_view",
        "recall_full_view_by_height",
        "recall_partial_view",
        "false_positives_per_1000_frames",
        "localization_error_rel",
        "by_height",
        "by_range",
        "by_minor_axis_px",
        "by_view",
        "detect_time_ms",
    ] {
        assert!(v.get(key).is_some(), "missing {key}: {v}");
    }
    // One CSV row (and one PNG) per missed or wrong frame.
    let csv = std::fs::read_to_string(dir.join("misses.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert!(rows[0].starts_with("frame,outcome,height_m"), "{}", rows[0]);
    for row in &rows[1..] {
        let frame: u64 = row.split(',').next().unwrap().parse().unwrap();
        assert!(dir.join(format!("frame_{frame:05}.png")).exists(), "{row}");
        assert!(
            row.contains("Miss") || row.contains("FalsePositive"),
            "{row}"
        );
    }
    // A directory that cannot be created is an error before any work.
    let blocker = dir.join("misses.csv");
    let out = alight(&[
        "eval",
        "vision",
        "--frames",
        "1",
        "--misses",
        blocker.join("sub").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot create"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn eval_vision_through_another_camera() {
    // The built-in MBZIRC calibration: rendered, detected and localized through its distortion.
    let out = alight(&[
        "eval", "vision", "--frames", "30", "--seed", "4", "--json", "--camera", "mbzirc",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["frames"], 30);
    let recall = v["recall_full_view"]
        .as_f64()
        .expect("some full views in 30 frames");
    assert!(recall > 0.8, "{v}");
    // A camera file that cannot be read is a clear error naming it.
    let out = alight(&[
        "eval",
        "vision",
        "--frames",
        "1",
        "--camera",
        "/nonexistent/camera.toml",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/camera.toml"));
}

#[test]
fn every_scenario_takes_the_rendered_camera_and_out() {
    // A task scenario (following the predicted car) through rendered images and the stack's
    // perception, with the trajectory log: the same report as a mission's.
    let short = scenario_file(
        "short-follow-estimated.toml",
        "task = \"follow\"\n[follow]\nlaps = 0.1\nsetpoint = \"estimated\"\n",
    );
    let dir = std::env::temp_dir().join(format!("alight-cli-rendered-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = alight(&[
        "sim",
        "--scenario",
        &short,
        "--camera",
        "rendered",
        "--json",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["schema_version"], 2);
    assert_eq!(v["camera"], "rendered");
    assert_eq!(v["task"], "follow");
    assert_eq!(v["outcome"], "completed");
    assert!(
        v["metrics"]["perception_frames"].as_f64().unwrap() > 50.0,
        "{v}"
    );
    assert!(v["metrics"]["follow_rms_error_m"].as_f64().is_some(), "{v}");
    let csv = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    assert!(
        csv.lines().nth(1).unwrap().contains(",follow,"),
        "{csv:.300}"
    );
    assert!(dir.join("top_view.png").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_stack_config_and_a_belief_set_against_the_world() {
    let out = alight(&["config", "--stack"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(text.contains("[pad]") && text.contains("[airframe]") && text.contains("[road]"));
    assert!(
        !text.contains("[wind]") && !text.contains("[vehicle]"),
        "{text}"
    );
    let wrong = scenario_file("wrong-pad.toml", "[pad]\nheight_m = 1.3\n");
    let out = alight(&["config", "--scenario", &wrong]);
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        text.contains("pad.height_m = 1.3 (world: car.pad_height_m = 1.5)"),
        "{text}"
    );
    let out = alight(&["sim", "--scenario", &wrong, "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["belief_overrides"]["pad.height_m"], 1.3, "{v}");
    // A fact stated twice, the old way: exit 2, naming where it lives now.
    let twice = scenario_file("twice.toml", "[mission]\npad_height_m = 1.2\n");
    let out = alight(&["sim", "--scenario", &twice]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("car.pad_height_m") && err.contains("pad.height_m"),
        "{err}"
    );
}

#[test]
fn eval_tick_cost_reports_percentiles() {
    let out = alight(&["eval", "tick-cost", "--seeds", "1", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["schema_version"], 2);
    let all = &v["all"];
    assert!(all["calls"].as_u64().unwrap() > 1000, "{v}");
    assert!(all["p99_us"].as_f64().unwrap() >= all["median_us"].as_f64().unwrap());
    assert!(v["by_phase"]["land"]["calls"].as_u64().is_some(), "{v}");
}
