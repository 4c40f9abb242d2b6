//! `--camera sim:HOST:PORT`: the simulator's camera channel (`alight sim --serve-camera`): one
//! JSON datagram per detection, its exposure on the vehicle's clock. The channel serves whoever
//! spoke to it last, so the source says "subscribe" every 0.5 s.

use super::{CameraSource, Capture};
use crate::realtime::{CameraDatagram, ScaledClock};
use alight_mission::companion::{Exposure, PixelDetection};
use std::net::UdpSocket;
use std::time::{Duration, Instant};

/// The channel.
pub struct SimChannel {
    socket: UdpSocket,
    subscribed: Option<Instant>,
    buffer: [u8; 1024],
}

impl SimChannel {
    /// Connect to the channel at `address` (`HOST:PORT`).
    pub fn connect(address: &str) -> Result<Self, String> {
        let socket = UdpSocket::bind("0.0.0.0:0")
            .and_then(|s| {
                s.connect(address)?;
                s.set_read_timeout(Some(Duration::from_millis(100)))?;
                Ok(s)
            })
            .map_err(|e| format!("--camera sim:{address}: {e}"))?;
        Ok(SimChannel {
            socket,
            subscribed: None,
            buffer: [0; 1024],
        })
    }
}

impl CameraSource for SimChannel {
    fn next_capture(&mut self, _clock: &ScaledClock) -> Result<Option<Capture>, String> {
        if self
            .subscribed
            .is_none_or(|s| s.elapsed() >= Duration::from_millis(500))
        {
            self.subscribed = Some(Instant::now());
            // Nobody listening yet is not an error: the simulator may start later.
            let _ = self.socket.send(b"subscribe");
        }
        let Ok(n) = self.socket.recv(&mut self.buffer) else {
            return Ok(Some(Capture::Idle));
        };
        Ok(Some(
            match serde_json::from_slice::<CameraDatagram>(&self.buffer[..n]) {
                Ok(d) => Capture::Detection(PixelDetection {
                    exposure: Exposure::VehicleClockNs(d.t_ns),
                    pixel: d.pixel,
                    ring_diameter_px: d.ring_diameter_px,
                    sigma_m: d.sigma_m,
                }),
                Err(e) => Capture::Skipped(format!(
                    "camera channel: a datagram that is not a detection: {e}"
                )),
            },
        ))
    }
}
