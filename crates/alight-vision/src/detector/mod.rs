//! Landing-pattern detector (paper §4, DESIGN.md §3.1).
//!
//! In: an 8-bit grayscale frame (row-major, `width × height` bytes), the height of the camera
//! above the pad if known (m), and the [`FisheyeCamera`]. Out: [`Detection`] (pattern centre in
//! pixels, the ring's ellipse, the regime that confirmed it, a confidence) or `None`.
//!
//! Pipeline: adaptive threshold (box 2·(w/12)+1 clamped to [5, 21] px, w = expected width of the
//! white square from the height, through an integral image) → contours (Suzuki–Abe, [`Contours`])
//! → ellipse fits of outer contours (direct least squares), rejected by size, axis ratio and
//! residual → the ring → cross confirmation by the ring's minor axis: < 30 px closing + four areas
//! ([`Regime::Small`]), 30–150 px Guo–Hall skeleton lines ([`Regime::Medium`]), > 150 px two
//! pairs of parallel borders ([`Regime::Large`], also with the ring clipped by the image border).
//!
//! The frame buffers (integral image, binary image, contours, scratch) are owned by [`Detector`]
//! and reused: after the first frames have grown them, a frame allocates nothing.

mod arcs;
mod candidates;
mod confirm;
mod contours;
mod cross;
mod ellipse;
mod lines;
mod localizer;
mod spokes;
mod thinning;
mod threshold;

pub use contours::{Contour, Contours};
pub use ellipse::{fit_ellipse, Ellipse, EllipseFit, Normaliser};
pub use lines::{hough_lines, Line, View};
pub use localizer::{localize, localize_with, pad_detection, Localization, LocalizerConfig};
pub use thinning::guo_hall;
pub use threshold::{adaptive_threshold, box_size_px, integral_image};

use crate::{FisheyeCamera, UndistortionTable};
use candidates::{Candidate, CandidateScratch, Verifier};
use confirm::{first_confirmed, Frame};
use cross::Scratch;
use image::GrayImage;
use lines::Lens;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Geometry of the landing pattern (MBZIRC 2017), metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PatternGeometry {
    /// Side of the white square (including its black border), m.
    pub square_side_m: f64,
    /// Outer diameter of the black ring, m.
    pub ring_outer_diameter_m: f64,
    /// Width of the ring, m.
    pub ring_width_m: f64,
    /// Width of the cross's bars, m.
    pub bar_width_m: f64,
    /// Tip-to-tip length of each bar of the cross, m.
    pub cross_length_m: f64,
}

impl Default for PatternGeometry {
    fn default() -> Self {
        PatternGeometry {
            square_side_m: 1.5,
            ring_outer_diameter_m: 1.0,
            ring_width_m: 0.1,
            bar_width_m: 0.1,
            cross_length_m: 0.76,
        }
    }
}

