//! `alight eval vision`: the landing-pattern detector (§4) and localizer on rendered frames with
//! ground truth.
//!
//! Each frame (seeded) draws: the camera's height above the pad in [1, 12] m; the pad anywhere in
//! the field of view (off-nadir angle up to 70°, any azimuth); roll and pitch up to 30° in total
//! tilt; one of the five ground kinds; an exposure gain in [0.6, 1.4]; random ground distractors
//! (white squares, circles, crosses) in a third of the frames; and in 15 % of the frames no car at
//! all. Every third frame (by index, so the draws above are those of a scene without them) adds
//! the shadows of arena structures: per renderer (seeded), two near-parallel beams 2.5–6 m up
//! across the area around the origin and a pole near it, whose shadows cross the pad in a share
//! of those frames. A detection is correct when its centre lies within max(4 px, 0.2 × the ring's
//! apparent diameter) of the true projection; any other detection is a false positive. Full view:
//! the whole white square inside the image; partial: part of it with the pattern's centre in the
//! image; partial with the centre outside is reported apart (only a part of the ring and the
//! cross can be seen, none of it when the visible part is a corner of the square; a detection
//! there is correct, not a false positive, if it places the centre right). The full-view recall target
//! ("1.5 m to 10 m") is read as the camera's range to the pad; the recall over heights 1.5–10 m
//! at any range is reported beside it.
//!
//! A quarter of the frames (drawn from a stream of their own, so the scenes are those of the
//! eval without blur) are blurred as a moving camera's exposure blurs them: a translation of
//! 2–12 px in any direction (`image_blur`; with this camera's 233 px focal length, near the nadir
//! at 4 m and 10 m/s relative, a 5 ms exposure moves the pad about 3 px and a 20 ms one 12 px). Their recall, whole pattern in view, is `by_blur_px`; they
//! count in the false positives and nowhere else (every other figure is over the sharp frames).

use crate::eval_images::{minor_bin, BINS, VIEWS};
use alight_msgs::{CarState, Quat, Time, UavState, Vec3};
use alight_render::{ArenaStructure, GroundKind, RenderConfig, RenderError, Renderer};
use alight_sim::rng::{stream, Stream};
use alight_vision::detector::{localize, Attempt, Detector, DetectorConfig};
use alight_vision::{CameraMount, FisheyeCamera};
use rand::Rng;
use serde::Serialize;
use std::time::Instant;

/// The figures of `alight eval vision`. Field names are an interface.
#[derive(Debug, Clone, Serialize)]
pub struct VisionReport {
    /// Frames rendered.
    pub frames: u64,
    /// Recall with the whole pattern in view at 1.5–10 m from the camera (range, not height: a
    /// pad 70° off the nadir seen from 10 m up is 29 m away, its ring ~10 px across).
    pub recall_full_view: Option<f64>,
    /// Recall with the whole pattern in view and the camera 1.5–10 m above the pad, at any
    /// range (the stricter reading; the far, grazing views fail).
    pub recall_full_view_by_height: Option<f64>,
    /// Recall with the pattern partly in view (its centre in the image) below 2 m.
    pub recall_partial_view: Option<f64>,
    /// Frames counted in `recall_partial_view`.
    pub partial_view_frames: u64,
    /// Recall with the pattern partly in view below 2 m and its centre outside the image.
    pub recall_partial_view_centre_outside: Option<f64>,
    /// Frames counted in `recall_partial_view_centre_outside`.
    pub partial_view_centre_outside_frames: u64,
    /// Frames counted in `recall_full_view` with an arena structure's shadow on the pattern's
    /// white square (any part of it).
    pub structure_shadow_frames: u64,
    /// `recall_full_view` over those frames.
    pub recall_full_view_structure_shadow: Option<f64>,
    /// Wrong detections per 1000 frames (distractor frames and empty frames included).
    pub false_positives_per_1000_frames: f64,
    /// Localization error over range.
    pub localization_error_rel: Quantiles,
    /// The detected ring's minor axis over the true one, minus 1 (correct detections, whole
    /// pattern in view): median (its bias) and the 95th percentile of its magnitude.
    pub ring_minor_axis_error_rel: Quantiles,
    /// Recall and error by height band.
    pub by_height: Vec<HeightBand>,
    /// Recall and error by range band (camera to pad).
    pub by_range: Vec<HeightBand>,
    /// Error of the detected centre in pixels (correct detections, whole pattern in view): what the
    /// camera stand-in's pixel noise models.
    pub centre_error_px: CentreError,
    /// Recall by the ring's minor axis (px; bins 0–8, 8–15, 15–30, 30–60, ≥ 60), whole pattern in
    /// view at any range: the classes `alight eval images` reports for outside sets.
    pub by_minor_axis_px: Vec<ViewClass>,
    /// Recall by view class at any height: `full`, `cut_centre_in` (part of the square cut off,
    /// the pattern's centre in the image), `cut_centre_out`.
    pub by_view: Vec<ViewClass>,
    /// The `cut_centre_in` class by the ring's minor axis (the bins of `by_minor_axis_px`): a
    /// ring too small to be found whole is not found cut either.
    pub cut_centre_in_by_minor_axis_px: Vec<ViewClass>,
    /// Recall by the motion blur's length (px; `none`, `2-6`, `6-12`), whole pattern in view at
    /// any range. Blurred frames count here and in the false positives only.
    pub by_blur_px: Vec<ViewClass>,
    /// Detector time per frame on this machine, ms (wall clock, one thread).
    pub detect_time_ms: TimeQuantiles,
    /// Renderer time per frame, ms.
    pub render_time_ms: TimeQuantiles,
}

