//! Renderer tests: geometry against the camera model, determinism, visibility, robustness.

use super::*;
use alight_msgs::road::Track;

fn car_at(x: f64, y: f64, heading: f64) -> CarState {
    CarState {
        p_w: Vec3::new(x, y, 1.5),
        heading,
        curvature: 0.0,
        speed: 4.0,
        accel: 0.0,
    }
}

fn renderer(config: &RenderConfig, seed: u64) -> Renderer {
    Renderer::new(
        config,
        &FisheyeCamera::default(),
        &CameraMount::default(),
        None,
        seed,
    )
    .expect("valid")
}

fn image(r: &mut Renderer, t: Time, uav: &UavState, car: Option<&CarState>) -> Vec<u8> {
    let mut out = vec![0u8; r.width() * r.height()];
    r.render(t, uav, car, &mut out).expect("renders");
    out
}

/// Write a PGM (and a PNG through ImageMagick when available) when ALIGHT_RENDER_SAMPLES names a
/// directory; a no-op otherwise.
fn save(name: &str, r: &Renderer, img: &[u8]) {
    let Ok(dir) = std::env::var("ALIGHT_RENDER_SAMPLES") else {
        return;
    };
    let path = format!("{dir}/{name}.pgm");
    let mut bytes = format!("P5\n{} {}\n255\n", r.width(), r.height()).into_bytes();
    bytes.extend_from_slice(img);
    std::fs::write(&path, bytes).expect("writable sample directory");
}

#[test]
fn pattern_centre_renders_where_the_camera_model_projects_it() {
    let mut config = RenderConfig::default();
    config.noise.read_std_dn = 0.0;
    config.noise.shot_dn = 0.0;
    let car = car_at(10.0, -4.0, 0.7);
    for (dx, dy, yaw, roll) in [
        (0.0, 0.0, 0.0, 0.0),
        (0.6, -0.4, 0.3, 0.05),
        (-1.0, 0.8, -1.2, -0.1),
    ] {
        let mut r = renderer(&config, 7);
        let uav = UavState {
            q_wb: Quat::from_euler_angles(roll, 0.0, yaw),
            // 4 m above the pad.
            ..UavState::at_rest(Vec3::new(10.0 + dx, -4.0 + dy, 5.6))
        };
        let img = image(&mut r, Time::from_millis(10), &uav, Some(&car));
        let truth = r.pattern_truth(&uav, &car).expect("in view");
        assert!(truth.in_view_fraction > 0.99, "{truth:?}");
        // Dark pixels strictly inside the ring (its inner radius is 0.8 of the outer): the X.
        let radius = 0.5 * truth.ring_diameter_px * 0.72;
        let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
        for j in 0..r.height() {
            for i in 0..r.width() {
                let (du, dv) = (i as f64 - truth.centre_px[0], j as f64 - truth.centre_px[1]);
                if du.hypot(dv) < radius {
                    let darkness = (255.0 - img[j * r.width() + i] as f64) / 255.0;
                    if darkness > 0.5 {
                        sx += i as f64;
                        sy += j as f64;
                        n += 1.0;
                    }
                }
            }
        }
        assert!(n > 50.0, "few dark pixels: {n}");
        let (cu, cv) = (sx / n, sy / n);
        let err = (cu - truth.centre_px[0]).hypot(cv - truth.centre_px[1]);
        assert!(
            err <= 2.0,
            "centroid ({cu}, {cv}) vs {:?}: {err} px",
            truth.centre_px
        );
        // The ring diameter the model predicts: ≈ f · 1.0 m / 4.1 m.
        assert!(
            (40.0..80.0).contains(&truth.ring_diameter_px),
            "{}",
            truth.ring_diameter_px
        );
        if dx == 0.0 {
            save("pattern_4m", &r, &img);
        }
    }
}