/// Detector parameters; [`Default`] holds the paper's values where it gives them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DetectorConfig {
    /// Pattern geometry.
    pub pattern: PatternGeometry,
    /// Smallest threshold box, px (§4: 5).
    pub min_box_px: usize,
    /// Largest threshold box, px (§4: 21).
    pub max_box_px: usize,
    /// Box used when no height is given, px.
    pub default_box_px: usize,
    /// A pixel is dark when it is this many grey levels below its box mean.
    pub threshold_offset: u8,
    /// Contours with fewer points are not fitted.
    pub min_contour_points: usize,
    /// Smallest ring semi-minor axis, px.
    pub min_semi_minor_px: f64,
    /// Smallest minor/major axis ratio of a ring.
    pub min_axis_ratio: f64,
    /// Largest ellipse-fit RMS residual: `max_fit_rms_px + max_fit_rms_rel · semi-minor`.
    pub max_fit_rms_px: f64,
    /// Relative part of the residual bound.
    pub max_fit_rms_rel: f64,
    /// Ring candidates tried per frame (highest contrast first).
    pub max_candidates: usize,
    /// Verification: smallest (min(inside, outside) − ring band) / max(inside, outside) of a ring
    /// candidate's median grey levels.
    pub min_ring_contrast: f64,
    /// Verification: smallest min(inside, outside) − ring band, grey levels.
    pub min_ring_contrast_dn: f64,
    /// Arc search: contours with fewer points are not searched.
    pub arc_min_points: usize,
    /// Arc search: contours searched per frame at most (longest first).
    pub max_arc_contours: usize,
    /// Arc search: a point is an inlier within this distance of the ellipse, px.
    pub arc_inlier_px: f64,
    /// Arc search: the inliers must cover this much of the ellipse, degrees.
    pub arc_min_coverage_deg: f64,
    /// Minor axis (full length, px) below which the small regime is used (§4: 30).
    pub small_max_minor_px: f64,
    /// Minor axis (full length, px) above which the large regime is used (§4: 150).
    pub large_min_minor_px: f64,
    /// Small regime: background inside this normalised ring radius is searched for the 4 areas.
    pub small_mask_radius: f64,
    /// Small regime: below this minor axis (px) the four areas are also sought without the closing.
    pub small_no_closing_below_px: f64,
    /// Small regime: smallest area counted, px.
    pub small_min_area_px: usize,
    /// Small regime: largest ratio of the biggest to the smallest of the four areas.
    pub small_max_area_ratio: f64,
    /// Medium/large regimes: the cross is searched inside this normalised ring radius.
    pub cross_mask_radius: f64,
    /// Medium regime: each line needs this fraction of the expected bar length in skeleton pixels.
    pub medium_min_line_fraction: f64,
    /// Smallest angle between the two bars (image), degrees.
    pub min_cross_angle_deg: f64,
    /// The crossing must lie within this fraction of the semi-minor axis of the ellipse centre.
    pub centre_tolerance: f64,
    /// Large regime: two borders are parallel within this angle, degrees.
    pub parallel_tolerance_deg: f64,
    /// Large regime: borders at least this many bar widths long.
    pub large_min_length_to_width: f64,
    /// Large regime: largest ratio of the two bars' widths.
    pub large_max_width_ratio: f64,
    /// Large regime: a confirmation with a ring below this confidence yields to a more confident
    /// ring-less one.
    pub large_min_confidence: f64,
    /// Ring-less large regime: contours with fewer points are not tried as the cross.
    pub ringless_min_points: usize,
    /// Ring-less large regime: visible ring arc needed, degrees.
    pub ringless_min_arc_deg: f64,
    /// Ring-less large regime: tried only when the ring expected from the height is wider than
    /// this at the image centre, px (or without a height).
    pub ringless_min_expected_ring_px: f64,
}

impl Default for DetectorConfig {
    fn default() -> Self {
        DetectorConfig {
            pattern: PatternGeometry::default(),
            min_box_px: 5,
            max_box_px: 21,
            default_box_px: 11,
            threshold_offset: 12,
            min_contour_points: 16,
            min_semi_minor_px: 4.0,
            min_axis_ratio: 0.25,
            max_fit_rms_px: 0.8,
            max_fit_rms_rel: 0.03,
            max_candidates: 8,
            min_ring_contrast: 0.2,
            min_ring_contrast_dn: 10.0,
            arc_min_points: 40,
            max_arc_contours: 16,
            arc_inlier_px: 1.2,
            arc_min_coverage_deg: 200.0,
            small_max_minor_px: 30.0,
            large_min_minor_px: 150.0,
            small_mask_radius: 0.8,
            small_no_closing_below_px: 14.0,
            small_min_area_px: 3,
            small_max_area_ratio: 2.5,
            cross_mask_radius: 0.78,
            medium_min_line_fraction: 0.4,
            min_cross_angle_deg: 30.0,
            centre_tolerance: 0.35,
            parallel_tolerance_deg: 6.0,
            large_min_length_to_width: 2.5,
            large_max_width_ratio: 1.6,
            large_min_confidence: 0.5,
            ringless_min_points: 120,
            ringless_min_arc_deg: 60.0,
            ringless_min_expected_ring_px: 120.0,
        }
    }
}

