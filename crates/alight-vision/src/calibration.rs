//! Camera calibrations: a serde struct (TOML, JSON, …) and a reader for the YAML that OpenCV's
//! `FileStorage` and ROS's `camera_calibration_parsers` write.
//!
//! Serde layout (keys as OpenCV and ROS name them):
//! ```toml
//! K = [[233.0, 0.0, 376.0], [0.0, 233.0, 240.0], [0.0, 0.0, 1.0]]   # or 9 numbers, row-major
//! distortion_model = "equidistant"  # or "plumb_bob", "rational_polynomial"; default equidistant
//! D = [-0.0448, 0.0686053, -0.072277, 0.027011955]   # equidistant: k1..k4
//! image_width = 752
//! image_height = 480
//! max_half_angle_deg = 92.5     # optional: largest angle from the optical axis
//! max_theta_d_rad = 1.55        # optional, equidistant only: largest valid distorted angle
//! ```
//! `D` holds OpenCV's coefficient vector: k1..k4 for `equidistant` (Kannala–Brandt, OpenCV's
//! `fisheye` module); k1, k2, p1, p2, k3 for `plumb_bob` (4 numbers: k3 = 0); k1, k2, p1, p2, k3,
//! k4, k5, k6 for `rational_polynomial`. OpenCV's 12- and 14-coefficient vectors (thin-prism and
//! tilted sensor) are refused with a message. Without `max_half_angle_deg` a fisheye sees 92.5°
//! off its axis and a pinhole as far as its image corners (module `camera`).
//!
//! YAML subset: top-level `key: value` lines; `camera_matrix` and `distortion_coefficients` are
//! maps (optionally tagged `!!opencv-matrix`) with `rows`, `cols`, `dt` and a flow list `data:
//! [...]` that may span lines; `image_width`, `image_height` are integers; `distortion_model` names
//! the model (without it the number of coefficients decides: 4 → equidistant, which is what
//! OpenCV's `fisheye` calibration writes, 5 → `plumb_bob`, 8 → `rational_polynomial`; a pinhole
//! calibration with 4 coefficients must say `distortion_model: plumb_bob`); other keys (ROS's
//! `rectification_matrix`, `projection_matrix`, …) are ignored; `#` starts a comment.

use crate::fisheye::{
    dtheta_d_of, theta_d_of, theta_where_theta_d_reaches, DEFAULT_MAX_HALF_ANGLE_DEG,
};
use crate::{
    Camera, CameraError, Distortion, Intrinsics, RadialTangential, MBZIRC_DISTORTION,
    MBZIRC_MAX_THETA_D_RAD,
};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// Largest number of distortion coefficients read (OpenCV's longest vector has 14).
const MAX_COEFFICIENTS: usize = 14;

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

/// The lens model of a calibration, by its ROS `distortion_model` name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DistortionModel {
    /// Kannala–Brandt fisheye, k1..k4 (OpenCV `fisheye`; also accepted as `fisheye`,
    /// `kannala_brandt`).
    #[default]
    #[serde(alias = "fisheye", alias = "kannala_brandt", alias = "kannala-brandt")]
    Equidistant,
    /// Pinhole, k1, k2, p1, p2[, k3].
    PlumbBob,
    /// Pinhole, k1, k2, p1, p2, k3, k4, k5, k6.
    RationalPolynomial,
}

impl DistortionModel {
    /// From a `distortion_model` value; refuses OpenCV's thin-prism and tilted models by name.
    fn from_name(name: &str) -> Result<Self, CameraError> {
        match name {
            "equidistant" | "fisheye" | "kannala_brandt" | "kannala-brandt" => {
                Ok(DistortionModel::Equidistant)
            }
            "plumb_bob" | "radtan" | "radial_tangential" => Ok(DistortionModel::PlumbBob),
            "rational_polynomial" => Ok(DistortionModel::RationalPolynomial),
            other => Err(CameraError::invalid(
                "distortion_model",
                format!(
                    "`{other}` is not supported; use equidistant (fisheye), plumb_bob or \
                     rational_polynomial (OpenCV's thin-prism and tilted models are not)"
                ),
            )),
        }
    }

