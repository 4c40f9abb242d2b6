//! `alight detect IMAGE… [--height H] [--camera FILE | --focal-px F] [--json] [--annotate DIR]`:
//! the landing-pattern detector (§4) on image files (PNG, JPEG, PGM) of any size. With a
//! calibration the images must be its size, and with `--height` the pad's 3-D position in the
//! camera frame is reported; without one a 752 × 480 image gets the default fisheye and any other
//! size an ideal pinhole at the image centre (pixel space). An unreadable image is an error for that file; the
//! others are still processed. `--json` adds the per-frame time and, for a miss, the last stage a
//! candidate reached.

use crate::camera_file::load_camera;
use alight_vision::detector::{Detection, Detector, DetectorConfig, Regime};
use alight_vision::FisheyeCamera;
use image::{GrayImage, Rgb, RgbImage};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `alight detect`.
#[derive(clap::Args, Debug)]
pub struct DetectArgs {
    /// Image files (PNG, JPEG, PGM), 8-bit grayscale or colour (converted to gray).
    #[arg(required = true)]
    pub images: Vec<PathBuf>,
    /// Height of the camera above the pad, m (sets the adaptive threshold's box size).
    #[arg(long)]
    pub height: Option<f64>,
    /// Camera calibration: TOML (`K`, `distortion_model`, `D`, `image_width`, `image_height`),
    /// OpenCV or ROS `camera_info` YAML (fisheye `equidistant`, pinhole `plumb_bob` or
    /// `rational_polynomial`), or `mbzirc` for the built-in MBZIRC 2017 calibration. Without it: the default fisheye for 752 × 480
    /// images, and for any other size a pinhole of `--focal-px` at the image centre (pixel
    /// space: no 3-D position then).
    #[arg(long)]
    pub camera: Option<PathBuf>,
    /// Without `--camera`, the pinhole's focal length, px (default: 0.58 × the image width, an
    /// 80° horizontal field of view).
    #[arg(long)]
    pub focal_px: Option<f64>,
    /// One JSON object per image instead of text.
    #[arg(long)]
    pub json: bool,
    /// Write annotated copies (ring ellipse, centre, regime colour) into this directory.
    #[arg(long)]
    pub annotate: Option<PathBuf>,
    /// With `--annotate`: also write the adaptive threshold's binary image (`STEM.binary.png`,
    /// white = dark pixels), for tuning.
    #[arg(long, requires = "annotate")]
    pub binary: bool,
}

#[derive(Serialize)]
struct DetectionJson {
    centre_px: [f64; 2],
    ellipse_centre_px: [f64; 2],
    ellipse_semi_axes_px: [f64; 2],
    ellipse_angle_rad: f64,
    regime: &'static str,
    confidence: f64,
}

#[derive(Serialize)]
struct FileJson<'a> {
    file: &'a str,
    detection: Option<DetectionJson>,
    error: Option<String>,
    /// The detector's time on this frame, ms.
    time_ms: Option<f64>,
    /// The pad's centre in the camera frame (x right, y down, z along the optical axis), m: with
    /// `--height` and a calibrated camera model, not the pixel-space pinhole (the pad plane `height`
    /// ahead along the axis).
    pad_in_camera_m: Option<[f64; 3]>,
    /// For a miss: how far the best candidate got (`no_ring_candidate`, `ring_without_hole`,
    /// `cross_not_confirmed`).
    last_stage: Option<&'static str>,
    /// The camera model used (`calibration`, `default_fisheye`, `pinhole_centred`).
    camera_model: &'static str,
    /// Its lens model (`equidistant`, `plumb_bob`, `rational_polynomial`).
    distortion_model: &'static str,
}

fn regime_name(r: Regime) -> &'static str {
    match r {
        Regime::Small => "small",
        Regime::Medium => "medium",
        Regime::Large => "large",
    }
}

fn load_gray(path: &Path) -> Result<GrayImage, String> {
    Ok(image::open(path)
        .map_err(|e| format!("cannot read image: {e}"))?
        .into_luma8())
}

