//! The detector's configuration (`vision.detector` in a scenario) and its errors.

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

impl PatternGeometry {
    /// The ring's inner over its outer diameter.
    pub fn ring_inner_ratio(&self) -> f64 {
        (self.ring_outer_diameter_m - 2.0 * self.ring_width_m) / self.ring_outer_diameter_m
    }

    /// The square's side over the ring's outer diameter.
    pub fn square_per_ring(&self) -> f64 {
        self.square_side_m / self.ring_outer_diameter_m
    }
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
    /// Pattern geometry. Not a configuration key: a stack states the pattern once, in its `[pad]`
    /// table (what it believes about the pad), and builds the detector from it.
    #[serde(skip)]
    pub pattern: PatternGeometry,
    /// Smallest threshold box, px (§4: 5).
    pub min_box_px: usize,
    /// Largest threshold box, px (§4: 21).
    pub max_box_px: usize,
    /// Box used when no height is given, px.
    pub default_box_px: usize,
    /// Below this height above the pad (m), a frame in which the height's box finds nothing is
    /// thresholded again with the boxes of 2 and 4 times the height (0: never): the pattern far
    /// off the axis near the image border is squeezed several times smaller than on the axis.
    pub retry_smaller_boxes_below_m: f64,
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
    /// The crossing must lie within this fraction of the semi-minor axis of the ellipse centre
    /// (of the mean semi-axis when the ellipse reaches beyond the image border).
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
            retry_smaller_boxes_below_m: 2.5,
            threshold_offset: 12,
            min_contour_points: 16,
            min_semi_minor_px: 3.0,
            min_axis_ratio: 0.2,
            max_fit_rms_px: 0.8,
            max_fit_rms_rel: 0.03,
            max_candidates: 8,
            min_ring_contrast: 0.08,
            min_ring_contrast_dn: 20.0,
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

/// The largest side of the landing pattern's square the detector takes, m.
pub const MAX_PATTERN_SIZE_M: f64 = 20.0;

impl DetectorConfig {
    /// Reject inconsistent values: the first of [`DetectorConfig::problems`].
    pub fn validate(&self) -> Result<(), DetectorError> {
        match self.problems().into_iter().next() {
            None => Ok(()),
            Some((key, reason)) => Err(DetectorError::Config { key, reason }),
        }
    }

