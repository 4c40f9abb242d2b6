//! The Kannala–Brandt fisheye distortion (the model of OpenCV's `fisheye` module), written from
//! its equations, and the default camera's constants.
//!
//! For a point p_c = (x, y, z) with r = √(x² + y²):
//! θ = atan2(r, z) (angle from the optical axis, up to θ_max which may exceed 90°),
//! θ_d = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸),
//! u = fx θ_d x / r + cx, v = fy θ_d y / r + cy.
//! The equidistant model is the special case k = 0 (r_px = f θ).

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
