//! The wall clock for the real-time shells (`fly`, `sim --serve-mavlink`): a scaled clock and a
//! period that sleeps until its next tick. Only these shells read a clock; the stack and the
//! world get their time from it.

use alight_mavlink::link::LinkStats;
use alight_msgs::Time;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Print `message` as an error; exit code 2 (the input or the set-up is unusable).
pub fn fail(message: String) -> ExitCode {
    eprintln!("error: {message}");
    ExitCode::from(2)
}

/// `--speed` must be in (0, 100].
pub fn check_speed(speed: f64) -> Result<(), ExitCode> {
    if speed.is_finite() && speed > 0.0 && speed <= 100.0 {
        Ok(())
    } else {
        Err(fail(format!("--speed {speed}: must be in (0, 100]")))
    }
}

/// Open a `--connect` / `--serve-mavlink` address as `ids`, signed with `--signing-key` when
/// given; the error names the flag.
pub fn open_link(
    flag: &str,
    address: &str,
    ids: (u8, u8),
    signing_key: Option<&str>,
) -> Result<alight_mavlink::link::Link, ExitCode> {
    let key = match signing_key.map(alight_mavlink::link::parse_signing_key) {
        None => None,
        Some(Ok(k)) => Some(k),
        Some(Err(e)) => return Err(fail(format!("--signing-key: {e}"))),
    };
    let parsed: alight_mavlink::link::Address =
        address.parse().map_err(|e| fail(format!("{flag} {e}")))?;
    let link = alight_mavlink::link::Link::open(parsed, ids.0, ids.1)
        .map_err(|e| fail(format!("{flag} {address}: {e}")))?;
    Ok(match key {
        Some(k) => link.with_signing(k),
        None => link,
    })
}

/// A link's counters as the reports print them.
pub fn link_json(s: &LinkStats) -> serde_json::Value {
    serde_json::json!({
        "frames_in": s.frames,
        "rejected": s.rejected,
        "sent": s.sent,
        "disconnects": s.disconnects,
    })
}

/// A clock running `speed` times the wall clock from its start.
#[derive(Debug, Clone)]
pub struct ScaledClock {
    start: Instant,
    speed: f64,
}

impl ScaledClock {
    /// Starting now.
    pub fn new(speed: f64) -> Self {
        ScaledClock {
            start: Instant::now(),
            speed,
        }
    }

    /// Time on this clock.
    pub fn now(&self) -> Time {
        Time::from_secs_f64(self.start.elapsed().as_secs_f64() * self.speed)
    }

    /// Sleep until this clock reads `t` (at once if it already does).
    pub fn sleep_until(&self, t: Time) {
        let wall = t.as_secs_f64() / self.speed;
        let left = wall - self.start.elapsed().as_secs_f64();
        if left > 0.0 {
            std::thread::sleep(Duration::from_secs_f64(left));
        }
    }
}

/// The camera channel's datagram: one detection as JSON (`t_ns` on the vehicle's clock).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CameraDatagram {
    /// Exposure time on the vehicle's clock, ns.
    pub t_ns: i64,
    /// The pattern's centre, pixels.
    pub pixel: [f64; 2],
    /// The ring's apparent diameter, pixels.
    pub ring_diameter_px: f64,
    /// The detector's claimed 1-σ, m.
    pub sigma_m: f64,
}
