//! The simulated camera: its configuration (the scenario's `[camera]` table) and the
//! [`DetectionSource`] interface of every camera pipeline.
//!
//! The `[camera]` table describes the world's camera: its calibration and mount (which the stack's
//! camera description copies), its frame rate, the stand-in's error model, and the faults injected
//! into the detection stream whichever pipeline produces it (stand-in, rendered images through the
//! stack's perception, later a real camera).

use super::faults::FaultConfig;
use super::faults::QUEUE_CAPACITY;
use alight_msgs::{PadDetection, Time, UavState};
use alight_vision::{CameraMount, FisheyeCalibration};
use serde::{Deserialize, Serialize};

/// Where the detections come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CameraSource {
    /// The geometric stand-in (fast; campaigns).
    #[default]
    StandIn,
    /// Rendered images through the stack's perception (detector and localizer).
    Rendered,
}

impl CameraSource {
    /// The name used on the command line and in JSON (`stand-in`, `rendered`).
    pub fn name(self) -> &'static str {
        match self {
            CameraSource::StandIn => "stand-in",
            CameraSource::Rendered => "rendered",
        }
    }
}

/// `[camera]`: the world's camera.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraSensorConfig {
    /// Frame rate, Hz (the camera runs up to 93 fps, §4).
    pub rate_hz: f64,
    /// Faults: smallest latency from exposure to the detection's arrival at the stack, s.
    pub latency_min_s: f64,
    /// Faults: largest latency, s (uniform between the two, per frame).
    pub latency_max_s: f64,
    /// Faults: probability that a frame's detection is lost, independently per frame.
    pub dropout_probability: f64,
    /// Faults: bursts of lost frames per minute (on average; 0: none).
    pub dropout_burst_per_min: f64,
    /// Faults: mean length of a burst, s.
    pub dropout_burst_mean_s: f64,
    /// Faults: fraction of frames with one false detection somewhere in view.
    pub false_positive_rate: f64,
    /// Faults: frames exposed in `[start_s, end_s]` have their ring measured
    /// `ring_confusion_scale` times its size (an inner ring taken for the outer; `[0, 0]`: none).
    pub ring_confusion_s: [f64; 2],
    /// Faults: the factor of that mis-measurement.
    pub ring_confusion_scale: f64,
    /// Stand-in: relative 1-σ error of the measured ring diameter.
    pub ring_diameter_noise: f64,
    /// Stand-in: pixel noise σ of the detected centre, constant part, pixels.
    pub pixel_noise_std_px: f64,
    /// Stand-in: pixel noise σ growth per pixel of apparent ring diameter (dimensionless).
    pub pixel_noise_per_diameter: f64,
    /// Stand-in: σ of the attitude error the localizer suffers, per axis, degrees.
    pub attitude_error_std_deg: f64,
    /// Stand-in: smallest apparent ring diameter the detector finds, pixels.
    pub min_ring_diameter_px: f64,
    /// Camera intrinsics (OpenCV-style fisheye calibration; default: equidistant, f = 233 px).
    pub intrinsics: FisheyeCalibration,
    /// Camera pose on the body.
    pub mount: CameraMount,
}

impl Default for CameraSensorConfig {
    fn default() -> Self {
        CameraSensorConfig {
            rate_hz: 30.0,
            latency_min_s: 0.030,
            latency_max_s: 0.060,
            dropout_probability: 0.05,
            dropout_burst_per_min: 0.0,
            dropout_burst_mean_s: 0.5,
            false_positive_rate: 0.01,
            ring_confusion_s: [0.0, 0.0],
            ring_confusion_scale: 0.6,
            ring_diameter_noise: 0.02,
            pixel_noise_std_px: 0.07,
            pixel_noise_per_diameter: 0.0064,
            attitude_error_std_deg: 0.3,
            min_ring_diameter_px: 15.0,
            intrinsics: FisheyeCalibration::default(),
            mount: CameraMount::default(),
        }
    }
}

impl CameraSensorConfig {
    /// The faults injected into the detection stream.
    pub fn faults(&self) -> FaultConfig {
        FaultConfig {
            rate_hz: self.rate_hz,
            latency_min_s: self.latency_min_s,
            latency_max_s: self.latency_max_s,
            dropout_probability: self.dropout_probability,
            dropout_burst_per_min: self.dropout_burst_per_min,
            dropout_burst_mean_s: self.dropout_burst_mean_s,
            false_positive_rate: self.false_positive_rate,
            ring_confusion_s: self.ring_confusion_s,
            ring_confusion_scale: self.ring_confusion_scale,
        }
    }

