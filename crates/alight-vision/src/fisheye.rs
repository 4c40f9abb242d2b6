//! Kannala–Brandt fisheye camera model (the model of OpenCV's `fisheye` module), written from its
//! equations.
//!
//! Camera frame (OpenCV convention): x right, y down, z forward along the optical axis; metres.
//! Pixels: u right, v down; the centre of pixel (i, j) is at (u, v) = (i, j), so the image covers
//! u ∈ [0, width − 1], v ∈ [0, height − 1] (pixel centres).
//!
//! For a point p_c = (x, y, z) with r = √(x² + y²):
//! θ = atan2(r, z) (angle from the optical axis, up to θ_max which may exceed 90°),
//! θ_d = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸),
//! u = fx θ_d x / r + cx, v = fy θ_d y / r + cy.
//! The equidistant model is the special case k = 0 (r_px = f θ).

use crate::CameraError;
use nalgebra::{UnitVector3, Vector3};

/// Default focal length (both axes), pixels: 752 px across 185°, i.e. 376 px / 92.5° (§4).
pub const DEFAULT_FOCAL_PX: f64 = 233.0;
/// Default image width, pixels (mvBlueFOX-MLC200w).
pub const DEFAULT_WIDTH_PX: u32 = 752;
/// Default image height, pixels.
pub const DEFAULT_HEIGHT_PX: u32 = 480;
/// Default principal point, pixels: the image centre.
pub const DEFAULT_PRINCIPAL_POINT_PX: [f64; 2] = [376.0, 240.0];
/// Default largest angle from the optical axis, degrees: half of the lens's 185° field of view.
/// With f = 233 px the image circle then has radius 233 · 1.6144 ≈ 376 px = half the image width.
pub const DEFAULT_MAX_HALF_ANGLE_DEG: f64 = 92.5;
/// The MBZIRC 2017 team's fisheye calibration, k1..k4 (the paper's §4 and its team's published calibration).
pub const MBZIRC_DISTORTION: [f64; 4] = [-0.0448, 0.0686053, -0.072277, 0.027011955];
/// The distorted angle θ_d (rad) up to which the MBZIRC calibration is valid.
pub const MBZIRC_MAX_THETA_D_RAD: f64 = 1.55;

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

/// A Kannala–Brandt fisheye camera with its image size and valid angular range.
///
/// Built only through validating constructors, so every instance has a distortion polynomial that
/// increases strictly on [0, θ_max] (the model is invertible there).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FisheyeCamera {
    intr: Intrinsics,
    k: [f64; 4],
    width: u32,
    height: u32,
    theta_max: f64,
    theta_d_max: f64,
}

/// θ_d(θ) = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸).
pub(crate) fn theta_d_of(k: &[f64; 4], theta: f64) -> f64 {
    let t2 = theta * theta;
    theta * (1.0 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))))
}

/// dθ_d/dθ = 1 + 3 k1 θ² + 5 k2 θ⁴ + 7 k3 θ⁶ + 9 k4 θ⁸.
pub(crate) fn dtheta_d_of(k: &[f64; 4], theta: f64) -> f64 {
    let t2 = theta * theta;
    1.0 + t2 * (3.0 * k[0] + t2 * (5.0 * k[1] + t2 * (7.0 * k[2] + t2 * 9.0 * k[3])))
}

/// Number of samples of the monotonicity check on [0, θ_max].
const MONOTONE_SAMPLES: usize = 4096;

/// The first sampled θ in (0, theta_max] where dθ_d/dθ ≤ 0, if any.
pub(crate) fn first_non_increasing(k: &[f64; 4], theta_max: f64) -> Option<f64> {
    (0..=MONOTONE_SAMPLES)
        .map(|i| theta_max * i as f64 / MONOTONE_SAMPLES as f64)
        .find(|&t| dtheta_d_of(k, t) <= 0.0)
}

/// The θ in [0, theta_max] with θ_d(θ) = theta_d (θ_d increasing there), by bisection.
/// Returns theta_max when θ_d(theta_max) ≤ theta_d.
pub(crate) fn theta_where_theta_d_reaches(k: &[f64; 4], theta_max: f64, theta_d: f64) -> f64 {
    if theta_d_of(k, theta_max) <= theta_d {
        return theta_max;
    }
    let (mut lo, mut hi) = (0.0, theta_max);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if theta_d_of(k, mid) < theta_d {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= f64::EPSILON * hi {
            break;
        }
    }
    lo
}

impl Default for FisheyeCamera {
    /// The equidistant default: f = 233 px, c = (376, 240), 752 × 480, θ_max = 92.5°.
    fn default() -> Self {
        let theta_max = DEFAULT_MAX_HALF_ANGLE_DEG.to_radians();
        FisheyeCamera {
            intr: Intrinsics::default(),
            k: [0.0; 4],
            width: DEFAULT_WIDTH_PX,
            height: DEFAULT_HEIGHT_PX,
            theta_max,
            theta_d_max: theta_max,
        }
    }
}