/// Recall over one class of frames.
#[derive(Debug, Clone, Serialize)]
pub struct ViewClass {
    /// The class.
    pub class: String,
    /// Frames in it.
    pub frames: u64,
    /// Correct detections.
    pub found: u64,
    /// `found / frames`.
    pub recall: Option<f64>,
}

fn classes(names: &[&str]) -> Vec<ViewClass> {
    names
        .iter()
        .map(|n| ViewClass {
            class: (*n).to_string(),
            frames: 0,
            found: 0,
            recall: None,
        })
        .collect()
}

/// Share of the frames blurred.
const BLUR_SHARE: f64 = 0.25;

/// The classes of `by_blur_px`.
const BLUR_CLASSES: [&str; 3] = ["none", "2-6", "6-12"];

fn blur_class(blur_px: f64) -> &'static str {
    if blur_px <= 0.0 {
        "none"
    } else if blur_px < 6.0 {
        "2-6"
    } else {
        "6-12"
    }
}

fn count(classes: &mut [ViewClass], name: &str, correct: bool) {
    if let Some(c) = classes.iter_mut().find(|c| c.class == name) {
        c.frames += 1;
        c.found += u64::from(correct);
    }
}

/// Median and 95th percentile.
#[derive(Debug, Clone, Serialize)]
pub struct Quantiles {
    /// Median.
    pub median: Option<f64>,
    /// 95th percentile.
    pub p95: Option<f64>,
}

/// The detected centre's pixel error, and its RMS by the ring's apparent diameter.
#[derive(Debug, Clone, Serialize)]
pub struct CentreError {
    /// Median, px.
    pub median: Option<f64>,
    /// 95th percentile, px.
    pub p95: Option<f64>,
    /// RMS per axis (the σ of an isotropic Gaussian of the same spread) by ring-diameter band.
    pub by_ring_diameter: Vec<DiameterBand>,
    /// Least-squares line through the bands' per-axis RMS: σ = `fit_std_px` + `fit_per_diameter`
    /// · D (the stand-in's `pixel_noise_std_px`, `pixel_noise_per_diameter`).
    pub fit_std_px: Option<f64>,
    /// Slope of that line.
    pub fit_per_diameter: Option<f64>,
}

/// One ring-diameter band of [`CentreError`].
#[derive(Debug, Clone, Serialize)]
pub struct DiameterBand {
    /// Lower edge, px.
    pub from_px: f64,
    /// Upper edge, px.
    pub to_px: f64,
    /// Detections in the band.
    pub detections: u64,
    /// Mean ring diameter in the band, px.
    pub mean_diameter_px: Option<f64>,
    /// Per-axis RMS of the centre error, px.
    pub rms_per_axis_px: Option<f64>,
}

