//! `alight fly --camera SOURCE`: where the frames (or the detections) come from, behind one
//! trait, each source on its own thread so the control loop never waits on a camera.
//!
//! - `sim:HOST:PORT` — the simulator's camera channel (`sim --serve-camera`): the stand-in's
//!   detections, or the rendered camera's frames, exposures on the vehicle's clock
//!   ([`sim_channel`], [`frame_wire`]);
//! - `dir:PATH` — a directory of frames with timestamps, played back in real time from the
//!   start of the flight ([`directory`]);
//! - `v4l2:/dev/videoN` — a V4L2 camera, with the `v4l2` cargo feature (the `v4l` crate needs
//!   libclang to build) ([`v4l2`]); the driver's capture time is the exposure.
//!
//! Image sources run the §4 detector on each frame on the camera's thread (the loop's latency is
//! the autopilot's, not the detector's), with the stack's latest height above the pad as its
//! hint, and hand the companion the pattern's pixel with the exposure time: its perception
//! localises it with the state it believed then.

pub mod directory;
pub mod frame_wire;
pub mod sim_channel;
#[cfg(feature = "v4l2")]
pub mod v4l2;

use crate::realtime::ScaledClock;
use alight_mission::companion::{Exposure, PixelDetection, PixelDetector};
use alight_mission::stack::StackConfig;
use image::GrayImage;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TrySendError};
use std::sync::Arc;

/// What a source yields.
pub enum Capture {
    /// A frame to detect in.
    Image {
        /// Its exposure.
        exposure: Exposure,
        /// 8-bit gray, the camera calibration's size.
        image: GrayImage,
    },
    /// A detection made elsewhere (the simulator's stand-in).
    Detection(PixelDetection),
    /// A frame that could not be used (unreadable, the wrong size): said, and skipped.
    Skipped(String),
    /// Nothing yet (the source waited its slice of time; the thread checks whether to stop).
    Idle,
}

/// A camera (module docs). Blocking is allowed: it runs on its own thread.
pub trait CameraSource: Send {
    /// The next capture; `Ok(None)` when the source has ended; an error that names the problem
    /// when it cannot go on.
    fn next_capture(&mut self, clock: &ScaledClock) -> Result<Option<Capture>, String>;
}

/// What the camera's thread reports.
#[derive(Debug, Clone, PartialEq)]
pub enum CameraEvent {
    /// The pattern was found (or a detection arrived).
    Detection(PixelDetection),
    /// A frame without the pattern.
    Miss,
    /// A frame skipped, and why.
    Skipped(String),
    /// The source ended (`Some`: why, when it failed).
    Ended(Option<String>),
}

/// The camera's thread and its channel.
pub struct CameraFeed {
    events: Receiver<CameraEvent>,
    height_hint: Arc<AtomicU64>,
    stop: Arc<AtomicBool>,
    /// Frames processed without the pattern.
    pub misses: u64,
    /// Frames skipped, and the last reason.
    pub skipped: (u64, Option<String>),
    /// Why the source ended, once it has.
    pub ended: Option<Option<String>>,
}

/// Detections queued between the thread and the loop (a slow loop drops the oldest beyond it).
const QUEUE: usize = 64;

impl CameraFeed {
    /// Open `spec` (`sim:HOST:PORT`, `dir:PATH`, `v4l2:DEVICE`) for `stack`'s camera.
    pub fn open(spec: &str, stack: &StackConfig, clock: &ScaledClock) -> Result<Self, String> {
        let camera = stack
            .camera
            .intrinsics
            .to_camera()
            .map_err(|e| format!("camera.intrinsics: {e}"))?;
        let (scheme, rest) = spec.split_once(':').unwrap_or((spec, ""));
        let source: Box<dyn CameraSource> = match scheme {
            "sim" => Box::new(sim_channel::SimChannel::connect(rest)?),
            "dir" => Box::new(directory::Directory::open(
                std::path::Path::new(rest),
                &camera,
            )?),
            #[cfg(feature = "v4l2")]
            "v4l2" => Box::new(v4l2::V4l2Camera::open(rest, &camera)?),
            #[cfg(not(feature = "v4l2"))]
            "v4l2" => {
                return Err(format!(
                    "`{spec}`: this build has no V4L2 source (build with `--features v4l2`; it needs libclang)"
                ))
            }
            _ => {
                return Err(format!(
                    "`{spec}`: expected sim:HOST:PORT, dir:PATH or v4l2:/dev/videoN"
                ))
            }
        };
        // Every source may bring frames (the simulator's channel does with its rendered camera).
        let detector = PixelDetector::new(stack).map_err(|e| format!("detector: {e}"))?;
        Ok(Self::spawn(source, detector, clock.clone()))
    }