    /// The model a coefficient vector of OpenCV's of this length belongs to.
    fn from_count(n: usize) -> Result<Self, CameraError> {
        match n {
            4 => Ok(DistortionModel::Equidistant),
            5 => Ok(DistortionModel::PlumbBob),
            8 => Ok(DistortionModel::RationalPolynomial),
            n => Err(refused_count(n)),
        }
    }
}

/// Why a coefficient vector of this length is not read.
fn refused_count(n: usize) -> CameraError {
    let what = match n {
        12 => "OpenCV's thin-prism model (k1..k6, s1..s4) is not supported".to_string(),
        14 => "OpenCV's tilted-sensor model (τx, τy) is not supported".to_string(),
        n => format!("{n} coefficients fit none of the supported models"),
    };
    CameraError::invalid(
        "D",
        format!(
            "{what}; use 4 (equidistant k1..k4, or plumb_bob k1 k2 p1 p2), 5 (plumb_bob) or 8 \
             (rational_polynomial)"
        ),
    )
}

/// A camera calibration in OpenCV's terms. [`CameraCalibration::to_camera`] validates it.
///
/// Default: the equidistant camera (f = 233 px, c = (376, 240), 752 × 480, θ_max = 92.5°).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraCalibration {
    /// Camera matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], pixels (zero skew).
    #[serde(rename = "K")]
    pub camera_matrix: CameraMatrix,
    /// The lens model.
    pub distortion_model: DistortionModel,
    /// Distortion coefficients in OpenCV's order for the model (module docs).
    #[serde(rename = "D")]
    pub distortion: Vec<f64>,
    /// Image width, pixels.
    pub image_width: u32,
    /// Image height, pixels.
    pub image_height: u32,
    /// Largest angle from the optical axis the camera sees, degrees (default: 92.5 for a fisheye,
    /// the image corners for a pinhole).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_half_angle_deg: Option<f64>,
    /// Optional, equidistant only: the largest distorted angle θ_d (rad) the calibration is valid
    /// for; θ_max is then lowered to where θ_d reaches it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_theta_d_rad: Option<f64>,
}

/// The former name of [`CameraCalibration`], from when it held only fisheye calibrations.
pub type FisheyeCalibration = CameraCalibration;

impl Default for CameraCalibration {
    fn default() -> Self {
        let c = crate::fisheye::DEFAULT_PRINCIPAL_POINT_PX;
        let f = crate::fisheye::DEFAULT_FOCAL_PX;
        CameraCalibration {
            camera_matrix: CameraMatrix::Rows([[f, 0.0, c[0]], [0.0, f, c[1]], [0.0, 0.0, 1.0]]),
            distortion_model: DistortionModel::Equidistant,
            distortion: vec![0.0; 4],
            image_width: crate::fisheye::DEFAULT_WIDTH_PX,
            image_height: crate::fisheye::DEFAULT_HEIGHT_PX,
            max_half_angle_deg: None,
            max_theta_d_rad: None,
        }
    }
}

impl CameraCalibration {
    /// The MBZIRC 2017 calibration: default intrinsics, k = [`MBZIRC_DISTORTION`], valid up to
    /// θ_d = 1.55 rad.
    pub fn mbzirc() -> Self {
        CameraCalibration {
            distortion: MBZIRC_DISTORTION.to_vec(),
            max_theta_d_rad: Some(MBZIRC_MAX_THETA_D_RAD),
            ..CameraCalibration::default()
        }
    }

    /// The intrinsics of `K`, checked to be finite with positive focal lengths, zero skew and a
    /// last row (0, 0, 1).
    fn intrinsics(&self) -> Result<Intrinsics, CameraError> {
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
        Ok(Intrinsics {
            fx,
            fy,
            cx: k[2],
            cy: k[5],
        })
    }

