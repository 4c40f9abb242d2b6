//! `alight eval mavlink-latency`: the loop's latency over a real link — `alight sim
//! --serve-mavlink` and `alight fly` as two processes over UDP on this machine, one flight per
//! seed; from each, `fly`'s own measure (an ODOMETRY found → its attitude target sent, every
//! odometry message), and the flight's outcome. The loop must never wait on I/O: the targets
//! are ≤ 1 ms median and ≤ 5 ms p99.

use serde::Serialize;
use std::net::UdpSocket;
use std::process::{Command, ExitCode, Stdio};

/// One flight.
#[derive(Debug, Serialize)]
struct Flight {
    seed: u64,
    outcome: serde_json::Value,
    ending: serde_json::Value,
    landing_time_s: serde_json::Value,
    median_us: f64,
    p99_us: f64,
    max_us: f64,
    samples: u64,
}

/// The evaluation.
#[derive(Debug, Serialize)]
struct Report {
    autopilot: String,
    speed: f64,
    flights: Vec<Flight>,
    /// The median of the flights' medians, µs.
    median_us: Option<f64>,
    /// The largest p99 of any flight, µs.
    worst_p99_us: Option<f64>,
    /// The largest single latency, µs.
    max_us: Option<f64>,
    landed: usize,
}

fn free_port() -> std::io::Result<u16> {
    Ok(UdpSocket::bind("127.0.0.1:0")?.local_addr()?.port())
}

fn flight(exe: &std::path::Path, autopilot: &str, seed: u64, speed: f64) -> Result<Flight, String> {
    let (link, camera) = (
        free_port().map_err(|e| e.to_string())?,
        free_port().map_err(|e| e.to_string())?,
    );
    let speed_text = speed.to_string();
    let vehicle = Command::new(exe)
        .args([
            "sim",
            "--serve-mavlink",
            &format!("udpin:127.0.0.1:{link}"),
            "--as",
            autopilot,
        ])
        .args(["--serve-camera", &format!("udpin:127.0.0.1:{camera}")])
        .args([
            "--speed",
            &speed_text,
            "--seed",
            &seed.to_string(),
            "--wait-s",
            "20",
            "--json",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("cannot start the simulator: {e}"))?;
    std::thread::sleep(std::time::Duration::from_millis(300));
    let fly = Command::new(exe)
        .args([
            "fly",
            "--connect",
            &format!("udpout:127.0.0.1:{link}"),
            "--autopilot",
            autopilot,
        ])
        .args(["--camera", &format!("sim:127.0.0.1:{camera}")])
        .args(["--speed", &speed_text, "--timeout-s", "900", "--json"])
        .output()
        .map_err(|e| format!("cannot start fly: {e}"))?;
    let served = vehicle
        .wait_with_output()
        .map_err(|e| format!("the simulator: {e}"))?;
    let parse = |o: &std::process::Output, who: &str| -> Result<serde_json::Value, String> {
        serde_json::from_slice(o.stdout.trim_ascii()).map_err(|e| {
            format!(
                "{who} (seed {seed}): {e}: {}",
                String::from_utf8_lossy(&o.stderr).trim()
            )
        })
    };
    let (f, v) = (parse(&fly, "fly")?, parse(&served, "sim --serve-mavlink")?);
    let l = &f["loop_latency_us"];
    let num = |x: &serde_json::Value| x.as_f64().unwrap_or(f64::NAN);
    Ok(Flight {
        seed,
        outcome: v["outcome"].clone(),
        ending: f["ending"].clone(),
        landing_time_s: v["landing_time_s"].clone(),
        median_us: num(&l["median"]),
        p99_us: num(&l["p99"]),
        max_us: num(&l["max"]),
        samples: l["n"].as_u64().unwrap_or(0),
    })
}

/// Run it.
pub fn mavlink_latency(
    autopilot: &str,
    seeds: u64,
    seed0: u64,
    speed: f64,
    json: bool,
) -> ExitCode {
    if seeds == 0 || seeds > 100 {
        eprintln!("error: --seeds must be in 1..=100 (each is a flight in real time)");
        return ExitCode::from(2);
    }
    if !(speed.is_finite() && speed > 0.0 && speed <= 10.0) {
        eprintln!("error: --speed must be in (0, 10]");
        return ExitCode::from(2);
    }
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => {
            eprintln!("error: cannot find this binary to start the two sides: {e}");
            return ExitCode::from(2);
        }
    };
    let mut flights = Vec::new();
    for seed in seed0..seed0 + seeds {
        match flight(&exe, autopilot, seed, speed) {
            Ok(f) => {
                if !json {
                    println!(
                        "  seed {:>3}: {:<8} latency median {:>7.1} µs, p99 {:>7.1} µs, max {:>8.1} µs over {} odometry messages",
                        f.seed,
                        f.outcome.as_str().unwrap_or("?"),
                        f.median_us,
                        f.p99_us,
                        f.max_us,
                        f.samples
                    );
                }
                flights.push(f);
            }
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        }
    }
    let mut medians: Vec<f64> = flights
        .iter()
        .map(|f| f.median_us)
        .filter(|x| x.is_finite())
        .collect();
    medians.sort_by(f64::total_cmp);
    let fold = |g: fn(&Flight) -> f64| {
        flights
            .iter()
            .map(g)
            .filter(|x| x.is_finite())
            .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))
    };
    let report = Report {
        autopilot: autopilot.to_string(),
        speed,
        median_us: (!medians.is_empty()).then(|| medians[medians.len() / 2]),
        worst_p99_us: fold(|f| f.p99_us),
        max_us: fold(|f| f.max_us),
        landed: flights.iter().filter(|f| f.outcome == "landed").count(),
        flights,
    };
    if json {
        return crate::json::exit_versioned(&report);
    }
    let show = |x: Option<f64>| x.map_or("—".into(), |v| format!("{v:.1} µs"));
    println!(
        "alight eval mavlink-latency ({autopilot}, {speed}× real time, UDP on this machine): {} of {} landed; median {} (target ≤ 1000 µs), worst p99 {} (target ≤ 5000 µs), max {}",
        report.landed,
        report.flights.len(),
        show(report.median_us),
        show(report.worst_p99_us),
        show(report.max_us)
    );
    ExitCode::SUCCESS
}
