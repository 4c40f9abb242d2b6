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

/// The car on `track`, `s_m` along it, at 4 m/s.
pub(super) fn car_on_track(track: &Track, s_m: f64) -> CarState {
    let p = track.point(s_m);
    CarState {
        heading: p.heading,
        ..car_at(p.x, p.y, 0.0)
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
fn truth_of_a_pattern_partly_in_view_may_have_its_centre_outside_the_image() {
    let config = RenderConfig::default();
    let r = renderer(&config, 3);
    let camera = FisheyeCamera::default();
    let uav = UavState::at_rest(Vec3::new(0.0, 0.0, 3.0));
    // Slide the car out along the image's short axis: in view, then half out with its centre
    // beyond the border, then gone.
    let (mut inside, mut straddling, mut gone) = (0, 0, 0);
    for k in 0..60 {
        let car = car_at(0.1 * k as f64, 0.0, 0.0);
        let f = r.pattern_in_view_fraction(&uav, &car);
        match r.pattern_truth(&uav, &car) {
            Some(t) if camera.in_image(t.centre_px) => inside += 1,
            Some(t) => {
                assert!(f > 0.0 && f < 1.0, "{t:?}");
                straddling += 1;
            }
            None => {
                assert_eq!(f, 0.0);
                gone += 1;
            }
        }
    }
    assert!(
        inside > 0 && straddling > 0 && gone > 0,
        "{inside} {straddling} {gone}"
    );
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
    let car = car_on_track(&track, 8.0);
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
    // The full number of structures: the gantry's five (the origin is in view from the higher
    // poses) and three around the car's road: a beam above the roof, one below it, a pole.
    let mut config = config;
    config.arena = ArenaConfig::mbzirc_gantry();
    for (dx, dy, size_m, base_m, yaw_deg) in [
        (
            0.5,
            -0.5,
            [30.0, 0.4, 0.4],
            4.0,
            p.heading.to_degrees() + 60.0,
        ),
        (
            -1.0,
            2.0,
            [12.0, 0.3, 0.3],
            0.8,
            p.heading.to_degrees() - 20.0,
        ),
        (2.5, 1.5, [0.3, 0.3, 6.0], 0.0, 10.0),
    ] {
        config.arena.structures.push(ArenaStructure {
            centre_m: [p.x + dx, p.y + dy],
            size_m,
            base_m,
            yaw_deg,
        });
    }
    assert_eq!(config.arena.structures.len(), MAX_ARENA_STRUCTURES);
    let (mut checked, mut roof_tiles) = (0, 0);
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
                    [1.6, 2.5, 4.0, 8.0, 12.0, 30.0, 1.2, 1.9][n],
                ))
            };
            let t = Time::from_millis(10 * n as i64);
            let a = image(&mut culled, t, &uav, Some(&car));
            let b = image(&mut full, t, &uav, Some(&car));
            assert!(a == b, "pose {n}, sun {sun_deg}°");
            checked += 1;
            roof_tiles += culled
                .ws
                .work
                .iter()
                .filter(|w| **w == TileWork::Roof)
                .count();
        }
    }
    assert_eq!(checked, 24);
    // The poses low above the roof have tiles that see only the roof (one pose, 1.2 m up, is
    // below the roof's height).
    assert!(roof_tiles > 50, "{roof_tiles}");
}

