//! `alight fly` against `alight sim --serve-mavlink` over UDP on this machine, two processes in
//! (2×) real time: takes off, finds, follows and lands on the car for each autopilot; and the
//! command-line errors that name what is wrong.
#![allow(clippy::unwrap_used)]

use std::net::UdpSocket;
use std::process::{Command, Stdio};

fn free_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn loopback(autopilot: &str, seed: u64) -> (serde_json::Value, serde_json::Value) {
    run_loopback(autopilot, seed, None, &[])
}

/// With `landing_target`: that scenario file on both sides, the operator on the vehicle's,
/// `--output landing-target` on the companion's.
fn run_loopback(
    autopilot: &str,
    seed: u64,
    landing_target: Option<&str>,
    fly_more: &[&str],
) -> (serde_json::Value, serde_json::Value) {
    let (link, camera) = (free_port(), free_port());
    let (vehicle_extra, fly_extra): (Vec<&str>, Vec<&str>) = match landing_target {
        Some(file) => (
            vec!["--scenario", file, "--operator", "precision-landing"],
            vec!["--scenario", file, "--output", "landing-target"],
        ),
        None => (vec![], vec![]),
    };
    let vehicle = Command::new(env!("CARGO_BIN_EXE_alight"))
        .args([
            "sim",
            "--serve-mavlink",
            &format!("udpin:127.0.0.1:{link}"),
            "--as",
            autopilot,
            "--serve-camera",
            &format!("udpin:127.0.0.1:{camera}"),
            "--speed",
            "2",
            "--seed",
            &seed.to_string(),
            "--wait-s",
            "20",
            "--json",
        ])
        .args(&vehicle_extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(300));
    let fly = Command::new(env!("CARGO_BIN_EXE_alight"))
        .args([
            "fly",
            "--connect",
            &format!("udpout:127.0.0.1:{link}"),
            "--autopilot",
            autopilot,
            "--camera",
            &format!("sim:127.0.0.1:{camera}"),
            "--speed",
            "2",
            "--timeout-s",
            "200",
            "--json",
        ])
        .args(&fly_extra)
        .args(fly_more)
        .output()
        .unwrap();
    let served = vehicle.wait_with_output().unwrap();
    let parse = |o: &std::process::Output| -> serde_json::Value {
        let text = String::from_utf8_lossy(&o.stdout);
        serde_json::from_str(text.trim())
            .unwrap_or_else(|e| panic!("{e}: {text} / {}", String::from_utf8_lossy(&o.stderr)))
    };
    (parse(&fly), parse(&served))
}

#[test]
fn fly_lands_on_the_car_through_the_simulated_px4_and_ardupilot() {
    for autopilot in ["px4", "ardupilot"] {
        let (fly, vehicle) = loopback(autopilot, 1);
        assert_eq!(fly["ending"], "Landed", "{fly} {vehicle}");
        assert_eq!(vehicle["outcome"], "landed", "{fly} {vehicle}");
        assert_eq!(
            vehicle["armed"], false,
            "forced disarm on the roof: {vehicle}"
        );
        assert!(fly["detections"].as_u64().unwrap() > 50, "{fly}");
        // TIMESYNC found the vehicle's 7.5 s boot offset (less the start-up gap).
        let offset = fly["timesync_offset_ns"].as_i64().unwrap() as f64 * 1e-9;
        assert!((6.0..7.6).contains(&offset), "{fly}");
    }
}

/// The MBZIRC scenario with the car at `kmh`, as a file both sides read.
fn scenario_at(kmh: f64) -> std::path::PathBuf {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/mbzirc2017.toml"
    ))
    .unwrap();
    let path =
        std::env::temp_dir().join(format!("alight-car-{kmh}-kmh-{}.toml", std::process::id()));
    std::fs::write(
        &path,
        format!("{text}\n[car]\nspeed_profile = [{{ from_s = 0.0, speed_kmh = {kmh:.1} }}]\n"),
    )
    .unwrap();
    path
}

#[test]
fn a_stock_precision_landing_lands_on_alights_landing_target() {
    // PX4's AUTO.PRECLAND on a parked car; ArduPilot's LAND with a moving target at 5 km/h
    // (stock PX4 does not land on a moving car: docs/results.md).
    for (autopilot, kmh) in [("px4", 0.0), ("ardupilot", 5.0)] {
        let path = scenario_at(kmh);
        let file = path.to_str().unwrap();
        let (fly, vehicle) = run_loopback(autopilot, 1, Some(file), &[]);
        std::fs::remove_file(&path).ok();
        assert_eq!(vehicle["outcome"], "landed", "{fly} {vehicle}");
        assert_eq!(fly["output"], "landing-target", "{fly}");
        assert_eq!(fly["ending"], "TelemetryEnded", "{fly} {vehicle}");
        assert!(fly["landing_targets"].as_u64().unwrap() > 50, "{fly}");
        assert!(
            vehicle["landing_targets_taken"].as_u64().unwrap() > 50,
            "{vehicle}"
        );
        assert!(
            vehicle["precision_landing_from_s"].as_f64().is_some(),
            "{vehicle}"
        );
    }
}