#[test]
fn frames_are_bit_identical_for_a_seed_and_differ_for_another() {
    let config = RenderConfig {
        distractors: DistractorConfig {
            random_count: 30,
            random_radius_m: 15.0,
            ..DistractorConfig::default()
        },
        ..RenderConfig::default()
    };
    let uav = UavState {
        q_wb: Quat::from_euler_angles(0.1, -0.05, 0.4),
        ..UavState::at_rest(Vec3::new(1.0, 2.0, 8.0))
    };
    let car = car_at(3.0, 1.0, 0.2);
    let t = Time::from_millis(1234);
    let a = image(&mut renderer(&config, 1), t, &uav, Some(&car));
    let mut r = renderer(&config, 1);
    let b = image(&mut r, t, &uav, Some(&car));
    // Rendering something else in between changes nothing: a frame has no memory.
    let _ = image(
        &mut r,
        Time::from_millis(99),
        &UavState::at_rest(Vec3::new(0.0, 0.0, 3.0)),
        None,
    );
    let c = image(&mut r, t, &uav, Some(&car));
    assert_eq!(a, b);
    assert_eq!(a, c);
    let d = image(&mut renderer(&config, 2), t, &uav, Some(&car));
    let differing = a.iter().zip(&d).filter(|(x, y)| x != y).count();
    assert!(differing > a.len() / 4, "{differing}");
    // The noise changes from frame to frame too.
    let e = image(&mut r, Time::from_millis(1235), &uav, Some(&car));
    assert_ne!(a, e);
    save("seed1_8m", &r, &a);
}

#[test]
fn pattern_is_absent_when_the_car_is_out_of_view() {
    let config = RenderConfig::default();
    let uav = UavState::at_rest(Vec3::new(0.0, 0.0, 8.0));
    // 30 m ahead along the image's short axis: 77° off the axis, beyond the image's ±59°.
    let car = car_at(30.0, 0.0, 0.0);
    let mut r = renderer(&config, 3);
    assert_eq!(r.pattern_in_view_fraction(&uav, &car), 0.0);
    assert!(r.pattern_truth(&uav, &car).is_none());
    let t = Time::from_millis(5);
    let with = image(&mut r, t, &uav, Some(&car));
    let without = image(&mut r, t, &uav, None);
    assert_eq!(with, without);
    // And in view it changes the image.
    let near = car_at(2.0, 1.0, 0.0);
    assert!(r.pattern_in_view_fraction(&uav, &near) > 0.99);
    let seen = image(&mut r, t, &uav, Some(&near));
    assert!(seen.iter().zip(&without).filter(|(a, b)| a != b).count() > 1000);
}

#[test]
fn extreme_attitudes_give_a_full_frame_and_the_sky() {
    let config = RenderConfig::default();
    let mut r = renderer(&config, 4);
    let car = car_at(0.0, 0.0, 0.0);
    let upside_down = UavState {
        q_wb: Quat::from_euler_angles(std::f64::consts::PI, 0.0, 0.3),
        ..UavState::at_rest(Vec3::new(0.0, 0.0, 10.0))
    };
    let img = image(&mut r, Time::ZERO, &upside_down, Some(&car));
    assert_eq!(img.len(), 752 * 480);
    // The image centre looks straight up: sky, 255 · 0.9 · 1.0 ≈ 230.
    let (w, cx, cy) = (r.width(), 376, 240);
    let mut sum = 0.0;
    for j in cy - 10..cy + 10 {
        for i in cx - 10..cx + 10 {
            sum += img[j * w + i] as f64;
        }
    }
    let mean = sum / 400.0;
    assert!((mean - 229.5).abs() < 3.0, "{mean}");
    save("upside_down", &r, &img);
    // Many odd poses: no panic, every call fills the frame.
    let mut out = vec![0u8; 752 * 480];
    for k in 0..12 {
        let a = k as f64;
        let uav = UavState {
            q_wb: Quat::from_euler_angles(a * 0.9, a * 0.5 - 2.0, a * 1.3),
            ..UavState::at_rest(Vec3::new(
                a - 5.0,
                0.0,
                [0.05, 1.55, 1.0, 3.0, -1.0, 500.0][k % 6],
            ))
        };
        r.render(Time::from_millis(k as i64 * 10), &uav, Some(&car), &mut out)
            .expect("renders");
    }
    // On the roof, and inside the car.
    for z in [1.6, 1.0] {
        r.render(
            Time::ZERO,
            &UavState::at_rest(Vec3::new(0.0, 0.0, z)),
            Some(&car),
            &mut out,
        )
        .expect("renders");
    }
    // Bad input is an error, not a panic.
    let mut small = vec![0u8; 10];
    assert!(matches!(
        r.render(Time::ZERO, &upside_down, None, &mut small),
        Err(RenderError::BufferSize { .. })
    ));
    let nan = UavState::at_rest(Vec3::new(f64::NAN, 0.0, 1.0));
    assert!(matches!(
        r.render(Time::ZERO, &nan, None, &mut out),
        Err(RenderError::NonFinite("UAV"))
    ));
    let bad_car = CarState {
        heading: f64::INFINITY,
        ..car
    };
    assert!(r
        .render(Time::ZERO, &upside_down, Some(&bad_car), &mut out)
        .is_err());
}

