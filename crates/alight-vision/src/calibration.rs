//! OpenCV-style fisheye calibrations: a serde struct (TOML, JSON, …) and a reader for the YAML
//! that OpenCV's `FileStorage` writes.
//!
//! Serde layout (keys as OpenCV names them):
//! ```toml
//! K = [[233.0, 0.0, 376.0], [0.0, 233.0, 240.0], [0.0, 0.0, 1.0]]   # or 9 numbers, row-major
//! D = [-0.0448, 0.0686053, -0.072277, 0.027011955]                  # k1..k4
//! image_width = 752
//! image_height = 480
//! max_half_angle_deg = 92.5     # optional: largest angle from the optical axis
//! max_theta_d_rad = 1.55        # optional: largest distorted angle the calibration is valid for
//! ```
//!
//! YAML subset (OpenCV `FileStorage`, also ROS `camera_info` files with `distortion_model:
//! equidistant`): top-level `key: value` lines; `camera_matrix` and `distortion_coefficients` are
//! maps (optionally tagged `!!opencv-matrix`) with `rows`, `cols`, `dt` and a flow list `data:
//! [...]` that may span lines; `image_width`, `image_height` are integers; other keys are
//! ignored; `#` starts a comment.

use crate::fisheye::{
    dtheta_d_of, theta_d_of, theta_where_theta_d_reaches, DEFAULT_MAX_HALF_ANGLE_DEG,
};
use crate::{CameraError, FisheyeCamera, Intrinsics, MBZIRC_DISTORTION, MBZIRC_MAX_THETA_D_RAD};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// A 3 × 3 camera matrix, as 3 rows or as 9 numbers in row-major order.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum CameraMatrix {
    /// Three rows of three numbers.
    Rows([[f64; 3]; 3]),
    /// Nine numbers, row-major.
    Flat([f64; 9]),
}

impl CameraMatrix {
    /// The nine entries, row-major.
    pub fn entries(&self) -> [f64; 9] {
        match *self {
            CameraMatrix::Flat(a) => a,
            CameraMatrix::Rows(r) => [
                r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
            ],
        }
    }
}

/// An OpenCV-style fisheye calibration. [`FisheyeCalibration::to_camera`] validates it.
///
/// Default: the equidistant camera (f = 233 px, c = (376, 240), 752 × 480, θ_max = 92.5°).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FisheyeCalibration {
    /// Camera matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], pixels (zero skew).
    #[serde(rename = "K")]
    pub camera_matrix: CameraMatrix,
    /// Distortion coefficients k1..k4 of θ_d = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸).
    #[serde(rename = "D")]
    pub distortion: [f64; 4],
    /// Image width, pixels.
    pub image_width: u32,
    /// Image height, pixels.
    pub image_height: u32,
    /// Largest angle from the optical axis the camera sees, degrees.
    pub max_half_angle_deg: f64,
    /// Optional: the largest distorted angle θ_d (rad) the calibration is valid for; θ_max is then
    /// lowered to where θ_d reaches it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_theta_d_rad: Option<f64>,
}

impl Default for FisheyeCalibration {
    fn default() -> Self {
        let c = crate::fisheye::DEFAULT_PRINCIPAL_POINT_PX;
        let f = crate::fisheye::DEFAULT_FOCAL_PX;
        FisheyeCalibration {
            camera_matrix: CameraMatrix::Rows([[f, 0.0, c[0]], [0.0, f, c[1]], [0.0, 0.0, 1.0]]),
            distortion: [0.0; 4],
            image_width: crate::fisheye::DEFAULT_WIDTH_PX,
            image_height: crate::fisheye::DEFAULT_HEIGHT_PX,
            max_half_angle_deg: DEFAULT_MAX_HALF_ANGLE_DEG,
            max_theta_d_rad: None,
        }
    }
}

impl FisheyeCalibration {
    /// The MBZIRC 2017 calibration: default intrinsics, k = [`MBZIRC_DISTORTION`], valid up to
    /// θ_d = 1.55 rad.
    pub fn mbzirc() -> Self {
        FisheyeCalibration {
            distortion: MBZIRC_DISTORTION,
            max_theta_d_rad: Some(MBZIRC_MAX_THETA_D_RAD),
            ..FisheyeCalibration::default()
        }
    }

