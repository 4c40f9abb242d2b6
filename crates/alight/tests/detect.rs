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
    // Another size without a calibration: processed in pixel space (a pinhole stand-in).
    assert!(lines[3]["error"].is_null(), "{}", lines[3]);
    assert_eq!(lines[3]["camera_model"], "pinhole_stand_in");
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