impl FisheyeCamera {
    /// A camera with the given intrinsics, distortion k1..k4, image size (pixels) and largest angle
    /// from the optical axis `theta_max_rad` (in (0, π)).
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
        let Intrinsics { fx, fy, cx, cy } = intrinsics;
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
        if let Some(i) = k.iter().position(|c| !c.is_finite()) {
            return Err(CameraError::invalid(
                "D",
                format!("k{} must be finite, got {}", i + 1, k[i]),
            ));
        }
        for (key, value) in [("image_width", width), ("image_height", height)] {
            if !(1..=100_000).contains(&value) {
                return Err(CameraError::invalid(
                    key,
                    format!("must be in [1, 100000] pixels, got {value}"),
                ));
            }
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
        Ok(FisheyeCamera {
            intr: intrinsics,
            k,
            width,
            height,
            theta_max: theta_max_rad,
            theta_d_max: theta_d_of(&k, theta_max_rad),
        })
    }

    /// The equidistant model (k = 0): pixel radius = f θ.
    pub fn equidistant(
        intrinsics: Intrinsics,
        width: u32,
        height: u32,
        theta_max_rad: f64,
    ) -> Result<Self, CameraError> {
        FisheyeCamera::new(intrinsics, [0.0; 4], width, height, theta_max_rad)
    }

    /// A pinhole camera of focal `f_px` at the centre of a `w × h` image, as this model's
    /// Kannala–Brandt series (θ_d = tan θ to ninth order: within 0.1 % below 45°), for images from
    /// an ordinary camera without a calibration (pixel space). The field of view is capped at 50°.
    pub fn pinhole_stand_in(w: u32, h: u32, f_px: f64) -> Result<Self, CameraError> {
        FisheyeCamera::new(
            Intrinsics {
                fx: f_px,
                fy: f_px,
                cx: 0.5 * f64::from(w) - 0.5,
                cy: 0.5 * f64::from(h) - 0.5,
            },
            [1.0 / 3.0, 2.0 / 15.0, 17.0 / 315.0, 62.0 / 2835.0],
            w,
            h,
            50f64.to_radians(),
        )
    }

    /// The MBZIRC 2017 calibration [`MBZIRC_DISTORTION`] with the default intrinsics and image
    /// size, valid up to θ_d = [`MBZIRC_MAX_THETA_D_RAD`] (θ_max ≈ 83.2°, image-circle radius
    /// 233 · 1.55 ≈ 361 px).
    pub fn mbzirc() -> Self {
        let k = MBZIRC_DISTORTION;
        let cap = DEFAULT_MAX_HALF_ANGLE_DEG.to_radians();
        let theta_max = theta_where_theta_d_reaches(&k, cap, MBZIRC_MAX_THETA_D_RAD);
        FisheyeCamera {
            intr: Intrinsics::default(),
            k,
            width: DEFAULT_WIDTH_PX,
            height: DEFAULT_HEIGHT_PX,
            theta_max,
            theta_d_max: theta_d_of(&k, theta_max),
        }
    }

    /// Focal lengths and principal point.
    pub fn intrinsics(&self) -> Intrinsics {
        self.intr
    }

    /// Distortion coefficients k1..k4.
    pub fn distortion(&self) -> [f64; 4] {
        self.k
    }

    /// True for the equidistant special case (all k = 0).
    pub fn is_equidistant(&self) -> bool {
        self.k == [0.0; 4]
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

    /// θ_d(θ_max), rad: the largest valid distorted angle.
    pub fn max_theta_d(&self) -> f64 {
        self.theta_d_max
    }

    /// The distortion polynomial θ_d(θ).
    pub fn theta_d(&self, theta: f64) -> f64 {
        theta_d_of(&self.k, theta)
    }

    /// Its derivative dθ_d/dθ (> 0 on [0, θ_max]).
    pub fn dtheta_d(&self, theta: f64) -> f64 {
        dtheta_d_of(&self.k, theta)
    }

    /// Whether the pixel lies in the image: u ∈ [0, width − 1], v ∈ [0, height − 1].
    pub fn in_image(&self, pixel: [f64; 2]) -> bool {
        (0.0..=(self.width - 1) as f64).contains(&pixel[0])
            && (0.0..=(self.height - 1) as f64).contains(&pixel[1])
    }

    /// Whether the pixel lies inside the valid image circle (θ_d ≤ θ_d(θ_max)); it may be outside
    /// the image.
    pub fn in_valid_circle(&self, pixel: [f64; 2]) -> bool {
        let mx = (pixel[0] - self.intr.cx) / self.intr.fx;
        let my = (pixel[1] - self.intr.cy) / self.intr.fy;
        mx.hypot(my) <= self.theta_d_max * (1.0 + 64.0 * f64::EPSILON)
    }

    /// Project a point of the camera frame to pixels. `None` for the origin, a non-finite point,
    /// or θ > θ_max. The pixel may lie outside the image; see [`FisheyeCamera::project_in_image`].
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
        // θ_d / r; near the axis θ ≈ r / z, so θ_d / r → 1 / z (relative error O(θ²)).
        let scale = if theta > 1e-8 {
            self.theta_d(theta) / r
        } else {
            1.0 / z
        };
        Some([
            self.intr.fx * scale * x + self.intr.cx,
            self.intr.fy * scale * y + self.intr.cy,
        ])
    }