impl DetectorConfig {
    /// Reject inconsistent values.
    pub fn validate(&self) -> Result<(), DetectorError> {
        let bad = |key: &str, reason: &str| {
            Err(DetectorError::Config {
                key: key.to_string(),
                reason: reason.to_string(),
            })
        };
        let g = &self.pattern;
        for (k, v) in [
            ("pattern.square_side_m", g.square_side_m),
            ("pattern.ring_outer_diameter_m", g.ring_outer_diameter_m),
            ("pattern.ring_width_m", g.ring_width_m),
            ("pattern.bar_width_m", g.bar_width_m),
            ("pattern.cross_length_m", g.cross_length_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(k, "must be finite and > 0");
            }
        }
        if 2.0 * g.ring_width_m >= g.ring_outer_diameter_m {
            return bad(
                "pattern.ring_width_m",
                "must be less than half of pattern.ring_outer_diameter_m",
            );
        }
        if self.min_box_px < 3 || self.min_box_px > self.max_box_px || self.max_box_px > 255 {
            return bad("min_box_px", "need 3 <= min_box_px <= max_box_px <= 255");
        }
        if !(self.small_max_minor_px > 0.0 && self.small_max_minor_px < self.large_min_minor_px) {
            return bad("small_max_minor_px", "need 0 < small < large_min_minor_px");
        }
        for (k, v) in [
            ("min_axis_ratio", self.min_axis_ratio),
            ("small_mask_radius", self.small_mask_radius),
            ("cross_mask_radius", self.cross_mask_radius),
            ("centre_tolerance", self.centre_tolerance),
        ] {
            if !(v > 0.0 && v <= 1.0) {
                return bad(k, "must be in (0, 1]");
            }
        }
        if self.min_contour_points < 6 {
            return bad("min_contour_points", "must be >= 6");
        }
        Ok(())
    }
}

/// Errors of the detector.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DetectorError {
    /// The frame does not match the detector's size.
    #[error("image has {got} bytes, expected {width} x {height} = {}", width * height)]
    WrongSize {
        /// Bytes received.
        got: usize,
        /// Detector width, px.
        width: usize,
        /// Detector height, px.
        height: usize,
    },
    /// The detector cannot be built for this size.
    #[error("image size {width} x {height} not supported (each side 16..=8192)")]
    BadDimensions {
        /// Width, px.
        width: u32,
        /// Height, px.
        height: u32,
    },
    /// A configuration value is unusable.
    #[error("{key}: {reason}")]
    Config {
        /// The key.
        key: String,
        /// What is wrong.
        reason: String,
    },
}

/// Which confirmation confirmed the pattern (by the ring's minor axis).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Regime {
    /// Minor axis < 30 px: closing + four closed areas.
    Small,
    /// 30–150 px: Guo–Hall thinning, two longest lines.
    Medium,
    /// > 150 px: two pairs of parallel cross borders.
    Large,
}

/// A confirmed landing pattern.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// Pattern centre, pixels (the cross's crossing in the medium/large regimes, the ring's
    /// ellipse centre in the small regime).
    pub centre_px: [f64; 2],
    /// The ring's outer ellipse (estimated from the bar width when the ring is not fitted).
    pub ellipse: Ellipse,
    /// The confirming regime.
    pub regime: Regime,
    /// Confidence in [0, 1] (heuristic: agreement of the confirmation's measurements).
    pub confidence: f64,
}

/// One ring candidate the last frame tried, for diagnosing misses ([`Detector::last_attempts`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attempt {
    /// The candidate's outer ellipse.
    pub ellipse: Ellipse,
    /// Whether a concentric hole (the ring's inside) was fitted.
    pub has_hole: bool,
    /// The regime its minor axis selected.
    pub regime: Regime,
    /// Whether the regime's cross confirmation accepted it.
    pub confirmed: bool,
}