    /// Validate and build the camera model. Errors name the key (`K`, `D`, `image_width`, …).
    pub fn to_camera(&self) -> Result<FisheyeCamera, CameraError> {
        let k = self.camera_matrix.entries();
        if let Some(i) = k.iter().position(|v| !v.is_finite()) {
            return Err(CameraError::invalid(
                "K",
                format!("entry {i} must be finite, got {}", k[i]),
            ));
        }
        let (fx, fy) = (k[0], k[4]);
        if !(fx > 0.0 && fy > 0.0) {
            return Err(CameraError::invalid(
                "K",
                format!("fx = K[0][0] and fy = K[1][1] must be > 0, got {fx} and {fy}"),
            ));
        }
        let tol = 1e-9 * fx.max(fy);
        if k[1].abs() > tol {
            return Err(CameraError::invalid(
                "K",
                format!("skew K[0][1] must be 0, got {}", k[1]),
            ));
        }
        if k[3].abs() > tol || k[6].abs() > tol || k[7].abs() > tol || (k[8] - 1.0).abs() > 1e-9 {
            return Err(CameraError::invalid(
                "K",
                format!(
                    "must have the form [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], got {:?}",
                    k
                ),
            ));
        }
        let deg = self.max_half_angle_deg;
        if !(deg > 0.0 && deg < 180.0) {
            return Err(CameraError::invalid(
                "max_half_angle_deg",
                format!("must be in (0, 180), got {deg}"),
            ));
        }
        let mut theta_max = deg.to_radians();
        if let Some(td) = self.max_theta_d_rad {
            if !(td > 0.0 && td.is_finite()) {
                return Err(CameraError::invalid(
                    "max_theta_d_rad",
                    format!("must be > 0, got {td}"),
                ));
            }
            if let Some(i) = self.distortion.iter().position(|c| !c.is_finite()) {
                return Err(CameraError::invalid(
                    "D",
                    format!("k{} must be finite, got {}", i + 1, self.distortion[i]),
                ));
            }
            // March up from 0 while θ_d increases; stop where it reaches the limit (bisect the
            // last step) or where it stops increasing (keep the last increasing sample).
            let d = &self.distortion;
            let steps = 4096;
            for i in 1..=steps {
                let t = theta_max * i as f64 / steps as f64;
                let prev = theta_max * (i - 1) as f64 / steps as f64;
                if dtheta_d_of(d, t) <= 0.0 {
                    theta_max = prev;
                    break;
                }
                if theta_d_of(d, t) >= td {
                    theta_max = theta_where_theta_d_reaches(d, t, td);
                    break;
                }
            }
        }
        FisheyeCamera::new(
            Intrinsics {
                fx,
                fy,
                cx: k[2],
                cy: k[5],
            },
            self.distortion,
            self.image_width,
            self.image_height,
            theta_max,
        )
    }

    /// The calibration of a camera (θ_max as `max_half_angle_deg`).
    pub fn from_camera(camera: &FisheyeCamera) -> Self {
        let i = camera.intrinsics();
        FisheyeCalibration {
            camera_matrix: CameraMatrix::Rows([
                [i.fx, 0.0, i.cx],
                [0.0, i.fy, i.cy],
                [0.0, 0.0, 1.0],
            ]),
            distortion: camera.distortion(),
            image_width: camera.width(),
            image_height: camera.height(),
            max_half_angle_deg: camera.max_theta().to_degrees(),
            max_theta_d_rad: None,
        }
    }

