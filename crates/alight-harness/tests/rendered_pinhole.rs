//! The renderer and the detector with a pinhole camera (OpenCV `plumb_bob`, barrel distortion)
//! in place of the fisheye: the same code path a user's calibrated ordinary camera takes. The
//! pad is found where the whole ring is in view, and the detection's ray (the camera's iterative
//! unprojection) points at the pad's centre.

use alight_msgs::{CarState, Quat, Time, UavState, Vec3};
use alight_render::{RenderConfig, Renderer};
use alight_vision::{
    Camera, CameraCalibration, CameraMount, Detector, DetectorConfig, DistortionModel,
};

fn camera() -> Camera {
    let cal = CameraCalibration {
        camera_matrix: alight_vision::CameraMatrix::Rows([
            [400.0, 0.0, 322.0],
            [0.0, 401.0, 238.5],
            [0.0, 0.0, 1.0],
        ]),
        distortion_model: DistortionModel::PlumbBob,
        distortion: vec![-0.25, 0.06, 0.0008, -0.0005, -0.006],
        image_width: 640,
        image_height: 480,
        ..CameraCalibration::default()
    };
    cal.to_camera().expect("a valid plumb_bob calibration")
}

#[test]
fn a_pinhole_camera_sees_and_points_at_the_pad() {
    let camera = camera();
    let mount = CameraMount::default();
    let mut renderer =
        Renderer::new(&RenderConfig::default(), &camera, &mount, None, 7).expect("valid");
    let (w, h) = (camera.width(), camera.height());
    let mut detector = Detector::new(&DetectorConfig::default(), w, h).expect("valid");
    let mut image = vec![0u8; (w * h) as usize];
    let pad_z = 1.5;
    let (mut tried, mut found, mut wrong) = (0u32, 0u32, 0u32);
    let mut worst_ray_m: f64 = 0.0;
    let mut k = 0i64;
    for height in [2.5, 4.0, 6.0, 8.0] {
        for off_deg in [0.0f64, 12.0, 24.0] {
            for az_k in 0..8 {
                k += 1;
                let az = std::f64::consts::TAU * f64::from(az_k) / 8.0;
                let uav = UavState {
                    q_wb: Quat::from_axis_angle(&Vec3::z_axis(), 0.3),
                    ..UavState::at_rest(Vec3::new(0.0, 0.0, pad_z + height))
                };
                let d = height * off_deg.to_radians().tan();
                let car = CarState {
                    p_w: Vec3::new(d * az.cos(), d * az.sin(), pad_z),
                    heading: 0.7 * f64::from(az_k),
                    curvature: 0.0,
                    speed: 0.0,
                    accel: 0.0,
                };
                let Some(truth) = renderer
                    .pattern_truth(&uav, &car)
                    .filter(|t| t.in_view_fraction >= 1.0)
                else {
                    continue;
                };
                renderer
                    .render(Time::from_millis(100 * k), &uav, Some(&car), &mut image)
                    .expect("renders");
                tried += 1;
                let Some(det) = detector.detect(&image, Some(height), &camera) else {
                    continue;
                };
                let [u, v] = truth.centre_px;
                let e = (det.centre_px[0] - u).hypot(det.centre_px[1] - v);
                if e > (0.2 * truth.ring_diameter_px).max(4.0) {
                    wrong += 1;
                    continue;
                }
                found += 1;
                // The detection's ray, carried to the pad plane, lands near the pad's centre.
                let ray = camera
                    .unproject(det.centre_px)
                    .expect("in the valid region");
                let truth_ray = camera
                    .unproject(truth.centre_px)
                    .expect("in the valid region");
                let miss = ray.into_inner() * (height / ray.z)
                    - truth_ray.into_inner() * (height / truth_ray.z);
                worst_ray_m = worst_ray_m.max(miss.norm());
            }
        }
    }
    println!(
        "pinhole: {found} of {tried} full views found, {wrong} elsewhere; worst ray miss at the \
         pad plane {worst_ray_m:.3} m"
    );
    assert!(tried >= 60, "{tried}");
    assert!(
        f64::from(found) >= 0.95 * f64::from(tried),
        "{found}/{tried}"
    );
    assert_eq!(wrong, 0);
    assert!(worst_ray_m < 0.05, "{worst_ray_m}");
}