#[test]
fn the_flight_log_of_fly_replays_bit_for_bit_and_reads_from_python() {
    let log = std::env::temp_dir().join(format!("alight-fly-{}.mcap", std::process::id()));
    let file = log.to_str().unwrap();
    let (fly, vehicle) = run_loopback("ardupilot", 2, None, &["--log", file]);
    assert_eq!(fly["ending"], "Landed", "{fly} {vehicle}");
    assert_eq!(fly["log_error"], serde_json::Value::Null, "{fly}");
    let replay = Command::new(env!("CARGO_BIN_EXE_alight"))
        .args(["replay", file, "--json"])
        .output()
        .unwrap();
    let report: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&replay.stdout).trim()).unwrap();
    assert_eq!(replay.status.code(), Some(0), "{report}");
    assert_eq!(report["identical"], true, "{report}");
    assert!(report["ticks"].as_u64().unwrap() > 1000, "{report}");
    let info = Command::new(env!("CARGO_BIN_EXE_alight"))
        .args(["log", "info", file])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&info.stdout);
    assert!(
        text.contains("/mavlink/clock") && text.contains("mavlink"),
        "{text}"
    );
    if let Ok(python) = std::env::var("ALIGHT_PYTHON") {
        let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scripts/check_log.py");
        let out = Command::new(python).arg(script).arg(file).output().unwrap();
        assert!(
            out.status.success(),
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    } else {
        eprintln!("note: ALIGHT_PYTHON is not set; the Python reader's check is skipped here");
    }
    std::fs::remove_file(&log).ok();
}

#[test]
fn bad_addresses_are_named() {
    let out = Command::new(env!("CARGO_BIN_EXE_alight"))
        .args([
            "fly",
            "--connect",
            "serial:/dev/alight-no-such-port:921600",
            "--autopilot",
            "px4",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("serial"), "{err}");
    let out = Command::new(env!("CARGO_BIN_EXE_alight"))
        .args(["sim", "--serve-mavlink", "pigeon:1", "--as", "px4"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("expected udpin"));
}

/// `fly` over TCP with message signing (keys `fly_key` and `vehicle_key`), PX4 at 4×.
fn signed_tcp(fly_key: &str, vehicle_key: &str) -> (std::process::Output, std::process::Output) {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let camera = free_port();
    let vehicle = Command::new(env!("CARGO_BIN_EXE_alight"))
        .args([
            "sim",
            "--serve-mavlink",
            &format!("tcpin:127.0.0.1:{port}"),
            "--as",
            "px4",
            "--serve-camera",
            &format!("udpin:127.0.0.1:{camera}"),
            "--speed",
            "4",
            "--seed",
            "3",
            "--wait-s",
            "8",
            "--signing-key",
            vehicle_key,
            "--json",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(300));
    let fly = Command::new(env!("CARGO_BIN_EXE_alight"))
        .args([
            "fly",
            "--connect",
            &format!("tcpout:127.0.0.1:{port}"),
            "--autopilot",
            "px4",
            "--camera",
            &format!("sim:127.0.0.1:{camera}"),
            "--speed",
            "4",
            "--timeout-s",
            "200",
            "--signing-key",
            fly_key,
            "--json",
        ])
        .output()
        .unwrap();
    (fly, vehicle.wait_with_output().unwrap())
}

#[test]
fn a_signed_tcp_link_lands_and_a_wrong_key_is_refused() {
    let key = "00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff";
    let (fly, vehicle) = signed_tcp(key, key);
    let parse = |o: &std::process::Output| -> serde_json::Value {
        serde_json::from_str(String::from_utf8_lossy(&o.stdout).trim())
            .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&o.stderr)))
    };
    let (f, v) = (parse(&fly), parse(&vehicle));
    assert_eq!(f["ending"], "Landed", "{f} {v}");
    assert_eq!(v["outcome"], "landed", "{f} {v}");
    assert_eq!(f["link"]["rejected"], 0, "{f}");
    // The other side signs with another key: nothing it sends is taken, so the parameters the
    // companion reads never answer and it refuses to fly.
    let other = "ff".repeat(32);
    let (fly, _) = signed_tcp(key, &other);
    assert_eq!(fly.status.code(), Some(2));
    let err = String::from_utf8_lossy(&fly.stderr);
    assert!(err.contains("PARAM_REQUEST_READ"), "{err}");
    // A malformed key is named.
    let out = Command::new(env!("CARGO_BIN_EXE_alight"))
        .args([
            "fly",
            "--connect",
            "udpout:127.0.0.1:9",
            "--autopilot",
            "px4",
            "--signing-key",
            "beef",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("64 hexadecimal"));
}