#[test]
fn a_distractor_appears_where_placed() {
    let mut config = RenderConfig {
        distractors: DistractorConfig {
            items: vec![Distractor {
                kind: DistractorKind::Square,
                x_m: 3.0,
                y_m: 2.0,
                size_m: 1.0,
                ..Distractor::default()
            }],
            ..DistractorConfig::default()
        },
        ..RenderConfig::default()
    };
    config.ground = GroundKind::Asphalt;
    let uav = UavState::at_rest(Vec3::new(0.0, 0.0, 10.0));
    let mut r = renderer(&config, 5);
    let img = image(&mut r, Time::ZERO, &uav, None);
    let mut plain = renderer(
        &RenderConfig {
            distractors: DistractorConfig::default(),
            ..config.clone()
        },
        5,
    );
    let ground = image(&mut plain, Time::ZERO, &uav, None);
    let px = CameraMount::default()
        .world_to_pixel(r.camera(), &uav, &Vec3::new(3.0, 2.0, 0.0))
        .expect("in view");
    let (i, j) = (px[0].round() as usize, px[1].round() as usize);
    let w = r.width();
    for (di, dj) in [(0, 0), (3, 0), (0, 3), (-3, -3)] {
        let k = (j as i64 + dj) as usize * w + (i as i64 + di) as usize;
        assert!(img[k] > 150, "{} at {:?}", img[k], (di, dj));
        assert!(ground[k] < 90, "{}", ground[k]);
    }
    // Away from it the two images agree exactly.
    assert_eq!(img[100 * w + 100], ground[100 * w + 100]);
    save("distractor", &r, &img);
}

#[test]
fn the_road_is_painted_along_the_track() {
    let config = RenderConfig::default();
    let track = Track::mbzirc2017();
    let mut r = Renderer::new(
        &config,
        &FisheyeCamera::default(),
        &CameraMount::default(),
        Some(&track),
        6,
    )
    .expect("valid");
    // On the first straight (it runs 16.5 m from the origin).
    let p = track.point(8.0);
    let uav = UavState::at_rest(Vec3::new(p.x, p.y, 6.0));
    let car = CarState {
        p_w: Vec3::new(p.x, p.y, 1.5),
        heading: p.heading,
        ..car_at(0.0, 0.0, 0.0)
    };
    let img = image(&mut r, Time::ZERO, &uav, Some(&car));
    let mount = CameraMount::default();
    let at = |off: f64, along: f64| {
        let (s, c) = p.heading.sin_cos();
        let q = Vec3::new(p.x + along * c - off * s, p.y + along * s + off * c, 0.0);
        let px = mount.world_to_pixel(r.camera(), &uav, &q).expect("in view");
        img[px[1].round() as usize * r.width() + px[0].round() as usize]
    };
    save("road_6m", &r, &img);
    // A white line at +1.5 m, grey band at 1.0 m, concrete at 3 m, 4 m along the road.
    for side in [-1.0, 1.0] {
        let (line, band, concrete) = (
            at(1.5 * side, 4.0),
            at(1.0 * side, 4.0),
            at(3.0 * side, 4.0),
        );
        assert!(
            line > 150 && band < 90 && concrete > 90,
            "{line} {band} {concrete}"
        );
    }
    save("road_6m", &r, &img);
}

