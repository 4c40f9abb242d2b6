//! Public-API tests of the camera model, the undistortion table and calibration loading.

use alight_vision::{CameraError, FisheyeCalibration, FisheyeCamera, UndistortionTable};
use nalgebra::Vector3;
use proptest::prelude::*;

/// Angle between two directions, accurate also when they are nearly parallel (unlike acos).
fn angle(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

fn models() -> [(&'static str, FisheyeCamera); 2] {
    [
        ("equidistant", FisheyeCamera::default()),
        ("mbzirc", FisheyeCamera::mbzirc()),
    ]
}

/// Pixels on a grid of spacing `step` over the valid image circle (also outside the image).
fn circle_pixels(cam: &FisheyeCamera, step: f64) -> Vec<[f64; 2]> {
    let i = cam.intrinsics();
    let (ru, rv) = (i.fx * cam.max_theta_d(), i.fy * cam.max_theta_d());
    let mut out = Vec::new();
    let mut v = i.cy - rv;
    while v <= i.cy + rv {
        let mut u = i.cx - ru;
        while u <= i.cx + ru {
            if cam.in_valid_circle([u, v]) {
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
        let pixels = circle_pixels(&cam, 0.73);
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
        // Every pixel centre of the image inside the circle, too.
        for v in 0..cam.height() {
            for u in 0..cam.width() {
                let px = [u as f64, v as f64];
                if let Some(ray) = cam.unproject(px) {
                    let back = cam.project(&ray).unwrap();
                    assert!((back[0] - px[0]).hypot(back[1] - px[1]) <= 1e-6);
                } else {
                    assert!(!cam.in_valid_circle(px));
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
        let r = cam.intrinsics().fx * cam.max_theta_d() + 1e-3;
        assert!(cam
            .unproject([cam.intrinsics().cx + r, cam.intrinsics().cy])
            .is_none());
        assert!(cam.unproject([f64::NAN, 0.0]).is_none());
        assert!(cam
            .project(&Vector3::new(f64::INFINITY, 0.0, 1.0))
            .is_none());
        // In the circle but outside the image: projects, but not in the image.
        let t = 85f64.to_radians().min(cam.max_theta());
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
        UndistortionTable::new(&FisheyeCamera::default(), 0),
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
    let cal = FisheyeCalibration::from_opencv_yaml(OPENCV_YAML).unwrap();
    let cam = cal.to_camera().unwrap();
    let m = FisheyeCamera::mbzirc();
    assert_eq!(cam.intrinsics(), m.intrinsics());
    assert_eq!(cam.distortion(), m.distortion());
    assert!((cam.max_theta() - m.max_theta()).abs() < 1e-12);
    let again = FisheyeCalibration::from_opencv_yaml(&cal.to_opencv_yaml()).unwrap();
    assert_eq!(again.to_camera().unwrap().distortion(), cam.distortion());
    // ROS camera_info layout (no tags, 1 × 4 distortion).
    let ros =
        "image_width: 752\nimage_height: 480\ncamera_name: down\ndistortion_model: equidistant\n\
               camera_matrix:\n  rows: 3\n  cols: 3\n  data: [233, 0, 376, 0, 233, 240, 0, 0, 1]\n\
               distortion_coefficients:\n  rows: 1\n  cols: 4\n  data: [0, 0, 0, 0]\n";
    let cam = FisheyeCalibration::from_opencv_yaml(ros)
        .unwrap()
        .to_camera()
        .unwrap();
    assert_eq!(cam, FisheyeCamera::default());
}

fn yaml_error(text: &str) -> CameraError {
    match FisheyeCalibration::from_opencv_yaml(text).and_then(|c| c.to_camera().map(|_| c)) {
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
            "distortion_coefficients",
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
            format!("{OPENCV_YAML}distortion_model: plumb_bob\n"),
            "distortion_model",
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
        assert!(FisheyeCalibration::from_opencv_yaml(text).is_err());
    }
}

#[test]
fn bad_serde_calibrations_are_errors_naming_the_key() {
    let good = FisheyeCalibration::default();
    let mut skew = good.clone();
    skew.camera_matrix =
        alight_vision::CameraMatrix::Flat([233.0, 1.0, 376.0, 0.0, 233.0, 240.0, 0.0, 0.0, 1.0]);
    let mut d = good.clone();
    d.distortion = [f64::INFINITY, 0.0, 0.0, 0.0];
    let mut w = good.clone();
    w.image_width = 0;
    let mut a = good.clone();
    a.max_half_angle_deg = 200.0;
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

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: Some(Box::new(proptest::test_runner::FileFailurePersistence::SourceParallel("proptest-regressions"))), rng_algorithm: proptest::test_runner::RngAlgorithm::ChaCha, rng_seed: proptest::test_runner::RngSeed::Fixed(0xca3_0001), ..ProptestConfig::default() })]

    #[test]
    fn prop_yaml_parser_never_panics(text in "[a-z_:!\\[\\], .0-9\n -]{0,200}") {
        let _ = FisheyeCalibration::from_opencv_yaml(&text).map(|c| c.to_camera());
        // Also mangled versions of a good file.
        let cut = text.len().min(OPENCV_YAML.len());
        let mangled = format!("{}{}", &OPENCV_YAML[..OPENCV_YAML.len() - cut], text);
        let _ = FisheyeCalibration::from_opencv_yaml(&mangled).map(|c| c.to_camera());
    }

    #[test]
    fn prop_rays_round_trip(theta_frac in 0.0f64..=1.0, phi in 0.0f64..std::f64::consts::TAU,
                            range in 0.01f64..100.0, mbzirc in any::<bool>()) {
        let cam = if mbzirc { FisheyeCamera::mbzirc() } else { FisheyeCamera::default() };
        let theta = theta_frac * cam.max_theta();
        let ray = Vector3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
        let px = cam.project(&(ray * range)).unwrap();
        let back = cam.unproject(px).unwrap();
        prop_assert!(angle(&back, &ray) <= 1e-9);
    }

    #[test]
    fn prop_pixels_round_trip(u in -20.0f64..772.0, v in -150.0f64..630.0,
                              k in prop::array::uniform4(-0.01f64..0.01)) {
        let cam = FisheyeCamera::new(Default::default(), k, 752, 480, 85f64.to_radians());
        prop_assume!(cam.is_ok());
        let cam = cam.unwrap();
        if let Some(ray) = cam.unproject([u, v]) {
            let back = cam.project(&ray).unwrap();
            prop_assert!((back[0] - u).hypot(back[1] - v) <= 1e-6);
        } else {
            prop_assert!(!cam.in_valid_circle([u, v]));
        }
    }
}