    /// Problems with the values, each naming its key.
    pub fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        if !(self.rate_hz > 0.0 && self.rate_hz <= 93.0) {
            out.push(format!(
                "camera.rate_hz must be in (0, 93], got {}",
                self.rate_hz
            ));
        }
        if !(0.0..=1.0).contains(&self.latency_min_s) {
            out.push(format!(
                "camera.latency_min_s must be in [0, 1], got {}",
                self.latency_min_s
            ));
        }
        if !(self.latency_min_s..=1.0).contains(&self.latency_max_s) {
            out.push(format!(
                "camera.latency_max_s must be in [latency_min_s, 1] = [{}, 1], got {}",
                self.latency_min_s, self.latency_max_s
            ));
        }
        // Frames in flight: ⌈latency_max · rate⌉ + 1, each with up to 2 detections.
        let in_flight = (self.latency_max_s * self.rate_hz).ceil() + 1.0;
        if 2.0 * in_flight > QUEUE_CAPACITY as f64 || in_flight.is_nan() {
            out.push(format!(
                "camera.latency_max_s × camera.rate_hz must be ≤ {}, got {} × {} (the detection \
                 queue holds {QUEUE_CAPACITY} detections)",
                QUEUE_CAPACITY / 2 - 1,
                self.latency_max_s,
                self.rate_hz
            ));
        }
        let bounded = [
            ("pixel_noise_std_px", self.pixel_noise_std_px, 100.0),
            (
                "pixel_noise_per_diameter",
                self.pixel_noise_per_diameter,
                1.0,
            ),
            ("attitude_error_std_deg", self.attitude_error_std_deg, 10.0),
            ("dropout_probability", self.dropout_probability, 1.0),
            ("dropout_burst_per_min", self.dropout_burst_per_min, 600.0),
            ("false_positive_rate", self.false_positive_rate, 1.0),
            ("min_ring_diameter_px", self.min_ring_diameter_px, 10_000.0),
            ("ring_diameter_noise", self.ring_diameter_noise, 0.5),
        ];
        let [from, to] = self.ring_confusion_s;
        if !(from.is_finite() && to.is_finite() && from >= 0.0 && to >= from) {
            out.push(format!(
                "camera.ring_confusion_s = [{from}, {to}]: need 0 ≤ start ≤ end"
            ));
        }
        if !(self.ring_confusion_scale > 0.0 && self.ring_confusion_scale <= 10.0) {
            out.push(format!(
                "camera.ring_confusion_scale must be in (0, 10], got {}",
                self.ring_confusion_scale
            ));
        }
        for (key, value, max) in bounded {
            if !(0.0..=max).contains(&value) {
                out.push(format!("camera.{key} must be in [0, {max}], got {value}"));
            }
        }
        if !(self.dropout_burst_mean_s > 0.0 && self.dropout_burst_mean_s <= 600.0) {
            out.push(format!(
                "camera.dropout_burst_mean_s must be in (0, 600], got {}",
                self.dropout_burst_mean_s
            ));
        }
        if let Err(e) = self.intrinsics.to_camera() {
            out.push(match e {
                alight_vision::CameraError::Missing(k) => {
                    format!("camera.intrinsics.{k} is missing")
                }
                alight_vision::CameraError::Invalid { key, reason } => {
                    format!("camera.intrinsics.{key}: {reason}")
                }
            });
        }
        if let Some(p) = alight_vision::camera_size_problem(
            "camera.intrinsics",
            self.intrinsics.image_width,
            self.intrinsics.image_height,
        ) {
            out.push(p);
        }
        let o = self.mount.offset_b;
        if !(o.iter().all(|c| c.is_finite()) && o.norm() <= 5.0) {
            out.push(format!(
                "camera.mount.offset_b must be finite and within 5 m of the centre of mass, got {:?}",
                [o.x, o.y, o.z]
            ));
        }
        out
    }
}

/// What a camera pipeline made of one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameOutput {
    /// When the frame was exposed.
    pub t_exposure: Time,
    /// The localised pattern, if found.
    pub detection: Option<PadDetection>,
    /// The UAV pose the localizer used (a false positive injected into this frame is placed as
    /// this localizer would place it).
    pub pose: UavState,
}

/// A camera pipeline: frames in exposure order, each with its detection or none.
pub trait DetectionSource {
    /// The next frame processed by `now` (exposure order), if any.
    fn next_frame(&mut self, now: Time) -> Option<FrameOutput>;

    /// A detection of the pattern at `pixel` in `frame`, as this pipeline's localizer would
    /// report it (for false positives); `None` if the pixel's ray does not meet the pad's plane.
    fn false_detection(&self, frame: &FrameOutput, pixel: [f64; 2]) -> Option<PadDetection>;

    /// Image width and height, pixels.
    fn image_size(&self) -> [u32; 2];
}