#[test]
fn exposure_sun_and_motion_blur_follow_the_configuration() {
    let mut config = RenderConfig::default();
    config.exposure.keyframes = vec![[0.0, 1.0], [10.0, 0.5]];
    config.lighting.sun_elevation_rate_deg_per_s = -1.0;
    let mut r = renderer(&config, 8);
    assert!((r.exposure(Time::from_secs_f64(5.0)) - 0.9 * 0.75).abs() < 1e-12);
    assert!((r.exposure(Time::from_secs_f64(-1.0)) - 0.9).abs() < 1e-12);
    assert!((r.exposure(Time::from_secs_f64(20.0)) - 0.45).abs() < 1e-12);
    assert!((r.sun_direction(Time::from_secs_f64(30.0)).z - 0.5).abs() < 1e-9);
    let uav = UavState::at_rest(Vec3::new(0.0, 0.0, 5.0));
    let mean = |img: &[u8]| img.iter().map(|&v| v as f64).sum::<f64>() / img.len() as f64;
    let bright = mean(&image(&mut r, Time::ZERO, &uav, None));
    let dim = mean(&image(&mut r, Time::from_secs_f64(10.0), &uav, None));
    assert!(dim < 0.6 * bright, "{bright} {dim}");
    // Motion blur: a fast UAV blurs the pattern; still deterministic.
    config.motion_blur = MotionBlurConfig {
        samples: 3,
        exposure_time_s: 0.01,
    };
    config.noise.read_std_dn = 0.0;
    config.noise.shot_dn = 0.0;
    let moving = UavState {
        v_w: Vec3::new(5.0, 0.0, 0.0),
        omega_b: Vec3::new(0.0, 0.0, 2.0),
        ..UavState::at_rest(Vec3::new(0.0, 0.0, 5.5))
    };
    let car = car_at(0.0, 0.0, 0.0);
    let mut blurred = renderer(&config, 8);
    let a = image(&mut blurred, Time::ZERO, &moving, Some(&car));
    let b = image(&mut blurred, Time::ZERO, &moving, Some(&car));
    assert_eq!(a, b);
    config.motion_blur.samples = 1;
    let sharp = image(&mut renderer(&config, 8), Time::ZERO, &moving, Some(&car));
    assert_ne!(a, sharp);
    save("blur", &blurred, &a);
}

#[test]
fn configuration_round_trips_and_rejects_bad_values() {
    let config = RenderConfig::default();
    let text = toml::to_string(&config).expect("serialises");
    let back: RenderConfig = toml::from_str(&text).expect("parses");
    assert_eq!(back, config);
    let partial: RenderConfig =
        toml::from_str("ground = \"snow\"\n[road]\nstyle = \"edge_lines\"").expect("parses");
    assert_eq!(partial.ground, GroundKind::Snow);
    assert_eq!(partial.road.style, RoadStyle::EdgeLines);
    assert!(toml::from_str::<RenderConfig>("colour = 3").is_err());
    let mut bad = RenderConfig::default();
    bad.pattern.square_m = 3.0;
    assert!(matches!(
        Renderer::new(
            &bad,
            &FisheyeCamera::default(),
            &CameraMount::default(),
            None,
            0
        ),
        Err(RenderError::Config(_))
    ));
    let mut bad = RenderConfig::default();
    bad.exposure.keyframes = vec![[1.0, 1.0], [1.0, 2.0]];
    assert!(bad.validate().is_err());
    let mut bad = RenderConfig::default();
    bad.lighting.ambient = f64::NAN;
    assert!(bad.validate().is_err());
}