/// The detector: owns every per-frame buffer (built once by [`Detector::new`]).
#[derive(Debug)]
pub struct Detector {
    cfg: DetectorConfig,
    width: usize,
    height: usize,
    integral: Vec<u32>,
    binary: GrayImage,
    scratch: Scratch,
    candidate_scratch: CandidateScratch,
    candidates: Vec<Candidate>,
    contours: Contours,
    attempts: Vec<Attempt>,
    /// The unit ray of every pixel of the camera last used.
    rays: Option<(FisheyeCamera, UndistortionTable)>,
    last_box_px: usize,
}

impl Detector {
    /// A detector for `width × height` frames.
    pub fn new(cfg: &DetectorConfig, width: u32, height: u32) -> Result<Self, DetectorError> {
        cfg.validate()?;
        if !(16..=8192).contains(&width) || !(16..=8192).contains(&height) {
            return Err(DetectorError::BadDimensions { width, height });
        }
        let (w, h) = (width as usize, height as usize);
        Ok(Detector {
            cfg: *cfg,
            width: w,
            height: h,
            integral: vec![0; (w + 1) * (h + 1)],
            binary: GrayImage::new(width, height),
            scratch: Scratch::default(),
            candidate_scratch: CandidateScratch::default(),
            candidates: Vec::with_capacity(64),
            attempts: Vec::with_capacity(cfg.max_candidates),
            contours: Contours::default(),
            rays: None,
            last_box_px: cfg.default_box_px,
        })
    }

    /// Precompute the per-pixel rays of `camera` (done by the first frame otherwise, and again
    /// only when the camera changes): call at start-up to keep the first frame as fast as the rest.
    pub fn prepare(&mut self, camera: &FisheyeCamera) -> Result<(), DetectorError> {
        if self.rays.as_ref().is_none_or(|(c, _)| c != camera) {
            let table = UndistortionTable::new(camera, 1).map_err(|e| DetectorError::Config {
                key: "camera".to_string(),
                reason: e.to_string(),
            })?;
            self.rays = Some((*camera, table));
        }
        Ok(())
    }

    /// The configuration.
    pub fn config(&self) -> &DetectorConfig {
        &self.cfg
    }

    /// Threshold box used for the last frame, px.
    pub fn last_box_px(&self) -> usize {
        self.last_box_px
    }

    /// The ring candidates the last frame tried, in order, with their outcome.
    pub fn last_attempts(&self) -> &[Attempt] {
        &self.attempts
    }

    /// The binary image of the last frame (255 = dark), row-major.
    pub fn last_binary(&self) -> &[u8] {
        self.binary.as_raw()
    }

    /// Expected width (px) of the white square seen from `height_above_pad_m` near the image
    /// centre, through the camera model.
    pub fn expected_square_px(
        &self,
        height_above_pad_m: f64,
        camera: &FisheyeCamera,
    ) -> Option<f64> {
        expected_span_px(camera, height_above_pad_m, self.cfg.pattern.square_side_m)
    }

    /// Detect the pattern; `None` if absent or if the frame is unusable (see [`Self::try_detect`]).
    pub fn detect(
        &mut self,
        image: &[u8],
        height_above_pad_m: Option<f64>,
        camera: &FisheyeCamera,
    ) -> Option<Detection> {
        self.try_detect(image, height_above_pad_m, camera)
            .ok()
            .flatten()
    }

