//! `alight sim --serve-mavlink ADDR --as px4|ardupilot [--serve-camera ADDR2] [--speed K]`: the
//! simulator as a MAVLink vehicle (docs/mavlink.md). The world waits, UAV on the ground, for the
//! companion's first message, then runs in real time (or `--speed` times it); every control
//! period it takes what arrived, flies the emulated autopilot's command and sends its
//! telemetry. With `--serve-camera` the stand-in's detections (one JSON datagram each) or, with
//! `--camera rendered`, the rendered frames (in chunks, `camera::frame_wire`) go to
//! whoever sent a datagram to ADDR2 last. It ends at a landing, a crash or a fall, the mission's
//! time limit, or when the companion has been silent for `--wait-s`. With `--operator
//! precision-landing` a scripted ground station (`alight_harness::operator`) arms, takes off,
//! flies ahead of the car and switches to the precision landing, for a companion that only sends
//! `LANDING_TARGET`; its commands reach the vehicle directly (its own radio), and the flight is
//! given up 60 s after the switch. At the end it prints the outcome as `alight sim`
//! does (`--json`: `outcome`, `landing_time_s`, …); exit 0 when landed.

use crate::camera::frame_wire::chunks;
use crate::realtime::{check_speed, fail, link_json, open_link, CameraDatagram, ScaledClock};
use alight_harness::mavlink_vehicle::{CameraOutput, SimVehicle};
use alight_harness::{Outcome, Scenario};
use alight_mavlink::link::Address;
use alight_mavlink::AutopilotKind;
use alight_mission::companion::{Exposure, VEHICLE_IDS};
use alight_msgs::Time;
use std::net::UdpSocket;
use std::process::ExitCode;

/// What `--serve-mavlink` needs.
pub struct ServeArgs<'a> {
    /// The MAVLink address.
    pub address: &'a str,
    /// The autopilot emulated.
    pub kind: AutopilotKind,
    /// The camera channel's address (`udpin:HOST:PORT`).
    pub camera: Option<&'a str>,
    /// Clock speed.
    pub speed: f64,
    /// Print JSON.
    pub json: bool,
    /// Give up waiting for a companion after this long (wall clock), s.
    pub wait_s: f64,
    /// Run the scripted precision-landing operator.
    pub operator: bool,
    /// `--signing-key`.
    pub signing_key: Option<&'a str>,
}

/// Send one datagram, waiting (up to 20 ms: this is the simulator's side, not the stack's loop)
/// while the socket's buffer is full — a frame's chunks come in a burst of 360 kB.
fn send_paced(socket: &UdpSocket, datagram: &[u8], peer: std::net::SocketAddr) {
    let start = std::time::Instant::now();
    loop {
        match socket.send_to(datagram, peer) {
            Err(e)
                if e.kind() == std::io::ErrorKind::WouldBlock
                    && start.elapsed() < std::time::Duration::from_millis(20) =>
            {
                std::thread::sleep(std::time::Duration::from_micros(100));
            }
            _ => return,
        }
    }
}