    /// [`FisheyeCamera::project`], and `None` also when the pixel is outside the image.
    pub fn project_in_image(&self, p_c: &Vector3<f64>) -> Option<[f64; 2]> {
        self.project(p_c).filter(|px| self.in_image(*px))
    }

    /// The unit ray (camera frame) through a pixel. `None` outside the valid image circle or for
    /// a non-finite pixel. Pixels outside the image but inside the circle are accepted.
    pub fn unproject(&self, pixel: [f64; 2]) -> Option<UnitVector3<f64>> {
        let mx = (pixel[0] - self.intr.cx) / self.intr.fx;
        let my = (pixel[1] - self.intr.cy) / self.intr.fy;
        let theta_d = mx.hypot(my);
        // A few ulps of tolerance so that rays projected at exactly θ_max come back.
        if !theta_d.is_finite() || theta_d > self.theta_d_max * (1.0 + 64.0 * f64::EPSILON) {
            return None;
        }
        if theta_d < 1e-12 {
            return Some(UnitVector3::new_normalize(Vector3::new(mx, my, 1.0)));
        }
        let theta = self.solve_theta(theta_d);
        let s = theta.sin() / theta_d;
        Some(UnitVector3::new_normalize(Vector3::new(
            mx * s,
            my * s,
            theta.cos(),
        )))
    }

    /// θ with θ_d(θ) = theta_d ∈ [0, θ_d_max]: Newton's method kept inside a shrinking bracket
    /// [lo, hi] ⊂ [0, θ_max] (θ_d increases there), bisecting whenever a Newton step leaves it.
    fn solve_theta(&self, theta_d: f64) -> f64 {
        let (mut lo, mut hi) = (0.0, self.theta_max);
        let mut theta = theta_d.clamp(lo, hi);
        for _ in 0..100 {
            let f = self.theta_d(theta) - theta_d;
            if f == 0.0 {
                return theta;
            }
            if f < 0.0 {
                lo = theta;
            } else {
                hi = theta;
            }
            let d = self.dtheta_d(theta);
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
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pinhole_stand_in_projects_as_a_pinhole() {
        let c = FisheyeCamera::pinhole_stand_in(640, 360, 370.0).unwrap();
        let p = c.project(&Vector3::new(0.5, 0.3, 1.0)).unwrap();
        assert!((p[0] - (319.5 + 185.0)).abs() < 0.2, "{p:?}");
        assert!((p[1] - (179.5 + 111.0)).abs() < 0.2, "{p:?}");
    }

    #[test]
    fn presets_pass_validation() {
        let d = FisheyeCamera::default();
        let again = FisheyeCamera::equidistant(d.intrinsics(), 752, 480, d.max_theta()).unwrap();
        assert_eq!(d, again);
        let m = FisheyeCamera::mbzirc();
        let again =
            FisheyeCamera::new(m.intrinsics(), MBZIRC_DISTORTION, 752, 480, m.max_theta()).unwrap();
        assert_eq!(m, again);
        assert!((m.max_theta_d() - MBZIRC_MAX_THETA_D_RAD).abs() < 1e-12);
        println!("MBZIRC θ_max = {:.3}°", m.max_theta().to_degrees());
        assert!((80.0..86.0).contains(&m.max_theta().to_degrees()));
    }

    #[test]
    fn bad_parameters_are_errors_naming_the_key() {
        let i = Intrinsics::default();
        let e = FisheyeCamera::new(Intrinsics { fx: -1.0, ..i }, [0.0; 4], 752, 480, 1.0);
        assert!(matches!(e, Err(CameraError::Invalid { ref key, .. }) if key == "fx"));
        let e = FisheyeCamera::new(i, [f64::NAN, 0.0, 0.0, 0.0], 752, 480, 1.0);
        assert!(matches!(e, Err(CameraError::Invalid { ref key, .. }) if key == "D"));
        let e = FisheyeCamera::new(i, [0.0; 4], 0, 480, 1.0);
        assert!(matches!(e, Err(CameraError::Invalid { ref key, .. }) if key == "image_width"));
        let e = FisheyeCamera::new(i, [0.0; 4], 752, 480, 4.0);
        assert!(
            matches!(e, Err(CameraError::Invalid { ref key, .. }) if key == "max_half_angle_deg")
        );
        // A strongly negative k1 makes θ_d(θ) turn down before θ_max: not invertible.
        let e = FisheyeCamera::new(i, [-0.5, 0.0, 0.0, 0.0], 752, 480, 1.6);
        assert!(
            matches!(e, Err(CameraError::Invalid { ref key, .. }) if key == "D"),
            "{e:?}"
        );
    }

    #[test]
    fn optical_axis_and_behind_the_image_plane() {
        let cam = FisheyeCamera::default();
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
    }
}