fn check_size(img: &GrayImage, camera: &FisheyeCamera) -> Result<(), String> {
    if img.width() != camera.width() || img.height() != camera.height() {
        return Err(format!(
            "image is {}×{}, the camera is {}×{}",
            img.width(),
            img.height(),
            camera.width(),
            camera.height()
        ));
    }
    Ok(())
}

/// A detector and its camera for each image size met (a calibration: its size only).
struct Detectors {
    calibrated: Option<FisheyeCamera>,
    focal_px: Option<f64>,
    by_size: Vec<((u32, u32), Detector, FisheyeCamera, &'static str)>,
}

impl Detectors {
    fn for_image(
        &mut self,
        img: &GrayImage,
    ) -> Result<(&mut Detector, FisheyeCamera, &'static str), String> {
        let size = (img.width(), img.height());
        let k = match self.by_size.iter().position(|(s, ..)| *s == size) {
            Some(k) => k,
            None => {
                let (camera, model) = match self.calibrated {
                    Some(c) => {
                        check_size(img, &c)?;
                        (c, "calibration")
                    }
                    None if size
                        == (
                            FisheyeCamera::default().width(),
                            FisheyeCamera::default().height(),
                        )
                        && self.focal_px.is_none() =>
                    {
                        (FisheyeCamera::default(), "default_fisheye")
                    }
                    None => {
                        let f = self.focal_px.unwrap_or(0.58 * f64::from(size.0));
                        let c = FisheyeCamera::pinhole_centred(size.0, size.1, f)
                            .map_err(|e| format!("a pinhole of focal {f} px: {e}"))?;
                        (c, "pinhole_centred")
                    }
                };
                let mut d = Detector::new(&DetectorConfig::default(), size.0, size.1)
                    .map_err(|e| format!("detector: {e}"))?;
                d.prepare(&camera).map_err(|e| format!("detector: {e}"))?;
                self.by_size.push((size, d, camera, model));
                self.by_size.len() - 1
            }
        };
        let (_, d, c, m) = &mut self.by_size[k];
        Ok((d, *c, m))
    }
}

fn annotate(gray: &GrayImage, d: Option<&Detection>, out: &Path) -> Result<(), String> {
    let mut rgb = RgbImage::from_fn(gray.width(), gray.height(), |x, y| {
        let v = gray.get_pixel(x, y).0[0];
        Rgb([v, v, v])
    });
    if let Some(d) = d {
        let colour = match d.regime {
            Regime::Small => Rgb([255, 64, 64]),
            Regime::Medium => Rgb([64, 220, 64]),
            Regime::Large => Rgb([64, 128, 255]),
        };
        let mut put = |u: f64, v: f64| {
            if u >= 0.0 && v >= 0.0 && (u as u32) < rgb.width() && (v as u32) < rgb.height() {
                rgb.put_pixel(u as u32, v as u32, colour);
            }
        };
        let e = &d.ellipse;
        let (c, s) = (e.angle.cos(), e.angle.sin());
        for k in 0..720 {
            let a = k as f64 * std::f64::consts::TAU / 720.0;
            let (x, y) = (e.semi_axes[0] * a.cos(), e.semi_axes[1] * a.sin());
            put(e.centre[0] + c * x - s * y, e.centre[1] + s * x + c * y);
        }
        for i in -8..=8 {
            put(d.centre_px[0] + f64::from(i), d.centre_px[1]);
            put(d.centre_px[0], d.centre_px[1] + f64::from(i));
        }
    }
    rgb.save(out)
        .map_err(|e| format!("cannot write {}: {e}", out.display()))
}

/// Run `alight detect`.
pub fn run(args: &DetectArgs) -> ExitCode {
    let calibrated = match args.camera.as_deref() {
        None => None,
        Some(p) => match load_camera(Some(p)) {
            Ok(c) => Some(c),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        },
    };
    if args.focal_px.is_some_and(|f| !(f.is_finite() && f > 0.0)) {
        eprintln!("error: --focal-px must be positive");
        return ExitCode::from(2);
    }
    let mut detectors = Detectors {
        calibrated,
        focal_px: args.focal_px,
        by_size: Vec::new(),
    };
    if let Some(dir) = &args.annotate {
        if let Err(e) = std::fs::create_dir_all(dir) {
            eprintln!("error: cannot create {}: {e}", dir.display());
            return ExitCode::from(2);
        }
    }
    let mut failures = 0;
    for path in &args.images {
        let name = path.display().to_string();
        let mut timing = None;
        let mut stage = None;
        let mut model = "calibration";
        let mut distortion_model = "equidistant";
        let mut pad = None;
        let result = load_gray(path).and_then(|gray| {
            let (detector, camera, m) = detectors.for_image(&gray)?;
            model = m;
            distortion_model = camera.distortion().model_name();
            let start = std::time::Instant::now();
            let found = detector
                .try_detect(gray.as_raw(), args.height, &camera)
                .map_err(|e| e.to_string())?;
            timing = Some(start.elapsed().as_secs_f64() * 1e3);
            if found.is_none() {
                stage = Some(alight_vision::detector::last_stage(
                    detector.last_attempts(),
                ));
            }
            if let (Some(d), Some(h), false) = (&found, args.height, m == "pinhole_centred") {
                pad = camera.unproject(d.centre_px).and_then(|ray| {
                    (ray.z > 1e-6).then(|| {
                        let s = h / ray.z;
                        [ray.x * s, ray.y * s, h]
                    })
                });
            }
            if let Some(dir) = &args.annotate {
                let stem = path
                    .file_stem()
                    .map_or_else(|| "image".into(), |s| s.to_string_lossy().into_owned());
                annotate(
                    &gray,
                    found.as_ref(),
                    &dir.join(format!("{stem}.annotated.png")),
                )?;
                if args.binary {
                    let out = dir.join(format!("{stem}.binary.png"));
                    GrayImage::from_raw(
                        gray.width(),
                        gray.height(),
                        detector.last_binary().to_vec(),
                    )
                    .ok_or_else(|| "binary image size mismatch".to_string())?
                    .save(&out)
                    .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
                }
            }
            Ok(found)
        });
        if result.is_err() {
            failures += 1;
        }
        if args.json {
            let line = match &result {
                Ok(d) => FileJson {
                    file: &name,
                    detection: d.as_ref().map(|d| DetectionJson {
                        centre_px: d.centre_px,
                        ellipse_centre_px: d.ellipse.centre,
                        ellipse_semi_axes_px: d.ellipse.semi_axes,
                        ellipse_angle_rad: d.ellipse.angle,
                        regime: regime_name(d.regime),
                        confidence: d.confidence,
                    }),
                    error: None,
                    time_ms: timing,
                    pad_in_camera_m: pad,
                    last_stage: stage,
                    camera_model: model,
                    distortion_model,
                },
                Err(e) => FileJson {
                    file: &name,
                    detection: None,
                    error: Some(e.clone()),
                    time_ms: None,
                    pad_in_camera_m: None,
                    last_stage: None,
                    camera_model: model,
                    distortion_model,
                },
            };
            if !crate::json::print_versioned(&line) {
                return ExitCode::FAILURE;
            }
        } else {
            match &result {
                Ok(Some(d)) => println!(
                    "{name}: pattern at ({:.1}, {:.1}) px, ring {:.1} × {:.1} px, regime {}, confidence {:.2}{}",
                    d.centre_px[0],
                    d.centre_px[1],
                    2.0 * d.ellipse.semi_axes[0],
                    2.0 * d.ellipse.semi_axes[1],
                    regime_name(d.regime),
                    d.confidence,
                    pad.map_or(String::new(), |p| format!(
                        "; pad at ({:.2}, {:.2}, {:.2}) m in the camera frame",
                        p[0], p[1], p[2]
                    ))
                ),
                Ok(None) => println!(
                    "{name}: no pattern ({})",
                    stage.unwrap_or("no_ring_candidate").replace('_', " ")
                ),
                Err(e) => eprintln!("error: {name}: {e}"),
            }
        }
    }
    if failures > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}