    /// Detect the pattern; an error for a frame of the wrong size.
    pub fn try_detect(
        &mut self,
        image: &[u8],
        height_above_pad_m: Option<f64>,
        camera: &FisheyeCamera,
    ) -> Result<Option<Detection>, DetectorError> {
        let (w, h) = (self.width, self.height);
        if image.len() != w * h {
            return Err(DetectorError::WrongSize {
                got: image.len(),
                width: w,
                height: h,
            });
        }
        let height = height_above_pad_m.filter(|v| v.is_finite() && *v > 0.05);
        let square_px = height.and_then(|z| self.expected_square_px(z, camera));
        // §4: box = 2·(w/12) + 1 clamped to [5, 21].
        let box_px = match square_px {
            Some(sq) => box_size_px(sq, self.cfg.min_box_px, self.cfg.max_box_px),
            None => {
                self.cfg
                    .default_box_px
                    .clamp(self.cfg.min_box_px, self.cfg.max_box_px)
                    | 1
            }
        };
        self.last_box_px = box_px;
        integral_image(image, w, h, &mut self.integral);
        adaptive_threshold(
            image,
            w,
            h,
            &self.integral,
            box_px,
            self.cfg.threshold_offset,
            &mut self.binary,
        );
        self.prepare(camera)?;
        self.contours.trace(self.binary.as_raw(), w, h);
        let contours = &self.contours;
        let Some((_, rays)) = self.rays.as_ref() else {
            return Ok(None);
        };
        let lens = Lens { camera, rays };
        let cfg = &self.cfg;
        let expected_ring_px =
            height.and_then(|z| expected_span_px(camera, z, cfg.pattern.ring_outer_diameter_m));
        let g = &cfg.pattern;
        let verifier = Verifier {
            gray: image,
            width: w,
            height: h,
            inner_ratio: (g.ring_outer_diameter_m - 2.0 * g.ring_width_m) / g.ring_outer_diameter_m,
            outside_radius: 0.5 * (1.0 + g.square_side_m / g.ring_outer_diameter_m),
            min_contrast: cfg.min_ring_contrast,
            min_contrast_dn: cfg.min_ring_contrast_dn,
        };
        let frame = Frame {
            bin: self.binary.as_raw(),
            gray: image,
            width: w,
            height: h,
            contours,
            lens,
            cfg,
        };
        // Whole contours first; the arc search (costlier) only if none of them is the pattern.
        let mut weak_large: Option<Detection> = None;
        self.attempts.clear();
        let cs = &mut self.candidate_scratch;
        for arcs in [false, true] {
            let collect = if arcs {
                candidates::collect_arcs
            } else {
                candidates::collect_whole
            };
            let from = if arcs { self.candidates.len() } else { 0 };
            collect(
                contours,
                &verifier,
                cfg,
                expected_ring_px,
                cs,
                &mut self.candidates,
            );
            let found = first_confirmed(
                &frame,
                &self.candidates[from..],
                &mut self.scratch,
                &mut self.attempts,
                &mut weak_large,
            );
            if found.is_some() {
                return Ok(found);
            }
        }
        let lens = frame.lens;
        // Ring clipped or not fitted (Fig. 7b): only where the large regime is plausible.
        let plausible = expected_ring_px.is_none_or(|d| d > cfg.ringless_min_expected_ring_px);
        if plausible {
            let expected_bar = height.and_then(|z| {
                let k = camera.intrinsics();
                Some(k.fx * cfg.pattern.bar_width_m / z).filter(|v| v.is_finite())
            });
            if let Some((c, sep)) = cross::find_large_without_ring(
                contours,
                w,
                h,
                &lens,
                expected_bar,
                cfg,
                &mut self.scratch,
            ) {
                let r = 0.5 * cfg.pattern.ring_outer_diameter_m / cfg.pattern.bar_width_m * sep;
                if weak_large.is_none_or(|d| d.confidence < c.confidence) {
                    return Ok(Some(Detection {
                        centre_px: c.centre,
                        ellipse: Ellipse {
                            centre: c.centre,
                            semi_axes: [r, r],
                            angle: 0.0,
                        },
                        regime: Regime::Large,
                        confidence: c.confidence,
                    }));
                }
            }
        }
        Ok(weak_large)
    }
}

/// Image span (px) of a segment of length `len_m` centred on the optical axis at distance `z_m`.
fn expected_span_px(camera: &FisheyeCamera, z_m: f64, len_m: f64) -> Option<f64> {
    if !(z_m.is_finite() && z_m > 0.0) {
        return None;
    }
    let a = camera.project(&Vector3::new(0.5 * len_m, 0.0, z_m))?;
    let b = camera.project(&Vector3::new(-0.5 * len_m, 0.0, z_m))?;
    Some((a[0] - b[0]).abs()).filter(|v| v.is_finite())
}
