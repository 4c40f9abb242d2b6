//! [`Renderer::render`] (and [`Renderer::render_in`], and a clone's) allocates nothing: a
//! counting global allocator (for this test binary) counts the allocations made on the
//! calling thread while frames are rendered, with motion blur and without.

use super::*;
#[path = "../../../tests-support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::{allocations, check_counter_sees_allocations, Counting};

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn rendering_allocates_nothing() {
    check_counter_sees_allocations();
    let track = Track::mbzirc2017();
    let mut config = RenderConfig::default();
    config.distractors.random_count = 50;
    config.arena = ArenaConfig::mbzirc_gantry();
    config.motion_blur = MotionBlurConfig {
        samples: 3,
        exposure_time_s: 0.01,
    };
    let mut r = Renderer::new(
        &config,
        &FisheyeCamera::default(),
        &CameraMount::default(),
        Some(&track),
        3,
    )
    .expect("valid");
    let p = track.point(8.0);
    let car = super::tests::car_on_track(&track, 8.0);
    let mut out = vec![0u8; r.width() * r.height()];
    // A clone (its buffers copied with their capacity), a shared workspace, and one sample a
    // frame (the edges supersampled band by band as the film develops them).
    let mut copy = r.clone();
    let mut ws = r.workspace();
    let sharp = RenderConfig {
        motion_blur: MotionBlurConfig::default(),
        ..config.clone()
    };
    let mut single = r.for_scene(&sharp, Some(&track), 4).expect("valid");
    let before = allocations();
    for (k, height) in [8.0, 2.0, 0.5, 20.0].iter().enumerate() {
        let uav = UavState {
            q_wb: Quat::from_euler_angles(0.1, -0.2, 0.3 * k as f64),
            v_w: Vec3::new(3.0, 1.0, 0.0),
            ..UavState::at_rest(Vec3::new(p.x + 0.5, p.y, 1.5 + height))
        };
        r.render(Time::from_millis(k as i64), &uav, Some(&car), &mut out)
            .expect("renders");
        r.render(Time::from_millis(k as i64), &uav, None, &mut out)
            .expect("renders");
        copy.render_in(
            &mut ws,
            Time::from_millis(k as i64),
            &uav,
            Some(&car),
            &mut out,
        )
        .expect("renders");
        let t = Time::from_millis(k as i64);
        single
            .render_in(&mut ws, t, &uav, Some(&car), &mut out)
            .expect("renders");
        single
            .render(t, &uav, Some(&car), &mut out)
            .expect("renders");
    }
    assert_eq!(allocations() - before, 0);
}