    /// Every unusable value as (key, what is wrong): every number finite and in its range (the
    /// sizes bound the detector's memory and work per frame), the pattern's proportions
    /// consistent.
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out: Vec<(String, String)> = Vec::new();
        let mut range = |key: &str, v: f64, lo: f64, hi: f64, lo_open: bool| {
            let above = if lo_open { v > lo } else { v >= lo };
            if !(v.is_finite() && above && v <= hi) {
                let open = if lo_open { "(" } else { "[" };
                out.push((
                    key.to_string(),
                    format!("must be in {open}{lo}, {hi}], got {v}"),
                ));
            }
        };
        let g = &self.pattern;
        for (k, v) in [
            ("pattern.square_side_m", g.square_side_m),
            ("pattern.ring_outer_diameter_m", g.ring_outer_diameter_m),
            ("pattern.ring_width_m", g.ring_width_m),
            ("pattern.bar_width_m", g.bar_width_m),
            ("pattern.cross_length_m", g.cross_length_m),
        ] {
            range(k, v, 0.0, MAX_PATTERN_SIZE_M, true);
        }
        let usize_f = |v: usize| v as f64;
        for (k, v, lo, hi) in [
            ("min_box_px", usize_f(self.min_box_px), 3.0, 255.0),
            ("max_box_px", usize_f(self.max_box_px), 3.0, 255.0),
            ("default_box_px", usize_f(self.default_box_px), 3.0, 255.0),
            (
                "min_contour_points",
                usize_f(self.min_contour_points),
                6.0,
                100_000.0,
            ),
            ("max_candidates", usize_f(self.max_candidates), 1.0, 4096.0),
            (
                "arc_min_points",
                usize_f(self.arc_min_points),
                6.0,
                100_000.0,
            ),
            (
                "max_arc_contours",
                usize_f(self.max_arc_contours),
                0.0,
                4096.0,
            ),
            (
                "small_min_area_px",
                usize_f(self.small_min_area_px),
                1.0,
                67_108_864.0,
            ),
            (
                "ringless_min_points",
                usize_f(self.ringless_min_points),
                6.0,
                1_000_000.0,
            ),
        ] {
            range(k, v, lo, hi, false);
        }
        for (k, v, lo, hi, open) in [
            (
                "min_semi_minor_px",
                self.min_semi_minor_px,
                0.0,
                10_000.0,
                false,
            ),
            ("min_axis_ratio", self.min_axis_ratio, 0.0, 1.0, true),
            (
                "retry_smaller_boxes_below_m",
                self.retry_smaller_boxes_below_m,
                0.0,
                1000.0,
                false,
            ),
            ("max_fit_rms_px", self.max_fit_rms_px, 0.0, 1000.0, false),
            ("max_fit_rms_rel", self.max_fit_rms_rel, 0.0, 10.0, false),
            ("min_ring_contrast", self.min_ring_contrast, 0.0, 1.0, false),
            (
                "min_ring_contrast_dn",
                self.min_ring_contrast_dn,
                0.0,
                255.0,
                false,
            ),
            ("arc_inlier_px", self.arc_inlier_px, 0.0, 1000.0, true),
            (
                "arc_min_coverage_deg",
                self.arc_min_coverage_deg,
                0.0,
                360.0,
                true,
            ),
            (
                "small_max_minor_px",
                self.small_max_minor_px,
                0.0,
                100_000.0,
                true,
            ),
            (
                "large_min_minor_px",
                self.large_min_minor_px,
                0.0,
                100_000.0,
                true,
            ),
            ("small_mask_radius", self.small_mask_radius, 0.0, 1.0, true),
            (
                "small_no_closing_below_px",
                self.small_no_closing_below_px,
                0.0,
                100_000.0,
                false,
            ),
            (
                "small_max_area_ratio",
                self.small_max_area_ratio,
                1.0,
                1e6,
                false,
            ),
            ("cross_mask_radius", self.cross_mask_radius, 0.0, 1.0, true),
            (
                "medium_min_line_fraction",
                self.medium_min_line_fraction,
                0.0,
                1.0,
                false,
            ),
            (
                "min_cross_angle_deg",
                self.min_cross_angle_deg,
                0.0,
                90.0,
                false,
            ),
            ("centre_tolerance", self.centre_tolerance, 0.0, 1.0, true),
            (
                "parallel_tolerance_deg",
                self.parallel_tolerance_deg,
                0.0,
                90.0,
                false,
            ),
            (
                "large_min_length_to_width",
                self.large_min_length_to_width,
                0.0,
                1000.0,
                false,
            ),
            (
                "large_max_width_ratio",
                self.large_max_width_ratio,
                1.0,
                1000.0,
                false,
            ),
            (
                "large_min_confidence",
                self.large_min_confidence,
                0.0,
                1.0,
                false,
            ),
            (
                "ringless_min_arc_deg",
                self.ringless_min_arc_deg,
                0.0,
                360.0,
                false,
            ),
            (
                "ringless_min_expected_ring_px",
                self.ringless_min_expected_ring_px,
                0.0,
                100_000.0,
                false,
            ),
        ] {
            range(k, v, lo, hi, open);
        }
        if 2.0 * g.ring_width_m >= g.ring_outer_diameter_m {
            out.push((
                "pattern.ring_width_m".to_string(),
                "must be less than half of pattern.ring_outer_diameter_m".to_string(),
            ));
        }
        if self.min_box_px > self.max_box_px {
            out.push((
                "min_box_px".to_string(),
                format!(
                    "need min_box_px <= max_box_px, got {} > {}",
                    self.min_box_px, self.max_box_px
                ),
            ));
        }
        if self.small_max_minor_px >= self.large_min_minor_px {
            out.push((
                "small_max_minor_px".to_string(),
                format!(
                    "need small_max_minor_px < large_min_minor_px, got {} >= {}",
                    self.small_max_minor_px, self.large_min_minor_px
                ),
            ));
        }
        out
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
