//! Public-API tests of the camera models, the undistortion table and calibration loading.

use alight_vision::{
    Camera, CameraCalibration, CameraError, DistortionModel, Intrinsics, RadialTangential,
    UndistortionTable,
};
use nalgebra::Vector3;
use proptest::prelude::*;

/// Angle between two directions, accurate also when they are nearly parallel (unlike acos).
fn angle(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// A 640 × 480 pinhole with a typical wide-angle lens's barrel distortion (OpenCV `plumb_bob`).
fn plumb_bob() -> Camera {
    Camera::pinhole(
        Intrinsics {
            fx: 410.0,
            fy: 412.5,
            cx: 321.7,
            cy: 236.2,
        },
        RadialTangential::from_opencv(&[-0.28, 0.075, 0.0009, -0.0006, -0.008])
            .expect("5 coefficients"),
        640,
        480,
        None,
    )
    .expect("a valid pinhole")
}

/// A 1280 × 720 pinhole with OpenCV's rational model (numerator and denominator terms).
fn rational() -> Camera {
    Camera::pinhole(
        Intrinsics {
            fx: 800.0,
            fy: 800.0,
            cx: 640.5,
            cy: 359.0,
        },
        RadialTangential::from_opencv(&[2.0, 0.5, 0.0004, 0.0007, 0.01, 2.3, 1.0, 0.1])
            .expect("8 coefficients"),
        1280,
        720,
        None,
    )
    .expect("a valid pinhole")
}

fn models() -> [(&'static str, Camera); 5] {
    [
        ("equidistant", Camera::default()),
        ("mbzirc", Camera::mbzirc()),
        ("plumb_bob", plumb_bob()),
        ("rational_polynomial", rational()),
        (
            "ideal pinhole",
            Camera::pinhole_centred(640, 360, 370.0).expect("a valid pinhole"),
        ),
    ]
}

/// Pixels on a grid of spacing `step` over the valid region (also outside the image): the
/// image circle's bounding box for a fisheye, the image and a margin of a tenth for a pinhole.
fn region_pixels(cam: &Camera, step: f64) -> Vec<[f64; 2]> {
    let i = cam.intrinsics();
    let (u0, u1, v0, v1) = if cam.distortion().model_name() == "equidistant" {
        let (ru, rv) = (i.fx * cam.max_radius(), i.fy * cam.max_radius());
        (i.cx - ru, i.cx + ru, i.cy - rv, i.cy + rv)
    } else {
        let (w, h) = (f64::from(cam.width()), f64::from(cam.height()));
        (-0.1 * w, 1.1 * w, -0.1 * h, 1.1 * h)
    };
    let mut out = Vec::new();
    let mut v = v0;
    while v <= v1 {
        let mut u = u0;
        while u <= u1 {
            if cam.in_valid_region([u, v]) {
                out.push([u, v]);
            }
            u += step;
        }
        v += step;
    }
    out
}

#[test]
fn project_after_unproject_round_trips_over_the_whole_field_of_view() {
    for (name, cam) in models() {
        let pixels = region_pixels(&cam, 0.73);
        let mut worst: f64 = 0.0;
        for px in &pixels {
            let ray = cam.unproject(*px).unwrap();
            let back = cam.project(&ray).unwrap();
            worst = worst.max((back[0] - px[0]).hypot(back[1] - px[1]));
        }
        println!(
            "{name}: {} pixels, worst project∘unproject error {worst:.2e} px",
            pixels.len()
        );
        assert!(worst <= 1e-6, "{name}: {worst}");
        // Every pixel centre of the image inside the region, too; a pinhole's region covers the
        // whole image.
        let pinhole = cam.distortion().model_name() != "equidistant";
        for v in 0..cam.height() {
            for u in 0..cam.width() {
                let px = [u as f64, v as f64];
                if let Some(ray) = cam.unproject(px) {
                    let back = cam.project(&ray).unwrap();
                    assert!((back[0] - px[0]).hypot(back[1] - px[1]) <= 1e-6);
                } else {
                    assert!(!pinhole, "{name}: {px:?} not unprojected");
                    assert!(!cam.in_valid_region(px));
                }
            }
        }
    }
}

#[test]
fn unproject_after_project_round_trips_on_rays() {
    for (name, cam) in models() {
        let mut worst: f64 = 0.0;
        let n = 400;
        for a in 0..=n {
            let theta = cam.max_theta() * a as f64 / n as f64;
            for b in 0..64 {
                let phi = std::f64::consts::TAU * b as f64 / 64.0;
                let ray = Vector3::new(
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                );
                let px = cam.project(&(ray * 3.7)).unwrap();
                let back = cam.unproject(px).unwrap();
                worst = worst.max(angle(&back, &ray));
            }
        }
        println!("{name}: worst unproject∘project error {worst:.2e} rad");
        assert!(worst <= 1e-9, "{name}: {worst}");
    }
}

#[test]
fn outside_the_valid_range_is_none() {
    for (_, cam) in models() {
        let t = cam.max_theta() + 1e-6;
        assert!(cam.project(&Vector3::new(t.sin(), 0.0, t.cos())).is_none());
        let r = cam.intrinsics().fx * cam.max_radius() * 1.01;
        assert!(cam
            .unproject([cam.intrinsics().cx + r, cam.intrinsics().cy])
            .is_none());
        assert!(cam.unproject([f64::NAN, 0.0]).is_none());
        assert!(cam
            .project(&Vector3::new(f64::INFINITY, 0.0, 1.0))
            .is_none());
        // In the circle but outside the image: projects, but not in the image.
        let t = 85f64.to_radians().min(0.999 * cam.max_theta());
        let p = Vector3::new(t.sin(), 0.0, t.cos());
        assert!(cam.project(&p).is_some());
        let p = Vector3::new(0.0, t.sin(), t.cos());
        assert!(cam.project(&p).is_some() && cam.project_in_image(&p).is_none());
    }
}

#[test]
fn table_matches_exact_unprojection() {
    for (name, cam) in models() {
        for step in [1u32, 2, 4, 8] {
            let table = UndistortionTable::new(&cam, step).unwrap();
            let (mut worst, mut sum2, mut n, mut exact_only) = (0.0f64, 0.0, 0usize, 0usize);
            // Pixel centres and points between them.
            for v2 in 0..(2 * cam.height() - 1) {
                for u2 in 0..(2 * cam.width() - 1) {
                    let px = [u2 as f64 * 0.5, v2 as f64 * 0.5];
                    match (cam.unproject(px), table.ray(px)) {
                        (Some(e), Some(t)) => {
                            let err = angle(&e, &t);
                            worst = worst.max(err);
                            sum2 += err * err;
                            n += 1;
                        }
                        (Some(_), None) => exact_only += 1,
                        (None, Some(_)) => panic!("table has a ray outside the circle at {px:?}"),
                        (None, None) => {}
                    }
                }
            }
            let rms = (sum2 / n as f64).sqrt();
            let f = cam.intrinsics().fx;
            println!(
                "{name} step {step}: {} nodes, max error {worst:.2e} rad ({:.4} px), RMS {rms:.2e} rad, \
                 {exact_only} of {} valid sample points uncovered",
                table.len(),
                worst * f,
                n + exact_only
            );
            let bound = match step {
                1 => 2e-5,
                2 => 6e-5,
                4 => 3e-4,
                _ => 1.2e-3,
            };
            assert!(worst < bound, "{name} step {step}: {worst}");
            // Nodes hold the exact rays; other integer pixels are not nodes for step > 1.
            for (i, j) in [(0u32, 0u32), (47, 30), (20, 25)] {
                let (u, v) = (i * step, j * step);
                match (table.ray_at(u, v), cam.unproject([u as f64, v as f64])) {
                    (Some(a), Some(b)) => assert!(angle(&a, &b) == 0.0),
                    (None, None) => {}
                    other => panic!("node ({u}, {v}): {other:?}"),
                }
            }
            if step > 1 {
                assert!(table.ray_at(1, 0).is_none());
            }
        }
    }
    assert!(matches!(
        UndistortionTable::new(&Camera::default(), 0),
        Err(CameraError::Invalid { ref key, .. }) if key == "step"
    ));
}

const OPENCV_YAML: &str = r#"%YAML:1.0
---
calibration_time: "Thu 01 Jun 2017 10:00:00 GST"
image_width: 752
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 2.3300000000000000e+02, 0., 3.7600000000000000e+02, 0.,
       2.3300000000000000e+02, 2.4000000000000000e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 4
   cols: 1
   dt: d
   data: [ -4.48e-02, 6.86053e-02,
       -7.2277e-02, 2.7011955e-02 ]  # k1..k4
max_theta_d_rad: 1.55
"#;

#[test]
fn opencv_yaml_loads_and_round_trips() {
    let cal = CameraCalibration::from_opencv_yaml(OPENCV_YAML).unwrap();
    let cam = cal.to_camera().unwrap();
    let m = Camera::mbzirc();
    assert_eq!(cam.intrinsics(), m.intrinsics());
    assert_eq!(cam.distortion(), m.distortion());
    assert!((cam.max_theta() - m.max_theta()).abs() < 1e-12);
    let again = CameraCalibration::from_opencv_yaml(&cal.to_opencv_yaml()).unwrap();
    assert_eq!(again.to_camera().unwrap().distortion(), cam.distortion());
    // ROS camera_info layout (no tags, 1 × 4 distortion).
    let ros =
        "image_width: 752\nimage_height: 480\ncamera_name: down\ndistortion_model: equidistant\n\
               camera_matrix:\n  rows: 3\n  cols: 3\n  data: [233, 0, 376, 0, 233, 240, 0, 0, 1]\n\
               distortion_coefficients:\n  rows: 1\n  cols: 4\n  data: [0, 0, 0, 0]\n";
    let cam = CameraCalibration::from_opencv_yaml(ros)
        .unwrap()
        .to_camera()
        .unwrap();
    assert_eq!(cam, Camera::default());
}

fn yaml_error(text: &str) -> CameraError {
    match CameraCalibration::from_opencv_yaml(text).and_then(|c| c.to_camera().map(|_| c)) {
        Ok(_) => panic!("accepted bad input:\n{text}"),
        Err(e) => e,
    }
}

#[test]
fn bad_opencv_yaml_is_an_error_naming_the_key() {
    let cases: Vec<(String, &str)> = vec![
        (OPENCV_YAML.replace("image_width: 752\n", ""), "image_width"),
        (
            OPENCV_YAML.replace("image_height: 480", "image_height: -4"),
            "image_height",
        ),
        (
            OPENCV_YAML.replace("camera_matrix", "camera_matrx"),
            "camera_matrix",
        ),
        (
            OPENCV_YAML.replace("0., 0., 1. ]", "0., 0. ]"),
            "camera_matrix.data",
        ),
        (
            OPENCV_YAML.replace("0., 0., 1. ]", "0., 0., x ]"),
            "camera_matrix.data",
        ),
        (
            OPENCV_YAML.replace("0., 0., 1. ]", "0., 0., 1."),
            "camera_matrix.data",
        ),
        (
            OPENCV_YAML.replace("rows: 4", "rows: 5"),
            "distortion_coefficients.data",
        ),
        (OPENCV_YAML.replace("dt: d", "dt: u"), "camera_matrix.dt"),
        (
            OPENCV_YAML.replace("   data: [ -4.48", "   dat: [ -4.48"),
            "distortion_coefficients.data",
        ),
        (
            OPENCV_YAML.replace("2.3300000000000000e+02, 0.,", "-2.33e+02, 0.,"),
            "K",
        ),
        (
            OPENCV_YAML.replace("6.86053e-02", ".nan"),
            "distortion_coefficients.data",
        ),
        (
            OPENCV_YAML.replace("max_theta_d_rad: 1.55", "max_theta_d_rad: big"),
            "max_theta_d_rad",
        ),
        (
            format!("{OPENCV_YAML}distortion_model: thin_prism\n"),
            "distortion_model",
        ),
        // A pinhole model given the 4 fisheye coefficients is fine (k1 k2 p1 p2); with a
        // fisheye's range of 92.5° it is not.
        (
            format!("{OPENCV_YAML}distortion_model: plumb_bob\n"),
            "max_theta_d_rad",
        ),
        (
            OPENCV_YAML
                .replace("rows: 4", "rows: 12")
                .replace("2.7011955e-02 ]", "2.7011955e-02, 0, 0, 0, 0, 0, 0, 0, 0 ]"),
            "distortion_coefficients",
        ),
        ("   rows: 3\n".to_string(), "line 1"),
        ("image_width 752\n".to_string(), "line 1"),
    ];
    for (text, key) in cases {
        let e = yaml_error(&text);
        let named = match &e {
            CameraError::Missing(k) => k.clone(),
            CameraError::Invalid { key, .. } => key.clone(),
        };
        assert_eq!(named, key, "{e}");
        println!("{key}: {e}");
    }
    // Arbitrary bytes never panic.
    for text in [
        "",
        ":",
        "[",
        "a: [",
        "\u{0}\u{ffff}",
        "camera_matrix:\n  data: ][",
    ] {
        assert!(CameraCalibration::from_opencv_yaml(text).is_err());
    }
}

#[test]
fn bad_serde_calibrations_are_errors_naming_the_key() {
    let good = CameraCalibration::default();
    let mut skew = good.clone();
    skew.camera_matrix =
        alight_vision::CameraMatrix::Flat([233.0, 1.0, 376.0, 0.0, 233.0, 240.0, 0.0, 0.0, 1.0]);
    let mut d = good.clone();
    d.distortion = vec![f64::INFINITY, 0.0, 0.0, 0.0];
    let mut w = good.clone();
    w.image_width = 0;
    let mut a = good.clone();
    a.max_half_angle_deg = Some(200.0);
    let mut td = good.clone();
    td.max_theta_d_rad = Some(-1.0);
    for (cal, key) in [
        (skew, "K"),
        (d, "D"),
        (w, "image_width"),
        (a, "max_half_angle_deg"),
        (td, "max_theta_d_rad"),
    ] {
        match cal.to_camera() {
            Err(CameraError::Invalid { key: k, .. }) => assert_eq!(k, key),
            other => panic!("{key}: {other:?}"),
        }
    }
}

/// A ROS `camera_info` file (camera_calibration_parsers' layout) for a pinhole camera.
const ROS_PLUMB_BOB: &str = "image_width: 640
image_height: 480
camera_name: narrow_stereo
camera_matrix:
  rows: 3
  cols: 3
  data: [410.0, 0.0, 321.7, 0.0, 412.5, 236.2, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.28, 0.075, 0.0009, -0.0006, -0.008]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [410.0, 0, 321.7, 0, 0, 412.5, 236.2, 0, 0, 0, 1, 0]
";

#[test]
fn pinhole_calibrations_load_from_ros_opencv_and_toml() {
    let cal = CameraCalibration::from_opencv_yaml(ROS_PLUMB_BOB).unwrap();
    assert_eq!(cal.distortion_model, DistortionModel::PlumbBob);
    let cam = cal.to_camera().unwrap();
    assert_eq!(cam, plumb_bob());
    assert_eq!(cam.distortion().model_name(), "plumb_bob");
    // Written back and read again: the same camera (θ_max now stated).
    let again = CameraCalibration::from_opencv_yaml(&cal.to_opencv_yaml()).unwrap();
    assert_eq!(again.to_camera().unwrap(), cam);
    let stated = CameraCalibration::from_camera(&cam);
    let c2 = stated.to_camera().unwrap();
    assert_eq!(c2.distortion(), cam.distortion());
    assert!((c2.max_theta() - cam.max_theta()).abs() < 1e-12);
    // OpenCV's own calibration output: no model key, 8 coefficients → rational_polynomial.
    let opencv8 = "%YAML:1.0\n---\nimage_width: 1280\nimage_height: 720\n\
        camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n\
        \x20  data: [ 800., 0., 640.5, 0., 800., 359., 0., 0., 1. ]\n\
        distortion_coefficients: !!opencv-matrix\n   rows: 8\n   cols: 1\n   dt: d\n\
        \x20  data: [ 2.0, 0.5, 0.0004, 0.0007, 0.01, 2.3, 1.0, 0.1 ]\n";
    let cal = CameraCalibration::from_opencv_yaml(opencv8).unwrap();
    assert_eq!(cal.distortion_model, DistortionModel::RationalPolynomial);
    assert_eq!(cal.to_camera().unwrap(), rational());
    // TOML (a scenario's `[camera.intrinsics]`, or `--camera file.toml`).
    let toml_text = r#"
        K = [[410.0, 0.0, 321.7], [0.0, 412.5, 236.2], [0.0, 0.0, 1.0]]
        distortion_model = "plumb_bob"
        D = [-0.28, 0.075, 0.0009, -0.0006, -0.008]
        image_width = 640
        image_height = 480
    "#;
    let cal: CameraCalibration = toml::from_str(toml_text).unwrap();
    assert_eq!(cal.to_camera().unwrap(), plumb_bob());
    // Refusals name the key and the model.
    for (text, key, says) in [
        (
            toml_text.replace("-0.008]", "-0.008, 0, 0, 0, 0, 0, 0, 0]"),
            "D",
            "thin-prism",
        ),
        (
            toml_text.replace("-0.008]", "-0.008, 0, 0, 0, 0, 0, 0, 0, 0, 0]"),
            "D",
            "tilted",
        ),
        (
            toml_text.replace("-0.008]", "-0.008, 0.1]"),
            "D",
            "coefficients",
        ),
        (
            toml_text.replace(
                "image_height = 480",
                "image_height = 480\nmax_half_angle_deg = 95",
            ),
            "max_half_angle_deg",
            "90°",
        ),
    ] {
        let cal: CameraCalibration = toml::from_str(&text).unwrap();
        match cal.to_camera() {
            Err(CameraError::Invalid { key: k, reason }) => {
                assert_eq!(k, key, "{reason}");
                assert!(reason.contains(says), "{reason}");
            }
            other => panic!("{text}: {other:?}"),
        }
    }
    let e = toml::from_str::<CameraCalibration>(&toml_text.replace("plumb_bob", "thin_prism"))
        .unwrap_err();
    assert!(e.to_string().contains("distortion_model"), "{e}");
}

/// The camera models against OpenCV's own `projectPoints`, `fisheye.projectPoints` and
/// `undistortPoints` (an independent implementation), when `ALIGHT_PYTHON` names a Python with
/// `opencv-python-headless` (CI installs it).
#[test]
fn the_models_agree_with_opencv() {
    let Ok(python) = std::env::var("ALIGHT_PYTHON") else {
        eprintln!("note: ALIGHT_PYTHON is not set; the OpenCV comparison is skipped here");
        return;
    };
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scripts/opencv_camera_reference.py"
    );
    for (name, cam) in models() {
        let i = cam.intrinsics();
        let d = cam.distortion().coefficients();
        let fisheye = cam.distortion().model_name() == "equidistant";
        // Rays spread over the field of view (to 0.98 θ_max; OpenCV's fisheye is undefined past
        // 90°, so the fisheyes stop at 85°).
        let top = if fisheye {
            85f64.to_radians().min(0.98 * cam.max_theta())
        } else {
            0.98 * cam.max_theta()
        };
        let mut points = Vec::new();
        for a in 0..=12 {
            let theta = top * a as f64 / 12.0;
            for b in 0..16 {
                let phi = std::f64::consts::TAU * (b as f64 + 0.3) / 16.0;
                points.push(
                    Vector3::new(
                        theta.sin() * phi.cos(),
                        theta.sin() * phi.sin(),
                        theta.cos(),
                    ) * 2.5,
                );
            }
        }
        let mut input = format!(
            "{}\n{} {} {} {}\n{}\n",
            if fisheye { "fisheye" } else { "pinhole" },
            i.fx,
            i.fy,
            i.cx,
            i.cy,
            d.iter()
                .map(|v| format!("{v:e}"))
                .collect::<Vec<_>>()
                .join(" ")
        );
        for p in &points {
            input.push_str(&format!("{:e} {:e} {:e}\n", p.x, p.y, p.z));
        }
        let out = run_python(&python, script, &input);
        let mut worst_px: f64 = 0.0;
        let mut worst_ray: f64 = 0.0;
        for (line, p) in out.lines().zip(&points) {
            let v: Vec<f64> = line
                .split_whitespace()
                .map(|t| t.parse().unwrap())
                .collect();
            let ours = cam.project(p).unwrap();
            worst_px = worst_px.max((ours[0] - v[0]).hypot(ours[1] - v[1]));
            // OpenCV's undistortion of our pixel (normalised x, y) against our unprojection.
            if v.len() == 4 && !fisheye {
                let ray = cam.unproject(ours).unwrap();
                let theirs = Vector3::new(v[2], v[3], 1.0).normalize();
                worst_ray = worst_ray.max(angle(&ray, &theirs));
            }
        }
        assert_eq!(out.lines().count(), points.len(), "{name}: {out}");
        println!(
            "{name}: {} points, projection within {worst_px:.2e} px of OpenCV, unprojection within \
             {worst_ray:.2e} rad of undistortPoints",
            points.len()
        );
        assert!(worst_px < 1e-6, "{name}: {worst_px} px");
        // Both iterate to convergence (the script asks OpenCV for 1e-15).
        assert!(worst_ray < 1e-9, "{name}: {worst_ray} rad");
    }
}

fn run_python(python: &str, script: &str, input: &str) -> String {
    use std::io::Write;
    let mut child = std::process::Command::new(python)
        .arg(script)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("run the OpenCV reference script");
    child
        .stdin
        .take()
        .expect("a piped stdin")
        .write_all(input.as_bytes())
        .expect("write the points");
    let out = child.wait_with_output().expect("the script's output");
    assert!(out.status.success(), "OpenCV reference script failed");
    String::from_utf8(out.stdout).expect("UTF-8 output")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: Some(Box::new(proptest::test_runner::FileFailurePersistence::SourceParallel("proptest-regressions"))), rng_algorithm: proptest::test_runner::RngAlgorithm::ChaCha, rng_seed: proptest::test_runner::RngSeed::Fixed(0xca3_0001), ..ProptestConfig::default() })]

    #[test]
    fn prop_yaml_parser_never_panics(text in "[a-z_:!\\[\\], .0-9\n -]{0,200}") {
        let _ = CameraCalibration::from_opencv_yaml(&text).map(|c| c.to_camera());
        // Also mangled versions of a good file.
        let cut = text.len().min(OPENCV_YAML.len());
        let mangled = format!("{}{}", &OPENCV_YAML[..OPENCV_YAML.len() - cut], text);
        let _ = CameraCalibration::from_opencv_yaml(&mangled).map(|c| c.to_camera());
    }

    #[test]
    fn prop_rays_round_trip(theta_frac in 0.0f64..=1.0, phi in 0.0f64..std::f64::consts::TAU,
                            range in 0.01f64..100.0, mbzirc in any::<bool>()) {
        let cam = if mbzirc { Camera::mbzirc() } else { Camera::default() };
        let theta = theta_frac * cam.max_theta();
        let ray = Vector3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
        let px = cam.project(&(ray * range)).unwrap();
        let back = cam.unproject(px).unwrap();
        prop_assert!(angle(&back, &ray) <= 1e-9);
    }

    #[test]
    fn prop_pixels_round_trip(u in -20.0f64..772.0, v in -150.0f64..630.0,
                              k in prop::array::uniform4(-0.01f64..0.01)) {
        let cam = Camera::new(Default::default(), k, 752, 480, 85f64.to_radians());
        prop_assume!(cam.is_ok());
        let cam = cam.unwrap();
        if let Some(ray) = cam.unproject([u, v]) {
            let back = cam.project(&ray).unwrap();
            prop_assert!((back[0] - u).hypot(back[1] - v) <= 1e-6);
        } else {
            prop_assert!(!cam.in_valid_region([u, v]));
        }
    }
}
