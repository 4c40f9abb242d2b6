//! Onboard perception: camera frame → detector → localizer → a time-stamped [`PadDetection`].
//!
//! A frame carries its exposure time. The localizer needs the UAV's pose *at that time*, not at
//! the time the frame is processed (tens of milliseconds later, the UAV tilted and moved on), so
//! [`Perception`] keeps a short history of the states the stack believed
//! ([`Perception::record_state`], every control tick) and looks the exposure up in it: position
//! linearly interpolated, attitude by slerp ([`alight_msgs::StateHistory`]). A frame older than
//! the history is dropped and counted; one newer than the newest state by more than one control
//! period is refused ([`FrameOutcome::TooNew`]) so that the caller can hand it over again after
//! the next tick.
//!
//! The same component runs in simulation (frames from the renderer) and on a vehicle (frames from
//! a camera): the simulator supplies images, never detections. [`Perception::process`]
//! allocates nothing.

use crate::detector::{
    localize_with, on_pad_plane, pad_detection, Detector, DetectorConfig, DetectorError,
};
use crate::{CameraMount, FisheyeCalibration, FisheyeCamera, LocalizerConfig, PatternGeometry};
use alight_msgs::{Lookup, PadDetection, StateHistory, Time, UavState};
use serde::{Deserialize, Serialize};

/// The stack's camera: its calibration and where it sits on the body.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraConfig {
    /// Intrinsics (OpenCV-style fisheye calibration; default: equidistant, f = 233 px).
    pub intrinsics: FisheyeCalibration,
    /// Camera pose on the body.
    pub mount: CameraMount,
}

/// Perception parameters (the stack's `[vision]` table).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PerceptionConfig {
    /// The landing-pattern detector.
    pub detector: DetectorConfig,
    /// How far back the state history reaches, s: frames exposed earlier are dropped (≥ 0.5).
    pub state_history_s: f64,
}

impl Default for PerceptionConfig {
    fn default() -> Self {
        PerceptionConfig {
            detector: DetectorConfig::default(),
            state_history_s: 0.6,
        }
    }
}

/// The largest camera image a configuration may give: 4096 × 4096 pixels (16.8 MP; each side
/// 16..=8192, the detector's limits). The renderer, the undistortion tables and the detector hold
/// a few tens of bytes per pixel, so this bounds a trial's memory.
pub const MAX_CAMERA_PIXELS: u64 = 4096 * 4096;

/// The problem with a camera image of `width × height` pixels for a configuration (`key` names
/// the calibration), if any: each side in 16..=8192 and at most [`MAX_CAMERA_PIXELS`] in all.
pub fn camera_size_problem(key: &str, width: u32, height: u32) -> Option<String> {
    let pixels = u64::from(width) * u64::from(height);
    let sides = (16..=8192).contains(&width) && (16..=8192).contains(&height);
    (!sides || pixels > MAX_CAMERA_PIXELS).then(|| {
        format!(
            "{key}: image_width × image_height must be at most 4096 × 4096 = {MAX_CAMERA_PIXELS} \
             pixels, each side in [16, 8192], got {width} × {height}"
        )
    })
}

impl PerceptionConfig {
    /// Problems with the values, each naming its key under `prefix`.
    pub fn problems(&self, prefix: &str) -> Vec<String> {
        let mut out = Vec::new();
        if !(0.5..=10.0).contains(&self.state_history_s) {
            out.push(format!(
                "{prefix}.state_history_s must be in [0.5, 10], got {}",
                self.state_history_s
            ));
        }
        // The pattern is not a key of this table (a stack states it in `[pad]`, checked there).
        for (key, reason) in self.detector.problems() {
            if !key.starts_with("pattern.") {
                out.push(format!("{prefix}.detector.{key}: {reason}"));
            }
        }
        out
    }
}

/// What became of one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FrameOutcome {
    /// Processed: the detection (if the pattern was found and localised) and the pose the
    /// localizer used.
    Processed {
        /// The localised pattern, time-stamped at the exposure.
        detection: Option<PadDetection>,
        /// The UAV state at the exposure, from the history.
        pose: UavState,
    },
    /// Exposed before the oldest state kept: dropped.
    TooOld,
    /// Exposed after the newest state (beyond the allowed extrapolation): hand it over again
    /// after the next state.
    TooNew,
    /// The image is not of the camera's size: dropped.
    WrongSize,
}