    fn spawn(
        mut source: Box<dyn CameraSource>,
        mut detector: PixelDetector,
        clock: ScaledClock,
    ) -> Self {
        let (tx, rx) = sync_channel(QUEUE);
        let height_hint = Arc::new(AtomicU64::new(f64::NAN.to_bits()));
        let stop = Arc::new(AtomicBool::new(false));
        let (hint, halt) = (height_hint.clone(), stop.clone());
        std::thread::spawn(move || {
            let send = |tx: &SyncSender<CameraEvent>, e: CameraEvent| match tx.try_send(e) {
                Ok(()) | Err(TrySendError::Full(_)) => true,
                Err(TrySendError::Disconnected(_)) => false,
            };
            while !halt.load(Ordering::Relaxed) {
                let event = match source.next_capture(&clock) {
                    Ok(None) => CameraEvent::Ended(None),
                    Err(e) => CameraEvent::Ended(Some(e)),
                    Ok(Some(Capture::Detection(d))) => CameraEvent::Detection(d),
                    Ok(Some(Capture::Idle)) => continue,
                    Ok(Some(Capture::Skipped(why))) => CameraEvent::Skipped(why),
                    Ok(Some(Capture::Image { exposure, image })) => {
                        let h = f64::from_bits(hint.load(Ordering::Relaxed));
                        let height = h.is_finite().then_some(h);
                        match detector.detect(exposure, image.as_raw(), height) {
                            Some(found) => CameraEvent::Detection(found),
                            None => CameraEvent::Miss,
                        }
                    }
                };
                let last = matches!(event, CameraEvent::Ended(_));
                if !send(&tx, event) || last {
                    break;
                }
            }
        });
        CameraFeed {
            events: rx,
            height_hint,
            stop,
            misses: 0,
            skipped: (0, None),
            ended: None,
        }
    }

    /// The stack's height above the pad, for the detector's threshold box.
    pub fn set_height_hint(&self, height_m: Option<f64>) {
        let bits = height_m.unwrap_or(f64::NAN).to_bits();
        self.height_hint.store(bits, Ordering::Relaxed);
    }

    /// The detections that arrived since the last call, appended to `out`; returns at once.
    pub fn drain(&mut self, out: &mut Vec<PixelDetection>) {
        while let Ok(e) = self.events.try_recv() {
            match e {
                CameraEvent::Detection(d) => out.push(d),
                CameraEvent::Miss => self.misses += 1,
                CameraEvent::Skipped(why) => {
                    self.skipped.0 += 1;
                    self.skipped.1 = Some(why);
                }
                CameraEvent::Ended(why) => self.ended = Some(why),
            }
        }
    }
}

impl Drop for CameraFeed {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use alight_msgs::{CarState, Quat, Time, UavState, Vec3};
    use alight_render::{RenderConfig, Renderer};
    use alight_vision::{CameraMount, FisheyeCamera};

