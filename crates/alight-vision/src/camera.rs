//! The camera model: intrinsics, image size and one of two lens distortions — Kannala–Brandt for
//! fisheye lenses (module `fisheye`) or the pinhole's radial-tangential model (module `radtan`).
//!
//! Camera frame (OpenCV convention): x right, y down, z forward along the optical axis; metres.
//! Pixels: u right, v down; the centre of pixel (i, j) is at (u, v) = (i, j), so the image covers
//! u ∈ [0, width − 1], v ∈ [0, height − 1] (pixel centres).
//!
//! Both models map the angle θ from the optical axis to a normalised image radius ρ (pixels are
//! (fx ρ_x + cx, fy ρ_y + cy)): Kannala–Brandt ρ = θ_d(θ), valid up to θ_max which may pass 90°;
//! radial-tangential ρ = r_d(tan θ) plus the tangential terms, valid below 90°. Every camera
//! carries the θ_max up to which its model is invertible, so [`Camera::unproject`] is exact
//! (Kannala–Brandt: bracketed Newton on θ; radial-tangential: Newton on the 2 × 2 Jacobian to
//! [`crate::UNDISTORT_TOLERANCE`]).

use crate::fisheye::{
    dtheta_d_of, first_non_increasing, theta_d_of, theta_where_theta_d_reaches, DEFAULT_FOCAL_PX,
    DEFAULT_HEIGHT_PX, DEFAULT_MAX_HALF_ANGLE_DEG, DEFAULT_PRINCIPAL_POINT_PX, DEFAULT_WIDTH_PX,
    MBZIRC_DISTORTION, MBZIRC_MAX_THETA_D_RAD,
};
use crate::radtan::RadialTangential;
use crate::CameraError;
use nalgebra::{UnitVector3, Vector3};

/// Largest image side accepted, pixels.
pub const MAX_IMAGE_SIDE_PX: u32 = 100_000;

/// Largest field half-angle a pinhole model is given when it is not stated: 89°.
const PINHOLE_THETA_CAP_DEG: f64 = 89.0;

/// Pinhole part of the model: focal lengths and principal point, pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    /// Focal length along u, pixels.
    pub fx: f64,
    /// Focal length along v, pixels.
    pub fy: f64,
    /// Principal point u, pixels.
    pub cx: f64,
    /// Principal point v, pixels.
    pub cy: f64,
}

impl Default for Intrinsics {
    fn default() -> Self {
        Intrinsics {
            fx: DEFAULT_FOCAL_PX,
            fy: DEFAULT_FOCAL_PX,
            cx: DEFAULT_PRINCIPAL_POINT_PX[0],
            cy: DEFAULT_PRINCIPAL_POINT_PX[1],
        }
    }
}

/// A lens distortion model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distortion {
    /// Kannala–Brandt k1..k4: θ_d = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸) (ROS `equidistant`).
    KannalaBrandt([f64; 4]),
    /// Pinhole with radial-tangential distortion (ROS `plumb_bob`, `rational_polynomial`).
    RadialTangential(RadialTangential),
}

impl Distortion {
    /// The ROS `distortion_model` name: `equidistant`, `plumb_bob` or `rational_polynomial`.
    pub fn model_name(&self) -> &'static str {
        match self {
            Distortion::KannalaBrandt(_) => "equidistant",
            Distortion::RadialTangential(m) if m.is_plumb_bob() => "plumb_bob",
            Distortion::RadialTangential(_) => "rational_polynomial",
        }
    }

    /// The coefficients in OpenCV's order (k1..k4 for Kannala–Brandt; k1, k2, p1, p2, k3[, k4, k5,
    /// k6] for radial-tangential).
    pub fn coefficients(&self) -> Vec<f64> {
        match self {
            Distortion::KannalaBrandt(k) => k.to_vec(),
            Distortion::RadialTangential(m) => m.to_opencv(),
        }
    }
}

/// A camera: intrinsics, lens distortion, image size and the valid angular range.
///
/// Built only through validating constructors, so every instance's model is invertible on
/// [0, θ_max].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    intr: Intrinsics,
    distortion: Distortion,
    width: u32,
    height: u32,
    theta_max: f64,
    /// The normalised image radius at θ_max (radial part only).
    radius_max: f64,
}

