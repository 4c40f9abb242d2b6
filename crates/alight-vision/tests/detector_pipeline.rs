//! Detector and localizer on synthetic frames drawn by a small test-only rasteriser through the
//! fisheye camera model (no renderer dependency).
#![allow(clippy::unwrap_used)]

use alight_msgs::{Quat, Time, UavState, Vec3};
use alight_vision::detector::localize;
use alight_vision::{
    pad_detection, CameraMount, Detection, Detector, DetectorConfig, DetectorError, FisheyeCamera,
    Regime,
};

const W: usize = 752;
const H: usize = 480;
const PAD_Z: f64 = 1.5;

/// What is drawn on the pad.
#[derive(Clone, Copy, PartialEq)]
enum Content {
    Full,
    SquareOnly,
    RingOnly,
    CrossOnly,
    /// The full pattern with a shadow bar (the UAV's arm) joining the ring to the border.
    Shadowed,
    /// The full pattern with a broad shadow (a structure's) across part of the ring: white is
    /// darkened to 90 in the strip 0.05 m < x < 0.45 m.
    StructureShadow,
    /// No pattern: two roads (3 m wide, white 0.15 m edge lines) crossing at 60° at the pad's
    /// place, as under the figure 8's crossing where the UAV waits.
    RoadCrossing,
}

/// Shade of a pad-local point (m), or `None` outside the white square.
fn pattern(x: f64, y: f64, content: Content) -> Option<f64> {
    const WHITE: f64 = 230.0;
    const BLACK: f64 = 25.0;
    if content == Content::RoadCrossing {
        let (s, c) = 60f64.to_radians().sin_cos();
        let line = |d: f64| ((d.abs() - 1.5).abs() <= 0.075).then_some(WHITE);
        return line(y)
            .or(line(-s * x + c * y))
            .or_else(|| (y.abs() < 1.5 || (-s * x + c * y).abs() < 1.5).then_some(70.0));
    }
    if x.abs() > 0.75 || y.abs() > 0.75 {
        return None;
    }
    let square_border = x.abs() > 0.65 || y.abs() > 0.65;
    let r = x.hypot(y);
    let ring = (0.4..=0.5).contains(&r);
    let (u, v) = ((x + y) / 2f64.sqrt(), (x - y) / 2f64.sqrt());
    let cross = (v.abs() <= 0.05 && u.abs() <= 0.38) || (u.abs() <= 0.05 && v.abs() <= 0.38);
    let shadow = y.abs() <= 0.03 && x >= 0.3;
    let dark = match content {
        Content::Full => square_border || ring || cross,
        Content::Shadowed if shadow && !(square_border || ring || cross) => return Some(70.0),
        Content::Shadowed => square_border || ring || cross,
        Content::StructureShadow
            if !(square_border || ring || cross) && (0.05..0.45).contains(&x) =>
        {
            return Some(90.0)
        }
        Content::StructureShadow => square_border || ring || cross,
        Content::SquareOnly => square_border,
        Content::RingOnly => ring,
        Content::CrossOnly => cross,
        Content::RoadCrossing => false,
    };
    // The "alone" variants draw their element on the ground colour, without the white square.
    if matches!(content, Content::RingOnly | Content::CrossOnly) && !dark {
        return None;
    }
    Some(if dark { BLACK } else { WHITE })
}

struct Scene {
    uav: UavState,
    pad_xy: [f64; 2],
    pad_yaw: f64,
    content: Content,
}

fn lcg(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*state >> 33) as f64) / (1u64 << 31) as f64
}

/// Draw `scene` (2 × 2 supersampling, ground grey 110 ± noise, black outside the lens circle).
fn render(scene: &Scene, cam: &FisheyeCamera, mount: &CameraMount, seed: u64) -> Vec<u8> {
    let mut img = vec![0u8; W * H];
    let mut rng = seed.wrapping_add(17);
    let (s, c) = scene.pad_yaw.sin_cos();
    for v in 0..H {
        for u in 0..W {
            let mut acc = 0.0;
            let mut n = 0.0;
            for (du, dv) in [(-0.25, -0.25), (0.25, -0.25), (-0.25, 0.25), (0.25, 0.25)] {
                let px = [u as f64 + du, v as f64 + dv];
                n += 1.0;
                let Some(ray) = mount.pixel_to_world_ray(cam, &scene.uav, px) else {
                    continue;
                };
                let shade = match ray.intersect_horizontal_plane(PAD_Z) {
                    Some(p) => {
                        let (dx, dy) = (p.x - scene.pad_xy[0], p.y - scene.pad_xy[1]);
                        let (lx, ly) = (c * dx + s * dy, -s * dx + c * dy);
                        pattern(lx, ly, scene.content).unwrap_or(110.0)
                    }
                    None => 140.0, // sky / horizon
                };
                acc += shade;
            }
            let noise = (lcg(&mut rng) - 0.5) * 16.0;
            img[v * W + u] = (acc / n + noise).clamp(0.0, 255.0) as u8;
        }
    }
    img
}

