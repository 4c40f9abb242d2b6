//! The detector on rendered frames with the pattern near the image border at low height, where
//! the fisheye squeezes the ring (minor axis under the small regime's 30 px, major axis over it)
//! and the border often cuts it: such rings hold a cross as large as their major axis, which the
//! medium regime's local view confirms when the small regime's four areas fail.

use alight_msgs::{CarState, Quat, Time, UavState, Vec3};
use alight_sim::render::{RenderConfig, Renderer};
use alight_vision::{CameraMount, Detector, DetectorConfig, FisheyeCamera};

#[test]
fn patterns_squeezed_at_the_image_border_are_found() {
    let camera = FisheyeCamera::default();
    let mount = CameraMount::default();
    let mut renderer =
        Renderer::new(&RenderConfig::default(), &camera, &mount, None, 7).expect("valid");
    let (w, h) = (camera.width(), camera.height());
    let mut detector = Detector::new(&DetectorConfig::default(), w, h).expect("valid");
    let mut image = vec![0u8; (w * h) as usize];
    let pad_z = 1.5;
    let (mut tried, mut found) = (0u32, 0u32);
    let mut k = 0u64;
    for height in [1.4, 1.6, 1.8] {
        for off_deg in [56.0f64, 60.0, 64.0, 68.0] {
            for az_k in 0..12 {
                k += 1;
                let az = std::f64::consts::TAU * az_k as f64 / 12.0;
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
    // 109 of 111 with the medium fallback, 103 without it.
    assert!(
        found as f64 >= 0.95 * tried as f64,
        "found {found} of {tried}"
    );
}
