//! `alight eval images DIR…`: the landing-pattern detector (§4) on image datasets laid out as the
//! public MBZIRC 2017 set is: a `ground_truth.txt` per sequence directory (a header line, then
//! `Filename HasTarget TargetCenterX TargetCenterY TargetWidth TargetHeight TargetAngle`, tab- or
//! space-separated; the target is the ring's outer ellipse, full axes in pixels, angle in degrees;
//! `HasTarget` 0: no pattern; a row of −1: the pattern in view without an annotated ellipse).
//!
//! Scored two ways:
//! - **the dataset's rule**: the detection's ellipse centre within 0.1 × the smaller true axis of
//!   the truth, and both its axes within 10 % of the true ones;
//! - **a centre rule**: the detection's pattern centre within max(3 px, 0.1 × the smaller axis).
//!
//! A row of −1 counts as found by any detection. A false positive is a detection on a frame
//! without the pattern, or one in the wrong place: its pattern centre outside the true ring's
//! outer ellipse (off the pattern). A detection on the pattern that fails the centre rule is
//! counted apart (`detections_off_centre`): close under strong perspective the annotated
//! ellipse's centre lies tens of pixels from the projected pattern centre, where the X crosses.
//! View classes from the true ellipse: `full` (its bounding box inside the image), `cut_centre_in`
//! (cut by the border, centre in the image), `cut_centre_out` (centre outside). The frames are
//! detected without a height (the detector's default threshold box), one thread, timed per frame.

use alight_vision::detector::{Detection, Detector, DetectorConfig};
use alight_vision::FisheyeCamera;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One annotated frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Annotated {
    /// The image file.
    pub path: PathBuf,
    /// What is in it.
    pub truth: Truth,
}

/// A frame's ground truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Truth {
    /// No pattern.
    Absent,
    /// The pattern in view, no ellipse annotated.
    Unannotated,
    /// The ring's outer ellipse.
    Ring {
        /// Centre, pixels.
        centre: [f64; 2],
        /// Full axes (width, height before rotation), pixels.
        axes: [f64; 2],
        /// Rotation, degrees.
        angle_deg: f64,
    },
}

/// Why a dataset could not be read.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// A file or directory could not be read.
    #[error("{path}: {message}")]
    Io {
        /// Which.
        path: String,
        /// What.
        message: String,
    },
    /// A line of a `ground_truth.txt` does not parse.
    #[error("{path} line {line}: {message}")]
    Row {
        /// The file.
        path: String,
        /// 1-based.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// No `ground_truth.txt` under the paths.
    #[error("no ground_truth.txt under {0}")]
    Empty(String),
}

/// Parse one `ground_truth.txt` (its frames relative to `dir`).
pub fn parse_ground_truth(
    text: &str,
    dir: &Path,
    name: &str,
) -> Result<Vec<Annotated>, DatasetError> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let fields: Vec<&str> = line.split_whitespace().collect();
        if fields.is_empty() || (i == 0 && fields[0].eq_ignore_ascii_case("filename")) {
            continue;
        }
        let row = |message: String| DatasetError::Row {
            path: name.to_string(),
            line: i + 1,
            message,
        };
        if fields.len() < 2 {
            return Err(row("expected `Filename HasTarget …`".into()));
        }
        let has: i64 = fields[1]
            .parse()
            .map_err(|_| row(format!("HasTarget `{}` is not 0 or 1", fields[1])))?;
        let truth = if has == 0 {
            Truth::Absent
        } else {
            if fields.len() < 7 {
                return Err(row("a frame with the target needs 7 fields".into()));
            }
            let mut v = [0.0; 5];
            for (k, f) in fields[2..7].iter().enumerate() {
                v[k] = f
                    .parse()
                    .ok()
                    .filter(|x: &f64| x.is_finite())
                    .ok_or_else(|| row(format!("`{f}` is not a number")))?;
            }
            if v.iter().all(|x| *x == -1.0) {
                Truth::Unannotated
            } else if v[2] <= 0.0 || v[3] <= 0.0 {
                return Err(row("the ellipse's axes must be positive".into()));
            } else {
                Truth::Ring {
                    centre: [v[0], v[1]],
                    axes: [v[2], v[3]],
                    angle_deg: v[4],
                }
            }
        };
        out.push(Annotated {
            path: dir.join(fields[0]),
            truth,
        });
    }
    Ok(out)
}

