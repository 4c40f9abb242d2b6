//! Renderer frame time: one 752 × 480 frame of the default scene (concrete, MBZIRC road, the car
//! with its pattern, shadows, edge supersampling, noise) with the UAV 8 m and 2 m above the pad,
//! on one thread (`frame_*`) and on rayon's pool (`parallel_frame_*`, `Renderer::set_parallel`).

use alight_msgs::road::Track;
use alight_msgs::{CarState, Quat, Time, UavState, Vec3};
use alight_render::{RenderConfig, Renderer};
use alight_vision::{CameraMount, FisheyeCamera};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn frames(c: &mut Criterion) {
    let track = Track::mbzirc2017();
    let config = RenderConfig::default();
    let mut renderer = Renderer::new(
        &config,
        &FisheyeCamera::mbzirc(),
        &CameraMount::default(),
        Some(&track),
        1,
    )
    .expect("valid");
    let p = track.point(8.0);
    let car = CarState {
        p_w: Vec3::new(p.x, p.y, 1.5),
        heading: p.heading,
        curvature: 0.0,
        speed: 4.17,
        accel: 0.0,
    };
    let mut out = vec![0u8; renderer.width() * renderer.height()];
    let mut group = c.benchmark_group("render");
    for parallel in [false, true] {
        renderer.set_parallel(parallel);
        let prefix = if parallel { "parallel_" } else { "" };
        for height in [8.0, 2.0] {
            let uav = UavState {
                q_wb: Quat::from_euler_angles(0.05, -0.08, p.heading + 0.2),
                v_w: Vec3::new(3.0, 3.0, 0.0),
                ..UavState::at_rest(Vec3::new(p.x + 0.3, p.y - 0.2, 1.5 + height))
            };
            group.bench_function(format!("{prefix}frame_{height}m_above_car"), |b| {
                let mut k = 0;
                b.iter(|| {
                    k += 1;
                    renderer
                        .render(Time::from_millis(k), &uav, Some(&car), &mut out)
                        .expect("renders");
                    black_box(out[0])
                });
            });
        }
    }
    group.finish();
}

criterion_group!(benches, frames);
criterion_main!(benches);
