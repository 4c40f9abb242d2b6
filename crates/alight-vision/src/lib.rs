//! # alight-vision
//!
//! Camera models, the landing-pattern detector and localizer (paper §4), and the onboard
//! perception component that runs them on time-stamped frames.
//!
//! - [`Camera`]: the camera model — Kannala–Brandt fisheye (OpenCV's `fisheye` model) or a
//!   pinhole with radial-tangential distortion ([`RadialTangential`], OpenCV's `calib3d` model) —
//!   with the equidistant fisheye as [`Default`] (f = 233 px, c = (376, 240), 752 × 480, θ_max =
//!   92.5°) and the MBZIRC 2017 calibration ([`Camera::mbzirc`]). In: a point in the camera frame
//!   (m) or a pixel; out: a pixel or a unit ray.
//! - [`CameraCalibration`]: OpenCV-style calibrations (`K`, `distortion_model`, `D`, image size)
//!   from TOML/serde or from OpenCV `FileStorage` / ROS `camera_info` YAML.
//! - [`UndistortionTable`]: precomputed unit rays for every pixel (the paper: library undistortion
//!   is too slow); lookups allocate nothing.
//! - [`Detector`] (module [`detector`]): the landing-pattern detector of §4 (adaptive threshold →
//!   contours → ring ellipse → cross confirmation by regime) and [`localize`] (detection → world
//!   position with σ growing with range).
//! - [`CameraMount`]: the down-facing camera's pose on the UAV; world point → camera frame, pixel →
//!   world [`Ray`].
//! - [`Perception`] (module [`perception`]): frame → detector → localizer → time-stamped
//!   `PadDetection`, localising with the UAV state at the frame's exposure, interpolated from a
//!   short history of states.
//!
//! Frames: camera frame x right, y down, z along the optical axis (OpenCV); pixels u right, v
//! down, pixel centres at integer coordinates; body FLU; world ENU. Units: metres, radians,
//! pixels; a field in degrees says so in its name. Algorithms read no clock and allocate nothing
//! per call (except calibration loading and table construction).
//!
//! Errors: [`CameraError`], naming the offending key; bad input never panics.

mod calibration;
mod camera;
pub mod detector;
mod error;
mod fisheye;
mod mount;
pub mod perception;
mod radtan;
mod table;

pub use calibration::{CameraCalibration, CameraMatrix, DistortionModel, FisheyeCalibration};
pub use camera::{Camera, Distortion, FisheyeCamera, Intrinsics, MAX_IMAGE_SIDE_PX};
pub use detector::{
    localize, pad_detection, Detection, Detector, DetectorConfig, DetectorError, Ellipse,
    Localization, LocalizerConfig, PatternGeometry, Regime,
};
pub use error::CameraError;
pub use fisheye::{
    DEFAULT_FOCAL_PX, DEFAULT_HEIGHT_PX, DEFAULT_MAX_HALF_ANGLE_DEG, DEFAULT_PRINCIPAL_POINT_PX,
    DEFAULT_WIDTH_PX, MBZIRC_DISTORTION, MBZIRC_MAX_THETA_D_RAD,
};
pub use mount::{CameraMount, Ray};
pub use perception::{
    camera_size_problem, CameraConfig, FrameOutcome, Perception, PerceptionConfig, PerceptionStats,
    MAX_CAMERA_PIXELS,
};
pub use radtan::{RadialTangential, UNDISTORT_TOLERANCE};
pub use table::UndistortionTable;