/// Every annotated frame under `roots` (each a sequence directory or one holding them, searched
/// two levels deep), in path order.
pub fn load_datasets(roots: &[PathBuf]) -> Result<Vec<Annotated>, DatasetError> {
    let io = |p: &Path, e: std::io::Error| DatasetError::Io {
        path: p.display().to_string(),
        message: e.to_string(),
    };
    let mut files = Vec::new();
    for root in roots {
        let direct = root.join("ground_truth.txt");
        if direct.is_file() {
            files.push(direct);
            continue;
        }
        let mut found = false;
        let entries = std::fs::read_dir(root).map_err(|e| io(root, e))?;
        for entry in entries {
            let sub = entry.map_err(|e| io(root, e))?.path();
            let gt = sub.join("ground_truth.txt");
            if gt.is_file() {
                files.push(gt);
                found = true;
            }
        }
        if !found {
            return Err(DatasetError::Empty(root.display().to_string()));
        }
    }
    files.sort();
    let mut all = Vec::new();
    for f in files {
        let text = std::fs::read_to_string(&f).map_err(|e| io(&f, e))?;
        let dir = f.parent().unwrap_or(Path::new("."));
        all.extend(parse_ground_truth(&text, dir, &f.display().to_string())?);
    }
    Ok(all)
}

/// View class of a true ellipse in a `w × h` image.
fn view_class(centre: [f64; 2], axes: [f64; 2], angle_deg: f64, w: f64, h: f64) -> &'static str {
    let (a, b) = (0.5 * axes[0], 0.5 * axes[1]);
    let (s, c) = angle_deg.to_radians().sin_cos();
    let ex = (a * a * c * c + b * b * s * s).sqrt();
    let ey = (a * a * s * s + b * b * c * c).sqrt();
    let inside = |x: f64, y: f64| x >= 0.0 && y >= 0.0 && x <= w - 1.0 && y <= h - 1.0;
    if !inside(centre[0], centre[1]) {
        "cut_centre_out"
    } else if inside(centre[0] - ex, centre[1] - ey) && inside(centre[0] + ex, centre[1] + ey) {
        "full"
    } else {
        "cut_centre_in"
    }
}

/// Whether `p` lies inside the ellipse of full axes `axes` (the first along `angle_deg`) centred
/// at `centre`.
fn inside_ellipse(p: [f64; 2], centre: [f64; 2], axes: [f64; 2], angle_deg: f64) -> bool {
    let (a, b) = (0.5 * axes[0], 0.5 * axes[1]);
    if !(a > 0.0 && b > 0.0) {
        return false;
    }
    let (s, c) = angle_deg.to_radians().sin_cos();
    let (dx, dy) = (p[0] - centre[0], p[1] - centre[1]);
    let (u, v) = (dx * c + dy * s, -dx * s + dy * c);
    (u / a).powi(2) + (v / b).powi(2) <= 1.0
}

/// The class of a ring whose minor axis (full length) is `minor` px: `0-8`, `8-15`, `15-30`,
/// `30-60`, `60+` (the classes of [`BINS`]).
pub fn minor_bin(minor: f64) -> &'static str {
    match minor {
        m if m < 8.0 => "0-8",
        m if m < 15.0 => "8-15",
        m if m < 30.0 => "15-30",
        m if m < 60.0 => "30-60",
        _ => "60+",
    }
}

/// The ring-size classes, smallest first.
pub const BINS: [&str; 5] = ["0-8", "8-15", "15-30", "30-60", "60+"];
/// The view classes.
pub const VIEWS: [&str; 3] = ["full", "cut_centre_in", "cut_centre_out"];

/// Median and 95th percentile.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Spread {
    /// Median.
    pub median: Option<f64>,
    /// 95th percentile.
    pub p95: Option<f64>,
}

/// Median and 99th percentile, ms.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Timing {
    /// Median.
    pub median: Option<f64>,
    /// 99th percentile.
    pub p99: Option<f64>,
}

fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    (!sorted.is_empty()).then(|| sorted[((sorted.len() - 1) as f64 * q).round() as usize])
}

/// Recall over one class of frames.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ClassRecall {
    /// The class.
    pub class: String,
    /// Annotated frames in it.
    pub frames: u64,
    /// Found by the dataset's rule.
    pub found: u64,
    /// `found / frames`.
    pub recall: Option<f64>,
    /// Found by the centre rule.
    pub found_centre_rule: u64,
}

impl ClassRecall {
    /// One empty class per name.
    fn all(names: &[&str]) -> Vec<Self> {
        names
            .iter()
            .map(|n| ClassRecall {
                class: (*n).to_string(),
                frames: 0,
                found: 0,
                recall: None,
                found_centre_rule: 0,
            })
            .collect()
    }
}