/// The former name of [`Camera`], from when it had only the fisheye model.
pub type FisheyeCamera = Camera;

impl Default for Camera {
    /// The equidistant default: f = 233 px, c = (376, 240), 752 × 480, θ_max = 92.5°.
    fn default() -> Self {
        let theta_max = DEFAULT_MAX_HALF_ANGLE_DEG.to_radians();
        Camera {
            intr: Intrinsics::default(),
            distortion: Distortion::KannalaBrandt([0.0; 4]),
            width: DEFAULT_WIDTH_PX,
            height: DEFAULT_HEIGHT_PX,
            theta_max,
            radius_max: theta_max,
        }
    }
}

/// Checks shared by every model: finite positive focal lengths, finite principal point, image
/// sides in [1, 100000].
fn check_intrinsics_and_size(
    intrinsics: &Intrinsics,
    width: u32,
    height: u32,
) -> Result<(), CameraError> {
    let Intrinsics { fx, fy, cx, cy } = *intrinsics;
    for (key, value) in [("fx", fx), ("fy", fy)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(CameraError::invalid(
                key,
                format!("focal length must be finite and > 0, got {value}"),
            ));
        }
    }
    for (key, value) in [("cx", cx), ("cy", cy)] {
        if !value.is_finite() {
            return Err(CameraError::invalid(
                key,
                format!("must be finite, got {value}"),
            ));
        }
    }
    for (key, value) in [("image_width", width), ("image_height", height)] {
        if !(1..=MAX_IMAGE_SIDE_PX).contains(&value) {
            return Err(CameraError::invalid(
                key,
                format!("must be in [1, {MAX_IMAGE_SIDE_PX}] pixels, got {value}"),
            ));
        }
    }
    Ok(())
}

impl Camera {
    /// A Kannala–Brandt (fisheye) camera with the given intrinsics, distortion k1..k4, image size
    /// (pixels) and largest angle from the optical axis `theta_max_rad` (in (0, π)).
    ///
    /// Errors if a value is not finite or out of range, or if θ_d(θ) does not increase strictly on
    /// [0, θ_max] (then the model cannot be inverted; lower θ_max).
    pub fn new(
        intrinsics: Intrinsics,
        k: [f64; 4],
        width: u32,
        height: u32,
        theta_max_rad: f64,
    ) -> Result<Self, CameraError> {
        check_intrinsics_and_size(&intrinsics, width, height)?;
        if let Some(i) = k.iter().position(|c| !c.is_finite()) {
            return Err(CameraError::invalid(
                "D",
                format!("k{} must be finite, got {}", i + 1, k[i]),
            ));
        }
        if !(theta_max_rad > 0.0 && theta_max_rad < std::f64::consts::PI) {
            return Err(CameraError::invalid(
                "max_half_angle_deg",
                format!(
                    "must be in (0, 180) degrees, got {}",
                    theta_max_rad.to_degrees()
                ),
            ));
        }
        if let Some(t) = first_non_increasing(&k, theta_max_rad) {
            return Err(CameraError::invalid(
                "D",
                format!(
                    "θ_d(θ) stops increasing at θ = {:.2}° ≤ θ_max = {:.2}°; lower the valid range",
                    t.to_degrees(),
                    theta_max_rad.to_degrees()
                ),
            ));
        }
        Ok(Camera {
            intr: intrinsics,
            distortion: Distortion::KannalaBrandt(k),
            width,
            height,
            theta_max: theta_max_rad,
            radius_max: theta_d_of(&k, theta_max_rad),
        })
    }

    /// The equidistant model (k = 0): pixel radius = f θ.
    pub fn equidistant(
        intrinsics: Intrinsics,
        width: u32,
        height: u32,
        theta_max_rad: f64,
    ) -> Result<Self, CameraError> {
        Camera::new(intrinsics, [0.0; 4], width, height, theta_max_rad)
    }

