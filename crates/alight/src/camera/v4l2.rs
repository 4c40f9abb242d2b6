//! `--camera v4l2:/dev/videoN` (the `v4l2` cargo feature): a V4L2 camera through the `v4l`
//! crate, memory-mapped buffers. It asks for the calibration's size in 8-bit gray (`GREY`) and
//! takes `YUYV` (its luma) or `MJPG` (decoded) when the driver offers only those. The exposure is
//! the driver's buffer timestamp (`CLOCK_MONOTONIC`), carried to the companion's clock by its age
//! at arrival.

use super::{CameraSource, Capture};
use crate::realtime::ScaledClock;
use alight_mission::companion::Exposure;
use alight_msgs::Time;
use alight_vision::FisheyeCamera;
use image::GrayImage;
use v4l::buffer::Type;
use v4l::io::traits::CaptureStream;
use v4l::prelude::*;
use v4l::video::Capture as _;
use v4l::{Format, FourCC};

/// The camera.
pub struct V4l2Camera {
    stream: MmapStream<'static>,
    format: Format,
    device: String,
    // Keeps the device open for the stream's life.
    _device: Device,
}

impl V4l2Camera {
    /// Open `device` at `camera`'s size; the error names the device and what it offered.
    pub fn open(device: &str, camera: &FisheyeCamera) -> Result<Self, String> {
        let dev = Device::with_path(device).map_err(|e| format!("{device}: {e}"))?;
        let want = Format::new(camera.width(), camera.height(), FourCC::new(b"GREY"));
        let format = dev
            .set_format(&want)
            .map_err(|e| format!("{device}: cannot set the format: {e}"))?;
        if (format.width, format.height) != (camera.width(), camera.height()) {
            return Err(format!(
                "{device}: gives {}×{}, the camera calibration is {}×{}",
                format.width,
                format.height,
                camera.width(),
                camera.height()
            ));
        }
        let known = [b"GREY", b"YUYV", b"MJPG"];
        if !known.iter().any(|k| format.fourcc == FourCC::new(k)) {
            return Err(format!(
                "{device}: gives {}, not GREY, YUYV or MJPG",
                format.fourcc
            ));
        }
        let stream = MmapStream::with_buffers(&dev, Type::VideoCapture, 4)
            .map_err(|e| format!("{device}: cannot start streaming: {e}"))?;
        Ok(V4l2Camera {
            stream,
            format,
            device: device.to_string(),
            _device: dev,
        })
    }
}

/// `CLOCK_MONOTONIC` now, s (the clock V4L2 stamps its buffers with).
fn monotonic_now_s() -> f64 {
    let ts = rustix::time::clock_gettime(rustix::time::ClockId::Monotonic);
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

impl CameraSource for V4l2Camera {
    fn next_capture(&mut self, clock: &ScaledClock) -> Result<Option<Capture>, String> {
        let (buffer, meta) = self
            .stream
            .next()
            .map_err(|e| format!("{}: {e}", self.device))?;
        let stamped = meta.timestamp.sec as f64 + meta.timestamp.usec as f64 * 1e-6;
        let age = (monotonic_now_s() - stamped).clamp(0.0, 1.0);
        let exposure = clock.now() - Time::from_secs_f64(age);
        let (w, h) = (self.format.width, self.format.height);
        let used = &buffer[..(meta.bytesused as usize).min(buffer.len())];
        let image = if self.format.fourcc == FourCC::new(b"GREY") {
            GrayImage::from_raw(
                w,
                h,
                used.get(..(w * h) as usize)
                    .map(<[u8]>::to_vec)
                    .unwrap_or_default(),
            )
        } else if self.format.fourcc == FourCC::new(b"YUYV") {
            GrayImage::from_raw(w, h, used.iter().step_by(2).copied().collect())
        } else {
            image::load_from_memory_with_format(used, image::ImageFormat::Jpeg)
                .ok()
                .map(|i| i.into_luma8())
                .filter(|i| i.dimensions() == (w, h))
        };
        Ok(Some(match image {
            Some(image) => Capture::Image {
                exposure: Exposure::CompanionClock(exposure),
                image,
            },
            None => Capture::Skipped(format!("{}: a frame that does not decode", self.device)),
        }))
    }
}