/// The figures. Field names are an interface.
#[derive(Debug, Clone, Serialize)]
pub struct ImagesReport {
    /// Frames read.
    pub frames: u64,
    /// Frames with the pattern (annotated or not).
    pub positives: u64,
    /// Frames without it.
    pub negatives: u64,
    /// Frames that could not be read or are another size than the camera's (named in `errors`).
    pub unreadable: u64,
    /// Recall by the dataset's rule (a −1 row: found by any detection).
    pub recall: Option<f64>,
    /// Recall by the centre rule.
    pub recall_centre_rule: Option<f64>,
    /// Recall over the frames whose pattern centre is in the image, dataset's rule.
    pub recall_centre_in_view: Option<f64>,
    /// … by the centre rule.
    pub recall_centre_in_view_centre_rule: Option<f64>,
    /// Detections on frames without the pattern plus detections in the wrong place.
    pub false_positives: u64,
    /// … of which on frames without the pattern.
    pub false_positives_on_negatives: u64,
    /// Detections on the pattern (inside the true outer ellipse) that fail the centre rule.
    pub detections_off_centre: u64,
    /// Distance of the detected pattern centre from the true ellipse centre, found frames, px.
    pub centre_error_px: Spread,
    /// By the true ring's minor axis (full length, px).
    pub by_minor_axis_px: Vec<ClassRecall>,
    /// By view class.
    pub by_view: Vec<ClassRecall>,
    /// Detector time per frame, ms (one thread).
    pub detect_time_ms: Timing,
    /// The first few unreadable frames and why.
    pub errors: Vec<String>,
}

