//! Detections of the landing pattern, as the car estimator consumes them.

use crate::{Time, Vec3};

/// One detection of the landing pattern, already localised in the world frame.
///
/// Produced by the vision pipeline (detector + localizer) or by the simulator's geometric
/// stand-in. `t_capture` is when the image was exposed; it reaches the estimator later (vision
/// latency), and the estimator accounts for that.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PadDetection {
    /// Exposure time of the image.
    pub t_capture: Time,
    /// Pattern centre, world frame, m.
    pub p_w: Vec3,
    /// Pattern centre in the image, pixels (u right, v down).
    pub pixel: [f64; 2],
    /// Apparent outer diameter of the ring, pixels.
    pub ring_diameter_px: f64,
    /// 1-σ horizontal position uncertainty claimed by the localizer, m.
    pub sigma_m: f64,
    /// The UAV centre's height above the pattern from the ring's apparent size and the believed
    /// attitude, m (§7.2's vision height; `None` when the size gives none).
    pub height_above_pad_m: Option<f64>,
}
