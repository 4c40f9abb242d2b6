//! Flight logs from the command line: `sim --log`, `replay` (exit 0 / 1 / 2, `--json`,
//! `--stack`), `log info`, `log plots` (the same CSV as `sim --out`), `campaign --log-dir`, and
//! the files read from outside by the Python `mcap` reader with every message validated against
//! its JSON Schema (when `ALIGHT_PYTHON` names a Python with `mcap` and `jsonschema`, as `.ci/run`
//! sets it up).
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn alight(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_alight"))
        .args(args)
        .output()
        .unwrap()
}

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("alight-flight-log-test-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn path(name: &str) -> String {
    dir().join(name).to_string_lossy().into_owned()
}

fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn json(out: &Output) -> serde_json::Value {
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Validate logs with the Python reader, if a Python with `mcap` and `jsonschema` is given.
fn python_check(files: &[&str]) {
    let Ok(python) = std::env::var("ALIGHT_PYTHON") else {
        eprintln!("note: ALIGHT_PYTHON is not set; the Python reader's check is skipped here");
        return;
    };
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/check_log.py");
    let out = Command::new(python)
        .arg(script)
        .args(files)
        .output()
        .unwrap();
    ok(&out);
}

#[test]
fn sim_log_replays_identically_and_derives_the_same_csv() {
    let (log, out_dir, plots) = (path("m.mcap"), path("sim-out"), path("log-out"));
    ok(&alight(&[
        "sim", "--seed", "3", "--log", &log, "--out", &out_dir,
    ]));
    let r = alight(&["replay", &log]);
    ok(&r);
    let text = String::from_utf8_lossy(&r.stdout);
    assert!(text.contains("identical over"), "{text}");
    let r = alight(&["replay", &log, "--json"]);
    ok(&r);
    let v = json(&r);
    assert_eq!(v["identical"], true);
    assert_eq!(v["truncated"], false);
    assert!(v["first_divergence_tick"].is_null());
    assert!(v["ticks"].as_u64().unwrap() > 500);
    assert!(
        v["max_abs_diff"]["command.thrust_n"].as_f64() == Some(0.0),
        "{v}"
    );

    let info = alight(&["log", "info", &log, "--json"]);
    ok(&info);
    let v = json(&info);
    assert_eq!(v["metadata"]["seed"], "3");
    assert_eq!(v["metadata"]["task"], "mission");
    let topics: Vec<&str> = v["channels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["topic"].as_str().unwrap())
        .collect();
    for t in [
        "/alight/input",
        "/alight/output",
        "/alight/prediction",
        "/alight/horizon",
        "/world/truth",
        "/tf",
        "/scene",
        "/log",
    ] {
        assert!(topics.contains(&t), "{t} missing from {topics:?}");
    }
    ok(&alight(&["log", "info", &log]));

    ok(&alight(&["log", "plots", &log, "--out", &plots]));
    let a = std::fs::read(Path::new(&out_dir).join("trajectory.csv")).unwrap();
    let b = std::fs::read(Path::new(&plots).join("trajectory.csv")).unwrap();
    assert!(a == b, "log plots' trajectory.csv differs from sim --out's");
    assert!(Path::new(&plots).join("top_view.png").exists());

    // A changed stack diverges: exit 1, and the JSON says where.
    let stack = path("changed-stack.toml");
    let config = alight(&["config", "--stack"]);
    ok(&config);
    let text = String::from_utf8_lossy(&config.stdout).replace(
        "position_gain_vertical = ",
        "position_gain_vertical = 1.5e0 # was ",
    );
    assert!(
        text.contains("1.5e0 # was"),
        "no position_gain_vertical in the stack config"
    );
    std::fs::write(&stack, format!("{text}\n[wind]\nspeed_mps = 3.0\n")).unwrap();
    let r = alight(&["replay", &log, "--stack", &stack, "--json"]);
    assert_eq!(
        r.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    let v = json(&r);
    assert_eq!(v["identical"], false);
    assert_eq!(v["logged_stack"], false);
    assert!(v["first_divergence_tick"].as_u64().is_some());
    assert!(
        String::from_utf8_lossy(&r.stderr).contains("ignores"),
        "no warning about [wind]"
    );
    python_check(&[&log]);
}

#[test]
fn unreadable_logs_exit_2_naming_the_problem() {
    let garbage = path("garbage.mcap");
    std::fs::write(&garbage, b"\x89MCAP0\r\n this is not a log").unwrap();
    let r = alight(&["replay", &garbage]);
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("garbage.mcap"), "{err}");
    let r = alight(&["replay", &path("absent.mcap")]);
    assert_eq!(r.status.code(), Some(2));
    let text = path("text.mcap");
    std::fs::write(&text, "hello").unwrap();
    let r = alight(&["log", "info", &text]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("not an MCAP file"));
}

#[test]
fn a_log_cut_mid_flight_replays_and_says_so() {
    let log = path("cut-source.mcap");
    ok(&alight(&["sim", "--seed", "5", "--log", &log]));
    let bytes = std::fs::read(&log).unwrap();
    let cut = path("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 3 / 5]).unwrap();
    let r = alight(&["replay", &cut, "--json"]);
    ok(&r);
    let v = json(&r);
    assert_eq!(v["truncated"], true);
    assert_eq!(v["identical"], true);
    assert!(v["ticks"].as_u64().unwrap() > 100);
    let r = alight(&["replay", &cut]);
    ok(&r);
    assert!(String::from_utf8_lossy(&r.stdout).contains("truncated"));
}

#[test]
fn rendered_task_logs_hold_the_camera_frames() {
    let scenario = path("short-rendered.toml");
    std::fs::write(&scenario, "[arena]\nduration_s = 6.0\n").unwrap();
    let log = path("rendered.mcap");
    ok(&alight(&[
        "sim",
        "--scenario",
        &scenario,
        "--camera",
        "rendered",
        "--log",
        &log,
        "--log-images",
    ]));
    ok(&alight(&["replay", &log]));
    let v = json(&alight(&["log", "info", &log, "--json"]));
    let images = v["channels"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["topic"] == "/camera/image")
        .expect("an image channel")
        .clone();
    assert_eq!(images["schema"], "foxglove.CompressedImage");
    assert!(images["messages"].as_u64().unwrap() > 100, "{images}");
    let follow = path("short-follow.toml");
    std::fs::write(&follow, "task = \"follow\"\n[follow]\nlaps = 0.1\n").unwrap();
    let flog = path("follow.mcap");
    ok(&alight(&[
        "sim",
        "--scenario",
        &follow,
        "--log",
        &flog,
        "--log-every-tick",
    ]));
    ok(&alight(&["replay", &flog]));
    python_check(&[&log, &flog]);
}

#[test]
fn campaigns_log_the_chosen_seeds() {
    let out = path("campaign");
    let logs = path("campaign-logs");
    let r = alight(&[
        "campaign",
        "--scenario",
        "mbzirc2017",
        "--trials",
        "3",
        "--out",
        &out,
        "--log-dir",
        &logs,
        "--log-seeds",
        "2,3",
    ]);
    ok(&r);
    let mut names: Vec<String> = std::fs::read_dir(&logs)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["mbzirc2017-seed2.mcap", "mbzirc2017-seed3.mcap"]);
    ok(&alight(&[
        "replay",
        &format!("{logs}/mbzirc2017-seed2.mcap"),
    ]));
    // Failures only (the default): these seeds all land, so nothing is written.
    let quiet = path("campaign-failures");
    ok(&alight(&[
        "campaign",
        "--scenario",
        "mbzirc2017",
        "--trials",
        "2",
        "--out",
        &path("c2"),
        "--log-dir",
        &quiet,
    ]));
    assert!(std::fs::read_dir(&quiet).map_or(0, |d| d.count()) == 0);
    let r = alight(&[
        "campaign",
        "--scenario",
        "mbzirc2017",
        "--trials",
        "2",
        "--out",
        &path("c3"),
        "--log-dir",
        &quiet,
        "--log-seeds",
        "two",
    ]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("--log-seeds"));
}