fn axes_match(d: &Detection, axes: [f64; 2]) -> bool {
    let (tmaj, tmin) = (axes[0].max(axes[1]), axes[0].min(axes[1]));
    let (dmaj, dmin) = (2.0 * d.ellipse.semi_axes[0], 2.0 * d.ellipse.semi_axes[1]);
    (dmaj - tmaj).abs() <= 0.1 * tmaj && (dmin - tmin).abs() <= 0.1 * tmin
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// One frame's result, as `alight eval images --frames-csv` writes it.
#[derive(Debug, Clone, Serialize)]
pub struct ImageRecord {
    /// The image file.
    pub path: String,
    /// `absent`, `unannotated` or `ring`.
    pub truth: &'static str,
    /// View class of the true ring (empty without one).
    pub view: &'static str,
    /// True ring centre and full axes (major, minor), px.
    pub truth_u: Option<f64>,
    /// …
    pub truth_v: Option<f64>,
    /// …
    pub truth_major_px: Option<f64>,
    /// …
    pub truth_minor_px: Option<f64>,
    /// The detected pattern centre, px.
    pub detected_u: Option<f64>,
    /// …
    pub detected_v: Option<f64>,
    /// The detected ring ellipse's centre and full axes, px.
    pub ellipse_u: Option<f64>,
    /// …
    pub ellipse_v: Option<f64>,
    /// …
    pub ellipse_major_px: Option<f64>,
    /// …
    pub ellipse_minor_px: Option<f64>,
    /// The detection's regime (`Small`, `Medium`, `Large`).
    pub regime: String,
    /// Found by the dataset's rule.
    pub dataset_rule: bool,
    /// Found by the centre rule.
    pub centre_rule: bool,
    /// For a miss (or no detection), the last stage a candidate reached.
    pub diagnosis: String,
    /// Detector time, ms.
    pub detect_ms: f64,
}

/// Detect in every frame of `frames` with `camera` (the images must be its size) and score.
pub fn evaluate_images(
    frames: &[Annotated],
    camera: &FisheyeCamera,
    config: &DetectorConfig,
) -> Result<ImagesReport, alight_vision::DetectorError> {
    evaluate_images_on(frames, camera, config, |_| {})
}

/// [`evaluate_images`], handing each read frame's record to `on_frame`.
pub fn evaluate_images_on(
    frames: &[Annotated],
    camera: &FisheyeCamera,
    config: &DetectorConfig,
    mut on_frame: impl FnMut(&ImageRecord),
) -> Result<ImagesReport, alight_vision::DetectorError> {
    let mut detector = Detector::new(config, camera.width(), camera.height())?;
    detector.prepare(camera)?;
    let (w, h) = (f64::from(camera.width()), f64::from(camera.height()));
    let mut r = ImagesReport {
        frames: 0,
        positives: 0,
        negatives: 0,
        unreadable: 0,
        recall: None,
        recall_centre_rule: None,
        recall_centre_in_view: None,
        recall_centre_in_view_centre_rule: None,
        false_positives: 0,
        false_positives_on_negatives: 0,
        detections_off_centre: 0,
        centre_error_px: Spread {
            median: None,
            p95: None,
        },
        by_minor_axis_px: ClassRecall::all(&BINS),
        by_view: ClassRecall::all(&VIEWS),
        detect_time_ms: Timing {
            median: None,
            p99: None,
        },
        errors: Vec::new(),
    };
    let (mut found, mut found_centre) = (0u64, 0u64);
    let (mut in_view, mut in_view_found, mut in_view_centre) = (0u64, 0u64, 0u64);
    let mut errors_px = Vec::new();
    let mut times = Vec::new();
    for f in frames {
        let image = match image::open(&f.path) {
            Ok(i) => i.into_luma8(),
            Err(e) => {
                r.unreadable += 1;
                if r.errors.len() < 10 {
                    r.errors.push(format!("{}: {e}", f.path.display()));
                }
                continue;
            }
        };
        if (image.width(), image.height()) != (camera.width(), camera.height()) {
            r.unreadable += 1;
            if r.errors.len() < 10 {
                r.errors.push(format!(
                    "{}: {}×{}, the camera is {}×{}",
                    f.path.display(),
                    image.width(),
                    image.height(),
                    camera.width(),
                    camera.height()
                ));
            }
            continue;
        }
        r.frames += 1;
        let start = Instant::now();
        let d = detector.detect(image.as_raw(), None, camera);
        let detect_ms = start.elapsed().as_secs_f64() * 1e3;
        times.push(detect_ms);
        let mut rec = ImageRecord {
            path: f.path.display().to_string(),
            truth: "absent",
            view: "",
            truth_u: None,
            truth_v: None,
            truth_major_px: None,
            truth_minor_px: None,
            detected_u: d.as_ref().map(|d| d.centre_px[0]),
            detected_v: d.as_ref().map(|d| d.centre_px[1]),
            ellipse_u: d.as_ref().map(|d| d.ellipse.centre[0]),
            ellipse_v: d.as_ref().map(|d| d.ellipse.centre[1]),
            ellipse_major_px: d.as_ref().map(|d| d.ellipse.major_axis_px()),
            ellipse_minor_px: d.as_ref().map(|d| d.ellipse.minor_axis_px()),
            regime: d
                .as_ref()
                .map_or_else(String::new, |d| format!("{:?}", d.regime)),
            dataset_rule: false,
            centre_rule: false,
            diagnosis: String::new(),
            detect_ms,
        };
        match f.truth {
            Truth::Absent => {
                r.negatives += 1;
                if d.is_some() {
                    r.false_positives += 1;
                    r.false_positives_on_negatives += 1;
                }
            }
            Truth::Unannotated => {
                r.positives += 1;
                rec.truth = "unannotated";
                rec.dataset_rule = d.is_some();
                rec.centre_rule = d.is_some();
                if d.is_some() {
                    found += 1;
                    found_centre += 1;
                }
            }
            Truth::Ring {
                centre,
                axes,
                angle_deg,
            } => {
                r.positives += 1;
                let minor = axes[0].min(axes[1]);
                let near = (0.1 * minor).max(3.0);
                let by_rule = d.as_ref().is_some_and(|d| {
                    dist(d.ellipse.centre, centre) <= 0.1 * minor && axes_match(d, axes)
                });
                let by_centre = d
                    .as_ref()
                    .is_some_and(|d| dist(d.centre_px, centre) <= near);
                if let (Some(d), false) = (&d, by_centre) {
                    if inside_ellipse(d.centre_px, centre, axes, angle_deg) {
                        r.detections_off_centre += 1;
                    } else {
                        r.false_positives += 1;
                    }
                }
                if let Some(d) = &d {
                    if by_centre {
                        errors_px.push(dist(d.centre_px, centre));
                    }
                }
                found += u64::from(by_rule);
                found_centre += u64::from(by_centre);
                let view = view_class(centre, axes, angle_deg, w, h);
                rec.truth = "ring";
                rec.view = view;
                rec.truth_u = Some(centre[0]);
                rec.truth_v = Some(centre[1]);
                rec.truth_major_px = Some(axes[0].max(axes[1]));
                rec.truth_minor_px = Some(minor);
                rec.dataset_rule = by_rule;
                rec.centre_rule = by_centre;
                if view != "cut_centre_out" {
                    in_view += 1;
                    in_view_found += u64::from(by_rule);
                    in_view_centre += u64::from(by_centre);
                }
                for (classes, key) in [
                    (&mut r.by_minor_axis_px, minor_bin(minor)),
                    (&mut r.by_view, view),
                ] {
                    if let Some(c) = classes.iter_mut().find(|c| c.class == key) {
                        c.frames += 1;
                        c.found += u64::from(by_rule);
                        c.found_centre_rule += u64::from(by_centre);
                    }
                }
            }
        }
        if !rec.dataset_rule && f.truth != Truth::Absent {
            rec.diagnosis = match &d {
                None => alight_vision::detector::last_stage(detector.last_attempts()).to_string(),
                Some(_) if !rec.centre_rule => "detection_off_centre".to_string(),
                Some(_) => "ellipse_off_the_annotation".to_string(),
            };
        }
        on_frame(&rec);
    }
    let ratio = |a: u64, b: u64| (b > 0).then(|| a as f64 / b as f64);
    r.recall = ratio(found, r.positives);
    r.recall_centre_rule = ratio(found_centre, r.positives);
    r.recall_centre_in_view = ratio(in_view_found, in_view);
    r.recall_centre_in_view_centre_rule = ratio(in_view_centre, in_view);
    for c in r.by_minor_axis_px.iter_mut().chain(r.by_view.iter_mut()) {
        c.recall = ratio(c.found, c.frames);
    }
    errors_px.sort_by(f64::total_cmp);
    r.centre_error_px = Spread {
        median: quantile(&errors_px, 0.5),
        p95: quantile(&errors_px, 0.95),
    };
    times.sort_by(f64::total_cmp);
    r.detect_time_ms = Timing {
        median: quantile(&times, 0.5),
        p99: quantile(&times, 0.99),
    };
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ground_truth_rows_parse_and_bad_ones_are_named() {
        let text = "Filename\tHasTarget\tTargetCenterX\tTargetCenterY\tTargetWidth\tTargetHeight\tTargetAngle\n\
                    a.jpg\t1\t280.4\t334.0\t42.3\t80.5\t85.4\n\
                    b.jpg\t0\t0\t0\t0\t0\t0\n\
                    c.jpg\t1\t-1\t-1\t-1\t-1\t-1\n";
        let rows = parse_ground_truth(text, Path::new("seq"), "gt").unwrap();
        assert_eq!(rows.len(), 3);
        assert_eq!(rows[0].path, Path::new("seq/a.jpg"));
        assert!(matches!(rows[0].truth, Truth::Ring { .. }));
        assert_eq!(rows[1].truth, Truth::Absent);
        assert_eq!(rows[2].truth, Truth::Unannotated);
        let e = parse_ground_truth("x.jpg\t1\t1\t2\n", Path::new("."), "gt").unwrap_err();
        assert!(e.to_string().contains("line 1"), "{e}");
        let e = parse_ground_truth("x.jpg\tyes\n", Path::new("."), "gt").unwrap_err();
        assert!(e.to_string().contains("HasTarget"), "{e}");
    }

    #[test]
    fn view_classes_and_bins() {
        assert_eq!(
            view_class([320.0, 180.0], [40.0, 80.0], 0.0, 640.0, 360.0),
            "full"
        );
        assert_eq!(
            view_class([320.0, 350.0], [40.0, 80.0], 0.0, 640.0, 360.0),
            "cut_centre_in"
        );
        assert_eq!(
            view_class([320.0, 370.0], [40.0, 80.0], 0.0, 640.0, 360.0),
            "cut_centre_out"
        );
        // Rotated 90°: the long axis now along x.
        assert_eq!(
            view_class([30.0, 180.0], [40.0, 80.0], 90.0, 640.0, 360.0),
            "cut_centre_in"
        );
        // Inside the ellipse: along its long axis (rotated 90°: along y) but not across it.
        assert!(inside_ellipse([0.0, 35.0], [0.0, 0.0], [80.0, 40.0], 90.0));
        assert!(!inside_ellipse([35.0, 0.0], [0.0, 0.0], [80.0, 40.0], 90.0));
        assert!(!inside_ellipse([0.0, 0.0], [0.0, 0.0], [0.0, 40.0], 0.0));
        assert_eq!(minor_bin(7.9), "0-8");
        assert_eq!(minor_bin(60.0), "60+");
    }
}