#[test]
fn every_ground_kind_renders() {
    for ground in [
        GroundKind::Concrete,
        GroundKind::Asphalt,
        GroundKind::Sand,
        GroundKind::Grass,
        GroundKind::Snow,
    ] {
        let config = RenderConfig {
            ground,
            ..RenderConfig::default()
        };
        let mut r = renderer(&config, 9);
        let uav = UavState::at_rest(Vec3::new(0.3, 0.2, 3.0));
        let img = image(&mut r, Time::ZERO, &uav, Some(&car_at(0.0, 0.0, 1.0)));
        save(&format!("ground_{ground:?}"), &r, &img);
    }
}

#[test]
fn tile_culling_changes_no_pixel() {
    let track = Track::mbzirc2017();
    let config = RenderConfig {
        distractors: DistractorConfig {
            random_count: 200,
            random_radius_m: 25.0,
            items: vec![Distractor {
                kind: DistractorKind::Pattern,
                x_m: 3.0,
                y_m: -2.0,
                size_m: 1.2,
                ..Distractor::default()
            }],
            ..DistractorConfig::default()
        },
        ..RenderConfig::default()
    };
    let p = track.point(8.0);
    let mut checked = 0;
    for (k, sun_deg) in [60.0, 15.0, 85.0].iter().enumerate() {
        let mut config = config.clone();
        config.lighting.sun_elevation_deg = *sun_deg;
        let mut culled = Renderer::new(
            &config,
            &FisheyeCamera::default(),
            &CameraMount::default(),
            Some(&track),
            11 + k as u64,
        )
        .expect("valid");
        let mut full = culled.clone();
        full.culling = false;
        for n in 0..8 {
            let a = (n + 4 * k) as f64;
            let car = CarState {
                p_w: Vec3::new(p.x + 0.3 * a, p.y - 0.2 * a, 1.5),
                heading: p.heading + 0.1 * a,
                ..car_at(0.0, 0.0, 0.0)
            };
            let uav = UavState {
                q_wb: Quat::from_euler_angles(0.15 * (a - 5.0), 0.1 * (3.0 - a), 0.7 * a),
                ..UavState::at_rest(Vec3::new(
                    p.x + 0.5 * a - 3.0,
                    p.y + 0.4 * a - 2.0,
                    [1.6, 2.5, 4.0, 8.0, 12.0, 30.0][n % 6],
                ))
            };
            let t = Time::from_millis(10 * n as i64);
            let a = image(&mut culled, t, &uav, Some(&car));
            let b = image(&mut full, t, &uav, Some(&car));
            assert!(a == b, "pose {n}, sun {sun_deg}°");
            checked += 1;
        }
    }
    assert_eq!(checked, 24);
}

#[test]
fn parallel_rendering_gives_the_same_image() {
    let track = Track::mbzirc2017();
    let mut config = RenderConfig::default();
    config.distractors.random_count = 40;
    config.motion_blur = MotionBlurConfig {
        samples: 2,
        exposure_time_s: 0.01,
    };
    let mut serial = Renderer::new(
        &config,
        &FisheyeCamera::default(),
        &CameraMount::default(),
        Some(&track),
        21,
    )
    .expect("valid");
    let mut parallel = serial.clone();
    parallel.set_parallel(true);
    let p = track.point(8.0);
    let car = CarState {
        p_w: Vec3::new(p.x, p.y, 1.5),
        heading: p.heading,
        ..car_at(0.0, 0.0, 0.0)
    };
    for (k, height) in [8.0, 2.0, 0.4].iter().enumerate() {
        let uav = UavState {
            q_wb: Quat::from_euler_angles(0.2, -0.1, 0.5 * k as f64),
            v_w: Vec3::new(2.0, -1.0, 0.0),
            ..UavState::at_rest(Vec3::new(p.x + 0.4, p.y - 0.3, 1.5 + height))
        };
        let t = Time::from_millis(33 * k as i64);
        let a = image(&mut serial, t, &uav, Some(&car));
        let b = image(&mut parallel, t, &uav, Some(&car));
        assert!(a == b, "height {height}");
    }
}
