//! Landing-pattern detector (paper §4).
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
//! and reused. [`Detector::new`] reserves them for the frame size (the regions and stacks of the
//! confirmation stages for a whole frame; contours, fits and candidates for busy frames of many
//! thousand borders), so a frame allocates nothing; only a frame busier than that grows a buffer,
//! once.

mod arcs;
mod candidates;
mod config;
mod confirm;
mod contours;
mod cross;
mod edge;
mod ellipse;
mod lines;
mod localizer;
mod spokes;
mod thinning;
mod threshold;

pub use config::{DetectorConfig, DetectorError, PatternGeometry, MAX_PATTERN_SIZE_M};
pub use contours::{Contour, Contours};
pub use ellipse::{fit_ellipse, Ellipse, EllipseFit, Normaliser};
pub use lines::{hough_lines, Line, View};
pub use localizer::{
    localize, localize_with, on_pad_plane, pad_detection, Localization, LocalizerConfig, OnPlane,
};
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

/// The heights (as multiples of the true one) whose threshold boxes a miss low over the pad is
/// retried with (`DetectorConfig::retry_smaller_boxes_below_m`).
const RETRY_HEIGHT_FACTORS: [f64; 2] = [2.0, 4.0];

/// How far a frame's best candidate got, for a miss: `no_ring_candidate`, `ring_without_hole`
/// (an ellipse without the ring's inner edge) or `cross_not_confirmed`.
pub fn last_stage(attempts: &[Attempt]) -> &'static str {
    if attempts.is_empty() {
        "no_ring_candidate"
    } else if attempts.iter().any(|a| a.has_hole) {
        "cross_not_confirmed"
    } else {
        "ring_without_hole"
    }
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
            scratch: Scratch::for_frame(w, h),
            candidate_scratch: CandidateScratch::for_frame(w, h),
            candidates: Vec::with_capacity(256),
            attempts: Vec::with_capacity(cfg.max_candidates.max(64)),
            contours: Contours::for_frame(w, h),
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
        let found = self.detect_in_passes(image, height_above_pad_m, camera)?;
        Ok(self.with_refined_edge(image, found))
    }

    /// The threshold passes of one frame (the height's box, then the retries), before the ring's
    /// edge is refined.
    fn detect_in_passes(
        &mut self,
        image: &[u8],
        height_above_pad_m: Option<f64>,
        camera: &FisheyeCamera,
    ) -> Result<Option<Detection>, DetectorError> {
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
        let first = self.detect_with_box(image, box_px, height, camera)?;
        if let Some(z) = height {
            if first.is_none() && z < self.cfg.retry_smaller_boxes_below_m {
                // Low over the pad the pattern is often at the image border, far off the axis,
                // where the fisheye squeezes it to a quarter of its size on the axis: the box
                // the height asks for merges its white gaps. The boxes of 2 and 4 times the
                // height, each tried if more than 2 px smaller than the last.
                let mut last = box_px;
                for k in RETRY_HEIGHT_FACTORS {
                    let Some(sq) = self.expected_square_px(z * k, camera) else {
                        continue;
                    };
                    let b = box_size_px(sq, self.cfg.min_box_px, self.cfg.max_box_px);
                    if b + 2 > last {
                        continue;
                    }
                    last = b;
                    if let Some(d) = self.detect_with_box(image, b, height, camera)? {
                        return Ok(Some(d));
                    }
                }
            }
            return Ok(first);
        }
        // No height: the default box leaves the X's bars hollow on a large ring. A second pass
        // with the box the ring's apparent size asks for (the found ring's, or on a miss the
        // largest ring candidate tried), kept when it finds the pattern.
        let g = &self.cfg.pattern;
        let square_per_ring = g.square_per_ring();
        let ring_px = first
            .as_ref()
            .map(|d| 2.0 * d.ellipse.semi_axes[0])
            .or_else(|| {
                self.attempts
                    .iter()
                    .filter(|a| a.has_hole)
                    .map(|a| 2.0 * a.ellipse.semi_axes[0])
                    .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))
            });
        let Some(ring_px) = ring_px else {
            return Ok(first);
        };
        let wanted = box_size_px(
            ring_px * square_per_ring,
            self.cfg.min_box_px,
            self.cfg.max_box_px,
        );
        if wanted <= box_px + 2 {
            return Ok(first);
        }
        // (A miss then leaves the second pass's attempts and box for diagnosis.)
        let second = self.detect_with_box(image, wanted, None, camera)?;
        Ok(second.or(first))
    }

    /// `found` with its ring's outer ellipse refined onto the grey image's edge
    /// ([`edge::refine_outer_edge`]) where that succeeds.
    fn with_refined_edge(&self, image: &[u8], found: Option<Detection>) -> Option<Detection> {
        let mut d = found?;
        let g = &self.cfg.pattern;
        let layout = edge::RingLayout {
            inner_ratio: g.ring_inner_ratio(),
            square_ratio: g.square_per_ring(),
        };
        if let Some(e) = edge::refine_outer_edge(
            image,
            self.width,
            self.height,
            &d.ellipse,
            layout,
            self.cfg.min_ring_contrast_dn,
        ) {
            d.ellipse = e;
        }
        Some(d)
    }

    /// One pass of the detector with the threshold box `box_px`.
    fn detect_with_box(
        &mut self,
        image: &[u8],
        box_px: usize,
        height: Option<f64>,
        camera: &FisheyeCamera,
    ) -> Result<Option<Detection>, DetectorError> {
        let (w, h) = (self.width, self.height);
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
            inner_ratio: g.ring_inner_ratio(),
            outside_radius: 0.5 * (1.0 + g.square_per_ring()),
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
            expected_ring_px,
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
                    let ring = ring_around(&self.attempts, c.centre, r, cfg.centre_tolerance);
                    return Ok(Some(Detection {
                        centre_px: c.centre,
                        ellipse: ring.unwrap_or(Ellipse {
                            centre: c.centre,
                            semi_axes: [r, r],
                            angle: 0.0,
                        }),
                        regime: Regime::Large,
                        confidence: c.confidence,
                    }));
                }
            }
        }
        Ok(weak_large)
    }
}

/// The ring candidate a cross found without one lies in: the tried candidate whose ellipse holds
/// `crossing` nearest its centre (normalised radius ≤ `tolerance`) and whose semi-major axis is
/// 0.6–1.6 × `radius_px` (the ring's radius from the bar width). A ring cut by the border, or one
/// whose crossing lies off its ellipse's centre under strong perspective, fails its own regime's
/// confirmation yet describes the ring better than a circle around the crossing.
fn ring_around(
    attempts: &[Attempt],
    crossing: [f64; 2],
    radius_px: f64,
    tolerance: f64,
) -> Option<Ellipse> {
    attempts
        .iter()
        .map(|a| (a.ellipse.normalized_radius(crossing), a.ellipse))
        .filter(|(nr, e)| {
            *nr <= tolerance && (0.6..=1.6).contains(&(e.semi_axes[0] / radius_px.max(1e-9)))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, e)| e)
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