    /// Parse the YAML that OpenCV's `FileStorage` writes for a fisheye calibration (the subset
    /// described in the module docs). `max_half_angle_deg` and `max_theta_d_rad` are optional
    /// top-level scalars. Errors name the missing or bad key; never panics.
    pub fn from_opencv_yaml(text: &str) -> Result<Self, CameraError> {
        let doc = YamlDoc::parse(text)?;
        if let Some(model) = doc.scalar("distortion_model") {
            let m = model.trim_matches(|c| c == '"' || c == '\'');
            if !["equidistant", "fisheye", "kannala_brandt", "kannala-brandt"].contains(&m) {
                return Err(CameraError::invalid(
                    "distortion_model",
                    format!("must be a fisheye model (equidistant), got `{m}`"),
                ));
            }
        }
        let k = doc.matrix("camera_matrix", 3, 3)?;
        let d = doc.matrix("distortion_coefficients", 4, 1)?;
        let mut camera_matrix = [0.0; 9];
        camera_matrix.copy_from_slice(&k);
        let mut distortion = [0.0; 4];
        distortion.copy_from_slice(&d);
        let defaults = FisheyeCalibration::default();
        Ok(FisheyeCalibration {
            camera_matrix: CameraMatrix::Flat(camera_matrix),
            distortion,
            image_width: doc.uint("image_width")?,
            image_height: doc.uint("image_height")?,
            max_half_angle_deg: match doc.scalar("max_half_angle_deg") {
                Some(s) => parse_f64("max_half_angle_deg", s)?,
                None => defaults.max_half_angle_deg,
            },
            max_theta_d_rad: match doc.scalar("max_theta_d_rad") {
                Some(s) => Some(parse_f64("max_theta_d_rad", s)?),
                None => None,
            },
        })
    }

    /// Write the calibration in the OpenCV `FileStorage` YAML layout.
    pub fn to_opencv_yaml(&self) -> String {
        let mut s = String::from("%YAML:1.0\n---\n");
        let list = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:e}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let _ = writeln!(s, "image_width: {}", self.image_width);
        let _ = writeln!(s, "image_height: {}", self.image_height);
        let _ = writeln!(
            s,
            "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ {} ]",
            list(&self.camera_matrix.entries())
        );
        let _ = writeln!(
            s,
            "distortion_coefficients: !!opencv-matrix\n   rows: 4\n   cols: 1\n   dt: d\n   data: [ {} ]",
            list(&self.distortion)
        );
        let _ = writeln!(s, "max_half_angle_deg: {:e}", self.max_half_angle_deg);
        if let Some(td) = self.max_theta_d_rad {
            let _ = writeln!(s, "max_theta_d_rad: {td:e}");
        }
        s
    }
}

fn parse_f64(key: &str, s: &str) -> Result<f64, CameraError> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| CameraError::invalid(key, format!("`{s}` is not a number")))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(CameraError::invalid(
            key,
            format!("must be finite, got {s}"),
        ))
    }
}

/// One top-level entry of the YAML subset: a scalar, or a map of scalars.
#[derive(Debug, Default)]
struct YamlEntry {
    scalar: Option<String>,
    fields: Vec<(String, String)>,
}

/// The parsed YAML subset: top-level keys in file order.
#[derive(Debug, Default)]
struct YamlDoc {
    entries: Vec<(String, YamlEntry)>,
}

impl YamlDoc {
    fn parse(text: &str) -> Result<Self, CameraError> {
        let mut doc = YamlDoc::default();
        // An open flow list: (index of the top-level entry, field name, text so far).
        let mut open: Option<(usize, String, String)> = None;
        for (n, raw) in text.lines().enumerate() {
            let line = match raw.find('#') {
                Some(i) => &raw[..i],
                None => raw,
            }
            .trim_end();
            let top_level = !line.is_empty() && !line.starts_with(char::is_whitespace);
            if let (Some((top, field, _)), true) = (&open, top_level) {
                return Err(CameraError::invalid(
                    &format!("{}.{field}", doc.entries[*top].0),
                    format!("list not closed with `]` before line {}", n + 1),
                ));
            }
            if let Some((top, field, mut acc)) = open.take() {
                acc.push(' ');
                acc.push_str(line.trim());
                if line.contains(']') {
                    doc.entries[top].1.fields.push((field, acc));
                } else {
                    open = Some((top, field, acc));
                }
                continue;
            }
            let trimmed = line.trim();
            if trimmed.is_empty()
                || trimmed.starts_with('%')
                || trimmed == "---"
                || trimmed == "..."
            {
                continue;
            }
            let line_key = format!("line {}", n + 1);
            let Some((key, value)) = trimmed.split_once(':') else {
                return Err(CameraError::invalid(
                    &line_key,
                    format!("expected `key: value`, got `{trimmed}`"),
                ));
            };
            let key = key
                .trim()
                .trim_matches(|c| c == '"' || c == '\'')
                .to_string();
            // Drop a tag such as `!!opencv-matrix`.
            let value = value.trim();
            let value = if value.starts_with("!!") {
                value.split_once(char::is_whitespace).map_or("", |(_, v)| v)
            } else {
                value
            }
            .trim()
            .to_string();
            let indented = line.starts_with(char::is_whitespace);
            if indented {
                let Some(top) = doc.entries.len().checked_sub(1) else {
                    return Err(CameraError::invalid(
                        &line_key,
                        "indented entry with no parent key",
                    ));
                };
                if value.starts_with('[') && !value.contains(']') {
                    open = Some((top, key, value));
                } else {
                    doc.entries[top].1.fields.push((key, value));
                }
            } else {
                let entry = YamlEntry {
                    scalar: (!value.is_empty()).then_some(value),
                    fields: Vec::new(),
                };
                doc.entries.push((key, entry));
            }
        }
        if let Some((top, field, _)) = open {
            return Err(CameraError::invalid(
                &format!("{}.{field}", doc.entries[top].0),
                "list not closed with `]`",
            ));
        }
        Ok(doc)
    }

