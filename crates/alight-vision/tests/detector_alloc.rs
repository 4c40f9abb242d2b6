//! The detector allocates nothing per frame once its buffers have grown (the loop
//! allocates nothing after start-up): a counting global allocator watches `detect` on frames it
//! has seen once, in all three regimes and on a frame without the pattern.
#![allow(clippy::unwrap_used)]

use alight_vision::{Detector, DetectorConfig, FisheyeCamera};

#[path = "../../../tests-support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::{allocations, check_counter_sees_allocations, Counting};

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The pattern on the optical axis at `z` m (camera looking straight down at it), ground 110.
fn frame(cam: &FisheyeCamera, z: Option<f64>) -> Vec<u8> {
    let (w, h) = (cam.width() as usize, cam.height() as usize);
    let mut img = vec![0u8; w * h];
    for (i, px) in img.iter_mut().enumerate() {
        let Some(r) = cam.unproject([(i % w) as f64, (i / w) as f64]) else {
            continue;
        };
        let shade = match z {
            Some(z) if r.z > 0.05 => {
                let (x, y) = (r.x / r.z * z, r.y / r.z * z);
                let (u, v) = ((x + y) / 2f64.sqrt(), (x - y) / 2f64.sqrt());
                let rr = x.hypot(y);
                if x.abs() > 0.75 || y.abs() > 0.75 {
                    110
                } else if x.abs() > 0.65
                    || y.abs() > 0.65
                    || (0.4..=0.5).contains(&rr)
                    || (v.abs() <= 0.05 && u.abs() <= 0.38)
                    || (u.abs() <= 0.05 && v.abs() <= 0.38)
                {
                    25
                } else {
                    230
                }
            }
            _ => 110,
        };
        *px = shade + (i * 7919 % 13) as u8;
    }
    img
}

#[test]
fn detect_does_not_allocate_after_warm_up() {
    check_counter_sees_allocations();
    let cam = FisheyeCamera::default();
    let mut det = Detector::new(&DetectorConfig::default(), cam.width(), cam.height()).unwrap();
    det.prepare(&cam).unwrap();
    let frames: Vec<(Vec<u8>, Option<f64>)> = [Some(9.0), Some(4.0), Some(1.1), None]
        .into_iter()
        .map(|z| (frame(&cam, z), z.or(Some(3.0))))
        .collect();
    let mut found = 0;
    for (img, z) in &frames {
        found += usize::from(det.detect(img, *z, &cam).is_some());
    }
    assert_eq!(found, 3, "the three pattern frames must be detected");
    let before = allocations();
    for _ in 0..2 {
        for (img, z) in &frames {
            std::hint::black_box(det.detect(img, *z, &cam));
        }
    }
    let n = allocations() - before;
    assert_eq!(n, 0, "{n} allocations in 8 detections after warm-up");
}
