//! `alight detect IMAGE… [--height H] [--camera FILE] [--json] [--annotate DIR]`: the landing-
//! pattern detector (§4) on image files (PNG, JPEG, PGM). An unreadable or odd-sized image is an
//! error for that file; the others are still processed.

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
    /// Camera calibration: TOML (`K`, `D`, `image_width`, `image_height`), OpenCV YAML, or `mbzirc`
    /// for the built-in MBZIRC 2017 calibration.
    #[arg(long)]
    pub camera: Option<PathBuf>,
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
}

fn regime_name(r: Regime) -> &'static str {
    match r {
        Regime::Small => "small",
        Regime::Medium => "medium",
        Regime::Large => "large",
    }
}

fn load_gray(path: &Path, camera: &FisheyeCamera) -> Result<GrayImage, String> {
    let img = image::open(path)
        .map_err(|e| format!("cannot read image: {e}"))?
        .into_luma8();
    if img.width() != camera.width() || img.height() != camera.height() {
        return Err(format!(
            "image is {}×{}, the camera is {}×{}",
            img.width(),
            img.height(),
            camera.width(),
            camera.height()
        ));
    }
    Ok(img)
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
    let camera = match load_camera(args.camera.as_deref()) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let mut detector =
        match Detector::new(&DetectorConfig::default(), camera.width(), camera.height()) {
            Ok(d) => d,
            Err(e) => {
                eprintln!("error: detector: {e}");
                return ExitCode::from(2);
            }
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
        let result = load_gray(path, &camera).and_then(|gray| {
            let found = detector
                .try_detect(gray.as_raw(), args.height, &camera)
                .map_err(|e| e.to_string())?;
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
                },
                Err(e) => FileJson {
                    file: &name,
                    detection: None,
                    error: Some(e.clone()),
                },
            };
            if !crate::json::print_versioned(&line) {
                return ExitCode::FAILURE;
            }
        } else {
            match &result {
                Ok(Some(d)) => println!(
                    "{name}: pattern at ({:.1}, {:.1}) px, ring {:.1} × {:.1} px, regime {}, confidence {:.2}",
                    d.centre_px[0],
                    d.centre_px[1],
                    2.0 * d.ellipse.semi_axes[0],
                    2.0 * d.ellipse.semi_axes[1],
                    regime_name(d.regime),
                    d.confidence
                ),
                Ok(None) => println!("{name}: no pattern"),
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
