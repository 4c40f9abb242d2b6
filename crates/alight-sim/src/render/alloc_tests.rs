//! [`Renderer::render`] allocates nothing: a counting global allocator (for this test binary)
//! counts the allocations made on the calling thread while frames are rendered.

use super::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    /// Allocations made on this thread.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

struct Counting;

#[allow(unsafe_code)]
// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        // SAFETY: the caller's contract is passed on unchanged.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

#[test]
fn rendering_allocates_nothing() {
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
    let car = CarState {
        p_w: Vec3::new(p.x, p.y, 1.5),
        heading: p.heading,
        curvature: 0.0,
        speed: 4.0,
        accel: 0.0,
    };
    let mut out = vec![0u8; r.width() * r.height()];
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
    }
    assert_eq!(allocations() - before, 0);
}