fn uav_at(height_above_pad: f64, roll: f64, pitch: f64) -> UavState {
    // Camera 0.1 m below the CoM (default mount).
    UavState {
        q_wb: Quat::from_euler_angles(roll, pitch, 0.3),
        ..UavState::at_rest(Vec3::new(0.0, 0.0, PAD_Z + height_above_pad + 0.1))
    }
}

struct Case {
    h: f64,
    roll: f64,
    pitch: f64,
    pad_xy: [f64; 2],
    yaw: f64,
}

fn case(h: f64) -> Case {
    Case {
        h,
        roll: 0.0,
        pitch: 0.0,
        pad_xy: [0.0, 0.0],
        yaw: 0.2,
    }
}

fn run(c: &Case, content: Content, seed: u64) -> (Option<Detection>, Option<[f64; 2]>, UavState) {
    let cam = FisheyeCamera::default();
    let mount = CameraMount::default();
    let uav = uav_at(c.h, c.roll, c.pitch);
    let scene = Scene {
        uav,
        pad_xy: c.pad_xy,
        pad_yaw: c.yaw,
        content,
    };
    let img = render(&scene, &cam, &mount, seed);
    let mut det = Detector::new(&DetectorConfig::default(), W as u32, H as u32).unwrap();
    let truth = mount.world_to_pixel(&cam, &uav, &Vec3::new(c.pad_xy[0], c.pad_xy[1], PAD_Z));
    (det.detect(&img, Some(c.h), &cam), truth, uav)
}

fn expect_detection(c: &Case, regime: Regime) -> Detection {
    expect_detection_of(c, Content::Full, regime)
}

fn expect_detection_of(c: &Case, content: Content, regime: Regime) -> Detection {
    let (d, truth, _) = run(c, content, 1);
    let truth = truth.unwrap();
    let d = d.unwrap_or_else(|| panic!("no detection at h = {} ({:?})", c.h, truth));
    let err = (d.centre_px[0] - truth[0]).hypot(d.centre_px[1] - truth[1]);
    println!(
        "h = {:.2} m: {:?}, minor {:.1} px, centre error {:.2} px, confidence {:.2}",
        c.h,
        d.regime,
        d.ellipse.minor_axis_px(),
        err,
        d.confidence
    );
    assert_eq!(d.regime, regime, "h = {}: {d:?}", c.h);
    assert!(
        err <= 2.0,
        "h = {}: error {err:.2} px, {d:?} vs {truth:?}",
        c.h
    );
    d
}

#[test]
fn small_regime_far_away() {
    for h in [8.5, 10.0] {
        expect_detection(&case(h), Regime::Small);
    }
}

#[test]
fn medium_regime() {
    for h in [1.8, 2.5, 4.0, 6.0] {
        expect_detection(&case(h), Regime::Medium);
    }
}

#[test]
fn large_regime_close() {
    for h in [0.9, 1.2] {
        expect_detection(&case(h), Regime::Large);
    }
}

#[test]
fn tilted_and_off_centre() {
    let c = Case {
        roll: 0.15,
        pitch: -0.1,
        pad_xy: [1.0, 0.6],
        ..case(4.0)
    };
    expect_detection(&c, Regime::Medium);
    let c = Case {
        roll: -0.1,
        pitch: 0.12,
        pad_xy: [-0.8, 1.2],
        yaw: 1.0,
        ..case(6.5)
    };
    expect_detection(&c, Regime::Medium);
    let c = Case {
        roll: 0.05,
        pitch: 0.05,
        pad_xy: [0.15, -0.1],
        ..case(1.1)
    };
    expect_detection(&c, Regime::Large);
}

#[test]
fn large_regime_with_the_ring_clipped_by_the_image_border() {
    // Ring ~330 px across, centre ~120 px below the image centre: its bottom leaves the image.
    let c = Case {
        pad_xy: [-0.38, 0.05],
        ..case(0.7)
    };
    let d = expect_detection(&c, Regime::Large);
    println!("clipped ring: {d:?}");
}

#[test]
fn a_shadow_joining_the_ring_to_the_border_does_not_hide_the_ring() {
    // The ring's outer contour merges with the border's: found from its inner edge or as an arc.
    for h in [2.0, 3.0, 5.0] {
        expect_detection_of(&case(h), Content::Shadowed, Regime::Medium);
    }
}

#[test]
fn far_off_the_axis_and_foreshortened() {
    // 60° off the nadir: the ring is squeezed to a minor/major ratio near 0.4, and the global
    // undistorted view would stretch the skeleton several times; the local view keeps it straight.
    for h in [1.3, 1.6] {
        let c = Case {
            pad_xy: [0.0, h * 60f64.to_radians().tan()],
            ..case(h)
        };
        let d = expect_detection(&c, Regime::Medium);
        assert!(
            d.ellipse.semi_axes[1] / d.ellipse.semi_axes[0] < 0.5,
            "{d:?}"
        );
    }
}

#[test]
fn a_structure_shadow_across_a_small_ring() {
    // The shadow's edges cut slivers off the quadrants; four similar areas remain.
    for h in [8.0, 9.0, 10.0] {
        expect_detection_of(&case(h), Content::StructureShadow, Regime::Small);
    }
}

