//! The detector on rendered frames with the pattern near the image border at low height, where
//! the fisheye squeezes the ring (minor axis under the small regime's 30 px, major axis over it)
//! and the border often cuts it: such rings hold a cross as large as their major axis, which the
//! medium regime's local view confirms when the small regime's four areas fail; and rings cut by
//! the top or bottom border with the pattern's centre near it or beyond it.

use alight_msgs::{CarState, Quat, Time, UavState, Vec3};
use alight_sim::render::{RenderConfig, Renderer};
use alight_vision::{CameraMount, Detector, DetectorConfig, FisheyeCamera};

/// The pad `off_deg` off the nadir seen from `height` above it, at azimuth `az_k` of `of`, its
/// heading turned with it (a level UAV yawed 0.3 rad, the pad 1.5 m up).
fn pose(height: f64, off_deg: f64, az_k: u32, of: u32) -> (UavState, CarState) {
    let pad_z = 1.5;
    let az = std::f64::consts::TAU * az_k as f64 / of as f64;
    let uav = UavState {
        q_wb: Quat::from_axis_angle(&Vec3::z_axis(), 0.3),
        ..UavState::at_rest(Vec3::new(0.0, 0.0, pad_z + height))
    };
    let d = height * off_deg.to_radians().tan();
    let car = CarState {
        p_w: Vec3::new(d * az.cos(), d * az.sin(), pad_z),
        heading: 0.7 * az_k as f64,
        curvature: 0.0,
        speed: 0.0,
        accel: 0.0,
    };
    (uav, car)
}

#[test]
fn patterns_squeezed_at_the_image_border_are_found() {
    let camera = FisheyeCamera::default();
    let mount = CameraMount::default();
    let mut renderer =
        Renderer::new(&RenderConfig::default(), &camera, &mount, None, 7).expect("valid");
    let (w, h) = (camera.width(), camera.height());
    let mut detector = Detector::new(&DetectorConfig::default(), w, h).expect("valid");
    let mut image = vec![0u8; (w * h) as usize];
    let (mut tried, mut found) = (0u32, 0u32);
    let mut k = 0u64;
    for height in [1.4, 1.6, 1.8] {
        for off_deg in [56.0f64, 60.0, 64.0, 68.0] {
            for az_k in 0..12 {
                k += 1;
                let (uav, car) = pose(height, off_deg, az_k, 12);
                let Some(truth) = renderer.pattern_truth(&uav, &car) else {
                    continue;
                };
                // The centre in the image, and the ring squeezed (the truth's diameter is the
                // mean over directions: about the geometric mean of the axes).
                if !camera.in_image(truth.centre_px) || truth.ring_diameter_px < 30.0 {
                    continue;
                }
                let t = Time::from_millis(100 * k as i64);
                renderer
                    .render(t, &uav, Some(&car), &mut image)
                    .expect("renders");
                tried += 1;
                if let Some(det) = detector.detect(&image, Some(height), &camera) {
                    let e = (det.centre_px[0] - truth.centre_px[0])
                        .hypot(det.centre_px[1] - truth.centre_px[1]);
                    found += u32::from(e <= (0.2 * truth.ring_diameter_px).max(4.0));
                }
            }
        }
    }
    println!("found {found} of {tried}");
    assert!(tried >= 60, "only {tried} frames");
    // 110 of 111 (109 before the tolerance for rings cut by the border), 103 without the medium
    // fallback.
    assert!(
        found as f64 >= 0.95 * tried as f64,
        "found {found} of {tried}"
    );
}

/// Rendered frames 1.0–1.4 m above the pad with the pattern's centre within 25 px of the image's
/// top or bottom border (inside or beyond it) and the ring cut by the border: the number of
/// detections at the pattern and of detections elsewhere.
fn border_cut_rings(detector_config: &DetectorConfig) -> (u32, u32, u32) {
    let camera = FisheyeCamera::default();
    let mount = CameraMount::default();
    let mut renderer =
        Renderer::new(&RenderConfig::default(), &camera, &mount, None, 11).expect("valid");
    let (w, h) = (camera.width(), camera.height());
    let mut detector = Detector::new(detector_config, w, h).expect("valid");
    let mut image = vec![0u8; (w * h) as usize];
    let (mut tried, mut found, mut wrong) = (0u32, 0u32, 0u32);
    let mut k = 0u64;
    for height in [1.0, 1.2, 1.4] {
        for off_deg in [50.0f64, 53.0, 56.0, 59.0, 62.0] {
            for az_k in 0..24 {
                k += 1;
                let (uav, car) = pose(height, off_deg, az_k, 24);
                let Some(truth) = renderer.pattern_truth(&uav, &car) else {
                    continue;
                };
                let [u, v] = truth.centre_px;
                let near_border =
                    (-25.0..25.0).contains(&v) || (h as f64 - 25.0..h as f64 + 25.0).contains(&v);
                if !near_border || !(0.0..w as f64).contains(&u) || truth.in_view_fraction < 0.3 {
                    continue;
                }
                let t = Time::from_millis(100 * k as i64);
                renderer
                    .render(t, &uav, Some(&car), &mut image)
                    .expect("renders");
                tried += 1;
                if let Some(det) = detector.detect(&image, Some(height), &camera) {
                    let e = (det.centre_px[0] - u).hypot(det.centre_px[1] - v);
                    if e <= (0.2 * truth.ring_diameter_px).max(4.0) {
                        found += 1;
                    } else {
                        wrong += 1;
                    }
                }
            }
        }
    }
    (tried, found, wrong)
}

/// A ring cut by the border is fitted to part of its outline, its centre off by up to a third of
/// its semi-major axis: the cross's crossing is accepted farther from it there.
#[test]
fn rings_cut_by_the_image_border_are_found() {
    let (tried, found, wrong) = border_cut_rings(&DetectorConfig::default());
    println!("found {found} of {tried}, {wrong} elsewhere");
    assert!(tried >= 40, "only {tried} frames");
    // 62 of 85 (1 elsewhere); 44 with the crossing held to the semi-minor axis's tolerance.
    assert!(
        found as f64 >= 0.65 * tried as f64,
        "found {found} of {tried}"
    );
    assert!(wrong <= 2, "{wrong} detections away from the pattern");
}