/// Median and 99th percentile of times.
#[derive(Debug, Clone, Serialize)]
pub struct TimeQuantiles {
    /// Median, ms.
    pub median: Option<f64>,
    /// 99th percentile, ms.
    pub p99: Option<f64>,
}

/// One height (or range) band.
#[derive(Debug, Clone, Serialize)]
pub struct HeightBand {
    /// Lower edge, m above the pad (or from the camera).
    pub from_m: f64,
    /// Upper edge, m.
    pub to_m: f64,
    /// Frames with the whole pattern in view.
    pub full_view_frames: u64,
    /// Recall on them.
    pub recall_full_view: Option<f64>,
    /// Median localization error over range.
    pub localization_error_rel_median: Option<f64>,
}

/// What became of one frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// The pattern was in view (wholly or partly) and detected at the right place.
    Hit,
    /// The pattern was in view and nothing was detected.
    Miss,
    /// A detection away from the pattern (or with no pattern in view).
    FalsePositive,
    /// No pattern in view, nothing detected.
    TrueNegative,
}

/// One evaluated frame: what was drawn, what the detector said and why (for finding the causes of
/// misses: `alight eval vision --misses DIR`).
#[derive(Debug, Clone)]
pub struct FrameRecord {
    /// Frame number.
    pub index: u64,
    /// Camera height above the pad, m.
    pub height_m: f64,
    /// Angle of the pad from the nadir, degrees.
    pub off_nadir_deg: f64,
    /// Camera-to-pad distance, m (NaN without a car).
    pub range_m: f64,
    /// UAV tilt, degrees.
    pub tilt_deg: f64,
    /// Ground material.
    pub ground: GroundKind,
    /// Exposure gain applied.
    pub gain: f64,
    /// Motion blur applied: its length, px (0: none).
    pub blur_px: f64,
    /// Whether random distractors were on the ground.
    pub distractors: bool,
    /// Whether arena structures cast shadows.
    pub arena_shadows: bool,
    /// Fraction of the white square in the structures' shadows.
    pub structure_shadow_fraction: f64,
    /// Fraction of the white square in the image.
    pub in_view_fraction: f64,
    /// The true centre and ring diameter, pixels.
    pub truth: Option<([f64; 2], f64)>,
    /// The true ring's minor axis (full length), pixels.
    pub ring_minor_px: Option<f64>,
    /// The detected centre, pixels.
    pub detected_px: Option<[f64; 2]>,
    /// The outcome.
    pub outcome: Outcome,
    /// The ring candidates the detector tried.
    pub attempts: Vec<Attempt>,
    /// Wall time of rendering the frame, ms (the one field that is not a function of the seed).
    pub render_ms: f64,
}

impl FrameRecord {
    /// A short diagnosis of a miss or false positive from the detector's attempts.
    pub fn diagnosis(&self) -> String {
        let near = |a: &Attempt| {
            self.truth.is_some_and(|(c, d)| {
                (a.ellipse.centre[0] - c[0]).hypot(a.ellipse.centre[1] - c[1]) <= (0.2 * d).max(4.0)
            })
        };
        match self.outcome {
            Outcome::Hit | Outcome::TrueNegative => String::new(),
            Outcome::FalsePositive => "detection away from the pattern".to_string(),
            Outcome::Miss => match self.attempts.iter().find(|a| near(a)) {
                Some(a) => format!(
                    "ring found (minor {:.0} px{}), {:?} confirmation failed",
                    a.ellipse.minor_axis_px(),
                    if a.has_hole { ", hole fitted" } else { "" },
                    a.regime
                ),
                None if self.attempts.is_empty() => "no ring candidate".to_string(),
                None => format!(
                    "no candidate at the pattern ({} tried)",
                    self.attempts.len()
                ),
            },
        }
    }
}

