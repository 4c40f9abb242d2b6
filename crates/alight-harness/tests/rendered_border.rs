//! The detector on rendered frames with the pattern near the image border at low height, where
//! the fisheye squeezes the ring (minor axis under the small regime's 30 px, major axis over it)
//! and the border often cuts it: such rings hold a cross as large as their major axis, which the
//! medium regime's local view confirms when the small regime's four areas fail; and rings cut by
//! the top or bottom border with the pattern's centre near it or beyond it.

use alight_msgs::{CarState, Quat, Time, UavState, Vec3};
use alight_render::{PatternTruth, RenderConfig, Renderer};
use alight_vision::{CameraMount, Detector, DetectorConfig, FisheyeCamera};

/// What a sweep of poses gave: frames rendered, detections at the pattern (within max(4 px,
/// 0.2 × the ring's diameter) of its true centre), detections elsewhere.
#[derive(Debug, Default)]
struct Sweep {
    tried: u32,
    found: u32,
    wrong: u32,
}

/// The default camera at every pose: heights `heights` above the pad, the pad
/// `off_deg` off the nadir at `azimuths` evenly spaced azimuths (its heading turned with it; a
/// level UAV yawed 0.3 rad, the pad 1.5 m up), rendered with seed `seed` and detected, of the
/// frames whose truth `keep` accepts.
fn sweep(
    seed: u64,
    heights: &[f64],
    off_deg: &[f64],
    azimuths: u32,
    keep: impl Fn(&PatternTruth) -> bool,
) -> Sweep {
    let camera = FisheyeCamera::default();
    let mount = CameraMount::default();
    let mut renderer =
        Renderer::new(&RenderConfig::default(), &camera, &mount, None, seed).expect("valid");
    let (w, h) = (camera.width(), camera.height());
    let mut detector = Detector::new(&DetectorConfig::default(), w, h).expect("valid");
    let mut image = vec![0u8; (w * h) as usize];
    let pad_z = 1.5;
    let mut out = Sweep::default();
    let mut k = 0u64;
    for &height in heights {
        for &off in off_deg {
            for az_k in 0..azimuths {
                k += 1;
                let az = std::f64::consts::TAU * az_k as f64 / azimuths as f64;
                let uav = UavState {
                    q_wb: Quat::from_axis_angle(&Vec3::z_axis(), 0.3),
                    ..UavState::at_rest(Vec3::new(0.0, 0.0, pad_z + height))
                };
                let d = height * off.to_radians().tan();
                let car = CarState {
                    p_w: Vec3::new(d * az.cos(), d * az.sin(), pad_z),
                    heading: 0.7 * az_k as f64,
                    curvature: 0.0,
                    speed: 0.0,
                    accel: 0.0,
                };
                let Some(truth) = renderer.pattern_truth(&uav, &car).filter(&keep) else {
                    continue;
                };
                let t = Time::from_millis(100 * k as i64);
                renderer
                    .render(t, &uav, Some(&car), &mut image)
                    .expect("renders");
                out.tried += 1;
                if let Some(det) = detector.detect(&image, Some(height), &camera) {
                    let [u, v] = truth.centre_px;
                    let e = (det.centre_px[0] - u).hypot(det.centre_px[1] - v);
                    if e <= (0.2 * truth.ring_diameter_px).max(4.0) {
                        out.found += 1;
                    } else {
                        out.wrong += 1;
                    }
                }
            }
        }
    }
    out
}

#[test]
fn patterns_squeezed_at_the_image_border_are_found() {
    let camera = FisheyeCamera::default();
    // The centre in the image, and the ring squeezed (the truth's diameter is the mean over
    // directions: about the geometric mean of the axes).
    let s = sweep(7, &[1.4, 1.6, 1.8], &[56.0, 60.0, 64.0, 68.0], 12, |t| {
        camera.in_image(t.centre_px) && t.ring_diameter_px >= 30.0
    });
    println!("{s:?}");
    assert!(s.tried >= 60, "only {} frames", s.tried);
    // 110 of 111 (109 before the tolerance for rings cut by the border), 103 without the medium
    // fallback.
    assert!(s.found as f64 >= 0.95 * s.tried as f64, "{s:?}");
}

/// Rendered frames 1.0–1.4 m above the pad with the pattern's centre within 25 px of the image's
/// top or bottom border (inside or beyond it) and the ring cut by the border. Such a ring is
/// fitted to part of its outline, its centre off by up to a third of its semi-major axis: the
/// cross's crossing is accepted farther from it there.
#[test]
fn rings_cut_by_the_image_border_are_found() {
    let camera = FisheyeCamera::default();
    let (w, h) = (camera.width() as f64, camera.height() as f64);
    let s = sweep(
        11,
        &[1.0, 1.2, 1.4],
        &[50.0, 53.0, 56.0, 59.0, 62.0],
        24,
        |t| {
            let [u, v] = t.centre_px;
            let near_border = (-25.0..25.0).contains(&v) || (h - 25.0..h + 25.0).contains(&v);
            near_border && (0.0..w).contains(&u) && t.in_view_fraction >= 0.3
        },
    );
    println!("{s:?}");
    assert!(s.tried >= 40, "only {} frames", s.tried);
    // 62 of 85 (1 elsewhere); 44 with the crossing held to the semi-minor axis's tolerance.
    assert!(s.found as f64 >= 0.65 * s.tried as f64, "{s:?}");
    assert!(s.wrong <= 2, "{s:?}");
}