#[test]
fn parallel_rendering_gives_the_same_image() {
    let track = Track::mbzirc2017();
    let mut config = RenderConfig::default();
    config.distractors.random_count = 40;
    config.arena = ArenaConfig::mbzirc_gantry();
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
    let car = car_on_track(&track, 8.0);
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

/// The image value at the world point `p` (the pixel nearest its projection).
fn value_at(r: &Renderer, img: &[u8], uav: &UavState, p: Vec3) -> f64 {
    let px = CameraMount::default()
        .world_to_pixel(r.camera(), uav, &p)
        .expect("in view");
    img[px[1].round() as usize * r.width() + px[0].round() as usize] as f64
}

/// No noise and no haze, so that shadowed and lit values compare exactly.
fn clean_config() -> RenderConfig {
    let mut config = RenderConfig::default();
    config.noise.read_std_dn = 0.0;
    config.noise.shot_dn = 0.0;
    config.lighting.haze_distance_m = 0.0;
    config
}

/// The value ratio of a point in full shadow to the same point lit, sun at `elevation_deg`.
fn shadow_ratio(config: &RenderConfig, elevation_deg: f64) -> f64 {
    let l = &config.lighting;
    l.ambient / (l.ambient + l.direct * elevation_deg.to_radians().sin())
}

#[test]
fn an_arena_pole_shadows_the_ground_along_the_sun_and_the_shadow_moves_with_it() {
    let mut config = clean_config();
    // The sun turns from the south-east (azimuth −45°) to the north-east (45°) in 10 s.
    config.lighting.sun_azimuth_rate_deg_per_s = 9.0;
    let mut plain = renderer(&config, 31);
    config.arena.structures = vec![ArenaStructure {
        centre_m: [2.0, 0.0],
        size_m: [0.5, 0.5, 6.0],
        ..ArenaStructure::default()
    }];
    let mut r = renderer(&config, 31);
    let uav = UavState::at_rest(Vec3::new(0.0, 0.0, 10.0));
    let expected = shadow_ratio(&config, 60.0);
    // Half-way up the pole (3 m) is cast 3 / tan 60° = 1.73 m away from the sun.
    let d = 3.0 / 60f64.to_radians().tan() * std::f64::consts::FRAC_1_SQRT_2;
    let nw = Vec3::new(2.0 - d, d, 0.0);
    let sw = Vec3::new(2.0 - d, -d, 0.0);
    let toward_sun = Vec3::new(2.0 + d, -d, 0.0);
    for (t, shadowed, lit) in [(0.0, nw, [sw, toward_sun]), (10.0, sw, [nw, toward_sun])] {
        let t = Time::from_secs_f64(t);
        let with = image(&mut r, t, &uav, None);
        let without = image(&mut plain, t, &uav, None);
        let ratio = value_at(&r, &with, &uav, shadowed) / value_at(&r, &without, &uav, shadowed);
        assert!((ratio - expected).abs() < 0.02, "{ratio} vs {expected}");
        for p in lit {
            assert_eq!(
                value_at(&r, &with, &uav, p),
                value_at(&r, &without, &uav, p),
                "{p:?} at {t:?}"
            );
        }
        // Only the shadow differs: a small part of the image, away from the pole's own place.
        let differing = with.iter().zip(&without).filter(|(a, b)| a != b).count();
        assert!(
            differing > 500 && differing < with.len() / 10,
            "{differing}"
        );
        save(
            &format!("arena_pole_{}", t.as_nanos() / 1_000_000),
            &r,
            &with,
        );
    }
}

#[test]
fn a_beam_above_the_car_shadows_part_of_the_roof_and_the_pattern() {
    let config = clean_config();
    let car = car_at(0.0, 0.0, 0.0);
    let uav = UavState::at_rest(Vec3::new(0.0, 0.0, 6.0));
    let t = Time::ZERO;
    // A beam along north, 4.0–4.3 m up: its middle, 2.65 m above the roof, is cast 2.65 / tan 60°
    // = 1.53 m to the north-west on the roof plane, 1.08 m west: over the roof's centre line.
    let cast = 2.65 / 60f64.to_radians().tan() * std::f64::consts::FRAC_1_SQRT_2;
    let beam = ArenaStructure {
        centre_m: [cast, 0.0],
        size_m: [20.0, 0.4, 0.3],
        base_m: 4.0,
        yaw_deg: 90.0,
    };
    let mut plain = renderer(&config, 32);
    let without = image(&mut plain, t, &uav, Some(&car));
    let mut with_cfg = config.clone();
    with_cfg.arena.structures = vec![beam.clone()];
    let mut r = renderer(&with_cfg, 32);
    let with = image(&mut r, t, &uav, Some(&car));
    let expected = shadow_ratio(&config, 60.0);
    // White parts of the pattern: between the ring and the border, on the centre line (in the
    // shadow) and off it (lit).
    for (p, shadowed) in [
        (Vec3::new(0.0, 0.58, 1.5), true),
        (Vec3::new(0.0, -0.58, 1.5), true),
        (Vec3::new(0.58, 0.0, 1.5), false),
        (Vec3::new(-0.58, 0.0, 1.5), false),
    ] {
        let (a, b) = (
            value_at(&r, &with, &uav, p),
            value_at(&r, &without, &uav, p),
        );
        assert!(b > 150.0, "white at {p:?}: {b}");
        if shadowed {
            assert!((a / b - expected).abs() < 0.02, "{p:?}: {a} / {b}");
        } else {
            assert_eq!(a, b, "{p:?}");
        }
    }
    save("arena_beam_roof", &r, &with);
    // The same beam lower than the roof casts nothing on it (and its ground shadow is hidden
    // under the car here): the roof's centre is as without it.
    with_cfg.arena.structures = vec![ArenaStructure {
        base_m: 0.5,
        centre_m: [0.0, 0.0],
        ..beam
    }];
    let low = image(&mut renderer(&with_cfg, 32), t, &uav, Some(&car));
    let p = Vec3::new(0.0, 0.58, 1.5);
    assert_eq!(value_at(&r, &low, &uav, p), value_at(&r, &without, &uav, p));
}

#[test]
fn arena_shadows_are_deterministic_and_parallel_gives_the_same_image() {
    let config = RenderConfig {
        arena: ArenaConfig::mbzirc_gantry(),
        ..RenderConfig::default()
    };
    let uav = UavState {
        q_wb: Quat::from_euler_angles(0.1, -0.05, 0.4),
        ..UavState::at_rest(Vec3::new(-3.0, 2.0, 9.0))
    };
    let car = car_at(-2.0, 2.5, 0.3);
    let t = Time::from_millis(250);
    let mut r = renderer(&config, 33);
    let a = image(&mut r, t, &uav, Some(&car));
    let b = image(&mut renderer(&config, 33), t, &uav, Some(&car));
    let mut p = renderer(&config, 33);
    p.set_parallel(true);
    let c = image(&mut p, t, &uav, Some(&car));
    assert!(a == b && a == c);
    // The gantry's beam and pole shadows are in view.
    let plain = image(
        &mut renderer(&RenderConfig::default(), 33),
        t,
        &uav,
        Some(&car),
    );
    let differing = a.iter().zip(&plain).filter(|(x, y)| x != y).count();
    assert!(differing > 2000, "{differing}");
    save("arena_gantry", &r, &a);
}

#[test]
fn arena_configuration_parses_and_rejects_bad_values() {
    let parsed: RenderConfig = toml::from_str(
        "[[arena.structures]]\ncentre_m = [1.0, 2.0]\nsize_m = [20.0, 0.4, 0.4]\nbase_m = 6.0\n",
    )
    .expect("parses");
    assert_eq!(parsed.arena.structures.len(), 1);
    assert_eq!(parsed.arena.structures[0].yaw_deg, 0.0);
    assert!(parsed.validate().is_ok());
    assert!(toml::from_str::<RenderConfig>("[[arena.structures]]\nheight = 3.0\n").is_err());
    let gantry = RenderConfig {
        arena: ArenaConfig::mbzirc_gantry(),
        ..RenderConfig::default()
    };
    assert!(gantry.validate().is_ok());
    let text = toml::to_string(&gantry).expect("serialises");
    assert_eq!(
        toml::from_str::<RenderConfig>(&text).expect("parses"),
        gantry
    );
    let check = |edit: &dyn Fn(&mut ArenaStructure), key: &str| {
        let mut bad = RenderConfig::default();
        let mut s = ArenaStructure::default();
        edit(&mut s);
        bad.arena.structures = vec![ArenaStructure::default(), s];
        let err = bad.validate().expect_err(key);
        assert!(err.contains(key), "{err} does not name {key}");
    };
    check(
        &|s| s.size_m[2] = 0.0,
        "render.arena.structures[1].size_m[2]",
    );
    check(
        &|s| s.size_m[0] = -1.0,
        "render.arena.structures[1].size_m[0]",
    );
    check(&|s| s.base_m = -0.5, "render.arena.structures[1].base_m");
    check(
        &|s| s.centre_m[1] = f64::NAN,
        "render.arena.structures[1].centre_m[1]",
    );
    check(
        &|s| s.yaw_deg = f64::INFINITY,
        "render.arena.structures[1].yaw_deg",
    );
    let mut many = RenderConfig::default();
    many.arena.structures = vec![ArenaStructure::default(); MAX_ARENA_STRUCTURES + 1];
    let err = many.validate().expect_err("too many");
    assert!(err.contains("render.arena.structures"), "{err}");
    assert!(matches!(
        Renderer::new(
            &many,
            &FisheyeCamera::default(),
            &CameraMount::default(),
            None,
            0
        ),
        Err(RenderError::Config(_))
    ));
}

#[test]
fn batched_traces_equal_single_traces() {
    // Scene::trace_batch (the silhouette supersampling: batches of 64, the car in batches of
    // 16) against Scene::trace ray by ray, over the whole image circle from poses that see the
    // car's roof, its sides, the ground and sky.
    const BATCH: usize = 64;
    let track = Track::mbzirc2017();
    let config = RenderConfig {
        arena: ArenaConfig::mbzirc_gantry(),
        ..RenderConfig::default()
    };
    let r = Renderer::new(
        &config,
        &FisheyeCamera::mbzirc(),
        &CameraMount::default(),
        Some(&track),
        5,
    )
    .expect("valid");
    let p = track.point(3.0);
    let car = car_on_track(&track, 3.0);
    let sun = r.sun_direction(Time::ZERO);
    let mut compared = 0;
    // One scratch for all batches, as in the renderer: what a batch leaves in it must not
    // matter to the next.
    let mut scratch = super::scene::GatherScratch::default();
    for (height, roll) in [(0.8, 0.0), (2.0, 0.3), (6.0, 1.2)] {
        let uav = UavState {
            q_wb: Quat::from_euler_angles(roll, -0.1, p.heading + 0.4),
            ..UavState::at_rest(Vec3::new(p.x + 0.4, p.y - 0.3, 1.5 + height))
        };
        let f = Frame::new(&r.config, &r.mount, &uav, Some(&car), &sun);
        let inside: Vec<usize> = (0..r.width * r.height)
            .filter(|&i| r.rays.get(i)[3] > 0.0)
            .step_by(7)
            .collect();
        for chunk in inside.chunks(BATCH) {
            let mut lanes = [[0.0f32; BATCH]; 4];
            for (q, &i) in chunk.iter().enumerate() {
                let ray = r.rays.get(i);
                for a in 0..4 {
                    lanes[a][q] = ray[a];
                }
            }
            let m = chunk.len();
            let mut out = [0.0f32; BATCH];
            r.scene.trace_batch::<BATCH>(
                &f,
                [0, 1, 2, 3].map(|a| &lanes[a][..m]),
                &mut out[..m],
                &mut scratch,
            );
            for (q, &i) in chunk.iter().enumerate() {
                let ray = r.rays.get(i);
                let single = r
                    .scene
                    .trace(&f, f.rotate([ray[0], ray[1], ray[2]]), ray[3])
                    .0;
                assert_eq!(
                    out[q].to_bits(),
                    single.to_bits(),
                    "pixel {i}, height {height}"
                );
                compared += 1;
            }
        }
    }
    assert!(compared > 100_000, "{compared}");
}

/// FNV-1a of an image.
fn image_hash(img: &[u8]) -> u64 {
    img.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The images are a pure function of their inputs on every build: the hashes of five frames
/// (road, car and pattern from 8 m and 2 m, the gantry's shadows with distractors, sand with
/// motion blur, the MBZIRC camera) as recorded in the x86-64 baseline build and in a build for
/// this machine's CPU (`.cargo/config.toml`: AVX-512), which agree. When the renderer changes its
/// images on purpose, record the new hashes (the failure message prints them).
#[test]
fn images_match_their_recorded_hashes() {
    // On every instruction-set level this CPU runs (the frame passes are compiled for each).
    let mut levels = 0;
    for isa in crate::isa::Isa::ALL {
        if crate::isa::Isa::choose(isa) {
            levels += 1;
            let hashes = recorded_scene_hashes();
            assert_eq!(hashes, RECORDED, "{}: hashes {hashes:x?}", isa.name());
        }
    }
    crate::isa::Isa::choose(crate::isa::Isa::best());
    assert!(levels >= 1);
}

/// The hashes of the five recorded frames, rendered on every level.
const RECORDED: [u64; 5] = [
    0x5d3b_fabb_93c5_5dfb,
    0x5c36_8b20_dcf2_ac67,
    0x3b76_48ef_bec9_62b4,
    0xb15f_fc91_2f14_fb76,
    0x6cfe_b261_02b7_3faf,
];

/// Five frames that exercise the renderer's paths: the default scene from 8 m and 2 m, the
/// gantry's shadows with distractors, motion blur on sand, a tilted view just above the roof.
fn recorded_scene_hashes() -> Vec<u64> {
    let track = Track::mbzirc2017();
    let p = track.point(8.0);
    let car = car_on_track(&track, 8.0);
    let uav_at = |height: f64| UavState {
        q_wb: Quat::from_euler_angles(0.05, -0.08, p.heading + 0.2),
        v_w: Vec3::new(3.0, 3.0, 0.0),
        omega_b: Vec3::new(0.2, -0.1, 0.3),
        ..UavState::at_rest(Vec3::new(p.x + 0.3, p.y - 0.2, 1.5 + height))
    };
    let gantry = RenderConfig {
        arena: ArenaConfig::mbzirc_gantry(),
        distractors: DistractorConfig {
            random_count: 60,
            ..DistractorConfig::default()
        },
        ..RenderConfig::default()
    };
    let blurred = RenderConfig {
        ground: GroundKind::Sand,
        motion_blur: MotionBlurConfig {
            samples: 3,
            exposure_time_s: 0.01,
        },
        ..RenderConfig::default()
    };
    let cases = [
        (RenderConfig::default(), 8.0),
        (RenderConfig::default(), 2.0),
        (gantry, 5.0),
        (blurred, 3.0),
    ];
    let mut hashes = vec![];
    for (config, height) in &cases {
        let mut r = Renderer::new(
            config,
            &FisheyeCamera::mbzirc(),
            &CameraMount::default(),
            Some(&track),
            11,
        )
        .expect("valid");
        hashes.push(image_hash(&image(
            &mut r,
            Time::from_millis(1234),
            &uav_at(*height),
            Some(&car),
        )));
    }
    // Seen from 0.6 m above the roof, tilted.
    let mut r = renderer(&RenderConfig::default(), 5);
    let low = UavState {
        q_wb: Quat::from_euler_angles(0.3, 0.1, 0.5),
        ..UavState::at_rest(Vec3::new(0.1, -0.2, 2.1))
    };
    hashes.push(image_hash(&image(
        &mut r,
        Time::from_millis(40),
        &low,
        Some(&car_at(0.0, 0.0, 0.3)),
    )));
    hashes
}

#[test]
fn renderers_for_other_scenes_share_the_tables_and_render_as_new() {
    let first = renderer(&RenderConfig::default(), 3);
    let mut sand = RenderConfig {
        ground: GroundKind::Sand,
        ..RenderConfig::default()
    };
    sand.distractors.random_count = 20;
    sand.arena = ArenaConfig::mbzirc_gantry();
    let mut shared = first.for_scene(&sand, None, 8).expect("valid");
    assert!(Arc::ptr_eq(&shared.rays, &first.rays) && Arc::ptr_eq(&shared.tiles, &first.tiles));
    let mut own = renderer(&sand, 8);
    let uav = UavState {
        q_wb: Quat::from_euler_angles(0.3, -0.2, 0.4),
        ..UavState::at_rest(Vec3::new(0.5, -0.3, 4.0))
    };
    let car = car_at(0.4, 0.2, 0.3);
    for t in [Time::ZERO, Time::from_millis(250)] {
        let a = image(&mut shared, t, &uav, Some(&car));
        assert!(a == image(&mut own, t, &uav, Some(&car)), "{t:?}");
    }
    // In a workspace shared with another renderer: the same images, in turn.
    let mut ws = first.workspace();
    let mut plain = first.clone();
    for t in [Time::ZERO, Time::from_millis(250)] {
        let mut a = vec![0u8; own.width() * own.height()];
        shared
            .render_in(&mut ws, t, &uav, Some(&car), &mut a)
            .expect("renders");
        assert!(a == image(&mut own, t, &uav, Some(&car)), "{t:?}");
        let mut b = vec![0u8; a.len()];
        plain
            .render_in(&mut ws, t, &uav, None, &mut b)
            .expect("renders");
        assert!(b == image(&mut plain, t, &uav, None), "{t:?}");
    }
    // A workspace of another size is an error, the output left as it was.
    let mut small = Renderer::new(
        &RenderConfig::default(),
        &FisheyeCamera::equidistant(
            alight_vision::Intrinsics {
                fx: 100.0,
                fy: 100.0,
                cx: 160.0,
                cy: 120.0,
            },
            320,
            240,
            1.5,
        )
        .expect("valid"),
        &CameraMount::default(),
        None,
        1,
    )
    .expect("valid")
    .workspace();
    let mut out = vec![7u8; own.width() * own.height()];
    assert!(matches!(
        shared.render_in(&mut small, Time::ZERO, &uav, Some(&car), &mut out),
        Err(RenderError::WorkspaceSize { .. })
    ));
    assert!(out.iter().all(|&v| v == 7));
    // Other vignetting: tables of its own.
    let mut vignetted = sand.clone();
    vignetted.exposure.vignetting = 0.5 * sand.exposure.vignetting + 0.1;
    let other = first.for_scene(&vignetted, None, 8).expect("valid");
    assert!(!Arc::ptr_eq(&other.rays, &first.rays));
    // A bad configuration is an error here too.
    let mut bad = sand;
    bad.exposure.gain = f64::NAN;
    assert!(first.for_scene(&bad, None, 8).is_err());
}

#[test]
fn tile_culling_with_few_distractors_changes_no_pixel() {
    // At most 64 distractors: each tile lists the shapes that can reach its ground footprint
    // (the mask of DistractorPart::Shapes), which depends on the tile's cone and footprint bound.
    let mut config = RenderConfig::default();
    config.distractors.random_count = 40;
    config.distractors.random_radius_m = 12.0;
    config.arena = ArenaConfig::mbzirc_gantry();
    let mut culled = renderer(&config, 17);
    let mut full = culled.clone();
    full.culling = false;
    let mut shapes_tiles = 0;
    for (n, height) in [1.6, 3.0, 6.0, 9.0, 12.0].iter().enumerate() {
        let a = n as f64;
        let uav = UavState {
            q_wb: Quat::from_euler_angles(0.2 * (a - 2.0), 0.15 * (1.0 - a), 0.9 * a),
            ..UavState::at_rest(Vec3::new(1.5 * a - 3.0, 2.0 - a, 1.5 + height))
        };
        let car = car_at(0.8 * a - 1.0, 0.5 * a, 0.4 * a);
        let t = Time::from_millis(20 * n as i64);
        let a_img = image(&mut culled, t, &uav, Some(&car));
        assert!(
            a_img == image(&mut full, t, &uav, Some(&car)),
            "height {height}"
        );
        shapes_tiles += culled
            .ws
            .work
            .iter()
            .filter(|w| {
                matches!(
                    w,
                    TileWork::Ground(p) | TileWork::CarOrGround(p)
                        if matches!(p.distractors, scene::DistractorPart::Shapes { .. })
                )
            })
            .count();
    }
    // The mask path was taken, by many tiles.
    assert!(shapes_tiles > 100, "{shapes_tiles}");
}