/// Frames handled so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct PerceptionStats {
    /// Frames processed (the detector ran).
    pub frames: u64,
    /// Frames with a localised detection.
    pub detections: u64,
    /// Frames dropped because they were older than the state history.
    pub too_old: u64,
    /// Frames handed over before the state of their exposure (counted each time).
    pub too_new: u64,
    /// Frames dropped for their size.
    pub wrong_size: u64,
}

/// Detector → localizer with a history of states (module docs).
pub struct Perception {
    detector: Detector,
    detects: bool,
    camera: FisheyeCamera,
    mount: CameraMount,
    localizer: LocalizerConfig,
    pad_height_m: f64,
    history: StateHistory,
    stats: PerceptionStats,
}

impl Perception {
    /// For `camera` on `mount`, looking for `pattern` at `pad_height_m` above the ground; the
    /// states arrive every `state_period` (the control period).
    pub fn new(
        config: &PerceptionConfig,
        camera: &FisheyeCamera,
        mount: &CameraMount,
        pattern: &PatternGeometry,
        pad_height_m: f64,
        state_period: Time,
    ) -> Result<Self, DetectorError> {
        let mut p =
            Perception::localizer_only(config, camera, mount, pattern, pad_height_m, state_period)?;
        p.detector.prepare(camera)?;
        p.detects = true;
        Ok(p)
    }

    /// The localizer and the state history without the detector's tables (for detections
    /// whose pixels come from elsewhere, e.g. the camera stand-in): [`Perception::localize_pixel`]
    /// and [`Perception::believed_state`] work; [`Perception::process`] drops every frame as
    /// the wrong size.
    pub fn localizer_only(
        config: &PerceptionConfig,
        camera: &FisheyeCamera,
        mount: &CameraMount,
        pattern: &PatternGeometry,
        pad_height_m: f64,
        state_period: Time,
    ) -> Result<Self, DetectorError> {
        let detector_config = DetectorConfig {
            pattern: *pattern,
            ..config.detector
        };
        let detector = Detector::new(&detector_config, camera.width(), camera.height())?;
        let history = StateHistory::covering(
            Time::from_secs_f64(config.state_history_s),
            state_period,
            state_period,
        );
        Ok(Perception {
            detector,
            detects: false,
            camera: *camera,
            mount: *mount,
            localizer: LocalizerConfig {
                ring_outer_diameter_m: pattern.ring_outer_diameter_m,
                ..LocalizerConfig::default()
            },
            pad_height_m,
            history,
            stats: PerceptionStats::default(),
        })
    }

    /// The camera model.
    pub fn camera(&self) -> &FisheyeCamera {
        &self.camera
    }

    /// The counters.
    pub fn stats(&self) -> &PerceptionStats {
        &self.stats
    }

    /// The detector (its last attempts, for diagnosis).
    pub fn detector(&self) -> &Detector {
        &self.detector
    }

    /// Remember the state the stack believes at `t` (call every control tick).
    pub fn record_state(&mut self, t: Time, state: &UavState) {
        self.history.push(t, state);
    }

    /// The state the stack believed at `t`, from the history (`None` outside it).
    pub fn believed_state(&self, t: Time) -> Option<UavState> {
        match self.history.at(t) {
            Lookup::Found(s) => Some(s),
            _ => None,
        }
    }

    /// Detect and localise the pattern in the frame exposed at `t_exposure`.
    pub fn process(&mut self, t_exposure: Time, image: &[u8]) -> FrameOutcome {
        if !self.detects {
            self.stats.wrong_size += 1;
            return FrameOutcome::WrongSize;
        }
        let pose = match self.history.at(t_exposure) {
            Lookup::Found(s) => s,
            Lookup::TooOld => {
                self.stats.too_old += 1;
                return FrameOutcome::TooOld;
            }
            Lookup::TooNew | Lookup::Empty => {
                self.stats.too_new += 1;
                return FrameOutcome::TooNew;
            }
        };
        let height = pose.p_w.z - self.pad_height_m;
        let found = match self.detector.try_detect(image, Some(height), &self.camera) {
            Ok(found) => found,
            Err(_) => {
                self.stats.wrong_size += 1;
                return FrameOutcome::WrongSize;
            }
        };
        self.stats.frames += 1;
        let detection = found.and_then(|d| {
            localize_with(
                &self.localizer,
                &d,
                &self.camera,
                &self.mount,
                &pose,
                self.pad_height_m,
            )
            .map(|l| pad_detection(&d, &l, t_exposure))
        });
        self.stats.detections += u64::from(detection.is_some());
        FrameOutcome::Processed { detection, pose }
    }