fn centre_error(errors: &[(f64, f64)]) -> CentreError {
    let all = sorted(errors.iter().map(|e| e.1).collect());
    let edges = [
        (0.0, 30.0),
        (30.0, 60.0),
        (60.0, 100.0),
        (100.0, 150.0),
        (150.0, 1e9),
    ];
    let by_ring_diameter: Vec<DiameterBand> = edges
        .iter()
        .map(|&(a, b)| {
            let inb: Vec<&(f64, f64)> = errors.iter().filter(|e| e.0 >= a && e.0 < b).collect();
            let n = inb.len();
            let mean = |f: &dyn Fn(&(f64, f64)) -> f64| {
                (n > 0).then(|| inb.iter().map(|e| f(e)).sum::<f64>() / n as f64)
            };
            DiameterBand {
                from_px: a,
                to_px: b,
                detections: n as u64,
                mean_diameter_px: mean(&|e| e.0),
                // |e|² = σx² + σy² for an isotropic Gaussian: per axis, divide by 2.
                rms_per_axis_px: mean(&|e| e.1 * e.1 / 2.0).map(f64::sqrt),
            }
        })
        .collect();
    // Weighted least squares of σ = a + b·D over the bands with enough detections.
    let pts: Vec<(f64, f64, f64)> = by_ring_diameter
        .iter()
        .filter(|b| b.detections >= 5)
        .filter_map(|b| Some((b.mean_diameter_px?, b.rms_per_axis_px?, b.detections as f64)))
        .collect();
    let (sw, sx, sy, sxx, sxy) = pts
        .iter()
        .fold((0.0, 0.0, 0.0, 0.0, 0.0), |acc, &(x, y, w)| {
            (
                acc.0 + w,
                acc.1 + w * x,
                acc.2 + w * y,
                acc.3 + w * x * x,
                acc.4 + w * x * y,
            )
        });
    let det = sw * sxx - sx * sx;
    let (fit_std_px, fit_per_diameter) = if pts.len() >= 2 && det.abs() > 1e-9 {
        let b = (sw * sxy - sx * sy) / det;
        (Some((sy - b * sx) / sw), Some(b))
    } else {
        (None, None)
    };
    CentreError {
        median: quantile(&all, 0.5),
        p95: quantile(&all, 0.95),
        by_ring_diameter,
        fit_std_px,
        fit_per_diameter,
    }
}

fn to_bands(edges: &[(f64, f64)], hits: Vec<(u64, u64, Vec<f64>)>) -> Vec<HeightBand> {
    edges
        .iter()
        .zip(hits)
        .map(|((a, b), (n, hit, errs))| HeightBand {
            from_m: *a,
            to_m: *b,
            full_view_frames: n,
            recall_full_view: (n > 0).then(|| hit as f64 / n as f64),
            localization_error_rel_median: quantile(&sorted(errs), 0.5),
        })
        .collect()
}

fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let pos = q * (sorted.len() - 1) as f64;
    let (i, f) = (pos.floor() as usize, pos - pos.floor());
    Some(sorted[i] + f * (sorted[(i + 1).min(sorted.len() - 1)] - sorted[i]))
}

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v
}

/// Arena structures for the renderer variant seeded `seed`: two near-parallel beams (60 m long,
/// 0.2–0.5 m wide, 0.3–0.5 m deep, 2.5–6 m up, 3–5 m apart) across the area around the origin,
/// any direction, the first within 3 m of the origin, and a 4–8 m pole within 6 m of it. The
/// sun (60° up) casts them 1.4–3.5 m aside: over the pads placed near the nadir.
fn arena_structures(seed: u64) -> Vec<ArenaStructure> {
    let mut rng = stream(seed, Stream::Render);
    let yaw: f64 = rng.random_range(0.0..180.0);
    let offset: f64 = rng.random_range(-3.0..3.0);
    let spacing: f64 = rng.random_range(3.0..5.0) * if rng.random::<bool>() { 1.0 } else { -1.0 };
    fn beam(rng: &mut impl Rng, offset: f64, yaw: f64) -> ArenaStructure {
        let (s, c) = yaw.to_radians().sin_cos();
        ArenaStructure {
            centre_m: [-s * offset, c * offset],
            size_m: [60.0, rng.random_range(0.2..0.5), rng.random_range(0.3..0.5)],
            base_m: rng.random_range(2.5..6.0),
            yaw_deg: yaw,
        }
    }
    let first = beam(&mut rng, offset, yaw);
    let tilt: f64 = rng.random_range(-10.0..10.0);
    let second = beam(&mut rng, offset + spacing, yaw + tilt);
    let (r, a): (f64, f64) = (
        6.0 * rng.random::<f64>().sqrt(),
        rng.random_range(0.0..std::f64::consts::TAU),
    );
    let pole = ArenaStructure {
        centre_m: [r * a.cos(), r * a.sin()],
        size_m: [0.3, 0.3, rng.random_range(4.0..8.0)],
        base_m: 0.0,
        yaw_deg: rng.random_range(0.0..90.0),
    };
    vec![first, second, pole]
}