    /// Validate and build the camera model. Errors name the key (`K`, `D`, `image_width`, …).
    pub fn to_camera(&self) -> Result<Camera, CameraError> {
        let intrinsics = self.intrinsics()?;
        let d = &self.distortion;
        if let Some(i) = d.iter().position(|c| !c.is_finite()) {
            return Err(CameraError::invalid(
                "D",
                format!("coefficient {} must be finite, got {}", i + 1, d[i]),
            ));
        }
        if let Some(deg) = self.max_half_angle_deg {
            if !(deg > 0.0 && deg < 180.0) {
                return Err(CameraError::invalid(
                    "max_half_angle_deg",
                    format!("must be in (0, 180), got {deg}"),
                ));
            }
        }
        match self.distortion_model {
            DistortionModel::Equidistant => self.to_fisheye(intrinsics),
            model => {
                if self.max_theta_d_rad.is_some() {
                    return Err(CameraError::invalid(
                        "max_theta_d_rad",
                        "applies to the equidistant model only; use max_half_angle_deg",
                    ));
                }
                let expected: &[usize] = match model {
                    DistortionModel::PlumbBob => &[4, 5],
                    _ => &[8],
                };
                if !expected.contains(&d.len()) {
                    return Err(if [12, 14].contains(&d.len()) {
                        refused_count(d.len())
                    } else {
                        CameraError::invalid(
                            "D",
                            format!(
                                "{:?} takes {expected:?} coefficients, got {}",
                                model,
                                d.len()
                            ),
                        )
                    });
                }
                let lens =
                    RadialTangential::from_opencv(d).ok_or_else(|| refused_count(d.len()))?;
                Camera::pinhole(
                    intrinsics,
                    lens,
                    self.image_width,
                    self.image_height,
                    self.max_half_angle_deg.map(f64::to_radians),
                )
            }
        }
    }

    /// The Kannala–Brandt camera of an `equidistant` calibration.
    fn to_fisheye(&self, intrinsics: Intrinsics) -> Result<Camera, CameraError> {
        let d: [f64; 4] = self.distortion.as_slice().try_into().map_err(|_| {
            if [12, 14].contains(&self.distortion.len()) {
                refused_count(self.distortion.len())
            } else {
                CameraError::invalid(
                    "D",
                    format!(
                        "the equidistant model takes 4 coefficients (k1..k4), got {}",
                        self.distortion.len()
                    ),
                )
            }
        })?;
        let mut theta_max = self
            .max_half_angle_deg
            .unwrap_or(DEFAULT_MAX_HALF_ANGLE_DEG)
            .to_radians();
        if let Some(td) = self.max_theta_d_rad {
            if !(td > 0.0 && td.is_finite()) {
                return Err(CameraError::invalid(
                    "max_theta_d_rad",
                    format!("must be > 0, got {td}"),
                ));
            }
            // March up from 0 while θ_d increases; stop where it reaches the limit (bisect the
            // last step) or where it stops increasing (keep the last increasing sample).
            let steps = 4096;
            for i in 1..=steps {
                let t = theta_max * i as f64 / steps as f64;
                let prev = theta_max * (i - 1) as f64 / steps as f64;
                if dtheta_d_of(&d, t) <= 0.0 {
                    theta_max = prev;
                    break;
                }
                if theta_d_of(&d, t) >= td {
                    theta_max = theta_where_theta_d_reaches(&d, t, td);
                    break;
                }
            }
        }
        Camera::new(
            intrinsics,
            d,
            self.image_width,
            self.image_height,
            theta_max,
        )
    }

    /// The calibration of a camera (θ_max as `max_half_angle_deg`).
    pub fn from_camera(camera: &Camera) -> Self {
        let i = camera.intrinsics();
        let distortion = camera.distortion();
        CameraCalibration {
            camera_matrix: CameraMatrix::Rows([
                [i.fx, 0.0, i.cx],
                [0.0, i.fy, i.cy],
                [0.0, 0.0, 1.0],
            ]),
            distortion_model: match distortion {
                Distortion::KannalaBrandt(_) => DistortionModel::Equidistant,
                Distortion::RadialTangential(m) if m.is_plumb_bob() => DistortionModel::PlumbBob,
                Distortion::RadialTangential(_) => DistortionModel::RationalPolynomial,
            },
            distortion: distortion.coefficients(),
            image_width: camera.width(),
            image_height: camera.height(),
            max_half_angle_deg: Some(camera.max_theta().to_degrees()),
            max_theta_d_rad: None,
        }
    }