#[test]
fn a_road_crossing_is_not_a_cross() {
    // The ring-less large-regime search looks for two pairs of parallel borders crossing: the
    // edge lines of two crossing roads are that; their ring evidence must not pass.
    for h in [1.2, 1.5, 2.0, 3.5, 6.5] {
        for yaw in [0.0, 0.4, 1.1] {
            let c = Case { yaw, ..case(h) };
            let (d, _, _) = run(&c, Content::RoadCrossing, 5);
            assert!(d.is_none(), "false positive at h = {h}, yaw {yaw}: {d:?}");
        }
    }
}

#[test]
fn no_detection_without_the_pattern() {
    for (content, h) in [
        (Content::SquareOnly, 3.0),
        (Content::SquareOnly, 1.0),
        (Content::RingOnly, 3.0),
        (Content::RingOnly, 9.0),
        (Content::RingOnly, 1.0),
        (Content::CrossOnly, 3.0),
        (Content::CrossOnly, 1.0),
        (Content::CrossOnly, 9.0),
    ] {
        let (d, _, _) = run(&case(h), content, 3);
        assert!(d.is_none(), "false positive at h = {h}: {d:?}");
    }
    // Uniform noise, with and without a height.
    let cam = FisheyeCamera::default();
    let mut det = Detector::new(&DetectorConfig::default(), W as u32, H as u32).unwrap();
    let mut rng = 5u64;
    let noise: Vec<u8> = (0..W * H).map(|_| (lcg(&mut rng) * 255.0) as u8).collect();
    for h in [None, Some(1.0), Some(4.0), Some(10.0)] {
        let d = det.detect(&noise, h, &cam);
        assert!(d.is_none(), "false positive in noise, height {h:?}: {d:?}");
    }
}

#[test]
fn odd_input_never_panics() {
    let cam = FisheyeCamera::default();
    let mut det = Detector::new(&DetectorConfig::default(), W as u32, H as u32).unwrap();
    assert!(matches!(
        det.try_detect(&[], Some(3.0), &cam),
        Err(DetectorError::WrongSize { got: 0, .. })
    ));
    assert!(det.detect(&vec![0u8; W * H - 1], Some(3.0), &cam).is_none());
    for v in [0u8, 255, 128] {
        let img = vec![v; W * H];
        for h in [
            None,
            Some(0.0),
            Some(-1.0),
            Some(f64::NAN),
            Some(1e9),
            Some(2.0),
        ] {
            assert_eq!(det.try_detect(&img, h, &cam), Ok(None));
        }
    }
    assert!(Detector::new(&DetectorConfig::default(), 0, 480).is_err());
    let bad = DetectorConfig {
        min_box_px: 30,
        ..DetectorConfig::default()
    };
    assert!(Detector::new(&bad, W as u32, H as u32).is_err());
    // Odd sizes with random content.
    for (w, h) in [(17usize, 23usize), (16, 16), (101, 33)] {
        let mut d = Detector::new(&DetectorConfig::default(), w as u32, h as u32).unwrap();
        let mut rng = 9u64;
        let img: Vec<u8> = (0..w * h).map(|_| (lcg(&mut rng) * 255.0) as u8).collect();
        let _ = d.detect(&img, Some(2.0), &cam);
        let _ = d.detect(&img, None, &cam);
    }
}

#[test]
fn localizer_recovers_the_pad_position_and_sigma_grows_with_range() {
    let cam = FisheyeCamera::default();
    let mount = CameraMount::default();
    let mut last_sigma = 0.0;
    for h in [1.2, 2.5, 4.0, 6.0, 8.5] {
        let c = Case {
            pad_xy: [0.4, -0.3],
            roll: 0.05,
            ..case(h)
        };
        let (d, _, uav) = run(&c, Content::Full, 2);
        let d = d.unwrap_or_else(|| panic!("no detection at {h}"));
        let loc = localize(&d, &cam, &mount, &uav, PAD_Z).unwrap();
        let err = (loc.p_w - Vec3::new(0.4, -0.3, PAD_Z)).norm();
        println!(
            "h = {h}: error {err:.3} m, sigma {:.3} m, range {:.2} m (size: {:?})",
            loc.sigma_m, loc.range_m, loc.range_from_size_m
        );
        assert!(err < 0.02 * h + 0.03, "h = {h}: {err}");
        assert!(loc.sigma_m > last_sigma);
        last_sigma = loc.sigma_m;
        let size = loc.range_from_size_m.unwrap();
        assert!(
            (size - loc.range_m).abs() / loc.range_m < 0.2,
            "{size} vs {}",
            loc.range_m
        );
        let msg = pad_detection(&d, &loc, Time::from_millis(5));
        assert_eq!(msg.t_capture, Time::from_millis(5));
        assert_eq!(msg.pixel, d.centre_px);
        assert_eq!(msg.p_w, loc.p_w);
    }
    // A ray that cannot hit the pad plane (pad above the camera).
    let (d, _, uav) = run(&case(3.0), Content::Full, 2);
    assert!(localize(&d.unwrap(), &cam, &mount, &uav, 10.0).is_none());
}
