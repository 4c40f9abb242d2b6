//! `alight fly --connect ADDR --autopilot px4|ardupilot [--camera sim:ADDR2] [--scenario F]
//! [--speed K]`: the stack against a flight controller over MAVLink (docs/mavlink.md). The loop
//! is driven by the autopilot's odometry: it polls the link every 0.2 ms and runs the
//! `Companion` as soon as an ODOMETRY arrives (or 10 ms after its last run without one), fed
//! what arrived on the link and the camera channel; the time from the odometry's arrival to the
//! attitude target's departure is measured (`loop_latency_us` in `--json`). It ends when the supervision ends (landed, a pilot took over, stale or late
//! telemetry) or after `--timeout-s`; `--json` reports how, and the exit code is 0 only for a
//! landing. It refuses to fly when TIMESYNC shows the autopilot's clock at another rate
//! (`--speed` must match the simulator's). Ctrl-C is the operator's abort: the supervision hands
//! over to the hold, repeating the request for up to 2 s until a heartbeat shows it.
//!
//! `--output landing-target`: alight commands nothing and sends `LANDING_TARGET` for the
//! autopilot's own precision landing (the pilot or a ground station flies); it ends when the
//! vehicle disarms after having been armed (`VehicleDisarmed`), when its telemetry stops for 2 s
//! after it flowed (`TelemetryEnded`: the vehicle was switched off, or the simulator ended), at
//! Ctrl-C (`OperatorAbort`), or after `--timeout-s`; exit 0 for the first two.

use crate::camera::CameraFeed;
use crate::realtime::{check_speed, fail, link_json, open_link, ScaledClock};
use alight_harness::field_record::FieldRecorder;
use alight_harness::mavlink_vehicle::ARENA_ORIGIN;
use alight_harness::Scenario;
use alight_mavlink::{AutopilotKind, Ending, Stage};
use alight_mission::companion::{Companion, CompanionOutput, PixelDetection, COMPANION_IDS};
use alight_msgs::{Time, Vec3};
use std::process::ExitCode;

/// What `fly` needs.
pub struct FlyArgs<'a> {
    /// `--connect`.
    pub connect: &'a str,
    /// `--autopilot`.
    pub kind: AutopilotKind,
    /// `--camera sim:HOST:PORT`.
    pub camera: Option<&'a str>,
    /// Clock speed.
    pub speed: f64,
    /// Give up after this long (the scaled clock), s.
    pub timeout_s: f64,
    /// What alight sends.
    pub output: CompanionOutput,
    /// `--signing-key`.
    pub signing_key: Option<&'a str>,
    /// `--log`.
    pub log: Option<&'a std::path::Path>,
    /// Print JSON.
    pub json: bool,
}