    /// A pinhole camera with radial-tangential distortion. θ_max is `theta_max_rad` when given
    /// (it must be below 90° and the model invertible up to it); otherwise the angle at which the
    /// image's corners are reached (with 5 % to spare), or — for a lens whose model turns back
    /// before the corners — the last angle at which it is invertible, at most 89°.
    pub fn pinhole(
        intrinsics: Intrinsics,
        lens: RadialTangential,
        width: u32,
        height: u32,
        theta_max_rad: Option<f64>,
    ) -> Result<Self, CameraError> {
        check_intrinsics_and_size(&intrinsics, width, height)?;
        let coefficients = lens.k.iter().chain(&lens.p);
        if let Some(c) = coefficients.into_iter().find(|c| !c.is_finite()) {
            return Err(CameraError::invalid(
                "D",
                format!("coefficients must be finite, got {c}"),
            ));
        }
        let theta_max = match theta_max_rad {
            Some(t) => {
                if !(t > 0.0 && t < std::f64::consts::FRAC_PI_2) {
                    return Err(CameraError::invalid(
                        "max_half_angle_deg",
                        format!(
                            "a pinhole camera sees less than 90° off its axis, got {}",
                            t.to_degrees()
                        ),
                    ));
                }
                let invertible = lens.invertible_up_to_angle(t);
                if invertible < t {
                    return Err(CameraError::invalid(
                        "D",
                        format!(
                            "the distortion is not invertible past θ = {:.2}° < θ_max = {:.2}°; \
                             lower the valid range",
                            invertible.to_degrees(),
                            t.to_degrees()
                        ),
                    ));
                }
                t
            }
            None => {
                let cap = PINHOLE_THETA_CAP_DEG.to_radians();
                let invertible = lens.invertible_up_to_angle(cap);
                let corners = pinhole_corner_radius(&intrinsics, width, height);
                let reach = angle_where_radius_reaches(&lens, invertible, 1.05 * corners);
                if reach <= 0.0 {
                    return Err(CameraError::invalid(
                        "D",
                        "the distortion is not invertible anywhere off the optical axis",
                    ));
                }
                reach
            }
        };
        Ok(Camera {
            intr: intrinsics,
            distortion: Distortion::RadialTangential(lens),
            width,
            height,
            theta_max,
            radius_max: lens.radius(theta_max.tan()),
        })
    }

    /// An ideal pinhole (no distortion) of focal `f_px` at the centre of a `w × h` image: the
    /// camera of images that come without a calibration (pixel space).
    pub fn pinhole_centred(w: u32, h: u32, f_px: f64) -> Result<Self, CameraError> {
        Camera::pinhole(
            Intrinsics {
                fx: f_px,
                fy: f_px,
                cx: 0.5 * f64::from(w) - 0.5,
                cy: 0.5 * f64::from(h) - 0.5,
            },
            RadialTangential::NONE,
            w,
            h,
            None,
        )
    }

    /// The MBZIRC 2017 calibration [`MBZIRC_DISTORTION`] with the default intrinsics and image
    /// size, valid up to θ_d = [`MBZIRC_MAX_THETA_D_RAD`] (θ_max ≈ 83.2°, image-circle radius
    /// 233 · 1.55 ≈ 361 px).
    pub fn mbzirc() -> Self {
        let k = MBZIRC_DISTORTION;
        let cap = DEFAULT_MAX_HALF_ANGLE_DEG.to_radians();
        let theta_max = theta_where_theta_d_reaches(&k, cap, MBZIRC_MAX_THETA_D_RAD);
        Camera {
            intr: Intrinsics::default(),
            distortion: Distortion::KannalaBrandt(k),
            width: DEFAULT_WIDTH_PX,
            height: DEFAULT_HEIGHT_PX,
            theta_max,
            radius_max: theta_d_of(&k, theta_max),
        }
    }

    /// Focal lengths and principal point.
    pub fn intrinsics(&self) -> Intrinsics {
        self.intr
    }

    /// The lens distortion model.
    pub fn distortion(&self) -> Distortion {
        self.distortion
    }

    /// True for the equidistant fisheye (Kannala–Brandt with all k = 0).
    pub fn is_equidistant(&self) -> bool {
        self.distortion == Distortion::KannalaBrandt([0.0; 4])
    }

    /// Image width, pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height, pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Largest valid angle from the optical axis θ_max, rad.
    pub fn max_theta(&self) -> f64 {
        self.theta_max
    }

    /// The normalised image radius at θ_max (Kannala–Brandt: θ_d(θ_max), rad).
    pub fn max_radius(&self) -> f64 {
        self.radius_max
    }

