//! `--camera`: a camera calibration file (TOML with `K`, `distortion_model`, `D`, `image_width`,
//! `image_height`; or OpenCV `FileStorage` / ROS `camera_info` YAML — fisheye `equidistant` or
//! pinhole `plumb_bob` / `rational_polynomial`), or `mbzirc` for the built-in MBZIRC 2017
//! calibration.

use alight_vision::{FisheyeCalibration, FisheyeCamera};
use std::path::Path;

/// The camera named by `--camera` (the default equidistant camera without it).
pub fn load_camera(path: Option<&Path>) -> Result<FisheyeCamera, String> {
    let calibration = match path {
        None => return Ok(FisheyeCamera::default()),
        Some(p) if p == Path::new("mbzirc") => return Ok(FisheyeCamera::mbzirc()),
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .map_err(|e| format!("cannot read camera file {}: {e}", p.display()))?;
            let is_toml = p.extension().is_some_and(|e| e == "toml");
            if is_toml {
                toml::from_str::<FisheyeCalibration>(&text)
                    .map_err(|e| format!("camera file {}: {e}", p.display()))?
            } else {
                FisheyeCalibration::from_opencv_yaml(&text)
                    .map_err(|e| format!("camera file {}: {e}", p.display()))?
            }
        }
    };
    calibration
        .to_camera()
        .map_err(|e| format!("camera calibration: {e}"))
}