/// Run it (module docs).
pub fn fly(scenario: &Scenario, a: &FlyArgs) -> ExitCode {
    if let Err(code) = check_speed(a.speed) {
        return code;
    }
    let mut link = match open_link("--connect", a.connect, COMPANION_IDS, a.signing_key) {
        Ok(l) => l,
        Err(code) => return code,
    };
    let stack = scenario.stack();
    let mut start = Vec3::from(scenario.arena.start_m);
    start.z += scenario.world().contact.leg_length_m;
    let period = Time::from_millis(10);
    let mut companion = match Companion::new(&stack, a.kind, start, ARENA_ORIGIN, period) {
        Ok(c) => c.with_output(a.output),
        Err(e) => return fail(format!("{e}")),
    };
    let reporting_only = a.output == CompanionOutput::LandingTarget;
    let output_name = if reporting_only {
        "landing-target"
    } else {
        "attitude"
    };
    let started_unix_ns = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as i128);
    let mut recorder = match a.log.map(|path| {
        FieldRecorder::create(path, scenario, a.kind, output_name, started_unix_ns)
            .map_err(|e| format!("--log {}: {e}", path.display()))
    }) {
        None => None,
        Some(Ok(r)) => Some(r),
        Some(Err(e)) => return fail(e),
    };
    let mut was_armed = false;
    let clock = ScaledClock::new(a.speed);
    let mut camera = match a.camera.map(|spec| CameraFeed::open(spec, &stack, &clock)) {
        None => None,
        Some(Ok(feed)) => Some(feed),
        Some(Err(e)) => return fail(format!("--camera {e}")),
    };
    let abort = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    {
        let abort = abort.clone();
        // A second handler cannot be set (tests run one `fly` per process): then no Ctrl-C abort.
        let _ = ctrlc::set_handler(move || abort.store(true, std::sync::atomic::Ordering::SeqCst));
    }
    let mut ended_at: Option<Time> = None;
    let (mut inbound, mut outbound) = (Vec::new(), Vec::new());
    let mut pixels: Vec<PixelDetection> = Vec::new();
    let mut rate_checked = false;
    let mut last_step: Option<Time> = None;
    let mut latencies_us: Vec<f64> = Vec::with_capacity(100_000);
    let mut now: Time;
    let ending = loop {
        let arrived_at = std::time::Instant::now();
        link.poll(&mut inbound);
        now = clock.now();
        let odometry = inbound.iter().any(|(h, m)| {
            (h.system_id, h.component_id) == alight_mission::companion::VEHICLE_IDS
                && matches!(
                    m,
                    alight_mavlink::mavlink::dialects::common::MavMessage::ODOMETRY(_)
                )
        });
        let due = last_step.is_none_or(|l| now - l >= period);
        if !odometry && !due {
            std::thread::sleep(std::time::Duration::from_micros(200));
            continue;
        }
        last_step = Some(now);
        pixels.clear();
        if let Some(cam) = &mut camera {
            cam.set_height_hint(companion.height_above_pad_m());
            cam.drain(&mut pixels);
        }
        if abort.load(std::sync::atomic::Ordering::SeqCst) {
            companion.abort();
        }
        companion.step(now, &inbound, &pixels, &mut outbound);
        inbound.clear();
        for (_, msg) in outbound.drain(..) {
            link.send(&msg);
        }
        if let Some(r) = &mut recorder {
            r.period(
                &companion.io(),
                companion.clock(),
                companion.stats().reboots,
            );
        }
        if odometry && latencies_us.len() < latencies_us.capacity() {
            latencies_us.push(arrived_at.elapsed().as_secs_f64() * 1e6);
        }
        if !rate_checked {
            if let Some(rate) = companion.clock().rate(2_000_000_000) {
                rate_checked = true;
                if (rate - 1.0).abs() > 0.05 {
                    return fail(format!(
                        "the autopilot's clock runs {rate:.2}× ours: give both sides the same --speed"
                    ));
                }
            }
        }
        if reporting_only {
            was_armed |= companion.reported_armed();
            if abort.load(std::sync::atomic::Ordering::SeqCst) {
                break Some("OperatorAbort".to_string());
            }
            if was_armed && !companion.reported_armed() {
                break Some("VehicleDisarmed".to_string());
            }
            if companion.telemetry_age_s(now).is_some_and(|age| age > 2.0) {
                break Some("TelemetryEnded".to_string());
            }
        }
        if let Stage::Ended(e) = companion.stage() {
            // A hand-over to the hold waits (up to 2 s) for the heartbeat to show it.
            let wants_hold = matches!(
                e,
                Ending::StaleTelemetry | Ending::LateTelemetry | Ending::OperatorAbort
            );
            let since = *ended_at.get_or_insert(now);
            let held = companion.reported_mode() == Some(alight_mavlink::FlightMode::Hold);
            if !wants_hold || held || (now - since).as_secs_f64() > 2.0 {
                break Some(format!("{e:?}"));
            }
        }
        if now.as_secs_f64() > a.timeout_s {
            break None;
        }
    };
    let log_error = recorder
        .take()
        .and_then(|r| r.finish().err())
        .map(|e| e.to_string());
    for w in companion.parameter_warnings() {
        eprintln!("warning: parameter {w}");
    }
    if let Some(why) = companion.refusal() {
        for line in why {
            eprintln!("error: refusing to fly: {line}");
        }
        return ExitCode::from(2);
    }
    let stats = companion.stats();
    latencies_us.sort_by(f64::total_cmp);
    let quantile = |p: f64| {
        (!latencies_us.is_empty())
            .then(|| latencies_us[((latencies_us.len() - 1) as f64 * p).round() as usize])
    };
    let report = serde_json::json!({
        "autopilot": a.kind.name(),
        "output": output_name,
        "log": a.log.map(|p| p.display().to_string()),
        "log_error": log_error,
        "autopilot_reboots": stats.reboots,
        "parameter_warnings": companion.parameter_warnings(),
        "ending": ending,
        "final_mode": companion.reported_mode().map(|m| m.name()),
        "phase": companion.last_output().and_then(|o| o.phase).map(|p| p.name()),
        "time_s": now.as_secs_f64(),
        "loop_latency_us": {
            "median": quantile(0.5),
            "p99": quantile(0.99),
            "max": quantile(1.0),
            "n": latencies_us.len(),
        },
        "timesync_offset_ns": companion.clock().offset_ns(),
        "link": link_json(&link.stats()),
        "foreign_ignored": stats.foreign_ignored,
        "detections": stats.detections,
        "landing_targets": stats.landing_targets,
        "camera": camera.as_ref().map(|c| serde_json::json!({
            "frames_without_pattern": c.misses,
            "frames_skipped": c.skipped.0,
            "last_skip": c.skipped.1,
            "ended": c.ended.clone().map(|why| why.unwrap_or_else(|| "end of frames".into())),
        })),
    });
    if a.json {
        println!("{report}");
    } else {
        println!(
            "alight fly ({}): {}",
            a.kind.name(),
            ending.as_deref().unwrap_or("timed out")
        );
    }
    let planned = if reporting_only {
        matches!(
            ending.as_deref(),
            Some("VehicleDisarmed" | "TelemetryEnded")
        )
    } else {
        ending.as_deref() == Some("Landed")
    };
    if planned {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