    fn entry(&self, key: &str) -> Option<&YamlEntry> {
        self.entries.iter().find(|(k, _)| k == key).map(|(_, e)| e)
    }

    fn scalar(&self, key: &str) -> Option<&str> {
        self.entry(key).and_then(|e| e.scalar.as_deref())
    }

    fn uint(&self, key: &str) -> Result<u32, CameraError> {
        let s = self
            .scalar(key)
            .ok_or_else(|| CameraError::Missing(key.to_string()))?;
        s.parse()
            .map_err(|_| CameraError::invalid(key, format!("`{s}` is not a non-negative integer")))
    }

    /// The data of matrix `key`, checked to hold rows × cols = `rows` · `cols` numbers (a
    /// transposed shape is accepted).
    fn matrix(&self, key: &str, rows: usize, cols: usize) -> Result<Vec<f64>, CameraError> {
        let entry = self
            .entry(key)
            .ok_or_else(|| CameraError::Missing(key.to_string()))?;
        let field = |name: &str| {
            entry
                .fields
                .iter()
                .find(|(k, _)| k == name)
                .map(|(_, v)| v.as_str())
        };
        let data_key = format!("{key}.data");
        let data = field("data").ok_or_else(|| CameraError::Missing(data_key.clone()))?;
        let inner = data
            .trim()
            .strip_prefix('[')
            .and_then(|s| s.strip_suffix(']'))
            .ok_or_else(|| {
                CameraError::invalid(&data_key, format!("expected `[ ... ]`, got `{data}`"))
            })?;
        let values = inner
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(|s| parse_f64(&data_key, s))
            .collect::<Result<Vec<f64>, _>>()?;
        let mut dims = [0usize; 2];
        for (i, name) in ["rows", "cols"].iter().enumerate() {
            let k = format!("{key}.{name}");
            let s = field(name).ok_or_else(|| CameraError::Missing(k.clone()))?;
            dims[i] = s
                .parse()
                .map_err(|_| CameraError::invalid(&k, format!("`{s}` is not an integer")))?;
        }
        if dims != [rows, cols] && dims != [cols, rows] {
            return Err(CameraError::invalid(
                key,
                format!(
                    "expected a {rows} × {cols} matrix, got {} × {}",
                    dims[0], dims[1]
                ),
            ));
        }
        if let Some(dt) = field("dt") {
            if dt != "d" && dt != "f" {
                return Err(CameraError::invalid(
                    &format!("{key}.dt"),
                    format!("expected `d` or `f`, got `{dt}`"),
                ));
            }
        }
        if values.len() != rows * cols {
            return Err(CameraError::invalid(
                &data_key,
                format!("expected {} numbers, got {}", rows * cols, values.len()),
            ));
        }
        Ok(values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mbzirc_calibration_matches_the_named_constructor() {
        let a = FisheyeCalibration::mbzirc().to_camera().unwrap();
        let b = FisheyeCamera::mbzirc();
        assert!((a.max_theta() - b.max_theta()).abs() < 1e-12);
        assert_eq!(a.distortion(), b.distortion());
        assert_eq!(
            FisheyeCalibration::default().to_camera().unwrap(),
            FisheyeCamera::default()
        );
    }
}
