//! Localizer (§4, last paragraph): detection + camera model + UAV attitude and mount → the
//! pattern's world position, with a 1-σ horizontal uncertainty that grows with range.
//!
//! The centre pixel is unprojected to a ray, rotated to the world frame and intersected with the
//! pad plane z = `pad_height_m`. The ring's apparent size gives a second range (angle between the
//! rays through the ends of the ellipse's major axis, which is not foreshortened); a disagreement
//! inflates σ, a gross one (> `max_range_disagreement`) rejects the detection.

use super::Detection;
use crate::{CameraMount, FisheyeCamera};
use alight_msgs::{PadDetection, Time, UavState, Vec3};
use serde::{Deserialize, Serialize};

/// Localizer parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LocalizerConfig {
    /// Outer diameter of the ring, m.
    pub ring_outer_diameter_m: f64,
    /// 1-σ error of the centre pixel, px.
    pub pixel_sigma_px: f64,
    /// 1-σ attitude error (roll/pitch), rad.
    pub attitude_sigma_rad: f64,
    /// Floor of the reported σ, m.
    pub min_sigma_m: f64,
    /// Largest relative disagreement between the ray range and the ring-size range.
    pub max_range_disagreement: f64,
}

impl Default for LocalizerConfig {
    fn default() -> Self {
        LocalizerConfig {
            ring_outer_diameter_m: 1.0,
            pixel_sigma_px: 1.0,
            attitude_sigma_rad: 0.01,
            min_sigma_m: 0.02,
            max_range_disagreement: 0.5,
        }
    }
}

/// A localised detection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Localization {
    /// Pattern centre, world frame, m.
    pub p_w: Vec3,
    /// 1-σ horizontal uncertainty, m.
    pub sigma_m: f64,
    /// Camera-to-pattern distance along the centre ray, m.
    pub range_m: f64,
    /// The same distance from the ring's apparent size, m (`None` if the size is unusable).
    pub range_from_size_m: Option<f64>,
    /// The UAV centre's height above the pad from that size ([`OnPlane::height_from_size`]).
    pub height_from_size_m: Option<f64>,
}

/// Localise `det` with the default [`LocalizerConfig`].
pub fn localize(
    det: &Detection,
    camera: &FisheyeCamera,
    mount: &CameraMount,
    uav: &UavState,
    pad_height_m: f64,
) -> Option<Localization> {
    localize_with(
        &LocalizerConfig::default(),
        det,
        camera,
        mount,
        uav,
        pad_height_m,
    )
}

/// Localise `det`: ray through the centre pixel ∩ plane z = `pad_height_m`; `None` if the ray
/// misses the plane, the inputs are not finite, or the ring size contradicts the range.
pub fn localize_with(
    cfg: &LocalizerConfig,
    det: &Detection,
    camera: &FisheyeCamera,
    mount: &CameraMount,
    uav: &UavState,
    pad_height_m: f64,
) -> Option<Localization> {
    if !pad_height_m.is_finite() || !det.centre_px.iter().all(|v| v.is_finite()) {
        return None;
    }
    let on = on_pad_plane(cfg, camera, mount, uav, det.centre_px, pad_height_m)?;
    let OnPlane {
        p_w,
        range_m,
        mut sigma_m,
        ..
    } = on;
    // Cross-check: range from the ring's apparent size (major axis: not foreshortened).
    let e = &det.ellipse;
    let range_from_size_m = {
        let a = e.point_at(0.0);
        let b = e.point_at(std::f64::consts::PI);
        match (camera.unproject(a), camera.unproject(b)) {
            (Some(ra), Some(rb)) => {
                let alpha = ra.dot(&rb).clamp(-1.0, 1.0).acos();
                let d = 0.5 * cfg.ring_outer_diameter_m / (0.5 * alpha).tan();
                (d.is_finite() && d > 0.0).then_some(d)
            }
            _ => None,
        }
    };
    if let Some(d) = range_from_size_m {
        let rel = (d - range_m).abs() / range_m.max(1e-6);
        if rel > cfg.max_range_disagreement {
            return None;
        }
        sigma_m *= 1.0 + rel;
    }
    sigma_m = sigma_m.max(cfg.min_sigma_m);
    (p_w.iter().all(|v| v.is_finite()) && sigma_m.is_finite()).then_some(Localization {
        p_w,
        sigma_m,
        range_m,
        range_from_size_m,
        height_from_size_m: range_from_size_m.and_then(|d| on.height_from_size(uav.p_w.z, d)),
    })
}

/// A pixel's ray met with the pad plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnPlane {
    /// The point on the plane, world frame, m.
    pub p_w: Vec3,
    /// Distance from the optical centre, m.
    pub range_m: f64,
    /// 1-σ horizontal uncertainty of the point from the pixel and attitude errors, m.
    pub sigma_m: f64,
    /// The angle one pixel subtends there, rad.
    pub rad_per_px: f64,
    /// The optical centre's height above the ground, m.
    pub origin_z_m: f64,
}

impl OnPlane {
    /// The height of the UAV's centre (at `uav_z_m`) above the pad plane if the pattern lies
    /// `range_from_size_m` along the ray instead of where the ray meets the plane: the camera's
    /// offset from the centre kept, its height above the pattern scaled by the two ranges' ratio.
    pub fn height_from_size(&self, uav_z_m: f64, range_from_size_m: f64) -> Option<f64> {
        let ratio = range_from_size_m / self.range_m.max(1e-9);
        let h = (uav_z_m - self.origin_z_m) + (self.origin_z_m - self.p_w.z) * ratio;
        (h.is_finite() && ratio > 0.0).then_some(h)
    }
}

/// The ray through pixel `px` seen from `uav` met with the plane z = `pad_height_m`, with the σ
/// of a centre found there: (pixel σ × the local angle per pixel + attitude σ) × range, stretched
/// by 1/|cos| of the incidence. `None` if the ray misses the plane.
pub fn on_pad_plane(
    cfg: &LocalizerConfig,
    camera: &FisheyeCamera,
    mount: &CameraMount,
    uav: &UavState,
    px: [f64; 2],
    pad_height_m: f64,
) -> Option<OnPlane> {
    let ray = mount.pixel_to_world_ray(camera, uav, px)?;
    let p_w = ray.intersect_horizontal_plane(pad_height_m)?;
    let range_m = (p_w - ray.origin_w).norm();
    // Local angular resolution at the pixel: angle subtended by one pixel.
    let r0 = camera.unproject(px)?;
    let du = if px[0] + 1.0 < f64::from(camera.width()) {
        1.0
    } else {
        -1.0
    };
    let r1 = camera.unproject([px[0] + du, px[1]])?;
    let rad_per_px = r0.dot(&r1).clamp(-1.0, 1.0).acos().max(1e-6);
    let sigma_ang = cfg.pixel_sigma_px * rad_per_px + cfg.attitude_sigma_rad;
    // Oblique incidence stretches the error on the plane by 1/|cos|.
    let cos_inc = ray.dir_w.z.abs().max(0.1);
    Some(OnPlane {
        p_w,
        range_m,
        sigma_m: range_m * sigma_ang / cos_inc,
        rad_per_px,
        origin_z_m: ray.origin_w.z,
    })
}

/// The message the car estimator consumes.
pub fn pad_detection(det: &Detection, loc: &Localization, t_capture: Time) -> PadDetection {
    PadDetection {
        t_capture,
        p_w: loc.p_w,
        pixel: det.centre_px,
        ring_diameter_px: det.ellipse.major_axis_px(),
        sigma_m: loc.sigma_m,
        height_above_pad_m: loc.height_from_size_m,
    }
}