    fn frame(camera: &FisheyeCamera, car_x: f64) -> GrayImage {
        let mut renderer = Renderer::new(
            &RenderConfig::default(),
            camera,
            &CameraMount::default(),
            None,
            4,
        )
        .unwrap();
        let mut uav = UavState::at_rest(Vec3::new(0.0, 0.0, 5.0));
        uav.q_wb = Quat::identity();
        let car = CarState {
            p_w: Vec3::new(car_x, 0.0, 1.5),
            heading: 0.3,
            curvature: 0.0,
            speed: 4.0,
            accel: 0.0,
        };
        let mut buf = vec![0u8; (camera.width() * camera.height()) as usize];
        renderer
            .render(Time::from_secs_f64(1.0), &uav, Some(&car), &mut buf)
            .unwrap();
        GrayImage::from_raw(camera.width(), camera.height(), buf).unwrap()
    }

    #[test]
    fn a_directory_plays_its_frames_at_their_times_and_skips_bad_ones() {
        let stack = StackConfig::default();
        let camera = stack.camera.intrinsics.to_camera().unwrap();
        let dir = std::env::temp_dir().join(format!("alight-dir-camera-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        frame(&camera, 0.0)
            .save(dir.join("cam_1000000000.png"))
            .unwrap();
        frame(&camera, 0.3)
            .save(dir.join("cam_1050000000.png"))
            .unwrap();
        std::fs::write(dir.join("cam_1100000000.png"), b"not an image").unwrap();
        GrayImage::new(64, 48)
            .save(dir.join("cam_1150000000.png"))
            .unwrap();
        frame(&camera, 80.0)
            .save(dir.join("cam_1200000000.png"))
            .unwrap();
        std::fs::write(dir.join("notes.txt"), b"ignored").unwrap();
        let clock = ScaledClock::new(10.0);
        let spec = format!("dir:{}", dir.display());
        let mut feed = CameraFeed::open(&spec, &stack, &clock).unwrap();
        feed.set_height_hint(Some(3.5));
        let mut found = Vec::new();
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(20);
        while feed.ended.is_none() && std::time::Instant::now() < deadline {
            feed.drain(&mut found);
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        std::fs::remove_dir_all(&dir).ok();
        assert_eq!(feed.ended, Some(None), "the frames ran out");
        assert_eq!(found.len(), 2, "{found:?}");
        let at = |d: &PixelDetection| match d.exposure {
            Exposure::CompanionClock(t) => t.as_secs_f64(),
            Exposure::VehicleClockNs(_) => {
                panic!("a directory's frames are on the companion's clock")
            }
        };
        assert!(
            (at(&found[1]) - at(&found[0]) - 0.05).abs() < 1e-9,
            "{found:?}"
        );
        // The pattern straight below: near the image centre.
        let c = [
            f64::from(camera.width()) / 2.0,
            f64::from(camera.height()) / 2.0,
        ];
        assert!((found[0].pixel[0] - c[0]).abs() < 40.0 && (found[0].pixel[1] - c[1]).abs() < 40.0);
        assert_eq!(feed.misses, 1);
        assert_eq!(feed.skipped.0, 2);
        assert!(feed
            .skipped
            .1
            .as_deref()
            .unwrap()
            .contains("cam_1150000000.png"));
    }

    #[test]
    fn sources_that_cannot_open_say_why() {
        let stack = StackConfig::default();
        let clock = ScaledClock::new(1.0);
        let err = |spec: &str| CameraFeed::open(spec, &stack, &clock).err().unwrap();
        assert!(err("dir:/nonexistent/alight").contains("/nonexistent/alight"));
        assert!(err("webcam").contains("expected sim:"));
        #[cfg(not(feature = "v4l2"))]
        assert!(err("v4l2:/dev/video0").contains("--features v4l2"));
        let empty = std::env::temp_dir().join(format!("alight-empty-{}", std::process::id()));
        std::fs::create_dir_all(&empty).unwrap();
        std::fs::write(empty.join("frame.png"), b"x").unwrap();
        let e = err(&format!("dir:{}", empty.display()));
        assert!(e.contains("no timestamp"), "{e}");
        std::fs::write(empty.join("frames.csv"), "file,time\nframe.png,soon\n").unwrap();
        let e = err(&format!("dir:{}", empty.display()));
        assert!(e.contains("row 2") && e.contains("soon"), "{e}");
        std::fs::remove_dir_all(&empty).ok();
    }
}
