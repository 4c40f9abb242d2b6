//! The camera in the loop: rendered fisheye images through the §4 detector and the localizer,
//! instead of the geometric stand-in (`alight sim --camera rendered`).
//!
//! Every frame (at the stand-in's rate) is rendered from the true UAV and car states, the detector
//! runs on it with the UAV's height above the pad, the localizer turns the detection into a world
//! position, and the [`PadDetection`] becomes available after a fixed processing latency.

use crate::car::CarTrajectory;
use crate::render::{RenderConfig, RenderError, Renderer};
use alight_msgs::{PadDetection, Time, UavState};
use alight_vision::detector::{localize, pad_detection, Detector, DetectorConfig};
use alight_vision::{CameraMount, FisheyeCamera};
use serde::{Deserialize, Serialize};

/// Where detections come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CameraSource {
    /// The geometric stand-in (fast; campaigns).
    #[default]
    StandIn,
    /// Rendered images and the real detector.
    Rendered,
}

/// `[vision]`: the camera in the loop.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VisionConfig {
    /// Stand-in or rendered.
    pub source: CameraSource,
    /// The renderer.
    pub render: RenderConfig,
    /// The detector.
    pub detector: DetectorConfig,
    /// Render each frame on rayon's pool (`Renderer::set_parallel`; the images are the same).
    /// `alight sim --camera rendered` turns it on for its one trial; campaigns, which run a trial
    /// per core, leave it off.
    pub parallel_render: bool,
}

/// Most detections waiting for their latency.
const QUEUE: usize = 8;

/// Renderer → detector → localizer, with latency.
pub struct RenderedCamera {
    renderer: Renderer,
    detector: Detector,
    camera: FisheyeCamera,
    mount: CameraMount,
    image: Vec<u8>,
    queue: [Option<(Time, PadDetection)>; QUEUE],
    period: Time,
    latency: Time,
    pad_height_m: f64,
}

impl RenderedCamera {
    /// From the scenario's vision, camera (intrinsics, mount, rate, latency) and road.
    pub fn new(
        vision: &VisionConfig,
        standin: &crate::camera_standin::CameraStandInConfig,
        track: Option<&crate::track::Track>,
        seed: u64,
    ) -> Result<Self, RenderError> {
        let camera = standin
            .intrinsics
            .to_camera()
            .map_err(|e| RenderError::Config(e.to_string()))?;
        let mount = standin.mount;
        let mut renderer = Renderer::new(&vision.render, &camera, &mount, track, seed)?;
        renderer.set_parallel(vision.parallel_render);
        let mut detector = Detector::new(&vision.detector, camera.width(), camera.height())
            .map_err(|e| RenderError::Config(e.to_string()))?;
        detector
            .prepare(&camera)
            .map_err(|e| RenderError::Config(e.to_string()))?;
        let image = vec![0; (camera.width() * camera.height()) as usize];
        Ok(RenderedCamera {
            renderer,
            detector,
            camera,
            mount,
            image,
            queue: [None; QUEUE],
            period: Time::period_of_hz(standin.rate_hz),
            latency: Time::from_secs_f64(0.5 * (standin.latency_min_s + standin.latency_max_s)),
            pad_height_m: standin.pad_height_m,
        })
    }

    /// Expose, detect and localize every frame due by `now` (see `CameraStandIn::capture_due`).
    pub fn capture_due(&mut self, next: &mut Time, now: Time, uav: &UavState, car: &CarTrajectory) {
        while *next <= now {
            let t = *next;
            let c = car.interpolated_state(t);
            if self
                .renderer
                .render(t, uav, Some(&c), &mut self.image)
                .is_ok()
            {
                let height = uav.p_w.z - self.pad_height_m;
                if let Some(d) = self
                    .detector
                    .detect(&self.image, Some(height), &self.camera)
                {
                    if let Some(l) = localize(&d, &self.camera, &self.mount, uav, self.pad_height_m)
                    {
                        let detection = pad_detection(&d, &l, t);
                        if let Some(slot) = self.queue.iter_mut().find(|s| s.is_none()) {
                            *slot = Some((t + self.latency, detection));
                        }
                    }
                }
            }
            *next = t + self.period;
        }
    }

    /// The oldest detection available by `now`.
    pub fn poll(&mut self, now: Time) -> Option<PadDetection> {
        let (i, _) = self
            .queue
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.map(|(at, d)| (i, (at, d))))
            .filter(|(_, (at, _))| *at <= now)
            .min_by_key(|(_, (at, _))| *at)?;
        self.queue[i].take().map(|(_, d)| d)
    }
}