    /// The normalised image radius ρ(θ) of a ray θ off the axis (radial part of the model):
    /// θ_d(θ) for Kannala–Brandt, r_d(tan θ) for radial-tangential.
    pub fn radius(&self, theta: f64) -> f64 {
        match &self.distortion {
            Distortion::KannalaBrandt(k) => theta_d_of(k, theta),
            Distortion::RadialTangential(m) => m.radius(theta.tan()),
        }
    }

    /// Its derivative dρ/dθ (> 0 on [0, θ_max]); times the focal length it is the radial image
    /// scale in pixels per radian.
    pub fn dradius(&self, theta: f64) -> f64 {
        match &self.distortion {
            Distortion::KannalaBrandt(k) => dtheta_d_of(k, theta),
            Distortion::RadialTangential(m) => {
                let c = theta.cos();
                m.dradius(theta.tan()) / (c * c)
            }
        }
    }

    /// Whether the pixel lies in the image: u ∈ [0, width − 1], v ∈ [0, height − 1].
    pub fn in_image(&self, pixel: [f64; 2]) -> bool {
        (0.0..=(self.width - 1) as f64).contains(&pixel[0])
            && (0.0..=(self.height - 1) as f64).contains(&pixel[1])
    }

    /// Whether the pixel lies in the model's valid region (rays up to θ_max); it may be outside
    /// the image. For Kannala–Brandt the region is the image circle θ_d ≤ θ_d(θ_max).
    pub fn in_valid_region(&self, pixel: [f64; 2]) -> bool {
        match self.distortion {
            Distortion::KannalaBrandt(_) => {
                let mx = (pixel[0] - self.intr.cx) / self.intr.fx;
                let my = (pixel[1] - self.intr.cy) / self.intr.fy;
                mx.hypot(my) <= self.radius_max * (1.0 + 64.0 * f64::EPSILON)
            }
            Distortion::RadialTangential(_) => self.unproject(pixel).is_some(),
        }
    }

    /// Project a point of the camera frame to pixels. `None` for the origin, a non-finite point,
    /// or θ > θ_max. The pixel may lie outside the image; see [`Camera::project_in_image`].
    pub fn project(&self, p_c: &Vector3<f64>) -> Option<[f64; 2]> {
        let (x, y, z) = (p_c.x, p_c.y, p_c.z);
        let r = x.hypot(y);
        if !(r.is_finite() && z.is_finite()) || (r == 0.0 && z <= 0.0) {
            return None;
        }
        let theta = r.atan2(z);
        // A few ulps of tolerance so that rays unprojected at θ_max project back.
        if theta > self.theta_max * (1.0 + 8.0 * f64::EPSILON) {
            return None;
        }
        let [mx, my] = match &self.distortion {
            Distortion::KannalaBrandt(k) => {
                // θ_d / r; near the axis θ ≈ r / z, so θ_d / r → 1 / z (relative error O(θ²)).
                let scale = if theta > 1e-8 {
                    theta_d_of(k, theta) / r
                } else {
                    1.0 / z
                };
                [scale * x, scale * y]
            }
            Distortion::RadialTangential(m) => m.distort(x / z, y / z),
        };
        Some([
            self.intr.fx * mx + self.intr.cx,
            self.intr.fy * my + self.intr.cy,
        ])
    }

    /// [`Camera::project`], and `None` also when the pixel is outside the image.
    pub fn project_in_image(&self, p_c: &Vector3<f64>) -> Option<[f64; 2]> {
        self.project(p_c).filter(|px| self.in_image(*px))
    }

