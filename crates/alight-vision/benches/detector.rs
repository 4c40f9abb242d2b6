//! One `detect` per regime on 752 × 480 frames drawn by a small rasteriser (pattern at 10 m:
//! small, 4 m: medium, 1.1 m: large, camera height above the pad), plus a frame without the
//! pattern. `cargo bench -p alight-vision --bench detector`.

use alight_msgs::{Quat, UavState, Vec3};
use alight_vision::{CameraMount, Detector, DetectorConfig, FisheyeCamera};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

const W: usize = 752;
const H: usize = 480;

fn shade(x: f64, y: f64) -> f64 {
    if x.abs() > 0.75 || y.abs() > 0.75 {
        return 110.0;
    }
    let r = x.hypot(y);
    let (u, v) = ((x + y) / 2f64.sqrt(), (x - y) / 2f64.sqrt());
    let dark = x.abs() > 0.65
        || y.abs() > 0.65
        || (0.4..=0.5).contains(&r)
        || (v.abs() <= 0.05 && u.abs() <= 0.38)
        || (u.abs() <= 0.05 && v.abs() <= 0.38);
    if dark {
        25.0
    } else {
        230.0
    }
}

fn frame(h: Option<f64>, cam: &FisheyeCamera) -> Vec<u8> {
    let mount = CameraMount::default();
    let z = h.unwrap_or(3.0);
    let uav = UavState {
        q_wb: Quat::from_euler_angles(0.05, -0.03, 0.3),
        ..UavState::at_rest(Vec3::new(0.0, 0.0, 1.5 + z + 0.1))
    };
    let mut seed = 1u64;
    let mut img = vec![0u8; W * H];
    for v in 0..H {
        for u in 0..W {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let noise = ((seed >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 16.0;
            let s = mount
                .pixel_to_world_ray(cam, &uav, [u as f64, v as f64])
                .and_then(|r| r.intersect_horizontal_plane(1.5))
                .map(|p| {
                    if h.is_some() {
                        shade(p.x - 0.2, p.y + 0.1)
                    } else {
                        110.0
                    }
                })
                .unwrap_or(0.0);
            img[v * W + u] = (s + noise).clamp(0.0, 255.0) as u8;
        }
    }
    img
}

fn bench(c: &mut Criterion) {
    let cam = FisheyeCamera::default();
    let mut det =
        Detector::new(&DetectorConfig::default(), W as u32, H as u32).expect("valid detector");
    for (name, h) in [
        ("small_10m", Some(10.0)),
        ("medium_4m", Some(4.0)),
        ("large_1.1m", Some(1.1)),
        ("no_pattern", None),
    ] {
        let img = frame(h, &cam);
        let found = det.detect(&img, h.or(Some(3.0)), &cam);
        println!("{name}: {:?}", found.map(|d| (d.regime, d.centre_px)));
        c.bench_function(&format!("detect/{name}"), |b| {
            b.iter(|| black_box(det.detect(black_box(&img), h.or(Some(3.0)), &cam)))
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
