//! `--camera sim:HOST:PORT`: the simulator's camera channel (`alight sim --serve-camera`): with
//! the stand-in, one JSON datagram per detection; with the rendered camera, its frames in chunks
//! ([`super::frame_wire`]), detected here as a real camera's would be. Exposures are on the
//! vehicle's clock. The channel serves whoever spoke to it last, so the source says "subscribe"
//! every 0.5 s. A reader thread of its own keeps the socket drained (a frame is 360 kB: a socket
//! left unread while the detector works would drop its chunks) and hands on whole captures.

use super::frame_wire::{Reassembly, MAGIC};
use super::{CameraSource, Capture};
use crate::realtime::{CameraDatagram, ScaledClock};
use alight_mission::companion::{Exposure, PixelDetection};
use std::net::UdpSocket;
use std::sync::mpsc::{sync_channel, Receiver, RecvTimeoutError, SyncSender};
use std::time::{Duration, Instant};

/// The channel.
pub struct SimChannel {
    captures: Receiver<Capture>,
}

/// Captures waiting for the detector (beyond it the reader drops the newest: a slow detector
/// works on what it has).
const WAITING: usize = 8;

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
        let (tx, rx) = sync_channel(WAITING);
        std::thread::spawn(move || read(socket, tx));
        Ok(SimChannel { captures: rx })
    }
}

/// The reader thread: until the receiving side is gone.
fn read(socket: UdpSocket, tx: SyncSender<Capture>) {
    let mut buffer = vec![0u8; 65_536];
    let mut frame = Reassembly::default();
    let mut subscribed: Option<Instant> = None;
    loop {
        if subscribed.is_none_or(|s| s.elapsed() >= Duration::from_millis(500)) {
            subscribed = Some(Instant::now());
            // Nobody listening yet is not an error: the simulator may start later.
            let _ = socket.send(b"subscribe");
        }
        let capture = match socket.recv(&mut buffer) {
            Err(_) => Capture::Idle,
            Ok(n) => decode(&buffer[..n], &mut frame),
        };
        if matches!(capture, Capture::Idle) {
            continue;
        }
        // Full: this capture is dropped (the detector is behind); gone: stop.
        if let Err(std::sync::mpsc::TrySendError::Disconnected(_)) = tx.try_send(capture) {
            return;
        }
    }
}

fn decode(datagram: &[u8], frame: &mut Reassembly) -> Capture {
    if datagram.starts_with(&MAGIC) {
        return match frame.take(datagram) {
            Ok(Some((t_ns, image))) => Capture::Image {
                exposure: Exposure::VehicleClockNs(t_ns),
                image,
            },
            Ok(None) => Capture::Idle,
            Err(e) => Capture::Skipped(format!("camera channel: {e}")),
        };
    }
    match serde_json::from_slice::<CameraDatagram>(datagram) {
        Ok(d) => Capture::Detection(PixelDetection {
            exposure: Exposure::VehicleClockNs(d.t_ns),
            pixel: d.pixel,
            ring_diameter_px: d.ring_diameter_px,
            sigma_m: d.sigma_m,
        }),
        Err(e) => Capture::Skipped(format!(
            "camera channel: a datagram that is not a detection: {e}"
        )),
    }
}

impl CameraSource for SimChannel {
    fn next_capture(&mut self, _clock: &ScaledClock) -> Result<Option<Capture>, String> {
        match self.captures.recv_timeout(Duration::from_millis(100)) {
            Ok(c) => Ok(Some(c)),
            Err(RecvTimeoutError::Timeout) => Ok(Some(Capture::Idle)),
            Err(RecvTimeoutError::Disconnected) => Err("camera channel: its reader stopped".into()),
        }
    }
}