/// Render and detect `frames` frames from `seed`.
pub fn evaluate_vision(frames: u64, seed: u64) -> Result<VisionReport, RenderError> {
    evaluate_vision_with(frames, seed, |_, _| {})
}

/// [`evaluate_vision`], calling `on_frame` with each frame's record and image.
pub fn evaluate_vision_with<F: FnMut(&FrameRecord, &[u8])>(
    frames: u64,
    seed: u64,
    on_frame: F,
) -> Result<VisionReport, RenderError> {
    evaluate_vision_on(frames, seed, &FisheyeCamera::default(), false, on_frame)
}

/// [`evaluate_vision_with`] through `camera` (rendered with it, detected and localized with it);
/// with `parallel_render`, each frame is rendered on rayon's pool ([`Renderer::set_parallel`]:
/// the same images, so the same report but for the render times).
pub fn evaluate_vision_on<F: FnMut(&FrameRecord, &[u8])>(
    frames: u64,
    seed: u64,
    camera: &FisheyeCamera,
    parallel_render: bool,
    mut on_frame: F,
) -> Result<VisionReport, RenderError> {
    let camera = *camera;
    let mount = CameraMount::default();
    let kinds = [
        GroundKind::Concrete,
        GroundKind::Asphalt,
        GroundKind::Sand,
        GroundKind::Grass,
        GroundKind::Snow,
    ];
    // One camera: the renderers share its per-pixel tables (Renderer::for_scene).
    let mut renderers: Vec<Renderer> = Vec::new();
    let add = |renderers: &mut Vec<Renderer>, cfg: &RenderConfig, seed: u64| {
        let r = match renderers.first() {
            Some(first) => first.for_scene(cfg, None, seed)?,
            None => Renderer::new(cfg, &camera, &mount, None, seed)?,
        };
        renderers.push(r);
        Ok::<(), RenderError>(())
    };
    for (i, kind) in kinds.iter().enumerate() {
        for with_distractors in [false, true] {
            let mut cfg = RenderConfig {
                ground: *kind,
                ..RenderConfig::default()
            };
            if with_distractors {
                cfg.distractors.random_count = 25;
                cfg.distractors.random_radius_m = 12.0;
            }
            add(&mut renderers, &cfg, seed + i as u64)?;
        }
    }
    // The same renderers (same seeds: same textures and distractors) with arena structures.
    let plain = renderers.len();
    for j in 0..plain {
        let mut cfg = renderers[j].config().clone();
        cfg.arena.structures = arena_structures(seed.wrapping_add(1000 + j as u64));
        add(&mut renderers, &cfg, seed + (j / 2) as u64)?;
    }
    for r in &mut renderers {
        r.set_parallel(parallel_render);
    }
    // One workspace for all: each frame finds it in cache, as one renderer's in a trial.
    let mut workspace = match renderers.first() {
        Some(r) => r.workspace(),
        None => return Err(RenderError::Config("no renderer".to_string())),
    };
    let mut detector = Detector::new(&DetectorConfig::default(), camera.width(), camera.height())
        .map_err(|e| RenderError::Config(e.to_string()))?;
    detector
        .prepare(&camera)
        .map_err(|e| RenderError::Config(e.to_string()))?;
    let mut rng = stream(seed, Stream::Render);
    let mut image = vec![0u8; (camera.width() * camera.height()) as usize];
    let bands = [
        (1.0, 1.5),
        (1.5, 2.0),
        (2.0, 4.0),
        (4.0, 6.0),
        (6.0, 8.0),
        (8.0, 10.0),
        (10.0, 12.0),
    ];
    let mut band_hits = vec![(0u64, 0u64, Vec::new()); bands.len()];
    let range_bands = [
        (1.0, 1.5),
        (1.5, 2.0),
        (2.0, 4.0),
        (4.0, 6.0),
        (6.0, 8.0),
        (8.0, 10.0),
        (10.0, 15.0),
        (15.0, 20.0),
        (20.0, 40.0),
    ];
    let mut range_hits = vec![(0u64, 0u64, Vec::new()); range_bands.len()];
    let (mut full_h, mut full_h_hit) = (0u64, 0u64);
    let (mut shadow_full, mut shadow_full_hit) = (0u64, 0u64);
    let (mut partial_out, mut partial_out_hit) = (0u64, 0u64);
    let (mut full, mut full_hit, mut partial, mut partial_hit, mut false_pos) =
        (0u64, 0u64, 0u64, 0u64, 0u64);
    let (mut loc_errors, mut detect_ms, mut render_ms) = (Vec::new(), Vec::new(), Vec::new());
    // (ring diameter, centre error) of correct full-view detections.
    let mut centre_errors: Vec<(f64, f64)> = Vec::new();
    let mut minor_errors: Vec<f64> = Vec::new();
    let mut by_minor = classes(&BINS);
    let mut by_view = classes(&VIEWS);
    let mut cut_in_by_minor = classes(&BINS);
    let mut by_blur = classes(&BLUR_CLASSES);
    let mut blur_rng = stream(seed, Stream::EvalBlur);
    let mut blurred = vec![0u8; image.len()];
    for k in 0..frames {
        let h: f64 = rng.random_range(1.0..12.0);
        let off: f64 = rng.random_range(0.0_f64..70.0).to_radians();
        let az: f64 = rng.random_range(0.0..std::f64::consts::TAU);
        let tilt: f64 = rng.random_range(0.0_f64..30.0).to_radians();
        let tilt_az: f64 = rng.random_range(0.0..std::f64::consts::TAU);
        let empty = rng.random::<f64>() < 0.15;
        let distract = rng.random::<f64>() < 1.0 / 3.0;
        let kind = rng.random_range(0..kinds.len());
        let gain: f64 = rng.random_range(0.6..1.4);
        let heading: f64 = rng.random_range(-3.1..3.1);
        let pad_z = 1.5;
        let uav_p = Vec3::new(0.0, 0.0, pad_z + h);
        let mut uav = UavState::at_rest(uav_p);
        uav.q_wb = Quat::from_axis_angle(
            &nalgebra::Unit::new_normalize(Vec3::new(tilt_az.cos(), tilt_az.sin(), 0.0)),
            tilt,
        ) * Quat::from_axis_angle(&Vec3::z_axis(), heading);
        let ground_dist = if empty { 80.0 } else { h * off.tan() };
        let car = CarState {
            p_w: Vec3::new(ground_dist * az.cos(), ground_dist * az.sin(), pad_z),
            heading: rng.random_range(-3.1..3.1),
            curvature: 0.0,
            speed: 0.0,
            accel: 0.0,
        };
        let arena = k % 3 == 2;
        let renderer =
            &mut renderers[2 * kind + usize::from(distract) + if arena { plain } else { 0 }];
        let start = Instant::now();
        renderer.render_in(
            &mut workspace,
            Time::from_secs_f64(k as f64 * 0.1),
            &uav,
            (!empty).then_some(&car),
            &mut image,
        )?;
        render_ms.push(start.elapsed().as_secs_f64() * 1e3);
        if (gain - 1.0).abs() > 1e-9 {
            // The same values as pixel by pixel, from a table of the 256 levels.
            let table: [u8; 256] =
                std::array::from_fn(|v| (v as f64 * gain).clamp(0.0, 255.0) as u8);
            for p in image.iter_mut() {
                *p = table[usize::from(*p)];
            }
        }
        let blur_px = if blur_rng.random::<f64>() < BLUR_SHARE {
            blur_rng.random_range(2.0..12.0)
        } else {
            0.0
        };
        let blur_angle: f64 = blur_rng.random_range(0.0..std::f64::consts::PI);
        if blur_px > 0.0 {
            let (w, h) = (camera.width() as usize, camera.height() as usize);
            crate::image_blur::motion_blur(&image, &mut blurred, w, h, blur_px, blur_angle);
            std::mem::swap(&mut image, &mut blurred);
        }
        let truth = if empty {
            None
        } else {
            renderer.pattern_truth(&uav, &car)
        };
        let start = Instant::now();
        let found = detector.detect(&image, Some(h), &camera);
        detect_ms.push(start.elapsed().as_secs_f64() * 1e3);
        let in_view = truth.as_ref().map_or(0.0, |t| t.in_view_fraction);
        let shadowed = if empty {
            0.0
        } else {
            renderer.pattern_structure_shadow_fraction(Time::from_secs_f64(k as f64 * 0.1), &car)
        };
        let correct = match (&found, &truth) {
            (Some(d), Some(t)) if in_view > 0.0 => {
                let e = (d.centre_px[0] - t.centre_px[0]).hypot(d.centre_px[1] - t.centre_px[1]);
                e <= (0.2 * t.ring_diameter_px).max(4.0)
            }
            _ => false,
        };
        if found.is_some() && !correct {
            false_pos += 1;
        }
        let record = FrameRecord {
            index: k,
            height_m: h,
            off_nadir_deg: if empty { f64::NAN } else { off.to_degrees() },
            range_m: if empty {
                f64::NAN
            } else {
                (car.p_w - uav_p).norm()
            },
            tilt_deg: tilt.to_degrees(),
            ground: kinds[kind],
            gain,
            blur_px,
            distractors: distract,
            arena_shadows: arena,
            structure_shadow_fraction: shadowed,
            in_view_fraction: in_view,
            truth: truth.map(|t| (t.centre_px, t.ring_diameter_px)),
            ring_minor_px: truth.map(|t| t.ring_minor_px),
            detected_px: found.map(|d| d.centre_px),
            outcome: match (found.is_some(), correct, in_view > 0.0) {
                (_, true, _) => Outcome::Hit,
                (true, false, _) => Outcome::FalsePositive,
                (false, _, true) => Outcome::Miss,
                (false, _, false) => Outcome::TrueNegative,
            },
            attempts: detector.last_attempts().to_vec(),
            render_ms: render_ms.last().copied().unwrap_or(f64::NAN),
        };
        on_frame(&record, &image);
        if truth.is_some() && in_view >= 1.0 - 1e-9 {
            count(&mut by_blur, blur_class(blur_px), correct);
        }
        if blur_px > 0.0 {
            // Blurred frames count in `by_blur_px` and the false positives only: the other
            // figures stay those of sharp frames, comparable with the eval before blur.
            continue;
        }
        if let Some(t) = &truth {
            if in_view >= 1.0 - 1e-9 {
                count(&mut by_view, "full", correct);
                count(&mut by_minor, minor_bin(t.ring_minor_px), correct);
            } else if in_view > 0.0 {
                let class = if camera.in_image(t.centre_px) {
                    "cut_centre_in"
                } else {
                    "cut_centre_out"
                };
                count(&mut by_view, class, correct);
                if class == "cut_centre_in" {
                    count(&mut cut_in_by_minor, minor_bin(t.ring_minor_px), correct);
                }
            }
        }
        if in_view >= 1.0 - 1e-9 {
            let range = (car.p_w - uav_p).norm();
            let band = bands.iter().position(|(a, b)| h >= *a && h < *b);
            let rband = range_bands
                .iter()
                .position(|(a, b)| range >= *a && range < *b);
            if (1.5..10.0).contains(&range) {
                full += 1;
                full_hit += u64::from(correct);
                if shadowed > 0.0 {
                    shadow_full += 1;
                    shadow_full_hit += u64::from(correct);
                }
            }
            if (1.5..10.0).contains(&h) {
                full_h += 1;
                full_h_hit += u64::from(correct);
            }
            for (hits, b) in [(&mut band_hits, band), (&mut range_hits, rband)] {
                if let Some(b) = b {
                    hits[b].0 += 1;
                    hits[b].1 += u64::from(correct);
                }
            }
            if let (true, Some(d), Some(t)) = (correct, &found, &truth) {
                let e = (d.centre_px[0] - t.centre_px[0]).hypot(d.centre_px[1] - t.centre_px[1]);
                centre_errors.push((t.ring_diameter_px, e));
                minor_errors.push(d.ellipse.minor_axis_px() / t.ring_minor_px - 1.0);
            }
            if let (true, Some(d)) = (correct, &found) {
                if let Some(l) = localize(d, &camera, &mount, &uav, pad_z) {
                    let rel = (l.p_w - car.p_w).xy().norm() / range;
                    loc_errors.push(rel);
                    for (hits, b) in [(&mut band_hits, band), (&mut range_hits, rband)] {
                        if let Some(b) = b {
                            hits[b].2.push(rel);
                        }
                    }
                }
            }
        } else if in_view > 0.0 && h < 2.0 {
            let centre_in = truth.as_ref().is_some_and(|t| camera.in_image(t.centre_px));
            let (n, hit) = if centre_in {
                (&mut partial, &mut partial_hit)
            } else {
                (&mut partial_out, &mut partial_out_hit)
            };
            *n += 1;
            *hit += u64::from(correct);
        }
    }
    let ratio = |hit: u64, n: u64| (n > 0).then(|| hit as f64 / n as f64);
    let loc = sorted(loc_errors);
    let det = sorted(detect_ms);
    let ren = sorted(render_ms);
    let centre_error_px = centre_error(&centre_errors);
    for c in by_minor
        .iter_mut()
        .chain(by_view.iter_mut())
        .chain(cut_in_by_minor.iter_mut())
        .chain(by_blur.iter_mut())
    {
        c.recall = ratio(c.found, c.frames);
    }
    Ok(VisionReport {
        by_minor_axis_px: by_minor,
        by_view,
        cut_centre_in_by_minor_axis_px: cut_in_by_minor,
        by_blur_px: by_blur,
        frames,
        centre_error_px,
        recall_full_view: ratio(full_hit, full),
        recall_full_view_by_height: ratio(full_h_hit, full_h),
        recall_partial_view: ratio(partial_hit, partial),
        partial_view_frames: partial,
        recall_partial_view_centre_outside: ratio(partial_out_hit, partial_out),
        partial_view_centre_outside_frames: partial_out,
        structure_shadow_frames: shadow_full,
        recall_full_view_structure_shadow: ratio(shadow_full_hit, shadow_full),
        false_positives_per_1000_frames: 1000.0 * false_pos as f64 / frames.max(1) as f64,
        ring_minor_axis_error_rel: Quantiles {
            median: quantile(&sorted(minor_errors.clone()), 0.5),
            p95: quantile(
                &sorted(minor_errors.iter().map(|e| e.abs()).collect()),
                0.95,
            ),
        },
        localization_error_rel: Quantiles {
            median: quantile(&loc, 0.5),
            p95: quantile(&loc, 0.95),
        },
        by_height: to_bands(&bands, band_hits),
        by_range: to_bands(&range_bands, range_hits),
        detect_time_ms: TimeQuantiles {
            median: quantile(&det, 0.5),
            p99: quantile(&det, 0.99),
        },
        render_time_ms: TimeQuantiles {
            median: quantile(&ren, 0.5),
            p99: quantile(&ren, 0.99),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arena_variants_are_valid_and_shadow_the_area_around_the_origin() {
        let camera = FisheyeCamera::default();
        let mount = CameraMount::default();
        let mut shadowed = 0;
        for seed in 0..20u64 {
            let structures = arena_structures(seed);
            assert_eq!(structures, arena_structures(seed));
            assert_eq!(structures.len(), 3);
            let cfg = RenderConfig {
                arena: alight_render::ArenaConfig { structures },
                ..RenderConfig::default()
            };
            let r = Renderer::new(&cfg, &camera, &mount, None, seed).expect("valid");
            // A pad 1 m off the origin, along either axis.
            for (x, y) in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
                let car = CarState {
                    p_w: Vec3::new(x, y, 1.5),
                    heading: 0.3,
                    curvature: 0.0,
                    speed: 0.0,
                    accel: 0.0,
                };
                if r.pattern_structure_shadow_fraction(Time::ZERO, &car) > 0.0 {
                    shadowed += 1;
                }
            }
        }
        // Two beams 3–5 m apart over a 1.5 m square: roughly a third to a half of the pads.
        assert!((15..=60).contains(&shadowed), "{shadowed} of 80");
    }
}