/// Run it (module docs).
pub fn serve(scenario: &Scenario, seed: u64, a: &ServeArgs) -> ExitCode {
    if let Err(code) = check_speed(a.speed) {
        return code;
    }
    let mut link = match open_link("--serve-mavlink", a.address, VEHICLE_IDS, a.signing_key) {
        Ok(l) => l,
        Err(code) => return code,
    };
    let camera = match a.camera.map(|c| c.parse::<Address>()) {
        None => None,
        Some(Ok(Address::UdpIn(addr))) => match UdpSocket::bind(addr).and_then(|s| {
            s.set_nonblocking(true)?;
            Ok(s)
        }) {
            Ok(s) => Some(s),
            Err(e) => return fail(format!("--serve-camera {addr}: {e}")),
        },
        Some(Ok(_)) => return fail("--serve-camera: use udpin:HOST:PORT".to_string()),
        Some(Err(e)) => return fail(format!("--serve-camera {e}")),
    };
    let mut vehicle = match SimVehicle::new(scenario, seed, a.kind) {
        Ok(v) => v,
        Err(e) => return fail(format!("{e}")),
    };
    let (mut inbound, mut outbound, mut detections) = (Vec::new(), Vec::new(), Vec::new());
    let mut camera_peer = None;
    let mut pending: Vec<(Time, Vec<Vec<u8>>)> = Vec::new();
    let mut frame_id = 0u32;
    let frame_size = match scenario.stack().camera.intrinsics.to_camera() {
        Ok(c) => (c.width(), c.height()),
        Err(e) => return fail(format!("camera.intrinsics: {e}")),
    };
    let mut buffer = [0u8; 512];
    // Wait for the companion.
    let waited = std::time::Instant::now();
    while inbound.is_empty() {
        link.poll(&mut inbound);
        if waited.elapsed().as_secs_f64() > a.wait_s {
            return fail(format!(
                "no MAVLink from a companion on {} within {} s",
                a.address, a.wait_s
            ));
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    let mut operator = a
        .operator
        .then(|| alight_harness::operator::PrecisionLandingOperator::new(4.0));
    let clock = ScaledClock::new(a.speed);
    let mut last_heard = std::time::Instant::now();
    let mut companion_silent = false;
    loop {
        let t = vehicle.time();
        clock.sleep_until(t);
        link.poll(&mut inbound);
        if !inbound.is_empty() {
            last_heard = std::time::Instant::now();
        } else if last_heard.elapsed().as_secs_f64() > a.wait_s {
            companion_silent = true;
            break;
        }
        if let Some(op) = &mut operator {
            op.step(&vehicle, &mut inbound);
            if op
                .switched_at_s()
                .is_some_and(|s| t.as_secs_f64() > s + 60.0)
            {
                break;
            }
        }
        vehicle.step(&inbound, &mut outbound, &mut detections);
        inbound.clear();
        for (_, msg) in outbound.drain(..) {
            link.send(&msg);
        }
        if let Some(cam) = &camera {
            while let Ok((_, from)) = cam.recv_from(&mut buffer) {
                camera_peer = Some(from);
            }
            pending.extend(detections.drain(..).filter_map(|(at, out)| match out {
                CameraOutput::Detection(d) => {
                    let Exposure::VehicleClockNs(t_ns) = d.exposure else {
                        return None;
                    };
                    let datagram = CameraDatagram {
                        t_ns,
                        pixel: d.pixel,
                        ring_diameter_px: d.ring_diameter_px,
                        sigma_m: d.sigma_m,
                    };
                    serde_json::to_vec(&datagram)
                        .ok()
                        .map(|text| (at, vec![text]))
                }
                CameraOutput::Frame {
                    exposure_vehicle_ns,
                    image,
                } => {
                    frame_id = frame_id.wrapping_add(1);
                    let (w, h) = frame_size;
                    Some((at, chunks(frame_id, exposure_vehicle_ns, w, h, &image)))
                }
            }));
            let now = vehicle.time();
            let (due, later): (Vec<_>, Vec<_>) = pending.drain(..).partition(|(at, _)| *at <= now);
            pending = later;
            if let Some(peer) = camera_peer {
                for datagram in due.iter().flat_map(|(_, d)| d) {
                    send_paced(cam, datagram, peer);
                    if datagram.len() > 1024 {
                        // A frame's chunks spaced out so the receiver's socket buffer (often
                        // 208 kB) is not flooded by one frame.
                        std::thread::sleep(std::time::Duration::from_micros(300));
                    }
                }
            }
        } else {
            detections.clear();
        }
        if vehicle.ending().is_some() {
            break;
        }
    }
    let ending = vehicle.ending();
    let landed = vehicle.landed();
    let outcome = ending.map_or(Outcome::Timeout, |e| e.outcome);
    let report = serde_json::json!({
        "schema_version": alight_harness::SCHEMA_VERSION,
        "scenario": scenario.name,
        "seed": seed,
        "autopilot": a.kind.name(),
        "outcome": outcome,
        "landing_time_s": landed.map(|(t, _)| t.as_secs_f64()),
        "touchdown_error_m": landed.map(|(_, e)| e),
        "final_mode": vehicle.mode_name(),
        "armed": vehicle.autopilot().armed(),
        "failsafe": vehicle.autopilot().failsafe().map(|f| format!("{f:?}")),
        "sim_time_s": ending.map_or(vehicle.time(), |e| e.at).as_secs_f64(),
        "companion_silent": companion_silent,
        "precision_landing_from_s": operator.as_ref().and_then(|o| o.switched_at_s()),
        "landing_targets_taken": vehicle.autopilot().precision_landing().targets(),
        "link": link_json(&link.stats()),
    });
    if a.json {
        println!("{report}");
    } else {
        println!(
            "alight sim --serve-mavlink ({}): {:?}{}; final mode {}, {}",
            a.kind.name(),
            outcome,
            landed.map_or(String::new(), |(t, e)| format!(
                " at {:.2} s, {:.3} m from the pad's centre",
                t.as_secs_f64(),
                e
            )),
            vehicle.mode_name(),
            if vehicle.autopilot().armed() {
                "armed"
            } else {
                "disarmed"
            }
        );
    }
    if outcome == Outcome::Landed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