    /// Where this localizer would put a pattern seen at `pixel` from `pose` (a detector's pixel
    /// from elsewhere: the camera stand-in, false positives injected into the detection stream):
    /// the ray through the pixel met with the pad plane, with the σ of a detection there. With
    /// the ring's measured diameter the height above the pad follows from it (the ring subtends
    /// α = diameter × the angle per pixel there, so it lies (D/2) / tan(α/2) away); without it
    /// the ring is given the size a real pattern would have at that range, and no height.
    pub fn localize_pixel(
        &self,
        t: Time,
        pose: &UavState,
        pixel: [f64; 2],
        ring_diameter_px: Option<f64>,
    ) -> Option<PadDetection> {
        let l = &self.localizer;
        let on = on_pad_plane(l, &self.camera, &self.mount, pose, pixel, self.pad_height_m)?;
        let sigma_m = on.sigma_m.max(l.min_sigma_m);
        let half = 0.5 * l.ring_outer_diameter_m;
        let predicted_px = 2.0 * (half / on.range_m).atan() / on.rad_per_px.max(1e-12);
        let measured = ring_diameter_px.filter(|d| d.is_finite() && *d > 0.0);
        let height_above_pad_m = measured.and_then(|d| {
            let alpha = d * on.rad_per_px;
            (alpha < 3.0)
                .then(|| half / (0.5 * alpha).tan())
                .and_then(|range| on.height_from_size(pose.p_w.z, range))
        });
        (sigma_m.is_finite() && on.range_m.is_finite()).then_some(PadDetection {
            t_capture: t,
            p_w: on.p_w,
            pixel,
            ring_diameter_px: measured.unwrap_or(predicted_px),
            sigma_m,
            height_above_pad_m,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alight_msgs::{Quat, Vec3};

    fn perception() -> Perception {
        Perception::new(
            &PerceptionConfig::default(),
            &FisheyeCamera::default(),
            &CameraMount::default(),
            &PatternGeometry::default(),
            1.5,
            Time::from_millis(10),
        )
        .expect("valid")
    }

    #[test]
    fn frames_outside_the_history_are_dropped_and_counted() {
        let mut p = perception();
        let image = vec![128u8; 752 * 480];
        assert_eq!(p.process(Time::ZERO, &image), FrameOutcome::TooNew);
        for k in 0..100 {
            let s = UavState::at_rest(Vec3::new(0.0, 0.0, 5.0 + 0.01 * k as f64));
            p.record_state(Time::from_millis(10 * k), &s);
        }
        // The history covers 0.6 s back from 0.99 s.
        assert_eq!(
            p.process(Time::from_millis(300), &image),
            FrameOutcome::TooOld
        );
        match p.process(Time::from_millis(985), &image) {
            FrameOutcome::Processed { detection, pose } => {
                assert!(detection.is_none(), "a grey frame has no pattern");
                assert!((pose.p_w.z - 5.985).abs() < 1e-9, "{pose:?}");
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(
            p.process(Time::from_millis(1001), &image),
            FrameOutcome::TooNew
        );
        assert_eq!(
            p.process(Time::from_millis(985), &image[1..]),
            FrameOutcome::WrongSize
        );
        let st = *p.stats();
        assert_eq!(
            (st.frames, st.too_old, st.too_new, st.wrong_size),
            (1, 1, 2, 1)
        );
    }

    #[test]
    fn a_pixel_localises_on_the_pad_plane() {
        let p = perception();
        let mut pose = UavState::at_rest(Vec3::new(3.0, -2.0, 6.5));
        pose.q_wb = Quat::from_euler_angles(0.0, 0.0, 0.4);
        let d = p
            .localize_pixel(Time::from_millis(7), &pose, [376.0, 240.0], None)
            .expect("the optical axis meets the plane");
        // The optical centre is 0.1 m below the centre of mass: straight down to the plane.
        assert!((d.p_w - Vec3::new(3.0, -2.0, 1.5)).norm() < 1e-9, "{d:?}");
        assert_eq!(d.t_capture, Time::from_millis(7));
        // A 1 m ring 4.9 m away spans ≈ f / 4.9 = 47.6 px.
        assert!((d.ring_diameter_px - 233.0 / 4.9).abs() < 0.5, "{d:?}");
        assert!(d.sigma_m > 0.0);
    }
}
