//! `alight fly` checked by an independent peer: pymavlink (PyPI) plays a PX4 vehicle and checks
//! the heartbeat, the attitude targets' rate, quaternions, thrust and type mask, and the order of
//! the mode and arm requests (`scripts/pymavlink_vehicle.py`). Runs when `ALIGHT_PYTHON` names a
//! Python with pymavlink, as `.ci/run` sets it up.
#![allow(clippy::unwrap_used)]

use std::net::UdpSocket;
use std::path::Path;
use std::process::Command;

#[test]
fn pymavlink_as_the_vehicle_accepts_what_fly_sends() {
    let Ok(python) = std::env::var("ALIGHT_PYTHON") else {
        eprintln!("note: ALIGHT_PYTHON is not set; the pymavlink peer's check is skipped here");
        return;
    };
    let has_pymavlink = Command::new(&python)
        .args(["-c", "import pymavlink"])
        .status()
        .is_ok_and(|s| s.success());
    assert!(
        has_pymavlink,
        "{python} has no pymavlink (pip install pymavlink)"
    );
    let port = UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/pymavlink_vehicle.py");
    let peer = Command::new(&python)
        .arg(script)
        .args([&port.to_string(), "4"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(800));
    let fly = Command::new(env!("CARGO_BIN_EXE_alight"))
        .args([
            "fly",
            "--connect",
            &format!("udpout:127.0.0.1:{port}"),
            "--autopilot",
            "px4",
            "--timeout-s",
            "4.5",
            "--json",
        ])
        .output()
        .unwrap();
    let checked = peer.wait_with_output().unwrap();
    let report = String::from_utf8_lossy(&checked.stdout);
    eprintln!("{report}{}", String::from_utf8_lossy(&checked.stderr));
    eprintln!("fly: {}", String::from_utf8_lossy(&fly.stdout));
    assert!(
        checked.status.success(),
        "the peer's checks failed:\n{report}"
    );
    assert!(
        report.lines().filter(|l| l.starts_with("ok")).count() >= 10,
        "{report}"
    );
}