    /// The unit ray (camera frame) through a pixel. `None` outside the valid region or for a
    /// non-finite pixel. Pixels outside the image but inside the region are accepted.
    pub fn unproject(&self, pixel: [f64; 2]) -> Option<UnitVector3<f64>> {
        let mx = (pixel[0] - self.intr.cx) / self.intr.fx;
        let my = (pixel[1] - self.intr.cy) / self.intr.fy;
        match &self.distortion {
            Distortion::KannalaBrandt(k) => {
                let theta_d = mx.hypot(my);
                // A few ulps of tolerance so that rays projected at exactly θ_max come back.
                if !theta_d.is_finite() || theta_d > self.radius_max * (1.0 + 64.0 * f64::EPSILON) {
                    return None;
                }
                if theta_d < 1e-12 {
                    return Some(UnitVector3::new_normalize(Vector3::new(mx, my, 1.0)));
                }
                let theta = solve_theta(k, self.theta_max, theta_d);
                let s = theta.sin() / theta_d;
                Some(UnitVector3::new_normalize(Vector3::new(
                    mx * s,
                    my * s,
                    theta.cos(),
                )))
            }
            Distortion::RadialTangential(m) => {
                let [x, y] = m.undistort([mx, my], self.theta_max.tan())?;
                Some(UnitVector3::new_normalize(Vector3::new(x, y, 1.0)))
            }
        }
    }
}

/// The largest normalised radius of the image's outer pixel corners (half a pixel beyond the
/// outermost pixel centres) from the principal point.
fn pinhole_corner_radius(intr: &Intrinsics, width: u32, height: u32) -> f64 {
    let us = [-0.5, f64::from(width) - 0.5];
    let vs = [-0.5, f64::from(height) - 0.5];
    us.iter()
        .flat_map(|u| vs.iter().map(move |v| (*u, *v)))
        .map(|(u, v)| ((u - intr.cx) / intr.fx).hypot((v - intr.cy) / intr.fy))
        .fold(0.0, f64::max)
}

/// The smallest θ ≤ `theta_cap` (the model increasing on [0, theta_cap]) at which r_d(tan θ)
/// reaches `target`, by bisection; `theta_cap` when it never does.
fn angle_where_radius_reaches(lens: &RadialTangential, theta_cap: f64, target: f64) -> f64 {
    if lens.radius(theta_cap.tan()) <= target {
        return theta_cap;
    }
    let (mut lo, mut hi) = (0.0, theta_cap);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if lens.radius(mid.tan()) < target {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= f64::EPSILON * hi {
            break;
        }
    }
    hi
}

