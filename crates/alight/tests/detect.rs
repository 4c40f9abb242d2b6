//! `alight detect` on image files: a rendered frame with the pattern, one without, a garbage file
//! and an odd-sized image in one call — the bad files are errors, the others still processed.
#![allow(clippy::unwrap_used)]

use alight_msgs::{CarState, Quat, Time, UavState, Vec3};
use alight_render::{RenderConfig, Renderer};
use alight_vision::{CameraMount, FisheyeCamera};
use std::process::Command;

fn frame(uav_p: Vec3, car_p: Vec3) -> image::GrayImage {
    let camera = FisheyeCamera::default();
    let mut renderer = Renderer::new(
        &RenderConfig::default(),
        &camera,
        &CameraMount::default(),
        None,
        4,
    )
    .unwrap();
    let mut uav = UavState::at_rest(uav_p);
    uav.q_wb = Quat::identity();
    let car = CarState {
        p_w: car_p,
        heading: 0.3,
        curvature: 0.0,
        speed: 4.0,
        accel: 0.0,
    };
    let mut buf = vec![0u8; (camera.width() * camera.height()) as usize];
    renderer
        .render(Time::from_secs_f64(1.0), &uav, Some(&car), &mut buf)
        .unwrap();
    image::GrayImage::from_raw(camera.width(), camera.height(), buf).unwrap()
}

#[test]
fn detect_processes_every_file_and_reports_bad_ones() {
    let dir = std::env::temp_dir().join(format!("alight-detect-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let with = dir.join("with.png");
    frame(Vec3::new(0.0, 0.0, 5.5), Vec3::new(0.0, 0.0, 1.5))
        .save(&with)
        .unwrap();
    let without = dir.join("without.png");
    frame(Vec3::new(0.0, 0.0, 5.5), Vec3::new(60.0, 0.0, 1.5))
        .save(&without)
        .unwrap();
    let garbage = dir.join("garbage.png");
    std::fs::write(&garbage, b"not a png at all").unwrap();
    let small = dir.join("small.png");
    image::GrayImage::new(64, 48).save(&small).unwrap();
    let annotate = dir.join("annotated");
    let out = Command::new(env!("CARGO_BIN_EXE_alight"))
        .args(["detect", "--json", "--height", "4.0", "--annotate"])
        .arg(&annotate)
        .args([&with, &garbage, &without, &small])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "bad files make the exit code 1");
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 4, "one line per file");
    let d = &lines[0]["detection"];
    assert!(d.is_object(), "pattern found: {}", lines[0]);
    let (u, v) = (
        d["centre_px"][0].as_f64().unwrap(),
        d["centre_px"][1].as_f64().unwrap(),
    );
    assert!(
        (u - 376.0).abs() < 3.0 && (v - 240.0).abs() < 3.0,
        "centre ({u}, {v})"
    );
    assert!(lines[1]["error"]
        .as_str()
        .unwrap()
        .contains("cannot read image"));
    assert!(lines[2]["detection"].is_null() && lines[2]["error"].is_null());
    assert!(
        lines[2]["last_stage"].is_string(),
        "a miss says how far it got: {}",
        lines[2]
    );
    // Another size without a calibration: processed in pixel space (an ideal pinhole).
    assert!(lines[3]["error"].is_null(), "{}", lines[3]);
    assert_eq!(lines[3]["camera_model"], "pinhole_centred");
    assert!(lines[0]["time_ms"].as_f64().unwrap() > 0.0);
    // The default fisheye and a height: the pad 4 m ahead, straight below.
    let p = &lines[0]["pad_in_camera_m"];
    assert!(
        p[0].as_f64().unwrap().abs() < 0.1 && (p[2].as_f64().unwrap() - 4.0).abs() < 1e-9,
        "{p}"
    );
    assert!(annotate.join("with.annotated.png").exists());
    assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
    // With a calibration, an image of another size is an error naming both sizes.
    let out = Command::new(env!("CARGO_BIN_EXE_alight"))
        .args(["detect", "--json", "--camera", "mbzirc"])
        .arg(&small)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let line: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&out.stdout).trim()).unwrap();
    assert!(line["error"].as_str().unwrap().contains("64×48"), "{line}");
}

/// A ROS `camera_info` calibration of a pinhole (`plumb_bob`) on a real 640 × 360 frame: the
/// detection carries a 3-D position, and it projects back onto the detected centre through the
/// same calibration.
#[test]
fn detect_reads_a_ros_pinhole_calibration() {
    let dir = std::env::temp_dir().join(format!("alight-detect-ros-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let yaml = "image_width: 640\nimage_height: 360\ncamera_name: down\n\
        camera_matrix:\n  rows: 3\n  cols: 3\n  data: [370.0, 0.0, 319.5, 0.0, 371.0, 179.5, 0.0, 0.0, 1.0]\n\
        distortion_model: plumb_bob\n\
        distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [-0.05, 0.01, 0.001, -0.0005, 0.0]\n";
    let cal_path = dir.join("down.yaml");
    std::fs::write(&cal_path, yaml).unwrap();
    let frame = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/mbzirc-real-sample/new_target_2/frame0503.jpg"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_alight"))
        .args(["detect", "--json", "--height", "3.0", "--camera"])
        .arg(&cal_path)
        .arg(frame)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let line: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&out.stdout).trim()).unwrap();
    assert_eq!(line["distortion_model"], "plumb_bob", "{line}");
    assert_eq!(line["camera_model"], "calibration");
    let c = &line["detection"]["centre_px"];
    let centre = [c[0].as_f64().unwrap(), c[1].as_f64().unwrap()];
    let p = &line["pad_in_camera_m"];
    let pad = alight_msgs::Vec3::new(
        p[0].as_f64().unwrap(),
        p[1].as_f64().unwrap(),
        p[2].as_f64().unwrap(),
    );
    assert!((pad.z - 3.0).abs() < 1e-9, "{line}");
    let camera = alight_vision::CameraCalibration::from_opencv_yaml(yaml)
        .unwrap()
        .to_camera()
        .unwrap();
    let back = camera.project(&pad).unwrap();
    assert!(
        (back[0] - centre[0]).hypot(back[1] - centre[1]) < 1e-6,
        "{back:?} vs {centre:?}"
    );
    // Without the calibration the same frame is detected in pixel space: no 3-D position.
    let out = Command::new(env!("CARGO_BIN_EXE_alight"))
        .args(["detect", "--json", "--height", "3.0"])
        .arg(frame)
        .output()
        .unwrap();
    let line: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&out.stdout).trim()).unwrap();
    assert!(
        line["detection"].is_object() && line["pad_in_camera_m"].is_null(),
        "{line}"
    );
}