    /// Parse the YAML of an OpenCV `FileStorage` calibration or a ROS `camera_info` file (the
    /// subset described in the module docs). `max_half_angle_deg` and `max_theta_d_rad` are
    /// optional top-level scalars. Errors name the missing or bad key; never panics.
    pub fn from_opencv_yaml(text: &str) -> Result<Self, CameraError> {
        let doc = YamlDoc::parse(text)?;
        let k = doc.matrix("camera_matrix", Some(9))?;
        let d = doc.matrix("distortion_coefficients", None)?;
        let distortion_model = match doc.scalar("distortion_model") {
            Some(model) => {
                DistortionModel::from_name(model.trim_matches(|c| c == '"' || c == '\''))?
            }
            None => DistortionModel::from_count(d.len())
                .map_err(|e| rename_key(e, "distortion_coefficients"))?,
        };
        let mut camera_matrix = [0.0; 9];
        camera_matrix.copy_from_slice(&k);
        Ok(CameraCalibration {
            camera_matrix: CameraMatrix::Flat(camera_matrix),
            distortion_model,
            distortion: d,
            image_width: doc.uint("image_width")?,
            image_height: doc.uint("image_height")?,
            max_half_angle_deg: match doc.scalar("max_half_angle_deg") {
                Some(s) => Some(parse_f64("max_half_angle_deg", s)?),
                None => None,
            },
            max_theta_d_rad: match doc.scalar("max_theta_d_rad") {
                Some(s) => Some(parse_f64("max_theta_d_rad", s)?),
                None => None,
            },
        })
    }

    /// Write the calibration in the OpenCV `FileStorage` YAML layout (with ROS's
    /// `distortion_model` key).
    pub fn to_opencv_yaml(&self) -> String {
        let mut s = String::from("%YAML:1.0\n---\n");
        let list = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:e}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let model = match self.distortion_model {
            DistortionModel::Equidistant => "equidistant",
            DistortionModel::PlumbBob => "plumb_bob",
            DistortionModel::RationalPolynomial => "rational_polynomial",
        };
        let _ = writeln!(s, "image_width: {}", self.image_width);
        let _ = writeln!(s, "image_height: {}", self.image_height);
        let _ = writeln!(s, "distortion_model: {model}");
        let _ = writeln!(
            s,
            "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ {} ]",
            list(&self.camera_matrix.entries())
        );
        let _ = writeln!(
            s,
            "distortion_coefficients: !!opencv-matrix\n   rows: {}\n   cols: 1\n   dt: d\n   data: [ {} ]",
            self.distortion.len(),
            list(&self.distortion)
        );
        if let Some(deg) = self.max_half_angle_deg {
            let _ = writeln!(s, "max_half_angle_deg: {deg:e}");
        }
        if let Some(td) = self.max_theta_d_rad {
            let _ = writeln!(s, "max_theta_d_rad: {td:e}");
        }
        s
    }
}

/// The same error under another key.
fn rename_key(e: CameraError, key: &str) -> CameraError {
    match e {
        CameraError::Invalid { reason, .. } => CameraError::invalid(key, reason),
        other => other,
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

    /// The data of matrix `key`, checked to hold rows · cols numbers; with `count`, a 3 × 3
    /// matrix of that many entries (count 9) or else a vector (rows or cols 1) of that many.
    /// Without `count`, a vector of up to 14 numbers.
    fn matrix(&self, key: &str, count: Option<usize>) -> Result<Vec<f64>, CameraError> {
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
        let shape_ok = match count {
            Some(9) => dims == [3, 3],
            Some(n) => dims == [n, 1] || dims == [1, n],
            None => (dims[0] == 1 || dims[1] == 1) && dims[0].max(dims[1]) <= MAX_COEFFICIENTS,
        };
        if !shape_ok {
            let want = match count {
                Some(9) => "a 3 × 3 matrix".to_string(),
                Some(n) => format!("a vector of {n}"),
                None => format!("a vector of at most {MAX_COEFFICIENTS}"),
            };
            return Err(CameraError::invalid(
                key,
                format!("expected {want}, got {} × {}", dims[0], dims[1]),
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
        if values.len() != dims[0] * dims[1] {
            return Err(CameraError::invalid(
                &data_key,
                format!(
                    "expected {} numbers ({} × {}), got {}",
                    dims[0] * dims[1],
                    dims[0],
                    dims[1],
                    values.len()
                ),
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
        let a = CameraCalibration::mbzirc().to_camera().unwrap();
        let b = Camera::mbzirc();
        assert!((a.max_theta() - b.max_theta()).abs() < 1e-12);
        assert_eq!(a.distortion(), b.distortion());
        assert_eq!(
            CameraCalibration::default().to_camera().unwrap(),
            Camera::default()
        );
    }
}