/// θ with θ_d(θ) = theta_d ∈ [0, θ_d(θ_max)]: Newton's method kept inside a shrinking bracket
/// [lo, hi] ⊂ [0, θ_max] (θ_d increases there), bisecting whenever a Newton step leaves it.
fn solve_theta(k: &[f64; 4], theta_max: f64, theta_d: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, theta_max);
    let mut theta = theta_d.clamp(lo, hi);
    for _ in 0..100 {
        let f = theta_d_of(k, theta) - theta_d;
        if f == 0.0 {
            return theta;
        }
        if f < 0.0 {
            lo = theta;
        } else {
            hi = theta;
        }
        let d = dtheta_d_of(k, theta);
        let newton = theta - f / d;
        let next = if d > 0.0 && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if (next - theta).abs() <= 4.0 * f64::EPSILON * theta.max(1e-300) {
            return next;
        }
        theta = next;
    }
    theta
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_ideal_centred_pinhole_projects_as_a_pinhole() {
        let c = Camera::pinhole_centred(640, 360, 370.0).unwrap();
        let p = c.project(&Vector3::new(0.5, 0.3, 1.0)).unwrap();
        assert!((p[0] - (319.5 + 185.0)).abs() < 1e-9, "{p:?}");
        assert!((p[1] - (179.5 + 111.0)).abs() < 1e-9, "{p:?}");
        // θ_max reaches the corners with 5 % to spare.
        let corner = (320.0f64.hypot(180.0) / 370.0 * 1.05).atan();
        assert!((c.max_theta() - corner).abs() < 1e-9, "{}", c.max_theta());
        assert_eq!(c.distortion().model_name(), "plumb_bob");
        for px in [[0.0, 0.0], [639.0, 359.0], [-0.5, 359.5]] {
            assert!(c.in_valid_region(px), "{px:?}");
        }
    }

    #[test]
    fn presets_pass_validation() {
        let d = Camera::default();
        let again = Camera::equidistant(d.intrinsics(), 752, 480, d.max_theta()).unwrap();
        assert_eq!(d, again);
        let m = Camera::mbzirc();
        let again =
            Camera::new(m.intrinsics(), MBZIRC_DISTORTION, 752, 480, m.max_theta()).unwrap();
        assert_eq!(m, again);
        assert!((m.max_radius() - MBZIRC_MAX_THETA_D_RAD).abs() < 1e-12);
        assert!((80.0..86.0).contains(&m.max_theta().to_degrees()));
    }

    #[test]
    fn bad_parameters_are_errors_naming_the_key() {
        let i = Intrinsics::default();
        let e = Camera::new(Intrinsics { fx: -1.0, ..i }, [0.0; 4], 752, 480, 1.0);
        assert!(matches!(e, Err(CameraError::Invalid { ref key, .. }) if key == "fx"));
        let e = Camera::new(i, [f64::NAN, 0.0, 0.0, 0.0], 752, 480, 1.0);
        assert!(matches!(e, Err(CameraError::Invalid { ref key, .. }) if key == "D"));
        let e = Camera::new(i, [0.0; 4], 0, 480, 1.0);
        assert!(matches!(e, Err(CameraError::Invalid { ref key, .. }) if key == "image_width"));
        let e = Camera::new(i, [0.0; 4], 752, 480, 4.0);
        assert!(
            matches!(e, Err(CameraError::Invalid { ref key, .. }) if key == "max_half_angle_deg")
        );
        // A strongly negative k1 makes θ_d(θ) turn down before θ_max: not invertible.
        let e = Camera::new(i, [-0.5, 0.0, 0.0, 0.0], 752, 480, 1.6);
        assert!(
            matches!(e, Err(CameraError::Invalid { ref key, .. }) if key == "D"),
            "{e:?}"
        );
        // Pinhole: past 90°, or past where r_d turns back, or non-finite coefficients.
        let barrel = RadialTangential {
            k: [-0.3, 0.0, 0.0, 0.0, 0.0, 0.0],
            p: [0.0; 2],
        };
        for (lens, theta, key) in [
            (RadialTangential::NONE, Some(1.6), "max_half_angle_deg"),
            (barrel, Some(60f64.to_radians()), "D"),
            (
                RadialTangential {
                    p: [f64::INFINITY, 0.0],
                    ..RadialTangential::NONE
                },
                None,
                "D",
            ),
        ] {
            let e = Camera::pinhole(i, lens, 752, 480, theta);
            assert!(
                matches!(e, Err(CameraError::Invalid { key: ref k, .. }) if k == key),
                "{e:?}"
            );
        }
        // Without a stated range a barrel lens stops where its model turns back (≈ 46.5°).
        let c = Camera::pinhole(
            Intrinsics {
                fx: 200.0,
                fy: 200.0,
                ..i
            },
            barrel,
            752,
            480,
            None,
        )
        .unwrap();
        let peak = 0.9f64.recip().sqrt().atan();
        assert!(c.max_theta() <= peak && c.max_theta() > peak - 0.01);
        assert!(c.unproject([0.0, 0.0]).is_none(), "a corner past the turn");
    }

    #[test]
    fn optical_axis_and_behind_the_image_plane() {
        let cam = Camera::default();
        assert_eq!(
            cam.project(&Vector3::new(0.0, 0.0, 2.0)),
            Some([376.0, 240.0])
        );
        assert_eq!(cam.project(&Vector3::zeros()), None);
        assert_eq!(cam.project(&Vector3::new(0.0, 0.0, -1.0)), None);
        // 91° from the axis (z < 0) still projects, at r = f θ.
        let t = 91f64.to_radians();
        let px = cam.project(&Vector3::new(t.sin(), 0.0, t.cos())).unwrap();
        assert!((px[0] - (376.0 + 233.0 * t)).abs() < 1e-9);
        // 93° is outside θ_max = 92.5°.
        let t = 93f64.to_radians();
        assert_eq!(cam.project(&Vector3::new(t.sin(), 0.0, t.cos())), None);
        let ray = cam.unproject([376.0, 240.0]).unwrap();
        assert!((ray.z - 1.0).abs() < 1e-15);
        // A pinhole sees nothing at or behind 90°.
        let pin = Camera::pinhole_centred(640, 480, 300.0).unwrap();
        assert_eq!(pin.project(&Vector3::new(1.0, 0.0, 0.0)), None);
        assert_eq!(pin.project(&Vector3::new(0.0, 0.0, -1.0)), None);
    }
}
